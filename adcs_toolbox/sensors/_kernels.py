"""Compiled per-run sensor kernels; the numpy references are in :mod:`adcs_toolbox.sensors._common`."""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["perturb_rows", "unit_rows_into"]


@kernel
def perturb_rows(s: np.ndarray, noise: np.ndarray, out: np.ndarray) -> None:
    """``perturb_direction``: ``s`` (B, 3) tilted by the part of ``noise`` normal to it, renormalised, into ``out``."""
    for b in range(s.shape[0]):
        along = noise[b, 0] * s[b, 0] + noise[b, 1] * s[b, 1] + noise[b, 2] * s[b, 2]
        t0 = s[b, 0] + (noise[b, 0] - along * s[b, 0])
        t1 = s[b, 1] + (noise[b, 1] - along * s[b, 1])
        t2 = s[b, 2] + (noise[b, 2] - along * s[b, 2])
        norm = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        out[b, 0] = t0 / norm
        out[b, 1] = t1 / norm
        out[b, 2] = t2 / norm


@kernel
def unit_rows_into(v: np.ndarray, out: np.ndarray) -> None:
    """``unit_rows``: ``out[b] = v[b] / |v[b]|``; zero rows stay zero."""
    for b in range(v.shape[0]):
        norm = math.sqrt(v[b, 0] * v[b, 0] + v[b, 1] * v[b, 1] + v[b, 2] * v[b, 2])
        if not norm > 0.0:
            norm = 1.0
        for i in range(3):
            out[b, i] = v[b, i] / norm
