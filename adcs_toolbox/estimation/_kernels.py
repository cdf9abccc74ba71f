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
run's estimate (or hold); the batched :func:`triad_rows` (the block's Python path and
:func:`~adcs_toolbox.estimation.triad`) loops over it, and :func:`triad_output_step` /
:func:`triad_update_step` adapt it to the compiled engine (``sim.block.CompiledStep``). The
textbook form the tests hold it to is ``tests/reference/triad.py``.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import cross, dcm_to_quat, kernel, row_kernel

__all__ = ["triad_frame", "triad_row", "triad_rows", "triad_output_step", "triad_update_step"]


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
    """TRIAD of every run into ``q`` (:func:`triad_row`), holding ``held`` where the sample gives no attitude.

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
        if not shared:
            frame_r = triad_frame(r1[b, 0], r1[b, 1], r1[b, 2], r2[b, 0], r2[b, 1], r2[b, 2])
        valid[b, 0] = triad_row(
            b1[b],
            b2[b],
            frame_r,
            valid1[b if valid1.shape[0] > 1 else 0, 0],
            valid2[b if valid2.shape[0] > 1 else 0, 0],
            held[b if held.shape[0] > 1 else 0],
            min_sine,
            q[b],
        )


@kernel
def triad_output_step(t, x, sun_body, mag_dir, sun_eci, mag_eci, sun_valid, mag_valid, min_sine, q_est, att_valid):
    """:func:`triad_row` in the compiled engine's convention (``sim.block.CompiledStep``).

    ``x`` (4,) the held estimate; inputs ``sun_body``, ``mag_dir``, ``sun_eci``, ``mag_eci``
    (3,) and ``sun_valid``, ``mag_valid`` (1,); parameter ``min_sine``; outputs ``q_est`` (4,)
    and ``att_valid`` (1,); ``t`` (s) unused.
    """
    frame_r = triad_frame(sun_eci[0], sun_eci[1], sun_eci[2], mag_eci[0], mag_eci[1], mag_eci[2])
    att_valid[0] = triad_row(sun_body, mag_dir, frame_r, sun_valid[0], mag_valid[0], x, min_sine, q_est)


@kernel
def triad_update_step(t, x, sun_body, mag_dir, sun_eci, mag_eci, sun_valid, mag_valid, min_sine, dt, x_next):
    """The held estimate at the next sample, into ``x_next`` (4,): this sample's ``q_est``.

    The engine's ``update`` is not handed the outputs, so the estimate is computed again
    (:func:`triad_output_step`'s arithmetic on the same inputs: the same bits). Arguments as
    :func:`triad_output_step`; ``dt`` (s) unused.
    """
    frame_r = triad_frame(sun_eci[0], sun_eci[1], sun_eci[2], mag_eci[0], mag_eci[1], mag_eci[2])
    triad_row(sun_body, mag_dir, frame_r, sun_valid[0], mag_valid[0], x, min_sine, x_next)
