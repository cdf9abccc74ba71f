"""The USQUE's per-sigma-point kernels: the GRP error map, the propagation and the measurement of one point.

Private module, called by :class:`~adcs_toolbox.estimation.ukf.FilterpyUSQUE` (the process
and measurement functions it hands ``filterpy.kalman.UnscentedKalmanFilter``). The filter is
the unscented quaternion estimator (USQUE) of Crassidis & Markley (2003), "Unscented
filtering for spacecraft attitude estimation", J. Guidance, Control, and Dynamics 26(4),
536-542, written in this toolbox's convention (Hamilton product, scalar last, the error in
body axes on the right, ``q = q̂ ⊗ δq``, as :mod:`adcs_toolbox.estimation.mekf`).

* Generalised Rodrigues parameters (GRP) of the error quaternion ``δq = [δϱ, δq4]``, with
  ``a = 1`` and ``f = 2 (a + 1) = 4`` (so that ``δp ≈ δθ``, the rotation vector, in rad, for
  small errors; the paper's choice)::

      δp = f δϱ / (a + δq4)                                      (quaternion -> GRP)
      δq4 = (-a |δp|² + f √(f² + (1 - a²) |δp|²)) / (f² + |δp|²),
      δϱ = (a + δq4) δp / f                                      (GRP -> quaternion)

  The sign of ``δq`` with ``δq4 ≥ 0`` is taken (the shorter rotation), so ``δp`` stays
  finite for errors below π.
* One sigma point ``χ = [δp, β]`` through the kinematics (:func:`sigma_propagate`): its
  quaternion ``q̂⁺ ⊗ δq(δp)`` is turned by its own rate ``ω_m - β`` over ``dt`` (the
  quaternion exponential of ``core._kernels.quat_exp_rows``) and expressed again as a GRP
  error about the propagated mean-bias quaternion ``q̂⁻`` (the paper's ``q̂⁻(0)``); the bias
  is carried unchanged (a random walk).
* Its measurement (:func:`sigma_measure`): ``b = C(q̂ ⊗ δq(δp)) r`` for a unit reference ``r``.

No ``fastmath``; the quaternion product and rotation are the core attitude kernels.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import kernel, multiply, quat_exp_rows, rotate

__all__ = ["GRP_A", "GRP_F", "grp_to_quat", "quat_to_grp", "compose", "sigma_propagate", "sigma_measure"]

GRP_A = 1.0
"""The GRP's ``a`` (Crassidis & Markley 2003 use ``a = 1``)."""
GRP_F = 2.0 * (GRP_A + 1.0)
"""The GRP's scale ``f = 2 (a + 1)``: ``δp ≈ δθ`` (rad) for small errors."""


@kernel
def grp_to_quat(dp: np.ndarray, out: np.ndarray) -> None:
    """The error quaternion ``out`` (4,) of the GRP ``dp`` (3,) (module docstring, GRP -> quaternion)."""
    n2 = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]
    q4 = (-GRP_A * n2 + GRP_F * math.sqrt(GRP_F * GRP_F + (1.0 - GRP_A * GRP_A) * n2)) / (GRP_F * GRP_F + n2)
    scale = (GRP_A + q4) / GRP_F
    out[0], out[1], out[2], out[3] = scale * dp[0], scale * dp[1], scale * dp[2], q4


@kernel
def quat_to_grp(dq: np.ndarray, out: np.ndarray) -> None:
    """The GRP ``out`` (3,) of the error quaternion ``dq`` (4,), sign taken with ``δq4 ≥ 0``."""
    sign = 1.0 if dq[3] >= 0.0 else -1.0
    scale = GRP_F / (GRP_A + sign * dq[3])
    out[0], out[1], out[2] = scale * sign * dq[0], scale * sign * dq[1], scale * sign * dq[2]


@kernel
def compose(q_ref: np.ndarray, dp: np.ndarray, out: np.ndarray) -> None:
    """``out = q_ref ⊗ δq(dp) / |·|`` (4,): the attitude a GRP error about ``q_ref`` stands for (the reset)."""
    dq = np.empty(4)
    grp_to_quat(dp, dq)
    r = multiply(q_ref[0], q_ref[1], q_ref[2], q_ref[3], dq[0], dq[1], dq[2], dq[3])
    norm = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])
    for i in range(4):
        out[i] = r[i] / norm


@kernel
def sigma_propagate(
    chi: np.ndarray, q_post: np.ndarray, q_prior: np.ndarray, omega_meas: np.ndarray, dt: float, out: np.ndarray
) -> None:
    """One sigma point ``chi = [δp, β]`` (6,) about ``q_post`` to ``out`` (6,), its GRP about ``q_prior``.

    ``omega_meas`` the gyro reading (rad/s), ``dt`` the step (s); ``q_prior`` is ``q_post``
    turned by the mean-bias rate (the paper's ``q̂⁻(0)``), so the mean point maps to ``δp = 0``.
    """
    q = np.empty(4)
    compose(q_post, chi[:3], q)
    turn = np.empty((1, 4))
    quat_exp_rows((omega_meas - chi[3:]).reshape(1, 3), dt, turn)
    p = multiply(q[0], q[1], q[2], q[3], turn[0, 0], turn[0, 1], turn[0, 2], turn[0, 3])
    e = multiply(-q_prior[0], -q_prior[1], -q_prior[2], q_prior[3], p[0], p[1], p[2], p[3])
    norm = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
    dq = np.array([e[0] / norm, e[1] / norm, e[2] / norm, e[3] / norm])
    quat_to_grp(dq, out[:3])
    for i in range(3, out.shape[0]):  # element by element (see adcs_toolbox.sim.copy_source)
        out[i] = chi[i]


@kernel
def sigma_measure(chi: np.ndarray, q_ref: np.ndarray, ref: np.ndarray, out: np.ndarray) -> None:
    """The predicted body direction ``out = C(q_ref ⊗ δq(δp)) ref`` (3,) of a sigma point ``chi`` (6,)."""
    q = np.empty(4)
    compose(q_ref, chi[:3], q)
    out[0], out[1], out[2] = rotate(q[0], q[1], q[2], q[3], ref[0], ref[1], ref[2])
