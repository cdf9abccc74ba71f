"""The optimal-control teacher: wall time per start of 20 s problems at dt 0.1 and 0.05 s, 1 and 2 processes.

Each case runs in a fresh interpreter (spawned), so the once-per-process problem build is
counted in every case as it would be in a new reproduction step. The starts are the
tuning's ``training_conditions(n, seed=1)`` plus the Table 2 case, on the default scenario
(Table 1 inertia, ``M_max`` = 0.3 N·m, command 5°, 0°, 0°), λ = 0.5. The optimal torques are
then replayed in the engine at 0.01 s and their Eq. 11 cost and fuel compared with the
saturated PD (ω_n = 0.7 rad/s, ζ = 0.9) flown at 0.01 s from the same starts; and the
receding-horizon labels (:func:`optimal_action`, 10 s at 0.1 s) are timed per state.
Usage: ``python benchmarks/bench_optimal_control.py [--starts N] [--write]``.
"""

from __future__ import annotations

import argparse
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from _common import machine, write_section

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import quat_error
from adcs_toolbox.design import optimal_action, optimal_trajectories, training_conditions
from adcs_toolbox.design.cost import eq11_cost
from adcs_toolbox.dynamics import RigidBody, propagate
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.sim import Diagram, simulate

FUEL_WEIGHT = 0.5
ENGINE_DT = 0.01  # s


def _starts(n: int) -> tuple:
    sc = Scenario()
    q0, w0 = training_conditions(n, seed=1)
    return np.vstack((q0, sc.q0)), np.vstack((w0, sc.omega0_radps))


def _case(n: int, dt: float, processes: int) -> dict:
    """One timed call in this (fresh) process, and the engine's measure of its answer."""
    sc = Scenario()
    q0, w0 = _starts(n)
    start = time.perf_counter()
    traj = optimal_trajectories(
        sc.inertia_kgm2,
        sc.q_cmd,
        q0,
        w0,
        sc.torque_max_nm,
        fuel_weight=FUEL_WEIGHT,
        dt=dt,
        processes=processes,
        progress=False,
    )
    wall = time.perf_counter() - start
    ratio = int(round(dt / ENGINE_DT))
    held = np.repeat(traj.torque, ratio, axis=1)
    res = propagate(
        sc.inertia_kgm2,
        q0,
        w0,
        sc.t_final_s,
        ENGINE_DT,
        lambda t, q, w: held[:, min(int(round(t / ENGINE_DT)), held.shape[1] - 1)],
    )
    q, w = res.signals["q"], res.signals["omega"]
    engine_j = eq11_cost(w, quat_error(q, sc.q_cmd)[..., :3], ENGINE_DT)
    return {
        "wall": wall,
        "solve": np.median(traj.solve_time_s),
        "iterations": int(np.median(traj.iterations)),
        "success": int(traj.success.sum()),
        "n": q0.shape[0],
        "J": float(traj.cost.mean()),
        "fuel": float(traj.fuel.mean()),
        "engine_J": float(engine_j.mean()),
        "engine_J_table2": float(engine_j[-1]),
        "fuel_table2": float(traj.fuel[-1]),
        "peak": float(np.abs(traj.torque).max()),
    }


def _pd(n: int) -> dict:
    """The saturated PD at the engine step from the same starts."""
    sc = Scenario()
    q0, w0 = _starts(n)
    gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta)
    diagram = Diagram([RigidBody(sc.inertia_kgm2, q0, w0), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)])
    res = simulate(diagram, sc.t_final_s, ENGINE_DT, batch=q0.shape[0], log=["omega", "q_error", "torque"])
    j = eq11_cost(res.signals["omega"], res.signals["q_error"], ENGINE_DT)
    fuel = np.abs(res.signals["torque"][:, :-1]).sum(axis=(1, 2)) * ENGINE_DT
    return {"J": float(j.mean()), "fuel": float(fuel.mean()), "J_table2": float(j[-1]), "fuel_table2": float(fuel[-1])}


def _labels(n: int) -> float:
    """Wall time per receding-horizon label (10 s at 0.1 s), states taken 2 s into the PD flights."""
    sc = Scenario()
    q0, w0 = _starts(n)
    gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta)
    diagram = Diagram([RigidBody(sc.inertia_kgm2, q0, w0), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)])
    res = simulate(diagram, 2.0, ENGINE_DT, batch=q0.shape[0], log=["q", "omega"])
    start = time.perf_counter()
    optimal_action(
        res.signals["q"][:, -1],
        res.signals["omega"][:, -1],
        sc.inertia_kgm2,
        sc.q_cmd,
        sc.torque_max_nm,
        progress=False,
    )
    return (time.perf_counter() - start) / q0.shape[0]


def _fresh(func, *args):
    """``func(*args)`` in a new interpreter (nothing built or cached before)."""
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(func, *args).result()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=20, help="training starts (the Table 2 case is added)")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    pd = _pd(args.starts)
    rows = []
    for dt in (0.1, 0.05):
        for processes in (1, 2):
            r = _fresh(_case, args.starts, dt, processes)
            rows.append(
                f"| {dt} | {processes} | {r['wall']:.1f} | {r['wall'] / r['n']:.2f} | {r['solve']:.2f} | "
                f"{r['iterations']} | {r['success']}/{r['n']} | {r['J']:.4f} | {r['engine_J']:.4f} | {r['fuel']:.4f} | "
                f"{r['engine_J_table2']:.4f} | {r['fuel_table2']:.4f} | {r['peak']:.4f} |"
            )
            print(rows[-1], flush=True)
    per_label = _fresh(_labels, args.starts)
    table = "\n".join(
        [
            f"## optimal_trajectories: {args.starts} + 1 starts x 20 s, multiple shooting, IPOPT (exact Hessian)",
            "",
            f"Machine: {machine()}. One run of `python benchmarks/bench_optimal_control.py`, each case in a fresh "
            "interpreter (the problem build counted).",
            "",
            "| dt [s] | processes | wall [s] | wall per start [s] | median solve [s] | median iterations | success "
            "| J (OCP grid) | J (engine 0.01 s) | fuel [N·m·s] | Table 2 J (engine) | Table 2 fuel | peak |τ| [N·m] |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
            *rows,
            "",
            f"Saturated PD (ω_n = 0.7 rad/s, ζ = 0.9) at 0.01 s from the same starts: J = {pd['J']:.4f}, fuel = "
            f"{pd['fuel']:.4f} N·m·s (Table 2: J = {pd['J_table2']:.4f}, fuel = {pd['fuel_table2']:.4f}). "
            f"λ = {FUEL_WEIGHT}. Receding-horizon label (`optimal_action`, 10 s at 0.1 s, 1 process): "
            f"{per_label:.2f} s per state.",
        ]
    )
    print(table)
    if args.write:
        write_section("optimal_control", table)


if __name__ == "__main__":
    main()
