"""Rule initialisation by clustering: fuzzy c-means (genfis3) and subtractive (genfis2).

Both work on inputs scaled to [0, 1] per feature, so features of different units weigh
alike, and return cluster centres and per-feature spreads in the original units.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.errors import ValidationError

__all__ = ["fuzzy_cmeans", "subtractive_clustering"]

_MAX_POINTS = 3000  # subtractive clustering is O(n²) in memory: a random subset beyond this


def _scale(x: np.ndarray) -> tuple:
    """``x`` scaled to [0, 1] per column, with the offsets and spans that undo it."""
    lo = x.min(axis=0)
    span = x.max(axis=0) - lo
    span = np.where(span > 0, span, 1.0)
    return (x - lo) / span, lo, span


def _spreads(z: np.ndarray, weights: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Weighted standard deviation of the points about each centre, per feature (scaled units)."""
    diff2 = (z[None, :, :] - centres[:, None, :]) ** 2
    var = np.einsum("cn,cnd->cd", weights, diff2) / np.maximum(weights.sum(axis=1, keepdims=True), 1e-300)
    return np.sqrt(np.maximum(var, 1e-6))


def fuzzy_cmeans(
    x: ArrayLike, n_clusters: int, *, m: float = 2.0, max_iter: int = 200, tol: float = 1e-6, rng: np.random.Generator
) -> tuple:
    """Fuzzy c-means (Bezdek) on ``x`` ``(n, d)``.

    Parameters
    ----------
    x : array_like, shape (n, d)
        Data, any units per column.
    n_clusters : int
        Number of clusters (rules).
    m : float, keyword-only
        Fuzzifier (> 1); 2 as MATLAB's fcm.
    max_iter : int, keyword-only
        Iteration limit (default 200).
    tol : float, keyword-only
        Convergence tolerance on the largest change of a membership (default 1e-6).
    rng : numpy.random.Generator, keyword-only
        Seeded generator for the initial memberships.

    Returns
    -------
    tuple of numpy.ndarray
        ``(centres (c, d), spreads (c, d))`` in the units of ``x``; spreads are the
        membership-weighted standard deviations (the σ of Gaussian MFs).
    """
    if n_clusters < 1:
        raise ValidationError(f"Expected `n_rules` >= 1, got {n_clusters}.")
    z, lo, span = _scale(np.asarray(x, dtype=float))
    n = z.shape[0]
    c = min(n_clusters, n)
    u = rng.random((c, n))
    u /= u.sum(axis=0, keepdims=True)
    for _ in range(max_iter):
        um = u**m
        centres = um @ z / um.sum(axis=1, keepdims=True)
        d2 = np.maximum(((z[None, :, :] - centres[:, None, :]) ** 2).sum(axis=-1), 1e-300)
        inv = d2 ** (-1.0 / (m - 1))
        new = inv / inv.sum(axis=0, keepdims=True)
        done = np.abs(new - u).max() < tol
        u = new
        if done:
            break
    um = u**m
    centres = um @ z / um.sum(axis=1, keepdims=True)
    spreads = _spreads(z, um, centres)
    order = np.lexsort(centres.T[::-1])  # deterministic rule order
    return lo + centres[order] * span, spreads[order] * span


def subtractive_clustering(
    x: ArrayLike, *, radius: float = 0.5, rng: np.random.Generator, max_clusters: int = 100
) -> tuple:
    """Subtractive clustering (Chiu 1994), as MATLAB's subclust/genfis2.

    Parameters
    ----------
    x : array_like, shape (n, d)
        Data, any units per column (a random subset of 3000 points is used beyond that size).
    radius : float, keyword-only
        Range of influence of a centre, in [0, 1] scaled units (default 0.5).
    rng : numpy.random.Generator, keyword-only
        Seeded generator for the subset.
    max_clusters : int, keyword-only
        Upper bound on the number of centres.

    Returns
    -------
    tuple of numpy.ndarray
        ``(centres (c, d), spreads (c, d))``; spreads ``radius·range/√8`` as genfis2.
    """
    if not 0 < radius <= 1:
        raise ValidationError(f"Expected `cluster_radius` in (0, 1], got {radius!r}.")
    z, lo, span = _scale(np.asarray(x, dtype=float))
    if z.shape[0] > _MAX_POINTS:
        z = z[rng.choice(z.shape[0], _MAX_POINTS, replace=False)]
    alpha, beta = 4.0 / radius**2, 4.0 / (1.5 * radius) ** 2
    d2 = ((z[:, None, :] - z[None, :, :]) ** 2).sum(axis=-1)
    potential = np.exp(-alpha * d2).sum(axis=1)
    first = potential.max()
    centres: list[np.ndarray] = []
    accept, reject = 0.5, 0.15
    while len(centres) < max_clusters:
        k = int(np.argmax(potential))
        p = potential[k]
        if p > accept * first:
            pass
        elif p < reject * first:
            break
        else:
            dmin = min(np.sqrt(((z[k] - c) ** 2).sum()) for c in centres) if centres else np.inf
            if dmin / radius + p / first < 1.0:
                potential[k] = 0.0
                continue
        centres.append(z[k].copy())
        potential = potential - p * np.exp(-beta * ((z - z[k]) ** 2).sum(axis=1))
        potential = np.maximum(potential, 0.0)
    found = np.array(centres)
    spreads = np.full_like(found, radius / np.sqrt(8.0))
    return lo + found * span, spreads * span
