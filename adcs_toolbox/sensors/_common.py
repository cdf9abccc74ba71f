"""Helpers shared by the sensor models."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from adcs_toolbox.core import compiled
from adcs_toolbox.core.validation import as_array, nonnegative_float
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sensors._compiled import perturb_rows, unit_rows_into


def vector3(value, name: str) -> np.ndarray:
    """A fixed 3-vector parameter (read-only copy)."""
    arr = np.array(as_array(value, name, tail=(3,)), dtype=float)
    if arr.shape != (3,):
        raise ValidationError(f"Expected `{name}` to have shape (3,), got {arr.shape}.")
    arr.setflags(write=False)
    return arr


def probability(value, name: str) -> float:
    """A probability in [0, 1)."""
    p = nonnegative_float(value, name)
    if p >= 1.0:
        raise ValidationError(f"Expected `{name}` in [0, 1), got {value!r}.")
    return p


def unit_rows(v: np.ndarray, may_be_zero: bool = True) -> np.ndarray:
    """Rows scaled to unit norm; zero rows stay zero (checked only if ``may_be_zero``)."""
    if compiled.enabled() and v.ndim == 2:
        out = np.empty(v.shape)
        unit_rows_into(v, out)
        return out
    norm = np.sqrt(np.einsum("bi,bi->b", v, v))[:, None]
    return v / (np.where(norm > 0.0, norm, 1.0) if may_be_zero else norm)


@lru_cache(maxsize=64)
def constant_column(value: float, batch: int) -> np.ndarray:
    """A read-only ``(batch, 1)`` column of ``value`` (validity flags of a sample taken by every run)."""
    return np.broadcast_to(float(value), (batch, 1))


def perturb_direction(s: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """Tilt unit vectors ``s`` (B, 3) by a random small angle.

    ``s' = (s + n⊥) / |s + n⊥|`` with ``n⊥`` the part of ``noise`` (B, 3), normal with
    standard deviation σ per axis, perpendicular to ``s`` (an isotropic 2-D normal in the
    plane normal to ``s``). The tangent of the angular error is therefore Rayleigh(σ)
    distributed: ``tan²(error) / σ²`` is chi-square with 2 degrees of freedom (for
    σ = 0.1°, tan and angle differ by 1e-6 relative).
    """
    if compiled.enabled():
        out = np.empty(s.shape)
        perturb_rows(s, noise, out)
        return out
    tilted = s + (noise - np.einsum("bi,bi->b", noise, s)[:, None] * s)
    return tilted / np.sqrt(np.einsum("bi,bi->b", tilted, tilted))[:, None]


FAULTS = (None, "dropout", "stuck")


def check_fault(fault, start_s) -> tuple:
    """Validate a sensor fault: ``None``, ``"dropout"`` (no samples) or ``"stuck"`` (frozen value) from ``start_s``."""
    if fault not in FAULTS:
        raise ValidationError(f"Expected `fault` in {FAULTS}, got {fault!r}.")
    return fault, (None if fault is None else nonnegative_float(start_s, "fault_start_s"))
