"""The batched fixed-step engine: ``simulate(diagram, t_final, dt, ...)``.

One step at ``t_k = k dt``:

1. every block whose sample time falls on ``t_k`` computes its outputs, in the
   diagram's order (blocks between samples hold their last outputs: zero-order hold);
2. the outputs are logged (every ``log_every``-th step);
3. discrete blocks at a sample update their state with the step's inputs;
4. continuous blocks advance their state to ``t_{k+1}`` by RK4 (``substeps`` RK4 steps of
   ``dt / substeps``) of the block's ``held_derivative(u)``, their inputs held over the
   step, then project it (e.g. normalise a quaternion); a block may compute that
   RK4 step itself (``held_step``, e.g. one compiled kernel).

Every output and state is checked for NaN and infinity when it is produced; the error
names the block, the signal, the runs and the time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from adcs_toolbox.core._kernels import all_finite_rows
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import positive_int, time_grid
from adcs_toolbox.errors import InputTypeError, NonFiniteSignalError, ValidationError
from adcs_toolbox.sim._legacy import output_function, update_function
from adcs_toolbox.sim.block import ContinuousBlock, StepContext
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.result import SignalMap, SimulationResult

__all__ = ["simulate"]

_EMPTY: dict = {}


class _Failures:
    """Bookkeeping of runs stopped by non-finite values (``on_nonfinite="mark"``)."""

    def __init__(self, batch: int, raise_now: bool, runs: Sequence[int]) -> None:
        self.raise_now = raise_now
        self.runs = list(runs)
        self.step = np.full(batch, -1)
        self.records: list[dict] = []

    def scrub(self, arr: np.ndarray, block: str, signal: str, t: float, k: int) -> np.ndarray:
        """Handle an array known to hold a non-finite value; return it usable."""
        flat = arr.reshape(arr.shape[0], -1)
        bad = ~np.isfinite(flat).all(axis=1)
        if self.raise_now:
            raise NonFiniteSignalError(block, signal, tuple(self.runs[i] for i in np.flatnonzero(bad)), t)
        for i in np.flatnonzero(bad & (self.step < 0)):
            self.step[i] = k
            self.records.append({"run": self.runs[i], "block": block, "signal": signal, "time": t})
        clean = arr.copy()
        clean[bad] = 0.0
        return clean


def _finite(arr: np.ndarray) -> bool:
    """True when every entry is finite (a compiled loop for ``(B, n)`` float arrays)."""
    if arr.ndim == 2 and arr.dtype == np.float64:
        return all_finite_rows(arr)
    return math.isfinite(np.asarray(arr, dtype=float).sum())


def _check_outputs(y, x, block, k, t, failures):
    """The block's outputs, checked for NaN and infinity (run-shared ones on their row 0)."""
    if not isinstance(y, dict):
        raise InputTypeError(f"Block {block.name!r} output() must return a dict, got {type(y).__name__}.")
    for port in block.outputs:
        try:
            arr = y[port.name]
        except KeyError:
            raise InputTypeError(
                f"Block {block.name!r} output() returned no {port.name!r}; its output ports are "
                f"{', '.join(p.name for p in block.outputs)} and it returned {', '.join(map(str, y)) or 'nothing'}."
            ) from None
        if arr is x or arr.base is x:  # the block's own state (or a view of it), checked when produced
            continue
        if not _finite(arr[:1] if port.name in block.shared_outputs else arr):
            y[port.name] = failures.scrub(arr, block.name, port.name, t, k)
    return y


def _checked_state(x, block, k, t, failures, checked=()):
    """``x``, scrubbed if it holds a non-finite value; arrays in ``checked`` were checked when produced."""
    if any(x is c for c in checked):
        return x
    if not _finite(x):
        x = failures.scrub(x, block.name, "<state>", t, k)
    return x


def _check_options(t_final, dt, batch, substeps, log_every, on_nonfinite, runs) -> tuple:
    """Validated simulation options: ``(t_final, dt, n_steps, batch, substeps, log_every, runs)``."""
    t_final, dt, n_steps = time_grid(t_final, dt)
    batch = positive_int(batch, "batch")
    substeps = positive_int(substeps, "substeps")
    log_every = positive_int(log_every, "log_every")
    if n_steps % log_every:
        raise ValidationError(f"Expected `log_every` to divide the {n_steps} steps, got {log_every}.")
    if on_nonfinite not in ("raise", "mark"):
        raise ValidationError(f"Expected `on_nonfinite` to be 'raise' or 'mark', got {on_nonfinite!r}.")
    runs = list(range(batch)) if runs is None else [int(r) for r in runs]
    if len(runs) != batch:
        raise ValidationError(f"Expected `runs` to hold {batch} indices (the batch), got {len(runs)}.")
    return t_final, dt, n_steps, batch, substeps, log_every, runs


class _Run:
    """One batched simulation of a diagram: the blocks' states, contexts, wiring and logs."""

    def __init__(
        self, diagram: Diagram, dt: float, batch: int, seed: int, runs: Sequence[int], failures: _Failures
    ) -> None:
        self.blocks = diagram.blocks
        self.batch = batch
        self.failures = failures
        self.ticks = [_ticks(block, dt) for block in self.blocks]
        self.states, self.contexts, self.output_fns, self.update_fns, self.wires = [], [], [], [], []
        for i, block in enumerate(self.blocks):
            rng = BatchGenerator(seed, block.name, runs)
            self.states.append(self._initial_state(block, rng))
            self.contexts.append(StepContext(rng, diagram.shared_inputs(i)))
            self.output_fns.append(output_function(block))
            self.update_fns.append(update_function(block))
            self.wires.append(
                [
                    (port.name, w.source_block, w.source_port, self._default(port, w))
                    for port, w in ((p, diagram.wiring[i][p.name]) for p in block.inputs)
                ]
            )
        self.order = diagram.order
        self.discrete = [i for i, b in enumerate(self.blocks) if not b.continuous and b.n_states]
        self.continuous = [(i, b) for i, b in enumerate(self.blocks) if isinstance(b, ContinuousBlock)]
        self.outs: list = [None] * len(self.blocks)
        self.inputs: list = [None] * len(self.blocks)

    def _initial_state(self, block, rng) -> np.ndarray:
        x = np.asarray(block.initial_state(self.batch, rng), dtype=float)
        if x.shape != (self.batch, block.n_states):
            raise ValidationError(
                f"Block {block.name!r} initial_state() returned shape {x.shape}, "
                f"expected {(self.batch, block.n_states)}."
            )
        if not np.isfinite(x).all():
            x = self.failures.scrub(x, block.name, "<state>", 0.0, 0)
        return x

    def _default(self, port, wire):
        if wire.source_block is not None:
            return None
        return np.broadcast_to(np.asarray(port.default, float), (self.batch, *port.shape))

    def gather(self, i: int) -> dict:
        """Inputs of block ``i`` from this step's outputs (or port defaults)."""
        outs = self.outs
        return {port: (outs[s][sp] if s is not None else d) for port, s, sp, d in self.wires[i]}

    def outputs(self, k: int, t: float) -> None:
        """Outputs of every block sampled at step ``k``, in the diagram's order."""
        for i in self.order:
            if k % self.ticks[i]:
                continue
            block = self.blocks[i]
            u = self.gather(i) if block.feedthrough else _EMPTY
            self.inputs[i] = u
            x = self.states[i]
            ctx = self.contexts[i]
            ctx.outputs = None
            self.outs[i] = _check_outputs(self.output_fns[i](t, x, u, ctx), x, block, k, t, self.failures)

    def update(self, k: int, t: float, dt: float) -> None:
        """Discrete blocks sampled at step ``k`` update their states."""
        for i in self.discrete:
            if k % self.ticks[i]:
                continue
            block = self.blocks[i]
            u = self.inputs[i] if block.feedthrough else self.gather(i)
            ctx = self.contexts[i]
            ctx.outputs = self.outs[i]
            x = self.states[i]
            # an unchanged state, or one that is this step's output (TRIAD's held estimate), is checked already
            new = self.update_fns[i](t, x, u, self.ticks[i] * dt, ctx)
            self.states[i] = _checked_state(new, block, k, t, self.failures, (x, *self.outs[i].values()))

    def integrate(self, k: int, t: float, dt: float, substeps: int) -> None:
        """Continuous blocks advance to ``t + dt`` by RK4 with their inputs held, then project."""
        h = dt / substeps
        for i, block in self.continuous:
            step = block.held_step(self.gather(i))
            x = self.states[i]
            for s in range(substeps):
                x = step(t + s * h, x, h)
            self.states[i] = _checked_state(block.project(x), block, k + 1, t + dt, self.failures)


class _Logs:
    """Time-major log buffers ``(T, B, ...)`` and the plan that fills them."""

    def __init__(self, run: _Run, wanted: set, n_samples: int) -> None:
        self.buffers: dict[str, np.ndarray] = {}
        self.writes = []
        for i, block in enumerate(run.blocks):
            for port in block.outputs:
                key = f"{block.name}.{port.name}"
                if key not in wanted:
                    continue
                sample = np.asarray(run.outs[i][port.name])
                if sample.shape != (run.batch, *port.shape):
                    raise ValidationError(
                        f"Block {block.name!r} output {port.name!r} has shape {sample.shape}, "
                        f"expected {(run.batch, *port.shape)}."
                    )
                self.buffers[key] = np.empty((n_samples, *sample.shape))  # time-major: one contiguous write a step
                self.writes.append((i, port.name, self.buffers[key]))

    def write(self, row: int, outs: list) -> None:
        """Store this step's outputs as sample ``row``."""
        for i, port, buffer in self.writes:
            buffer[row] = outs[i][port]

    def batch_first(self, failures: _Failures, log_every: int) -> dict:
        """Batch-first views ``(B, T, ...)`` of the buffers (no copy), failed runs NaN from their failure on."""
        logs = {key: np.swapaxes(arr, 0, 1) for key, arr in self.buffers.items()}
        for r in np.flatnonzero(failures.step >= 0):
            for arr in logs.values():
                arr[r, -(-failures.step[r] // log_every) :] = np.nan  # from the first logged sample at the failure
        return logs


def simulate(
    diagram: Diagram,
    t_final: float,
    dt: float,
    *,
    batch: int = 1,
    seed: int = 0,
    substeps: int = 1,
    log: Sequence[str] | None = None,
    log_every: int = 1,
    on_nonfinite: str = "raise",
    progress: bool = False,
    runs: Sequence[int] | None = None,
    scenario: Any = None,
) -> SimulationResult:
    """Simulate a diagram for a batch of runs on a fixed time grid.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    t_final : float
        Final time, s; a whole multiple of ``dt``.
    dt : float
        Engine step and base sample time, s.
    batch : int, keyword-only
        Number of runs B simulated together (default 1).
    seed : int, keyword-only
        Master seed of every random stream (default 0). Run ``r`` of block ``b`` draws
        from a stream keyed by ``(seed, b.name, r)``, so results do not depend on the
        batch a run is simulated in.
    substeps : int, keyword-only
        RK4 steps per engine step for continuous blocks (default 1).
    log : sequence of str, optional
        Signals to log (qualified or bare names); default: every output.
    log_every : int, keyword-only
        Log every ``log_every``-th step (default 1, every step); must divide the number
        of steps, so the final time is logged.
    on_nonfinite : {"raise", "mark"}, keyword-only
        ``"raise"`` (default) stops with :class:`NonFiniteSignalError`; ``"mark"`` marks
        the affected runs failed, NaN-fills their samples from then on, and goes on with
        the others (for Monte Carlo).
    progress : bool, keyword-only
        Show a tqdm progress bar.
    runs : sequence of int, optional
        Global indices of the runs (default ``range(batch)``); a Monte Carlo chunk
        passes its slice so that its random streams match an unchunked run.
    scenario : object, optional
        Stored on the result for reports.

    Returns
    -------
    SimulationResult
        ``time`` of shape ``(T,)`` with ``T = t_final/(dt log_every) + 1`` and signals ``(B, T, ...)``.
    """
    if not isinstance(diagram, Diagram):
        raise InputTypeError(f"Expected `diagram` to be a Diagram, got {type(diagram).__name__}.")
    t_final, dt, n_steps, batch, substeps, log_every, runs = _check_options(
        t_final, dt, batch, substeps, log_every, on_nonfinite, runs
    )
    failures = _Failures(batch, on_nonfinite == "raise", runs)
    run = _Run(diagram, dt, batch, seed, runs, failures)
    logs = _step_loop(run, _logged(diagram, log), n_steps, dt, log_every, substeps, progress)
    time = np.arange(0, n_steps + 1, log_every) * dt
    return SimulationResult(
        time,
        SignalMap(logs.batch_first(run.failures, log_every), diagram.aliases()),
        failed=failures.step >= 0,
        failures=failures.records,
        scenario=scenario,
    )


def _step_loop(run: _Run, wanted: set, n_steps: int, dt: float, log_every: int, substeps: int, progress: bool):
    """The engine's steps (see the module docs); returns the filled logs."""
    bar = tqdm(total=n_steps, desc="simulate", unit="step", disable=not progress, leave=False)
    report_every = max(1, n_steps // 100)
    logs = None
    for k in range(n_steps + 1):
        t = k * dt
        run.outputs(k, t)
        if logs is None:  # buffers shaped by the first samples; the plan then writes straight into them
            logs = _Logs(run, wanted, n_steps // log_every + 1)
        if k % log_every == 0:
            logs.write(k // log_every, run.outs)
        if k == n_steps:
            break
        run.update(k, t, dt)
        run.integrate(k, t, dt, substeps)
        if k % report_every == 0:
            bar.update(min(report_every, n_steps - bar.n))
    bar.close()
    return logs


def _ticks(block, dt: float) -> int:
    if block.sample_time is None or block.continuous:
        return 1
    ratio = block.sample_time / dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValidationError(
            f"Block {block.name!r} has sample_time {block.sample_time!r} s, which is not a "
            f"whole multiple of dt = {dt!r} s."
        )
    return n


def _logged(diagram: Diagram, log) -> set:
    every = set(diagram.signal_names())
    if log is None:
        return every
    if isinstance(log, str):
        log = [log]
    aliases = diagram.aliases()
    wanted = set()
    for name in log:
        key = name if name in every else aliases.get(name)
        if key is None:
            raise ValidationError(
                f"`log` names signal {name!r}, which the diagram does not output; "
                f"signals are {', '.join(sorted(every))}."
            )
        wanted.add(key)
    return wanted
