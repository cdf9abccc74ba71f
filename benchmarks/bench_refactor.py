"""This checkout against an earlier commit (default f67e61d, the main before issue 30's refactor), interleaved.

Issue 30's speed check: the core cases of ``bench_compiled_engine.py``, ``bench_study53.py`` and
``bench_closed_loop.py``, and the cold compile of a new structure, in both checkouts side by
side in one run. The earlier commit is checked out in a temporary git worktree outside the
repository; every measurement is a fresh subprocess with its checkout first on ``PYTHONPATH``
(the child checks which package it imported) and its own ``ADCS_TOOLBOX_ENGINE_CACHE`` and
``NUMBA_CACHE_DIR`` folders, the two checkouts alternating (earlier, this, earlier, this, ...).

Warm rows: each subprocess runs its case once untimed (kernels and loops compiled or loaded,
tables built; inside ``core._tiered.compiling()`` where it exists, so that no package kernel runs
interpreted in the timed calls: since issue 31 a kernel called from Python runs interpreted until
compiling or loading it pays, which the cold rows and ``bench_cold_start.py`` measure), then times
``1``–``5`` calls (more, up to 200, until they add up to 1 s) and reports their median; a row gives the median
over the rounds per checkout, the ratio of those medians (this / earlier) and the per-round
ratios (each within a pair of neighbouring processes). Cases:

* ``compiled_engine`` — the Table 2 PD loop (RigidBody + QuaternionPID, 20 s at 0.01 s) logging
  q, ω and the torque: B = 1 (diagram built in the call), B = 200, B = 10 000 (first and last
  sample only); ``engine="compiled"`` and ``engine="python"``;
* ``closed_loop`` — the same loop as ``bench_closed_loop.run_toolbox`` calls it (built in the
  call, every signal logged, the default ``engine="auto"``): B = 1 and 200;
* ``study53`` — the §5.3 study's diagram (PID on TRIAD + gyro, noisy sensors, PWPF +
  thrusters, the paper's dispersions), ``simulate`` as ``MonteCarlo`` calls it at B = 1 and
  200, and ``MonteCarlo.run`` of 10 000 runs in chunks of 500; both engines.

Cold rows: a new structure's first compile — a new process with empty engine and numba caches
running the README's ten-line closed loop, or the §5.3 study's sensor-fed diagram (10 runs,
20 s), with ``engine="compiled"`` and ``engine="python"``; the wall time of the whole process
(from outside) and of the first ``simulate`` call (inside), medians of ``--cold-repeat``.

Usage: ``python benchmarks/bench_refactor.py [--ref f67e61d] [--rounds 5] [--cold-repeat 5]
[--quick] [--write]`` (``--quick``: 3 rounds and 3 cold repeats).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import machine, write_section

ROOT = Path(__file__).resolve().parents[1]

# Runs inside the warm subprocess; only names both checkouts have.
WARM = r"""
import json, statistics, sys, time, warnings
warnings.simplefilter("ignore", DeprecationWarning)
from dataclasses import replace
import numpy as np
import adcs_toolbox
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.sim import Diagram, simulate

family, engine, batch, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
sc = Scenario()
gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta)
steps = int(round(20.0 / 0.01))
if family in ("compiled_engine", "closed_loop"):
    rng = np.random.default_rng(0)
    eul = np.deg2rad(rng.uniform(-15, 15, size=(batch, 3)))
    eul[0] = np.deg2rad(sc.euler0_deg)
    q0, w0 = euler321_to_quat(eul), np.tile(sc.omega0_radps, (batch, 1))

    def build():
        return Diagram([RigidBody(np.array(sc.inertia_kgm2), q0, w0), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)])

    if family == "closed_loop":
        def work():
            return simulate(build(), 20.0, 0.01, batch=batch)
    else:
        every = steps if batch == 10_000 else 1
        once = build()

        def work():
            d = build() if batch == 1 else once
            return simulate(d, 20.0, 0.01, batch=batch, log=["q", "omega", "torque"], log_every=every, engine=engine)
    warm = work
else:
    try:
        from adcs_toolbox.experiments.jobs.montecarlo import paper_study
    except ImportError:  # before issue 30
        from adcs_toolbox.experiments.montecarlo_job import paper_study
    study = replace(paper_study("PID", sc, gains, modulator=True), engine=engine)
    if batch == 10_000:
        def work():
            return study.run(batch, chunk_size=500, progress=False)

        def warm():
            return study.run(500, chunk_size=500, progress=False)
    else:
        runs = list(range(batch))
        diagram = study.build(study.sample(runs, BatchGenerator(study.seed, "monte_carlo.dispersions", runs)))

        def work():
            return simulate(
                diagram, study.t_final, study.dt, batch=batch, seed=study.seed, runs=runs, on_nonfinite="mark",
                log=study.log, log_every=study.log_every, engine=engine,
            )
        warm = work
try:  # the kernels compiled (or loaded) at their first call: warm means machine code, not kernels run interpreted
    from adcs_toolbox.core._tiered import compiling
except ImportError:  # before issue 31: they compiled at their first call anyway
    from contextlib import nullcontext as compiling
with compiling():
    first = warm()
ran = first.engine if hasattr(first, "engine") else ",".join(sorted(set(first.engines)))
times = []
while len(times) < repeat or (sum(times) < 1.0 and len(times) < 200):  # at least 1 s of calls where they are short
    start = time.perf_counter()
    work()
    times.append(time.perf_counter() - start)
print(json.dumps({"median": statistics.median(times), "engine": ran.split(" ")[0], "file": adcs_toolbox.__file__}))
"""

# The cold child: a file (numba caches only functions of a file), argv: structure, engine.
COLD = r"""
import json, sys, time, warnings
warnings.simplefilter("ignore", DeprecationWarning)
import numpy as np
import adcs_toolbox
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.sim import Diagram, simulate

structure, engine = sys.argv[1], sys.argv[2]
if structure == "readme":
    inertia = [1.5, 2.6, 3.0]  # kg·m², principal axes
    plant = RigidBody(inertia, q0=euler321_to_quat(np.deg2rad([10, 5, 10])), omega0=[0.0125, 0.05, 0.075])
    pd = QuaternionPID(
        PIDGains.from_natural_frequency(inertia, 0.7, 0.9), q_cmd=euler321_to_quat(np.deg2rad([5, 0, 0])),
        torque_max=0.3,
    )
    start = time.perf_counter()
    result = simulate(Diagram([plant, pd]), t_final=20.0, dt=0.01, batch=1, engine=engine)
else:
    from adcs_toolbox.core.rng import BatchGenerator
    from adcs_toolbox.experiments import Scenario
    try:
        from adcs_toolbox.experiments.jobs.montecarlo import paper_study
    except ImportError:  # before issue 30
        from adcs_toolbox.experiments.montecarlo_job import paper_study
    sc = Scenario()
    study = paper_study("PID", sc, PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta),
                        modulator=True)
    runs = list(range(10))
    start = time.perf_counter()
    diagram = study.build(study.sample(runs, BatchGenerator(study.seed, "monte_carlo.dispersions", runs)))
    result = simulate(diagram, study.t_final, study.dt, batch=10, seed=study.seed, runs=runs, on_nonfinite="mark",
                      log=study.log, log_every=study.log_every, engine=engine)
inside = time.perf_counter() - start
print(json.dumps({"inside": inside, "engine": result.engine.split(" ")[0], "file": adcs_toolbox.__file__}))
"""

WARM_CASES = [  # (family, engine, batch, timed calls per process)
    *[("compiled_engine", e, b, n) for b, n in ((1, 5), (200, 3), (10_000, 1)) for e in ("compiled", "python")],
    ("closed_loop", "auto", 1, 5),
    ("closed_loop", "auto", 200, 3),
    *[("study53", e, b, n) for b, n in ((1, 5), (200, 3), (10_000, 1)) for e in ("compiled", "python")],
]
COLD_CASES = [(s, e) for s in ("readme", "study") for e in ("compiled", "python")]
LABELS = {
    "compiled_engine": "Table 2 PD loop, logs q, ω, torque",
    "closed_loop": "closed loop as bench_closed_loop (every signal)",
    "study53": "§5.3 study",
    "readme": "README ten lines (B = 1, 20 s)",
    "study": "§5.3 study diagram (10 runs, 20 s)",
}


def _batch_label(family: str, batch: int) -> str:
    if family == "study53":
        return "MonteCarlo.run, 10 000 runs (chunks of 500)" if batch == 10_000 else f"simulate, B = {batch}"
    if family == "compiled_engine" and batch == 10_000:
        return "B = 10 000, first and last sample"
    return f"B = {batch}" + (", diagram built in the call" if batch == 1 or family == "closed_loop" else "")


def _child(tree: Path, caches: Path, args: list) -> tuple:
    """Run ``args`` in a fresh process with ``tree`` first on the path and its caches in ``caches``; (wall s, json)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.update(ADCS_TOOLBOX_ENGINE_CACHE=str(caches / "engine"), NUMBA_CACHE_DIR=str(caches / "numba"))
    start = time.perf_counter()
    out = subprocess.run([sys.executable, *args], cwd=tree, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if out.returncode:
        raise SystemExit(f"{args[1:]} failed in {tree}:\n{out.stderr[-3000:]}")
    said = json.loads(out.stdout.strip().splitlines()[-1])
    if not Path(said["file"]).resolve().is_relative_to(tree.resolve()):
        raise SystemExit(f"the child meant for {tree} imported {said['file']}")
    return wall, said


def warm_rows(trees: dict, caches: dict, rounds: tuple, only: list | None) -> list:
    """The warm table's rows, each case's rounds interleaved between the checkouts."""
    rows = []
    for family, engine, batch, repeat in WARM_CASES:
        if only and family not in only:
            continue
        pairs, ran = [], set()
        for _ in range(rounds[batch == 10_000]):
            pair = []
            for name in ("old", "new"):
                _, said = _child(trees[name], caches[name], ["-c", WARM, family, engine, str(batch), str(repeat)])
                pair.append(said["median"])
                ran.add(f"{name}: {said['engine']}")
            pairs.append(pair)
        before, after = statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)
        per_round = ", ".join(f"{b / a:.2f}" for a, b in pairs)
        engines = "; ".join(sorted(ran))
        rows.append(
            f"| {LABELS[family]} | {_batch_label(family, batch)} | {engine} ({engines}) | warm "
            f"| {1e3 * before:.1f} | {1e3 * after:.1f} | **{after / before:.2f}** | {per_round} |"
        )
        print(rows[-1], flush=True)
    return rows


def cold_rows(trees: dict, base: Path, repeat: int, only: list | None) -> list:
    """The cold table's rows: empty caches for every process, the checkouts interleaved."""
    script = base / "cold_case.py"
    script.write_text(COLD, encoding="utf-8")
    rows = []
    for structure, engine in COLD_CASES:
        if only and structure not in only:
            continue
        walls: dict = {"old": [], "new": []}
        insides: dict = {"old": [], "new": []}
        for r in range(repeat):
            for name in ("old", "new"):
                folder = base / f"cold_{name}_{structure}_{engine}_{r}"
                wall, said = _child(trees[name], folder, [str(script), structure, engine])
                shutil.rmtree(folder, ignore_errors=True)
                walls[name].append(wall)
                insides[name].append(said["inside"])
                if said["engine"] != engine:
                    raise SystemExit(f"cold {structure}: asked for {engine}, ran {said['engine']}")
        w_old, w_new = statistics.median(walls["old"]), statistics.median(walls["new"])
        i_old, i_new = statistics.median(insides["old"]), statistics.median(insides["new"])
        per_round = ", ".join(f"{b / a:.2f}" for a, b in zip(walls["old"], walls["new"]))
        rows.append(
            f"| {LABELS[structure]} | {engine} | cold | {w_old:.2f} | {w_new:.2f} | **{w_new / w_old:.2f}** "
            f"| {i_old:.2f} | {i_new:.2f} | {i_new / i_old:.2f} | {per_round} |"
        )
        print(rows[-1], flush=True)
    return rows


def _git(*args: str) -> str:
    out = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=False)
    return out.stdout.strip() if out.returncode == 0 else ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", default="f67e61d", help="the earlier commit (default f67e61d, before issue 30)")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds per warm case (default 5)")
    parser.add_argument("--big-rounds", type=int, help="rounds of the B = 10 000 rows (default: --rounds)")
    parser.add_argument("--cold-repeat", type=int, default=5, help="cold processes per case and checkout (default 5)")
    parser.add_argument("--quick", action="store_true", help="3 rounds and 3 cold repeats")
    parser.add_argument("--note", default="", help="a sentence on the machine's load, put in the section")
    parser.add_argument("--only", nargs="+", choices=[*LABELS], help="run these benchmarks or structures only")
    parser.add_argument("--write", action="store_true", help="record the tables in benchmarks/RESULTS.md")
    args = parser.parse_args()
    if args.write and args.only:
        parser.error("--write records the whole check; run it without --only")
    if args.quick:
        args.rounds, args.cold_repeat = 3, 3
    args.big_rounds = args.rounds if args.big_rounds is None else args.big_rounds
    for flag, value in (
        ("--rounds", args.rounds),
        ("--big-rounds", args.big_rounds),
        ("--cold-repeat", args.cold_repeat),
    ):
        if value < 1:
            parser.error(f"{flag} must be at least 1, got {value}")
    ref = _git("rev-parse", "--short", f"{args.ref}^{{commit}}")
    if not ref:
        parser.error(f"--ref {args.ref!r} is not a commit of this repository")
    head = _git("rev-parse", "--short", "HEAD")
    dirty = " + uncommitted changes" if _git("status", "--porcelain", "--", "adcs_toolbox") else ""
    load_before, started = os.getloadavg(), time.perf_counter()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("stopped"))  # still remove the worktree (finally below)
    base = Path(tempfile.mkdtemp(prefix="adcs_refactor_"))
    trees = {"old": base / "previous", "new": ROOT}
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(trees["old"]), ref], check=True)
    try:
        caches = {name: base / f"warm_{name}" for name in trees}
        warm = warm_rows(trees, caches, (args.rounds, args.big_rounds), args.only)
        cold = cold_rows(trees, base, args.cold_repeat, args.only)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(trees["old"])], check=False)
        shutil.rmtree(base, ignore_errors=True)
    load_after, minutes = os.getloadavg(), (time.perf_counter() - started) / 60
    loads = f"load average (1, 5, 15 min) {', '.join(f'{v:.2f}' for v in load_before)} before, "
    loads += f"{', '.join(f'{v:.2f}' for v in load_after)} after"
    lines = [
        f"## Issue 30's speed check: {head}{dirty} against {ref} (before the refactor), interleaved",
        "",
        f"Machine: {machine()}; {loads}; {minutes:.0f} min. {args.note} Every number is a fresh process with its "
        "checkout first on `PYTHONPATH` and its own engine and numba caches, the two checkouts alternating; "
        f"`python benchmarks/bench_refactor.py --ref {args.ref} --rounds {args.rounds} --big-rounds {args.big_rounds} "
        f"--cold-repeat {args.cold_repeat}`.",
        "",
        "Warm (caches filled, one untimed call first, its package kernels compiled or loaded at their first call, "
        "`core._tiered.compiling()`, where the checkout has it: the timed calls run machine code, not the interpreted "
        "kernels of a new process's first calls, which `bench_cold_start.py` measures): "
        f"per process the median of 1–5 calls (up to 200 while they "
        f"add up to less than 1 s), then the median of "
        f"{args.rounds} rounds per checkout ({args.big_rounds} at B = 10 000).",
        "",
        f"| benchmark | case | engine (which ran) | caches | {ref} [ms] | {head} [ms] | {head} / {ref} "
        "| per-round ratios |",
        "|---|---|---|---|---|---|---|---|",
        *warm,
        "",
        f"Cold (a new structure: empty `ADCS_TOOLBOX_ENGINE_CACHE` and `NUMBA_CACHE_DIR`, a new process): medians of "
        f"{args.cold_repeat} processes per checkout; wall = the whole process from outside, first call = the first "
        "`simulate` (and the study's diagram build) timed inside.",
        "",
        f"| structure | engine | caches | {ref} wall [s] | {head} wall [s] | wall {head} / {ref} "
        f"| {ref} first call [s] | {head} first call [s] | first call {head} / {ref} | per-round wall ratios |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *cold,
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section("refactor30", text)


if __name__ == "__main__":
    main()
