"""Physical dispersions of the inertia for Monte Carlo studies."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array, nonnegative_float, positive_int
from adcs_toolbox.dynamics.inertia import inertia_matrix, is_physical_inertia
from adcs_toolbox.errors import ValidationError

__all__ = ["first_physical", "sample_inertia"]


def first_physical(candidates: ArrayLike) -> tuple:
    """The first physical principal moments among each run's candidates.

    Parameters
    ----------
    candidates : array_like, shape (n, k, 3)
        ``k`` candidate draws of principal moments per run, kg·m², in drawing order.

    Returns
    -------
    tuple
        ``(moments (n, 3), redraws (n,))``: the first candidate of each run that satisfies
        ``I_i + I_j >= I_k`` with positive moments, and how many were refused before it.

    Raises
    ------
    ValidationError
        If a run has no physical candidate.
    """
    c = as_array(candidates, "candidates", tail=(3,))
    if c.ndim != 3:
        raise ValidationError(f"Expected `candidates` of shape (n, k, 3), got {c.shape}.")
    ok = is_physical_inertia(c)
    if not ok.any(axis=1).all():
        raise ValidationError(f"No physical inertia among {c.shape[1]} candidates for some run; shrink the dispersion.")
    first = np.argmax(ok, axis=1)
    return c[np.arange(c.shape[0]), first], first


def sample_inertia(
    nominal: ArrayLike, spread: float, n: int, rng: np.random.Generator, *, candidates: int = 64
) -> tuple:
    """Principal moments ``nominal ± U(-spread, spread)`` that a rigid body can have.

    Draws that break the triangle inequality ``I_i + I_j >= I_k`` (about 1 in 6 for the
    paper's ±1 kg·m² around diag(1.5, 2.6, 3.0)) or are not positive are refused and the
    next candidate is used (:func:`first_physical`).

    Parameters
    ----------
    nominal : array_like, shape (3,)
        Nominal principal moments, kg·m².
    spread : float
        Half-width of the uniform dispersion per moment, kg·m².
    n : int
        Number of draws.
    rng : numpy.random.Generator
        Seeded generator.
    candidates : int, keyword-only
        Candidates drawn per run.

    Returns
    -------
    tuple
        ``(moments (n, 3), redrawn)``: the accepted draws and how many were refused in all.
    """
    base = as_array(nominal, "nominal", tail=(3,))
    inertia_matrix(base)
    spread = nonnegative_float(spread, "spread")
    n = positive_int(n, "n")
    moments, redraws = first_physical(
        base + rng.uniform(-spread, spread, size=(n, positive_int(candidates, "candidates"), 3))
    )
    return moments, int(redraws.sum())
