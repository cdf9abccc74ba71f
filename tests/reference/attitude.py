"""Textbook attitude formulas, one quaternion at a time (the reference of ``core._kernels``).

Conventions as in the package: ``q = [q1, q2, q3, q4]``, scalar last, the attitude of the
body frame relative to the inertial frame, ``v_B = C(q) v_I``; Hamilton products.
"""

from __future__ import annotations

import math

import numpy as np


def skew(v) -> np.ndarray:
    """The cross-product matrix ``[v×]`` with ``[v×] w = v × w`` (Markley & Crassidis, ch. 2)."""
    v1, v2, v3 = v
    return np.array(
        [
            [0.0, -v3, v2],
            [v3, 0.0, -v1],
            [-v2, v1, 0.0],
        ]
    )


def cross(a, b) -> np.ndarray:
    """``a × b = [a×] b``."""
    return skew(a) @ np.asarray(b, float)


def unit(v) -> np.ndarray:
    """``v / |v|``, and the zero vector for ``v = 0``."""
    v = np.asarray(v, float)
    norm = math.sqrt(v @ v)
    return v / norm if norm > 0 else np.zeros(3)


def conjugate(q) -> np.ndarray:
    """``q* = [-q_v, q4]`` (Markley & Crassidis, ch. 2)."""
    q1, q2, q3, q4 = q
    return np.array([-q1, -q2, -q3, q4])


def left_matrix(p) -> np.ndarray:
    """The 4x4 matrix ``[p⊗]`` with ``p ⊗ q = [p⊗] q`` (Markley & Crassidis, ch. 2, scalar last)::

    [p⊗] = [[ p4 I3 + [p_v×],  p_v ],
            [ -p_v^T,          p4  ]]
    """
    p = np.asarray(p, float)
    pv, p4 = p[:3], p[3]
    m = np.zeros((4, 4))
    m[:3, :3] = p4 * np.eye(3) + skew(pv)
    m[:3, 3] = pv
    m[3, :3] = -pv
    m[3, 3] = p4
    return m


def multiply(p, q) -> np.ndarray:
    """Hamilton product ``p ⊗ q = [p⊗] q``."""
    return left_matrix(p) @ np.asarray(q, float)


def dcm(q) -> np.ndarray:
    """Attitude matrix ``C(q)``, inertial to body: the paper's Eq. 5 with its signs corrected.

    Markley & Crassidis, ch. 2; Wie, ch. 5 (see ``seed/NOTES.md``).
    """
    q1, q2, q3, q4 = q
    return np.array(
        [
            [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)],
            [2 * (q1 * q2 - q3 * q4), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 + q1 * q4)],
            [2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), 1 - 2 * (q1**2 + q2**2)],
        ]
    )


def dcm_vector_form(q) -> np.ndarray:
    """``C(q) = (q4² - |q_v|²) I3 + 2 q_v q_v^T - 2 q4 [q_v×]`` (Markley & Crassidis, ch. 2)."""
    q = np.asarray(q, float)
    qv, q4 = q[:3], q[3]
    return (q4**2 - qv @ qv) * np.eye(3) + 2 * np.outer(qv, qv) - 2 * q4 * skew(qv)


def rotate(q, v) -> np.ndarray:
    """``v_B = C(q) v_I``."""
    return dcm(q) @ np.asarray(v, float)


def rot_x(a: float) -> np.ndarray:
    """Elementary frame rotation about x by ``a`` rad (Wie, ch. 5)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def rot_y(a: float) -> np.ndarray:
    """Elementary frame rotation about y by ``a`` rad (Wie, ch. 5)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    """Elementary frame rotation about z by ``a`` rad (Wie, ch. 5)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def euler321_dcm(phi: float, theta: float, psi: float) -> np.ndarray:
    """``C = R_x(φ) R_y(θ) R_z(ψ)``: yaw ψ, then pitch θ, then roll φ (Wie, ch. 5, the 3-2-1 sequence)."""
    return rot_x(phi) @ rot_y(theta) @ rot_z(psi)


def euler321_from_dcm(c) -> np.ndarray:
    """``(φ, θ, ψ)`` read off ``C = R_x(φ) R_y(θ) R_z(ψ)``::

        C[0, 2] = -sin θ,   C[1, 2] / C[2, 2] = tan φ,   C[0, 1] / C[0, 0] = tan ψ

    At gimbal lock (cos θ = 0) φ = 0 and ψ comes from ``C[1, 0] = -sin ψ``, ``C[1, 1] = cos ψ``.
    """
    theta = math.asin(max(-1.0, min(1.0, -c[0, 2])))
    if math.hypot(c[1, 2], c[2, 2]) < 1e-9:
        return np.array([0.0, theta, math.atan2(-c[1, 0], c[1, 1])])
    return np.array([math.atan2(c[1, 2], c[2, 2]), theta, math.atan2(c[0, 1], c[0, 0])])


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    """``q = [e sin(θ/2), cos(θ/2)]`` for a rotation by ``θ`` about the unit axis ``e`` (Markley & Crassidis, ch. 2)."""
    e = np.asarray(axis, float)
    return np.concatenate((e * math.sin(angle / 2), [math.cos(angle / 2)]))


def euler321_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """``q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)``, so that ``C(q) = C(q_x) C(q_y) C(q_z) = R_x R_y R_z``.

    Uses ``C(p ⊗ q) = C(q) C(p)`` (Markley & Crassidis, ch. 2).
    """
    qx = axis_angle_quat([1, 0, 0], phi)
    qy = axis_angle_quat([0, 1, 0], theta)
    qz = axis_angle_quat([0, 0, 1], psi)
    return multiply(multiply(qz, qy), qx)


def shepperd(c) -> np.ndarray:
    """Quaternion of an inertial-to-body matrix, Shepperd's method, ``q4 >= 0``.

    Shepperd (1978); Markley & Crassidis, Eqs. 2.134-2.135 (their ``A`` is our ``C``).
    Of the four vectors ``4 q_i q``, the one with the largest ``4 q_i²`` is normalised.
    """
    tr = np.trace(c)
    candidates = [
        [1 + 2 * c[0, 0] - tr, c[0, 1] + c[1, 0], c[0, 2] + c[2, 0], c[1, 2] - c[2, 1]],
        [c[1, 0] + c[0, 1], 1 + 2 * c[1, 1] - tr, c[1, 2] + c[2, 1], c[2, 0] - c[0, 2]],
        [c[2, 0] + c[0, 2], c[2, 1] + c[1, 2], 1 + 2 * c[2, 2] - tr, c[0, 1] - c[1, 0]],
        [c[1, 2] - c[2, 1], c[2, 0] - c[0, 2], c[0, 1] - c[1, 0], 1 + tr],
    ]
    best = max(range(4), key=lambda i: candidates[i][i])
    q = np.array(candidates[best])
    q = q / np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def error_matrix(q_cmd) -> np.ndarray:
    """The matrix of the paper's Eq. 10, ``q_e = E(q_c) q``, as printed::

    E(q_c) = [[ q4c,  q3c, -q2c, -q1c],
              [-q3c,  q4c,  q1c, -q2c],
              [ q2c, -q1c,  q4c, -q3c],
              [ q1c,  q2c,  q3c,  q4c]]
    """
    q1c, q2c, q3c, q4c = q_cmd
    return np.array(
        [
            [q4c, q3c, -q2c, -q1c],
            [-q3c, q4c, q1c, -q2c],
            [q2c, -q1c, q4c, -q3c],
            [q1c, q2c, q3c, q4c],
        ]
    )


def error(q, q_cmd) -> np.ndarray:
    """Error quaternion of Eq. 10, ``q_e = E(q_c) q``, with the shorter rotation (``q_e4 >= 0``).

    The sign flip is the erratum to Eq. 9 in ``seed/NOTES.md`` (Wie, ch. 7, quaternion feedback).
    """
    qe = error_matrix(q_cmd) @ np.asarray(q, float)
    return qe if qe[3] >= 0 else -qe


def omega_matrix(w) -> np.ndarray:
    """``Ω(ω)`` of the kinematics ``dq/dt = ½ Ω(ω) q`` (paper Eq. 3; Wie, ch. 5)::

    Ω(ω) = [[ -[ω×], ω ],
            [ -ω^T,  0 ]]
    """
    w = np.asarray(w, float)
    m = np.zeros((4, 4))
    m[:3, :3] = -skew(w)
    m[:3, 3] = w
    m[3, :3] = -w
    return m


def quat_exp(w, dt: float) -> np.ndarray:
    """Rotation by ``ω dt`` about body axes: ``[sin(|ω|dt/2) ω/|ω|, cos(|ω|dt/2)]``.

    Markley & Crassidis, ch. 3 and 6 (propagation over a step at constant rate).
    """
    w = np.asarray(w, float)
    rate = math.sqrt(w @ w)
    if rate == 0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return axis_angle_quat(w / rate, rate * dt)


def angle(q_a, q_b) -> float:
    """Principal angle between two attitudes, ``2 acos(|q_e4|)`` for ``q_e = q_a* ⊗ q_b``.

    Markley & Crassidis, ch. 2.
    """
    qe = multiply(conjugate(q_a), q_b)
    return 2 * math.acos(min(1.0, abs(qe[3])))
