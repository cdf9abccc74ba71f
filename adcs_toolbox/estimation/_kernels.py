"""TRIAD, the estimators' one per-step kernel: attitude from two vector observations.

TRIAD (Black 1964; Markley & Crassidis 2014, ch. 5): from the body-frame observations
``b1, b2`` of two directions known in the inertial frame, ``r1, r2``, build one
orthonormal triad in each frame,

    t1 = v1 / |v1|,   t2 = t1 × v2 / |t1 × v2|,   t3 = t1 × t2,

and the attitude matrix is ``C = [t1 t2 t3]_B [t1 t2 t3]_Iᵀ`` (inertial to body), which
maps ``r1`` onto ``b1`` exactly (``b1`` should be the more accurate observation). The
quaternion of ``C`` is Shepperd's (``core._kernels.dcm_to_quat``).

Written as in :mod:`adcs_toolbox.core._kernels`: per-run loops, results into
caller-supplied arrays, no allocation, no ``fastmath``. The textbook form the tests hold it
to is ``tests/reference/triad.py``.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import cross, dcm_to_quat, kernel

__all__ = ["triad_frame", "triad_rows"]


@kernel
def triad_frame(a1, a2, a3, b1, b2, b3):
    """The triad ``(t1, t2, t3)`` of the pair ``(a, b)`` (3-tuples) and the sine between them.

    ``t1 = a / |a|``, ``t2 = t1 × b / |t1 × b|`` and ``t3 = t1 × t2``, expanded as
    ``((t1·b) t1 - b) / |t1 × b|`` (one cross product instead of two). A zero vector (a
    dropped or eclipsed sample reads zero) gives sine 0 and a zero triad.
    """
    na = math.sqrt(a1 * a1 + a2 * a2 + a3 * a3)
    nb = math.sqrt(b1 * b1 + b2 * b2 + b3 * b3)
    if not (na > 0.0 and nb > 0.0):
        zero = (0.0, 0.0, 0.0)
        return zero, zero, zero, 0.0
    t1 = (a1 / na, a2 / na, a3 / na)
    c1, c2, c3 = cross(t1[0], t1[1], t1[2], b1, b2, b3)
    size = math.sqrt(c1 * c1 + c2 * c2 + c3 * c3)
    sine = size / nb
    inverse = 1.0 / size if size > 0.0 else 1.0
    along = t1[0] * b1 + t1[1] * b2 + t1[2] * b3
    t2 = (c1 * inverse, c2 * inverse, c3 * inverse)
    t3 = ((along * t1[0] - b1) * inverse, (along * t1[1] - b2) * inverse, (along * t1[2] - b3) * inverse)
    return t1, t2, t3, sine


@kernel
def _entry(body, ref, i, j):
    """``C[i, j] = Σ_k t_k^B[i] t_k^I[j]`` of the frames ``body = (t1, t2, t3)_B`` and ``ref``."""
    return body[0][i] * ref[0][j] + body[1][i] * ref[1][j] + body[2][i] * ref[2][j]


@kernel
def _quaternion(body, ref):
    """Quaternion (4-tuple, ``q4 >= 0``) of ``C = [t1 t2 t3]_B [t1 t2 t3]_Iᵀ``."""
    return dcm_to_quat(
        _entry(body, ref, 0, 0),
        _entry(body, ref, 0, 1),
        _entry(body, ref, 0, 2),
        _entry(body, ref, 1, 0),
        _entry(body, ref, 1, 1),
        _entry(body, ref, 1, 2),
        _entry(body, ref, 2, 0),
        _entry(body, ref, 2, 1),
        _entry(body, ref, 2, 2),
    )


@kernel
def triad_rows(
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
    """TRIAD of every run into ``q``, holding ``held`` where the sample gives no attitude.

    Parameters
    ----------
    b1, b2 : numpy.ndarray, shape (B, 3)
        Observed directions, body axes (any length; ``b1`` is matched exactly).
    r1, r2 : numpy.ndarray, shape (B, 3)
        The same directions, inertial axes (any length).
    shared : bool
        The inertial pair is common to all runs: row 0 of ``r1, r2`` is used for every
        run (one inertial triad).
    valid1, valid2 : numpy.ndarray, shape (B, 1) or (1, 1)
        The observations' validity flags (1.0 valid).
    held : numpy.ndarray, shape (B, 4) or (1, 4)
        The estimate to hold where this sample gives none.
    min_sine : float
        Sine between a pair below which it counts as parallel (no attitude).
    q, valid : numpy.ndarray, shapes (B, 4) and (B, 1)
        Out: the quaternions (scalar last, ``q4 >= 0`` where new) and 1.0 where the
        estimate is new, 0.0 where held (a flag off, a zero or non-finite reading, or a
        parallel pair).
    """
    if q.shape[0] == 0:
        return
    frame_r = triad_frame(r1[0, 0], r1[0, 1], r1[0, 2], r2[0, 0], r2[0, 1], r2[0, 2])
    for b in range(q.shape[0]):
        if valid1[b if valid1.shape[0] > 1 else 0, 0] > 0.5 and valid2[b if valid2.shape[0] > 1 else 0, 0] > 0.5:
            frame_b = triad_frame(b1[b, 0], b1[b, 1], b1[b, 2], b2[b, 0], b2[b, 1], b2[b, 2])
            if not shared:
                frame_r = triad_frame(r1[b, 0], r1[b, 1], r1[b, 2], r2[b, 0], r2[b, 1], r2[b, 2])
            sine_b, sine_r = frame_b[3], frame_r[3]
            if sine_b > min_sine and sine_r > min_sine and math.isfinite(sine_b) and math.isfinite(sine_r):
                q[b, 0], q[b, 1], q[b, 2], q[b, 3] = _quaternion(frame_b[:3], frame_r[:3])
                valid[b, 0] = 1.0
                continue
        h = b if held.shape[0] > 1 else 0  # no attitude from this sample: hold
        q[b, 0], q[b, 1], q[b, 2], q[b, 3] = held[h, 0], held[h, 1], held[h, 2], held[h, 3]
        valid[b, 0] = 0.0
