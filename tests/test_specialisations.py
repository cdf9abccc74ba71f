"""One machine-code version per loop: numba compiles a loop again for every new combination of argument types
(an array's layout and its read-only flag are part of its type), seconds each. Neither the batch size, nor a
read-only per-run table, nor an unconnected input may make either engine compile a structure twice.

A block of this module's own (its kernels are not shared with other tests) is fed by a rigid body's ``omega``
(columns 4:7 of its state: a strided view when B > 1) and by an unconnected input (its port default); the body's
torque is a ``Constant`` (a table shown on a port). The block's per-run gain table is writable in the first call
(B = 1), read-only in the second (B = 3).
"""

from __future__ import annotations

import numpy as np
import pytest
from numba.core import ir, types

from adcs_toolbox.core._tiered import compiling
from adcs_toolbox.core.cache import ENV
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.sim import Block, Constant, Declaration, Diagram, Port, compiled, row_kernel, simulate
from adcs_toolbox.sim.codegen import kernels_of
from adcs_toolbox.sim.engine_choice import watch

INERTIA = [1.5, 2.6, 3.0]


@row_kernel
def _scaled_rate_row(omega, bias, gain, scaled):
    """``scaled = gain ⊙ omega + bias`` of one run, (3,) rows."""
    for i in range(3):
        scaled[i] = gain[i] * omega[i] + bias[i]


class _ScaledRate(Block):
    inputs = (Port("omega", (3,), "rad/s"), Port("bias", (3,), "rad/s", default=(0.01, -0.02, 0.03)))
    outputs = (Port("scaled", (3,), "rad/s"),)

    def __init__(self, gain: np.ndarray) -> None:
        super().__init__("scaled")
        self.gain = gain

    def declaration(self) -> Declaration:
        return Declaration(params={"gain": self.gain}, tables=("gain",), output=_scaled_rate_row)


def _run(engine: str, batch: int, gain: np.ndarray):
    body = RigidBody(INERTIA, omega0=np.linspace(0.01, 0.05, 3 * batch).reshape(batch, 3))
    torque = Constant("torque", "torque", [1e-4, 0.0, -1e-4])  # a per-run table shown on a port
    return simulate(Diagram([torque, body, _ScaledRate(gain)]), 0.5, 0.01, batch=batch, engine=engine)


def _expected(result, gain: np.ndarray) -> np.ndarray:
    return gain[:, None, :] * result.signals["omega"] + np.array([0.01, -0.02, 0.03])


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_a_new_batch_size_or_a_read_only_table_compiles_nothing_again(engine):
    first_gain = np.array([[1.0, 2.0, 3.0]])  # writable, C-contiguous, shared by the run
    with compiling():
        first = _run(engine, 1, first_gain)
    np.testing.assert_allclose(first.signals["scaled"], _expected(first, first_gain), rtol=1e-15, atol=0.0)
    read_only = np.array([[-1.0, 0.5, 2.0], [0.5, 1.0, 1.5], [2.0, -0.5, 1.0]])  # one row per run
    read_only.flags.writeable = False
    with compiling(), watch() as watched:
        again = _run(engine, 3, read_only)
    assert watched["compiles"] == 0, f"{engine}: the second call compiled (or loaded) {watched['compiles']} times"
    np.testing.assert_allclose(again.signals["scaled"], _expected(again, read_only), rtol=1e-15, atol=0.0)
    assert again.engine.startswith(engine)


def _array_assignments(dispatcher) -> list:
    """Where the machine code compiled in this process assigns an array to an array slice (or row), by source line."""
    found = []
    for result in dispatcher.overloads.values():
        for inst, signature in result.type_annotation.calltypes.items():
            if isinstance(inst, (ir.SetItem, ir.StaticSetItem)) and all(
                isinstance(signature.args[j], types.Array) for j in (0, 2)
            ):
                found.append(str(inst.loc))
    return found


def test_the_generated_loop_and_adapters_copy_arrays_element_by_element(tmp_path, monkeypatch):
    """numba compiles an array-to-array slice assignment with a shape check whose formatted error costs about 3 s,
    once per process: the generated loop and the adapters derived from declarations copy element by element."""
    monkeypatch.setenv(ENV, str(tmp_path / "engine"))  # compiled here, not loaded: numba keeps the typed code
    monkeypatch.setattr(compiled, "_LOOPS", {})
    gain = np.array([[1.0, 2.0, 3.0]])
    diagram = Diagram([Constant("torque", "torque", [1e-4, 0.0, -1e-4]), RigidBody(INERTIA), _ScaledRate(gain)])
    with compiling():
        result = simulate(diagram, 0.5, 0.01, engine="compiled")
    np.testing.assert_allclose(result.signals["scaled"], _expected(result, gain), rtol=1e-15, atol=0.0)
    loop, specs, _ = compiled.plan(diagram)
    kernels = [kern for spec in specs for kern in kernels_of(spec) if kern is not None]
    derived = [kern for kern in kernels if "adcs_block_" in kern.__module__]
    assert len(loop.function.overloads) == 1 and len(derived) >= 3, derived  # the body's step, two blocks' outputs
    for function in [loop.function, *derived]:
        assert _array_assignments(function) == [], function
