"""``engine="auto"`` against both forced engines, B = 1 to 10 000, 20 s and 200 s (issue 31, item 3).

Two diagrams: the PD loop (``bench_compiled_engine``: RigidBody + QuaternionPID, per-run
initial attitudes) and the §5.3 study (``bench_study53``: PID on TRIAD + gyro, noisy sensors,
PWPF + thrusters, the study's dispersions), at 0.01 s. Each row: ``simulate`` with
``engine="compiled"``, ``"python"`` and ``"auto"``, interleaved call by call (the order rotated
each repeat), medians of ``--repeat`` (default 5) calls; the column "auto ran" lists the engines
auto's calls ran. Every row is warm: before the rows, one call of each engine compiles each
structure (or loads it from the disk cache) in this process — the cold case (a new process,
empty caches) is ``bench_cold_start.py``'s. Logging: every signal at every step when the logs
stay under 256 MB, else the first and last sample only (``log_every`` = all steps); the row says.
The compiled loop draws its noise ahead a chunk of runs at a time (at most 512 MiB
of it), so every row runs both engines. ``--max-run-steps`` skips rows of more run-steps (B x N) than
given, to fit a loaded machine; the table says which were skipped.

Usage: ``python benchmarks/bench_auto.py [--repeat N] [--max-run-steps M] [--write]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import bench_compiled_engine as pd_bench
import bench_study53 as study_bench
from _common import machine, write_section

from adcs_toolbox.core._tiered import compiling
from adcs_toolbox.experiments.jobs.montecarlo import paper_study
from adcs_toolbox.sim import simulate

BATCHES = (1, 10, 100, 1_000, 10_000)
HORIZONS = (20.0, 200.0)
DT = 0.01
LOG_LIMIT_BYTES = 256 * 2**20
ENGINES = ("compiled", "python", "auto")


class System:
    """A diagram factory and its ``simulate`` options."""

    def __init__(self, name: str, t_final: float) -> None:
        self.name = name
        if name == "PD loop":
            self.study = None
            self.floats_per_step = 10  # q, ω, torque
        else:  # the environment's table spans the scenario's duration
            scenario = replace(study_bench.SC, t_final_s=t_final)
            self.study = paper_study("PID", scenario, study_bench.GAINS, modulator=True)
            self.floats_per_step = 7  # the study's log: q and the PID torque

    def diagram(self, batch: int):
        if self.study is None:
            return pd_bench.diagram(*pd_bench.initial(batch))
        return study_bench.study_diagram(self.study, batch)

    def options(self, batch: int, n_steps: int) -> dict:
        every = 1 if batch * (n_steps + 1) * self.floats_per_step * 8 <= LOG_LIMIT_BYTES else n_steps
        if self.study is None:
            return dict(batch=batch, log=pd_bench.LOGGED, log_every=every)
        study = self.study
        return dict(batch=batch, seed=study.seed, on_nonfinite="mark", log=study.log, log_every=every)


def row(system: System, t_final: float, batch: int, repeat: int) -> dict:
    """Medians (s) of the three engines on one row, and the engines auto ran."""
    n_steps = int(round(t_final / DT))
    diagram = system.diagram(batch)
    options = system.options(batch, n_steps)
    engines = list(ENGINES)
    skipped: dict = {}
    times: dict = {engine: [] for engine in engines}
    ran = []
    for r in range(repeat):
        for engine in engines[r % len(engines) :] + engines[: r % len(engines)]:
            start = time.perf_counter()
            result = simulate(diagram, t_final, DT, engine=engine, **options)
            times[engine].append(time.perf_counter() - start)
            if engine == "auto":
                ran.append(result.engine.split(" ")[0])
    out = {engine: statistics.median(values) for engine, values in times.items()}
    return {
        **out,
        "ran": ran,
        "skipped": skipped,
        "logging": "every step" if options["log_every"] == 1 else "first and last sample",
    }


def warm_up(system: System) -> None:
    """Compile (or load) every structure of the rows on both engines in this process, and the Python loop's kernels
    (which would otherwise run interpreted in the timed calls until compiling them pays)."""
    for batch in sorted({min(b, 2) for b in BATCHES}):  # B = 1 and B > 1 are two structures (per-run tables)
        diagram = system.diagram(batch)
        for engine in ENGINES:
            with compiling():
                simulate(diagram, 0.1, DT, engine=engine, **system.options(batch, 10))


def measure(repeat: int, max_run_steps: float) -> list:
    rows = []
    for name in ("PD loop", "§5.3 study"):
        for t_final in HORIZONS:
            system = System(name, t_final)
            warm_up(system)
            for batch in BATCHES:
                n_steps = int(round(t_final / DT))
                if batch * n_steps > max_run_steps:
                    rows.append({"system": name, "t_final": t_final, "batch": batch, "skipped_row": True})
                    continue
                found = row(system, t_final, batch, repeat)
                found.update(system=name, t_final=t_final, batch=batch)
                rows.append(found)
                print(_line(found), flush=True)
    return rows


def _ms(value: float) -> str:
    return "—" if value is None or math.isnan(value) else f"{value * 1e3:.1f}"


def _line(found: dict) -> str:
    if found.get("skipped_row"):
        return f"| {found['system']} | {found['t_final']:g} | {found['batch']} | skipped (--max-run-steps) |||||||"
    fastest = min(found[e] for e in ("compiled", "python") if e in found)
    ran = ", ".join(f"{e} x{found['ran'].count(e)}" for e in sorted(set(found["ran"])))
    compiled = found.get("compiled", math.nan)
    note = found["skipped"].get("compiled", "")
    return (
        f"| {found['system']} | {found['t_final']:g} | {found['batch']} | {found['logging']} | "
        f"{_ms(compiled) if not note else note} | {_ms(found['python'])} | {_ms(found['auto'])} | {ran} | "
        f"{found['auto'] / fastest:.2f}x | warm (in memory) |"
    )


def table(rows: list, repeat: int, max_run_steps: float, note: str) -> str:
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True
    ).stdout.strip()
    cap = "" if math.isinf(max_run_steps) else f" Rows over {max_run_steps:.3g} run-steps were skipped."
    lines = [
        '## `engine="auto"` against both forced engines (issue 31)',
        "",
        f"Machine: {machine()}; commit {commit}. {note} Medians of {repeat} calls per engine, interleaved;"
        f" dt = 0.01 s; every row warm (each structure compiled in the process first).{cap}"
        " `python benchmarks/bench_auto.py`.",
        "",
        "| system | t_final [s] | B | logging | compiled [ms] | Python loop [ms] | auto [ms] | auto ran |"
        " auto / faster forced | caches |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_line(found) for found in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="calls per engine and row (default 5)")
    parser.add_argument("--max-run-steps", type=float, default=math.inf, help="skip rows of more B x N")
    parser.add_argument("--note", default="", help="a sentence on the machine's load, put in the section")
    parser.add_argument("--write", action="store_true", help="record the table in benchmarks/RESULTS.md")
    args = parser.parse_args()
    text = table(measure(args.repeat, args.max_run_steps), args.repeat, args.max_run_steps, args.note)
    print(text)
    if args.write:
        write_section("auto_engine", text)


if __name__ == "__main__":
    main()
