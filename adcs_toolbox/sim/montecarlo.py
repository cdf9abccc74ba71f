"""Monte Carlo: many runs in batched chunks, in-process, in local processes or on Dask.

A study is three callables and a time grid:

* ``sample(runs, rng) -> dict`` — per-run dispersions for the global run indices ``runs``,
  drawn from ``rng`` (a :class:`~adcs_toolbox.core.rng.BatchGenerator` with one stream per
  run), so a run's draws do not depend on the chunk it falls in;
* ``build(draws) -> Diagram`` — the diagram of a chunk, its blocks fed the draws
  (arrays with one row per run);
* ``summarize(result, draws) -> dict`` — per-run metrics, each an array ``(B,)``.

Each chunk is one batched simulation whose random streams are keyed by the global run
indices, so per-run results are identical to the bit whatever the chunk size and the
backend. Only the per-run summary is kept (``keep`` names signals whose full histories
are kept too), so 10⁵ runs fit in memory. The callables must be picklable (module-level
functions or ``functools.partial`` of them) for the process and Dask backends.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import positive_int, time_grid
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.sim.engine import simulate

__all__ = ["MonteCarlo", "MonteCarloResult", "BACKENDS", "summary_statistics"]

BACKENDS = ("inprocess", "processes", "dask")


@dataclass
class MonteCarloResult:
    """Per-run results of a Monte Carlo.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run, sorted by ``run``: the draws' scalar columns, the summaries,
        ``failed``, ``failure`` (block and time of a non-finite value, or "").
    series : dict
        Full histories ``(n_runs, T, ...)`` of the signals named in ``keep``.
    """

    table: pd.DataFrame
    series: dict = field(default_factory=dict)

    def save(self, path) -> None:
        """Write the table as CSV (plain text, loads without executing code), atomically."""
        write_atomic(path, lambda tmp: self.table.to_csv(tmp, index=False))

    @staticmethod
    def load(path) -> MonteCarloResult:
        """Read a table written by :meth:`save`."""
        try:
            table = pd.read_csv(path)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise ValidationError(f"Cannot read Monte Carlo table {str(path)!r}: {exc}") from exc
        if "run" not in table.columns:
            raise ValidationError(f"{str(path)!r} is not a Monte Carlo table (no 'run' column).")
        return MonteCarloResult(table)


def summary_statistics(table: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """Mean, std, 3σ, worst (largest absolute value) and 50/95/99 % percentiles over successful runs.

    Parameters
    ----------
    table : pandas.DataFrame
        A Monte Carlo table (one row per run; a boolean ``failed`` column excludes runs).
    columns : sequence of str
        The numeric columns to summarise (their units carry over to the statistics).

    Returns
    -------
    pandas.DataFrame
        One row per column: ``mean``, ``std``, ``3sigma`` (3 std), ``worst``, ``p50``, ``p95``, ``p99``.
    """
    ok = table[~table["failed"]] if "failed" in table else table
    rows = {}
    for c in columns:
        v = ok[c].to_numpy(dtype=float)
        rows[c] = {
            "mean": v.mean(),
            "std": v.std(),
            "3sigma": 3 * v.std(),
            "worst": np.abs(v).max(),
            "p50": np.percentile(v, 50),
            "p95": np.percentile(v, 95),
            "p99": np.percentile(v, 99),
        }
    return pd.DataFrame(rows).T


def _run_chunk(study: MonteCarlo, runs: Sequence[int]) -> tuple:
    """One chunk's table and kept signals."""
    runs = list(runs)
    rng = BatchGenerator(study.seed, "monte_carlo.dispersions", runs)
    draws = study.sample(runs, rng)
    res = simulate(
        study.build(draws),
        study.t_final,
        study.dt,
        batch=len(runs),
        seed=study.seed,
        runs=runs,
        on_nonfinite="mark",
        log=study.log,
        log_every=study.log_every,
    )
    summary = study.summarize(res, draws)
    columns = {"run": np.asarray(runs)}
    for name, value in draws.items():
        arr = np.asarray(value)
        if arr.ndim == 1:
            columns[name] = arr
        elif arr.ndim == 2 and arr.shape[1] <= 4:
            for j in range(arr.shape[1]):
                columns[f"{name}[{j}]"] = arr[:, j]
    columns.update({k: np.asarray(v) for k, v in summary.items()})
    columns["failed"] = res.failed
    failure = {f["run"]: f"{f['block']}.{f['signal']} at {f['time']:.3g} s" for f in res.failures}
    columns["failure"] = np.array([failure.get(r, "") for r in runs], dtype=object)
    kept = {name: res.signals[name] for name in study.keep}
    return pd.DataFrame(columns), kept


@dataclass(frozen=True)
class MonteCarlo:
    """A Monte Carlo study (see the module docs for the three callables).

    Parameters
    ----------
    sample, build, summarize : callable
        Dispersions, diagram, per-run metrics.
    t_final, dt : float
        Time grid, s.
    seed : int
        Master seed of dispersions and noise.
    log : sequence of str, optional
        Signals the simulation logs (default: all; fewer is faster).
    log_every : int
        Log every n-th step only (default 1); enough when the summaries need few samples
        (a final value), and much less memory to touch at large chunks.
    keep : sequence of str
        Signals whose full histories are returned (default none).
    """

    sample: Callable
    build: Callable
    summarize: Callable
    t_final: float
    dt: float
    seed: int = 0
    log: tuple | None = None
    log_every: int = 1
    keep: tuple = ()

    def __post_init__(self) -> None:
        for name in ("sample", "build", "summarize"):
            if not callable(getattr(self, name)):
                raise InputTypeError(f"Expected `{name}` to be callable.")
        _, _, n_steps = time_grid(self.t_final, self.dt)
        if positive_int(self.log_every, "log_every") and n_steps % self.log_every:
            raise ValidationError(f"Expected `log_every` to divide the {n_steps} steps, got {self.log_every}.")

    def run(
        self,
        n_runs: int,
        *,
        chunk_size: int = 500,
        backend: str = "inprocess",
        workers: int | None = None,
        scheduler: str | None = None,
        retries: int = 2,
        progress: bool = True,
    ) -> MonteCarloResult:
        """Simulate ``n_runs`` runs in chunks of ``chunk_size``.

        Parameters
        ----------
        n_runs, chunk_size : int
            Runs in all, and per batched simulation (default 500: the per-run cost falls
            with the chunk up to several hundred runs, see the Monte Carlo tables of
            ``benchmarks/RESULTS.md``, while the logs of a chunk stay tens of MB).
        backend : {"inprocess", "processes", "dask"}
            Where the chunks run: this process, a local process pool, or a Dask cluster
            (``scheduler`` address, or a new ``LocalCluster`` of ``workers`` processes).
        workers : int, optional
            Worker processes for the local pool or cluster (default: CPU count).
        retries : int
            Dask: times a chunk is retried when its worker dies.
        progress : bool
            Show a progress bar over chunks.
        """
        n_runs = positive_int(n_runs, "n_runs")
        chunk_size = positive_int(chunk_size, "chunk_size")
        if backend not in BACKENDS:
            raise ValidationError(f"Expected `backend` in {BACKENDS}, got {backend!r}.")
        chunks = [range(a, min(a + chunk_size, n_runs)) for a in range(0, n_runs, chunk_size)]
        bar = tqdm(total=n_runs, desc="monte carlo", unit="run", disable=not progress)
        parts = []
        if backend == "inprocess":
            for c in chunks:
                parts.append(_run_chunk(self, c))
                bar.update(len(c))
        elif backend == "processes":
            with ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as pool:
                for c, part in zip(chunks, pool.map(_run_chunk, [self] * len(chunks), chunks)):
                    parts.append(part)
                    bar.update(len(c))
        else:
            parts = self._run_dask(chunks, workers, scheduler, retries, bar)
        bar.close()
        table = pd.concat([p[0] for p in parts], ignore_index=True).sort_values("run", kind="stable")
        if not table["run"].is_unique or len(table) != n_runs:
            raise ValidationError(
                f"Monte Carlo returned {len(table)} rows for {n_runs} runs (lost or duplicated runs)."
            )
        series = {name: np.concatenate([p[1][name] for p in parts]) for name in self.keep}
        return MonteCarloResult(table.reset_index(drop=True), series)

    def _run_dask(self, chunks, workers, scheduler, retries, bar) -> list:
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = (
            None
            if scheduler
            else LocalCluster(
                n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True, dashboard_address=None
            )
        )
        try:
            with Client(scheduler or cluster) as client:
                futures = [client.submit(_run_chunk, self, list(c), retries=retries, pure=False) for c in chunks]
                index = {f.key: i for i, f in enumerate(futures)}
                parts = [None] * len(chunks)
                for future in as_completed(futures):
                    i = index[future.key]
                    parts[i] = future.result()
                    bar.update(len(chunks[i]))
                return parts
        finally:
            if cluster is not None:
                cluster.close()
