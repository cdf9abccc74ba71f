"""Wall time per step of the full reproduction (`adcs-toolbox reproduce`, default settings).

Usage: ``python benchmarks/bench_reproduce.py [--write] [--quick]`` (runs into a temporary folder), or
``--manifest out/reproduce/manifest.json`` to record the step times of a run already made (its
settings are read from the manifest).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from _common import machine, write_section

from adcs_toolbox.experiments.reproduce import ReproConfig, reproduce


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--manifest", type=Path, help="record this run's manifest instead of running")
    args = parser.parse_args()
    if args.manifest is not None:
        manifest = json.loads(args.manifest.read_text())
        settings = manifest["configuration"]
        quick = settings == json.loads(json.dumps(ReproConfig.quick().to_dict(), default=str))
        how = (
            f"a fresh `adcs-toolbox reproduce{' --quick' if quick else ''}`, recorded with "
            "`python benchmarks/bench_reproduce.py --manifest <run>/manifest.json --write`"
        )
    else:
        cfg = ReproConfig.quick() if args.quick else ReproConfig()
        with tempfile.TemporaryDirectory() as out:
            manifest = reproduce(out, cfg, progress=False, log=lambda _: None)
        settings, quick = cfg.to_dict(), args.quick
        how = f"`python benchmarks/bench_reproduce.py --write{' --quick' if args.quick else ''}`"
    steps = manifest["steps"]
    total = sum(s["wall_time_s"] for s in steps.values())
    label = "quick" if quick else "full"
    lines = [
        f"## Reproduction, {label} settings ({settings['epochs']} ANFIS epochs, {settings['teacher_runs']} teacher "
        f"flights, {settings['dagger_rounds']} DAgger rounds, {settings['mc_runs']} Monte Carlo runs)",
        "",
        f"Machine: {machine()}. One run: {how}; "
        f"{sum(bool(s.get('cached')) for s in steps.values())} of {len(steps)} steps reused from the cache.",
        "",
        "| step | wall time [s] |",
        "|---|---|",
        *[f"| {name} | {s['wall_time_s']:.1f} |" for name, s in steps.items()],
        f"| total | {total:.1f} |",
    ]
    table = "\n".join(lines)
    print(table)
    if args.write:
        write_section(f"reproduce_{label}", table)


if __name__ == "__main__":
    main()
