"""Blocks written for the 0.1 protocol, adapted to ``output(t, x, u, ctx)`` for one release.

Version 0.1 called ``output(t, x, u)`` (with ``rng=`` for blocks setting ``uses_rng``) and
``update(t, x, u, dt)`` (with ``rng=`` and, for ``update_uses_output``, ``y=``). A block
whose methods still take those arguments runs through the adapters below, with a
:class:`DeprecationWarning` naming the block; version 0.3 drops them.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable

_WARNED: set = set()


def _takes_context(method: Callable, position: int) -> bool:
    """True when the bound method takes a positional parameter ``position`` (0-based) that is not 0.1's ``rng``."""
    params = list(inspect.signature(method).parameters.values())
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return True
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) > position and positional[position].name not in ("rng", "y")


def _warn(block) -> None:
    kind = type(block)
    if kind not in _WARNED:
        _WARNED.add(kind)
        warnings.warn(
            f"Block {block.name!r} ({kind.__name__}) uses the 0.1 call signature output(t, x, u[, rng]) / "
            "update(t, x, u, dt[, rng, y]); write output(t, x, u, ctx) and update(t, x, u, dt, ctx) "
            "(ctx.rng, ctx.outputs). The old signature is accepted until version 0.3.",
            DeprecationWarning,
            stacklevel=4,
        )


def output_function(block) -> Callable:
    """``f(t, x, u, ctx)`` calling the block's ``output`` in whichever protocol it implements.

    Parameters
    ----------
    block : Block
        Any block.

    Returns
    -------
    callable
    """
    method = block.output
    if _takes_context(method, 3):
        return method
    _warn(block)
    if getattr(block, "uses_rng", False):  # 0.1 passed the streams as the keyword rng=
        return lambda t, x, u, ctx: method(t, x, u, rng=ctx.rng)
    return lambda t, x, u, ctx: method(t, x, u)


def update_function(block) -> Callable:
    """``f(t, x, u, dt, ctx)`` calling the block's ``update`` in whichever protocol it implements.

    Parameters
    ----------
    block : Block
        Any block.

    Returns
    -------
    callable
    """
    method = block.update
    if _takes_context(method, 4):
        return method
    _warn(block)
    wants_rng = getattr(block, "uses_rng", False)  # as 0.1 did: keywords rng= and y=, by the block's flags
    wants_y = getattr(block, "update_uses_output", False)

    def call(t, x, u, dt, ctx):
        extra = {}
        if wants_rng:
            extra["rng"] = ctx.rng
        if wants_y:
            extra["y"] = ctx.outputs
        return method(t, x, u, dt, **extra)

    return call
