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
from typing import TYPE_CHECKING

import numpy as np

from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.core.progress import tqdm
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import check_memory, positive_int, time_grid
from adcs_toolbox.errors import BackendError, InputTypeError, ValidationError
from adcs_toolbox.sim.engine import ENGINES, estimate_memory_bytes, simulate

if TYPE_CHECKING:
    import pandas as pd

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
    engines : tuple of str
        The engines the chunks ran on (``SimulationResult.engine``: ``"compiled"``, or
        ``"python (<why>)"``), each once; empty for a loaded table.
    """

    table: pd.DataFrame
    series: dict = field(default_factory=dict)
    engines: tuple = ()

    def save(self, path) -> None:
        """Write the table as CSV (plain text, loads without executing code), atomically."""
        write_atomic(path, lambda tmp: self.table.to_csv(tmp, index=False))

    @staticmethod
    def load(path) -> MonteCarloResult:
        """Read a table written by :meth:`save`."""
        import pandas as pd  # imported where used: importing the simulator does not pay for pandas

        try:
            table = pd.read_csv(path)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise ValidationError(f"Cannot read Monte Carlo table {str(path)!r}: {exc}") from exc
        if "run" not in table.columns:
            raise ValidationError(f"{str(path)!r} is not a Monte Carlo table (no 'run' column).")
        return MonteCarloResult(table)


def summary_statistics(table: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """Mean, std, 3 std, mean + 3σ, worst (largest absolute value) and 50/95/99 % percentiles over successful runs.

    Parameters
    ----------
    table : pandas.DataFrame
        A Monte Carlo table (one row per run; a boolean ``failed`` column excludes runs).
    columns : sequence of str
        The numeric columns to summarise (their units carry over to the statistics).

    Returns
    -------
    pandas.DataFrame
        One row per column: ``mean``, ``std``, ``3std`` (3 std, the spread), ``mean_plus_3sigma``
        (mean + 3 std, the bound the Monte Carlo figure draws), ``worst``, ``p50``, ``p95``, ``p99``.
        (0.2's ``3sigma`` was ``3std`` under a name that read as the bound.)
    """
    import pandas as pd

    ok = table[~table["failed"]] if "failed" in table else table
    rows = {}
    for c in columns:
        v = ok[c].to_numpy(dtype=float)
        rows[c] = {
            "mean": v.mean(),
            "std": v.std(),
            "3std": 3 * v.std(),
            "mean_plus_3sigma": v.mean() + 3 * v.std(),
            "worst": np.abs(v).max(),
            "p50": np.percentile(v, 50),
            "p95": np.percentile(v, 95),
            "p99": np.percentile(v, 99),
        }
    return pd.DataFrame(rows).T


def _check_scheduler(address: str) -> None:
    """Refuse, before any work, a Dask scheduler address that nothing answers (2 s to connect)."""
    import socket
    from urllib.parse import urlsplit

    if not isinstance(address, str):
        raise InputTypeError(f"Expected `scheduler` to be an address such as tcp://host:8786, got {address!r}.")
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parts.hostname, parts.port or 8786
    except ValueError:
        host = port = None
    if not host or not port:
        raise ValidationError(f"Expected `scheduler` to be an address such as tcp://host:8786, got {address!r}.")
    try:
        socket.create_connection((host, port), timeout=2.0).close()
    except OSError as exc:
        raise BackendError(
            f"Cannot reach the Dask scheduler at {address!r} ({exc.strerror or exc}); start it, or check `scheduler`."
        ) from None


def _run_chunk(study: MonteCarlo, runs: Sequence[int]) -> tuple:
    """One chunk's table and kept signals."""
    import pandas as pd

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
        memory_budget=study.memory_budget,
        engine=study.engine,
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
    return pd.DataFrame(columns), kept, res.engine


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
    memory_budget : float, optional
        Bytes the study may hold at once (default: ``ADCS_TOOLBOX_MEMORY_BUDGET``, else half
        the available memory); checked before the first chunk (:meth:`estimate_memory_bytes`).
    engine : {"auto", "compiled", "python"}
        The engine of every chunk's :func:`~adcs_toolbox.sim.engine.simulate` (default
        ``"auto"``: the compiled loop when the diagram compiles). The results are the same
        to the bit whichever it is, and whatever the chunks and the backend.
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
    memory_budget: float | None = None
    engine: str = "auto"

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValidationError(f"Expected `engine` to be one of {ENGINES}, got {self.engine!r}.")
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
        if backend == "dask" and scheduler:
            _check_scheduler(scheduler)
        if backend != "dask":  # on Dask each worker's simulate() checks its own chunk against its memory
            at_once = 1 if backend == "inprocess" else (workers or os.cpu_count() or 1)
            check_memory(
                self.estimate_memory_bytes(n_runs, chunk_size, at_once=at_once),
                f"The Monte Carlo of {n_runs} runs in chunks of {min(chunk_size, n_runs)} ({at_once} at once)",
                "use a smaller `chunk_size` (--chunk-size), log every n-th step (`log_every`) or keep fewer "
                "signals (`keep`)",
                self.memory_budget,
            )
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
        import pandas as pd

        table = pd.concat([p[0] for p in parts], ignore_index=True).sort_values("run", kind="stable")
        if not table["run"].is_unique or len(table) != n_runs:
            raise ValidationError(
                f"Monte Carlo returned {len(table)} rows for {n_runs} runs (lost or duplicated runs)."
            )
        series = {name: np.concatenate([p[1][name] for p in parts]) for name in self.keep}
        engines = tuple(dict.fromkeys(p[2] for p in parts))
        return MonteCarloResult(table.reset_index(drop=True), series, engines)

    def estimate_memory_bytes(self, n_runs: int, chunk_size: int, *, at_once: int = 1) -> int:
        """Bytes the study holds at once: ``at_once`` chunks' simulations and the kept histories.

        One run's diagram is built here (its draws sampled) to size the logs; nothing is
        simulated. :meth:`run` checks this against the budget for the in-process and process
        backends; on Dask each worker's ``simulate`` checks its chunk.

        Parameters
        ----------
        n_runs : int
            Runs in all.
        chunk_size : int
            Runs per batched simulation.
        at_once : int, keyword-only
            Chunks simulated at the same time in this machine (the process pool's workers).

        Returns
        -------
        int
            Bytes: per chunk, the logs, states and outputs of :func:`~adcs_toolbox.sim.engine.estimate_memory_bytes`
            and one more copy of the logs (the summaries' temporaries); plus ``keep``'s histories of
            every run, which stay until the end.
        """
        n_steps = time_grid(self.t_final, self.dt)[2]
        n_samples = n_steps // self.log_every + 1
        diagram = self.build(self.sample([0], BatchGenerator(self.seed, "monte_carlo.dispersions", [0])))
        per_run = estimate_memory_bytes(diagram, n_samples, 1, self.log)
        per_run += per_run - estimate_memory_bytes(diagram, 0, 1, self.log)  # summaries may copy what they read
        kept = estimate_memory_bytes(diagram, n_samples, 1, self.keep) if self.keep else 0
        return per_run * min(chunk_size, n_runs) * at_once + kept * n_runs

    def _run_dask(self, chunks, workers, scheduler, retries, bar) -> list:
        try:
            from dask.distributed import Client, LocalCluster, as_completed
        except ImportError as exc:
            raise BackendError(
                f"The dask backend needs dask.distributed ({exc}); pip install 'dask[distributed]'."
            ) from None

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
