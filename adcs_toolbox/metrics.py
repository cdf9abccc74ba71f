"""Performance metrics of closed-loop runs, batched over runs.

Every function takes arrays with a leading batch axis ``(B, T, ...)`` (time second) and
returns one value per run and component. Nothing here is NaN for finite input: a run
that never settles has settling time ``inf``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import as_unit_quat, attitude_angle, quat_to_euler321
from adcs_toolbox.core.validation import as_array, positive_float
from adcs_toolbox.errors import ShapeError, ValidationError

__all__ = [
    "fuel",
    "settling_time",
    "overshoot",
    "final_error",
    "total_variation",
    "euler_error",
    "closed_loop_summary",
    "attitude_error_deg",
    "error_summary",
]


def _series(value: ArrayLike, name: str) -> np.ndarray:
    arr = as_array(value, name)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or arr.shape[1] < 2:
        raise ShapeError(f"Expected `{name}` to have shape (B, T, n) with T >= 2, got {arr.shape}.")
    return arr


def fuel(torque: ArrayLike, dt: float) -> np.ndarray:
    """Control effort ``∫|M_c| dt`` per axis, N·m·s (the paper's Table 3 "fuel").

    Parameters
    ----------
    torque : array_like, shape (B, T, 3)
        Torque samples, N·m, each held for ``dt`` (zero-order hold), so the integral
        is exact: ``Σ_{k<T-1} |M_k| dt`` (the last sample acts for no time).
    dt : float
        Sample interval, s.

    Returns
    -------
    numpy.ndarray, shape (B, 3)
        Per-axis effort; ``.sum(axis=-1)`` is the paper's total.
    """
    m = _series(torque, "torque")
    return np.abs(m[:, :-1]).sum(axis=1) * positive_float(dt, "dt")


def settling_time(
    error: ArrayLike, time: ArrayLike, *, tol: float = 0.01, reference: ArrayLike | None = None
) -> np.ndarray:
    """Time after which an error stays within ``tol`` of its initial magnitude.

    Definition: ``t_s = min{t_k : |e(t_j)| <= tol · |e_ref| for every j >= k}`` with
    ``e_ref = e(0)`` by default (the paper's "1 % settling time"). ``t_s = 0`` if the
    error never leaves the band; ``inf`` if it is outside the band at the final sample.

    Parameters
    ----------
    error : array_like, shape (B, T, n)
        Error time histories (any unit).
    time : array_like, shape (T,)
        Sample times, s.
    tol : float, keyword-only
        Band as a fraction of ``|e_ref|`` (default 0.01).
    reference : array_like, shape (B, n), optional
        Reference magnitudes; default ``|e(0)|``. A zero reference (no initial error)
        uses the largest ``|e|`` of the run instead, so the band is never empty.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        Settling times, s.
    """
    e = np.abs(_series(error, "error"))
    t = as_array(time, "time")
    if t.shape != (e.shape[1],):
        raise ShapeError(f"Expected `time` to have shape ({e.shape[1]},), got {t.shape}.")
    tol = positive_float(tol, "tol")
    ref = e[:, 0] if reference is None else np.abs(as_array(reference, "reference"))
    if ref.shape != e[:, 0].shape:
        raise ShapeError(f"Expected `reference` to have shape {e[:, 0].shape}, got {ref.shape}.")
    ref = np.where(ref > 0, ref, e.max(axis=1))
    outside = e > tol * ref[:, None, :]
    # index of the last sample outside the band; settled from the next one on
    any_out = outside.any(axis=1)
    last_out = e.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1)
    settled_idx = np.where(any_out, last_out + 1, 0)
    out = np.full(settled_idx.shape, np.inf)
    ok = settled_idx < e.shape[1]
    out[ok] = t[settled_idx[ok]]
    return out


def overshoot(error: ArrayLike) -> np.ndarray:
    """Largest excursion past zero, as a fraction of the initial error magnitude.

    Parameters
    ----------
    error : array_like, shape (B, T, n)
        Error time histories.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        ``max(0, max_t(-sign(e0) e(t))) / |e0|``; 0 where ``e0 = 0``.
    """
    e = _series(error, "error")
    e0 = e[:, 0]
    past = np.max(-np.sign(e0)[:, None, :] * e, axis=1)
    mag = np.abs(e0)
    return np.where(mag > 0, np.maximum(past, 0.0) / np.where(mag > 0, mag, 1.0), 0.0)


def final_error(error: ArrayLike) -> np.ndarray:
    """Magnitude of the error at the last sample.

    Parameters
    ----------
    error : array_like, shape (B, T, n)
        Error time histories (any unit).

    Returns
    -------
    numpy.ndarray, shape (B, n)
        ``|e(t_final)|``, in the unit of ``error``.
    """
    return np.abs(_series(error, "error")[:, -1])


def total_variation(torque: ArrayLike) -> np.ndarray:
    """Control smoothness: total variation ``Σ_k |M_{k+1} - M_k|`` per axis, N·m.

    Parameters
    ----------
    torque : array_like, shape (B, T, 3)
        Torque samples, N·m.

    Returns
    -------
    numpy.ndarray, shape (B, 3)
        Lower is smoother; a chattering command scores high.
    """
    m = _series(torque, "torque")
    return np.abs(np.diff(m, axis=1)).sum(axis=1)


def euler_error(q: ArrayLike, q_cmd: ArrayLike) -> np.ndarray:
    """Per-angle error of 3-2-1 Euler angles, wrapped to (-π, π], rad.

    Parameters
    ----------
    q : array_like, shape (B, T, 4)
        Attitude histories (unit quaternions, scalar last).
    q_cmd : array_like, shape (4,) or (B, 4)
        Commanded attitudes.

    Returns
    -------
    numpy.ndarray, shape (B, T, 3)
        ``(φ - φ_c, θ - θ_c, ψ - ψ_c)`` wrapped, rad.
    """
    q = as_unit_quat(q, "q")
    if q.ndim != 3:
        raise ShapeError(f"Expected `q` to have shape (B, T, 4), got {q.shape}.")
    qc = as_unit_quat(q_cmd, "q_cmd")
    if qc.ndim == 1:
        qc = qc[None]
    if qc.ndim != 2 or qc.shape[0] not in (1, q.shape[0]):
        raise ValidationError(f"Expected `q_cmd` to have shape (4,) or ({q.shape[0]}, 4), got {qc.shape}.")
    diff = quat_to_euler321(q) - quat_to_euler321(qc)[:, None, :]
    return np.angle(np.exp(1j * diff))


def closed_loop_summary(
    q: ArrayLike, torque: ArrayLike, time: ArrayLike, q_cmd: ArrayLike, *, tol: float = 0.01
) -> dict[str, np.ndarray]:
    """The paper's comparison criteria for a batch of closed-loop runs.

    Parameters
    ----------
    q : array_like, shape (B, T, 4)
        Attitude histories.
    torque : array_like, shape (B, T, 3)
        Torque commands, N·m.
    time : array_like, shape (T,)
        Sample times, s (uniform).
    q_cmd : array_like, shape (4,) or (B, 4)
        Commanded attitude.
    tol : float, keyword-only
        Settling band (default 1 %).

    Returns
    -------
    dict of numpy.ndarray
        ``fuel_Nms`` (B, 3), ``settling_time_s`` (B, 3), ``overshoot`` (B, 3, fraction),
        ``final_error_deg`` (B, 3), ``total_variation_Nm`` (B, 3); the angle metrics are
        per 3-2-1 Euler angle (φ, θ, ψ).
    """
    t = as_array(time, "time")
    err = euler_error(q, q_cmd)
    return {
        "fuel_Nms": fuel(torque, float(t[1] - t[0])),
        "settling_time_s": settling_time(err, t, tol=tol),
        "overshoot": overshoot(err),
        "final_error_deg": np.rad2deg(final_error(err)),
        "total_variation_Nm": total_variation(torque),
    }


def attitude_error_deg(q_est: ArrayLike, q_true: ArrayLike) -> np.ndarray:
    """Angle between estimated and true attitudes, in degrees.

    Parameters
    ----------
    q_est, q_true : array_like, shape (..., 4)
        Unit quaternions, scalar last; broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (...)
        Principal angle of ``q_est* ⊗ q_true``, deg, in [0, 180].
    """
    return np.rad2deg(attitude_angle(as_unit_quat(q_est, "q_est"), as_unit_quat(q_true, "q_true")))


def error_summary(error: ArrayLike, *, skip: int = 0) -> dict[str, np.ndarray]:
    """RMS, maximum and final value of error histories ``(B, T)`` or ``(B, T, n)`` (norm over n).

    Parameters
    ----------
    error : array_like
        Error histories (any unit); a vector error is reduced to its norm.
    skip : int, keyword-only
        Samples ignored at the start (a filter's convergence).

    Returns
    -------
    dict of numpy.ndarray, shape (B,)
        ``rms``, ``max``, ``final``.
    """
    e = as_array(error, "error")
    if e.ndim == 3:
        e = np.linalg.norm(e, axis=-1)
    if e.ndim != 2 or e.shape[1] <= skip:
        raise ShapeError(f"Expected `error` of shape (B, T) or (B, T, n) with T > skip, got {e.shape}.")
    e = np.abs(e[:, skip:])
    return {"rms": np.sqrt(np.mean(e**2, axis=1)), "max": e.max(axis=1), "final": e[:, -1]}
