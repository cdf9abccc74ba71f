"""Wahba's problem by Davenport's q-method, batched, with the QUEST attitude covariance.

Minimises ``Σ a_i |b_i - C(q) r_i|²`` over unit quaternions: the optimal ``q`` is the
eigenvector of the largest eigenvalue of Davenport's 4x4 matrix
``K = [[S - σ I, z], [zᵀ, σ]]`` (scalar last) with ``B = Σ a_i b_i r_iᵀ``, ``S = B + Bᵀ``,
``z = Σ a_i b_i × r_i`` and ``σ = tr B`` (Markley & Crassidis 2014, §5.3). With weights
``a_i = 1 / σ_i²`` the error covariance of the small rotation ``δθ`` (body axes) is
``P = [Σ a_i (I - b_i b_iᵀ)]⁻¹`` (Shuster 1981).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import cross_product, unit_vectors
from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import ValidationError

__all__ = ["q_method", "quest_covariance"]

_MIN_SINE = 1e-6


def _checked(body: ArrayLike, ref: ArrayLike, weights: ArrayLike | None) -> tuple:
    """Unit observation and reference directions ``(..., m, 3)`` and their weights ``(..., m)``."""
    b = as_array(body, "body", tail=(3,))
    r = as_array(ref, "ref", tail=(3,))
    if b.shape != r.shape or b.ndim < 2:
        raise ValidationError(f"Expected `body` and `ref` of the same shape (..., m, 3), got {b.shape} and {r.shape}.")
    if np.any(np.linalg.norm(b, axis=-1) == 0) or np.any(np.linalg.norm(r, axis=-1) == 0):
        raise ValidationError("Expected non-zero observation vectors in `body` and `ref`.")
    w = np.broadcast_to(as_array(weights, "weights"), b.shape[:-1]) if weights is not None else np.ones(b.shape[:-1])
    if np.any(w <= 0):
        raise ValidationError("Expected positive `weights` (1 / σ², rad⁻²).")
    return unit_vectors(b), unit_vectors(r), w


def _observable(v: np.ndarray) -> np.ndarray:
    """True where the unit observations ``v`` (..., m, 3) span two directions (not all parallel)."""
    return np.any(np.linalg.norm(cross_product(v[..., :1, :], v), axis=-1) > _MIN_SINE, axis=-1)


def q_method(body: ArrayLike, ref: ArrayLike, weights: ArrayLike | None = None) -> np.ndarray:
    """Optimal attitude from ``m >= 2`` vector observations.

    Parameters
    ----------
    body : array_like, shape (..., m, 3)
        Observed directions, body axes (normalised here).
    ref : array_like, shape (..., m, 3)
        The same directions, inertial axes.
    weights : array_like, shape (..., m), optional
        ``a_i`` (e.g. ``1 / σ_i²``); default equal.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Quaternions (scalar last, ``q4 >= 0``) minimising Wahba's loss.

    Raises
    ------
    ValidationError
        For zero vectors or when every observation is parallel (attitude undetermined).
    """
    b, r, w = _checked(body, ref, weights)
    if not np.all(_observable(b)) or not np.all(_observable(r)):
        raise ValidationError("Expected at least two non-parallel observations; the attitude is not determined.")
    bmat = np.einsum("...m,...mi,...mj->...ij", w, b, r)
    s = bmat + np.swapaxes(bmat, -1, -2)
    z = np.einsum("...m,...mi->...i", w, cross_product(b, r))
    sigma = np.trace(bmat, axis1=-2, axis2=-1)
    k = np.zeros((*bmat.shape[:-2], 4, 4))
    k[..., :3, :3] = s - sigma[..., None, None] * np.eye(3)
    k[..., :3, 3] = z
    k[..., 3, :3] = z
    k[..., 3, 3] = sigma
    _, vectors = np.linalg.eigh(k)
    q = vectors[..., :, -1]
    return np.where(q[..., 3:4] < 0, -q, q)


def quest_covariance(body: ArrayLike, weights: ArrayLike) -> np.ndarray:
    """Covariance ``P = [Σ a_i (I - b_i b_iᵀ)]⁻¹`` of the attitude error (rad², body axes).

    Parameters
    ----------
    body : array_like, shape (..., m, 3)
        Observed directions.
    weights : array_like, shape (..., m)
        ``a_i = 1 / σ_i²`` with σ_i the angular noise of observation i, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Covariance of the small rotation ``δθ`` (body axes), rad².
    """
    b, _, w = _checked(body, body, weights)
    info = np.einsum("...m,...mij->...ij", w, np.eye(3) - b[..., :, None] * b[..., None, :])
    return np.linalg.inv(info)
