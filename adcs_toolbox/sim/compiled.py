"""The compiled engine: a diagram whose blocks all give kernels, run as one numba loop.

When every block of a diagram returns a :class:`~adcs_toolbox.sim.block.CompiledStep`
from ``compiled()``, :func:`plan` writes the Python source of one step loop for the
diagram's *structure* — the blocks' kernels, the wiring, the port and state sizes, the
logged signals — and compiles it with ``numba.njit(cache=True)``. The loop does what the
Python engine (:mod:`adcs_toolbox.sim.engine`) does, in the same order, over the runs
one at a time:

1. outputs of the blocks sampled at ``t_k``, in the diagram's order (zero-order hold
   between samples: a block's output buffers keep their values), each checked for NaN
   and infinity;
2. logging every ``log_every``-th step (into run-major ``(B, T, ...)`` buffers);
3. discrete updates at their samples (``dt`` = the block's sample period), checked;
4. every 50 steps the step-size guard; continuous blocks take ``substeps`` RK4 steps
   with their inputs held, are projected and checked.

The kernels are the blocks' own (the ones their Python methods call), so a run gives the
same bits in both engines, in any batch. Parameter values are arguments of the compiled
loop, not constants in it: a parameter sweep reuses one compilation. Compiled loops are
kept in memory by structure, and numba caches them on disk (the generated source is
written under :func:`cache_dir`, named by a hash of itself and of the kernels' source
files, so a changed kernel compiles anew).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

import adcs_toolbox.core._kernels
from adcs_toolbox.core._kernels import all_finite, kernel
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.sim.block import CompiledStep, Draw
from adcs_toolbox.sim.diagram import Diagram

__all__ = ["CompiledLoop", "plan", "cache_dir", "compile_stats", "draw_rows"]

_LOOPS: dict = {}  # structure key -> CompiledLoop
_STATS = {"compiled": 0, "reused": 0}


@kernel
def _fail(fail_step, fail_seq, fail_check, fail_time, b, step, seq, check, t) -> None:
    """Record run ``b``'s first non-finite value: engine step, detection order, check index, time (s)."""
    if fail_step[b] < 0:
        fail_step[b] = step
        fail_seq[b] = seq
        fail_check[b] = check
        fail_time[b] = t


@dataclass
class CompiledLoop:
    """A compiled step loop of one diagram structure.

    Attributes
    ----------
    function : callable
        The numba dispatcher of the generated loop.
    source : str
        Its Python source.
    checks : list of (int, str)
        Block index and signal name of each finiteness check, in the loop's order.
    guard_at : int
        Checks of a step that come before its step-size guard.
    compile_seconds : float or None
        Wall time of its first call (compilation, or loading numba's disk cache), s.
    """

    function: object
    source: str
    checks: list
    guard_at: int
    compile_seconds: float | None = None


def cache_dir() -> Path:
    """Directory of the generated loops' sources (numba caches their machine code beside them).

    Returns
    -------
    pathlib.Path
        ``ADCS_TOOLBOX_ENGINE_CACHE`` if set, else ``<user cache>/adcs_toolbox/engine``.
    """
    env = os.environ.get("ADCS_TOOLBOX_ENGINE_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "adcs_toolbox" / "engine"


def compile_stats() -> dict:
    """How many loops were compiled and how many calls reused one, in this process.

    Returns
    -------
    dict
        ``{"compiled": int, "reused": int}``.
    """
    return dict(_STATS)


def _kernels_of(spec: CompiledStep) -> tuple:
    return (spec.output, spec.update, spec.step, spec.project, spec.rate)


def fallback_reason(diagram: Diagram, specs: list) -> str | None:
    """Why the diagram cannot compile (naming the block), or None when it can.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    specs : list
        ``block.compiled()`` of each block.

    Returns
    -------
    str or None
    """
    for block, spec in zip(diagram.blocks, specs):
        kind = type(block).__name__
        if spec is None:
            return f"block {block.name!r} ({kind}) provides no compiled step"
        if not isinstance(spec, CompiledStep):
            return f"block {block.name!r} ({kind}) compiled() returned {type(spec).__name__}, not a CompiledStep"
        if block.continuous and spec.step is None:
            return f"block {block.name!r} ({kind}) is continuous and its compiled step has no RK4 `step` kernel"
        views = {name for name, _, _ in spec.state_outputs}
        if spec.output is None and any(p.name not in views for p in block.outputs):
            return f"block {block.name!r} ({kind}) computes outputs but its compiled step has no `output` kernel"
        if spec.state_outputs and not block.continuous:  # a view would show a new state before the next sample
            return f"block {block.name!r} ({kind}) is discrete and has state_outputs (only continuous blocks may)"
        if spec.draws and block.continuous:
            return f"block {block.name!r} ({kind}) is continuous and draws random numbers (only discrete blocks may)"
        if not all(isinstance(d, Draw) for d in spec.draws):
            return f"block {block.name!r} ({kind}) has compiled draws that are not Draw entries"
    return None


def draw_rows(spec: CompiledStep, rng: BatchGenerator, n_output: int, n_update: int, period: float) -> list:
    """A block's random numbers for a whole simulation, drawn as its Python methods draw them.

    Parameters
    ----------
    spec : CompiledStep
        The block's compiled step (its :attr:`~CompiledStep.draws`).
    rng : BatchGenerator
        The block's streams, after ``initial_state``.
    n_output, n_update : int
        The block's output and update samples (at each sample the output draws come first).
    period : float
        The block's sample period, s (the ``sqrt_dt`` scales).

    Returns
    -------
    list of numpy.ndarray
        One array per draw: ``(n_samples, B, *tail)``, or ``(1, 1, *tail)`` for a constant.
    """
    drawn = [j for j, d in enumerate(spec.draws) if d.kind != "constant"]
    drawn.sort(key=lambda j: spec.draws[j].phase != "output")  # stable: the output's draws first
    calls = []
    for j in drawn:
        d = spec.draws[j]
        calls.append((d.kind, tuple(d.tail), d.scale * math.sqrt(period) if d.sqrt_dt else d.scale))
    counts = [n_output if spec.draws[j].phase == "output" else n_update for j in drawn]
    rows = dict(zip(drawn, rng.draw_rounds(calls, counts)))  # each sample: the output draws, then the update's
    return [rows[j] if j in rows else np.full((1, 1, *d.tail), float(d.value)) for j, d in enumerate(spec.draws)]


def _structure(diagram: Diagram, specs: list, wanted: frozenset) -> tuple:
    """The key of a diagram's compiled loop: what the generated source depends on."""
    parts = [diagram.order, tuple(sorted(wanted))]
    for i, (block, spec) in enumerate(zip(diagram.blocks, specs)):
        wires = tuple((p.name, p.shape, diagram.wiring[i][p.name]) for p in block.inputs)
        outs = tuple((p.name, p.shape, p.name in block.shared_outputs) for p in block.outputs)
        parts.append(
            (block.name, block.continuous, block.n_states, wires, outs, spec.state_outputs)
            + (len(spec.params), spec.batched, tuple(spec.work_shape), _kernels_of(spec))
            + (tuple(d.phase for d in spec.draws),)
        )
    return tuple(parts)


class _Source:
    """The generated loop's source, line by line, and the names it binds."""

    def __init__(self, diagram: Diagram, specs: list, wanted: frozenset) -> None:
        self.diagram, self.specs, self.wanted = diagram, specs, wanted
        self.lines: list[str] = []
        self.globals: dict = {"np": np, "_finite": all_finite, "_fail": _fail}
        self.checks: list = []  # (block index, signal), in the loop's order
        self.args: list[str] = []
        self.logs: list = []  # (block index, port, variable)
        self.guard_at = 0

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)

    def out_var(self, i: int, port: str) -> str:
        return f"y{i}_{port}"

    def computed(self, i: int) -> list:
        """The output ports of block ``i`` its ``output`` kernel writes (not state columns)."""
        views = {name for name, _, _ in self.specs[i].state_outputs}
        return [p for p in self.diagram.blocks[i].outputs if p.name not in views]

    def inputs(self, i: int) -> str:
        """The block's input rows, as flat call arguments (each followed by ``, ``)."""
        names = []
        for port in self.diagram.blocks[i].inputs:
            w = self.diagram.wiring[i][port.name]
            names.append(f"u{i}_{port.name}" if w.source_block is None else self.out_var(w.source_block, w.source_port))
        return "".join(n + ", " for n in names)

    def params(self, i: int) -> str:
        return "".join(f"p{i}_{j}, " for j in range(len(self.specs[i].params)))

    def draws(self, i: int, phase: str) -> str:
        """The sample's rows of the block's draws of ``phase`` (a constant row has a leading axis of 1)."""
        return "".join(f"r{i}_{j}[sm{i} if r{i}_{j}.shape[0] > 1 else 0], " for j in self.specs[i].phase_draws(phase))

    def sampled(self) -> list:
        """Blocks with a kernel at their samples (an output or an update), by index."""
        return [
            i
            for i, (b, spec) in enumerate(zip(self.diagram.blocks, self.specs))
            if not b.continuous and (spec.output is not None or (b.n_states and spec.update is not None))
        ]

    def check(self, depth: int, i: int, signal: str, var: str, step: str, t: str) -> None:
        """A finiteness check of ``var``; on failure record it, stop the run (raise) or zero it (mark)."""
        c = len(self.checks)
        self.checks.append((i, signal))
        self.emit(depth, f"if not _finite({var}):")
        self.emit(
            depth + 1, f"_fail(fail_step, fail_seq, fail_check, fail_time, b, {step}, k * NCHECK + {c}, {c}, {t})"
        )
        self.emit(depth + 1, "if raise_now:")
        self.emit(depth + 2, "break")
        self.emit(depth + 1, f"{var}[:] = 0.0")


def _bind(src: _Source) -> None:
    """Arguments and kernels of the loop."""
    d = src.diagram
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        src.args.append(f"X{i}")
        src.args += [f"P{i}_{j}" for j in range(len(spec.params))]
        for name, kern in zip(("output", "update", "step", "project", "rate"), _kernels_of(spec)):
            if kern is not None:
                src.globals[f"K{i}_{name}"] = kern
        for port in block.inputs:
            if d.wiring[i][port.name].source_block is None:
                src.args.append(f"d{i}_{port.name}")
        src.args += [f"D{i}_{j}" for j in range(len(spec.draws))]
        for port in block.outputs:
            if f"{block.name}.{port.name}" in src.wanted:
                var = f"L{i}_{port.name}"
                src.args.append(var)
                src.logs.append((i, port, var))
    src.args += ["fail_step", "fail_seq", "fail_check", "fail_time", "guard_k", "guard_rate"]


def _in_place(src: _Source) -> set:
    """Continuous blocks that step their state in place: the only continuous block, reading no column of it."""
    d = src.diagram
    cont = [i for i, b in enumerate(d.blocks) if b.continuous]
    if len(cont) != 1:
        return set()
    i = cont[0]
    views = {name for name, _, _ in src.specs[i].state_outputs}
    reads_itself = any(
        w.source_block == i and w.source_port in views for w in (d.wiring[i][p.name] for p in d.blocks[i].inputs)
    )
    return set() if reads_itself else {i}


def _buffers(src: _Source, depth: int) -> None:
    """Work buffers and output rows, allocated once per call (outputs of a block: slices of one row)."""
    d = src.diagram
    in_place = _in_place(src)
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        n = block.n_states
        src.emit(depth, f"xs{i} = np.zeros({n})")
        if not block.continuous and spec.update is not None:
            src.emit(depth, f"xn{i} = np.zeros({n})")
        if block.continuous:
            src.emit(depth, f"wk{i} = np.zeros({tuple(spec.work_shape)})")
            src.emit(depth, f"xw{i} = xs{i}" if i in in_place else f"xw{i} = np.zeros({n})")
        views = {name: (a, z) for name, a, z in spec.state_outputs}
        for port in block.outputs:
            if port.name in views:
                a, z = views[port.name]
                src.emit(depth, f"{src.out_var(i, port.name)} = xs{i}[{a}:{z}]")
        sizes = [_size(p) for p in src.computed(i)]
        if sizes:
            src.emit(depth, f"yb{i} = np.zeros({sum(sizes)})")
        start = 0
        for port, size in zip(src.computed(i), sizes):
            row = f"yb{i}[{start}:{start + size}]"
            if len(port.shape) > 1:
                row += f".reshape({tuple(port.shape)})"
            src.emit(depth, f"{src.out_var(i, port.name)} = {row}")
            start += size
        for port in block.inputs:
            if d.wiring[i][port.name].source_block is None:
                src.emit(depth, f"u{i}_{port.name} = d{i}_{port.name}[0]")


def _size(port) -> int:
    return int(np.prod(port.shape, dtype=np.int64)) if port.shape else 1


def _per_run_start(src: _Source, depth: int) -> None:
    for i, spec in enumerate(src.specs):
        src.emit(depth, f"xs{i}[:] = X{i}[b]")
        for j, batched in enumerate(spec.batched):
            cut = f"P{i}_{j}[b if P{i}_{j}.shape[0] > 1 else 0]" if batched else f"P{i}_{j}"
            src.emit(depth, f"p{i}_{j} = {cut}")
        for j in range(len(spec.draws)):
            src.emit(depth, f"r{i}_{j} = D{i}_{j}[:, b if D{i}_{j}.shape[1] > 1 else 0]")


def _outputs(src: _Source, depth: int) -> None:
    """Sampled outputs, one finiteness check per block (the ports are checked one by one only on failure)."""
    d = src.diagram
    for i in d.order:
        spec = src.specs[i]
        if spec.output is None:
            continue
        computed = src.computed(i)
        ys = ", ".join(src.out_var(i, p.name) for p in computed)
        u = src.inputs(i)  # every input; a block without feed-through must not read them in output()
        src.emit(depth, f"if k == nx{i}:")
        src.emit(depth + 1, f"K{i}_output(t, xs{i}, {u}{src.params(i)}{src.draws(i, 'output')}{ys})")
        if not computed:
            continue
        src.emit(depth + 1, f"if not _finite(yb{i}):")
        for p in computed:
            var = src.out_var(i, p.name)
            src.check(depth + 2, i, p.name, var if len(p.shape) <= 1 else f"{var}.reshape(-1)", "k", "t")


def _updates(src: _Source, depth: int) -> None:
    d = src.diagram
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        if block.continuous or not block.n_states or spec.update is None:
            continue
        src.emit(depth, f"if k == nx{i}:")
        rows = src.draws(i, "update")
        src.emit(depth + 1, f"K{i}_update(t, xs{i}, {src.inputs(i)}{src.params(i)}{rows}ticks[{i}] * dt, xn{i})")
        src.check(depth + 1, i, "<state>", f"xn{i}", "k", "t")
        src.emit(depth + 1, f"xs{i}[:] = xn{i}")


def _integrate(src: _Source, depth: int) -> None:
    d = src.diagram
    cont = [i for i, b in enumerate(d.blocks) if b.continuous]
    in_place = _in_place(src)
    src.guard_at = len(src.checks)
    guarded = [(c, i) for c, i in enumerate(cont) if src.specs[i].rate is not None]
    if guarded:
        src.emit(depth, "if k == ng:")
        src.emit(depth + 1, "ng += guard_every")
        for c, i in guarded:
            src.emit(depth + 1, f"rate = K{i}_rate(xs{i})")
            src.emit(depth + 1, f"if rate * h > limit and guard_k[b, {c}] < 0:")
            src.emit(depth + 2, f"guard_k[b, {c}] = k")
            src.emit(depth + 2, f"guard_rate[b, {c}] = rate")
    for i in cont:  # every block steps from the states of t_k (the outputs it reads stay those of t_k)
        if i not in in_place:
            src.emit(depth, f"xw{i}[:] = xs{i}")
        src.emit(depth, "for sub in range(substeps):")
        src.emit(depth + 1, f"K{i}_step(t + sub * h, xw{i}, {src.inputs(i)}{src.params(i)}h, wk{i}, xw{i})")
        if src.specs[i].project is not None:
            src.emit(depth, f"K{i}_project(xw{i})")
        src.check(depth, i, "<state>", f"xw{i}", "k + 1", "t + dt")
    for i in cont:
        if i not in in_place:
            src.emit(depth, f"xs{i}[:] = xw{i}")


def generate(diagram: Diagram, specs: list, wanted: frozenset) -> _Source:
    """The loop's source for a diagram whose blocks all compile (see the module docs).

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    specs : list of CompiledStep
        Their compiled steps.
    wanted : frozenset of str
        The logged signals, ``"block.port"``.

    Returns
    -------
    _Source
        The source (``.lines``), the globals it needs and its finiteness checks.
    """
    src = _Source(diagram, specs, wanted)
    _bind(src)
    src.emit(0, "def engine_loop(b0, b1, n_steps, dt, substeps, log_every, raise_now, ticks, limit, guard_every, ")
    src.emit(1, ", ".join(src.args) + "):")
    src.emit(1, "h = dt / substeps")
    _buffers(src, 1)
    src.emit(1, "for b in range(b0, b1):")
    _per_run_start(src, 2)
    src.emit(2, "nlog = 0")
    src.emit(2, "row = 0")
    src.emit(2, "ng = 0")
    for i in src.sampled():
        src.emit(2, f"nx{i} = 0")
        src.emit(2, f"sm{i} = 0")
    src.emit(2, "for k in range(n_steps + 1):")
    src.emit(3, "t = k * dt")
    _outputs(src, 3)
    src.emit(3, "if k == nlog:")  # counters, not modulos: one comparison per block and step
    for i, port, var in src.logs:
        src.emit(4, f"{var}[b, row] = {src.out_var(i, port.name)}" + ("[0]" if not port.shape else ""))
    src.emit(4, "nlog += log_every")
    src.emit(4, "row += 1")
    src.emit(3, "if k == n_steps:")
    src.emit(4, "break")
    _updates(src, 3)
    _integrate(src, 3)
    for i in src.sampled():
        src.emit(3, f"if k == nx{i}:")
        src.emit(4, f"nx{i} += ticks[{i}]")
        src.emit(4, f"sm{i} += 1")
    for i in range(len(diagram.blocks)):
        src.emit(2, f"X{i}[b] = xs{i}")
    src.lines.insert(0, f"NCHECK = {max(1, len(src.checks))}\n")
    return src


@functools.cache
def _package_digest() -> bytes:
    """Hash of every source file of the package (the kernels a loop inlines live in many of them)."""
    digest = hashlib.sha256()
    root = Path(inspect.getfile(adcs_toolbox.core._kernels)).parents[1]
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.digest()


def _fingerprint(text: str, specs: list) -> str:
    """Hash of the source, of the package's sources and of every kernel's file (a user's block's kernels too):
    numba's disk cache does not see a callee in another file change."""
    digest = hashlib.sha256(text.encode())
    digest.update(_package_digest())
    files = set()
    for spec in specs:
        for kern in _kernels_of(spec):
            if kern is not None:
                files.add(inspect.getfile(getattr(kern, "py_func", kern)))
    for path in sorted(files):
        digest.update(Path(path).read_bytes())
    digest.update(numba.__version__.encode())
    return digest.hexdigest()[:20]


def _load(src: _Source) -> object:
    """Write the source under :func:`cache_dir` (once, atomically), import it and ``njit`` its loop."""
    text = "import numpy as np\n\n" + "\n".join(src.lines) + "\n"
    name = f"adcs_engine_{_fingerprint(text, src.specs)}"
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules[name] = module
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    for key, value in src.globals.items():
        setattr(module, key, value)
    return numba.njit(cache=True, nogil=True)(module.engine_loop)


def plan(diagram: Diagram, wanted: frozenset) -> tuple:
    """The compiled loop of a diagram, from the cache or newly generated; or why there is none.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    wanted : frozenset of str
        The logged signals, ``"block.port"``.

    Returns
    -------
    tuple
        ``(loop, specs, None)`` with a :class:`CompiledLoop` and the blocks' compiled steps,
        or ``(None, None, reason)`` naming the block that keeps the diagram in the Python loop.
    """
    specs = [block.compiled() for block in diagram.blocks]
    reason = fallback_reason(diagram, specs)
    if reason is not None:
        return None, None, reason
    key = _structure(diagram, specs, wanted)
    loop = _LOOPS.get(key)
    if loop is None:
        src = generate(diagram, specs, wanted)
        loop = CompiledLoop(_load(src), "\n".join(src.lines), src.checks, src.guard_at)
        _LOOPS[key] = loop
        _STATS["compiled"] += 1
    else:
        _STATS["reused"] += 1
    return loop, specs, None


def call(loop: CompiledLoop, batch: int, args: tuple, bar=None) -> float:
    """Run the loop over the runs ``0 .. batch - 1``, timing its first call (compilation or numba's disk cache).

    Parameters
    ----------
    loop : CompiledLoop
        The compiled loop.
    batch : int
        Runs B.
    args : tuple
        The loop's arguments after the run range.
    bar : tqdm, optional
        A progress bar over the runs: the runs are then simulated in about 20 calls.

    Returns
    -------
    float
        Seconds of the loop's first call (its compilation or load, and its runs) if it was
        made here, else 0.
    """
    first = 0.0
    step = batch if bar is None else max(1, -(-batch // 20))
    for b0 in range(0, batch, step):
        b1 = min(batch, b0 + step)
        if loop.compile_seconds is None:
            start = time.perf_counter()
            loop.function(b0, b1, *args)  # type: ignore[operator]
            loop.compile_seconds = first = time.perf_counter() - start
        else:
            loop.function(b0, b1, *args)  # type: ignore[operator]
        if bar is not None:
            bar.update(b1 - b0)
    return first
