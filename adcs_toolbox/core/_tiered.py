"""Kernels that run as plain Python until compiling them pays: no wait for the compiler on a short run.

A kernel called from Python (the Python loop's blocks, the engine's checks, the public functions of
:mod:`adcs_toolbox.core.attitude`) runs its own source, interpreted (``dispatcher.py_func``, the same
equation and so the same IEEE operations: the kernels use no ``fastmath``), until the time spent in those
interpreted calls reaches what getting the machine code ready costs: a load from the checked disk cache
(:func:`adcs_toolbox.core.cache.has_entry`, :data:`LOAD_S`) or a compilation (:func:`compile_seconds`). numba's
set-up (:data:`START_S`), paid once per process by its first compilation or cache load, is weighed against the
time all the interpreted calls took: no kernel compiles or loads before they add up to it. From then on it is
the compiled dispatcher numba made, with nothing added to its calls. This is the rent-or-buy rule: a short
run never waits for a compiler, a long one pays at most about twice what compiling at once would (once
interpreting, once compiling); ``engine="auto"``, which knows a run's length, compiles at once when the
run is estimated past the budget (:func:`compiling`). A kernel compiled in the meantime (the compiled
engine's loop inlines it) is used compiled at its next call. Kernels called from compiled code are
compiled as numba always does: nothing here runs in the compiled engine.

Interpreted, numpy's floating-point warnings are off (machine code raises none); a float division by
zero gives IEEE's inf or NaN where machine code raises ``ZeroDivisionError``. Only the package's own
kernels (and the code derived from blocks declared with them) run interpreted: a user's kernel compiles
at its first call as before. The interpreted kernels give the compiled ones' bits:
``tests/test_interpreted_kernels.py`` runs every bit-identity case of ``tests/test_bit_identity.py``
(every shipped block and catalogue system) with every kernel interpreted against the recorded bits.
"""

from __future__ import annotations

import contextlib
import time
import weakref
from collections.abc import Iterator

import numpy as np
from numba.core import event
from numba.core.registry import CPUDispatcher

from adcs_toolbox.core import cache

__all__ = [
    "tiered",
    "proven",
    "interpreted",
    "compiling",
    "compile_seconds",
    "ready_seconds",
    "start_seconds",
    "interpreted_seconds",
]

# s, fitted to the README loop's kernels on a quiet 2-core machine (0.08-1.9 s each, issue 31): compiling a
# kernel costs about COMPILE_S per function it calls (itself included) and COMPILE_OP_S per bytecode instruction
COMPILE_S = 0.1
COMPILE_OP_S = 0.8e-3
LOAD_S = 0.05  # s: loading its machine code from the disk cache (type the arguments, unpickle, link)
INTERPRETED_OP_S = 0.1e-6  # s per bytecode instruction of a kernel's tree, one interpreted call (a row kernel)
START_S = 0.5  # s: what numba's first compilation or load in a process adds (its typing and target set-up)

_ALL: weakref.WeakSet = weakref.WeakSet()  # every tiered dispatcher (to interpret them all in the tests)
_FORCED = [False]  # inside interpreted(): interpret whatever the budget
_DEPTH = [0]  # 1 inside an interpreted kernel (its callees run in its numpy error state)
_BUYING = [False]  # inside compiling(): compile (or load) at the first call, the run is known to be long
_STARTED = [False]  # numba compiled or loaded something in this process (START_S is paid)
_RENT = [0.0]  # s of the outermost interpreted calls so far, weighed against START_S
_TREES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # kernel -> its _call_tree


class _Started(event.Listener):
    """Notes numba's first compilation in the process (its ``numba:compile`` event; a tiered kernel's cache load
    is noted where it starts, :meth:`_Tiered._compiled`)."""

    def on_start(self, event) -> None:
        _STARTED[0] = True

    def on_end(self, event) -> None:
        """Nothing to do at the end."""


event.register("numba:compile", _Started())


class _Tiered(CPUDispatcher):
    """A numba dispatcher that interprets its function until the interpreted calls cost what compiling does.

    Its class is set back to numba's own when it compiles (or loads), so a compiled kernel's calls cost
    what a plain dispatcher's do.
    """

    _spent = 0.0  # s in interpreted calls so far
    _budget: float | None = None  # s of interpreted calls before compiling, numba's set-up apart (first call)

    def __call__(self, *args, **kwargs):
        if _FORCED[0]:
            return _interpret(self.py_func, args, kwargs)
        if self.overloads:  # compiled already (by a caller's compilation, or loaded)
            return self._compiled(*args, **kwargs)
        if _BUYING[0]:
            return self._compiled(*args, **kwargs)
        if self._budget is None:
            self._budget = ready_seconds(self, start=False)
        if self._spent >= self._budget and (_STARTED[0] or _RENT[0] >= START_S):
            return self._compiled(*args, **kwargs)
        outermost = not _DEPTH[0]  # a callee's time is in its caller's already
        start = time.perf_counter()
        try:
            return _interpret(self.py_func, args, kwargs)
        finally:
            spent = time.perf_counter() - start
            self._spent += spent
            _RENT[0] += spent if outermost else 0.0

    def _compiled(self, *args, **kwargs):
        self.__class__ = CPUDispatcher  # plain numba from now on
        _STARTED[0] = True  # its compilation or cache load (below) sets numba up
        return CPUDispatcher.__call__(self, *args, **kwargs)


def _interpret(function, args: tuple, kwargs: dict):
    """``function(*args, **kwargs)`` with IEEE arithmetic as compiled: numpy's scalar overflow, invalid and
    divide warnings off (machine code raises none), set once by the outermost interpreted kernel."""
    if _DEPTH[0]:
        return function(*args, **kwargs)
    _DEPTH[0] = 1
    try:
        with np.errstate(all="ignore"):
            return function(*args, **kwargs)
    finally:
        _DEPTH[0] = 0


def _call_tree(dispatcher) -> tuple:
    """``(functions, bytecode instructions)`` of a kernel and the kernels it calls (found among its globals);
    kept per kernel (its code does not change)."""
    tree = _TREES.get(dispatcher)
    if tree is None:
        tree = _TREES[dispatcher] = _walk(dispatcher)
    return tree


def _walk(dispatcher) -> tuple:
    """:func:`_call_tree` computed: the kernel's code and that of the kernels its globals name, walked."""
    seen: set = set()
    todo = [dispatcher]
    ops = 0
    while todo:
        item = todo.pop()
        function = getattr(item, "py_func", item)  # a plain function with NUMBA_DISABLE_JIT=1
        if id(function) in seen:
            continue
        seen.add(id(function))
        ops += len(function.__code__.co_code) // 2  # 2-byte instructions
        todo += [g for g in map(function.__globals__.get, function.__code__.co_names) if isinstance(g, CPUDispatcher)]
    return len(seen), ops


def compile_seconds(dispatcher) -> float:
    """Estimated seconds to compile a kernel and the kernels it calls (those numba compiles with it).

    Parameters
    ----------
    dispatcher : numba dispatcher
        A kernel.

    Returns
    -------
    float
        ``COMPILE_S`` per function of its call tree plus ``COMPILE_OP_S`` per bytecode instruction in them.
    """
    functions, ops = _call_tree(dispatcher)
    return COMPILE_S * functions + COMPILE_OP_S * ops


def ready_seconds(dispatcher, on_disk: bool | None = None, start: bool = True) -> float:
    """Estimated seconds before a kernel's machine code can run: 0 compiled, else a load or a compilation.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A kernel.
    on_disk : bool or None
        Whether the checked disk cache holds it, when the caller has looked (None: look).
    start : bool
        Whether to add numba's set-up (:func:`start_seconds`), paid once per process: False for one of
        several kernels whose sum adds it once.

    Returns
    -------
    float
        0 when it is compiled in this process; :data:`LOAD_S` when the checked disk cache holds it, else
        :func:`compile_seconds`; plus :func:`start_seconds` when ``start``.
    """
    if getattr(dispatcher, "overloads", None) is None or len(dispatcher.overloads):
        return 0.0
    hit = cache.has_entry(dispatcher) if on_disk is None else on_disk
    return (LOAD_S if hit else compile_seconds(dispatcher)) + (start_seconds() if start else 0.0)


def start_seconds() -> float:
    """Estimated seconds numba's first compilation or cache load adds in this process.

    Returns
    -------
    float
        :data:`START_S` until numba has compiled or loaded something in the process, then 0.
    """
    return 0.0 if _STARTED[0] else START_S


def interpreted_seconds(dispatcher) -> float:
    """Estimated seconds of one interpreted call of a kernel: :data:`INTERPRETED_OP_S` per instruction of its tree.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A kernel.

    Returns
    -------
    float
    """
    return INTERPRETED_OP_S * _call_tree(dispatcher)[1]


def proven(function) -> bool:
    """True for a kernel of this package, whose interpreted bits the tests check against the compiled ones.

    Parameters
    ----------
    function : callable
        A numba dispatcher or a plain function.

    Returns
    -------
    bool
        Its module is ``adcs_toolbox`` or one of its submodules.
    """
    module = getattr(getattr(function, "py_func", function), "__module__", None) or ""
    return module == "adcs_toolbox" or module.startswith("adcs_toolbox.")


def tiered(dispatcher, interpret: bool | None = None):
    """Make a numba dispatcher interpret its function until compiling it pays (see the module docs).

    Parameters
    ----------
    dispatcher : numba dispatcher or function
        From ``numba.njit`` (with ``NUMBA_DISABLE_JIT=1``, the plain function: returned as it is).
    interpret : bool, optional
        Whether it may run interpreted; default :func:`proven` (a user's kernel is compiled at its first
        call as numba's are: its interpreted arithmetic, e.g. ``x ** 3``, is not checked to round alike).

    Returns
    -------
    The same dispatcher, its class :class:`_Tiered` until it compiles (unchanged when not interpreted).
    """
    if type(dispatcher) is CPUDispatcher and (proven(dispatcher) if interpret is None else interpret):
        dispatcher.__class__ = _Tiered
        _ALL.add(dispatcher)
    return dispatcher


@contextlib.contextmanager
def compiling() -> Iterator[None]:
    """Compile (or load) every tiered kernel at its first call inside the ``with`` block.

    For a run whose interpreted cost is known to exceed its kernels' budget (``engine="auto"``
    estimates it): renting first would only add the budget to the run.
    """
    before = _BUYING[0]
    _BUYING[0] = True
    try:
        yield
    finally:
        _BUYING[0] = before


@contextlib.contextmanager
def interpreted() -> Iterator[None]:
    """Run every tiered kernel interpreted inside the ``with`` block, compiled or not (for the tests).

    Kernels called from compiled code (the compiled engine's loop) stay compiled.
    """
    demoted = [d for d in _ALL if type(d) is CPUDispatcher]
    for dispatcher in demoted:
        dispatcher.__class__ = _Tiered
    _FORCED[0] = True
    try:
        yield
    finally:
        _FORCED[0] = False
