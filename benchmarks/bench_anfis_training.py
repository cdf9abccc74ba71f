"""ANFIS training speed: this implementation beside that of commit 4d6700a, on the same data.

Problem (issue 17): 15 inputs, 3 outputs, 12 fuzzy c-means rules, Gaussian MFs, 30 epochs,
Jang's rule and L-BFGS (variable projection), 30 000 and 120 000 training samples plus
checking data (a fifth as many samples, other trajectories) for the kept model. The data
are trajectories, as the pipeline's are: runs of 300 samples of decaying sinusoids (random
frequency, phase and amplitude per run and input), targets a fixed smooth map
``tanh(x W) + 0.3 sin(2 x V) + 0.1 x[:3]``.

The old implementation is imported from ``git show 4d6700a:adcs_toolbox/anfis/*.py``, copied
into a temporary package. Both run with one BLAS thread (the new one sets it itself; the old
one is no faster with two on this shared 2-core machine). Times are medians of ``--repeat``
fits (after one small warm-up fit per implementation).

Usage: ``python benchmarks/bench_anfis_training.py [--repeat 3] [--sizes 30000 120000] [--write]``.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import machine, write_section
from threadpoolctl import threadpool_limits

from adcs_toolbox.anfis import ANFISRegressor

OLD = "4d6700a"
NOTES = (
    "The old fit spends each epoch in LAPACK gelsy on the ridge-augmented design (n x 192) and in "
    "whole-data temporaries, allocated and paged in again every epoch; its time grows faster than n. The new "
    "one passes over blocks of 2048 samples: the normal equations come from products of rule pairs and term "
    "pairs (no design matrix), Cholesky of the equilibrated matrix, refined with the samples' residual where "
    "it is poorly conditioned, pivoted QR (updated block by block) only where even that cannot be accurate; "
    "its time is linear in n. Most of what is left is the membership family's log-membership and its parameter "
    "gradient (`membership.py`), about 60 % of an evaluation at 30 000 samples. L-BFGS evaluates ~1.4 times per "
    "iteration (line search). With `max_samples` the fit sees a seeded random subset of the (correlated) "
    "trajectory samples: the time no longer depends on n; the kept model's errors on all samples are in the table."
)
SUBSET = 10_000  # max_samples of the subsampled variant


def trajectories(n: int, seed: int, d: int = 15, k: int = 3, length: int = 300) -> tuple:
    """``n`` samples of runs of ``length`` samples: smooth correlated inputs, a fixed smooth target map."""
    target = np.random.default_rng(12345)
    w, v = target.normal(size=(d, k)) / np.sqrt(d), target.normal(size=(d, k)) / np.sqrt(d)
    rng = np.random.default_rng(seed)
    runs = -(-n // length)
    t = 0.1 * np.arange(length)[None, :, None]
    freq, phase = rng.uniform(0.05, 0.5, size=(runs, 1, d)), rng.uniform(0, 2 * np.pi, size=(runs, 1, d))
    amp = rng.uniform(0.3, 1.5, size=(runs, 1, d))
    x = (amp * np.sin(2 * np.pi * freq * t + phase) * np.exp(-0.02 * t)).reshape(-1, d)[:n]
    return x, np.tanh(x @ w) + 0.3 * np.sin(2 * x @ v) + 0.1 * x[:, :k]


def old_regressor(tmp: Path):
    """``ANFISRegressor`` of commit 4d6700a, as the package ``anfis_4d6700a`` in ``tmp``."""
    root = Path(__file__).resolve().parents[1]
    names = subprocess.run(
        ["git", "ls-tree", "--name-only", OLD, "adcs_toolbox/anfis/"],
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    package = tmp / f"anfis_{OLD}"
    package.mkdir()
    for name in names:
        text = subprocess.run(["git", "show", f"{OLD}:{name}"], cwd=root, check=True, capture_output=True, text=True)
        (package / Path(name).name).write_text(text.stdout.replace("adcs_toolbox.anfis", package.name))
    sys.path.insert(0, str(tmp))
    return importlib.import_module(package.name).ANFISRegressor


def fit(cls, x, y, validation, optimizer, **extra):
    """One fit of the benchmark's configuration: ``(model, wall time in s)``."""
    model = cls(
        init="fcm", n_rules=12, mf="gauss", epochs=30, optimizer=optimizer, random_state=0, validation_data=validation
    )
    model.set_params(**extra)
    start = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):
        model.fit(x, y)
    return model, time.perf_counter() - start


def measure(cls, x, y, validation, optimizer, repeat, **extra) -> dict:
    """Median fit time over ``repeat`` fits and the errors of the (deterministic) model."""
    times = []
    for _ in range(repeat):
        model, elapsed = fit(cls, x, y, validation, optimizer, **extra)
        times.append(elapsed)
    rmse_all = float(np.sqrt(np.mean(np.sum((model.predict(x) - y) ** 2, axis=1))))
    return {
        "time": statistics.median(times),
        "train": float(model.train_error_[-1]),
        "train_all": rmse_all,
        "val": float(model.validation_error_[model.best_epoch_]),
        "epoch": int(model.best_epoch_),
    }


def run(sizes, repeat, old_cls) -> list:
    rows = []
    x_small, y_small = trajectories(600, seed=2)
    for cls in (old_cls, ANFISRegressor):
        fit(cls, x_small, y_small, None, "jang")  # warm-up
    for n in sizes:
        x, y = trajectories(n, seed=0)
        validation = trajectories(n // 5, seed=1)
        for optimizer in ("jang", "lbfgs"):
            variants = [
                (f"{OLD} (pivoted QR, whole arrays)", old_cls, {}),
                ("normal equations by blocks", ANFISRegressor, {}),
                (f"normal equations by blocks, max_samples={SUBSET}", ANFISRegressor, {"max_samples": SUBSET}),
            ]
            for label, cls, extra in variants:
                result = measure(cls, x, y, validation, optimizer, repeat, **extra)
                rows.append({"n": n, "optimizer": optimizer, "label": label, **result})
                print(
                    f"n={n} {optimizer:5s} {label:50s} {result['time']:8.2f} s  train {result['train']:.5f} "
                    f"(all {result['train_all']:.5f})  val {result['val']:.5f} (epoch {result['epoch']})",
                    flush=True,
                )
    return rows


def _n(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def table(rows, repeat) -> str:
    lines = [
        "| samples | optimizer | implementation | fit [s] | speed-up | train RMSE (last epoch) | "
        "train RMSE, kept model, all samples | validation RMSE (kept) | kept epoch |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        old = next(r for r in rows if r["n"] == row["n"] and r["optimizer"] == row["optimizer"])
        lines.append(
            f"| {_n(row['n'])} | {row['optimizer']} | {row['label']} | {row['time']:.2f} | "
            f"{old['time'] / row['time']:.1f}x | {row['train']:.5f} | {row['train_all']:.5f} | {row['val']:.5f} | "
            f"{row['epoch']} |"
        )
    agree = []
    for row in rows:
        old = next(r for r in rows if r["n"] == row["n"] and r["optimizer"] == row["optimizer"])
        if row["label"] == "normal equations by blocks":
            agree.append(
                f"{_n(row['n'])} {row['optimizer']}: train {abs(row['train'] - old['train']):.1e}, "
                f"validation {abs(row['val'] - old['val']):.1e}"
            )
    return (
        "\n".join(lines)
        + f"\n\nMedian of {repeat} fits each, one BLAS thread. New vs old on all samples, same algorithm, "
        "absolute RMSE differences: " + "; ".join(agree) + ".\n\n" + NOTES
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[30_000, 120_000])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = run(args.sizes, args.repeat, old_regressor(Path(tmp)))
    text = table(rows, args.repeat)
    print(text)
    if args.write:
        header = (
            "## ANFIS training: 15 inputs, 3 outputs, 12 FCM rules, 30 epochs, beside commit 4d6700a\n\n"
            f"Machine: {machine()}. One run of `python benchmarks/bench_anfis_training.py --write`.\n\n"
        )
        write_section("anfis_training", header + text)


if __name__ == "__main__":
    main()
