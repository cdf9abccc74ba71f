"""Compiled per-run attitude kernels; the numpy reference is :mod:`adcs_toolbox.core.attitude`.

Scalar helpers (``rotate``, ``dcm_to_quat``) are inlined into the kernels that call them;
``rotate_rows`` is the batched ``C(q) v`` used by the sensors.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["rotate", "rotate_rows", "dcm_to_quat", "normalize_quaternions"]


@kernel
def rotate(q1, q2, q3, q4, v1, v2, v3):
    """``C(q) v`` (inertial to body, Eq. 5 corrected) for one quaternion and vector."""
    c00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    c01 = 2.0 * (q1 * q2 + q3 * q4)
    c02 = 2.0 * (q1 * q3 - q2 * q4)
    c10 = 2.0 * (q1 * q2 - q3 * q4)
    c11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    c12 = 2.0 * (q2 * q3 + q1 * q4)
    c20 = 2.0 * (q1 * q3 + q2 * q4)
    c21 = 2.0 * (q2 * q3 - q1 * q4)
    c22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    return (c00 * v1 + c01 * v2 + c02 * v3, c10 * v1 + c11 * v2 + c12 * v3, c20 * v1 + c21 * v2 + c22 * v3)


@kernel
def rotate_rows(q: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """``out[b] = C(q[b]) v[b]`` for ``(B, 4)`` quaternions and ``(B, 3)`` vectors (any strides)."""
    for b in range(q.shape[0]):
        x, y, z = rotate(q[b, 0], q[b, 1], q[b, 2], q[b, 3], v[b, 0], v[b, 1], v[b, 2])
        out[b, 0] = x
        out[b, 1] = y
        out[b, 2] = z


@kernel
def dcm_to_quat(c00, c01, c02, c10, c11, c12, c20, c21, c22):
    """Shepperd's method for one inertial-to-body matrix, ``q4 >= 0`` (as ``attitude._dcm_to_quat``).

    The candidate row with the largest ``4 q_i²`` is used; ties go to the lowest index.
    """
    d0 = 1.0 + c00 - c11 - c22
    d1 = 1.0 - c00 + c11 - c22
    d2 = 1.0 - c00 - c11 + c22
    d3 = 1.0 + c00 + c11 + c22
    best, largest = 0, d0
    if d1 > largest:
        best, largest = 1, d1
    if d2 > largest:
        best, largest = 2, d2
    if d3 > largest:
        best = 3
    if best == 0:
        x0, x1, x2, x3 = d0, c01 + c10, c02 + c20, c12 - c21
    elif best == 1:
        x0, x1, x2, x3 = c01 + c10, d1, c12 + c21, c20 - c02
    elif best == 2:
        x0, x1, x2, x3 = c02 + c20, c12 + c21, d2, c01 - c10
    else:
        x0, x1, x2, x3 = c12 - c21, c20 - c02, c01 - c10, d3
    norm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3)
    if x3 < 0.0:
        norm = -norm
    return x0 / norm, x1 / norm, x2 / norm, x3 / norm


@kernel
def normalize_quaternions(x: np.ndarray) -> None:
    """Scale ``x[b, :4]`` to unit norm in place; a zero quaternion (a failed run) stays zero."""
    for b in range(x.shape[0]):
        norm = math.sqrt(x[b, 0] * x[b, 0] + x[b, 1] * x[b, 1] + x[b, 2] * x[b, 2] + x[b, 3] * x[b, 3])
        if norm > 0.0:
            for i in range(4):
                x[b, i] /= norm
