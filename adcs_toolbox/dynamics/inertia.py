"""Inertia tensors: validation of physically possible bodies."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import ShapeError, ValidationError

__all__ = ["inertia_matrix", "is_physical_inertia"]

_SYM_TOL = 1e-9  # relative asymmetry tolerated in a 3x3 tensor


def is_physical_inertia(moments: ArrayLike) -> np.ndarray:
    """Whether principal moments describe a rigid body.

    Parameters
    ----------
    moments : array_like, shape (..., 3)
        Principal moments of inertia, kg·m².

    Returns
    -------
    numpy.ndarray of bool, shape (...)
        True where every moment is positive and the triangle inequality
        ``I_i + I_j >= I_k`` holds for every permutation.
    """
    m = as_array(moments, "moments", tail=(3,))
    total = m.sum(axis=-1, keepdims=True)
    return np.all(m > 0, axis=-1) & np.all(total - m >= m * (1 - 1e-12), axis=-1)


def inertia_matrix(inertia: ArrayLike) -> np.ndarray:
    """Validate an inertia and return it as a batch of 3x3 tensors.

    Parameters
    ----------
    inertia : array_like
        Principal moments ``(3,)`` or per run ``(B, 3)``, or full symmetric tensors
        ``(3, 3)`` or ``(B, 3, 3)``, kg·m², in body axes. A ``(3, 3)`` array is always one
        tensor; principal moments of exactly three runs are passed as ``(3, 3, 3)``
        diagonal tensors (``moments[:, :, None] * np.eye(3)``).

    Returns
    -------
    numpy.ndarray, shape (n, 3, 3)
        ``n = 1`` for one inertia shared by all runs, else ``B``.

    Raises
    ------
    ShapeError
        For any other shape.
    ValidationError
        If a tensor is not symmetric, not positive definite, or its principal moments
        break the triangle inequality (no rigid body has them).
    """
    arr = as_array(inertia, "inertia")
    if arr.shape == (3,) or (arr.ndim == 2 and arr.shape[1] == 3 and arr.shape != (3, 3)):
        moments = np.atleast_2d(arr)
        tensors = np.einsum("bi,ij->bij", moments, np.eye(3))
    elif arr.shape == (3, 3) or (arr.ndim == 3 and arr.shape[1:] == (3, 3)):
        tensors = arr.reshape(-1, 3, 3)
        scale = np.abs(tensors).max(axis=(1, 2))
        asym = np.abs(tensors - tensors.transpose(0, 2, 1)).max(axis=(1, 2))
        if np.any(asym > _SYM_TOL * np.maximum(scale, 1e-300)):
            raise ValidationError("Expected `inertia` to be a symmetric 3x3 tensor, got an asymmetric one.")
        tensors = 0.5 * (tensors + tensors.transpose(0, 2, 1))
        moments = np.linalg.eigvalsh(tensors)
    else:
        raise ShapeError(f"Expected `inertia` to have shape (3,), (B, 3), (3, 3) or (B, 3, 3), got {arr.shape}.")
    if np.any(moments <= 0):
        raise ValidationError(
            f"Expected `inertia` to be positive definite (principal moments > 0 kg·m²), "
            f"got moments {np.round(moments[np.any(moments <= 0, axis=-1)][0], 6).tolist()}."
        )
    bad = ~is_physical_inertia(moments)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValidationError(
            f"`inertia` principal moments {np.round(moments[i], 6).tolist()} kg·m² (run {i}) break "
            "the triangle inequality I_i + I_j >= I_k; no rigid body has them."
        )
    return tensors
