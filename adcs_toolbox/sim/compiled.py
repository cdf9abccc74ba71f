"""The compiled engine: a diagram whose blocks all give kernels, run as one numba loop.

When every block of a diagram returns a :class:`~adcs_toolbox.sim.block.CompiledStep`
from ``compiled()``, :func:`plan` writes the Python source of one step loop for the
diagram's *structure* — the blocks' kernels, the wiring, the port and state sizes, the
logged signals — and compiles it with ``numba.njit`` (cached on disk, checked). The loop does what the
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
files, so a changed kernel compiles anew). The cache is checked before it is used
(:mod:`adcs_toolbox.core.cache`): a cached source is compared with the one just
generated, numba's files with their digests; a damaged or unusable cache gives one
:class:`~adcs_toolbox.errors.CacheWarning` and code compiled anew, never another result.
"""

from __future__ import annotations

import hashlib
import inspect
import linecache
import math
import sys
import time
import types
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from adcs_toolbox.core import cache
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.block import CompiledStep
from adcs_toolbox.sim.codegen import LoopSource, generate, kernels_of
from adcs_toolbox.sim.diagram import Diagram

__all__ = ["CompiledLoop", "plan", "cache_dir", "compile_stats", "draw_rows"]

_LOOPS: dict = {}  # structure key -> CompiledLoop
_STATS = {"compiled": 0, "reused": 0, "specialised": 0}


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
        ``ADCS_TOOLBOX_ENGINE_CACHE`` if set, else ``<user cache>/adcs_toolbox/engine``
        (:func:`adcs_toolbox.core.cache.cache_root`).
    """
    return cache.cache_root()


def compile_stats() -> dict:
    """How many loops were planned anew and how many calls reused one, in this process.

    Returns
    -------
    dict
        ``{"compiled": int, "reused": int, "specialised": int}``: new structures, calls that
        found their structure's loop, and calls in which numba compiled (or loaded from disk)
        a loop for new argument types (a parameter whose type changed, e.g. an int for a float,
        compiles again).
    """
    return dict(_STATS)


# methods whose arithmetic a compiled step repeats: a subclass that overrides one of them below the
# class that gives compiled() or declaration() would run the base class's kernels in the compiled loop
_STEP_METHODS = ("output", "update", "derivative", "held_step", "project")


def _overridden_step(block: object) -> str | None:
    """Why a block's inherited compiled step would not compute what its Python methods do, or None.

    Parameters
    ----------
    block : Block
        Any block.

    Returns
    -------
    str or None
        E.g. ``"block 'sun_sensor' (Outage) overrides `output` of SunSensor, whose compiled
        step computes SunSensor's"`` when a class below the one defining ``compiled()`` or
        ``declaration()`` redefines a step method (its own declaration would be needed).
    """
    mro = type(block).__mro__
    owner = next((cls for cls in mro if "compiled" in vars(cls) or "declaration" in vars(cls)), None)
    if owner is None:
        return None
    for cls in mro[: mro.index(owner)]:
        for name in _STEP_METHODS:
            if name in vars(cls):
                return (
                    f"block {getattr(block, 'name', '?')!r} ({type(block).__name__}) overrides `{name}` of "
                    f"{owner.__name__}, whose compiled step computes {owner.__name__}'s"
                )
    return None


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
        overridden = _overridden_step(block)
        if overridden is not None:
            return overridden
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
    return None


def check_kernels(diagram: Diagram, specs: list) -> None:
    """Refuse a compiled step whose kernels cannot be called as the loop calls them, naming the block.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    specs : list of CompiledStep
        Their compiled steps (all present).

    Raises
    ------
    ValidationError
        A kernel that is not a numba function, takes another number of arguments than the
        convention gives it (``CompiledStep``'s docs), or update draws of a block that never updates.
    """
    for block, spec in zip(diagram.blocks, specs):
        views = {name for name, _, _ in spec.state_outputs}
        n_in, n_p = len(block.inputs), len(spec.params)
        n_out = sum(p.name not in views for p in block.outputs)
        n_draw = {phase: len(spec.phase_draws(phase)) for phase in ("output", "update")}
        updates = not block.continuous and block.n_states and spec.update is not None
        if not updates and any(d.phase == "update" and d.kind != "constant" for d in spec.draws):
            raise ValidationError(
                f"Block {block.name!r} declares update draws, but the engine never calls its update "
                "(no state, or no update kernel): the Python loop would not draw them."
            )
        expected = {
            "output": 2 + n_in + n_p + n_draw["output"] + n_out,
            "update": 2 + n_in + n_p + n_draw["update"] + 2,
            "step": 2 + n_in + n_p + 3,
            "project": 1,
            "rate": 1,
        }
        for name, kern in zip(("output", "update", "step", "project", "rate"), kernels_of(spec)):
            if kern is None:
                continue
            if not hasattr(kern, "py_func") and not getattr(numba.config, "DISABLE_JIT", 0):
                raise ValidationError(
                    f"Block {block.name!r}: its compiled {name} kernel {kern!r} is not a numba function "
                    "(decorate it with numba.njit or adcs_toolbox's kernel)."
                )
            parameters = inspect.signature(getattr(kern, "py_func", kern)).parameters.values()
            if any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in parameters):
                continue
            if len(parameters) != expected[name]:
                raise ValidationError(
                    f"Block {block.name!r}: its compiled {name} kernel takes {len(parameters)} arguments; the "
                    f"engine passes {expected[name]} (see CompiledStep: t, x, {n_in} input(s), {n_p} param(s), "
                    f"draws, then the outputs or dt and x_next)."
                )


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


def _structure(diagram: Diagram, specs: list) -> tuple:
    """The key of a diagram's compiled loop: what the generated source depends on."""
    parts: list = [diagram.order]
    for i, (block, spec) in enumerate(zip(diagram.blocks, specs)):
        wires = tuple((p.name, p.shape, diagram.wiring[i][p.name]) for p in block.inputs)
        outs = tuple((p.name, p.shape, p.name in block.shared_outputs) for p in block.outputs)
        parts.append(
            (block.name, block.continuous, block.n_states, wires, outs, spec.state_outputs)
            + (len(spec.params), spec.batched, tuple(spec.work_shape), kernels_of(spec))
            + (tuple(d.phase for d in spec.draws),)
        )
    return tuple(parts)


def _fingerprint(text: str, specs: list) -> str:
    """Hash of the source, of the package's sources and of every kernel's file (a user's block's kernels too):
    numba's disk cache does not see a callee in another file change."""
    digest = hashlib.sha256(text.encode())
    digest.update(cache.package_digest())
    files = set()
    for spec in specs:
        for kern in kernels_of(spec):
            if kern is not None:
                try:
                    files.add(inspect.getfile(getattr(kern, "py_func", kern)))
                except TypeError:  # a builtin: nothing to hash
                    continue
    for path in sorted(files):
        if Path(path).is_file():  # a kernel made by exec() has none: its code is in the text's identities
            digest.update(Path(path).read_bytes())
    digest.update(numba.__version__.encode())
    return digest.hexdigest()[:20]


def _load(src: LoopSource) -> object:
    """The ``njit`` loop of the source: written under :func:`cache_dir` (checked, atomically) and cached by numba,
    or compiled in memory when the cache cannot be used."""
    text = "import numpy as np\n\n" + "\n".join(src.lines) + "\n"
    name = f"adcs_engine_{_fingerprint(text, src.specs)}"
    path = cache_dir() / f"{name}.py"
    on_disk = cache.write_source(path, text)
    filename = str(path) if on_disk else f"<{name}, compiled in memory>"
    if not on_disk:  # tracebacks and numba's messages show the source
        linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
    module = types.ModuleType(name)
    module.__file__ = filename
    module.__dict__.update(src.globals)
    exec(compile(text, filename, "exec"), module.__dict__)  # the text checked, never a .pyc left on disk
    sys.modules[name] = module
    loop = numba.njit(nogil=True)(module.engine_loop)
    return cache.enable(loop) if on_disk else loop


def plan(diagram: Diagram) -> tuple:
    """The compiled loop of a diagram, from the cache or newly generated; or why there is none.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.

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
    key = _structure(diagram, specs)
    loop = _LOOPS.get(key)
    if loop is None:
        check_kernels(diagram, specs)
        src = generate(diagram, specs)
        loop = CompiledLoop(_load(src), "\n".join(src.lines), src.checks, src.guard_at)
        _LOOPS[key] = loop
        _STATS["compiled"] += 1
    else:
        _STATS["reused"] += 1
    return loop, specs, None


def call(loop: CompiledLoop, runs: range, args: tuple, bar=None) -> float:
    """Run the loop over the runs ``runs`` (consecutive), timing its first call (compilation or numba's disk cache).

    Parameters
    ----------
    loop : CompiledLoop
        The compiled loop.
    runs : range
        The runs to simulate, ``range(start, stop)``; the draws in ``args`` hold these runs' rows
        (row 0 is run ``start``).
    args : tuple
        The loop's arguments after the run range and the draws' first run.
    bar : tqdm, optional
        A progress bar over the runs: they are then simulated in about 20 calls.

    Returns
    -------
    float
        Seconds of the loop's first call (its compilation or load, and its runs) if it was
        made here, else 0.
    """
    first = 0.0
    step = len(runs) if bar is None else max(1, -(-len(runs) // 20))
    for b0 in range(runs.start, runs.stop, step):
        b1 = min(runs.stop, b0 + step)
        known = len(getattr(loop.function, "overloads", ()))
        start = time.perf_counter()
        loop.function(b0, b1, runs.start, *args)  # type: ignore[operator]
        if loop.compile_seconds is None or len(getattr(loop.function, "overloads", ())) > known:
            # a new structure, or new argument types (an int where a float was): numba compiled (or loaded)
            loop.compile_seconds = first = time.perf_counter() - start
            _STATS["specialised"] += 1
        if bar is not None:
            bar.update(b1 - b0)
    return first
