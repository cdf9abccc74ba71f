"""Which step methods of a block the engine derives from its declaration, and the batched kernels they call.

A declared block (:meth:`~adcs_toolbox.sim.Block.declaration`) gets its Python-loop methods from
:func:`adcs_toolbox.sim.derive.python_methods`, except those it overrides (a method marked
:func:`~adcs_toolbox.sim.python_fallback` counts as not overridden). The engine builds them once per
simulation (:func:`derived_methods`); ``engine="auto"`` reads how ready their batched kernels are
(:func:`derived_kernels`).
"""

from __future__ import annotations

from adcs_toolbox.sim import derive
from adcs_toolbox.sim.block import Block, ContinuousBlock

__all__ = ["derived_methods", "derived_kernels"]

_BASE_METHODS = {
    "output": Block.output,
    "update": Block.update,
    "held_step": ContinuousBlock.held_step,
    "project": ContinuousBlock.project,
    "rotation_rate": ContinuousBlock.rotation_rate,
}


def derived_methods(block: Block) -> dict:
    """The block's step methods derived from its declaration, those it does not override, by name.

    The engine builds them once per simulation (a call of the block's own default method
    derives them anew, reading the parameters' current values). A method marked
    :func:`~adcs_toolbox.sim.python_fallback` is one the block overrides only for when it has no declaration:
    a declared block's derived method replaces it too.

    Parameters
    ----------
    block : Block
        Any block.

    Returns
    -------
    dict
        Method name (``output``, ``update``, ``held_step``, ``project``, ``rotation_rate``) to
        its derived function; empty for a block without a declaration.
    """
    decl = block.declaration()
    if decl is None:
        return {}
    methods = derive.python_methods(block, decl)._asdict()
    return {name: methods[name] for name in _derived_names(block)}


def derived_kernels(block: Block) -> tuple:
    """The batched numba dispatchers the block's derived methods call (what the Python loop compiles for it).

    Parameters
    ----------
    block : Block
        Any block.

    Returns
    -------
    tuple of ``(role, dispatcher)``
        ``role`` one of ``output``, ``update``, ``step``, ``project``, ``rate``; empty for a block
        without a declaration.
    """
    decl = block.declaration()
    if decl is None:
        return ()
    return derive.batched_kernels(block, decl, _derived_names(block))


def _derived_names(block: Block) -> list:
    """The step methods the block does not override (or overrides only as a Python fallback), by name."""
    found = {name: getattr(type(block), name, None) for name in _BASE_METHODS}
    return [
        name
        for name, base in _BASE_METHODS.items()
        if found[name] is base or getattr(found[name], "python_fallback", False)
    ]
