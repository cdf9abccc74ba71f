"""Kernels run interpreted (``core._tiered``, before compiling pays) give the recorded bits of every block and system.

The cases and references are those of ``tests/test_bit_identity.py`` (recorded at a fixed commit,
where both engines gave them); here the Python loop runs with every kernel interpreted
(:func:`adcs_toolbox.core._tiered.interpreted`: the kernels' own Python source, no machine code),
so a kernel whose interpreted arithmetic rounds differently from its compiled one fails here.
The rent-or-buy rule itself is tested on one kernel: interpreted calls until their time passes the
budget, then compiled.
"""

from __future__ import annotations

import functools

import numba
import numpy as np
import pytest
import test_bit_identity as recorded
from numba.core.registry import CPUDispatcher

from adcs_toolbox.core import _kernels, _tiered


@functools.cache
def _interpreted(name: str) -> dict:
    diagram, options = recorded.build(name, recorded._models())
    with _tiered.interpreted():
        return recorded.run(diagram, options, "python")


def _compare(name: str, monkeypatch, prefix: str = "") -> None:
    monkeypatch.setattr(recorded, "_result", lambda name, engine: _interpreted(name))
    recorded._compare(name, "python, kernels interpreted", prefix)


@pytest.mark.parametrize("block", list(recorded.BLOCKS))
def test_block_gives_the_recorded_bits_interpreted(block, monkeypatch):
    name, block_name = recorded.BLOCKS[block]
    _compare(name, monkeypatch, prefix=f"{block_name}.")


@pytest.mark.parametrize("name", list(recorded.SYSTEMS))
def test_system_gives_the_recorded_bits_interpreted(name, monkeypatch):
    _compare(name, monkeypatch)


def test_a_kernel_is_interpreted_until_its_calls_cost_its_budget(monkeypatch):
    kernel = numba.njit(nogil=True)(lambda a, b: a * b + 1.0)  # nothing compiled, nothing cached
    assert _tiered.tiered(kernel) is kernel and type(kernel) is CPUDispatcher  # a user's: compiled as numba's
    _tiered.tiered(kernel, interpret=True)
    monkeypatch.setattr(_tiered, "_STARTED", [True])
    assert type(kernel) is _tiered._Tiered and _tiered.ready_seconds(kernel) == _tiered.compile_seconds(kernel)
    assert kernel(2.0, 3.0) == 7.0 and not kernel.overloads  # interpreted: numba compiled nothing
    kernel._budget = kernel._spent + 1e-9  # its interpreted calls have cost what compiling it would
    kernel(2.0, 3.0)  # still interpreted: this call passes the budget
    assert kernel(2.0, 3.0) == 7.0 and len(kernel.overloads) == 1 and type(kernel) is CPUDispatcher
    assert _tiered.ready_seconds(kernel) == 0.0
    with _tiered.interpreted():  # forced: interpreted again though compiled
        assert type(kernel) is _tiered._Tiered and kernel(np.float64(0.1), 3.0) == 0.1 * 3.0 + 1.0


def test_numba_s_set_up_is_weighed_once_against_every_interpreted_call(monkeypatch):
    """Before numba has compiled or loaded anything, a kernel past its own budget waits until all the interpreted
    calls together have cost numba's set-up (START_S, paid once per process): it is not added to every kernel's."""
    kernels = [_tiered.tiered(numba.njit(nogil=True)(lambda a, k=k: a + k), interpret=True) for k in range(3)]
    monkeypatch.setattr(_tiered, "_STARTED", [False])
    monkeypatch.setattr(_tiered, "_RENT", [0.0])
    for kernel in kernels:
        assert kernel(1.0) == kernel.py_func(1.0) and not kernel.overloads  # interpreted: it sets its budget
        kernel._budget = kernel._spent  # each past its own load or compilation
    assert _tiered.ready_seconds(kernels[0], start=False) + _tiered.START_S == _tiered.ready_seconds(kernels[0])
    kernels[0](1.0)
    assert not kernels[0].overloads  # numba's set-up not yet earned by the interpreted calls
    _tiered._RENT[0] = _tiered.START_S  # now it is
    kernels[0](1.0)
    assert len(kernels[0].overloads) == 1 and _tiered._STARTED[0] and _tiered.start_seconds() == 0.0
    kernels[1](1.0)  # the set-up is paid: the next kernel past its budget compiles at once
    assert len(kernels[1].overloads) == 1


def test_the_package_kernels_and_the_code_derived_from_them_are_tiered():
    from adcs_toolbox.controllers import PIDGains, QuaternionPID
    from adcs_toolbox.dynamics import RigidBody
    from adcs_toolbox.sim import Diagram, simulate

    gains = PIDGains.from_natural_frequency([1.0, 2.0, 3.0], 0.7, 0.9)
    diagram = Diagram([RigidBody([1.0, 2.0, 3.0]), QuaternionPID(gains, [0.0, 0.0, 0.0, 1.0], 0.3)])
    simulate(diagram, 0.02, 0.01, engine="python")
    held = [d for d in _tiered._ALL if d.py_func.__module__.startswith("adcs_block_")]
    assert held and _tiered.proven(_kernels.error) and not _tiered.proven(np.sum)


def test_the_compile_estimate_grows_with_the_call_tree():
    """``error`` calls ``error_matrix``: two functions, the instructions of both."""
    alone = _tiered.compile_seconds(_kernels.error_matrix)
    both = _tiered.compile_seconds(_kernels.error)
    assert both > alone + _tiered.COMPILE_S
