"""TRIAD, the estimators' one per-step kernel: attitude from two vector observations.

TRIAD (Black 1964; Markley & Crassidis 2014, ch. 5): from the body-frame observations
``b1, b2`` of two directions known in the inertial frame, ``r1, r2``, build one
orthonormal triad in each frame,

    t1 = v1 / |v1|,   t2 = t1 × v2 / |t1 × v2|,   t3 = t1 × t2,

and the attitude matrix is ``C = [t1 t2 t3]_B [t1 t2 t3]_Iᵀ`` (inertial to body), which
maps ``r1`` onto ``b1`` exactly (``b1`` should be the more accurate observation). The
quaternion of ``C`` is Shepperd's (``core._kernels.dcm_to_quat``).

Written as in :mod:`adcs_toolbox.core._kernels`: per-run loops, results into
caller-supplied arrays, no allocation, no ``fastmath``. One source: :func:`triad_row` is one
run's estimate (or hold); :func:`triad_output_row` and :func:`triad_hold_row` are the block's
per-run kernels (its declaration; both engines' loops are derived from it) and
:func:`triad_rows` loops over the first for :func:`~adcs_toolbox.estimation.triad`. The
textbook form the tests hold it to is ``tests/reference/triad.py``.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import cross, dcm_to_quat, kernel, row_kernel

__all__ = ["triad_frame", "triad_row", "triad_output_row", "triad_hold_row", "triad_rows"]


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


@row_kernel
def _entry(body, ref, i, j):
    """``C[i, j] = Σ_k t_k^B[i] t_k^I[j]`` of the frames ``body = (t1, t2, t3)_B`` and ``ref``.

    Inlined: called with literal indices, a compiled function would be compiled once per index pair."""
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


@row_kernel
def triad_row(b1, b2, frame_r, valid1, valid2, held, min_sine, q) -> float:
    """TRIAD of one run into ``q`` (4,), or ``held`` (4,) copied there; returns 1.0 if new, else 0.0.

    ``b1, b2`` (3,) are the run's body-frame observations, ``frame_r`` the
    :func:`triad_frame` of its inertial pair, ``valid1, valid2`` the observations' validity
    flags (floats, 1.0 valid) and ``min_sine`` the sine below which a pair counts as parallel.
    The sample gives no attitude (the estimate is held) when a flag is off, a reading is zero
    or non-finite, or a pair is parallel.
    """
    if valid1 > 0.5 and valid2 > 0.5:
        frame_b = triad_frame(b1[0], b1[1], b1[2], b2[0], b2[1], b2[2])
        sine_b, sine_r = frame_b[3], frame_r[3]
        if sine_b > min_sine and sine_r > min_sine and math.isfinite(sine_b) and math.isfinite(sine_r):
            q[0], q[1], q[2], q[3] = _quaternion(frame_b[:3], frame_r[:3])
            return 1.0
    q[0], q[1], q[2], q[3] = held[0], held[1], held[2], held[3]  # no attitude from this sample: hold
    return 0.0


@row_kernel
def triad_output_row(
    sun_body, mag_dir, sun_eci, mag_eci, sun_valid, mag_valid, q_held, min_sine, q_est, att_valid
) -> None:
    """:class:`~adcs_toolbox.estimation.TriadEstimator`'s output of one run: TRIAD (:func:`triad_row`), or the hold.

    Parameters
    ----------
    sun_body, mag_dir : numpy.ndarray, shape (3,)
        Observed directions, body axes (any length; ``sun_body`` is matched exactly).
    sun_eci, mag_eci : numpy.ndarray, shape (3,)
        The same directions, inertial axes (any length; the field in nT).
    sun_valid, mag_valid : numpy.ndarray, shape (1,)
        The observations' validity flags (1.0 valid).
    q_held : numpy.ndarray, shape (4,)
        The estimate to hold where this sample gives none.
    min_sine : float
        Sine between a pair below which it counts as parallel (no attitude).
    q_est : numpy.ndarray, shape (4,)
        Out: the quaternion (scalar last, ``q4 >= 0`` where new).
    att_valid : numpy.ndarray, shape (1,)
        Out: 1.0 where the estimate is new, 0.0 where held (a flag off, a zero or non-finite
        reading, or a parallel pair).
    """
    frame_r = triad_frame(sun_eci[0], sun_eci[1], sun_eci[2], mag_eci[0], mag_eci[1], mag_eci[2])
    att_valid[0] = triad_row(sun_body, mag_dir, frame_r, sun_valid[0], mag_valid[0], q_held, min_sine, q_est)


@row_kernel
def triad_hold_row(q_est, q_held_next) -> None:
    """The held estimate of one run at the next sample: this sample's ``q_est`` (4,), into ``q_held_next`` (4,)."""
    for i in range(4):
        q_held_next[i] = q_est[i]


@kernel
def triad_rows(b1, b2, r1, r2, min_sine, q, valid) -> None:
    """:func:`triad_output_row` of every row, nothing to hold (:func:`~adcs_toolbox.estimation.triad`).

    ``b1, b2, r1, r2`` (N, 3) the pairs; ``min_sine`` the parallel threshold; out ``q`` (N, 4)
    and ``valid`` (N, 1), 0.0 where a pair gives no attitude (``q`` then the identity).
    """
    flag, identity = np.ones(1), np.array([0.0, 0.0, 0.0, 1.0])
    for b in range(q.shape[0]):
        triad_output_row(b1[b], b2[b], r1[b], r2[b], flag, flag, identity, min_sine, q[b], valid[b])
