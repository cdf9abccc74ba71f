"""The attitude API: quaternions, direction cosine matrices, 3-2-1 Euler angles.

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

Every public function validates its arguments, broadcasts over leading axes, flattens
them to rows and makes one call to a kernel of :mod:`adcs_toolbox.core._kernels`, where
each equation is written once. An operand whose leading axes are all of size one is
passed as a single shared row, not copied.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core import _kernels
from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import InputTypeError, ValidationError

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = [
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "quat_error",
    "quat_error_matrix",
    "quat_exp",
    "quat_to_dcm",
    "dcm_to_quat",
    "inertial_to_body",
    "euler321_to_quat",
    "quat_to_euler321",
    "omega_matrix",
    "attitude_angle",
    "as_unit_quat",
    "unit_vectors",
    "cross_product",
    "quat_to_rotation",
    "quat_from_rotation",
]

_NORM_TOL = 1e-6  # a "unit" quaternion may deviate this much before it is refused


def _rows(
    kernel: Callable[..., Any], operands: tuple[tuple[np.ndarray, int], ...], out_tail: tuple[int, ...], *args: Any
) -> np.ndarray:
    """Run a row kernel over broadcast operands: ``kernel(*rows, *args, out)``, shape ``(*lead, *out_tail)``.

    Each operand is ``(array, k)`` with trailing axis ``k``; the leading axes broadcast
    against each other. An operand whose leading size is 1 goes to the kernel as one
    shared ``(1, k)`` row; the others are flattened to ``(N, k)``.
    """
    lead = np.broadcast_shapes(*(arr.shape[:-1] for arr, _ in operands))
    n = int(np.prod(lead))
    rows = []
    for arr, k in operands:
        if arr.ndim == 2 and arr.shape[0] in (1, n):
            rows.append(arr)  # already rows (or a shared row): no copy, any strides
        elif arr.size == k:
            rows.append(arr.reshape(1, k))
        else:
            rows.append(np.broadcast_to(arr, (*lead, k)).reshape(n, k))
    out = np.empty((n, *out_tail))
    kernel(*rows, *args, out)
    return out.reshape((*lead, *out_tail))[()]  # [()]: a 0-d result is returned as a numpy scalar


def as_unit_quat(q: ArrayLike, name: str = "q") -> np.ndarray:
    """Check that ``q`` holds unit quaternions and return it as a float array.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``[q1, q2, q3, q4]``, scalar last, dimensionless.
    name : str, optional
        Parameter name used in error messages (default ``"q"``).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``q`` as float64 (a view when no conversion was needed).

    Raises
    ------
    ShapeError
        If the last axis is not of length 4.
    ValidationError
        If an entry is NaN or infinite, or a norm differs from 1 by more than 1e-6.
    """
    arr = as_array(q, name, tail=(4,))
    norm = np.linalg.norm(arr, axis=-1)
    if np.any(np.abs(norm - 1.0) > _NORM_TOL):
        worst = norm.flat[int(np.argmax(np.abs(norm - 1.0)))]
        raise ValidationError(
            f"Expected `{name}` to be unit quaternion(s) [q1, q2, q3, q4] (scalar last), "
            f"got norm {worst:.6g}; call quat_normalize first."
        )
    return arr


def quat_normalize(q: ArrayLike) -> np.ndarray:
    """Scale quaternions to unit norm.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``[q1, q2, q3, q4]``, scalar last, any non-zero norm.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions (dimensionless).

    Raises
    ------
    ValidationError
        If a quaternion has zero norm or holds NaN/infinity.
    """
    arr = as_array(q, "q", tail=(4,))
    scale = np.max(np.abs(arr), axis=-1, keepdims=True) if arr.size else np.ones((*arr.shape[:-1], 1))
    if np.any(scale == 0.0):
        raise ValidationError("Expected `q` to have non-zero norm, got a zero quaternion.")
    rows = (arr / scale).reshape(-1, 4)  # pre-scaled: no underflow for tiny norms
    _kernels.normalize_quaternions(rows)
    return rows.reshape(arr.shape)


def quat_conjugate(q: ArrayLike) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion): ``[-q1, -q2, -q3, q4]``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions, scalar last.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        The conjugates, same norm as ``q``.
    """
    return _rows(_kernels.conjugate_rows, ((as_array(q, "q", tail=(4,)), 4),), (4,))


def quat_multiply(p: ArrayLike, q: ArrayLike) -> np.ndarray:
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
        The products (norm ``|p| |q|``).
    """
    return _multiply(as_array(p, "p", tail=(4,)), as_array(q, "q", tail=(4,)))


def quat_error(q: ArrayLike, q_cmd: ArrayLike, *, shortest: bool = True) -> np.ndarray:
    """Attitude error quaternion of the paper's Eq. 10, ``q_e = q_cmd* ⊗ q``.

    ``q_e`` is the attitude of the body frame relative to the commanded frame; its
    vector part ``q_e[..., :3]`` is the error the PID feeds back.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Current attitude (unit quaternion, scalar last).
    q_cmd : array_like, shape (..., 4)
        Commanded attitude (unit quaternion, scalar last); broadcast against ``q``.
    shortest : bool, keyword-only
        If true (default), flip the sign where ``q_e4 < 0`` so that the error
        describes the shorter of the two rotations (``q_e4 >= 0``).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit error quaternions, scalar last.
    """
    q = as_unit_quat(q, "q")
    q_cmd = as_unit_quat(q_cmd, "q_cmd")
    if shortest:
        return _error(q, q_cmd)
    return _multiply(quat_conjugate(q_cmd), q)


def quat_error_matrix(q_cmd: ArrayLike) -> np.ndarray:
    """The 4x4 matrix ``E(q_cmd)`` of Eq. 10, with ``q_cmd* ⊗ q = E(q_cmd) q``.

    The error quaternion is linear in ``q`` for a fixed command; this is that matrix
    (used where the error must be a matrix product, e.g. a casadi model).

    Parameters
    ----------
    q_cmd : array_like, shape (..., 4)
        Commanded attitudes (unit quaternions, scalar last).

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
        ``E(q_cmd)``, orthogonal (dimensionless). It gives the error without the
        shorter-rotation sign flip of :func:`quat_error`.
    """
    return _error_matrix(as_unit_quat(q_cmd, "q_cmd"))


def quat_exp(omega: ArrayLike, dt: float) -> np.ndarray:
    """Quaternion of the rotation by ``ω dt`` about body axes (the quaternion exponential).

    ``exp(½ [ω dt, 0]) = [sin(|ω| dt / 2) ω/|ω|, cos(|ω| dt / 2)]``; propagating an
    attitude over a step with constant rate is ``q ⊗ quat_exp(ω, dt)``.

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Angular rate, rad/s.
    dt : float
        Time step, s (any finite value; negative steps rotate backwards).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar last; the identity ``[0, 0, 0, 1]`` where ``ω = 0``.
    """
    w = as_array(omega, "omega", tail=(3,))
    step = as_array(dt, "dt")
    if step.ndim != 0:
        raise ValidationError(f"Expected `dt` to be a real number (s), got shape {step.shape}.")
    return _quat_exp(w, float(step))


def dcm_to_quat(dcm: ArrayLike) -> np.ndarray:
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


def quat_to_dcm(q: ArrayLike) -> np.ndarray:
    """Attitude matrix ``C`` of the (corrected) Eq. 5: ``v_B = C v_I``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions, scalar last.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Inertial-to-body matrices (dimensionless); ``C == Rotation.from_quat(q).as_matrix().T``.
    """
    return _dcm(as_unit_quat(q, "q"))


def inertial_to_body(q: ArrayLike, v_inertial: ArrayLike) -> np.ndarray:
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
    return _rotate(as_unit_quat(q, "q"), as_array(v_inertial, "v_inertial", tail=(3,)))


def euler321_to_quat(angles: ArrayLike) -> np.ndarray:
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
    return _rows(_kernels.euler321_to_quat_rows, ((ang, 3),), (4,))


def quat_to_euler321(q: ArrayLike) -> np.ndarray:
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
    return _euler321(as_unit_quat(q, "q"))


def omega_matrix(omega: ArrayLike) -> np.ndarray:
    """The 4x4 matrix Ω(ω) of the kinematics Eq. 3, ``dq/dt = 0.5 Ω(ω) q``.

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Body angular rate ω_B relative to the inertial frame, rad/s.

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
        Ω(ω) (not halved), rad/s.
    """
    w = as_array(omega, "omega", tail=(3,))
    return _rows(_kernels.omega_matrix_rows, ((w, 3),), (4, 4))


def attitude_angle(q_a: ArrayLike, q_b: ArrayLike) -> np.ndarray:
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
    a, b = as_unit_quat(q_a, "q_a"), as_unit_quat(q_b, "q_b")
    return _rows(_kernels.angle_rows, ((a, 4), (b, 4)), ())


def unit_vectors(v: ArrayLike, name: str = "v") -> np.ndarray:
    """Scale 3-vectors to unit length; a zero vector stays zero.

    Parameters
    ----------
    v : array_like, shape (..., 3)
        Vectors (any unit).
    name : str, optional
        Parameter name used in error messages (default ``"v"``).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Unit vectors (dimensionless), zero where ``v`` is zero.
    """
    return _unit(as_array(v, name, tail=(3,)))


def cross_product(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Cross product ``a × b`` of 3-vectors.

    Parameters
    ----------
    a, b : array_like, shape (..., 3)
        Vectors (any units); broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``a × b``, in the product of the units of ``a`` and ``b``.
    """
    return _cross(as_array(a, "a", tail=(3,)), as_array(b, "b", tail=(3,)))


def quat_to_rotation(q: ArrayLike) -> Rotation:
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
    from scipy.spatial.transform import Rotation  # imported on use: scipy.spatial costs ~0.5 s to import

    return Rotation.from_quat(as_unit_quat(q, "q"))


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
    from scipy.spatial.transform import Rotation

    if not isinstance(rotation, Rotation):
        raise InputTypeError(f"Expected `rotation` to be a scipy Rotation, got {type(rotation).__name__}.")
    return rotation.as_quat()


# --------------------------------------------------------------------------------------
# Unchecked batched forms: each public function above validates, then calls one of these,
# which flattens the leading axes to rows and runs one kernel of ``core._kernels``.
# Private to core: other packages call the public functions (or, inside their own numba
# kernels, the scalar and row kernels of ``core._kernels``).
# --------------------------------------------------------------------------------------


def _multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` (no checks); the unchecked form of :func:`quat_multiply`."""
    return _rows(_kernels.multiply_rows, ((np.asarray(p, float), 4), (np.asarray(q, float), 4)), (4,))


def _error(q: np.ndarray, q_cmd: np.ndarray) -> np.ndarray:
    """Shorter-rotation error ``±(q_cmd* ⊗ q)`` (no checks); the unchecked form of :func:`quat_error`."""
    return _rows(_kernels.error_rows, ((np.asarray(q, float), 4), (np.asarray(q_cmd, float), 4)), (4,))


def _error_matrix(q_cmd: np.ndarray) -> np.ndarray:
    """``E(q_cmd)`` of Eq. 10 (no checks); the unchecked form of :func:`quat_error_matrix`."""
    return _rows(_kernels.error_matrix_rows, ((np.asarray(q_cmd, float), 4),), (4, 4))


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``C(q) v`` (no checks); the unchecked form of :func:`inertial_to_body`. Zero-stride ``v`` is fine."""
    return _rows(_kernels.rotate_rows, ((np.asarray(q, float), 4), (np.asarray(v, float), 3)), (3,))


def _dcm(q: np.ndarray) -> np.ndarray:
    """``C(q)`` of Eq. 5 (no checks); the unchecked form of :func:`quat_to_dcm`."""
    return _rows(_kernels.dcm_rows, ((np.asarray(q, float), 4),), (3, 3))


def _dcm_to_quat(c: np.ndarray) -> np.ndarray:
    """Shepperd's method, ``q4 >= 0`` (no checks); the unchecked form of :func:`dcm_to_quat`."""
    c = np.asarray(c, float)
    rows = c.reshape(-1, 3, 3)
    out = np.empty((rows.shape[0], 4))
    _kernels.dcm_to_quat_rows(rows, out)
    return out.reshape(*c.shape[:-2], 4)


def _euler321(q: np.ndarray) -> np.ndarray:
    """3-2-1 Euler angles in rad (no checks); the unchecked form of :func:`quat_to_euler321`."""
    return _rows(_kernels.euler321_rows, ((np.asarray(q, float), 4),), (3,))


def _quat_exp(omega: np.ndarray, dt: float) -> np.ndarray:
    """Quaternion exponential (no checks); the unchecked form of :func:`quat_exp`."""
    return _rows(_kernels.quat_exp_rows, ((np.asarray(omega, float), 3),), (4,), float(dt))


def _unit(v: np.ndarray) -> np.ndarray:
    """Unit 3-vectors, zero stays zero (no checks); the unchecked form of :func:`unit_vectors`."""
    return _rows(_kernels.unit_rows, ((np.asarray(v, float), 3),), (3,))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` (no checks); the unchecked form of :func:`cross_product`."""
    return _rows(_kernels.cross_rows, ((np.asarray(a, float), 3), (np.asarray(b, float), 3)), (3,))
