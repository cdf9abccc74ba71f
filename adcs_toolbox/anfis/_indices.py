"""Validation of the input-index options of :class:`~adcs_toolbox.anfis.ANFISRegressor`."""

from __future__ import annotations

from numbers import Integral
from typing import Any

import numpy as np

from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["input_indices", "premise_indices"]


def premise_indices(value: Any, d: int) -> np.ndarray:
    """The inputs the rules read: ``premise_inputs`` validated (all ``d`` inputs for ``None``).

    Parameters
    ----------
    value : None or sequence of int
        ``ANFISRegressor.premise_inputs``.
    d : int
        Number of inputs.

    Returns
    -------
    numpy.ndarray of int
        Distinct indices in ``[0, d)``, in the order given.
    """
    return input_indices(value, d, "premise_inputs")


def input_indices(value: Any, d: int, name: str) -> np.ndarray:
    """A set of input indices validated, the parameter named in errors (all ``d`` inputs for ``None``).

    Parameters
    ----------
    value : None or sequence of int
        The option's value.
    d : int
        Number of inputs.
    name : str
        The option's name, for errors.

    Returns
    -------
    numpy.ndarray of int
        Distinct indices in ``[0, d)``, in the order given.
    """
    if value is None:
        return np.arange(d, dtype=np.intp)
    expected = f"None or a non-empty sequence of distinct input indices in [0, {d})"
    items = value.tolist() if isinstance(value, np.ndarray) else value
    if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
        raise InputTypeError(f"Expected `{name}` to be {expected}, got {value!r}.")
    items = list(items)
    if not all(isinstance(i, Integral) and not isinstance(i, bool) for i in items):
        raise InputTypeError(f"Expected `{name}` to be {expected}, got {value!r}.")
    out = np.asarray(items, dtype=np.intp)
    if out.size == 0 or out.min() < 0 or out.max() >= d or np.unique(out).size != out.size:
        raise ValidationError(f"Expected `{name}` to be {expected}, got {value!r}.")
    return out
