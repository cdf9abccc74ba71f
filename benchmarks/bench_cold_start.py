"""Cold start: a new process with empty caches, beside a hand-written numba loop's cold start (issue 31).

Every case is a new Python process, timed from outside (wall time of the whole process:
interpreter, imports, compilation or cache loads, the run, exit):

* ``README imports`` — the import lines of the README's ten lines (taken from ``TEN_LINES``), nothing
  else; the child also prints its in-process import time and which of python-control (``control``),
  pandas, matplotlib, ``scipy.signal`` and casadi ended up in ``sys.modules`` (the target: none);
* ``README ten lines`` — the README's closed loop (RigidBody + QuaternionPID, 20 s at 0.01 s,
  ``engine="auto"``); the child prints which engine ran and why (``result.engine_reason``);
* ``README ten lines, engine='compiled'`` — the same, the compiled loop forced (what ``auto``
  chose before issue 31: a warm run then loads the loop from the disk cache);
* ``simulate --feedback sensors`` — ``python -m adcs_toolbox.cli simulate --feedback sensors
  --out <tmp>`` (the child runs the CLI's ``main`` with ``simulate`` wrapped to print its engine);
* ``reproduce --quick`` — the README's first command's job, ``python -m adcs_toolbox.cli reproduce
  --quick --out <new tmp> --quiet`` (the child runs the CLI's ``main`` with
  ``adcs_toolbox.sim.engine._simulate_on``, which every ``simulate`` call runs through, wrapped to count
  the engine of every simulation and why it ran); minutes per run, so it has its own repeat count
  (``--reproduce-repeat``, default 1) and ``--skip-reproduce`` leaves it out;
* ``hand-written numba loop`` — the PD closed loop's arithmetic (rigid body RK4 + quaternion PD,
  ``bench_compiled_engine.hand_loop`` and its two helpers, copied into a script importing only
  numpy and numba, ``cache=True``), the same 20 s at 0.01 s.

Cold: a new empty ``ADCS_TOOLBOX_ENGINE_CACHE`` (the toolbox's loops and kernels cache there)
and ``NUMBA_CACHE_DIR`` for every repeat. Warm: the same folders after one run filled them (for
``reproduce --quick``: the folders its cold run of the same repeat just filled, which spares a third
run of minutes). Every run writes into a new output folder, so ``reproduce`` reuses no step from its
step cache. Medians of ``--repeat`` (default 5) per case, the cases interleaved repeat by repeat.

``--baseline PATH`` runs every toolbox case also on another checkout of the repository (its folder first on the
child's path, its folder the child's working directory), this checkout and the baseline alternating case by case,
and gives each row's ratio to the baseline's median.

Usage: ``python benchmarks/bench_cold_start.py [--repeat N] [--reproduce-repeat N] [--skip-reproduce]
[--baseline PATH] [--write]``.
"""

from __future__ import annotations

import argparse
import inspect
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import machine, write_section

ROOT = Path(__file__).resolve().parents[1]
SIMULATE = "simulate --feedback sensors"
REPRODUCE = "reproduce --quick"
HAND = "hand-written numba loop"
TARGETS = {
    "README imports": 0.8,
    "README ten lines": 4.0,
    "README ten lines, engine='compiled'": None,
    SIMULATE: 8.0,
    REPRODUCE: 300.0,
    HAND: None,
}
HEAVY = ("control", "pandas", "matplotlib", "scipy.signal", "casadi")  # the README's imports must load none

TEN_LINES = """
import numpy as np
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.sim import Diagram, simulate

inertia = [1.5, 2.6, 3.0]  # kg·m², principal axes
plant = RigidBody(inertia, q0=euler321_to_quat(np.deg2rad([10, 5, 10])), omega0=[0.0125, 0.05, 0.075])
pd = QuaternionPID(
    PIDGains.from_natural_frequency(inertia, 0.7, 0.9), q_cmd=euler321_to_quat(np.deg2rad([5, 0, 0])), torque_max=0.3
)
result = simulate(Diagram([plant, pd]), t_final=20.0, dt=0.01, batch=1)
result.signals["q"].shape, result.signals["torque"].shape  # (1, 2001, 4), (1, 2001, 3)
print("ENGINE", result.engine.split(" ")[0], "|", result.engine_reason)
"""

SENSORS = """
import sys
import adcs_toolbox.experiments.jobs.simulate as job
from adcs_toolbox.cli import main

def _simulate(*args, _inner=job.simulate, **kwargs):
    result = _inner(*args, **kwargs)
    print("ENGINE", result.engine.split(" ")[0], "|", result.engine_reason)
    return result

job.simulate = _simulate
sys.exit(main(["simulate", "--feedback", "sensors", "--out", sys.argv[1]]))
"""

REPRODUCE_SCRIPT = """
import atexit
import collections
import sys

import adcs_toolbox.sim.engine as engine
from adcs_toolbox.cli import main

counts = collections.Counter()  # (engine that ran, why: "auto's estimate" or the reason given)
inner = getattr(engine, "_simulate_on", None)  # every simulate() call runs through it


def _simulate_on(*args, **kwargs):
    result = inner(*args, **kwargs)
    reason = result.engine_reason
    counts[result.engine.split(" ")[0], "auto's estimate" if reason.startswith("auto") else reason] += 1
    return result


def _say():
    if inner is None:
        print("ENGINE auto, per simulation | not counted: adcs_toolbox.sim.engine._simulate_on not found", flush=True)
        return
    ran = collections.Counter()
    why = collections.Counter()
    for (name, reason), n in counts.items():
        ran[name] += n
        why[reason] += n
    engines = ", ".join(f"{n} {name}" for name, n in sorted(ran.items()))
    reasons = "; ".join(f"{reason}: {n}" for reason, n in sorted(why.items()))
    print(f"ENGINE auto, per simulation ({engines} of {sum(ran.values())}) | {reasons}", flush=True)


if inner is not None:
    engine._simulate_on = _simulate_on
atexit.register(_say)
sys.exit(main(["reproduce", "--quick", "--out", sys.argv[1], "--quiet"]))
"""


def imports_script() -> str:
    """The import lines of ``TEN_LINES`` (nothing else), timed in the child, and which of ``HEAVY`` they loaded."""
    lines = [line for line in TEN_LINES.splitlines() if line.startswith(("import ", "from "))]
    return (
        "import sys\nimport time\n\nstart = time.perf_counter()\n"
        + "\n".join(lines)
        + "\nseconds = time.perf_counter() - start\n"
        + f"heavy = {HEAVY!r}\n"
        + """loaded = [name for name in heavy if name in sys.modules]
print("INPROCESS", seconds)
said = f"loaded: {', '.join(loaded)}" if loaded else f"none of {', '.join(heavy)} loaded"
print("ENGINE none (imports only) |", said)
"""
    )


def hand_script() -> str:
    """The hand-written PD loop (``bench_compiled_engine``'s functions) as a script of numpy and numba only,
    with the README's values (computed here by the toolbox, written into the script as numbers)."""
    sys.path.insert(0, str(Path(__file__).parent))
    import bench_compiled_engine as ref
    import numpy as np

    from adcs_toolbox.controllers import PIDGains
    from adcs_toolbox.core.attitude import euler321_to_quat

    gains = PIDGains.from_natural_frequency([1.5, 2.6, 3.0], 0.7, 0.9)
    values = {
        "q0": euler321_to_quat(np.deg2rad([10, 5, 10]))[None],
        "q_cmd": euler321_to_quat(np.deg2rad([5, 0, 0])),
        "kp": gains.kp,
        "kd": gains.kd,
    }
    given = "".join(f"{name} = np.array({np.asarray(v).tolist()!r})\n" for name, v in values.items())
    parts = [inspect.getsource(f) for f in (ref._derivative, ref._pd, ref.hand_loop)]
    return (
        "import math\nimport numba\nimport numpy as np\n\n"
        + "\n\n".join(parts)
        + "\n"
        + given
        + """inertia = np.diag([1.5, 2.6, 3.0])
inverse = np.linalg.inv(inertia)
w0 = np.array([[0.0125, 0.05, 0.075]])
n = 2000
logs = np.empty((1, n + 1, 4)), np.empty((1, n + 1, 3)), np.empty((1, n + 1, 3))
hand_loop(q0, w0, inertia, inverse, q_cmd, kp, kd, 0.3, 0.01, n, 1, *logs)
print("ENGINE hand-written numba |", "final q4", float(logs[0][0, -1, 3]))
"""
    )


def run_case(case: str, scripts: dict, cache: Path, out: Path, root: Path = ROOT) -> tuple:
    """Wall time (s) of one new process of ``case`` with its caches in ``cache``, the engine it reported, and
    the in-process time it reported (s; ``README imports`` only, else None).

    The script is a file (numba caches only functions defined in one), run with the checkout ``root`` first on
    the path and as the working directory; the CLI cases write into ``out``.
    """
    env = dict(os.environ, ADCS_TOOLBOX_ENGINE_CACHE=str(cache / "engine"), NUMBA_CACHE_DIR=str(cache / "numba"))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH", "")]))
    script = cache / "case.py"
    if not script.exists():
        cache.mkdir(parents=True, exist_ok=True)
        script.write_text(scripts[case], encoding="utf-8")
    args = [sys.executable, str(script)] + ([str(out)] if case in (SIMULATE, REPRODUCE) else [])
    start = time.perf_counter()
    done = subprocess.run(args, cwd=root, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if done.returncode:
        raise RuntimeError(f"{case} failed:\n{done.stderr[-2000:]}")
    said = {}
    for line in done.stdout.splitlines():
        key, _, value = line.partition(" ")
        if key in ("ENGINE", "INPROCESS"):
            said[key] = value
    inprocess = float(said["INPROCESS"]) if "INPROCESS" in said else None
    return wall, said.get("ENGINE", "?"), inprocess


def measure(repeat: int, baseline: Path | None = None, reproduce_repeat: int = 1) -> dict:
    """``{(checkout, case, "cold" or "warm"): (times, engines, in-process times)}``, the cases interleaved repeat
    by repeat (``reproduce --quick`` in the first ``reproduce_repeat`` repeats only; 0: not at all).

    ``checkout`` is ``"this"``, or ``"baseline"`` for the toolbox cases run again on ``baseline`` right after
    this checkout's (the hand-written loop imports no toolbox: it runs once per repeat).
    """
    scripts = {
        "README imports": imports_script(),
        "README ten lines": TEN_LINES,
        "README ten lines, engine='compiled'": TEN_LINES.replace("batch=1)", "batch=1, engine='compiled')"),
        SIMULATE: SENSORS,
        **({REPRODUCE: REPRODUCE_SCRIPT} if reproduce_repeat else {}),
        HAND: hand_script(),
    }
    roots = {"this": ROOT, **({"baseline": baseline.resolve()} if baseline is not None else {})}
    runs = [(who, case) for case in scripts for who in roots if who == "this" or case != HAND]
    times: dict = {(who, case, state): ([], [], []) for who, case in runs for state in ("cold", "warm")}
    base = Path(tempfile.mkdtemp(prefix="adcs_cold_"))
    warm = {run: base / f"warm_{i}" for i, run in enumerate(runs)}
    try:
        for who, case in runs:  # fill each warm cache once (not timed); reproduce's cold run fills its own
            if case != REPRODUCE:
                run_case(case, scripts, warm[(who, case)], base / "out_fill", roots[who])
        for r in range(max(repeat, reproduce_repeat)):
            for i, (who, case) in enumerate(runs):
                if r >= (reproduce_repeat if case == REPRODUCE else repeat):
                    continue
                cold = base / f"cold_{r}_{i}"
                for state, folder in (("cold", cold), ("warm", cold if case == REPRODUCE else warm[(who, case)])):
                    out = base / f"out_{r}_{i}_{state}"  # a new output folder: no step reused
                    wall, engine, inprocess = run_case(case, scripts, folder, out, roots[who])
                    shutil.rmtree(out, ignore_errors=True)
                    for kept, value in zip(times[(who, case, state)], (wall, engine, inprocess)):
                        kept.append(value)
                    extra = "" if inprocess is None else f" (in-process {inprocess:.2f} s)"
                    print(f"{who:8s} {case:35s} {state}: {wall:6.2f} s{extra}  {engine}", flush=True)
                shutil.rmtree(cold, ignore_errors=True)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return times


def _commit(root: Path) -> str:
    done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
    return done.stdout.strip() or "?"


def commits(baseline: Path | None = None) -> str:
    """The checkouts' commits, read before the measurement starts (a long run may outlive a commit)."""
    said = f"commit {_commit(ROOT)}"
    if baseline is not None:
        said += f", baseline {baseline} at commit {_commit(baseline)} (alternating with it case by case)"
    return said


def table(
    times: dict, repeat: int, note: str, ran_at: str, baseline: Path | None = None, reproduce_repeat: int = 1
) -> str:
    """The markdown section (with a checkout column and the ratio to the baseline when there is one); ``ran_at``
    is :func:`commits`' sentence."""
    flag = f" --baseline {baseline}" if baseline is not None else ""
    flag += f" --reproduce-repeat {reproduce_repeat}" if reproduce_repeat else " --skip-reproduce"
    reproduced = (
        f" ({REPRODUCE}: medians of {reproduce_repeat}, warm = the folders its cold run filled, a new output folder)"
        if reproduce_repeat
        else f" ({REPRODUCE} not run)"
    )
    lines = [
        "## Cold start: a new process with empty caches (issue 31)",
        "",
        f"Machine: {machine()}; {ran_at}. {note} Each row: medians of {repeat} new processes{reproduced},"
        " wall time from outside (interpreter, imports, compilation or cache loads, the run); cold = empty"
        " `ADCS_TOOLBOX_ENGINE_CACHE` and `NUMBA_CACHE_DIR`, warm = the same folders after one run;"
        f" `python benchmarks/bench_cold_start.py --repeat {repeat}{flag}`.",
        "",
        "| checkout | case | caches | median wall [s] | min–max [s] | / hand-written numba loop | / baseline |"
        " target [s] | engine that ran | why |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (who, case, state), (walls, engines, inprocess) in times.items():
        median = statistics.median(walls)
        hand = statistics.median(times[("this", HAND, state)][0])
        other = times.get(("baseline", case, state))
        versus = f"{median / statistics.median(other[0]):.2f}x" if other and who == "this" else ""
        target = TARGETS[case]
        ran = "; ".join(sorted({said.split(" | ")[0] for said in engines}))
        why = "; ".join(sorted({said.split(" | ", 1)[-1] for said in engines if " | " in said}))
        if any(x is not None for x in inprocess):
            seconds = [x for x in inprocess if x is not None]
            why = f"in-process {statistics.median(seconds):.2f} s ({min(seconds):.2f}–{max(seconds):.2f}); {why}"
        lines.append(
            f"| {who} | {case} | {state} | {median:.2f} | {min(walls):.2f}–{max(walls):.2f} | {median / hand:.2f}x | "
            f"{versus} | {'' if target is None or state == 'warm' else f'≤ {target:g}'} | {ran} | {why} |"
        )
    return "\n".join(lines) + "\n"


def _loads(loads: tuple) -> str:
    return "/".join(f"{x:.1f}" for x in loads)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="new processes per case and state (default 5)")
    parser.add_argument(
        "--reproduce-repeat", type=int, default=1, help=f"new processes of {REPRODUCE} per state (default 1)"
    )
    parser.add_argument("--skip-reproduce", action="store_true", help=f"leave out {REPRODUCE} (minutes per run)")
    parser.add_argument("--note", default="", help="a sentence on the machine's load, put in the section")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="another checkout to run beside this one (e.g. /work/main)"
    )
    parser.add_argument("--write", action="store_true", help="record the table in benchmarks/RESULTS.md")
    args = parser.parse_args()
    if args.repeat < 1 or args.reproduce_repeat < 1:
        parser.error(
            f"--repeat and --reproduce-repeat: expected integers >= 1, got {args.repeat}, {args.reproduce_repeat}"
        )
    if args.baseline is not None and not (args.baseline / "adcs_toolbox" / "__init__.py").is_file():
        parser.error(
            f"--baseline: expected a checkout of the repository (a folder with adcs_toolbox/), got {args.baseline}"
        )
    reproduce_repeat = 0 if args.skip_reproduce else args.reproduce_repeat
    ran_at = commits(args.baseline)
    before = os.getloadavg()
    times = measure(args.repeat, args.baseline, reproduce_repeat)
    after = os.getloadavg()
    load = f"Load average (1, 5, 15 min) {_loads(before)} at the start, {_loads(after)} at the end."
    text = table(times, args.repeat, f"{args.note} {load}".strip(), ran_at, args.baseline, reproduce_repeat)
    print(text)
    if args.write:
        write_section("cold_start", text)


if __name__ == "__main__":
    main()
