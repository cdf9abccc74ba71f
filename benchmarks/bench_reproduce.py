"""Wall time per step of the full reproduction (`adcs-toolbox reproduce`, default settings).

Usage: ``python benchmarks/bench_reproduce.py [--write] [--quick]`` (runs into a temporary folder).
"""

from __future__ import annotations

import argparse
import tempfile

from _common import machine, write_section

from adcs_toolbox.experiments.reproduce import ReproConfig, reproduce


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    cfg = ReproConfig.quick() if args.quick else ReproConfig()
    with tempfile.TemporaryDirectory() as out:
        manifest = reproduce(out, cfg, progress=False, log=lambda _: None)
    steps = manifest["steps"]
    total = sum(s["wall_time_s"] for s in steps.values())
    label = "quick" if args.quick else "full"
    lines = [
        f"## Reproduction, {label} settings ({cfg.epochs} ANFIS epochs, {cfg.mc_runs} Monte Carlo runs)",
        "",
        f"Machine: {machine()}. One run of "
        f"`python benchmarks/bench_reproduce.py --write{' --quick' if args.quick else ''}`.",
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
