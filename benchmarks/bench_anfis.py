"""ANFIS fit/predict speed and accuracy beside the PyPI ANFIS packages that install here.

Problem: 4 inputs on [-1, 1]^4, ``y = sin(2 x0) cos(x1) + x2² - 0.5 x3`` plus 1 % noise, 500
training and 2000 test samples; a 2-MF grid per input (16 rules), Gaussian MFs, hybrid
learning, 500 epochs for every package. Also: predict on 100 000 samples.

Peers: ``anfis-toolbox`` (numpy, in the ``bench`` extra). Not run here: ``xanfis`` (pins
numpy <= 1.26), ``anfis`` 0.3.1 (Python 2), ``pyanfis`` (fails to import on 3.11),
``torchanfis`` (PyTorch). ``anfispy`` (PyTorch) runs when installed by hand (not in the
bench extra: it pulls a multi-GB PyTorch build); it is trained with Adam on the full batch.
Usage: ``python benchmarks/bench_anfis.py [--write]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import time

import numpy as np
from _common import machine, write_section

from adcs_toolbox.anfis import ANFISRegressor


def data(n, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 4))
    y = np.sin(2 * x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] ** 2 - 0.5 * x[:, 3]
    return x, y + 0.01 * rng.normal(size=n)


class _AnfispyRegressor:
    """fit/predict around anfispy's torch module: Gaussian MFs, 2 per input, Adam (lr 0.01), full batch."""

    def __init__(self, epochs):
        self.epochs = epochs

    def fit(self, x, y):
        import torch
        from ANFISpy import ANFIS

        torch.manual_seed(0)
        lo, hi = x.min(axis=0), x.max(axis=0)
        variables = {
            "inputs": {
                "n_sets": [2] * x.shape[1],
                "uod": [(a, b) for a, b in zip(lo, hi)],
                "var_names": [f"x{j}" for j in range(x.shape[1])],
                "mf_names": [["low", "high"]] * x.shape[1],
            },
            "output": {"var_names": "y", "n_classes": 1},
        }
        self.net = ANFIS(variables, "gaussian")
        opt = torch.optim.Adam(self.net.parameters(), lr=0.01)
        xt, yt = torch.tensor(x, dtype=torch.float32), torch.tensor(y, dtype=torch.float32).reshape(-1, 1)
        for _ in range(self.epochs):
            opt.zero_grad()
            loss = torch.mean((self.net(xt).reshape(-1, 1) - yt) ** 2)
            loss.backward()
            opt.step()
        return self

    def predict(self, x):
        import torch

        with torch.no_grad():
            return self.net(torch.tensor(np.asarray(x), dtype=torch.float32)).numpy().reshape(-1)


def timed(func):
    start = time.perf_counter()
    out = func()
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--epochs", type=int, default=500)
    args = parser.parse_args()
    x, y = data(500, 0)
    xt, yt = data(2000, 1)
    big, _ = data(100_000, 2)
    candidates = {
        "adcs_toolbox (Jang's rule)": lambda: ANFISRegressor(n_mfs=2, mf="gauss", epochs=args.epochs),
        "adcs_toolbox (L-BFGS, variable projection)": lambda: ANFISRegressor(
            n_mfs=2, mf="gauss", epochs=args.epochs, optimizer="lbfgs"
        ),
    }
    try:
        import anfis_toolbox

        candidates[f"anfis-toolbox {anfis_toolbox.__version__} (hybrid)"] = lambda: anfis_toolbox.ANFISRegressor(
            n_mfs=2, mf_type="gaussian", optimizer="hybrid", epochs=args.epochs, random_state=0
        )
    except ImportError:
        print("anfis-toolbox not installed: pip install -e '.[bench]'")
    # anfispy imports PyTorch, whose thread pool slows numpy's small BLAS calls in the same process:
    # it is found without importing and is run last
    if importlib.util.find_spec("ANFISpy") is not None:
        candidates["anfispy (PyTorch, Adam full batch)"] = lambda: _AnfispyRegressor(args.epochs)
    else:
        print("anfispy not installed (needs PyTorch): skipped")
    rows = []
    for label, make in candidates.items():
        model, fit_s = timed(lambda: make().fit(x, y))
        pred, pred_s = timed(lambda: np.asarray(model.predict(xt)).reshape(-1))
        _, big_s = timed(lambda: model.predict(big))
        rmse = float(np.sqrt(np.mean((pred - yt) ** 2)))
        nan = bool(np.isnan(np.asarray(model.predict(np.zeros((1, 4))))).any())
        rows.append((label, fit_s, pred_s, big_s, rmse, nan))
    ours = rows[0][1]
    lines = [
        "## ANFIS: 4 inputs, 16 rules, 500 epochs, beside PyPI packages",
        "",
        f"Machine: {machine()}. One run of `python benchmarks/bench_anfis.py --write` (wall times, one fit each).",
        "",
        "| package | fit [s] | predict 2000 [ms] | predict 100 000 [s] | test RMSE | NaN at an MF centre |",
        "|---|---|---|---|---|---|",
        *[
            f"| {r[0]} | {r[1]:.2f} | {1e3 * r[2]:.1f} | {r[3]:.3f} | {r[4]:.4f} | {'yes' if r[5] else 'no'} |"
            for r in rows
        ],
        "",
        "Fit-time ratios to adcs_toolbox (Jang's rule): "
        + ", ".join(f"{r[0]} {r[1] / ours:.1f}x" for r in rows[1:])
        + ".",
    ]
    table = "\n".join(lines)
    print(table)
    if args.write:
        write_section("anfis", table)


if __name__ == "__main__":
    main()
