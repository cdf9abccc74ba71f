"""What a block gives the compiled engine: its kernels (:class:`CompiledStep`) and its random draws (:class:`Draw`).

Both are re-exported by :mod:`adcs_toolbox.sim.block` and :mod:`adcs_toolbox.sim`; the
engine that uses them is :mod:`adcs_toolbox.sim.compiled` (see docs/compiled_engine.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["CompiledStep", "Draw"]


_DRAW_PHASES = ("output", "update")
_DRAW_KINDS = ("normal", "uniform", "constant")


@dataclass(frozen=True)
class Draw:
    """Random numbers a block's Python method draws at each of its samples (for the compiled engine).

    Kernels cannot draw from the per-run :class:`~adcs_toolbox.core.rng.BatchGenerator`, so
    the compiled engine draws the block's numbers before the loop, from the same streams and
    in the same order as the Python engine (at each sample: the ``output`` draws, then the
    ``update`` draws), and hands the kernels each sample's row.

    Parameters
    ----------
    phase : {"output", "update"}
        The method that draws it.
    kind : {"normal", "uniform", "constant"}
        ``"normal"``: ``ctx.rng.normal(tail, scale)``; ``"uniform"``: ``ctx.rng.uniform(tail)``
        on [0, 1); ``"constant"``: no draw, a row filled with ``value`` (e.g. the zero noise of
        a noise-free sensor, so that the kernel's arguments do not depend on the noise).
    tail : tuple of int
        Shape of one run's draw (non-empty, e.g. ``(3,)``).
    scale : float
        Standard deviation of a normal draw, in the unit of the samples.
    sqrt_dt : bool
        Multiply ``scale`` by ``sqrt(dt)``, dt the block's sample period, s (a random walk).
    value : float
        The value of a ``"constant"`` row.
    """

    phase: str
    kind: str
    tail: tuple
    scale: float = 1.0
    sqrt_dt: bool = False
    value: float = 0.0

    def __post_init__(self) -> None:
        if self.phase not in _DRAW_PHASES:
            raise ValidationError(f"Expected `Draw.phase` to be 'output' or 'update', got {self.phase!r}.")
        if self.kind not in _DRAW_KINDS:
            raise ValidationError(f"Expected `Draw.kind` to be 'normal', 'uniform' or 'constant', got {self.kind!r}.")
        if not self.tail or not all(isinstance(n, (int, np.integer)) and n > 0 for n in self.tail):
            raise ValidationError(f"Expected `Draw.tail` to be a non-empty shape of positive ints, got {self.tail!r}.")


@dataclass(frozen=True)
class CompiledStep:
    """A block's step as numba kernels, for the compiled engine (:mod:`adcs_toolbox.sim.compiled`).

    The engine calls each kernel on one run at a time, with flat arguments (no tuples):
    ``x`` is that run's state ``(n,)``, ``*u`` its inputs in the order of ``Block.inputs``
    (each ``(*shape)``, one row; ``(1,)`` for a scalar port), ``*p`` the values :attr:`params` (per-run tables cut to
    the run's row, C-contiguous, leading axis dropped), ``*y`` the output buffers in the
    order of ``Block.outputs`` without the ports in :attr:`state_outputs`; ``*d`` are the
    current sample's rows of the block's :attr:`draws` of that phase, in their order. The kernels
    must do the arithmetic of the block's Python methods in the same order, so that both
    engines give the same bits. A block with a :class:`~adcs_toolbox.sim.Declaration` gets its
    ``CompiledStep`` derived (:mod:`adcs_toolbox.sim.derive`); writing one by hand, in
    ``compiled()``, is the older protocol.

    Attributes
    ----------
    params : tuple
        Parameter values passed to every kernel (arrays or scalars); they are arguments of
        the compiled loop, so other values of them do not recompile it.
    batched : tuple of bool
        For each of :attr:`params`: True for a table of one row for all runs or one row per
        run (leading axis 1 or B), cut to the run's row (the leading axis dropped).
    output : callable or None
        ``output(t, x, *u, *p, *d, *y)``, writing the outputs into ``y``; None when every output
        is in :attr:`state_outputs`.
    update : callable or None
        Discrete blocks: ``update(t, x, *u, *p, *d, dt, x_next)``, the state at the next sample
        into ``x_next`` (not ``x``); None when the state never changes.
    step : callable or None
        Continuous blocks: ``step(t, x, *u, *p, h, work, x_next)``, one RK4 step of ``h`` s,
        inputs held; ``work`` a buffer of :attr:`work_shape` the engine allocates once per
        call; ``x_next`` may be ``x`` (the engine steps in place).
    project : callable or None
        Continuous blocks: ``project(x)``, in place on the run's ``(n,)`` state, after each
        engine step.
    rate : callable or None
        Continuous blocks: ``rate(x) -> float``, ``|ω|`` of the run's state, rad/s (the
        step-size guard).
    state_outputs : tuple of (str, int, int)
        Continuous blocks: output ports that are columns ``start:stop`` of the state (no
        kernel, no copy). A discrete block copies its state into its outputs in ``output``: a
        view would show the updated state before the next sample, where the output is held.
    work_shape : tuple of int
        Shape of the ``step`` kernel's work buffer (``(0,)`` for none).
    draws : tuple of Draw
        The random numbers the block's ``output`` and ``update`` draw at each sample, in the
        order they draw them (discrete blocks).
    """

    params: tuple = ()
    batched: tuple = ()
    output: Callable | None = None
    update: Callable | None = None
    step: Callable | None = None
    project: Callable | None = None
    rate: Callable | None = None
    state_outputs: tuple = ()
    work_shape: tuple = (0,)
    draws: tuple = ()

    def __post_init__(self) -> None:
        for name in ("params", "batched", "state_outputs", "work_shape", "draws"):
            value = getattr(self, name)
            if not isinstance(value, (tuple, list)):
                raise InputTypeError(f"Expected `CompiledStep.{name}` to be a tuple, got {type(value).__name__}.")
            object.__setattr__(self, name, tuple(value))
        if len(self.batched) != len(self.params) or not all(isinstance(f, (bool, np.bool_)) for f in self.batched):
            raise ValidationError(
                f"Expected `CompiledStep.batched` to hold one bool per parameter ({len(self.params)}), "
                f"got {self.batched!r}."
            )
        for j, (value, batched) in enumerate(zip(self.params, self.batched)):
            if isinstance(value, np.ndarray):
                if batched and value.ndim == 0:
                    raise ValidationError(f"`CompiledStep.params[{j}]` is batched but a 0-d array; tables have rows.")
            elif batched or not isinstance(value, (bool, int, float, np.bool_, np.integer, np.floating)):
                raise InputTypeError(
                    f"Expected `CompiledStep.params[{j}]` to be a numpy array{'' if batched else ' or a number'}, "
                    f"got {type(value).__name__}."
                )
        for name in ("output", "update", "step", "project", "rate"):
            kern = getattr(self, name)
            if kern is not None and not callable(kern):
                raise InputTypeError(f"Expected `CompiledStep.{name}` to be a numba kernel, got {type(kern).__name__}.")
        if not all(isinstance(d, Draw) for d in self.draws):
            raise InputTypeError("Expected `CompiledStep.draws` to hold Draw entries.")

    @classmethod
    def _derived(cls, **fields) -> CompiledStep:
        """A step whose fields come from a checked :class:`~adcs_toolbox.sim.Declaration`
        (:func:`adcs_toolbox.sim.derive.compiled_step`): not checked again (every ``simulate`` call derives
        every block's step; the checks cost about a third of it)."""
        step = object.__new__(cls)
        for name in cls.__dataclass_fields__:
            object.__setattr__(step, name, fields[name])
        return step

    def phase_draws(self, phase: str) -> list:
        """Indices into :attr:`draws` of the draws of ``phase`` ("output" or "update"), in order."""
        return [j for j, d in enumerate(self.draws) if d.phase == phase]
