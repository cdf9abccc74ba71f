"""Optimal PID tuning with casadi + IPOPT (the paper's §3.4, Eq. 9–12).

The gains are the decision variables. The nonlinear closed loop — Euler's equations,
quaternion kinematics, the PID with its two integrators, torque held over each step —
is discretised exactly as the simulation engine does it (RK4 at the controller sample
time, quaternion renormalised after each step, forward-Euler integrators) and unrolled
symbolically by **single shooting**: one casadi step function, ``mapaccum`` over the
steps and ``map`` over the initial conditions, so the expression graph stays the size of
one step. Multiple shooting would add 13 states per step and initial condition (390 000
variables for 15 runs of 2000 steps) for a 12-variable problem; single shooting builds in
well under a second.

Cost (Eq. 11): ``J = Σ_runs Σ_k (Σ|ω_i| + Σ|q_e,i|) dt`` with ``|x|`` smoothed as
``√(x² + ε²)`` (ε = 1e-4: differentiable for IPOPT, biased by at most 6 ε t_f per run; the
result reports the exact-|x| cost too). Slack variables would make |x| exact but need one
per term and step — 180 000 of them.

Torque limit (Eq. 12): one constraint, the conservative smooth maximum
``(1/β) log Σ_{run, axis, k} exp(β (|M_k| / M_max - 1)) <= 0`` with β = 400. Because
log-sum-exp bounds the maximum from above, ``|M_k| <= M_max`` then holds at *every* step of
every run, at the price of at most ``log(3 n N)/β`` of the limit (2.8 % for 15 runs of 2000
steps; in practice less, as only a few samples are near the peak). One scalar constraint
keeps its Jacobian to one reverse sweep.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from tqdm.auto import tqdm

from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.attitude import as_unit_quat, quat_error_matrix
from adcs_toolbox.core.validation import as_vector_batch, positive_float, positive_int, time_grid
from adcs_toolbox.design.linear import pole_placement_gains
from adcs_toolbox.dynamics.inertia import inertia_matrix
from adcs_toolbox.errors import InputTypeError, TuningError

__all__ = ["TuningResult", "tune_pid", "limit_clause"]

_BETA = 400.0


@dataclass(frozen=True)
class TuningResult:
    """What :func:`tune_pid` found.

    Attributes
    ----------
    gains : PIDGains
        Optimal gains.
    cost : float
        Predicted mean Eq. 11 cost per initial condition with exact ``|x|`` (the casadi
        model evaluated at the optimum), rad·s + s.
    cost_smoothed : float
        The objective IPOPT minimised (smoothed ``|x|``), per initial condition.
    initial_gains : PIDGains
        The starting point (pole placement unless given).
    initial_cost : float
        Predicted mean cost of the starting point.
    peak_torque_nm : numpy.ndarray, shape (n, 3)
        Predicted largest ``|M_c|`` per run and axis.
    success : bool
        IPOPT reported success.
    status, message : str
        IPOPT's return status, and a one-line summary.
    iterations : int
        IPOPT iterations.
    build_time_s, solve_time_s : float
        Wall time to build the symbolic problem and to solve it.
    """

    gains: PIDGains
    cost: float
    cost_smoothed: float
    initial_gains: PIDGains
    initial_cost: float
    peak_torque_nm: np.ndarray
    success: bool
    status: str
    message: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    stats: dict = field(default_factory=dict, repr=False)


def _step_function(inertia: np.ndarray, q_cmd: np.ndarray, dt: float, eps: float) -> ca.Function:
    """One controller sample: state [q, ω, ∫q_e, ∫ω] (13), gains (12) -> next state, cost terms, |M|."""
    x = ca.MX.sym("x", 13)
    p = ca.MX.sym("p", 12)
    kp, kd, kq, kw = p[0:3], p[3:6], p[6:9], p[9:12]
    tensor = ca.DM(inertia)
    inverse = ca.DM(np.linalg.inv(inertia))
    e_matrix = ca.DM(quat_error_matrix(q_cmd))
    q, w, iq, iw = x[0:4], x[4:7], x[7:10], x[10:13]
    err = ca.mtimes(e_matrix, q)
    q_e = err[0:3] * ca.sign(err[3])  # shorter rotation
    m = -(kp * q_e + kd * w + kq * iq + kw * iw)

    def f(qq, ww):
        qv, q4 = qq[0:3], qq[3]
        dq = ca.vertcat(0.5 * (q4 * ww + ca.cross(qv, ww)), -0.5 * ca.dot(qv, ww))
        dw = ca.mtimes(inverse, m - ca.cross(ww, ca.mtimes(tensor, ww)))
        return dq, dw

    k1q, k1w = f(q, w)
    k2q, k2w = f(q + 0.5 * dt * k1q, w + 0.5 * dt * k1w)
    k3q, k3w = f(q + 0.5 * dt * k2q, w + 0.5 * dt * k2w)
    k4q, k4w = f(q + dt * k3q, w + dt * k3w)
    q_next = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
    q_next = q_next / ca.norm_2(q_next)
    w_next = w + dt / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    x_next = ca.vertcat(q_next, w_next, iq + dt * q_e, iw + dt * w)
    smooth = ca.sum1(ca.sqrt(w * w + eps**2)) + ca.sum1(ca.sqrt(q_e * q_e + eps**2))
    exact = ca.sum1(ca.fabs(w)) + ca.sum1(ca.fabs(q_e))
    return ca.Function("pid_step", [x, p], [x_next, dt * smooth, dt * exact, ca.sqrt(m * m + 1e-12)])


@dataclass(frozen=True)
class _Problem:
    """The symbolic tuning problem: the Opti stack, its decision variable and evaluators."""

    opti: ca.Opti
    gains: ca.MX
    limit: ca.MX
    evaluate: ca.Function  # gains -> (smoothed J, exact J, per-run-axis limit values)
    peak: ca.Function  # (x0, gains) -> peak |M| per axis, mapped over the runs
    x0_all: ca.DM  # initial states, (13, n)


def _checked_inputs(inertia, q_cmd, q0, omega0, torque_max, t_final, dt, max_iter) -> tuple:
    """Validated ``(tensor (3, 3), q_cmd (4,), q0 (n, 4), omega0 (n, 3), torque_max, dt, n_steps, max_iter)``."""
    tensor = inertia_matrix(inertia)
    if tensor.shape[0] != 1:
        raise InputTypeError("Expected one nominal `inertia` for tuning, got per-run inertias.")
    q_cmd = as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]
    q0 = as_unit_quat(as_vector_batch(q0, "q0", 4), "q0")
    omega0 = as_vector_batch(omega0, "omega0", 3)
    if q0.shape[0] != omega0.shape[0]:
        raise InputTypeError(f"Expected as many `q0` as `omega0` rows, got {q0.shape[0]} and {omega0.shape[0]}.")
    torque_max = positive_float(torque_max, "torque_max")
    _, dt, n_steps = time_grid(t_final, dt)
    return tensor[0], q_cmd, q0, omega0, torque_max, dt, n_steps, positive_int(max_iter, "max_iter")


def _build_problem(tensor, q_cmd, q0, omega0, torque_max, dt, n_steps, smoothing, integral) -> _Problem:
    """Single shooting over every run: the objective (Eq. 11) and the one torque constraint (Eq. 12)."""
    n_runs = q0.shape[0]
    step = _step_function(tensor, q_cmd, dt, positive_float(smoothing, "smoothing")).expand()  # SX: 4x faster
    trajectory = step.mapaccum("trajectory", n_steps)
    x0 = ca.MX.sym("x0", 13)
    p = ca.MX.sym("p", 12)
    _, smooth, exact, m = trajectory(x0, p)
    z = _BETA * (m / torque_max - 1.0)
    top = ca.vertcat(*[ca.mmax(z[i, :]) for i in range(3)])
    lse = (top + ca.log(ca.sum2(ca.exp(z - ca.repmat(top, 1, n_steps))))) / _BETA  # overflow-free log-sum-exp
    run = ca.Function("run", [x0, p], [ca.sum2(smooth), ca.sum2(exact), lse, ca.mmax(m) * ca.DM.ones(1)])
    runs = run.map(n_runs, "serial")
    x0_all = ca.DM(np.hstack((q0, omega0, np.zeros((n_runs, 6)))).T)

    opti = ca.Opti()
    gains = opti.variable(12)
    j_smooth, j_exact, limit, _ = runs(x0_all, gains)
    opti.minimize(ca.sum2(j_smooth) / n_runs)
    # one scalar constraint: log-sum-exp over runs and axes of the per-run-axis values, so the
    # constraint Jacobian is one reverse sweep instead of 3 n forward ones
    flat = ca.vec(limit)
    peak = ca.mmax(flat)
    opti.subject_to(peak + ca.log(ca.sum1(ca.exp(_BETA * (flat - peak)))) / _BETA <= 0)
    opti.subject_to(gains >= 0)
    opti.subject_to(gains <= 1e3)
    if not integral:
        opti.subject_to(gains[6:12] == 0)
    evaluate = ca.Function("evaluate", [gains], [ca.sum2(j_smooth) / n_runs, ca.sum2(j_exact) / n_runs, limit])
    peak_fn = ca.Function("peak", [x0, p], [ca.mmax(m[0, :]), ca.mmax(m[1, :]), ca.mmax(m[2, :])]).map(n_runs)
    return _Problem(opti, gains, limit, evaluate, peak_fn, x0_all)


def _ipopt_options(max_iter: int, tol: float) -> dict:
    """IPOPT settings: quasi-Newton Hessian, quiet, and an acceptable-level stop.

    With the limited-memory Hessian IPOPT can stall short of ``tol`` on the flat valley
    along the active torque limit, so a point stable to 1e-6 in the cost for 10 iterations
    is accepted ("Solved_To_Acceptable_Level", reported as success).
    """
    return {
        "hessian_approximation": "limited-memory",
        "max_iter": max_iter,
        "tol": tol,
        "print_level": 0,
        "sb": "yes",
        "mu_strategy": "adaptive",
        "acceptable_tol": 1e-4,
        "acceptable_iter": 10,
        "acceptable_obj_change_tol": 1e-6,
    }


@contextlib.contextmanager
def _working_directory(path: str) -> Iterator[None]:
    """Run the body with ``path`` as the working directory (``contextlib.chdir`` of Python 3.11).

    The working directory is per process: tuning is not meant to run in several threads of one process.
    """
    previous = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)


def _solve(problem: _Problem, ipopt: dict, jit: bool) -> tuple:
    """Run IPOPT; ``(gains found, solver statistics)``, also when it stops without success.

    casadi's JIT writes its ``jit_tmp*.c`` source and the compiled objects into the
    working directory, so the solve runs inside a fresh temporary directory, removed with
    everything in it afterwards (the loaded library stays mapped). Without a working C
    compiler the problem is interpreted instead.
    """
    opti = problem.opti
    # the files stay until the directory goes (casadi would remove them when the solver is freed, later)
    compiled: dict[str, Any] = {
        "jit": True,
        "jit_cleanup": False,
        "compiler": "shell",
        "jit_options": {"flags": ["-O2"], "verbose": False, "cleanup": False},
    }
    jit_dir = tempfile.TemporaryDirectory(prefix="adcs_toolbox_jit_", ignore_cleanup_errors=True)
    with jit_dir as tmp, _working_directory(tmp):
        options: dict[str, Any] = {"print_time": False, **(compiled if jit else {})}
        opti.solver("ipopt", options, ipopt)
        try:
            try:
                sol = opti.solve()
            except RuntimeError as exc:
                if not jit or "compil" not in str(exc).lower():
                    raise
                opti.solver("ipopt", {"print_time": False}, ipopt)  # no working C compiler: interpret
                sol = opti.solve()
            values, stats = sol.value(problem.gains), sol.stats()
            del sol
        except RuntimeError:
            values, stats = opti.debug.value(problem.gains), opti.stats()
    return values, stats


def _initial_vector(initial: PIDGains, integral: bool) -> np.ndarray:
    """The starting point as the 12 decision variables ``[K_p, K_d, K_q, K_ω]``."""
    if not isinstance(initial, PIDGains):
        raise InputTypeError(f"Expected `initial` to be PIDGains, got {type(initial).__name__}.")
    return np.concatenate(
        (initial.kp, initial.kd, initial.kq if integral else np.zeros(3), initial.kw if integral else np.zeros(3))
    )


def _result(
    problem: _Problem, values, stats: dict, p_init: np.ndarray, initial: PIDGains, torque_max: float, times: tuple
) -> TuningResult:
    """Evaluate the found gains in the casadi model and assemble the :class:`TuningResult`."""
    status = str(stats.get("return_status", "unknown"))
    values = np.maximum(np.asarray(values, dtype=float).reshape(-1), 0.0)
    smooth_cost, exact_cost, _ = problem.evaluate(values)
    peaks = np.hstack([np.asarray(v).reshape(-1, 1) for v in problem.peak(problem.x0_all, values)])
    init_cost = float(problem.evaluate(p_init)[1])
    message = (
        f"IPOPT {status} after {stats.get('iter_count', 0)} iterations: J = {float(exact_cost):.4f} per run "
        f"(start {init_cost:.4f}), {limit_clause(peaks.max(), torque_max)}"
    )
    return TuningResult(
        gains=PIDGains(kp=values[0:3], kd=values[3:6], kq=values[6:9], kw=values[9:12]),
        cost=float(exact_cost),
        cost_smoothed=float(smooth_cost),
        initial_gains=initial,
        initial_cost=init_cost,
        peak_torque_nm=peaks,
        success=bool(stats.get("success", False)),
        status=status,
        message=message,
        iterations=int(stats.get("iter_count", 0)),
        build_time_s=times[0],
        solve_time_s=times[1],
        stats={k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool))},
    )


def _progress_bar(opti: ca.Opti, max_iter: int, progress: bool) -> tqdm:
    """A progress bar advanced by every IPOPT iteration (disabled unless ``progress``)."""
    bar = tqdm(total=max_iter, desc="tune_pid (IPOPT)", unit="it", disable=not progress, leave=False)
    opti.callback(lambda i: bar.update(1))
    return bar


def _usable(result: TuningResult, torque_max: float) -> bool:
    """Out of iterations at a feasible point better than the start: returned, not raised."""
    return (
        result.status == "Maximum_Iterations_Exceeded"
        and result.cost <= result.initial_cost
        and result.peak_torque_nm.max() <= torque_max * (1 + 1e-6)
    )


def tune_pid(
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    q0: ArrayLike,
    omega0: ArrayLike,
    torque_max: float,
    *,
    t_final: float = 20.0,
    dt: float = 0.01,
    initial: PIDGains | None = None,
    integral: bool = True,
    max_iter: int = 300,
    tol: float = 1e-6,
    smoothing: float = 1e-4,
    jit: bool = True,
    progress: bool = False,
    raise_on_failure: bool = True,
) -> TuningResult:
    """Minimise Eq. 11 over the PID gains subject to Eq. 12, over several initial conditions at once.

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        The (nominal) inertia, kg·m².
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last).
    q0, omega0 : array_like, shape (n, 4) and (n, 3)
        Initial attitudes (unit quaternions) and rates (rad/s) of the runs optimised together.
    torque_max : float
        ``M_c,max`` per axis, N·m.
    t_final, dt : float, keyword-only
        Horizon and controller sample time, s (the engine's step).
    initial : PIDGains, optional
        Starting gains; default the pole-placement PD with ω_n = 0.5 rad/s, ζ = 0.9 scaled
        down until it respects the limit on these runs.
    integral : bool, keyword-only
        Tune ``K_q`` and ``K_ω`` too (default); if false they are fixed at 0 (a PD).
    max_iter : int, keyword-only
        IPOPT iteration limit.
    tol : float, keyword-only
        IPOPT convergence tolerance (on the cost, rad·s + s).
    smoothing : float, keyword-only
        ε of the smoothed absolute value (rad/s for rates, dimensionless for ``q_e``).
    jit : bool, keyword-only
        Compile the problem's functions to C with the system compiler (casadi's JIT,
        ``gcc -O2``, in a temporary directory): about 10x faster evaluations for ~2 s of
        compiling. Falls back to casadi's virtual machine when no compiler works.
    progress : bool, keyword-only
        Show a progress bar over IPOPT iterations.
    raise_on_failure : bool, keyword-only
        Raise :class:`TuningError` when IPOPT fails (default) — except when it only ran out
        of iterations at a feasible point better than the start, which is returned with
        ``success=False`` and its status; with false, every outcome is returned.

    Returns
    -------
    TuningResult
        The gains, predicted costs (rad·s + s), peak torques (N·m) and solver report.
    """
    tensor, q_cmd, q0, omega0, torque_max, dt, n_steps, max_iter = _checked_inputs(
        inertia, q_cmd, q0, omega0, torque_max, t_final, dt, max_iter
    )
    start = time.perf_counter()
    problem = _build_problem(tensor, q_cmd, q0, omega0, torque_max, dt, n_steps, smoothing, integral)
    if initial is None:
        initial = _feasible_start(tensor, torque_max, lambda g: np.asarray(problem.evaluate(g)[2]).max())
    p_init = _initial_vector(initial, integral)
    problem.opti.set_initial(problem.gains, p_init)
    bar = _progress_bar(problem.opti, max_iter, progress)
    build_time = time.perf_counter() - start

    start = time.perf_counter()
    try:
        values, stats = _solve(problem, _ipopt_options(max_iter, tol), jit)
    finally:
        bar.close()
    result = _result(problem, values, stats, p_init, initial, torque_max, (build_time, time.perf_counter() - start))
    if not result.success and raise_on_failure and not _usable(result, torque_max):
        raise TuningError(f"PID tuning failed: {result.message}", result.status)
    return result


def limit_clause(peak: float, torque_max: float) -> str:
    """The peak torque against the limit, with the comparison that holds.

    Parameters
    ----------
    peak : float
        Largest ``|M_c|`` over the runs, axes and steps, N·m.
    torque_max : float
        The limit ``M_c,max``, N·m.

    Returns
    -------
    str
        ``"peak |M| = 0.2975 N·m <= 0.3 N·m (within the limit)"`` or
        ``"peak |M| = 0.3494 N·m > 0.3 N·m (limit broken)"``.
    """
    if peak <= torque_max:
        return f"peak |M| = {peak:.4f} N·m <= {torque_max} N·m (within the limit)"
    return f"peak |M| = {peak:.4f} N·m > {torque_max} N·m (limit broken)"


def _feasible_start(tensor: np.ndarray, torque_max: float, worst_limit) -> PIDGains:
    """Pole placement (ω_n = 0.5 rad/s, ζ = 0.9) scaled by halves until the limit holds."""
    base = pole_placement_gains(np.diag(tensor), 0.5, 0.9)
    scale = 1.0
    for _ in range(30):
        g = np.concatenate((scale * base.kp, scale * base.kd, np.zeros(6)))
        if worst_limit(g) <= 0:
            return PIDGains(kp=g[0:3], kd=g[3:6])
        scale *= 0.7
    raise TuningError(
        "No feasible starting gains: the torque limit is too small for these initial conditions.", "infeasible_start"
    )
