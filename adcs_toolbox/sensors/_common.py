"""Parameter checks shared by the sensor models."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array, nonnegative_float
from adcs_toolbox.errors import ValidationError

FAULTS = (None, "dropout", "stuck")


def vector3(value: ArrayLike, name: str) -> np.ndarray:
    """A fixed 3-vector parameter, as a read-only copy.

    Parameters
    ----------
    value : array_like, shape (3,)
        The vector (the caller's unit).
    name : str
        Parameter name, for the error message.

    Returns
    -------
    numpy.ndarray, shape (3,)
    """
    arr = np.array(as_array(value, name, tail=(3,)), dtype=float)
    if arr.shape != (3,):
        raise ValidationError(f"Expected `{name}` to have shape (3,), got {arr.shape}.")
    arr.setflags(write=False)
    return arr


def probability(value: float, name: str) -> float:
    """A probability in [0, 1).

    Parameters
    ----------
    value : float
        The candidate (dimensionless).
    name : str
        Parameter name, for the error message.

    Returns
    -------
    float
    """
    p = nonnegative_float(value, name)
    if p >= 1.0:
        raise ValidationError(f"Expected `{name}` in [0, 1), got {value!r}.")
    return p


def check_fault(fault: str | None, start_s: float) -> tuple:
    """A validated sensor fault and its start time.

    Parameters
    ----------
    fault : {None, "dropout", "stuck"}
        No fault, no samples (``"dropout"``) or a frozen value (``"stuck"``).
    start_s : float
        Time the fault begins, s.

    Returns
    -------
    tuple
        ``(fault, start_s)``; ``start_s`` is ``None`` without a fault.
    """
    if fault not in FAULTS:
        raise ValidationError(f"Expected `fault` in {FAULTS}, got {fault!r}.")
    return fault, (None if fault is None else nonnegative_float(start_s, "fault_start_s"))
