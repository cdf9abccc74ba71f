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
from functools import partial
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from adcs_toolbox.core import compiled
from adcs_toolbox.core._compiled_checks import all_finite_rows
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import positive_int, time_grid
from adcs_toolbox.errors import InputTypeError, NonFiniteSignalError, ValidationError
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
            raise NonFiniteSignalError(block, signal, [self.runs[i] for i in np.flatnonzero(bad)], t)
        for i in np.flatnonzero(bad & (self.step < 0)):
            self.step[i] = k
            self.records.append({"run": self.runs[i], "block": block, "signal": signal, "time": t})
        clean = arr.copy()
        clean[bad] = 0.0
        return clean


def _finite_numpy(arr: np.ndarray) -> bool:
    """True when every entry is finite; a zero-stride batch view (one value shared by all runs) reads row 0."""
    return math.isfinite((arr[:1] if arr.strides[0] == 0 else arr).sum())


def _finite_compiled(arr: np.ndarray) -> bool:
    """As :func:`_finite_numpy`, with a compiled loop for ``(B, n)`` float arrays."""
    if arr.ndim == 2 and arr.dtype == np.float64:
        return all_finite_rows(arr[:1] if arr.strides[0] == 0 else arr)
    return _finite_numpy(arr)


def _check_outputs(y, x, block, k, t, failures, finite):
    if not isinstance(y, dict):
        raise InputTypeError(f"Block {block.name!r} output() must return a dict, got {type(y).__name__}.")
    for port in block.outputs:
        arr = y[port.name]
        if arr is x or arr.base is x:  # the block's own state (or a view of it), checked when produced
            continue
        if not finite(arr):
            y[port.name] = failures.scrub(arr, block.name, port.name, t, k)
    return y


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
        of steps, so the final time is logged. A Monte Carlo that keeps summaries of a few
        samples logs less memory (first writes to fresh memory dominate at large B).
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
    failures = _Failures(batch, on_nonfinite == "raise", runs)
    finite = _finite_compiled if compiled.enabled() else _finite_numpy

    blocks = diagram.blocks
    ticks, states, output_fns, update_fns, uses_y, wires = [], [], [], [], [], []
    for i, block in enumerate(blocks):
        rng = BatchGenerator(seed, block.name, runs)
        ticks.append(_ticks(block, dt))
        x = np.asarray(block.initial_state(batch, rng), dtype=float)
        if x.shape != (batch, block.n_states):
            raise ValidationError(
                f"Block {block.name!r} initial_state() returned shape {x.shape}, expected {(batch, block.n_states)}."
            )
        if not np.isfinite(x).all():
            x = failures.scrub(x, block.name, "<state>", 0.0, 0)
        states.append(x)
        output_fns.append(partial(block.output, rng=rng) if block.uses_rng else block.output)
        update_fns.append(partial(block.update, rng=rng) if block.uses_rng else block.update)
        uses_y.append(block.update_uses_output)
        wires.append(
            [
                (
                    port.name,
                    w.source_block,
                    w.source_port,
                    None
                    if w.source_block is not None
                    else np.broadcast_to(np.asarray(port.default, float), (batch, *port.shape)),
                )
                for port, w in ((p, diagram.wiring[i][p.name]) for p in block.inputs)
            ]
        )

    wanted = _logged(diagram, log)
    logs: dict[str, np.ndarray] = {}
    log_plan = [[(p.name, f"{b.name}.{p.name}") for p in b.outputs if f"{b.name}.{p.name}" in wanted] for b in blocks]
    component_major: set[str] = set()  # logs stored (T, n, B), matching a component-major signal

    order = diagram.order
    discrete = [i for i, b in enumerate(blocks) if not b.continuous and b.n_states]
    continuous = [i for i, b in enumerate(blocks) if b.continuous]
    outs: list = [None] * len(blocks)
    inputs: list = [None] * len(blocks)
    h = dt / substeps
    bar = tqdm(total=n_steps, desc="simulate", unit="step", disable=not progress, leave=False)
    report_every = max(1, n_steps // 100)

    def gather(i):
        return {port: (outs[s][sp] if s is not None else d) for port, s, sp, d in wires[i]}

    for k in range(n_steps + 1):
        t = k * dt
        for i in order:
            if k % ticks[i]:
                continue
            block = blocks[i]
            u = gather(i) if block.feedthrough else _EMPTY
            inputs[i] = u
            x = states[i]
            outs[i] = _check_outputs(output_fns[i](t, x, u), x, block, k, t, failures, finite)
        if k == 0:  # buffers laid out like the first samples; the plan then writes straight into them
            writes = []
            for i, plan in enumerate(log_plan):
                shapes = {p.name: p.shape for p in blocks[i].outputs}
                for port, key in plan:
                    sample = np.asarray(outs[i][port])
                    if sample.shape != (batch, *shapes[port]):
                        raise ValidationError(
                            f"Block {blocks[i].name!r} output {port!r} has shape {sample.shape}, "
                            f"expected {(batch, *shapes[port])}."
                        )
                    logs[key] = _log_buffer(sample, n_steps // log_every + 1, key, component_major)
                    writes.append((i, port, logs[key], key in component_major))
        if k % log_every == 0:
            row = k // log_every
            for i, port, buffer, transposed in writes:
                buffer[row] = outs[i][port].T if transposed else outs[i][port]
        if k == n_steps:
            break
        for i in discrete:
            if k % ticks[i]:
                continue
            block = blocks[i]
            u = inputs[i] if block.feedthrough else gather(i)
            extra = {"y": outs[i]} if uses_y[i] else _EMPTY
            x = states[i]
            # an unchanged state, or one that is this step's output (TRIAD's held estimate), is checked already
            states[i] = _checked_state(
                update_fns[i](t, x, u, ticks[i] * dt, **extra), block, k, t, failures, finite, (x, *outs[i].values())
            )
        for i in continuous:
            block = blocks[i]
            step = block.held_step(gather(i))
            x = states[i]
            for s in range(substeps):
                x = step(t + s * h, x, h)
            states[i] = _checked_state(block.project(x), block, k + 1, t + dt, failures, finite)
        if k % report_every == 0:
            bar.update(min(report_every, n_steps - bar.n))
    bar.close()

    # batch-first views of the time-major buffers: no copy (a transpose copy of every
    # signal cost more than the simulation at B = 200)
    logs = {
        key: arr.transpose(2, 0, 1) if key in component_major else np.swapaxes(arr, 0, 1) for key, arr in logs.items()
    }
    failed = failures.step >= 0
    for r in np.flatnonzero(failed):
        for arr in logs.values():
            arr[r, -(-failures.step[r] // log_every) :] = np.nan  # from the first logged sample at or after the failure
    time = np.arange(0, n_steps + 1, log_every) * dt
    return SimulationResult(
        time,
        SignalMap(logs, diagram.aliases()),
        failed=failed,
        failures=failures.records,
        scenario=scenario,
    )


def _log_buffer(sample: np.ndarray, n_samples: int, key: str, component_major: set) -> np.ndarray:
    """A time-major buffer for one logged signal, laid out like its first sample.

    Each step writes one sample contiguously: ``(T, B, ...)`` for run-major signals,
    ``(T, n, B)`` for component-major ``(B, n)`` ones (the rigid body's state and what is
    computed from it), whose run-major copy cost ten times more on first touch.
    """
    if sample.ndim == 2 and sample.shape[1] > 1 and sample.T.flags.c_contiguous and not sample.flags.c_contiguous:
        component_major.add(key)
        return np.empty((n_samples, sample.shape[1], sample.shape[0]))
    return np.empty((n_samples, *sample.shape))


def _checked_state(x, block, k, t, failures, finite, checked=()):
    """``x``, scrubbed if it holds a non-finite value; arrays in ``checked`` were checked when produced."""
    if any(x is c for c in checked):
        return x
    if not finite(x):
        x = failures.scrub(x, block.name, "<state>", t, k)
    return x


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
