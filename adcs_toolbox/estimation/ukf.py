"""Unscented quaternion estimator (USQUE) for attitude and gyro bias, on filterpy's ``UnscentedKalmanFilter``.

Form: Crassidis & Markley (2003), "Unscented filtering for spacecraft attitude estimation",
J. Guidance, Control, and Dynamics 26(4), 536-542. Like the MEKF
(:mod:`adcs_toolbox.estimation.mekf`) the filter's state is an error, here the generalised
Rodrigues parameters ``δp`` of the attitude error (``a = 1``, ``f = 4``, so ``δp ≈ δθ`` in
rad) and the gyro bias ``β``; the attitude is a unit quaternion ``q̂`` kept outside the
filter, with ``q = q̂ ⊗ δq(δp)`` (body-axis error, this toolbox's convention). The GRP maps
and the per-point kinematics are the kernels of :mod:`adcs_toolbox.estimation._ukf_kernels`.

* Propagation with the gyro over ``dt`` (the paper's Sec. IV): the posterior error is
  folded into the attitude (``q̂⁺ ← q̂ ⊗ δq(δp̂)``, ``δp̂ ← 0``, the "reset"), the sigma points
  of ``P⁺ + Q̄`` are drawn (filterpy's ``JulierSigmaPoints``, ``λ = κ``; weights
  ``λ / (n + λ)`` and ``1 / (2 (n + λ))``, ``n = 6``), each point's quaternion is turned by
  its own rate ``ω_m - β(i)`` and expressed as a GRP about ``q̂⁻ = q̂⁺ ⊗ exp(½ [(ω_m - β̂) dt, 0])``,
  and ``P⁻ = Σ W (χ - x̄)(χ - x̄)ᵀ + Q̄`` with the paper's discrete noise::

      Q̄ = dt/2 [[(σ_v² - σ_u² dt²/6) I₃, 0], [0, σ_u² I₃]]

  (added before and after the transform, so the two halves sum to the MEKF's Farrenkopf
  ``Q`` to first order in ``dt``).
* Vector measurement ``b ≈ C(q) r`` with noise ``σ² I₃`` (the MEKF's model): the sigma points
  of the current ``(x, P)`` are drawn (``filterpy``'s ``predict`` leaves them so; a second
  vector of the same sample redraws them from the first's posterior), each predicts
  ``C(q̂ ⊗ δq(δp(i))) r``, and filterpy's ``update`` forms ``S``, ``P_xz``, the gain and
  ``P⁺ = P⁻ - K S Kᵀ``. The normalised innovation squared ``ν = yᵀ S⁻¹ y`` of a consistent
  filter is χ² with :data:`~adcs_toolbox.estimation.mekf.VECTOR_DOF` degrees of freedom.

:class:`FilterpyUSQUE` is one run; :class:`~adcs_toolbox.estimation.ukf_block.UKFEstimator`
is the simulation block (one filterpy filter per run, Python engine only).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.estimation._ukf_kernels import compose, sigma_measure, sigma_propagate
from adcs_toolbox.estimation.mekf import _turned

__all__ = ["usque_process_noise", "FilterpyUSQUE", "STATE_DIM"]

STATE_DIM = 6
"""Size of the filter's state ``[δp (rad), β (rad/s)]``."""


def usque_process_noise(dt: float, sigma_v: float, sigma_u: float) -> np.ndarray:
    """The USQUE's discrete process noise ``Q̄`` (Crassidis & Markley 2003, Sec. IV).

    Parameters
    ----------
    dt, sigma_v, sigma_u : float
        Step (s), rate noise density and bias random walk, as :func:`~adcs_toolbox.estimation.mekf.error_dynamics`.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        ``dt/2 [[(σ_v² - σ_u² dt²/6) I₃, 0], [0, σ_u² I₃]]`` (rad², (rad/s)²); the filter
        adds it before and after the unscented transform.
    """
    q = np.zeros((STATE_DIM, STATE_DIM))
    q[:3, :3] = dt / 2.0 * (sigma_v**2 - sigma_u**2 * dt**2 / 6.0) * np.eye(3)
    q[3:, 3:] = dt / 2.0 * sigma_u**2 * np.eye(3)
    return q


def _fx(chi: np.ndarray, dt: float, q_post: np.ndarray, q_prior: np.ndarray, omega_meas: np.ndarray) -> np.ndarray:
    """filterpy's process function: one sigma point through the kinematics (``_ukf_kernels.sigma_propagate``)."""
    out = np.empty(STATE_DIM)
    sigma_propagate(np.ascontiguousarray(chi, dtype=float), q_post, q_prior, omega_meas, float(dt), out)
    return out


def _hx(chi: np.ndarray, q_ref: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """filterpy's measurement function: a sigma point's predicted body direction (``_ukf_kernels.sigma_measure``)."""
    out = np.empty(3)
    sigma_measure(np.ascontiguousarray(chi, dtype=float), q_ref, ref, out)
    return out


class FilterpyUSQUE:
    """One USQUE run on :class:`filterpy.kalman.UnscentedKalmanFilter` (module docstring).

    Parameters
    ----------
    q0 : array_like, shape (4,)
        Reference attitude ``q̂`` (unit quaternion, scalar last).
    bias0 : array_like, shape (3,)
        Gyro-bias estimate, rad/s.
    p0 : array_like, shape (6, 6)
        Error covariance of ``[δp, β]`` (rad², (rad/s)²).
    dp0 : array_like, shape (3,), optional
        Attitude error estimate about ``q0`` (GRP, ≈ rad; default 0).
    kappa : float
        The sigma points' ``λ`` (default 1, Crassidis & Markley 2003).
    """

    def __init__(
        self, q0: ArrayLike, bias0: ArrayLike, p0: ArrayLike, dp0: ArrayLike = (0.0, 0.0, 0.0), kappa: float = 1.0
    ) -> None:
        from filterpy.kalman import JulierSigmaPoints, UnscentedKalmanFilter  # with scipy.stats: loaded here

        self.q = np.array(q0, dtype=float)
        points = JulierSigmaPoints(STATE_DIM, kappa=kappa)
        self.kf = UnscentedKalmanFilter(dim_x=STATE_DIM, dim_z=3, dt=1.0, hx=_hx, fx=_fx, points=points)
        self.kf.x = np.concatenate((np.asarray(dp0, dtype=float), np.asarray(bias0, dtype=float)))
        self.kf.P = np.array(p0, dtype=float)
        self.nis = 0.0

    @property
    def attitude(self) -> np.ndarray:
        """The attitude estimate ``q̂ ⊗ δq(δp̂)`` (4,), unit, scalar last."""
        out = np.empty(4)
        compose(self.q, np.ascontiguousarray(self.kf.x[:3]), out)
        return out

    @property
    def bias(self) -> np.ndarray:
        """The gyro-bias estimate ``β̂`` (3,), rad/s."""
        return np.array(self.kf.x[3:])

    @property
    def error(self) -> np.ndarray:
        """The attitude error estimate ``δp̂`` (3,) about :attr:`q` (GRP, ≈ rad)."""
        return np.array(self.kf.x[:3])

    @property
    def covariance(self) -> np.ndarray:
        """Error covariance ``(6, 6)`` of ``[δp, β]``, rad², rad²/s, (rad/s)²."""
        return np.array(self.kf.P)

    def propagate(self, omega_meas: ArrayLike, dt: float, sigma_v: float, sigma_u: float) -> None:
        """Reset, then advance the attitude and covariance by ``dt`` with the gyro reading.

        Arguments as :meth:`~adcs_toolbox.estimation.mekf.FilterpyMEKF.propagate`.
        """
        omega = np.asarray(omega_meas, dtype=float)
        q_post = self.attitude
        self.kf.x[:3] = 0.0
        q_prior = _turned(q_post, omega - self.kf.x[3:], dt)
        q_bar = usque_process_noise(dt, sigma_v, sigma_u)
        self.kf.P = self.kf.P + q_bar
        self.kf.Q = q_bar
        self.kf.predict(dt=dt, q_post=q_post, q_prior=q_prior, omega_meas=omega)
        self.q = q_prior

    def update(self, body: ArrayLike, ref: ArrayLike, sigma: float) -> None:
        """Vector measurement ``body ≈ C(q) ref``; sets :attr:`nis`.

        Arguments as :meth:`~adcs_toolbox.estimation.mekf.FilterpyMEKF.update`.
        """
        kf = self.kf
        kf.sigmas_f = kf.points_fn.sigma_points(kf.x, kf.P)
        kf.update(np.asarray(body, dtype=float), R=sigma**2 * np.eye(3), q_ref=self.q, ref=np.asarray(ref, dtype=float))
        self.nis = float(kf.y @ kf.SI @ kf.y)
