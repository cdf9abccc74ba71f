"""Export blocks to python-control as :class:`control.NonlinearIOSystem`."""

from __future__ import annotations

from collections.abc import Callable

import control
import numpy as np

from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import positive_float
from adcs_toolbox.sim._legacy import output_function, update_function
from adcs_toolbox.sim.block import Block, ContinuousBlock, StepContext, require_block

__all__ = ["to_nlsys"]


def _labels(ports) -> list:
    labels = []
    for port in ports:
        if port.size == 1:
            labels.append(port.name)
        else:
            labels.extend(f"{port.name}[{j}]" for j in range(port.size))
    return labels


def _split(ports, flat: np.ndarray) -> dict:
    out, start = {}, 0
    for port in ports:
        out[port.name] = flat[start : start + port.size].reshape(1, *port.shape)
        start += port.size
    return out


def _join(ports, values: dict) -> np.ndarray:
    return np.concatenate([np.asarray(values[p.name], float).reshape(-1) for p in ports]) if ports else np.zeros(0)


def to_nlsys(block: Block, *, dt: float | None = None, seed: int = 0) -> control.NonlinearIOSystem:
    """Export one block (one run, B = 1) as a python-control nonlinear I/O system.

    Parameters
    ----------
    block : Block
        A discrete or continuous block.
    dt : float, optional
        Sample time of a discrete block, s; default the block's ``sample_time``. Ignored
        for continuous blocks (exported with ``dt = 0``).
    seed : int, keyword-only
        Seed of the random stream of a block that draws noise.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs, outputs and states labelled ``port[j]``; the initial state is available
        as ``sys.params["x0"]``. A discrete block's update is ``x[k+1] = update(...)``; a
        stateless discrete block becomes a static system (``dt = 0``), usable in a
        continuous-time ``control.interconnect``.
    """
    block = require_block(block, "block")
    rng = BatchGenerator(seed, block.name, [0])
    x0 = np.asarray(block.initial_state(1, rng), float).reshape(-1)
    ctx = StepContext(rng, frozenset(p.name for p in block.inputs))  # one run: every input is "shared"
    output, update = output_function(block), update_function(block)

    def outfcn(t, x, u, params):
        x = np.asarray(x, float).reshape(1, -1)
        inputs = _split(block.inputs, np.asarray(u, float).reshape(-1))
        ctx.outputs = None
        return _join(block.outputs, output(float(t), x, inputs, ctx))

    updfcn: Callable | None
    sys_dt: float
    if isinstance(block, ContinuousBlock):
        sys_dt = 0

        def updfcn(t, x, u, params):
            inputs = _split(block.inputs, np.asarray(u, float).reshape(-1))
            return block.derivative(float(t), np.asarray(x, float).reshape(1, -1), inputs).reshape(-1)
    elif block.n_states:
        sys_dt = positive_float(dt if dt is not None else block.sample_time, "dt")  # type: ignore[arg-type]

        def updfcn(t, x, u, params):
            inputs = _split(block.inputs, np.asarray(u, float).reshape(-1))
            x = np.asarray(x, float).reshape(1, -1)
            ctx.outputs = output(float(t), x, inputs, ctx)
            return update(float(t), x, inputs, sys_dt, ctx).reshape(-1)
    else:
        sys_dt, updfcn = 0, None

    return control.nlsys(
        updfcn,
        outfcn,
        inputs=_labels(block.inputs),
        outputs=_labels(block.outputs),
        states=block.n_states if block.n_states else None,
        dt=sys_dt,
        name=block.name,
        params={"x0": x0},
    )
