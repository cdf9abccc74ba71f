"""Compiled finiteness check of a ``(B, n)`` signal (the engine checks every output and state)."""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["all_finite_rows"]


@kernel
def all_finite_rows(a: np.ndarray) -> bool:
    """True when every entry of the 2-D array ``a`` is finite (stops at the first that is not)."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not math.isfinite(a[i, j]):
                return False
    return True
