"""``tune_anfis_controller``: wall time per closed-loop tuning of the ANFIS controller, for a few sizes.

The initial model imitates a PD (ω_n = 0.7 rad/s, ζ = 0.9) from 30 training starts (seed 1):
fuzzy c-means rules, Gaussian memberships, 10 epochs. Each case tunes it on ``n`` starts
(seed 2) over 20 s, objective Eq. 11 + 0.5 fuel, a fixed IPOPT budget; then the initial and the
tuned model run in the engine (0.01 s) on the tuning starts and on 50 held-out starts (seed 99).
Columns: build, solve (JIT compile included), engine evaluation and total wall time; IPOPT
iterations and status; the objective per start in the casadi model and in the engine (the
model/engine mismatch), on the held-out starts, and the held-out fraction settled in the
0.1° band with its mean settling time. The PD teacher's held-out numbers are printed last.
Usage: ``python benchmarks/bench_anfis_tuning.py [--quick] [--write]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _common import machine, write_section

from adcs_toolbox.anfis import ANFISRegressor
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.controllers.anfis_controller import ANFISController, controller_features
from adcs_toolbox.design import anfis_closed_loop_cost, training_conditions, tune_anfis_controller
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.metrics import closed_loop_summary
from adcs_toolbox.sim import Diagram, simulate

FUEL_WEIGHT = 0.5


def _simulate(controller, sc: Scenario, q0: np.ndarray, w0: np.ndarray) -> dict:
    res = simulate(
        Diagram([RigidBody(sc.inertia_kgm2, q0, w0), controller]),
        20.0,
        0.01,
        batch=q0.shape[0],
        log=["q", "omega", "torque"],
    )
    return {"q": res.signals["q"], "omega": res.signals["omega"], "torque": res.signals["torque"], "time": res.time}


def initial_model(sc: Scenario, n_rules: int = 6, n_train: int = 30) -> ANFISRegressor:
    """An imitation fit of the PD on ``n_train`` starts (every 10th sample), ``n_rules`` rules."""
    q0, w0 = training_conditions(n_train, seed=1)
    pd = QuaternionPID(PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9), sc.q_cmd, sc.torque_max_nm)
    s = _simulate(pd, sc, q0, w0)
    x = controller_features(s["q"][:, ::10], s["omega"][:, ::10], sc.q_cmd).reshape(-1, 6)
    y = s["torque"][:, ::10].reshape(-1, 3)
    return ANFISRegressor(init="fcm", n_rules=n_rules, mf="gauss", epochs=10, random_state=0).fit(x, y)


def held_out(controller, sc: Scenario, q0: np.ndarray, w0: np.ndarray) -> tuple:
    """``(objective per start, fraction settled in the 0.1° band, mean settling time of those, s)``."""
    s = _simulate(controller, sc, q0, w0)
    summary = closed_loop_summary(s["q"], s["torque"], s["time"], sc.q_cmd)
    settle = summary["settling_band_s"].max(axis=1)
    settled = np.isfinite(settle)
    return settled.mean(), float(settle[settled].mean()) if settled.any() else float("inf")


def _case(model, sc, n_starts, held, parameters="consequents", dt=0.05, substeps=5, max_iter=150) -> str:
    q0, w0 = training_conditions(n_starts, seed=2)
    start = time.perf_counter()
    tuned, r = tune_anfis_controller(
        model,
        sc.inertia_kgm2,
        sc.q_cmd,
        q0,
        w0,
        sc.torque_max_nm,
        fuel_weight=FUEL_WEIGHT,
        dt=dt,
        substeps=substeps,
        parameters=parameters,
        max_iter=max_iter,
        progress=False,
    )
    total = time.perf_counter() - start
    hq, hw = held
    before, after = (
        anfis_closed_loop_cost(m, sc.inertia_kgm2, sc.q_cmd, hq, hw, sc.torque_max_nm, fuel_weight=FUEL_WEIGHT)
        for m in (model, tuned)
    )
    fraction, settle = held_out(ANFISController(tuned, sc.q_cmd, sc.torque_max_nm), sc, hq, hw)
    per_iteration = r.solve_time_s / max(r.iterations, 1)
    return (
        f"| {n_starts} | {model.n_rules_} | {parameters} ({r.n_parameters}) | {dt} x {substeps} | "
        f"{r.build_time_s:.2f} | {r.solve_time_s:.1f} | {r.engine_time_s:.1f} | {total:.1f} | "
        f"{r.iterations} ({per_iteration:.2f} s/it) | {r.status} | "
        f"{r.model_cost_initial:.4f} -> {r.model_cost_tuned:.4f} | {r.engine_cost_initial:.4f} -> "
        f"{r.engine_cost_tuned:.4f} | {before['J_mean']:.4f} -> {after['J_mean']:.4f} | "
        f"{100 * fraction:.0f} %, {settle:.1f} s |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="15 and 30 starts only, 50 iterations")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    sc = Scenario()
    models = {rules: initial_model(sc, rules) for rules in ((6,) if args.quick else (6, 12))}
    model = models[6]
    held = training_conditions(50, seed=99)
    budget = 50 if args.quick else 200
    cases = [{"n_starts": 15}, {"n_starts": 30}]
    if not args.quick:
        cases += [
            {"n_starts": 60},
            {"n_starts": 30, "parameters": "all"},
            {"n_starts": 30, "rules": 12},
            {"n_starts": 30, "dt": 0.01, "substeps": 1},
        ]
    rows = [_case(models[case.pop("rules", 6)], sc, held=held, max_iter=budget, **case) for case in cases]
    pd = QuaternionPID(PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9), sc.q_cmd, sc.torque_max_nm)
    initial_fraction, initial_settle = held_out(ANFISController(model, sc.q_cmd, sc.torque_max_nm), sc, *held)
    pd_fraction, pd_settle = held_out(pd, sc, *held)
    table = "\n".join(
        [
            f"## tune_anfis_controller: 20 s, Eq. 11 + {FUEL_WEIGHT} fuel, IPOPT (L-BFGS), {budget} iterations at most",
            "",
            f"Machine: {machine()}. One run of `python benchmarks/bench_anfis_tuning.py`.",
            "",
            "| starts | rules | tuned (variables) | model dt [s] x RK4 substeps | build [s] | solve [s] | engine [s] "
            "| total [s] | iterations | status | model J | engine J (tuning starts) | engine J (50 held out) "
            "| held out settled (0.1°), mean t_s |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
            *rows,
            "",
            f"Before tuning, held out: {100 * initial_fraction:.0f} % settled, mean {initial_settle:.1f} s. "
            f"The PD teacher, held out: {100 * pd_fraction:.0f} % settled, mean {pd_settle:.1f} s.",
        ]
    )
    print(table)
    if args.write:
        write_section("anfis_tuning", table)


if __name__ == "__main__":
    main()
