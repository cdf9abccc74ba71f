"""One-call attitude propagation with an optional torque."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.sim.block import Block, Port
from adcs_toolbox.sim.blocks import Constant, FunctionBlock
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate
from adcs_toolbox.sim.result import SimulationResult

__all__ = ["propagate"]


def propagate(
    inertia: ArrayLike,
    q0: ArrayLike,
    w0: ArrayLike,
    t_final: float,
    dt: float,
    torque: ArrayLike | Callable | None = None,
    *,
    substeps: int = 1,
) -> SimulationResult:
    """Propagate rigid-body attitude motion.

    Parameters
    ----------
    inertia : array_like
        Principal moments ``(3,)``/``(B, 3)`` or tensors ``(3, 3)``/``(B, 3, 3)``, kg·m².
    q0 : array_like, shape (4,) or (B, 4)
        Initial attitude quaternion (scalar last).
    w0 : array_like, shape (3,) or (B, 3)
        Initial body rate, rad/s.
    t_final, dt : float
        Duration and step, s.
    torque : None, array_like or callable, optional
        ``None`` for torque-free motion; a constant body torque ``(3,)`` or ``(B, 3)``
        (N·m); or ``torque(t, q, omega) -> (B, 3)`` evaluated at every step and held
        over it (zero-order hold).
    substeps : int, keyword-only
        RK4 substeps per step.

    Returns
    -------
    SimulationResult
        Signals ``"q"`` ``(B, T, 4)`` and ``"omega"`` ``(B, T, 3)``.
    """
    body = RigidBody(inertia, q0, w0, name="plant")
    batch = max(body.q0.shape[0], body.omega0.shape[0], body.inertia.shape[0])
    port = Port("torque", (3,), "N·m", "applied body torque")
    source: Block
    if torque is None:
        source = Constant("torque_source", "torque", np.zeros(3), unit="N·m")
    elif callable(torque):
        source = FunctionBlock(
            "torque_source",
            lambda t, q, omega: {"torque": torque(t, q, omega)},
            inputs=(Port("q", (4,)), Port("omega", (3,), "rad/s")),
            outputs=(port,),
        )
    else:
        value = as_array(torque, "torque")
        if value.shape[-1:] != (3,) or value.ndim > 2:
            raise ShapeError(f"Expected `torque` to have shape (3,) or (B, 3), got {value.shape}.")
        batch = max(batch, value.shape[0] if value.ndim == 2 else 1)
        source = Constant("torque_source", "torque", value, shape=(3,), unit="N·m")
    if not isinstance(substeps, int):
        raise InputTypeError(f"Expected `substeps` to be an int, got {substeps!r}.")
    diagram = Diagram([body, source])
    return simulate(diagram, t_final, dt, batch=batch, substeps=substeps, log=["q", "omega"])
