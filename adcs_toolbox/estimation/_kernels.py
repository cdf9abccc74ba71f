"""Compiled TRIAD estimate per run; the numpy reference is ``triad._triad`` and ``TriadEstimator``."""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._compiled_attitude import dcm_to_quat
from adcs_toolbox.core.compiled import kernel

__all__ = ["triad_estimate"]


@kernel
def _frame(v1, v2, out):
    """Columns ``[t1 t2 t3]`` of the triad of ``v1``, ``v2`` into ``out`` (3, 3); returns the sine between them.

    As ``triad._frame``: ``t2 = t1 × v2 / |t1 × v2|``, ``t3 = ((t1·v2) t1 - v2) / |t1 × v2|``.
    A zero vector (a dropped or eclipsed sample reads zero) gives sine 0 and leaves ``out`` unset.
    """
    n1 = math.sqrt(v1[0] * v1[0] + v1[1] * v1[1] + v1[2] * v1[2])
    n2 = math.sqrt(v2[0] * v2[0] + v2[1] * v2[1] + v2[2] * v2[2])
    if not (n1 > 0.0 and n2 > 0.0):
        return 0.0
    t1 = (v1[0] / n1, v1[1] / n1, v1[2] / n1)
    c = (t1[1] * v2[2] - t1[2] * v2[1], t1[2] * v2[0] - t1[0] * v2[2], t1[0] * v2[1] - t1[1] * v2[0])
    size = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
    sine = size / n2
    inverse = 1.0 / size if size > 0.0 else 1.0
    along = t1[0] * v2[0] + t1[1] * v2[1] + t1[2] * v2[2]
    for i in range(3):
        out[i, 0] = t1[i]
        out[i, 1] = c[i] * inverse
        out[i, 2] = (along * t1[i] - v2[i]) * inverse
    return sine


@kernel
def triad_estimate(
    b1: np.ndarray,
    b2: np.ndarray,
    r1: np.ndarray,
    r2: np.ndarray,
    shared: bool,
    valid1: np.ndarray,
    valid2: np.ndarray,
    held: np.ndarray,
    min_sine: float,
    q: np.ndarray,
    valid: np.ndarray,
) -> None:
    """TRIAD of every run into ``q`` (B, 4), holding ``held`` where the sample gives no attitude.

    ``b1, b2, r1, r2`` are ``(B, 3)``; with ``shared`` the inertial pair is row 0 of
    ``r1, r2`` for all runs (one inertial triad). ``valid1, valid2`` are the sensors'
    ``(B, 1)`` validity flags; ``valid`` (B, 1) receives 1.0 where the estimate is new.
    """
    mb = np.empty((3, 3))
    mr = np.empty((3, 3))
    c = np.empty(9)
    sine_r = _frame(r1[0], r2[0], mr) if shared else 0.0
    for b in range(b1.shape[0]):
        ok = valid1[b, 0] > 0.5 and valid2[b, 0] > 0.5
        if ok:
            sine_b = _frame(b1[b], b2[b], mb)
            if not shared:
                sine_r = _frame(r1[b], r2[b], mr)
            ok = sine_b > min_sine and sine_r > min_sine and math.isfinite(sine_b) and math.isfinite(sine_r)
        if not ok:
            for i in range(4):
                q[b, i] = held[b, i]
            valid[b, 0] = 0.0
            continue
        for i in range(3):  # C = M_b M_r^T, inertial -> body
            for j in range(3):
                c[3 * i + j] = mb[i, 0] * mr[j, 0] + mb[i, 1] * mr[j, 1] + mb[i, 2] * mr[j, 2]
        q[b, 0], q[b, 1], q[b, 2], q[b, 3] = dcm_to_quat(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
        valid[b, 0] = 1.0
