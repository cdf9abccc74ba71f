"""Batched attitude kernels: quaternions, direction cosine matrices, 3-2-1 Euler angles.

Conventions (see ``docs/architecture.md``):

* a quaternion is ``[q1, q2, q3, q4]`` with the scalar **last** and unit norm, shape
  ``(..., 4)``; it is the attitude of the body frame B relative to the inertial frame I;
* it is the same quaternion as scipy's ``Rotation.from_quat(q)`` (scalar last), whose
  matrix maps body to inertial components; the attitude matrix of the paper's Eq. 5
  (corrected) maps inertial to body, ``v_B = C(q) v_I``, so ``C = R.as_matrix().T``;
* products are Hamilton products (scipy's composition ``r1 * r2``); the kinematics are
  ``dq/dt = 0.5 * q ⊗ [ω_B, 0] = 0.5 * Ω(ω) q`` (Eq. 3);
* Euler angles are the 3-2-1 sequence ``(φ, θ, ψ)`` = (roll about x, pitch about y,
  yaw about z), in radians, with ``C = R_x(φ) R_y(θ) R_z(ψ)``.

Every public function validates its arguments and broadcasts over leading axes. The
``_``-prefixed kernels do no checks; simulation blocks call them in their hot loops.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from adcs_toolbox.core import _compiled_attitude, compiled
from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = [
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "quat_error",
    "quat_to_dcm",
    "dcm_to_quat",
    "inertial_to_body",
    "euler321_to_quat",
    "quat_to_euler321",
    "omega_matrix",
    "attitude_angle",
    "quat_to_rotation",
    "quat_from_rotation",
]

_NORM_TOL = 1e-6  # a "unit" quaternion may deviate this much before it is refused
_GIMBAL_LOCK = 1e-9  # cos θ below which 3-2-1 angles are treated as gimbal-locked


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1), axis=-1)


def _multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` of scalar-last quaternions (no checks)."""
    p1, p2, p3, p4 = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    q1, q2, q3, q4 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        (
            p4 * q1 + p1 * q4 + p2 * q3 - p3 * q2,
            p4 * q2 + p2 * q4 + p3 * q1 - p1 * q3,
            p4 * q3 + p3 * q4 + p1 * q2 - p2 * q1,
            p4 * q4 - p1 * q1 - p2 * q2 - p3 * q3,
        ),
        axis=-1,
    )


def _shepperd_table() -> tuple:
    """``(L, k)`` with ``rows(C) = C.ravel() @ L + k``, the 4x4 matrix ``4 q_i q_j`` of Shepperd's method.

    Its row ``i`` is ``4 q_i q`` expressed in the entries of ``C`` (inertial to body,
    ``C = R^T``): the diagonal holds ``1 ± c00 ± c11 ± c22 = 4 q_i²``, the off-diagonal
    sums and differences of ``C`` give the products.
    """
    table, const = np.zeros((9, 16)), np.zeros(16)
    entry = {(i, j): 3 * i + j for i in range(3) for j in range(3)}

    def put(row, col, terms):
        for (i, j), sign in terms:
            table[entry[i, j], 4 * row + col] += sign

    signs = ((1, -1, -1), (-1, 1, -1), (-1, -1, 1), (1, 1, 1))
    for k, sign in enumerate(signs):  # diagonal: 1 + sign · diag(C)
        const[5 * k] = 1.0
        put(k, k, [((m, m), sg) for m, sg in enumerate(sign)])
    pairs = {
        (0, 1): [((0, 1), 1), ((1, 0), 1)],
        (0, 2): [((0, 2), 1), ((2, 0), 1)],
        (1, 2): [((1, 2), 1), ((2, 1), 1)],
        (0, 3): [((1, 2), 1), ((2, 1), -1)],
        (1, 3): [((2, 0), 1), ((0, 2), -1)],
        (2, 3): [((0, 1), 1), ((1, 0), -1)],
    }
    for (a, b), terms in pairs.items():
        put(a, b, terms)
        put(b, a, terms)
    return table, const


_SHEPPERD_TABLE, _SHEPPERD_CONST = _shepperd_table()


def _dcm_to_quat(c: np.ndarray) -> np.ndarray:
    """Quaternion of inertial-to-body matrices ``C`` (..., 3, 3), Shepperd's method (no checks).

    Uses the largest of the four ``|q_i|`` candidates for each matrix, so it is accurate
    for every rotation; the sign is chosen with ``q4 >= 0``. The four candidate rows come
    from one matmul of ``C`` with a constant table.
    """
    lead = c.shape[:-2]
    rows = (c.reshape(-1, 9) @ _SHEPPERD_TABLE + _SHEPPERD_CONST).reshape(-1, 4, 4)
    best = np.argmax(rows[:, (0, 1, 2, 3), (0, 1, 2, 3)], axis=1)
    q = rows[np.arange(rows.shape[0]), best]
    q /= np.sqrt(np.einsum("bi,bi->b", q, q))[:, None]
    q *= np.where(q[:, 3:] < 0, -1.0, 1.0)
    return q.reshape(*lead, 4)


def _error(q: np.ndarray, q_cmd: np.ndarray) -> np.ndarray:
    """Error quaternion ``q_cmd* ⊗ q`` with the shorter rotation (no checks)."""
    conj = q_cmd * np.array([-1.0, -1.0, -1.0, 1.0])
    err = _multiply(conj, q)
    return np.where(err[..., 3:4] < 0.0, -err, err)


def _error_matrix(q_cmd: np.ndarray) -> np.ndarray:
    """The 4x4 matrix of Eq. 10, ``q_e = E(q_cmd) q`` (no checks), shape ``(..., 4, 4)``."""
    q1, q2, q3, q4 = q_cmd[..., 0], q_cmd[..., 1], q_cmd[..., 2], q_cmd[..., 3]
    rows = ((q4, q3, -q2, -q1), (-q3, q4, q1, -q2), (q2, -q1, q4, -q3), (q1, q2, q3, q4))
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _dcm(q: np.ndarray) -> np.ndarray:
    """Inertial-to-body attitude matrix ``C(q)`` of shape ``(..., 3, 3)`` (no checks)."""
    q1, q2, q3, q4 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = (
        (1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)),
        (2 * (q1 * q2 - q3 * q4), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 + q1 * q4)),
        (2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), 1 - 2 * (q1 * q1 + q2 * q2)),
    )
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


_PAIR_A, _PAIR_B = np.triu_indices(4)  # the 10 distinct products q_a q_b, a <= b


def _dcm_table() -> np.ndarray:
    """``T`` (10, 9) with ``C(q).ravel() = (q_a q_b for a <= b) @ T``: Eq. 5 is quadratic in q."""
    basis = np.eye(4)
    rows = []
    for a, b in zip(_PAIR_A, _PAIR_B):
        # C(q) = sum_{a<=b} q_a q_b T_ab; polarisation recovers the cross terms
        both = _dcm_poly(basis[a] + basis[b]) - _dcm_poly(basis[a]) - _dcm_poly(basis[b])
        rows.append((both if a != b else _dcm_poly(basis[a])).ravel())
    return np.array(rows)


def _dcm_poly(q: np.ndarray) -> np.ndarray:
    """Eq. 5 as a homogeneous quadratic form (no unit-norm identity used)."""
    q1, q2, q3, q4 = q
    return np.array(
        [
            [q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)],
            [2 * (q1 * q2 - q3 * q4), -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4, 2 * (q2 * q3 + q1 * q4)],
            [2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4],
        ]
    )


_DCM_TABLE = _dcm_table()
_DCM_TABLE_3X3 = _DCM_TABLE.reshape(10, 3, 3)


def _pair_products(q: np.ndarray) -> np.ndarray:
    """The 10 products ``q_a q_b`` (a <= b) of ``(N, 4)`` quaternions, ``(N, 10)``."""
    return q[:, _PAIR_A] * q[:, _PAIR_B]


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``C(q) v``: inertial components to body components (no checks).

    ``C`` comes from one matmul of the 10 distinct products ``q_a q_b`` with a constant
    table, then one einsum; measured faster than cross products at B = 1 and B = 200. A
    vector common to all runs (a broadcast ``(B, 3)`` view, zero stride along the batch,
    as the environment's outputs are) folds into the table first: one ``(B, 10) @ (10, 3)``.
    With compiled kernels on, the engine's ``(B, 4)``, ``(B, 3)`` case is one per-run loop.
    """
    if q.ndim == 2 and v.ndim == 2 and q.shape[0] == v.shape[0]:  # the engine's (B, 4), (B, 3)
        if compiled.enabled():
            out = np.empty(v.shape)
            _compiled_attitude.rotate_rows(q, v, out)
            return out
        if v.strides[0] == 0:
            return _pair_products(q) @ (_DCM_TABLE_3X3 @ v[0])
        c = (_pair_products(q) @ _DCM_TABLE).reshape(-1, 3, 3)
        return np.einsum("bij,bj->bi", c, v)
    lead = np.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    q = np.broadcast_to(q, (*lead, 4)).reshape(-1, 4)
    c = (_pair_products(q) @ _DCM_TABLE).reshape(-1, 3, 3)
    return np.einsum("bij,bj->bi", c, np.broadcast_to(v, (*lead, 3)).reshape(-1, 3)).reshape(*lead, 3)


def _euler321(q: np.ndarray) -> np.ndarray:
    q1, q2, q3, q4 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r21 = 2 * (q2 * q3 + q1 * q4)
    r22 = 1 - 2 * (q1 * q1 + q2 * q2)
    r20 = 2 * (q1 * q3 - q2 * q4)
    r10 = 2 * (q1 * q2 + q3 * q4)
    r00 = 1 - 2 * (q2 * q2 + q3 * q3)
    cos_theta = np.hypot(r21, r22)
    theta = np.arctan2(-r20, cos_theta)
    locked = cos_theta < _GIMBAL_LOCK
    if np.any(locked):
        # at θ = ±π/2 only ψ ∓ φ is defined: report φ = 0 and the whole rotation in ψ
        r01 = 2 * (q1 * q2 - q3 * q4)
        r11 = 1 - 2 * (q1 * q1 + q3 * q3)
        phi = np.where(locked, 0.0, np.arctan2(r21, r22))
        psi = np.where(locked, np.arctan2(-r01, r11), np.arctan2(r10, r00))
    else:
        phi = np.arctan2(r21, r22)
        psi = np.arctan2(r10, r00)
    return np.stack((phi, theta, psi), axis=-1)


def _unit_quat(q, name: str) -> np.ndarray:
    arr = as_array(q, name, tail=(4,))
    norm = np.linalg.norm(arr, axis=-1)
    if np.any(np.abs(norm - 1.0) > _NORM_TOL):
        worst = norm.flat[int(np.argmax(np.abs(norm - 1.0)))]
        raise ValidationError(
            f"Expected `{name}` to be unit quaternion(s) [q1, q2, q3, q4] (scalar last), "
            f"got norm {worst:.6g}; call quat_normalize first."
        )
    return arr


def quat_normalize(q) -> np.ndarray:
    """Scale quaternions to unit norm.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``[q1, q2, q3, q4]``, scalar last, any non-zero norm.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions.

    Raises
    ------
    ValidationError
        If a quaternion has zero norm or holds NaN/infinity.
    """
    arr = as_array(q, "q", tail=(4,))
    scale = np.max(np.abs(arr), axis=-1, keepdims=True)  # pre-scale: no underflow for tiny norms
    if np.any(scale == 0.0):
        raise ValidationError("Expected `q` to have non-zero norm, got a zero quaternion.")
    arr = arr / scale
    return arr / np.linalg.norm(arr, axis=-1, keepdims=True)


def quat_conjugate(q) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion): ``[-q1, -q2, -q3, q4]``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions, scalar last.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    return as_array(q, "q", tail=(4,)) * np.array([-1.0, -1.0, -1.0, 1.0])


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` of scalar-last quaternions.

    Same composition as scipy: ``quat_multiply(p, q)`` is
    ``(Rotation.from_quat(p) * Rotation.from_quat(q)).as_quat()`` up to sign, and
    ``quat_to_dcm(quat_multiply(p, q)) == quat_to_dcm(q) @ quat_to_dcm(p)``.

    Parameters
    ----------
    p, q : array_like, shape (..., 4)
        Quaternions, scalar last; broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    return _multiply(as_array(p, "p", tail=(4,)), as_array(q, "q", tail=(4,)))


def quat_error(q, q_cmd, *, shortest: bool = True) -> np.ndarray:
    """Attitude error quaternion of the paper's Eq. 10, ``q_e = q_cmd* ⊗ q``.

    ``q_e`` is the attitude of the body frame relative to the commanded frame; its
    vector part ``q_e[..., :3]`` is the error the PID feeds back.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Current attitude (unit quaternion, scalar last).
    q_cmd : array_like, shape (..., 4)
        Commanded attitude (unit quaternion, scalar last).
    shortest : bool, keyword-only
        If true (default), flip the sign where ``q_e4 < 0`` so that the error
        describes the shorter of the two rotations (``q_e4 >= 0``).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    q = _unit_quat(q, "q")
    q_cmd = _unit_quat(q_cmd, "q_cmd")
    if shortest:
        return _error(q, q_cmd)
    return _multiply(q_cmd * np.array([-1.0, -1.0, -1.0, 1.0]), q)


def dcm_to_quat(dcm) -> np.ndarray:
    """Quaternion of attitude matrices (inverse of :func:`quat_to_dcm`).

    Parameters
    ----------
    dcm : array_like, shape (..., 3, 3)
        Inertial-to-body rotation matrices ``C`` (orthonormal, det +1).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar last, ``q4 >= 0`` (Shepperd's method).
    """
    c = as_array(dcm, "dcm", tail=(3, 3))
    ortho = np.abs(np.swapaxes(c, -1, -2) @ c - np.eye(3)).max() if c.size else 0.0
    if ortho > 1e-6 or np.any(np.linalg.det(c) < 0):
        raise ValidationError("Expected `dcm` to be rotation matrices (orthonormal, determinant +1).")
    return _dcm_to_quat(c)


def quat_to_dcm(q) -> np.ndarray:
    """Attitude matrix ``C`` of the (corrected) Eq. 5: ``v_B = C v_I``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions, scalar last.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Inertial-to-body matrices; ``C == Rotation.from_quat(q).as_matrix().T``.
    """
    return _dcm(_unit_quat(q, "q"))


def inertial_to_body(q, v_inertial) -> np.ndarray:
    """Express inertial vectors in the body frame, ``v_B = C(q) v_I``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions, scalar last.
    v_inertial : array_like, shape (..., 3)
        Vectors in inertial components (any unit); broadcast against ``q``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The same vectors in body components (same unit).
    """
    return _rotate(_unit_quat(q, "q"), as_array(v_inertial, "v_inertial", tail=(3,)))


def euler321_to_quat(angles) -> np.ndarray:
    """Quaternion of 3-2-1 Euler angles.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        ``(φ, θ, ψ)``: roll about x, pitch about y, yaw about z, in rad; the body
        frame is reached from the inertial one by yaw, then pitch, then roll.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions with ``q4 >= 0`` for angles in the principal ranges.
    """
    ang = as_array(angles, "angles", tail=(3,))
    c = np.cos(0.5 * ang)
    s = np.sin(0.5 * ang)
    cf, ct, cp = c[..., 0], c[..., 1], c[..., 2]
    sf, st, sp = s[..., 0], s[..., 1], s[..., 2]
    return np.stack(
        (
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
            cf * ct * cp + sf * st * sp,
        ),
        axis=-1,
    )


def quat_to_euler321(q) -> np.ndarray:
    """3-2-1 Euler angles of quaternions.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions, scalar last.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``(φ, θ, ψ)`` in rad, with φ, ψ in (-π, π] and θ in [-π/2, π/2]. At θ = ±π/2
        (gimbal lock, cos θ < 1e-9) only ψ ∓ φ is defined; φ = 0 is returned and the
        angles still reproduce ``q``.
    """
    return _euler321(_unit_quat(q, "q"))


def omega_matrix(omega) -> np.ndarray:
    """The 4x4 matrix Ω(ω) of the kinematics Eq. 3, ``dq/dt = 0.5 Ω(ω) q``.

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Body angular rate ω_B relative to the inertial frame, rad/s.

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
        Ω(ω) (not halved).
    """
    w = as_array(omega, "omega", tail=(3,))
    w1, w2, w3 = w[..., 0], w[..., 1], w[..., 2]
    z = np.zeros_like(w1)
    rows = (
        (z, w3, -w2, w1),
        (-w3, z, w1, w2),
        (w2, -w1, z, w3),
        (-w1, -w2, -w3, z),
    )
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def attitude_angle(q_a, q_b) -> np.ndarray:
    """Angle of the rotation between two attitudes.

    Parameters
    ----------
    q_a, q_b : array_like, shape (..., 4)
        Unit quaternions, scalar last; broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (...)
        Principal rotation angle of ``q_a* ⊗ q_b``, in rad, in [0, π].
    """
    err = _multiply(_unit_quat(q_a, "q_a") * np.array([-1.0, -1.0, -1.0, 1.0]), _unit_quat(q_b, "q_b"))
    return 2.0 * np.arctan2(np.linalg.norm(err[..., :3], axis=-1), np.abs(err[..., 3]))


def quat_to_rotation(q) -> Rotation:
    """Wrap quaternions in a :class:`scipy.spatial.transform.Rotation`.

    Parameters
    ----------
    q : array_like, shape (4,) or (N, 4)
        Unit quaternions, scalar last.

    Returns
    -------
    scipy.spatial.transform.Rotation
        The rotation from body to inertial components (``as_matrix() == C.T``).
    """
    return Rotation.from_quat(_unit_quat(q, "q"))


def quat_from_rotation(rotation: Rotation) -> np.ndarray:
    """Quaternions of a :class:`scipy.spatial.transform.Rotation`.

    Parameters
    ----------
    rotation : scipy.spatial.transform.Rotation
        Rotation from body to inertial components.

    Returns
    -------
    numpy.ndarray, shape (4,) or (N, 4)
        Unit quaternions, scalar last (scipy's sign choice).
    """
    if not isinstance(rotation, Rotation):
        raise InputTypeError(f"Expected `rotation` to be a scipy Rotation, got {type(rotation).__name__}.")
    return rotation.as_quat()
