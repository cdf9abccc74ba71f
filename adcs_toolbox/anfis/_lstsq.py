"""The consequents' linear least squares: Cholesky of the normal equations, refined or replaced by pivoted QR.

The training passes (``anfis._core``) accumulate the normal equations ``[A y]ᵀ[A y]`` block by block;
:func:`solution` solves them where that is accurate and otherwise updates a QR factor over the same row
blocks.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import scipy.linalg
from scipy.linalg import lapack

__all__ = ["RCOND_MIN", "RCOND_REFINE", "MAX_REFINE", "solution", "solve_consequents"]

RCOND_MIN = 1e-15  # below this reciprocal condition number of AᵀA + ridge·I (κ·ε near 1), QR instead of Cholesky
RCOND_REFINE = 1e-8  # below this, the Cholesky solution is refined with the samples' residual
MAX_REFINE = 6


def _cholesky(gram: np.ndarray, cols: int, ridge: float) -> tuple | None:
    """Cholesky factor of the equilibrated ``AᵀA + ridge·I``: ``(factor, scale, rcond)``, or ``None``.

    ``None`` if the matrix is not positive definite (in floating point) or its reciprocal
    condition number (LAPACK ``pocon``) is below :data:`RCOND_MIN`. Equilibrated: scaled
    by ``scale = diag^(-1/2)`` on both sides to a unit diagonal.
    """
    g = gram[:cols, :cols] + ridge * np.eye(cols)
    diag = np.diag(g).copy()
    if not (np.all(diag > 0) and np.all(np.isfinite(g))):
        return None
    scale = 1.0 / np.sqrt(diag)
    g *= scale[:, None]
    g *= scale[None, :]
    try:
        factor = scipy.linalg.cho_factor(g, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    rcond, info = lapack.dpocon(factor[0], np.abs(g).sum(axis=0).max())
    if info != 0 or not rcond > RCOND_MIN:
        return None
    return factor, scale, rcond


def _normal_solution(residual_product: Callable, gram: np.ndarray, cols: int, ridge: float) -> np.ndarray | None:
    """The ridge least squares from the normal equations ``gram = [A y]ᵀ[A y]``, or ``None``.

    ``residual_product(θ)`` is ``Aᵀ(y - Aθ)``, computed from the samples.

    Cholesky; below a reciprocal condition number of :data:`RCOND_REFINE` the solution is
    refined with the residual ``y - Aθ`` of the samples themselves (not the normal
    equations), which brings it to the accuracy of a QR solution while ``κ(AᵀA)·ε`` is
    well below 1: each step shrinks the error by about that factor. It stops when a step is
    below 1e-8 of the solution (what is left is that times ``κ(AᵀA)·ε``) or steps stop
    shrinking (the rounding of the residual). ``None`` (use QR) if the factorisation fails
    or the last step is not below 1e-8 of the solution after :data:`MAX_REFINE` steps.
    """
    chol = _cholesky(gram, cols, ridge)
    if chol is None:
        return None
    factor, scale, rcond = chol

    def solve(rhs):
        return scale[:, None] * scipy.linalg.cho_solve(factor, scale[:, None] * rhs, check_finite=False)

    theta = solve(gram[:cols, cols:])
    if rcond >= RCOND_REFINE:
        return theta
    previous = np.inf
    for _ in range(MAX_REFINE):
        step = solve(residual_product(theta) - ridge * theta)
        theta += step
        change = float(np.linalg.norm(step / scale[:, None])) / max(
            float(np.linalg.norm(theta / scale[:, None])), 1e-300
        )
        if change <= 1e-8 or change > 0.5 * previous:  # left: ~change·κ(AᵀA)·ε, or the rounding floor
            break
        previous = change
    return theta if change <= 1e-8 else None


def _triangular_lstsq(r: np.ndarray, cols: int, ridge: float, rows: int) -> np.ndarray:
    """The ridge least squares from the R factor of ``[A y]`` (pivoted QR, LAPACK ``gelsy``, on ``(2c, c)``).

    ``|Aθ - y|² = |R_A θ - Qᵀy|² + const``, so this is the solution of the
    ridge-augmented system ``[A; √ridge·I] θ = [y; 0]``, rank-deficient designs included:
    directions below ``ε·max(rows, cols)`` of the largest singular value count as zero (the
    tolerance of ``numpy.linalg.lstsq``; at ``ε`` alone a duplicated input is not detected and
    the coefficients blow up), and the minimum-norm solution is returned.
    """
    r_a, qty = r[:cols, :cols], r[:cols, cols:]
    if ridge > 0:
        r_a = np.vstack((r_a, np.sqrt(ridge) * np.eye(cols)))
        qty = np.vstack((qty, np.zeros_like(qty)))
    cond = np.finfo(float).eps * max(rows, cols)
    theta, *_ = scipy.linalg.lstsq(r_a, qty, cond=cond, lapack_driver="gelsy", check_finite=False)
    return theta


def _r_factor(blocks: Iterable[np.ndarray], size: int) -> np.ndarray:
    """R factor ``(size, size)`` of the row blocks stacked, updated block by block (Householder QR)."""
    r = np.zeros((0, size))
    for block in blocks:  # each block is copied under R before the next one is produced
        r = scipy.linalg.qr(np.vstack((r, block)), mode="r", check_finite=False)[0][:size]
    return np.vstack((r, np.zeros((size - r.shape[0], size))))


def solution(residual_product: Callable, blocks: Callable, gram: np.ndarray, shape: tuple, ridge: float) -> np.ndarray:
    """Normal equations where they are accurate, else pivoted QR updated over the row blocks ``[A y]``.

    ``shape`` is that of ``A``, ``(n, c)``.
    """
    rows, cols = shape
    theta = _normal_solution(residual_product, gram, cols, ridge)
    if theta is None:
        theta = _triangular_lstsq(_r_factor(blocks(), gram.shape[0]), cols, ridge, rows)
    return theta


def solve_consequents(a: np.ndarray, y: np.ndarray, ridge: float) -> np.ndarray:
    """Least-squares consequents ``θ (cols, k)`` minimising ``|A θ - y|² + ridge |θ|²``.

    By Cholesky of the normal equations (refined with the residual when they are poorly
    conditioned); where that cannot be accurate (duplicate or constant inputs,
    ``ridge = 0`` on a rank-deficient design) by pivoted QR on the ridge-augmented system.
    The ridge is absolute: for inputs far from unit scale (1e-8 or 1e8), standardise them
    first (``make_pipeline(StandardScaler(), ANFISRegressor())``).
    """
    ay = np.concatenate((a, y), axis=1)
    return solution(lambda theta: a.T @ (y - a @ theta), lambda: iter([ay]), ay.T @ ay, a.shape, ridge)
