"""An optimal-control teacher: fuel- and time-optimal attitude trajectories with casadi + IPOPT (issue 17, item 6).

For each start, a **direct multiple-shooting** optimal-control problem over ``N = t_f / dt``
intervals: the states ``x_k = [q_k, ω_k]`` (k = 0..N) and the torques ``τ_k`` (k < N), held
over each interval, are the decision variables; the engine's rigid-body step
(:func:`~adcs_toolbox.design.tuning.rk4_attitude_step`, RK4 with the torque held, then
``|q| = 1``, ``substeps`` times per interval) links consecutive nodes. The objective is the
paper's Eq. 11 plus a fuel term, on the rectangle rule the engine's cost uses,

``min Σ_{k<N} (Σ_i |ω_k,i| + Σ_i |q_e,k,i| + λ Σ_i |τ_k,i|) dt``  s.t.  ``|τ_k,i| <= M_max``,

with ``q_e`` the vector part of ``q_cmd* ⊗ q`` (its absolute values do not depend on the
shorter-rotation sign, so no sign switch appears). The absolute values are exact, through
slack variables ``s >= ±x`` (the objective is linear in them), so IPOPT sees a smooth
problem. The fuel slacks are left out when λ = 0 (the barrier would push cost-free slacks
to infinity). Each start is warm-started from the PD closed loop (ω_n = 0.7 rad/s, ζ = 0.9,
saturated at ``M_max``) simulated in the engine on the same grid, a feasible point of the
problem, or from a previous solution.

With the L1 terms the optimum is bang-off-bang and arrives exactly: on the Table 1 body from
±15°, ±0.08 rad/s starts at λ = 0.5, 96 % of the 0.1 s intervals carry zero torque and 3 % the
bound, and the command is reached at rest after 3.6–5 s (the PD of the warm start settles
in about 8 s). A student fitted to it learns a discontinuous map; it is zero at rest.

:func:`optimal_action` is the receding-horizon policy (the first torque of the problem solved
from a given state) for relabelling the states a student visits (DAgger);
:func:`training_samples` resamples the trajectories onto the simulation step for fitting;
:func:`time_optimal_trajectory` solves the minimum-time rest-to-rest slew (free final time,
bang-bang).
"""

from __future__ import annotations

import functools
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.controllers.anfis_controller import controller_features
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.core.attitude import quat_error, quat_error_matrix, quat_normalize
from adcs_toolbox.core.progress import tqdm
from adcs_toolbox.core.validation import nonnegative_float, positive_float, positive_int
from adcs_toolbox.design.cost import eq11_cost
from adcs_toolbox.design.optimal_control_types import OptimalActions, OptimalTrajectories, TrainingSamples
from adcs_toolbox.design.tuning import _checked_inputs, rk4_attitude_step
from adcs_toolbox.dynamics.propagate import propagate
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.errors import InputTypeError, ShapeError, ValidationError
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate

__all__ = [
    "OptimalTrajectories",
    "OptimalActions",
    "TrainingSamples",
    "optimal_trajectories",
    "optimal_action",
    "training_samples",
    "time_optimal_trajectory",
]

_WARM_PD = (0.7, 0.9)  # ω_n (rad/s) and ζ of the warm-start PD: the scenario's default design
_SLACK_MARGIN = 1e-3  # slacks start this far above |x|, strictly inside their constraints
_SOLVER = {"print_time": False, "expand": True, "detect_simple_bounds": True}  # SX graph; bounds as bounds


@dataclass(frozen=True)
class _Settings:
    """What fixes one optimal-control problem (hashable: the key of the built-problem cache)."""

    inertia: tuple  # the 3x3 tensor, row-major, kg·m²
    q_cmd: tuple
    torque_max: float
    fuel_weight: float
    dt: float
    n_steps: int
    substeps: int
    max_iter: int
    tol: float

    @property
    def tensor(self) -> np.ndarray:
        return np.asarray(self.inertia, dtype=float).reshape(3, 3)


@dataclass(frozen=True)
class _Problem:
    """A built Opti problem: the stack and its decision variables and parameter."""

    opti: ca.Opti
    states: ca.MX  # (7, N + 1)
    torque: ca.MX  # (3, N)
    abs_terms: ca.MX  # (6, N) slacks of |ω| and |q_e|
    abs_torque: ca.MX | None  # (3, N) slacks of |τ|, None when λ = 0
    x0: ca.MX  # (7,) parameter


def _ipopt_options(max_iter: int, tol: float) -> dict:
    """IPOPT settings: exact Hessian, adaptive barrier, quiet; no bound relaxation, so ``|τ| <= M`` holds exactly."""
    return {
        "print_level": 0,
        "sb": "yes",
        "max_iter": max_iter,
        "tol": tol,
        "mu_strategy": "adaptive",
        "bound_relax_factor": 0.0,
    }


def _step(tensor: np.ndarray, dt: Any, substeps: int) -> ca.Function:
    """One interval: ``(x (7), τ (3)[, dt]) -> x_next``, ``substeps`` engine steps of ``dt / substeps``."""
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 3)
    q, w = x[0:4], x[4:7]
    for _ in range(substeps):
        q, w = rk4_attitude_step(q, w, u, tensor, dt / substeps)
    inputs = [x, u] if isinstance(dt, float) else [x, u, dt]
    return ca.Function("interval", inputs, [ca.vertcat(q, w)])


def _abs_bound(opti: ca.Opti, slack: ca.MX, value: ca.MX) -> None:
    """``slack >= |value|`` elementwise, as two linear inequalities."""
    opti.subject_to(ca.vec(slack - value) >= 0)
    opti.subject_to(ca.vec(slack + value) >= 0)


@functools.lru_cache(maxsize=8)
def _problem(settings: _Settings) -> _Problem:
    """Build (once per process and settings) the multiple-shooting problem of one start."""
    n = settings.n_steps
    step = _step(settings.tensor, settings.dt, settings.substeps).map(n)
    opti = ca.Opti()
    states, torque = opti.variable(7, n + 1), opti.variable(3, n)
    abs_terms = opti.variable(6, n)
    abs_torque = opti.variable(3, n) if settings.fuel_weight > 0 else None
    x0 = opti.parameter(7)
    error = ca.mtimes(ca.DM(quat_error_matrix(np.asarray(settings.q_cmd))), states[0:4, :-1])[0:3, :]
    opti.subject_to(states[:, 0] == x0)
    opti.subject_to(states[:, 1:] == step(states[:, :-1], torque))
    opti.subject_to(opti.bounded(-settings.torque_max, ca.vec(torque), settings.torque_max))
    _abs_bound(opti, abs_terms, ca.vertcat(states[4:7, :-1], error))
    objective = ca.sum1(ca.vec(abs_terms))
    if abs_torque is not None:
        _abs_bound(opti, abs_torque, torque)
        objective += settings.fuel_weight * ca.sum1(ca.vec(abs_torque))
    opti.minimize(settings.dt * objective)
    opti.solver("ipopt", _SOLVER, _ipopt_options(settings.max_iter, settings.tol))
    return _Problem(opti, states, torque, abs_terms, abs_torque, x0)


def _run_ipopt(opti: ca.Opti, variables: tuple) -> tuple:
    """``(values of variables, status, success, iterations, solve time in s)``; IPOPT's last point when it fails."""
    start = time.perf_counter()
    try:
        sol = opti.solve()
        value, stats = sol.value, sol.stats()
    except RuntimeError:  # no convergence (iteration limit, restoration failure): keep the last point
        value, stats = opti.debug.value, opti.stats()
    values = tuple(np.asarray(value(v), dtype=float).reshape(v.shape) for v in variables)
    status = str(stats.get("return_status", "unknown"))
    seconds = time.perf_counter() - start
    return values, status, bool(stats.get("success", False)), int(stats.get("iter_count", 0)), seconds


def _solve_start(settings: _Settings, x0: np.ndarray, x_guess: np.ndarray, u_guess: np.ndarray) -> tuple:
    """Solve one start from its warm start: ``(states (N+1, 7), torque (N, 3), status, success, iterations, s)``."""
    p = _problem(settings)
    opti = p.opti
    opti.set_value(p.x0, x0)
    opti.set_initial(p.states, x_guess.T)
    opti.set_initial(p.torque, u_guess.T)
    error = (quat_error_matrix(np.asarray(settings.q_cmd)) @ x_guess[:-1, 0:4].T)[0:3]
    opti.set_initial(p.abs_terms, np.abs(np.vstack((x_guess[:-1, 4:7].T, error))) + _SLACK_MARGIN)
    if p.abs_torque is not None:
        opti.set_initial(p.abs_torque, np.abs(u_guess.T) + _SLACK_MARGIN)
    (states, torque), status, success, iterations, seconds = _run_ipopt(opti, (p.states, p.torque))
    return states.T, torque.T, status, success, iterations, seconds


def _solve_all(settings: _Settings, x0: np.ndarray, guess: tuple, processes: int, progress: bool, desc: str) -> list:
    """Every start's solution, in order; over ``processes`` worker processes when > 1."""
    jobs = list(zip(x0, *guess))
    with tqdm(total=len(jobs), desc=desc, unit="start", disable=not progress, leave=False) as bar:
        if processes == 1 or len(jobs) == 1:
            out = []
            for job in jobs:
                out.append(_solve_start(settings, *job))
                bar.update(1)
            return out
        with ProcessPoolExecutor(max_workers=min(processes, len(jobs))) as pool:
            futures = [pool.submit(_solve_start, settings, *job) for job in jobs]
            for _ in as_completed(futures):
                bar.update(1)
            return [f.result() for f in futures]


def _pd_guess(tensor, q_cmd, q0, omega0, torque_max, t_final, dt) -> tuple:
    """The saturated PD closed loop in the engine on the OCP grid: ``(states (n, N+1, 7), torque (n, N, 3))``."""
    gains = PIDGains.from_natural_frequency(np.diag(tensor), *_WARM_PD)
    diagram = Diagram([RigidBody(tensor, q0, omega0), QuaternionPID(gains, q_cmd, torque_max)])
    res = simulate(diagram, t_final, dt, batch=q0.shape[0], log=["q", "omega", "torque"])
    states = np.concatenate((res.signals["q"], res.signals["omega"]), axis=-1)
    return states, res.signals["torque"][:, :-1]


def _given_guess(initial: OptimalTrajectories, n: int, n_steps: int) -> tuple:
    """A previous solution as the warm start, checked against this problem's shape."""
    if not isinstance(initial, OptimalTrajectories):
        raise InputTypeError(f"Expected `initial` to be OptimalTrajectories or None, got {type(initial).__name__}.")
    if initial.torque.shape != (n, n_steps, 3):
        raise ShapeError(
            f"Expected `initial` with torque of shape {(n, n_steps, 3)} (one per start and interval), "
            f"got {initial.torque.shape}."
        )
    return np.concatenate((initial.q, initial.omega), axis=-1), initial.torque


def _assemble(solutions: list, times: np.ndarray, q_cmd, torque_max, fuel_weight, objective, t0) -> OptimalTrajectories:
    """The result arrays from the per-start solutions (quaternions renormalised as the engine does)."""
    states = np.stack([s[0] for s in solutions])
    torque = np.stack([s[1] for s in solutions])
    q, omega = quat_normalize(states[..., 0:4]), states[..., 4:7]
    dt = float(times[1] - times[0])
    cost = eq11_cost(omega, quat_error(q, q_cmd)[..., 0:3], dt)
    fuel = np.abs(torque).sum(axis=(1, 2)) * dt
    return OptimalTrajectories(
        time=times,
        q=q,
        omega=omega,
        torque=torque,
        cost=cost,
        fuel=fuel,
        objective=cost + fuel_weight * fuel if objective is None else objective,
        status=tuple(s[2] for s in solutions),
        success=np.array([s[3] for s in solutions], dtype=bool),
        iterations=np.array([s[4] for s in solutions], dtype=int),
        solve_time_s=np.array([s[5] for s in solutions], dtype=float),
        wall_time_s=time.perf_counter() - t0,
        q_cmd=np.asarray(q_cmd, dtype=float),
        torque_max=float(np.max(torque_max)),
        fuel_weight=fuel_weight,
    )


def optimal_trajectories(
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    q0: ArrayLike,
    omega0: ArrayLike,
    torque_max: float,
    *,
    fuel_weight: float = 0.5,
    t_final: float = 20.0,
    dt: float = 0.1,
    substeps: int = 1,
    initial: OptimalTrajectories | None = None,
    processes: int = 1,
    max_iter: int = 500,
    tol: float = 1e-8,
    progress: bool = True,
) -> OptimalTrajectories:
    """Fuel-weighted optimal trajectories (Eq. 11 + λ·fuel, torque bounded) from each start.

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        Principal moments or tensor, kg·m² (one body for all starts).
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last); the desired rate is zero.
    q0, omega0 : array_like, shape (n, 4) and (n, 3)
        Starts: attitudes (unit quaternions) and body rates, rad/s.
    torque_max : float
        Torque bound ``M_max`` per axis, N·m.
    fuel_weight : float, keyword-only
        λ, rad·s per N·m·s of fuel (0: Eq. 11 alone).
    t_final, dt : float, keyword-only
        Horizon and torque interval (piecewise-constant torque), s; ``t_final`` a multiple of ``dt``.
    substeps : int, keyword-only
        RK4 steps of ``dt / substeps`` per interval (``dt / substeps`` = the engine's step
        reproduces its trajectory exactly).
    initial : OptimalTrajectories, optional, keyword-only
        Warm start of the same shape (e.g. a solution at another λ); default the saturated PD
        closed loop (ω_n = 0.7 rad/s, ζ = 0.9) simulated in the engine on the same grid.
    processes : int, keyword-only
        Worker processes over the starts (each builds the problem once).
    max_iter, tol : int and float, keyword-only
        IPOPT's iteration limit and tolerance (on the objective, rad·s + s).
    progress : bool, keyword-only
        Show a progress bar over the starts.

    Returns
    -------
    OptimalTrajectories
        Node times (s), states, torques (N·m), cost (rad·s + s), fuel (N·m·s), solver status.

    Raises
    ------
    ValidationError, ShapeError, InputTypeError
        A bad argument, named.
    """
    t0 = time.perf_counter()
    checked = _checked_inputs(inertia, q_cmd, q0, omega0, torque_max, t_final, dt, max_iter)
    tensor, command, q_start, w_start, bound, step, n_steps, iterations = checked
    settings = _Settings(
        inertia=tuple(tensor.reshape(-1).tolist()),
        q_cmd=tuple(command.tolist()),
        torque_max=bound,
        fuel_weight=nonnegative_float(fuel_weight, "fuel_weight"),
        dt=step,
        n_steps=n_steps,
        substeps=positive_int(substeps, "substeps"),
        max_iter=iterations,
        tol=positive_float(tol, "tol"),
    )
    workers = positive_int(processes, "processes")
    if initial is None:
        guess = _pd_guess(tensor, command, q_start, w_start, bound, n_steps * step, step)
    else:
        guess = _given_guess(initial, q_start.shape[0], n_steps)
    x0 = np.hstack((q_start, w_start))
    solutions = _solve_all(settings, x0, guess, workers, progress, "optimal trajectories (IPOPT)")
    times = np.arange(n_steps + 1) * step
    return _assemble(solutions, times, command, bound, settings.fuel_weight, None, t0)


def optimal_action(
    q: ArrayLike,
    omega: ArrayLike,
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    torque_max: float,
    *,
    horizon: float = 10.0,
    dt: float = 0.1,
    fuel_weight: float = 0.5,
    initial: OptimalTrajectories | None = None,
    processes: int = 1,
    progress: bool = True,
) -> OptimalActions:
    """The receding-horizon optimal action at each state: the first torque of its optimal trajectory.

    The problem solved from each state is :func:`optimal_trajectories`' (Eq. 11 + λ·fuel over
    ``horizon``, torque bounded, no terminal cost): a state-feedback teacher for DAgger
    relabelling. A 10 s horizon is about twice the time the bounded torque needs to bring a
    ±15°, ±0.08 rad/s start to rest, so the first action barely depends on the horizon.

    Parameters
    ----------
    q, omega : array_like, shape (n, 4) and (n, 3)
        States to label: attitudes (unit quaternions, scalar last) and body rates, rad/s.
    inertia : array_like, shape (3,) or (3, 3)
        Principal moments or tensor, kg·m².
    q_cmd : array_like, shape (4,)
        Commanded attitude.
    torque_max : float
        Torque bound per axis, N·m.
    horizon, dt : float, keyword-only
        Horizon and torque interval, s.
    fuel_weight : float, keyword-only
        λ, rad·s per N·m·s.
    initial : OptimalTrajectories, optional, keyword-only
        Warm start, one per state (e.g. ``previous.solutions`` for nearby states).
    processes : int, keyword-only
        Worker processes over the states.
    progress : bool, keyword-only
        Show a progress bar over the states.

    Returns
    -------
    OptimalActions
        ``torque`` ``(n, 3)``, N·m, and the solutions over the horizon.
    """
    solutions = optimal_trajectories(
        inertia,
        q_cmd,
        q,
        omega,
        torque_max,
        fuel_weight=fuel_weight,
        t_final=horizon,
        dt=dt,
        initial=initial,
        processes=processes,
        progress=progress,
    )
    return OptimalActions(torque=solutions.torque[:, 0].copy(), solutions=solutions)


def training_samples(trajectories: OptimalTrajectories, inertia: ArrayLike, *, dt: float = 0.01) -> TrainingSamples:
    """Resample optimal trajectories on the simulation step as (features, torque) training pairs.

    Each start's piecewise-constant torque is replayed in the engine (RK4 at ``dt``, torque
    held), which gives the states between the nodes; a sample is the controller's features at
    ``t_j = j dt`` and the torque applied from it (``j dt < t_f``).

    Parameters
    ----------
    trajectories : OptimalTrajectories
        From :func:`optimal_trajectories`.
    inertia : array_like, shape (3,) or (3, 3)
        The inertia they were solved for, kg·m².
    dt : float, keyword-only
        Simulation step, s; the trajectories' interval must be a whole multiple of it.

    Returns
    -------
    TrainingSamples
        ``features`` ``(M, 6)``, ``torque`` ``(M, 3)`` (N·m), ``start`` and ``time`` (s) per sample.
    """
    if not isinstance(trajectories, OptimalTrajectories):
        raise InputTypeError(f"Expected `trajectories` to be OptimalTrajectories, got {type(trajectories).__name__}.")
    dt = positive_float(dt, "dt")
    ratio = int(round(trajectories.dt / dt))
    if ratio < 1 or abs(ratio * dt - trajectories.dt) > 1e-9 * trajectories.dt:
        raise ValidationError(f"Expected `dt` to divide the trajectories' interval {trajectories.dt!r} s, got {dt!r}.")
    n, n_steps = trajectories.torque.shape[:2]
    held = np.repeat(trajectories.torque, ratio, axis=1)  # (n, N·ratio, 3)

    def torque(t: float, q: np.ndarray, omega: np.ndarray) -> np.ndarray:
        return held[:, min(int(round(t / dt)), held.shape[1] - 1)]

    res = propagate(inertia, trajectories.q[:, 0], trajectories.omega[:, 0], n_steps * trajectories.dt, dt, torque)
    q, omega = res.signals["q"][:, :-1], res.signals["omega"][:, :-1]
    features = controller_features(q, omega, trajectories.q_cmd)
    steps = held.shape[1]
    return TrainingSamples(
        features=features.reshape(-1, 6),
        torque=held.reshape(-1, 3),
        start=np.repeat(np.arange(n), steps),
        time=np.tile(np.arange(steps) * dt, n),
    )


def _axis_bounds(torque_max: float | ArrayLike) -> np.ndarray:
    """Per-axis torque bounds ``(3,)`` >= 0 with at least one > 0, N·m."""
    bounds = np.broadcast_to(np.asarray(torque_max, dtype=float), (3,)) if np.ndim(torque_max) <= 1 else None
    if bounds is None or not np.all(np.isfinite(bounds)) or np.any(bounds < 0) or not np.any(bounds > 0):
        raise ValidationError(
            "Expected `torque_max` to be a bound >= 0 N·m, one for all axes or one per axis (3,), "
            f"with at least one > 0, got {torque_max!r}."
        )
    return bounds.copy()


def _slew_guess(tensor, q_cmd, q0, omega0, bounds, n_steps) -> tuple:
    """A warm start: the eigen-axis bang-bang time plus the time to null the initial momentum, a straight path."""
    angle = 2.0 * np.arccos(np.clip(abs(quat_error(q0, q_cmd)[3]), 0.0, 1.0))
    authority = np.min(bounds[bounds > 0]) / np.max(np.diag(tensor))  # the weakest axis' acceleration, rad/s²
    t_guess = 2.0 * np.sqrt(max(angle, 1e-3) / authority) + np.linalg.norm(omega0) / authority
    target = q_cmd if np.dot(q0, q_cmd) >= 0 else -q_cmd
    s = np.linspace(0.0, 1.0, n_steps + 1)[:, None]
    path = quat_normalize((1.0 - s) * q0 + s * target)
    states = np.hstack((path, (1.0 - s) * omega0))
    return t_guess, states, np.zeros((n_steps, 3))


def _slew_problem(tensor: np.ndarray, q_cmd: np.ndarray, x0: np.ndarray, bounds: np.ndarray, guess: tuple) -> tuple:
    """The minimum-time problem, started at ``guess``: ``(opti, (t_f, states, torque))``."""
    t_guess, x_guess, u_guess = guess
    n_steps = u_guess.shape[0]
    step = _step(tensor, ca.SX.sym("h"), 1).map(n_steps)
    opti = ca.Opti()
    t_f, states, torque = opti.variable(), opti.variable(7, n_steps + 1), opti.variable(3, n_steps)
    opti.subject_to(states[:, 0] == x0)
    opti.subject_to(states[:, 1:] == step(states[:, :-1], torque, t_f / n_steps))
    opti.subject_to(ca.mtimes(ca.DM(quat_error_matrix(q_cmd)), states[0:4, -1])[0:3] == 0)  # q = ±q_cmd
    opti.subject_to(states[4:7, -1] == 0)
    opti.subject_to(opti.bounded(-np.tile(bounds, n_steps), ca.vec(torque), np.tile(bounds, n_steps)))
    opti.subject_to(t_f >= 1e-3 * t_guess)
    opti.minimize(t_f)
    opti.set_initial(t_f, t_guess)
    opti.set_initial(states, x_guess.T)
    opti.set_initial(torque, u_guess.T)
    return opti, (t_f, states, torque)


def time_optimal_trajectory(
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    q0: ArrayLike,
    omega0: ArrayLike,
    torque_max: float | ArrayLike,
    *,
    n_steps: int = 40,
    max_iter: int = 1000,
    tol: float = 1e-10,
) -> OptimalTrajectories:
    """The minimum-time slew from one start to rest at ``q_cmd``, torque bounded per axis.

    ``min t_f`` over ``t_f`` and ``n_steps`` piecewise-constant torques held over ``t_f / n_steps``
    each, subject to the engine's RK4 step between the nodes, ``|τ_i| <= M_i`` and the end
    conditions ``q_e(t_f) = 0`` (vector part: either sign of ``q_cmd``) and ``ω(t_f) = 0``. For a
    rest-to-rest rotation by θ about a principal axis with only that axis actuated the answer is
    bang-bang, switching at ``t_f / 2`` with ``t_f = 2 √(θ J / M)``; with all three axes
    actuated it can be faster (the eigen-axis rotation is not time-optimal in general: Bilimoria
    and Wie 1993, J. Guid. Control Dyn. 16(3)).

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        Principal moments or tensor, kg·m².
    q_cmd, q0 : array_like, shape (4,)
        Commanded and initial attitudes (unit quaternions, scalar last).
    omega0 : array_like, shape (3,)
        Initial body rate, rad/s.
    torque_max : float or array_like, shape (3,)
        Torque bound, N·m: one for all axes, or one per axis (0: an axis without actuator).
    n_steps : int, keyword-only
        Torque intervals (even, so that a bang-bang switch at half time is on the grid).
    max_iter, tol : int and float, keyword-only
        IPOPT's iteration limit and tolerance.

    Returns
    -------
    OptimalTrajectories
        One start; ``time[-1]`` (= ``objective[0]``) is the minimum time, s; ``fuel_weight`` 0.
    """
    t0 = time.perf_counter()
    bounds = _axis_bounds(torque_max)
    tensor, command, q_start, w_start, _, _, _, iterations = _checked_inputs(
        inertia, q_cmd, q0, omega0, float(bounds.max()), 1.0, 1.0, max_iter
    )
    if q_start.shape[0] != 1:
        raise ShapeError(f"Expected one start (`q0` of shape (4,)), got {q_start.shape[0]}.")
    n_steps = positive_int(n_steps, "n_steps")
    guess = _slew_guess(tensor, command, q_start[0], w_start[0], bounds, n_steps)
    opti, variables = _slew_problem(tensor, command, np.hstack((q_start[0], w_start[0])), bounds, guess)
    opti.solver("ipopt", _SOLVER, _ipopt_options(iterations, positive_float(tol, "tol")))
    (t_opt, x, u), status, success, count, seconds = _run_ipopt(opti, variables)
    times = np.arange(n_steps + 1) * (float(t_opt[0, 0]) / n_steps)
    solution = (x.T, u.T, status, success, count, seconds)
    return _assemble([solution], times, command, bounds, 0.0, np.array([times[-1]]), t0)
