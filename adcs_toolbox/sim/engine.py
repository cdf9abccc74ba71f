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

Before anything is allocated the memory of the logs (and of the states and one step's
outputs) is estimated and refused past a budget (:func:`estimate_memory_bytes`,
``memory_budget``; default half the available memory, environment variable
``ADCS_TOOLBOX_MEMORY_BUDGET``). Every 50 steps the engine checks the rotation of each
continuous block against the step: when ``|ω| h`` exceeds :data:`STEP_ANGLE_LIMIT_RAD`
(``h = dt / substeps``) it warns once (:class:`~adcs_toolbox.errors.StepSizeWarning`) and
notes it in ``SimulationResult.notes``. At 0.1 rad per step the RK4 attitude of a torque-free
spin is 3e-4° off the exact one after 100 rad of rotation (16 turns); at 1 rad (100 rad/s
at dt = 0.01 s) it is 2.7° off after one second (``tests/test_rigid_body.py``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from adcs_toolbox.core._kernels import all_finite_rows
from adcs_toolbox.core.progress import tqdm
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import check_memory, positive_int, time_grid
from adcs_toolbox.errors import (
    InputTypeError,
    NonFiniteSignalError,
    ResourceLimitError,
    StepSizeWarning,
    ValidationError,
)
from adcs_toolbox.sim import compiled, engine_choice
from adcs_toolbox.sim._legacy import output_function, update_function
from adcs_toolbox.sim.block import ContinuousBlock, StepContext
from adcs_toolbox.sim.block_checks import input_error, output_array, state_array
from adcs_toolbox.sim.block_methods import derived_methods
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.memory import draw_bytes, draw_chunk, estimate_memory_bytes, logged_signals, sample_ticks
from adcs_toolbox.sim.result import SignalMap, SimulationResult

__all__ = ["simulate", "estimate_memory_bytes", "STEP_ANGLE_LIMIT_RAD", "ENGINES"]

_EMPTY: dict = {}
STEP_ANGLE_LIMIT_RAD = 0.1
"""Largest rotation per RK4 step, ``|ω| h`` in rad, before the engine warns (see the module docs)."""
_GUARD_EVERY = 50  # steps between two step-size checks
ENGINES = ("auto", "compiled", "python")  # simulate(engine=...)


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


def _check_outputs(y, x, block, k, t, failures, state_ports=frozenset()):
    """The block's outputs, checked for NaN and infinity (run-shared ones on their row 0); ``state_ports``: those
    a derived output copies from the state."""
    if not isinstance(y, dict):
        raise InputTypeError(f"Block {block.name!r} output() must return a dict, got {type(y).__name__}.")
    for port in block.outputs:
        arr = output_array(y, block, port)
        if arr is x or arr.base is x or port.name in state_ports:  # the block's own state, checked when produced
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
    runs = range(batch) if runs is None else [int(r) for r in runs]  # lazy: the memory check comes first
    if len(runs) != batch:
        raise ValidationError(f"Expected `runs` to hold {batch} indices (the batch), got {len(runs)}.")
    return t_final, dt, n_steps, batch, substeps, log_every, runs


def _initial_state(block, batch: int, rng: BatchGenerator, failures: _Failures) -> np.ndarray:
    """The block's initial states ``(B, n)``, shape-checked, non-finite rows handled by ``failures``."""
    x = np.asarray(block.initial_state(batch, rng), dtype=float)
    if x.shape != (batch, block.n_states):
        raise ValidationError(
            f"Block {block.name!r} initial_state() returned shape {x.shape}, expected {(batch, block.n_states)}."
        )
    if not np.isfinite(x).all():
        x = failures.scrub(x, block.name, "<state>", 0.0, 0)
    return x


def _step_note(name: str, rate: float, h: float, t: float, substeps: int) -> str:
    """The step-size guard's note on block ``name`` turning ``rate`` rad/s at ``t`` s with RK4 steps of ``h`` s."""
    turn = rate * h * substeps / STEP_ANGLE_LIMIT_RAD  # an infinite rate (a diverging run) has no finite cure
    cure = f"substeps >= {math.ceil(turn)} or a smaller dt" if math.isfinite(turn) else "a smaller dt"
    return (
        f"Block {name!r} turns |ω| h = {rate * h:.3g} rad per RK4 step at t = {t:.6g} s "
        f"(|ω| = {rate:.3g} rad/s, h = {h:.3g} s), over the {STEP_ANGLE_LIMIT_RAD} rad limit: the attitude "
        f"drifts from the exact motion; use {cure}."
    )


class _Run:
    """One batched simulation of a diagram: the blocks' states, contexts, wiring and logs."""

    def __init__(
        self, diagram: Diagram, dt: float, batch: int, seed: int, runs: Sequence[int], failures: _Failures
    ) -> None:
        self.blocks = diagram.blocks
        self.batch = batch
        self.failures = failures
        self.ticks = [sample_ticks(block, dt) for block in self.blocks]
        self.states, self.contexts, self.output_fns, self.update_fns, self.wires = [], [], [], [], []
        self.state_ports: list = []
        derived = [derived_methods(block) for block in self.blocks]  # of declared blocks, built once
        for i, block in enumerate(self.blocks):
            rng = BatchGenerator(seed, block.name, runs)
            self.states.append(self._initial_state(block, rng))
            self.contexts.append(StepContext(rng, diagram.shared_inputs(i)))
            self.output_fns.append(derived[i].get("output") or output_function(block))
            self.state_ports.append(getattr(self.output_fns[i], "state_ports", frozenset()))
            self.update_fns.append(derived[i].get("update") or update_function(block))
            self.wires.append(
                [
                    (port.name, w.source_block, w.source_port, self._default(port, w))
                    for port, w in ((p, diagram.wiring[i][p.name]) for p in block.inputs)
                ]
            )
        self.order = diagram.order
        self.discrete = [i for i, b in enumerate(self.blocks) if not b.continuous and b.n_states]
        self.continuous: list[tuple[Any, ...]] = [
            (i, b, *(derived[i].get(m) or getattr(b, m) for m in ("held_step", "project", "rotation_rate")))
            for i, b in enumerate(self.blocks)
            if isinstance(b, ContinuousBlock)
        ]
        self.outs: list = [None] * len(self.blocks)
        self.inputs: list = [None] * len(self.blocks)
        self.warned: set = set()
        self.notes: list = []
        self.substeps = 1

    def _initial_state(self, block, rng) -> np.ndarray:
        return _initial_state(block, self.batch, rng, self.failures)

    def _default(self, port, wire):
        if wire.source_block is not None:
            return None
        # a writable C array, as every block output is: the kernels it feeds see one array type
        return np.array(np.broadcast_to(np.asarray(port.default, float), (self.batch, *port.shape)), order="C")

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
            try:
                y = self.output_fns[i](t, x, u, ctx)
            except KeyError as exc:
                raise input_error(block, exc, "output") from exc
            self.outs[i] = _check_outputs(y, x, block, k, t, self.failures, self.state_ports[i])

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
            try:
                new = state_array(self.update_fns[i](t, x, u, self.ticks[i] * dt, ctx), x, block, "update()")
            except KeyError as exc:
                raise input_error(block, exc, "update") from exc
            self.states[i] = _checked_state(new, block, k, t, self.failures, (x, *self.outs[i].values()))

    def guard(self, t: float, h: float) -> None:
        """Warn (once per block) when a continuous block turns more than the limit in one RK4 step."""
        for i, block, _, _, rotation_rate in self.continuous:
            rate = rotation_rate(self.states[i])
            if rate is None or rate * h <= STEP_ANGLE_LIMIT_RAD or block.name in self.warned:
                continue
            self.warned.add(block.name)
            note = _step_note(block.name, rate, h, t, self.substeps)
            self.notes.append(note)
            warnings.warn(note, StepSizeWarning, stacklevel=5)

    def integrate(self, k: int, t: float, dt: float, substeps: int) -> None:
        """Continuous blocks advance to ``t + dt`` by RK4 with their inputs held, then project."""
        h = dt / substeps
        if k % _GUARD_EVERY == 0:
            self.guard(t, h)
        for i, block, held_step, project, _ in self.continuous:
            step = held_step(self.gather(i))
            x = self.states[i]
            for s in range(substeps):
                x = step(t + s * h, x, h)
            x = state_array(project(x), self.states[i], block, "derivative() (through its RK4 step)")
            self.states[i] = _checked_state(x, block, k + 1, t + dt, self.failures)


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
        return _batch_first(self.buffers, failures, log_every)


def _batch_first(buffers: dict, failures: _Failures, log_every: int) -> dict:
    """Batch-first views ``(B, T, ...)`` of time-major buffers (no copy), failed runs NaN from their failure on."""
    logs = {key: np.swapaxes(arr, 0, 1) for key, arr in buffers.items()}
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
    memory_budget: float | None = None,
    engine: str = "auto",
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
    memory_budget : float, optional, keyword-only
        Bytes the simulation may allocate (default: ``ADCS_TOOLBOX_MEMORY_BUDGET``, else half
        the available memory); past it the run is refused before it starts.
    engine : {"auto", "compiled", "python"}, keyword-only
        ``"auto"`` (default): of the compiled loop (:mod:`adcs_toolbox.sim.compiled`) and the Python loop,
        the one whose estimated wall time for this run is smaller — compiling (or loading from the disk
        cache) and the run's steps (:mod:`adcs_toolbox.sim.engine_choice`); the Python loop when a block
        has no compiled step. The compiled loop draws its noise ahead for at most 512 MiB of it at a
        time (a large batch in chunks of runs: the same numbers).
        ``result.engine`` says which ran, ``result.engine_reason`` why.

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
    options = dict(on_nonfinite=on_nonfinite, log=log, progress=progress, memory_budget=memory_budget)
    return _simulate_on(diagram, (n_steps, dt, log_every, substeps), batch, seed, runs, options, engine, scenario)


def _simulate_on(diagram: Diagram, grid: tuple, batch: int, seed: int, runs, options: dict, engine: str, scenario):
    """:func:`simulate` once its options are checked: pick the engine, run, and build the result."""
    n_steps, dt, log_every, _ = grid
    on_nonfinite, log, progress, memory_budget = (
        options[k] for k in ("on_nonfinite", "log", "progress", "memory_budget")
    )
    loop, reason, costs = _engine_choice(diagram, engine, batch, grid)
    ran = "compiled" if loop[0] is not None else "python"
    with engine_choice.watch() as watched, engine_choice.kernel_mode(ran, costs, batch, n_steps):
        buffers, fails, notes, first_call = _run_checked(
            diagram, grid, batch, seed, runs, on_nonfinite, log, progress, memory_budget, loop
        )
    if costs is not None:  # the structure's measured cost on the engine that ran refines later estimates
        engine_choice.record(costs[0], ran, costs[1], batch, n_steps, watched)
    return SimulationResult(
        np.arange(0, n_steps + 1, log_every) * dt,
        SignalMap(_batch_first(buffers, fails, log_every), diagram.aliases()),
        **dict(failed=fails.step >= 0, failures=fails.records, scenario=scenario, notes=notes),
        **dict(engine="compiled" if ran == "compiled" else f"python ({reason})", engine_reason=reason),
        **dict(compile_seconds=first_call, ports=diagram.output_ports()),
    )


def _engine_choice(diagram: Diagram, engine: str, batch: int, grid: tuple) -> tuple:
    """``(loop, reason, costs)``: ``loop`` as :func:`compiled.plan` gives it (``(None, None, why)`` for the Python
    loop), why that engine, and ``(structure, EngineCosts)`` when ``"auto"`` estimated them (else None)."""
    n_steps, _, _, substeps = grid
    if engine not in ENGINES:
        raise ValidationError(f"Expected `engine` to be 'auto', 'compiled' or 'python', got {engine!r}.")
    if engine == "python":
        return (None, None, "engine='python'"), "engine='python'", None
    loop = compiled.plan(diagram)
    if loop[0] is None and engine == "compiled":
        raise ValidationError(f"engine='compiled' cannot compile the diagram: {loop[2]}.")
    if loop[0] is None:
        return loop, loop[2], None
    if engine == "compiled":
        return loop, "engine='compiled'", None
    key = loop[0].source  # the generated source: one per structure
    costs = engine_choice.estimate(diagram, loop[1], loop[0], key, substeps)
    chosen, reason = engine_choice.choose(costs, batch, n_steps)
    return (loop if chosen == "compiled" else (None, None, reason)), reason, (key, costs)


def _run_checked(diagram, grid, batch, seed, runs, on_nonfinite, log, progress, memory_budget, loop) -> tuple:
    """The memory check, then the run: ``(buffers, failures, notes, first-call s)``; out of memory said in a line."""
    n_steps, dt, log_every, substeps = grid
    n_samples = n_steps // log_every + 1
    chunk = batch if loop[0] is None else draw_chunk(diagram, loop[1], batch, n_steps, dt, memory_budget)
    drawn = 0 if loop[0] is None else draw_bytes(diagram, loop[1], chunk, n_steps, dt)
    check_memory(
        estimate_memory_bytes(diagram, n_samples, batch, log) + drawn,
        f"The simulation's logs ({batch} run(s) x {n_samples} samples)" + (" and random numbers" if drawn else ""),
        "log fewer signals (`log`) or every n-th step (`log_every`), shorten `t_final`, simulate fewer runs "
        "at once (`batch`)" + (", or use engine='python' (it draws as it goes)" if drawn else ""),
        memory_budget,
    )
    failures = _Failures(batch, on_nonfinite == "raise", runs)
    try:
        if loop[0] is not None:
            out = _compiled_run(
                loop, diagram, grid, (batch, chunk), seed, runs, failures, logged_signals(diagram, log), progress
            )
            return out[0], failures, out[1], out[2]
        run = _Run(diagram, dt, batch, seed, runs, failures)
        run.substeps = substeps
        logs = _step_loop(run, logged_signals(diagram, log), n_steps, dt, log_every, substeps, progress)
        return logs.buffers, failures, run.notes, 0.0
    except MemoryError as exc:
        if isinstance(exc, ResourceLimitError):
            raise
        raise ResourceLimitError(
            f"Out of memory simulating {batch} run(s) x {n_samples} logged samples; log fewer signals (`log`) "
            "or every n-th step (`log_every`), or simulate fewer runs at once (`batch`)."
        ) from None


def _compiled_args(diagram: Diagram, specs: list, states: list, wanted: set, n_samples: int) -> tuple:
    """The compiled loop's per-block arguments (states, parameters, input defaults, draws, log buffers), the logs,
    the flags of the logged ports (every port has a buffer: unlogged ones a dummy the loop never writes) and where
    each block's draws go in the arguments (None there: :func:`_with_draws` puts a chunk's draws in)."""
    args: list = []
    draw_at: list = []
    buffers: dict = {}
    flags: list = []
    batch = states[0].shape[0]
    for i, (block, spec) in enumerate(zip(diagram.blocks, specs)):
        args.append(np.array(states[i], dtype=float, order="C"))  # a copy: the loop writes the final states
        for j, (value, batched) in enumerate(zip(spec.params, spec.batched)):
            if batched and value.shape[0] not in (1, batch):
                raise ValidationError(
                    f"Block {block.name!r}: its compiled parameter {j} is a per-run table of {value.shape[0]} rows; "
                    f"expected 1 (all runs) or {batch} (one per run)."
                )
            args.append(np.ascontiguousarray(value) if batched else value)
        for port in block.inputs:
            if diagram.wiring[i][port.name].source_block is None:
                args.append(np.array(port.default, dtype=float).reshape(1, *(port.shape or (1,))))
        draw_at.append(len(args))
        args += [None] * len(spec.draws)
        for port in block.outputs:
            key = f"{block.name}.{port.name}"
            if key in wanted:
                run_major = np.empty((batch, n_samples, *port.shape))  # each run writes its own block of rows
                args.append(run_major)
                buffers[key] = np.swapaxes(run_major, 0, 1)  # time-major views, as the Python loop's buffers
            else:
                args.append(np.empty((1, 1, *port.shape)))  # never written: its flag is off
            flags.append(key in wanted)
    return args, buffers, np.array(flags, dtype=np.bool_), draw_at


def _with_draws(args: list, draw_at: list, draws: list) -> list:
    """The loop's arguments with each block's draws (a chunk's rows) at their places."""
    out = list(args)
    for at, rows in zip(draw_at, draws):
        out[at : at + len(rows)] = rows
    return out


def _compiled_run(loop, diagram, grid, sizes, seed, runs, failures, wanted, progress) -> tuple:
    """Run the compiled loop of the diagram: ``(buffers, notes, seconds of a first call)`` (:mod:`.compiled`).

    ``sizes`` is ``(B, chunk)``: the random numbers are drawn ahead for ``chunk`` runs at a time
    (each run's own streams: the numbers of an unchunked run), the loop run over each chunk in turn.
    """
    program, specs, _ = loop
    n_steps, dt, log_every, substeps = grid
    batch, chunk = sizes
    blocks = diagram.blocks
    rngs = [BatchGenerator(seed, b.name, runs) for b in blocks]
    states = [_initial_state(b, batch, rng, failures) for b, rng in zip(blocks, rngs)]
    ticks = np.array([sample_ticks(b, dt) for b in blocks], dtype=np.int64)
    args, buffers, logged, draw_at = _compiled_args(diagram, specs, states, wanted, n_steps // log_every + 1)
    n_cont = max(1, sum(b.continuous for b in blocks))
    seq, check, when = np.full(batch, -1, np.int64), np.full(batch, -1, np.int64), np.zeros(batch)
    guard_k, guard_rate = np.full((batch, n_cont), -1, np.int64), np.zeros((batch, n_cont))
    options = (n_steps, dt, substeps, log_every, failures.raise_now, ticks, STEP_ANGLE_LIMIT_RAD, _GUARD_EVERY, logged)
    bar = tqdm(total=batch, desc="simulate (compiled)", unit="run", leave=False) if progress else None
    first_call = 0.0
    for c0 in range(0, batch, chunk):
        c1 = min(batch, c0 + chunk)
        draws = [
            compiled.draw_rows(
                spec, rng if chunk == batch else rng.subset(c0, c1), n_steps // n + 1, (n_steps - 1) // n + 1, n * dt
            )
            for spec, rng, n in zip(specs, rngs, ticks.tolist())
        ]
        chunk_args = _with_draws(args, draw_at, draws)
        tail = (failures.step, seq, check, when, guard_k, guard_rate)
        first_call += compiled.call(program, range(c0, c1), (*options, *chunk_args, *tail), bar)
        del draws, chunk_args  # the next chunk's numbers replace these
    if bar is not None:
        bar.close()
    new = np.flatnonzero(seq >= 0)
    n_checks = max(1, len(program.checks))
    # raising, the Python loop stops at the first failure: only the guard's crossings before it are noted
    stop = int(seq[new].min()) if new.size and failures.raise_now else (n_steps + 1) * n_checks
    notes = _compiled_notes(
        blocks,
        np.where(guard_k >= 0, guard_k * n_checks + program.guard_at, -1),
        guard_rate,
        dt,
        substeps,
        stop,
        n_checks,
    )
    for r in sorted(new, key=lambda r: (seq[r], r)):
        i, signal = program.checks[check[r]]
        if failures.raise_now:
            bad = new[seq[new] == seq[r]]
            raise NonFiniteSignalError(blocks[i].name, signal, tuple(failures.runs[j] for j in bad), float(when[r]))
        failures.records.append({"run": failures.runs[r], "block": blocks[i].name, "signal": signal, "time": when[r]})
    return buffers, notes, first_call


def _compiled_notes(blocks, guard_seq, guard_rate, dt, substeps, stop, n_checks) -> list:
    """The step-size guard's notes (and warnings) from the runs' first crossings (``guard_seq`` in check order,
    negative for none) that come no later than the check ``stop``."""
    h = dt / substeps
    events = []
    for c, block in enumerate(b for b in blocks if b.continuous):
        hit = guard_seq[:, c] >= 0
        if hit.any() and guard_seq[hit, c].min() <= stop:
            first = int(guard_seq[hit, c].min())
            events.append((first, c, block.name, float(guard_rate[guard_seq[:, c] == first, c].max())))
    notes = []
    for first, _, name, rate in sorted(events):
        notes.append(_step_note(name, rate, h, (first // n_checks) * dt, substeps))
        warnings.warn(notes[-1], StepSizeWarning, stacklevel=5)
    return notes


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
