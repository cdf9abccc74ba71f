"""What a block states once: its parameters, its random draws and its per-run kernels (:class:`Declaration`).

A block returns a :class:`Declaration` from ``Block.declaration()``; the toolbox derives from it
both engines' code (:mod:`adcs_toolbox.sim.derive`): the Python loop's batched calls and the
block's ``output``/``update``/``held_step``/``project``/``rotation_rate``, and the compiled
engine's :class:`~adcs_toolbox.sim.compiled_step.CompiledStep`. A kernel's arguments are bound
by their names (see :class:`Declaration`), so a block writes no adapter and no second list of
its draws. The kernels are numba functions made with :func:`kernel` or :func:`row_kernel`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from adcs_toolbox.core._kernels import kernel, row_kernel
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.sim.compiled_step import Draw

__all__ = ["Declaration", "kernel", "row_kernel", "ROLES"]

ROLES = ("output", "update", "step", "project", "rate")
"""The kernels a declaration may give, in this order."""

_NUMBERS = (bool, int, float, np.bool_, np.integer, np.floating)


@dataclass(frozen=True)
class Declaration:
    """A block's parameters, draws and per-run kernels, stated once for both engines.

    Each kernel works on one run. Its arguments are bound **by name**, from its Python
    signature: ``t`` (time, s), ``dt`` (the sample period, s; ``update``), ``h`` (the RK4
    step, s; ``step``), ``x`` (the run's state row), ``x_next`` (the next state row;
    ``update`` and ``step``), a field ``f`` of the block's ``StateLayout`` (its columns of
    ``x``) or ``f_next`` (of ``x_next``), an input port, an output port (written by
    ``output``; read by ``update``: this sample's value), a parameter, a draw, ``work`` (a
    buffer of :attr:`work_shape`; ``step``). A scalar port is a ``(1,)`` row.

    Attributes
    ----------
    params : mapping of str to value
        Parameter name → value (a number, a bool or a numpy array), in the order the
        compiled loop takes them. Values are arguments of the compiled loop, not structure:
        other values do not recompile it. An array that is read-only or not C-contiguous is
        copied into one that is (both engines' kernels are compiled for that form only).
    tables : tuple of str
        The parameters that are per-run tables: arrays of leading axis 1 (shared by all
        runs) or B (one row per run), whose kernels see the run's row.
    draws : mapping of str to Draw
        The random numbers drawn at each sample, name → :class:`Draw`, in the order they
        are drawn (at each sample the ``output`` draws, then the ``update`` draws). The Python
        loop draws them from ``ctx.rng`` in this order, the compiled engine before its loop.
    output : callable or None
        Per-run kernel writing the outputs (None when every output is a state field).
    update : callable or None
        Discrete blocks: per-run kernel writing the next state (``x_next`` or ``f_next``
        fields; the fields it does not name keep their value); None when the state never
        changes.
    step : callable or None
        Continuous blocks: one RK4 step of ``h`` seconds with the inputs held, into
        ``x_next`` (which may be ``x``).
    project : callable or None
        Continuous blocks: maps the run's state back onto its manifold, in place (``x``).
    rate : callable or None
        Continuous blocks: ``|ω|`` of the run's state, rad/s (the engine's step-size guard).
    state_outputs : mapping of str to str
        Output port → state field it shows: a copy, made at each sample, in a discrete block
        (its outputs are held between samples); its columns of the state in a continuous one (in the Python
        loop a C-contiguous view, or a copy where the columns are not contiguous).
    param_outputs : mapping of str to str
        Output port → per-run table it shows, with no state and no kernel (e.g. a constant
        source): the table is ``(1 or B, port size)``, each run's row copied into the port at
        each sample (in both engines).
    work_shape : tuple of int
        Shape of ``step``'s work buffer, allocated once per call.
    """

    params: Mapping = field(default_factory=dict)
    tables: tuple = ()
    draws: Mapping = field(default_factory=dict)
    output: Callable | None = None
    update: Callable | None = None
    step: Callable | None = None
    project: Callable | None = None
    rate: Callable | None = None
    state_outputs: Mapping = field(default_factory=dict)
    param_outputs: Mapping = field(default_factory=dict)
    work_shape: tuple = (0,)

    def __post_init__(self) -> None:
        # every simulate call declares every block again: the common types are checked first (dict, tuple)
        for name in ("params", "draws", "state_outputs", "param_outputs"):
            value = getattr(self, name)
            if type(value) is not dict and not isinstance(value, Mapping):
                raise InputTypeError(f"Expected `Declaration.{name}` to be a mapping, got {type(value).__name__}.")
            object.__setattr__(self, name, dict(value))
        for name in ("tables", "work_shape"):
            value = getattr(self, name)
            if type(value) is not tuple:
                if not isinstance(value, (tuple, list)):
                    raise InputTypeError(f"Expected `Declaration.{name}` to be a tuple, got {type(value).__name__}.")
                object.__setattr__(self, name, tuple(value))
        unknown = [n for n in self.tables if n not in self.params]
        if unknown:
            raise ValidationError(f"`Declaration.tables` names {unknown}, which are not in `params`.")
        unknown = [n for n in self.param_outputs.values() if n not in self.tables]
        if unknown:
            raise ValidationError(f"`Declaration.param_outputs` names {unknown}, which are not in `tables`.")
        copies = {}  # one numba type per dtype and rank: a read-only or strided array would compile the loops again
        for name, value in self.params.items():
            if isinstance(value, np.ndarray):
                if name in self.tables and value.ndim == 0:
                    raise ValidationError(
                        f"`Declaration.params[{name!r}]` is a table but a 0-d array; tables have rows."
                    )
                if not (value.flags.c_contiguous and value.flags.writeable):
                    copies[name] = np.array(value, order="C")
            elif name in self.tables or not isinstance(value, _NUMBERS):
                kind = "a numpy array" if name in self.tables else "a numpy array or a number"
                raise InputTypeError(
                    f"Expected `Declaration.params[{name!r}]` to be {kind}, got {type(value).__name__}."
                )
        if copies:
            object.__setattr__(self, "params", {**self.params, **copies})
        for name, draw in self.draws.items():
            if not isinstance(draw, Draw):
                raise InputTypeError(f"Expected `Declaration.draws[{name!r}]` to be a Draw, got {type(draw).__name__}.")
            if draw.sqrt_dt and draw.phase == "output":
                raise ValidationError(
                    f"`Declaration.draws[{name!r}]` scales by sqrt(dt) but is drawn by `output`, which has no dt."
                )
        for role in ROLES:
            kern = getattr(self, role)
            if kern is not None and not callable(kern):
                raise InputTypeError(f"Expected `Declaration.{role}` to be a numba kernel, got {type(kern).__name__}.")

    def kernels(self) -> tuple:
        """The kernels in the order of :data:`ROLES` (None where absent).

        Returns
        -------
        tuple
        """
        return tuple(getattr(self, role) for role in ROLES)
