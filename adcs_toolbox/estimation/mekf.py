"""Multiplicative extended Kalman filter (MEKF) for attitude and gyro bias.

Form: the *multiplicative* (error-state) EKF of Lefferts, Markley & Shuster (1982), as
spacecraft practice does. The filter's state is a 6-vector of errors, a small rotation
``δθ`` (body axes) and a bias error ``δβ``; the attitude itself is kept as a unit
quaternion ``q̂`` outside the filter and corrected by ``q̂ ← q̂ ⊗ [δθ/2, 1]`` after every
update (the "reset"), so it never leaves the unit sphere and the covariance is 6x6 — an
additive EKF on the four quaternion components would need a norm constraint and carries a
singular 4x4 covariance.

Propagation with the gyro, ``ω̂ = ω_m - β̂``: ``q̂`` by the exact quaternion exponential,
the covariance with ``Φ = I + F dt + (F dt)²/2`` for ``F = [[-[ω̂×], -I], [0, 0]]`` and
Farrenkopf's discrete noise ``Q = [[σ_v² dt + σ_u² dt³/3, -σ_u² dt²/2], [·, σ_u² dt]] ⊗ I``.
Vector measurements (sun, magnetometer direction) ``b = C(q) r`` have
``H = [[C(q̂) r ×], 0]``, noise ``σ² I``.

Two implementations of the same equations: :class:`FilterpyMEKF` drives
``filterpy.kalman.ExtendedKalmanFilter`` (predict / update with Joseph form) for one run,
the independent reference and the single-run baseline (``MEKFEstimator(backend="filterpy")``);
the numba kernels of :mod:`adcs_toolbox.estimation._mekf_kernels`, one run at a time, are the
ones the simulation blocks use (the batched path and the compiled engine alike), and
:func:`batched_update` / :func:`batched_propagate` apply them to B runs of numpy arrays. The
tests hold the two implementations to 1e-9 of each other.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core._kernels import multiply_rows
from adcs_toolbox.core.attitude import inertial_to_body, quat_exp, quat_multiply
from adcs_toolbox.estimation._mekf_kernels import VECTOR_DOF, WORK_SHAPE, propagate_rows, vector_update_rows

__all__ = [
    "error_dynamics",
    "FilterpyMEKF",
    "batched_propagate",
    "batched_update",
    "batched_update_with_nis",
    "reset",
    "VECTOR_DOF",
]


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v×]`` ``(..., 3, 3)`` of vectors ``v`` ``(..., 3)``."""
    z = np.zeros(v.shape[:-1])
    return np.stack(
        (
            np.stack((z, -v[..., 2], v[..., 1]), -1),
            np.stack((v[..., 2], z, -v[..., 0]), -1),
            np.stack((-v[..., 1], v[..., 0], z), -1),
        ),
        -2,
    )


def error_dynamics(omega_hat: np.ndarray, dt: float, sigma_v: float, sigma_u: float) -> tuple:
    """Transition and process noise of the error state ``[δθ, δβ]`` over one step.

    Parameters
    ----------
    omega_hat : numpy.ndarray, shape (..., 3)
        Estimated body rate ``ω_m - β̂``, rad/s.
    dt : float
        Step, s.
    sigma_v : float
        Rate noise density, rad/s/√Hz.
    sigma_u : float
        Bias random walk, rad/s/√s.

    Returns
    -------
    tuple of numpy.ndarray
        ``(Φ, Q)``, each ``(..., 6, 6)``: ``Φ = I + F dt + (F dt)²/2`` (dimensionless and
        s) and Farrenkopf's discrete noise (rad², rad²/s, (rad/s)²).
    """
    lead = omega_hat.shape[:-1]
    f = np.zeros((*lead, 6, 6))
    f[..., :3, :3] = -_skew(omega_hat)
    f[..., :3, 3:] = -np.eye(3)
    fd = f * dt
    phi = np.eye(6) + fd + fd @ fd / 2.0
    q = np.zeros((6, 6))
    q[:3, :3] = (sigma_v**2 * dt + sigma_u**2 * dt**3 / 3.0) * np.eye(3)
    q[:3, 3:] = q[3:, :3] = -(sigma_u**2) * dt**2 / 2.0 * np.eye(3)
    q[3:, 3:] = sigma_u**2 * dt * np.eye(3)
    return phi, np.broadcast_to(q, (*lead, 6, 6))


def _product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``p ⊗ q`` row by row, ``(B, 4)`` (no checks: the filter's own rows)."""
    out = np.empty((max(p.shape[0], q.shape[0]), 4))
    multiply_rows(p, q, out)
    return out


def reset(q_hat: np.ndarray, bias: np.ndarray, dx: np.ndarray) -> tuple:
    """Fold an error estimate into the attitude and bias: ``q̂ ← q̂ ⊗ [δθ/2, 1]`` normalised, ``β̂ ← β̂ + δβ``.

    Parameters
    ----------
    q_hat : numpy.ndarray, shape (B, 4)
        Attitude estimates, scalar last.
    bias : numpy.ndarray, shape (B, 3)
        Gyro-bias estimates, rad/s.
    dx : numpy.ndarray, shape (B, 6)
        Error estimates ``[δθ (rad, body axes), δβ (rad/s)]``.

    Returns
    -------
    tuple of numpy.ndarray
        The corrected ``(q̂ (B, 4), β̂ (B, 3))``.
    """
    dq = np.concatenate((0.5 * dx[..., :3], np.ones((*dx.shape[:-1], 1))), axis=-1)
    q = _product(np.atleast_2d(q_hat), np.atleast_2d(dq)).reshape(np.broadcast_shapes(q_hat.shape, dq.shape))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return q, bias + dx[..., 3:]


def _turned(q: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """``q ⊗ exp(½ [ω dt, 0])`` normalised: attitude ``q`` (4,) turned by the body rate ``omega`` ((3,), rad/s)
    held over ``dt`` (s), the filters' attitude propagation (Markley & Crassidis 2014, ch. 6; Crassidis &
    Markley 2003 for the USQUE), one source for :class:`FilterpyMEKF` and ``ukf.FilterpyUSQUE``."""
    q = quat_multiply(q, quat_exp(omega, dt))
    q /= np.linalg.norm(q)
    return q


class FilterpyMEKF:
    """One MEKF run on :class:`filterpy.kalman.ExtendedKalmanFilter` (the reference implementation).

    Parameters
    ----------
    q0 : numpy.ndarray, shape (4,)
        Initial attitude estimate.
    bias0 : numpy.ndarray, shape (3,)
        Initial gyro-bias estimate, rad/s.
    p0 : numpy.ndarray, shape (6, 6)
        Initial error covariance (rad², (rad/s)²).
    """

    def __init__(self, q0: ArrayLike, bias0: ArrayLike, p0: ArrayLike) -> None:
        from filterpy.kalman import ExtendedKalmanFilter  # with scipy.stats: loaded here, not with the module

        self.q = np.asarray(q0, float).copy()
        self.bias = np.asarray(bias0, float).copy()
        self.kf = ExtendedKalmanFilter(dim_x=6, dim_z=3)
        self.kf.x = np.zeros((6, 1))
        self.kf.P = np.asarray(p0, float).copy()
        self.nis = 0.0

    def propagate(self, omega_meas: ArrayLike, dt: float, sigma_v: float, sigma_u: float) -> None:
        """Advance attitude and covariance by ``dt`` with the gyro reading.

        Parameters
        ----------
        omega_meas : array_like, shape (3,)
            Gyro reading, rad/s.
        dt : float
            Step, s.
        sigma_v : float
            Rate noise density, rad/s/√Hz.
        sigma_u : float
            Bias random walk, rad/s/√s.
        """
        omega = np.asarray(omega_meas, float) - self.bias
        phi, q = error_dynamics(omega, dt, sigma_v, sigma_u)
        self.kf.F, self.kf.Q = phi, np.array(q)
        self.kf.predict()
        self.q = _turned(self.q, omega, dt)

    def update(self, body: ArrayLike, ref: ArrayLike, sigma: float) -> None:
        """Vector measurement ``body ≈ C(q) ref`` with angular noise ``sigma``.

        Parameters
        ----------
        body : array_like, shape (3,)
            Measured unit direction, body axes.
        ref : array_like, shape (3,)
            The same direction, inertial axes (unit).
        sigma : float
            Angular noise, rad.
        """
        predicted = inertial_to_body(self.q, ref)
        h = np.zeros((3, 6))
        h[:, :3] = _skew(predicted)
        self.kf.update(
            np.asarray(body, float).reshape(3, 1),
            lambda x: h,
            lambda x: predicted.reshape(3, 1) + h @ x,
            R=sigma**2 * np.eye(3),
        )
        self.q, self.bias = reset(self.q, self.bias, self.kf.x[:, 0])
        self.kf.x = np.zeros((6, 1))
        y = self.kf.y.reshape(3)
        self.nis = float(y @ np.linalg.solve(self.kf.S, y))

    @property
    def covariance(self) -> np.ndarray:
        """Error covariance ``(6, 6)``, rad², rad²/s, (rad/s)² (``nis``: the last update's ``yᵀ S⁻¹ y``)."""
        return self.kf.P


def batched_propagate(
    q_hat: np.ndarray,
    bias: np.ndarray,
    p: np.ndarray,
    omega_meas: np.ndarray,
    dt: float,
    sigma_v: float,
    sigma_u: float,
) -> tuple:
    """:meth:`FilterpyMEKF.propagate` for B runs at once (the kernel ``_mekf_kernels.propagate_row``).

    Parameters
    ----------
    q_hat : numpy.ndarray, shape (B, 4)
        Attitude estimates, scalar last.
    bias : numpy.ndarray, shape (B, 3)
        Gyro-bias estimates, rad/s.
    p : numpy.ndarray, shape (B, 6, 6)
        Error covariances (rad², (rad/s)²).
    omega_meas : numpy.ndarray, shape (B, 3)
        Gyro readings, rad/s.
    dt : float
        Step, s.
    sigma_v : float
        Rate noise density, rad/s/√Hz.
    sigma_u : float
        Bias random walk, rad/s/√s.

    Returns
    -------
    tuple of numpy.ndarray
        ``(q̂ (B, 4), β̂ (B, 3), P (B, 6, 6))`` at ``t + dt`` (new arrays).
    """
    q_hat, bias, p, omega_meas = (np.ascontiguousarray(a, dtype=float) for a in (q_hat, bias, p, omega_meas))
    out = np.empty_like(q_hat), np.empty_like(bias), np.empty_like(p)
    propagate_rows(q_hat, bias, p, omega_meas, float(dt), float(sigma_v), float(sigma_u), np.empty(WORK_SHAPE), *out)
    return out


def batched_update_with_nis(
    q_hat: np.ndarray,
    bias: np.ndarray,
    p: np.ndarray,
    body: np.ndarray,
    ref: np.ndarray,
    sigma: float,
    valid: np.ndarray,
) -> tuple:
    """:meth:`FilterpyMEKF.update` for B runs at once, applied where ``valid`` is true, with the NIS.

    The kernel ``_mekf_kernels.vector_update_row``: the gain by a Cholesky solve with
    ``S``, the Joseph form ``P = (I - K H) P (I - K H)ᵀ + K R Kᵀ``, which keeps ``P``
    symmetric and positive definite under rounding (the short form ``(I - K H) P`` does not).
    The normalised innovation squared ``ν = yᵀ S⁻¹ y`` (``y = b - C(q̂) r``) of a consistent
    filter is χ² with :data:`VECTOR_DOF` degrees of freedom; the block's health test sums it
    over a window.

    Parameters
    ----------
    q_hat : numpy.ndarray, shape (B, 4)
        Attitude estimates, scalar last.
    bias : numpy.ndarray, shape (B, 3)
        Gyro-bias estimates, rad/s.
    p : numpy.ndarray, shape (B, 6, 6)
        Error covariances (rad², (rad/s)²).
    body : numpy.ndarray, shape (B, 3)
        Measured unit directions, body axes.
    ref : numpy.ndarray, shape (B, 3) or (1, 3)
        The same directions, inertial axes (unit).
    sigma : float
        Angular noise of the measurement, rad.
    valid : numpy.ndarray of bool, shape (B,)
        Runs that take the measurement.

    Returns
    -------
    tuple of numpy.ndarray
        The posterior ``(q̂ (B, 4), β̂ (B, 3), P (B, 6, 6))`` (new arrays) and ``ν`` ``(B,)``
        (dimensionless; 0 where not ``valid``).
    """
    q, b, cov = (np.array(a, dtype=float, order="C") for a in (q_hat, bias, p))  # copies, updated in place
    body, ref = np.ascontiguousarray(body, dtype=float), np.ascontiguousarray(ref, dtype=float)
    keep = np.ascontiguousarray(np.broadcast_to(np.asarray(valid, bool), q.shape[:1]))
    nis = np.empty(q.shape[0])
    vector_update_rows(q, b, cov, body, ref, float(sigma), keep, np.empty(WORK_SHAPE), nis)
    return q, b, cov, nis


def batched_update(
    q_hat: np.ndarray,
    bias: np.ndarray,
    p: np.ndarray,
    body: np.ndarray,
    ref: np.ndarray,
    sigma: float,
    valid: np.ndarray,
) -> tuple:
    """:meth:`FilterpyMEKF.update` for B runs at once (:func:`batched_update_with_nis` without the NIS).

    Parameters
    ----------
    q_hat : numpy.ndarray, shape (B, 4)
        Attitude estimates, scalar last.
    bias : numpy.ndarray, shape (B, 3)
        Gyro-bias estimates, rad/s.
    p : numpy.ndarray, shape (B, 6, 6)
        Error covariances (rad², (rad/s)²).
    body : numpy.ndarray, shape (B, 3)
        Measured unit directions, body axes.
    ref : numpy.ndarray, shape (B, 3) or (1, 3)
        The same directions, inertial axes (unit).
    sigma : float
        Angular noise of the measurement, rad.
    valid : numpy.ndarray of bool, shape (B,)
        Runs that take the measurement.

    Returns
    -------
    tuple of numpy.ndarray
        The posterior ``(q̂ (B, 4), β̂ (B, 3), P (B, 6, 6))``.
    """
    return batched_update_with_nis(q_hat, bias, p, body, ref, sigma, valid)[:3]
