"""The paper's PID cost (Eq. 11) and torque limit (Eq. 12), measured in the batched engine."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.validation import as_vector_batch, positive_float, positive_int
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate

__all__ = ["training_conditions", "closed_loop_cost", "eq11_cost"]


def training_conditions(
    n: int = 15, *, seed: int = 1, euler_range_deg: float = 15.0, rate_range_radps: float = 0.08
) -> tuple:
    """Seeded initial conditions for tuning and ANFIS training data (the paper's "15").

    Euler angles uniform in ``±euler_range_deg`` per axis (3-2-1) and rates uniform in
    ``±rate_range_radps`` per axis (the Table 2 rates lie inside). The Table 2 case is not
    among them: its exact values have probability zero under these draws.

    Parameters
    ----------
    n : int
        Number of initial conditions.
    seed : int, keyword-only
        Seed of the draws.
    euler_range_deg : float, keyword-only
        Euler angles uniform in ± this per axis, degrees.
    rate_range_radps : float, keyword-only
        Rates uniform in ± this per axis, rad/s.

    Returns
    -------
    tuple of numpy.ndarray
        ``(q0 (n, 4), omega0 (n, 3))``.
    """
    n = positive_int(n, "n")
    rng = np.random.default_rng(seed)
    euler = rng.uniform(-1, 1, size=(n, 3)) * np.deg2rad(positive_float(euler_range_deg, "euler_range_deg"))
    omega = rng.uniform(-1, 1, size=(n, 3)) * positive_float(rate_range_radps, "rate_range_radps")
    return euler321_to_quat(euler), omega


def eq11_cost(omega: ArrayLike, q_error: ArrayLike, dt: float) -> np.ndarray:
    """The paper's Eq. 11, ``J = Σ_k (Σ_i |ω_i| + Σ_i |q_e,i|) dt`` over the samples ``k < N``.

    The rectangle rule, as the casadi tuning model discretises it. A run with a
    non-finite sample costs ``inf``.

    Parameters
    ----------
    omega : array_like, shape (B, N + 1, 3)
        Body rates, rad/s.
    q_error : array_like, shape (B, N + 1, 3)
        Error-quaternion vector parts (dimensionless).
    dt : float
        Sample period, s.

    Returns
    -------
    numpy.ndarray, shape (B,)
        ``J`` per run, rad + s (the paper adds rad/s·s and s).
    """
    w, qe = np.asarray(omega, dtype=float), np.asarray(q_error, dtype=float)
    j = (np.abs(w[:, :-1]).sum(axis=(1, 2)) + np.abs(qe[:, :-1]).sum(axis=(1, 2))) * positive_float(dt, "dt")
    return np.where(np.isfinite(j), j, np.inf)


def closed_loop_cost(
    gains: PIDGains,
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    q0: ArrayLike,
    omega0: ArrayLike,
    torque_max: float,
    *,
    t_final: float = 20.0,
    dt: float = 0.01,
) -> dict:
    """Eq. 11 cost and Eq. 12 peak torque of the PID loop, simulated for every initial condition.

    ``J = Σ_k (Σ_i |ω_i| + Σ_i |q_e,i|) dt`` over the samples ``k < N`` (rectangle rule,
    the same discretisation as the casadi model), in rad·s + s.

    Parameters
    ----------
    gains : PIDGains
        The PID's gains.
    inertia : array_like, shape (3,) or (3, 3)
        Inertia, kg·m².
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last).
    q0, omega0 : array_like, shape (n, 4) and (n, 3)
        Initial attitudes and rates (rad/s).
    torque_max : float
        ``M_c,max`` per axis, N·m (only checked against; the command is not clipped).
    t_final, dt : float, keyword-only
        Horizon and step, s.

    Returns
    -------
    dict
        ``J`` (per initial condition, ``(n,)``), ``J_mean``, ``peak_torque_nm`` ``(n, 3)``
        of the *unsaturated* command, and ``feasible`` (peak <= ``torque_max`` everywhere).
    """
    q0 = as_vector_batch(q0, "q0", 4)
    omega0 = as_vector_batch(omega0, "omega0", 3)
    batch = max(q0.shape[0], omega0.shape[0])
    loose = QuaternionPID(gains, q_cmd, 1e9)  # measure the command the law asks for, unclipped
    res = simulate(
        Diagram([RigidBody(inertia, q0, omega0), loose]), t_final, dt, batch=batch, log=["omega", "q_error", "torque"]
    )
    w, qe, m = res.signals["omega"], res.signals["q_error"], res.signals["torque"]
    j = eq11_cost(w, qe, dt)
    peak = np.abs(m).max(axis=1)
    return {
        "J": j,
        "J_mean": float(j.mean()),
        "peak_torque_nm": peak,
        "feasible": bool(np.all(peak <= positive_float(torque_max, "torque_max") * (1 + 1e-9))),
    }
