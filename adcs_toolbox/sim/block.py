"""The block protocol every simulation component implements.

A block has named input and output ports, a batched state ``x`` of shape ``(B, n)``
(``n`` may be 0) and either

* a discrete behaviour, ``output(t, x, u)`` and ``update(t, x, u, dt)``, evaluated at its
  sample time (every engine step by default; outputs are held in between), or
* a continuous behaviour, ``derivative(t, x, u)`` integrated by the engine (RK4, inputs held
  over the step: zero-order hold), with ``output(t, x, u)`` reading the state only.

``u`` is a dict from input-port name to an array ``(B, *port.shape)``; ``output`` returns a
dict from output-port name to such arrays. Blocks keep no per-simulation data on ``self``:
everything that changes during a run lives in ``x``, so one block object may be simulated
many times, with any batch size, and exported to python-control.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial

import numpy as np

from adcs_toolbox.core.integrators import rk4_step
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["Port", "Block", "ContinuousBlock"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def check_name(value, what: str) -> str:
    """Return ``value`` if it is a valid identifier-like name, else raise."""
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


class Block:
    """Base class of discrete (and, through :class:`ContinuousBlock`, continuous) blocks.

    Subclasses set the class attributes below (or properties of the same names) and
    override :meth:`output`, and :meth:`update` when they have a state.

    Attributes
    ----------
    inputs, outputs : tuple of Port
        The block's ports.
    n_states : int
        Number of state scalars per run.
    feedthrough : bool
        True when :meth:`output` reads the inputs of the same instant. The diagram orders
        feed-through blocks after the blocks they read, and refuses loops of them.
    sample_time : float or None
        Sample period, s, a whole multiple of the simulation step; ``None`` samples at
        every step.
    uses_rng : bool
        True when :meth:`output` or :meth:`update` draw random numbers; the engine then
        passes both the block's :class:`~adcs_toolbox.core.rng.BatchGenerator` as
        keyword ``rng``.
    update_uses_output : bool
        True when :meth:`update` needs this step's outputs; the engine then passes them
        as keyword ``y`` (a dict), so the block need not compute them twice.
    """

    inputs: tuple = ()
    outputs: tuple = ()
    n_states: int = 0
    feedthrough: bool = True
    sample_time: float | None = None
    uses_rng: bool = False
    update_uses_output: bool = False
    continuous: bool = False

    def __init__(self, name: str) -> None:
        self.name = check_name(name, "name")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"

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

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray]) -> dict:
        """Outputs at time ``t`` (s) from state ``x`` and inputs ``u``."""
        raise NotImplementedError(f"{type(self).__name__} must implement output()")

    def update(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], dt: float, rng=None) -> np.ndarray:
        """State at the next sample, ``dt`` seconds after ``t`` (default: unchanged).

        ``rng`` is passed (as a keyword) only to blocks with ``uses_rng``. Return a new
        array, or ``x`` itself when nothing changed; never modify ``x`` in place (the
        engine checks new states for NaN and infinity, not the one it already checked).
        """
        return x


class ContinuousBlock(Block):
    """A block whose state obeys ``dx/dt = derivative(t, x, u)``.

    Its outputs depend on the state only (no feed-through), which breaks every loop
    through it.
    """

    feedthrough = False
    continuous = True

    def derivative(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray]) -> np.ndarray:
        """State derivative ``dx/dt`` of shape ``(B, n_states)``, units of x per second."""
        raise NotImplementedError(f"{type(self).__name__} must implement derivative()")

    def held_derivative(self, u: Mapping[str, np.ndarray]) -> Callable[[float, np.ndarray], np.ndarray]:
        """``f(t, x)``: the derivative with the inputs ``u`` held over one engine step.

        The engine calls this once per step and ``f`` at every RK4 stage. The default
        wraps :meth:`derivative`; a block whose derivative has a term depending only on
        ``u`` may override it to compute that term once per step instead of per stage.
        """
        return partial(_with_inputs, self.derivative, u)

    def held_step(self, u: Mapping[str, np.ndarray]) -> Callable[[float, np.ndarray, float], np.ndarray]:
        """``step(t, x, h)``: one classical RK4 step of ``h`` seconds with the inputs ``u`` held.

        The default is :func:`~adcs_toolbox.core.integrators.rk4_step` on
        :meth:`held_derivative`; a block may override it with the same step computed in
        one compiled kernel (the rigid body does).
        """
        return partial(rk4_step, self.held_derivative(u))

    def project(self, x: np.ndarray) -> np.ndarray:
        """Map a state back onto its manifold after each step (default: identity)."""
        return x


def _with_inputs(derivative, u, t, x):
    return derivative(t, x, u)


def batch_parameter(value: np.ndarray, name: str, batch: int) -> np.ndarray:
    """Check that a per-run parameter of leading size 1 or ``batch`` fits ``batch`` runs."""
    if value.shape[0] not in (1, batch):
        raise ValidationError(
            f"Expected `{name}` to hold 1 or {batch} runs (the simulated batch), got {value.shape[0]}."
        )
    return value


def require_block(value, what: str) -> Block:
    """Return ``value`` if it is a :class:`Block`, else raise :class:`InputTypeError`."""
    if not isinstance(value, Block):
        raise InputTypeError(f"Expected `{what}` to be a Block, got {type(value).__name__}.")
    return value
