"""ANFIS training speed: this implementation beside that of commit e0c4149, on the same data.

Problem (issues 17 and 31): 15 inputs, 3 outputs, 12 fuzzy c-means rules, Gaussian MFs, 30
epochs, 30 000 and 120 000 samples, every sample fitted. Two configurations:

* the reproduction's (``experiments.reproduce.learning.anfis_model`` with its defaults:
  L-BFGS, no constant in the consequents, 10 % of the samples held out to pick the epoch),
  with ``max_samples=None``;
* issue 17's: Jang's rule and L-BFGS, a constant in the consequents, checking data of a
  fifth as many samples from other trajectories; and, new code only, its ``max_samples``
  subset.

The data are trajectories, as the pipeline's are: runs of 300 samples of decaying sinusoids
(random frequency, phase and amplitude per run and input), targets a fixed smooth map
``tanh(x W) + 0.3 sin(2 x V) + 0.1 x[:3]``.

The old implementation is imported from ``git show e0c4149:adcs_toolbox/anfis/*.py``, copied
into a temporary package. Both run with one BLAS thread (threadpoolctl). Old and new fits
alternate, ``--repeat`` of each, after one small warm-up fit per implementation; times are
medians. Each pair's fitted premises, consequents, predictions on all samples and error
curves are compared (largest difference relative to the largest magnitude of the old one).
For scale, the old implementation is also compared with itself with blocks of 2000 instead
of 2048 samples, which changes nothing but the order of its sums: the rounding floor of the
fit, the size of the differences any reordering of the arithmetic makes.

Usage: ``python benchmarks/bench_anfis_training.py [--repeat 5] [--sizes 30000 120000] [--write]``.
"""

from __future__ import annotations

import argparse
import importlib
import os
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
from adcs_toolbox.experiments.reproduce.config import ReproConfig
from adcs_toolbox.experiments.reproduce.learning import anfis_model

OLD = "e0c4149"
FLOOR_BLOCK = 2000  # the old implementation's blocks, for the rounding floor (its own are 2048)
SUBSET = 10_000  # max_samples of the subsampled variant
NOTES = (
    "Old: the training passes read each input once per rule (an (n, M) copy of the inputs, M = 180 MFs), form "
    "the MFs' log and their parameter gradient (B, M, 2) per block of B = 2048 samples, and sum the gradient "
    "with the rules' error weights in one product (R, B) @ (B, M·2), of which only each MF's own rule, 1 in 12 "
    "entries, is kept. New: the samples are last in the MF arrays and the rules of a clustered system read the "
    "inputs (15, B) broadcast against the parameters (12, 15, 1, 2), so numpy's loops run along the samples; "
    "the Gaussian's log membership is written into a reused buffer and summed into each rule's log firing; its "
    "gradient is fused with the sum over samples (Σ g z and Σ g z² with z = (x - c)/σ, one matrix-vector "
    "product per rule, divided by σ once), weighted by its own rule's error weight only; the rule pairs of the "
    "normal equations are rows of the (R, B) firing strengths. The arithmetic is that of before in another "
    "order: the differences are rounding, amplified by the fit as the old code's own are (floor column). "
    "What is left is mostly the normal equations' pair products (78 rule pairs x 120 or 136 term pairs per "
    "sample, one matrix product per block) and the least-squares refinement passes over the samples."
)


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
    """``ANFISRegressor`` of commit :data:`OLD`, as the package ``anfis_<OLD>`` in ``tmp``."""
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


def floor(old_cls, params, x, y, validation, reference: dict) -> dict:
    """The old fit with blocks of :data:`FLOOR_BLOCK` samples against ``reference`` (its own blocks)."""
    core = importlib.import_module(old_cls.__module__.rsplit(".", 1)[0] + "._core")
    block, core.BLOCK = core.BLOCK, FLOOR_BLOCK
    try:
        model, elapsed = fit(old_cls, params, x, y, validation)
    finally:
        core.BLOCK = block
    return agreement(summary(model, x, y, [elapsed]), reference)


def configurations() -> dict:
    """Estimator parameters of each configuration (``validation`` True: issue 17's checking data)."""
    reproduction = anfis_model(ReproConfig(), 12, None).get_params()
    reproduction["max_samples"] = None
    issue17 = {"init": "fcm", "n_rules": 12, "mf": "gauss", "epochs": 30, "random_state": 0}
    return {
        "reproduction, lbfgs": (reproduction, False),
        "issue 17, jang": ({**issue17, "optimizer": "jang"}, True),
        "issue 17, lbfgs": ({**issue17, "optimizer": "lbfgs"}, True),
    }


def fit(cls, params, x, y, validation):
    """One fit: ``(model, wall time in s)``."""
    model = cls(**params)
    if validation is not None:
        model.set_params(validation_data=validation)
    start = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):
        model.fit(x, y)
    return model, time.perf_counter() - start


def summary(model, x, y, times) -> dict:
    """Median time and the errors of the (deterministic) fitted model."""
    pred = model.predict(x)
    return {
        "time": statistics.median(times),
        "model": model,
        "pred": pred,
        "train": float(model.train_error_[-1]),
        "train_all": float(np.sqrt(np.mean(np.sum((pred - y) ** 2, axis=1)))),
        "val": float(model.validation_error_[model.best_epoch_]),
        "epoch": int(model.best_epoch_),
        "evaluations": len(model.train_error_),
    }


def relative(new: np.ndarray, old: np.ndarray) -> float:
    """Largest ``|new - old|`` over the largest ``|old|``."""
    return float(np.max(np.abs(np.asarray(new) - np.asarray(old))) / max(float(np.max(np.abs(old))), 1e-300))


def agreement(new: dict, old: dict) -> dict:
    """Largest relative differences of the fitted arrays and the error curves, and the kept epochs."""
    a, b = new["model"], old["model"]
    return {
        "premises": relative(a.premises_, b.premises_),
        "consequents": relative(a.consequents_, b.consequents_),
        "predictions": relative(new["pred"], old["pred"]),
        "errors": max(relative(a.train_error_, b.train_error_), relative(a.validation_error_, b.validation_error_)),
        "same_epoch": a.best_epoch_ == b.best_epoch_ and len(a.train_error_) == len(b.train_error_),
    }


def run(sizes, repeat, old_cls) -> list:
    rows = []
    configs = configurations()
    x_small, y_small = trajectories(600, seed=2)
    for cls in (old_cls, ANFISRegressor):
        fit(cls, configs["issue 17, lbfgs"][0], x_small, y_small, None)  # warm-up
    for n in sizes:
        x, y = trajectories(n, seed=0)
        checking = trajectories(n // 5, seed=1)
        for name, (params, with_checking) in configs.items():
            validation = checking if with_checking else None
            times: dict = {"old": [], "new": []}
            models = {}
            for _ in range(repeat):  # interleaved: old, new, old, new, ...
                for label, cls in (("old", old_cls), ("new", ANFISRegressor)):
                    models[label], elapsed = fit(cls, params, x, y, validation)
                    times[label].append(elapsed)
            old, new = (summary(models[label], x, y, times[label]) for label in ("old", "new"))
            row = {"n": n, "config": name, "old": old, "new": new, "agree": agreement(new, old)}
            row["floor"] = floor(old_cls, params, x, y, validation, old)
            if with_checking:
                elapsed = []
                for _ in range(repeat):
                    model, seconds = fit(ANFISRegressor, {**params, "max_samples": SUBSET}, x, y, validation)
                    elapsed.append(seconds)
                row["subset"] = summary(model, x, y, elapsed)
            rows.append(row)
            print(
                f"n={n} {name:20s} old {old['time']:6.2f} s  new {new['time']:6.2f} s  "
                f"old/new {old['time'] / new['time']:.2f}x  ({new['evaluations']} evaluations)  "
                f"new vs old: {_differences(row['agree'])}; floor (old, blocks of {FLOOR_BLOCK}): "
                f"{_differences(row['floor'])}"
                + (f"  max_samples={SUBSET}: {row['subset']['time']:.2f} s" if "subset" in row else ""),
                flush=True,
            )
    return rows


def _n(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def _differences(ag: dict) -> str:
    """Premises, consequents, predictions, error curves (and whether the kept epoch is the same)."""
    text = f"{ag['premises']:.1e}, {ag['consequents']:.1e}, {ag['predictions']:.1e}, {ag['errors']:.1e}"
    return text if ag["same_epoch"] else text + " (kept epoch differs)"


def table(rows, repeat) -> str:
    lines = [
        f"| samples | configuration | {OLD} [s] | new [s] | {OLD} / new | evaluations | "
        "new vs old, largest relative difference: premises, consequents, predictions, error curves | "
        f"rounding floor: old with blocks of {FLOOR_BLOCK} vs old, the same | "
        "train RMSE (last) | train RMSE, kept model, all samples | validation RMSE (kept) | kept epoch |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        old, new = row["old"], row["new"]
        lines.append(
            f"| {_n(row['n'])} | {row['config']} | {old['time']:.2f} | {new['time']:.2f} | "
            f"{old['time'] / new['time']:.2f}x | {new['evaluations']} | {_differences(row['agree'])} | "
            f"{_differences(row['floor'])} | {new['train']:.5f} | {new['train_all']:.5f} | "
            f"{new['val']:.5f} | {new['epoch']} |"
        )
    lines += [
        "",
        f"With `max_samples={SUBSET}` (new code only; the fit sees a seeded random subset of the correlated "
        "trajectory samples, the table's errors are on all samples):",
        "",
        "| samples | configuration | fit [s] | train RMSE, kept model, all samples | validation RMSE (kept) |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        if "subset" in row:
            sub = row["subset"]
            lines.append(
                f"| {_n(row['n'])} | {row['config']} | {sub['time']:.2f} | {sub['train_all']:.5f} | {sub['val']:.5f} |"
            )
    return (
        "\n".join(lines) + f"\n\nMedians of {repeat} fits each, old and new alternating, one BLAS thread. "
        "Evaluations: forward pass, least squares and gradient pass per L-BFGS function call or Jang epoch. "
        "Relative differences: the largest absolute difference over the largest magnitude of the old model's "
        "array (premises, consequents, predictions on all samples, the training and validation error curves). " + NOTES
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=[30_000, 120_000])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--load", default="", help="how loaded the machine was, for the record (e.g. 'quiet')")
    args = parser.parse_args()
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        rows = run(args.sizes, args.repeat, old_regressor(Path(tmp)))
    load_after = os.getloadavg()[0]
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True, text=True
    ).stdout.strip()
    text = table(rows, args.repeat)
    print(text)
    if args.write:
        header = (
            f"## ANFIS training: 15 inputs, 3 outputs, 12 FCM rules, 30 epochs, all samples, beside commit {OLD}\n\n"
            f"Machine: {machine()}; 1-minute load average {load_before:.1f} before, {load_after:.1f} after"
            f"{' (' + args.load + ')' if args.load else ''}. One run of "
            f"`python benchmarks/bench_anfis_training.py --repeat {args.repeat} --sizes "
            f"{' '.join(map(str, args.sizes))} --write` at commit {commit} (new).\n\n"
        )
        write_section("anfis_training", header + text)


if __name__ == "__main__":
    main()
