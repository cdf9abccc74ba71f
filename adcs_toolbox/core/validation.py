"""Validation helpers shared by every layer.

Each helper names the parameter it checks and the form it expected, so that a bad
argument fails at the public boundary with a readable message instead of deep inside
numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.errors import InputTypeError, ShapeError, ValidationError

__all__ = [
    "as_array",
    "as_vector_batch",
    "positive_float",
    "nonnegative_float",
    "positive_int",
    "time_grid",
]


def _shape_text(tail: Sequence[int]) -> str:
    inner = ", ".join(str(n) for n in tail)
    return f"(..., {inner})" if tail else "(...)"


def as_array(value: ArrayLike, name: str, *, tail: Sequence[int] = (), finite: bool = True) -> np.ndarray:
    """Convert ``value`` to a float array whose trailing axes are ``tail``.

    Parameters
    ----------
    value : array_like
        The value to convert.
    name : str
        Parameter name used in error messages.
    tail : sequence of int, optional
        Required trailing shape, e.g. ``(4,)`` for quaternions.
    finite : bool, optional
        If true (default), NaN and infinity are refused.

    Returns
    -------
    numpy.ndarray
        A float64 array (a view when no conversion was needed).

    Raises
    ------
    InputTypeError
        If ``value`` is not numeric.
    ShapeError
        If the trailing shape differs from ``tail``.
    ValidationError
        If ``finite`` and the array holds NaN or infinity.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(
            f"Expected `{name}` to be a numeric array of shape {_shape_text(tail)}, got {type(value).__name__}."
        ) from exc
    tail = tuple(tail)
    if tail and (arr.ndim < len(tail) or arr.shape[arr.ndim - len(tail) :] != tail):
        raise ShapeError(f"Expected `{name}` to have shape {_shape_text(tail)}, got {arr.shape}.")
    if finite and not np.isfinite(arr).all():
        raise ValidationError(f"Expected `{name}` to be finite, got NaN or infinity.")
    return arr


def as_vector_batch(value: ArrayLike, name: str, size: int) -> np.ndarray:
    """Return ``value`` as a batch of vectors of shape ``(B, size)``.

    A single vector of shape ``(size,)`` becomes ``(1, size)``.

    Parameters
    ----------
    value : array_like
        Vector ``(size,)`` or batch ``(B, size)``.
    name : str
        Parameter name used in error messages.
    size : int
        Length of each vector.

    Returns
    -------
    numpy.ndarray
        Array of shape ``(B, size)``, in the unit of ``value``.

    Raises
    ------
    ShapeError
        If ``value`` is neither ``(size,)`` nor ``(B, size)``.
    """
    arr = as_array(value, name, tail=(size,))
    if arr.ndim == 1:
        return arr[None, :]
    if arr.ndim != 2:
        raise ShapeError(f"Expected `{name}` to have shape ({size},) or (B, {size}), got {arr.shape}.")
    return arr


def _real(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputTypeError(f"Expected `{name}` to be a real number, got {value!r}.")
    out = float(value)
    if not math.isfinite(out):
        raise ValidationError(f"Expected `{name}` to be finite, got {value!r}.")
    return out


def positive_float(value: float, name: str) -> float:
    """Return ``value`` as a float after checking it is finite and > 0.

    Parameters
    ----------
    value : float or int
        The number to check (a bool is refused), in the unit of the parameter.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number.
    ValidationError
        If ``value`` is not finite or is <= 0.
    """
    out = _real(value, name)
    if out <= 0.0:
        raise ValidationError(f"Expected `{name}` > 0, got {value!r}.")
    return out


def nonnegative_float(value: float, name: str) -> float:
    """Return ``value`` as a float after checking it is finite and >= 0.

    Parameters
    ----------
    value : float or int
        The number to check (a bool is refused), in the unit of the parameter.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number.
    ValidationError
        If ``value`` is not finite or is < 0.
    """
    out = _real(value, name)
    if out < 0.0:
        raise ValidationError(f"Expected `{name}` >= 0, got {value!r}.")
    return out


def positive_int(value: int, name: str) -> int:
    """Return ``value`` as an int after checking it is an integer >= 1.

    Parameters
    ----------
    value : int
        The count to check (a bool or a float is refused).
    name : str
        Parameter name used in error messages.

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    InputTypeError
        If ``value`` is not an integer.
    ValidationError
        If ``value`` < 1.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"Expected `{name}` to be an integer >= 1, got {value!r}.")
    if value < 1:
        raise ValidationError(f"Expected `{name}` to be an integer >= 1, got {value!r}.")
    return int(value)


def time_grid(t_final: float, dt: float) -> tuple[float, float, int]:
    """Check a fixed-step time grid and return ``(t_final, dt, n_steps)``.

    Parameters
    ----------
    t_final : float
        Final time, s. Must be at least ``dt`` and a whole multiple of it.
    dt : float
        Step, s. Must be > 0.

    Returns
    -------
    tuple of (float, float, int)
        ``(t_final, dt, n_steps)``: times in s, ``n_steps * dt == t_final`` to 1e-9 relative.

    Raises
    ------
    ValidationError
        If ``dt <= 0``, ``t_final < dt`` or ``t_final`` is not a whole multiple of ``dt``.
    """
    dt = positive_float(dt, "dt")
    t_final = _real(t_final, "t_final")
    if t_final < dt:
        raise ValidationError(f"Expected `t_final` >= dt = {dt!r} s, got {t_final!r}.")
    n_steps = int(round(t_final / dt))
    if abs(n_steps * dt - t_final) > 1e-9 * max(t_final, 1.0):
        raise ValidationError(f"Expected `t_final` to be a whole multiple of dt = {dt!r} s, got {t_final!r}.")
    return t_final, dt, n_steps
