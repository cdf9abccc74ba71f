"""How ``simulate(engine="auto")`` picks its engine: both engines' costs for the run, estimated before it starts.

A run of ``B`` runs and ``N`` steps costs, in seconds,

* on the compiled loop: ``ready + B N c`` — ``ready`` is 0 when the structure's loop is
  compiled in this process, a load when the checked disk cache holds its machine code
  (:func:`adcs_toolbox.core.cache.has_entry`), otherwise a compilation of the loop and of each
  kernel it calls that is neither in memory nor on disk, in proportion to the kernel's bytecode
  and that of the per-run kernels it inlines (:func:`compile_weight`); ``c`` is the loop's cost
  per run and step (runs one at a time);
* on the Python loop: ``N (a + B b)`` with its kernels compiled, ``a`` the loop's own cost per
  step (Python calls per block, whatever ``B``), ``b`` the batched cost per run and step. Its
  kernels (the batched loops derived from the blocks' declarations,
  :func:`adcs_toolbox.sim.block_methods.derived_kernels`) run interpreted until that has cost what
  compiling (or loading) them does (:mod:`adcs_toolbox.core._tiered`, ``ready`` s): a run is
  ``N (a + B (b + i))`` when that is at most ``ready`` (``i`` the interpreted kernels' cost per
  run and step), else ``ready + N (a + B b)``: ``auto`` then compiles them at their first call
  (:func:`adcs_toolbox.core._tiered.compiling`) rather than interpret up to the budget first.

The per-step terms are modelled from the blocks (a cost per block, per continuous block's
RK4 substep and per drawn random number), and rescaled by what the runs of the same
structure measured in this process: after one run on an engine with nothing to compile the
model of that structure and engine is scaled to match it. The readiness terms are modelled
from the kernels to compile. The per-step constants below were fitted to the PD loop and the
§5.3 study on a quiet 2-core machine (``benchmarks/RESULTS.md``, the issue-31 figures), the
compile constants to eight catalogue systems compiled in new processes with empty caches (from
the PD loop's 5.3 s to the safe controller on the MEKF with PWPF's 61.7 s; the fit within
0.72-1.17 of each);
``benchmarks/bench_auto.py`` shows the choice against both forced engines.

``auto`` runs the engine with the smaller estimate: a short run of a structure not compiled
yet stays in the Python loop (no wait for the compiler), a compiled or cached structure
runs compiled unless the batch is so large that batched numpy is cheaper.
"""

from __future__ import annotations

import contextlib
import dis
import math
import time
from collections.abc import Hashable, Iterator
from dataclasses import dataclass, replace

from numba.core import event

from adcs_toolbox.core import cache
from adcs_toolbox.core._tiered import compiling, interpreted_seconds, ready_seconds, start_seconds
from adcs_toolbox.sim.block_methods import derived_kernels
from adcs_toolbox.sim.codegen import kernels_of

__all__ = ["EngineCosts", "choose", "estimate", "watch", "record"]

# seconds, fitted on a quiet 2-core Xeon (see the module docs)
LOOP_COMPILE_S = 1.3  # compiling a generated loop: its own part (numba's set-up in a new process included)
KERNEL_COMPILE_S_PER_OP = 0.0112  # compiling a kernel it calls: per bytecode instruction, inlined kernels included
LOOP_LOAD_S = 0.03  # loading a loop's (or a kernel's) machine code from the disk cache
COMPILED_BLOCK_CALL_S = 2e-4  # the compiled loop's setup per call and block (streams, pre-drawn noise, buffers)
COMPILED_BLOCK_S = 55e-9  # per block, run and step
COMPILED_DRAW_S = 50e-9  # per pre-drawn random number (a draw's numbers per run and sample)
PY_BLOCK_STEP_S = 5.7e-6  # per block and step: the Python loop's calls (any batch)
PY_BLOCK_RUN_S = 60e-9  # per block, run and step: batched numpy
_SCALE_LIMITS = (0.1, 10.0)  # a measurement rescales the model by at most this much

_MEASURED: dict = {}  # (structure, engine) -> measured / modelled seconds of a run with nothing to compile
_PYTHON_RAN: set = set()  # structures run on the Python loop in this process (its kernels are compiled)
_SHAPES: dict = {}  # (structure, substeps) -> _Shape: what the model reads of the structure, fixed for it


@dataclass(frozen=True)
class _Shape:
    """What the cost model reads of a structure, the same at every call (kept: walking the blocks' kernels
    cost about a third of a warm B = 1 PD loop's call)."""

    kernels: tuple  # (dispatcher, compile weight) of the kernels the compiled loop calls
    batched: tuple  # (role, dispatcher) of the batched loops the Python loop calls
    interpreted: float  # their interpreted cost per run and step, s
    weight: int  # blocks, a continuous one counted once per RK4 substep
    drawn: int  # random numbers drawn per run and sample
    n_blocks: int


@dataclass(frozen=True)
class EngineCosts:
    """Estimated costs of one diagram structure on each engine, s.

    Attributes
    ----------
    compiled_ready_s : float
        Before the compiled loop's first step: 0, a load from disk, or a compilation.
    compiled_run_step_s : float
        The compiled loop per run and step.
    python_ready_s : float
        Compiling or loading the kernels the Python loop calls (its interpreting budget).
    python_step_s : float
        The Python loop per step, whatever the batch.
    python_run_step_s : float
        The Python loop per run and step.
    compiled_call_s : float
        The compiled loop's setup per call (its streams, pre-drawn noise and buffers).
    compiled_state, python_state : str
        ``"in memory"``, ``"on disk"`` or ``"cold"``: where each engine's code is.
    python_interpreted_s : float
        The Python loop's kernels interpreted, per run and step (0 once they are compiled).
    """

    compiled_ready_s: float
    compiled_run_step_s: float
    python_ready_s: float
    python_step_s: float
    python_run_step_s: float
    compiled_call_s: float = 0.0
    compiled_state: str = "cold"
    python_state: str = "cold"
    python_interpreted_s: float = 0.0

    def interpreting_pays(self, batch: int, n_steps: int) -> bool:
        """True when the Python loop's run costs less interpreted than its kernels' budget (else compile at once)."""
        compiled = n_steps * (self.python_step_s + batch * self.python_run_step_s)
        return compiled + n_steps * batch * self.python_interpreted_s <= self.python_ready_s

    def compiled_seconds(self, batch: int, n_steps: int) -> float:
        """Estimated wall time of ``batch`` runs of ``n_steps`` steps on the compiled loop, s."""
        return self.compiled_ready_s + self.compiled_call_s + batch * n_steps * self.compiled_run_step_s

    def python_seconds(self, batch: int, n_steps: int) -> float:
        """Estimated wall time of ``batch`` runs of ``n_steps`` steps on the Python loop, s.

        ``python_ready_s + N (a + B b)``, or the interpreted run ``N (a + B (b + i))`` when that costs
        at most ``python_ready_s`` (:meth:`interpreting_pays`; see the module docs).
        """
        compiled = n_steps * (self.python_step_s + batch * self.python_run_step_s)
        if self.python_interpreted_s and self.interpreting_pays(batch, n_steps):
            return compiled + n_steps * batch * self.python_interpreted_s
        return self.python_ready_s + compiled  # a long run: its kernels compiled (or loaded) at once


def choose(costs: EngineCosts, batch: int, n_steps: int) -> tuple:
    """The engine with the smaller estimated wall time, and why.

    Parameters
    ----------
    costs : EngineCosts
        The structure's estimated costs.
    batch : int
        Runs B.
    n_steps : int
        Steps N.

    Returns
    -------
    tuple
        ``("compiled" or "python", reason)``; the reason gives both estimates and where each
        engine's code is, e.g. ``"auto: 0.031 s estimated in the Python loop (kernels on disk)
        against 3.1 s compiled (loop cold: compiles)"``.
    """
    fast, slow = costs.compiled_seconds(batch, n_steps), costs.python_seconds(batch, n_steps)
    compiled_said = f"{fast:.3g} s compiled (loop {_said(costs.compiled_state)})"
    python_said = f"{slow:.3g} s in the Python loop (kernels {_said(costs.python_state)})"
    if costs.python_interpreted_s and costs.interpreting_pays(batch, n_steps):
        ready = "loading" if costs.python_state == "on disk" else "compiling"
        python_said = (
            f"{slow:.3g} s in the Python loop (kernels interpreted: {ready} them is {costs.python_ready_s:.3g} s)"
        )
    if fast <= slow:
        return "compiled", f"auto: {compiled_said} estimated against {python_said}"
    return "python", f"auto: {python_said} estimated against {compiled_said}"


def _said(state: str) -> str:
    return {"in memory": "in memory", "on disk": "on disk: loads", "cold": "cold: compiles"}[state]


def estimate(diagram, specs: list, loop, key: Hashable, substeps: int) -> EngineCosts:
    """Both engines' estimated costs for a compilable diagram.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    specs : list of CompiledStep
        Their compiled steps.
    loop : CompiledLoop
        The structure's loop (:func:`adcs_toolbox.sim.compiled.plan`; compiled or not).
    key : hashable
        The structure's key (measurements are kept by it; the engine uses the loop's generated source).
    substeps : int
        RK4 steps per engine step of the continuous blocks.

    Returns
    -------
    EngineCosts
    """
    shape = _SHAPES.get((key, substeps))
    if shape is None:
        shape = _SHAPES[(key, substeps)] = _shape(diagram, specs, substeps)
    compiled_state = _loop_state(loop.function)
    compiled_ready = {
        "in memory": 0.0,
        "on disk": LOOP_LOAD_S,
        "cold": LOOP_COMPILE_S + sum(_kernel_ready_s(kern, weight) for kern, weight in shape.kernels),
    }[compiled_state]
    batched = [kern for _, kern in shape.batched]
    python_state, ready = ("in memory", 0.0) if key in _PYTHON_RAN else _python_readiness(batched)
    costs = EngineCosts(
        compiled_ready,
        COMPILED_BLOCK_S * shape.weight + COMPILED_DRAW_S * shape.drawn,
        ready,
        PY_BLOCK_STEP_S * shape.weight,
        PY_BLOCK_RUN_S * shape.weight,
        COMPILED_BLOCK_CALL_S * shape.n_blocks,
        compiled_state,
        python_state,
        0.0 if python_state == "in memory" else shape.interpreted,
    )
    fast, slow = _MEASURED.get((key, "compiled"), 1.0), _MEASURED.get((key, "python"), 1.0)
    return replace(
        costs,
        compiled_run_step_s=costs.compiled_run_step_s * fast,
        python_step_s=costs.python_step_s * slow,
        python_run_step_s=costs.python_run_step_s * slow,
    )


def _shape(diagram, specs: list, substeps: int) -> _Shape:
    """What the model reads of a structure (see :class:`_Shape`)."""
    batched = tuple((role, kern) for block in diagram.blocks for role, kern in derived_kernels(block) if _jitted(kern))
    return _Shape(
        kernels=tuple((kern, compile_weight(kern)) for spec in specs for kern in kernels_of(spec) if kern is not None),
        batched=batched,
        # per run and step: the RK4 step's kernel runs once per substep
        interpreted=sum(interpreted_seconds(kern) * (substeps if role == "step" else 1) for role, kern in batched),
        weight=sum(substeps if block.continuous else 1 for block in diagram.blocks),
        drawn=sum(_drawn_per_sample(spec) for spec in specs),  # a slower block counted as sampled every step
        n_blocks=len(diagram.blocks),
    )


def compile_weight(kern, _seen: set | None = None) -> int:
    """Bytecode instructions of a kernel and of the per-run kernels it inlines (numba ``inline="always"``), each
    counted once: what compiling it costs in proportion (:data:`KERNEL_COMPILE_S_PER_OP`).

    Parameters
    ----------
    kern : numba dispatcher or function
        A kernel (with ``NUMBA_DISABLE_JIT=1``, the plain function).

    Returns
    -------
    int
        The instructions (``dis``) of its Python function and, recursively, of the inlined kernels it names
        (globals or closure variables).
    """
    function = getattr(kern, "py_func", kern)
    seen = set() if _seen is None else _seen
    if function in seen or not hasattr(function, "__code__"):
        return 0
    seen.add(function)
    total = sum(1 for _ in dis.get_instructions(function))
    names = [function.__globals__.get(name) for name in function.__code__.co_names]
    for called in names + [_cell(cell) for cell in function.__closure__ or ()]:
        if getattr(called, "targetoptions", {}).get("inline") == "always":
            total += compile_weight(called, seen)
    return total


def _cell(cell) -> object:
    """A closure cell's value (None while it is empty)."""
    try:
        return cell.cell_contents
    except ValueError:
        return None


def _kernel_ready_s(kern, weight: int) -> float:
    """Seconds before a kernel the compiled loop calls can run: 0 in memory, a load on disk, else a compilation."""
    if not _jitted(kern) or len(kern.overloads):
        return 0.0
    return LOOP_LOAD_S if cache.has_entry(kern) else KERNEL_COMPILE_S_PER_OP * weight


def _jitted(kern) -> bool:
    """True for a numba dispatcher (with ``NUMBA_DISABLE_JIT=1`` the kernels are plain functions: nothing compiles)."""
    return getattr(kern, "overloads", None) is not None


def _drawn_per_sample(spec) -> int:
    """Random numbers a block draws per run and sample (its declared draws, not counting constants)."""
    return sum(math.prod(draw.tail) for draw in spec.draws if draw.kind != "constant")


def _loop_state(function) -> str:
    """Where the compiled loop's machine code is: in memory, in the checked disk cache, or nowhere yet."""
    overloads = getattr(function, "overloads", None)
    if overloads is None or len(overloads):  # NUMBA_DISABLE_JIT: a plain function, nothing to compile
        return "in memory"
    return "on disk" if cache.has_entry(function) else "cold"


def _python_readiness(batched: list) -> tuple:
    """``(state, seconds)`` of the batched kernels the blocks' derived Python methods call: in memory when every one
    has machine code in this process, on disk when every other one is in the checked cache, else cold; and the
    seconds to load or compile those not in memory (the disk cache looked up once per kernel), numba's set-up
    counted once."""
    missing = [kern for kern in batched if not len(kern.overloads)]
    on_disk = [cache.has_entry(kern) for kern in missing]
    state = "in memory" if not missing else "on disk" if all(on_disk) else "cold"
    seconds = sum(ready_seconds(kern, hit, start=False) for kern, hit in zip(missing, on_disk))
    return state, seconds + (start_seconds() if missing else 0.0)


@contextlib.contextmanager
def watch() -> Iterator[dict]:
    """Time the code in the ``with`` block and count numba's compilations and cache loads in it.

    numba takes its compiler lock for both (its ``"numba:compiler_lock"`` event): a count of 0 means
    the block ran code already in memory.

    Yields
    ------
    dict
        Filled on exit: ``{"seconds": float, "compiles": int}``.
    """
    watched = {"seconds": 0.0, "compiles": 0}
    start = time.perf_counter()
    with event.install_recorder("numba:compiler_lock") as recorder:
        yield watched
    watched["seconds"] = time.perf_counter() - start
    watched["compiles"] = sum(1 for _, e in recorder.buffer if e.is_start)


def record(key: Hashable, engine: str, costs: EngineCosts, batch: int, n_steps: int, watched: dict) -> None:
    """Keep a run's measured wall time: later estimates of the structure on ``engine`` are scaled to it.

    Parameters
    ----------
    key : hashable
        The structure's key.
    engine : {"compiled", "python"}
        The engine that ran.
    costs : EngineCosts
        The estimate made before the run.
    batch, n_steps : int
        The run's size.
    watched : dict
        What :func:`watch` measured of the run. Only a run in which numba compiled (or loaded)
        nothing rescales the model: its time is the engine's cost per step (on the compiled loop, a
        run whose steps are estimated at least 4 times its setup).
    """
    if engine == "python":
        _PYTHON_RAN.add(key)
    if watched["compiles"]:
        return
    if engine == "compiled":
        if batch * n_steps * costs.compiled_run_step_s < 4.0 * costs.compiled_call_s:
            return  # mostly the call's setup: says little of the cost per run-step
        model = costs.compiled_call_s + batch * n_steps * costs.compiled_run_step_s
    else:
        model = n_steps * (costs.python_step_s + batch * costs.python_run_step_s)
    if model <= 0 or watched["seconds"] <= 0:
        return
    previous = _MEASURED.get((key, engine), 1.0)
    low, high = _SCALE_LIMITS
    _MEASURED[(key, engine)] = min(high, max(low, previous * watched["seconds"] / model))


def kernel_mode(ran: str, costs: tuple | None, batch: int, n_steps: int) -> contextlib.AbstractContextManager:
    """How the Python loop's kernels start: interpreted until compiling pays (:mod:`adcs_toolbox.core._tiered`),
    or, when ``auto`` estimated the run's interpreted cost over their budget, compiled at their first call.

    Parameters
    ----------
    ran : str
        The engine that runs, ``"python"`` or ``"compiled"``.
    costs : tuple or None
        ``(structure, EngineCosts)`` when ``auto`` estimated them, else None.
    batch, n_steps : int
        Runs and steps of the call.

    Returns
    -------
    contextlib.AbstractContextManager
        :func:`~adcs_toolbox.core._tiered.compiling`, or a context that changes nothing.
    """
    if ran == "python" and costs is not None and not costs[1].interpreting_pays(batch, n_steps):
        return compiling()
    return contextlib.nullcontext()
