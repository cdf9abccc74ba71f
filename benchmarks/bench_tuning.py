"""``tune_pid`` on the paper's problem: 15 initial conditions, 20 s at 0.01 s (2000 steps each).

Measures build time, solve time and IPOPT iterations for the structures of ``tune_pid``: the
paper's PID (K_p, K_d, K_q), the full PID (with K_ω) and the PD, with casadi's JIT (default)
and, for the PD, without; ``source`` says where the answer came from (IPOPT's last point, its
best feasible iterate, or the feasible start).
Usage: ``python benchmarks/bench_tuning.py [--write]``.
"""

from __future__ import annotations

import argparse
import time

from _common import machine, write_section

from adcs_toolbox.design import closed_loop_cost, training_conditions, tune_pid
from adcs_toolbox.experiments import Scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    sc = Scenario()
    q0, w0 = training_conditions(15, seed=1)
    rows = []
    cases = (
        ("PID (paper: K_p, K_d, K_q), JIT", "paper", True),
        ("PID (full, with K_ω), JIT", "full", True),
        ("PD, JIT", "pd", True),
        ("PD, no JIT", "pd", False),
    )
    for label, structure, jit in cases:
        start = time.perf_counter()
        r = tune_pid(sc.inertia_kgm2, sc.q_cmd, q0, w0, sc.torque_max_nm, structure=structure, jit=jit)
        total = time.perf_counter() - start
        engine = closed_loop_cost(r.gains, sc.inertia_kgm2, sc.q_cmd, q0, w0, sc.torque_max_nm)
        rows.append(
            f"| {label} | {r.build_time_s:.2f} | {r.solve_time_s:.2f} | {total:.2f} | {r.iterations} | "
            f"{r.status} | {r.source} | {r.cost:.4f} | {engine['J_mean']:.4f} | {engine['peak_torque_nm'].max():.4f} |"
        )
    table = "\n".join(
        [
            "## tune_pid: 15 initial conditions x 20 s at 0.01 s, single shooting, IPOPT (L-BFGS Hessian)",
            "",
            f"Machine: {machine()}. One run of `python benchmarks/bench_tuning.py --write`.",
            "",
            "| problem | build [s] | solve [s] | total [s] | iterations | status | source | predicted J | engine J "
            "| peak |M| [N·m] |",
            "|---|---|---|---|---|---|---|---|---|---|",
            *rows,
            "",
            "Predicted J is casadi's model at the optimum; engine J is the batched simulator on the same runs "
            "(same discretisation, so they agree to rounding). Target (issue 5): under 30 s. The torque limit is "
            f"{sc.torque_max_nm} N·m.",
        ]
    )
    print(table)
    if args.write:
        write_section("tuning", table)


if __name__ == "__main__":
    main()
