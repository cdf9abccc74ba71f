"""The block protocol every simulation component implements.

A block has named input and output ports, a batched state ``x`` of shape ``(B, n)``
(``n`` may be 0, laid out by the block's :class:`StateLayout`) and either

* a discrete behaviour, ``output(t, x, u, ctx)`` and ``update(t, x, u, dt, ctx)``,
  evaluated at its sample time (every engine step by default; outputs are held in
  between), or
* a continuous behaviour, ``derivative(t, x, u)`` integrated by the engine (RK4, inputs held
  over the step: zero-order hold), with ``output(t, x, u, ctx)`` reading the state only.

``u`` is a dict from input-port name to an array ``(B, *port.shape)``; ``output`` returns a
dict from output-port name to such arrays. ``ctx`` (a :class:`StepContext`) carries what
the engine knows besides: the block's random streams, which inputs hold one value common
to all runs, and, for ``update``, this step's outputs. The call signature is the same for
every block, whatever it uses. A block may instead state its parameters, draws and per-run
kernels once, in :meth:`Block.declaration`; those methods, and its compiled step, are then
derived (:mod:`adcs_toolbox.sim.derive`). Blocks keep no per-simulation data on ``self``: everything
that changes during a run lives in ``x``, so one block object may be simulated many times,
with any batch size, and exported to python-control.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial, wraps
from typing import TypeVar

import numpy as np

from adcs_toolbox.core.integrators import rk4_step
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.sim import derive
from adcs_toolbox.sim.compiled_step import CompiledStep, Draw
from adcs_toolbox.sim.declaration import Declaration

__all__ = [
    "Port",
    "Block",
    "ContinuousBlock",
    "StateLayout",
    "StepContext",
    "CompiledStep",
    "Draw",
    "Declaration",
    "python_fallback",
]

_Method = TypeVar("_Method", bound=Callable)
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def check_name(value, what: str) -> str:
    """Return ``value`` if it is a valid identifier-like name, else raise.

    Parameters
    ----------
    value : object
        The candidate name.
    what : str
        What the name is of, for the error message.

    Returns
    -------
    str
        ``value``.
    """
    if not isinstance(value, str) or not _NAME.match(value):
        raise ValidationError(f"Expected `{what}` to be a name of letters, digits and underscores, got {value!r}.")
    return value


@dataclass(frozen=True)
class Port:
    """A named input or output of a block.

    Parameters
    ----------
    name : str
        Port name, also the default signal name (e.g. ``"omega"``).
    shape : tuple of int
        Shape of one run's value (e.g. ``(3,)``); the signal is ``(B, *shape)``.
    unit : str
        Physical unit, e.g. ``"rad/s"``; ``"-"`` for dimensionless.
    description : str
        One line on what the signal is, with its frame.
    default : tuple of float or None
        For inputs: the constant used when nothing is connected; ``None`` (default)
        makes the input required.
    """

    name: str
    shape: tuple
    unit: str = "-"
    description: str = ""
    default: tuple | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "Port.name")

    @property
    def size(self) -> int:
        """Number of scalars in one run's value."""
        return int(np.prod(self.shape, dtype=int))


class StateLayout:
    """Named fields of a block's state row, in order.

    Parameters
    ----------
    **fields : int or tuple of int
        Field name and the shape of one run's value, e.g.
        ``StateLayout(q=4, omega=3)`` for a 7-float state ``[q1..q4, ω1..ω3]``.

    Examples
    --------
    >>> layout = StateLayout(q=4, omega=3)
    >>> layout.size, layout.slice("omega")
    (7, slice(4, 7, None))
    """

    __slots__ = ("fields", "size", "_slices")

    def __init__(self, **fields: int | tuple) -> None:
        self.fields: dict[str, tuple] = {}
        self._slices: dict[str, slice] = {}
        start = 0
        for name, shape in fields.items():
            shape = (shape,) if isinstance(shape, (int, np.integer)) else tuple(shape)
            if not shape or any(not isinstance(n, (int, np.integer)) or n < 1 for n in shape):
                raise ValidationError(f"Expected state field `{name}` to have a shape of positive ints, got {shape!r}.")
            size = int(np.prod(shape))
            self.fields[check_name(name, "StateLayout field")] = shape
            self._slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def __repr__(self) -> str:
        inner = ", ".join(f"{n}={s[0] if len(s) == 1 else s}" for n, s in self.fields.items())
        return f"StateLayout({inner})"

    def slice(self, name: str) -> slice:
        """Columns of field ``name`` in a state ``(B, size)``.

        Parameters
        ----------
        name : str
            A field name.

        Returns
        -------
        slice
        """
        try:
            return self._slices[name]
        except KeyError:
            raise ValidationError(f"State has no field {name!r}; fields are {', '.join(self.fields)}.") from None

    def get(self, x: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` of every run, ``(B, *shape)`` (a view of ``x``).

        Parameters
        ----------
        x : numpy.ndarray, shape (B, size)
            A state.
        name : str
            A field name.

        Returns
        -------
        numpy.ndarray
        """
        return x[:, self.slice(name)].reshape(x.shape[0], *self.fields[name])

    def pack(self, batch: int, **values) -> np.ndarray:
        """A new state ``(B, size)`` from every field's values (each ``(B, *shape)`` or broadcastable).

        Parameters
        ----------
        batch : int
            Number of runs B.
        **values : array_like
            One value per field, all fields given.

        Returns
        -------
        numpy.ndarray, shape (B, size)
        """
        missing = set(self.fields) - set(values)
        extra = set(values) - set(self.fields)
        if missing or extra:
            raise ValidationError(
                f"Expected the state fields {', '.join(self.fields)}; "
                f"missing {sorted(missing)}, unknown {sorted(extra)}."
            )
        x = np.empty((batch, self.size))
        for name, shape in self.fields.items():
            x[:, self._slices[name]] = np.broadcast_to(values[name], (batch, *shape)).reshape(batch, -1)
        return x


_NO_STATE = StateLayout()


class StepContext:
    """What the engine passes a block besides ``(t, x, u)``.

    Attributes
    ----------
    rng : BatchGenerator
        The block's seeded random streams, one per run (keyed by seed, block name, run).
    shared : frozenset of str
        Input ports whose value is one and the same for every run (an unconnected
        default, or an output its source declares in ``shared_outputs``); such an input
        is still a ``(B, *shape)`` array, and a block may read its row 0 only.
    outputs : dict or None
        This step's outputs of the block, set before :meth:`Block.update` is called
        (``None`` during :meth:`Block.output`).
    """

    __slots__ = ("rng", "shared", "outputs")

    def __init__(self, rng: BatchGenerator, shared: frozenset = frozenset(), outputs: dict | None = None) -> None:
        self.rng = rng
        self.shared = shared
        self.outputs = outputs


class Block:
    """Base class of discrete (and, through :class:`ContinuousBlock`, continuous) blocks.

    Subclasses set the class attributes below and override :meth:`output`, and
    :meth:`update` when they have a state.

    Attributes
    ----------
    inputs, outputs : tuple of Port
        The block's ports.
    state : StateLayout
        Named fields of the state row (default: no state).
    feedthrough : bool
        True when :meth:`output` reads the inputs of the same instant. The diagram orders
        feed-through blocks after the blocks they read, and refuses loops of them.
    sample_time : float or None
        Sample period, s, a whole multiple of the simulation step; ``None`` samples at
        every step.
    shared_outputs : frozenset of str
        Output ports whose value is the same for every run (e.g. the environment along
        one orbit); the engine tells the blocks that read them (``ctx.shared``).
    """

    inputs: tuple = ()
    outputs: tuple = ()
    state: StateLayout = _NO_STATE
    feedthrough: bool = True
    sample_time: float | None = None
    shared_outputs: frozenset = frozenset()
    continuous: bool = False

    def __init__(self, name: str) -> None:
        self.name = check_name(name, "name")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"

    @property
    def n_states(self) -> int:
        """Number of state scalars per run (``state.size``)."""
        return self.state.size

    def initial_state(self, batch: int, rng: BatchGenerator) -> np.ndarray:
        """Initial state of every run.

        Parameters
        ----------
        batch : int
            Number of runs B.
        rng : BatchGenerator
            The block's seeded random streams (one per run).

        Returns
        -------
        numpy.ndarray, shape (B, n_states)
        """
        return np.zeros((batch, self.n_states))

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Outputs at time ``t`` from state ``x`` and inputs ``u``.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, n_states)
            The block's state.
        u : mapping of str to numpy.ndarray
            Inputs, ``(B, *port.shape)`` each.
        ctx : StepContext
            Random streams and the run-shared inputs.

        Returns
        -------
        dict
            One ``(B, *port.shape)`` array per output port.
        """
        decl = self.declaration()
        if decl is None:
            raise NotImplementedError(f"{type(self).__name__} must implement output() or declaration()")
        return derive.python_methods(self, decl).output(t, x, u, ctx)

    def update(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], dt: float, ctx: StepContext) -> np.ndarray:
        """State at the next sample, ``dt`` seconds after ``t`` (default: unchanged).

        Return a new array, or ``x`` itself when nothing changed; never modify ``x`` in
        place (the engine checks new states for NaN and infinity, not the one it already
        checked).

        Parameters
        ----------
        t : float
            Time of this sample, s.
        x : numpy.ndarray, shape (B, n_states)
            The state at ``t``.
        u : mapping of str to numpy.ndarray
            Inputs at ``t``.
        dt : float
            Time to the next sample, s.
        ctx : StepContext
            Random streams, run-shared inputs and this step's outputs (``ctx.outputs``).

        Returns
        -------
        numpy.ndarray, shape (B, n_states)
        """
        decl = self.declaration()
        return x if decl is None else derive.python_methods(self, decl).update(t, x, u, dt, ctx)

    def continuous_form(self) -> Callable[[float, np.ndarray, Mapping[str, np.ndarray]], np.ndarray] | None:
        """The state equation of the block's continuous-time counterpart, or None (the default).

        A discrete block with a state may offer ``f(t, x, u) -> dx/dt`` (arguments and
        shapes as :meth:`ContinuousBlock.derivative`), the law its :meth:`update`
        discretises, with :meth:`output` unchanged; :func:`adcs_toolbox.sim.to_control`
        then exports it into a continuous-time system. The engine never calls it.

        Returns
        -------
        callable or None
        """
        return None

    def declaration(self) -> Declaration | None:
        """The block's parameters, draws and per-run kernels, stated once, or None (the default).

        A block that returns a :class:`Declaration` needs no ``output``, ``update``,
        ``held_step``, ``project``, ``rotation_rate`` or ``compiled``: both engines' code is
        derived from it (:mod:`adcs_toolbox.sim.derive`; docs/compiled_engine.md).

        Returns
        -------
        Declaration or None
        """
        return None

    def compiled(self) -> CompiledStep | None:
        """The block's step as numba kernels for the compiled engine, or None.

        A diagram compiles into one numba loop when every block returns a
        :class:`CompiledStep`; otherwise ``simulate`` runs the Python loop and names the block.
        The default derives it from :meth:`declaration` (None without one).

        Returns
        -------
        CompiledStep or None
        """
        decl = self.declaration()
        return None if decl is None else derive.compiled_step(self, decl)


class ContinuousBlock(Block):
    """A block whose state obeys ``dx/dt = derivative(t, x, u)``.

    Its outputs depend on the state only (no feed-through), which breaks every loop
    through it.
    """

    feedthrough = False
    continuous = True

    def rotation_rate(self, x: np.ndarray) -> float | None:
        """The largest rotation rate among the runs, rad/s, for the engine's step-size guard.

        Parameters
        ----------
        x : numpy.ndarray, shape (B, n)
            The states.

        Returns
        -------
        float or None
            ``max |ω|`` over the runs, rad/s; ``None`` (the default) when the block does not rotate
            (declares no ``rate`` kernel).
        """
        decl = self.declaration()
        return None if decl is None else derive.python_methods(self, decl).rotation_rate(x)

    def derivative(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray]) -> np.ndarray:
        """State derivative ``dx/dt``, units of x per second.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, n_states)
            State.
        u : mapping of str to numpy.ndarray
            Inputs, held over the engine step.

        Returns
        -------
        numpy.ndarray, shape (B, n_states)
        """
        raise NotImplementedError(f"{type(self).__name__} must implement derivative()")

    def held_derivative(self, u: Mapping[str, np.ndarray]) -> Callable[[float, np.ndarray], np.ndarray]:
        """``f(t, x)``: the derivative with the inputs ``u`` held over one engine step.

        The default wraps :meth:`derivative`.

        Parameters
        ----------
        u : mapping of str to numpy.ndarray
            Inputs held over the step.

        Returns
        -------
        callable
            ``f(t, x) -> dx/dt``.
        """
        return partial(_with_inputs, self.derivative, u)

    def held_step(self, u: Mapping[str, np.ndarray]) -> Callable[[float, np.ndarray, float], np.ndarray]:
        """``step(t, x, h)``: one classical RK4 step of ``h`` seconds with the inputs ``u`` held.

        The default is the declared ``step`` kernel (:meth:`~Block.declaration`), else
        :func:`~adcs_toolbox.core.integrators.rk4_step` on :meth:`held_derivative`.

        Parameters
        ----------
        u : mapping of str to numpy.ndarray
            Inputs held over the step.

        Returns
        -------
        callable
            ``step(t, x, h) -> x(t + h)``.
        """
        decl = self.declaration()
        if decl is not None and decl.step is not None:
            return derive.python_methods(self, decl).held_step(u)
        return partial(rk4_step, self.held_derivative(u))

    def project(self, x: np.ndarray) -> np.ndarray:
        """Map a state back onto its manifold after each step (default: identity).

        Parameters
        ----------
        x : numpy.ndarray, shape (B, n_states)
            State after an engine step.

        Returns
        -------
        numpy.ndarray, shape (B, n_states)
            The declared ``project`` kernel's result (in place), else ``x``.
        """
        decl = self.declaration()
        return x if decl is None else derive.python_methods(self, decl).project(x)


def python_fallback(method: _Method) -> _Method:
    """Mark a block's Python ``output``/``update`` as the one it runs when it has no declaration.

    For a block that is a kernel for some models or backends only (an ANFIS model, not another
    regressor; not the filterpy reference): when :meth:`Block.declaration` returns a
    :class:`Declaration` the derived method runs instead, else the decorated one (docs/architecture.md).

    Parameters
    ----------
    method : callable
        The Python method, named as the :class:`Block` method it stands for.

    Returns
    -------
    callable
        The method that dispatches on :meth:`Block.declaration`.
    """

    @wraps(method)
    def dispatch(self, *args, **kwargs):
        decl = self.declaration()
        if decl is None:
            return method(self, *args, **kwargs)
        return getattr(derive.python_methods(self, decl), method.__name__)(*args, **kwargs)

    dispatch.python_fallback = True  # type: ignore[attr-defined]
    return dispatch  # type: ignore[return-value]


def _with_inputs(derivative, u, t, x):
    return derivative(t, x, u)


def batch_parameter(value: np.ndarray, name: str, batch: int) -> np.ndarray:
    """Check that a per-run parameter of leading size 1 or ``batch`` fits ``batch`` runs.

    Parameters
    ----------
    value : numpy.ndarray
        The parameter, one row per run or one row for all.
    name : str
        Its name, for the error message.
    batch : int
        Number of runs B.

    Returns
    -------
    numpy.ndarray
        ``value``.
    """
    if value.shape[0] not in (1, batch):
        raise ValidationError(
            f"Expected `{name}` to hold 1 or {batch} runs (the simulated batch), got {value.shape[0]}."
        )
    return value


def require_block(value, what: str) -> Block:
    """Return ``value`` if it is a :class:`Block`, else raise :class:`InputTypeError`.

    Parameters
    ----------
    value : object
        The candidate block.
    what : str
        What it is, for the error message.

    Returns
    -------
    Block
    """
    if not isinstance(value, Block):
        raise InputTypeError(f"Expected `{what}` to be a Block, got {type(value).__name__}.")
    return value
