"""Performance metrics of closed-loop runs, batched over runs.

Every function takes arrays with a leading batch axis ``(B, T, ...)`` (time second) and
returns one value per run and component. Nothing here is NaN for finite input: a run
that never settles has settling time ``inf`` (written as JSON ``null`` by :func:`json_ready`).

Two settling bands stand side by side: the paper's 1 % of the initial error (Table 4), and
an absolute band, :data:`SETTLING_BAND_DEG` = 0.1° by default. Settling is measured on the
*true* attitude (the plant's quaternion), not on a sensor's estimate, so the band need not
clear the sensor noise; it is chosen above the closed loop's residual jitter on the true
attitude (the reproduction's final-error columns show about 0.01–0.02° with noise) and well
below the errors that matter (degrees). The 1 % band of a small initial error (0.05° for the
Table 2 angles) is at that jitter's level, so one band alone can decide a comparison.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import as_unit_quat, attitude_angle, quat_to_euler321
from adcs_toolbox.core.validation import as_array, positive_float
from adcs_toolbox.errors import ShapeError, ValidationError

SETTLING_BAND_DEG = 0.1  # absolute band on the true attitude, degrees: above the loop's residual jitter (~0.01-0.02°)

__all__ = [
    "SETTLING_BAND_DEG",
    "fuel",
    "fuel_until",
    "peak_torque",
    "json_ready",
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


def fuel_until(torque: ArrayLike, dt: float, until: ArrayLike) -> np.ndarray:
    """Control effort up to a time per run, ``∫_0^{t_s} |M_c| dt`` per axis, N·m·s.

    Fuel summed over a fixed horizon rewards a controller that never settles (it stops
    spending when the run ends); fuel up to settling does not.

    Parameters
    ----------
    torque : array_like, shape (B, T, 3)
        Torque samples, N·m, each held for ``dt``.
    dt : float
        Sample interval, s.
    until : array_like, shape (B,)
        End time per run, s (e.g. the settling time); ``inf`` (not settled) counts the
        whole horizon.

    Returns
    -------
    numpy.ndarray, shape (B, 3)
        ``Σ_{k : k dt < until} |M_k| dt`` (samples up to the last one, as :func:`fuel`).
    """
    m = np.abs(_series(torque, "torque")[:, :-1])
    dt = positive_float(dt, "dt")
    limit = np.asarray(until, dtype=float)
    if np.isnan(limit).any():
        raise ValidationError("Expected `until` to be times or inf, got NaN.")
    if limit.shape != (m.shape[0],):
        raise ShapeError(f"Expected `until` to have shape ({m.shape[0]},), got {limit.shape}.")
    times = np.arange(m.shape[1]) * dt
    keep = times[None, :] < limit[:, None]
    return (m * keep[:, :, None]).sum(axis=1) * dt


def peak_torque(torque: ArrayLike) -> np.ndarray:
    """Largest ``|M_c|`` per run and axis, N·m.

    Parameters
    ----------
    torque : array_like, shape (B, T, 3)
        Torque samples, N·m.

    Returns
    -------
    numpy.ndarray, shape (B, 3)
    """
    return np.abs(_series(torque, "torque")).max(axis=1)


def json_ready(value: object) -> object:
    """A copy of nested dicts, lists, tuples and arrays for strict JSON: non-finite numbers as ``None``.

    ``json.dumps`` writes ``inf`` as ``Infinity``, which is not JSON; a run that did not
    settle is written ``null`` ("not settled") instead.

    Parameters
    ----------
    value : object
        Numbers, arrays, and dicts/lists/tuples of them.

    Returns
    -------
    object
        The same structure with lists for arrays, Python floats, and ``None`` for NaN/inf.
    """
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value


def settling_time(
    error: ArrayLike,
    time: ArrayLike,
    *,
    tol: float = 0.01,
    reference: ArrayLike | None = None,
    band: float | None = None,
) -> np.ndarray:
    """Time after which an error stays within a band: ``tol`` of its initial magnitude, or ``band``.

    Definition: ``t_s = min{t_k : |e(t_j)| <= tol · |e_ref| for every j >= k}`` with
    ``e_ref = e(0)`` by default (the paper's "1 % settling time"), or ``|e(t_j)| <= band``
    for an absolute band. ``t_s = 0`` if the error never leaves the band; ``inf`` if it is
    outside the band at the final sample.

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
    band : float, optional, keyword-only
        An absolute band in the unit of ``error`` (e.g. ``np.deg2rad(SETTLING_BAND_DEG)``
        for angles in rad); replaces ``tol`` and ``reference``.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        Settling times, s.
    """
    e = np.abs(_series(error, "error"))
    t = as_array(time, "time")
    if t.shape != (e.shape[1],):
        raise ShapeError(f"Expected `time` to have shape ({e.shape[1]},), got {t.shape}.")
    if band is not None:
        outside = e > positive_float(band, "band")
    else:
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
        ``(φ - φ_c, θ - θ_c, ψ - ψ_c)`` wrapped, rad: a difference already in (-π, π] is
        returned exactly, one outside it shifted by 2π.
    """
    q = as_array(q, "q", tail=(4,))  # its norms are checked once, by quat_to_euler321
    if q.ndim != 3:
        raise ShapeError(f"Expected `q` to have shape (B, T, 4), got {q.shape}.")
    qc = as_unit_quat(q_cmd, "q_cmd")
    if qc.ndim == 1:
        qc = qc[None]
    if qc.ndim != 2 or qc.shape[0] not in (1, q.shape[0]):
        raise ValidationError(f"Expected `q_cmd` to have shape (4,) or ({q.shape[0]}, 4), got {qc.shape}.")
    diff = quat_to_euler321(q) - quat_to_euler321(qc)[:, None, :]
    # the angles lie in (-π, π] (θ in [-π/2, π/2]): their difference in (-2π, 2π) is at most one turn away
    turns = np.ceil((diff - np.pi) / (2.0 * np.pi))  # 0 inside (-π, π], 1 above π, -1 at -π and below
    return diff - (2.0 * np.pi) * turns


def closed_loop_summary(
    q: ArrayLike,
    torque: ArrayLike,
    time: ArrayLike,
    q_cmd: ArrayLike,
    *,
    tol: float = 0.01,
    band_deg: float = SETTLING_BAND_DEG,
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
        Relative settling band (default 1 %, the paper's).
    band_deg : float, keyword-only
        Absolute settling band, degrees (default :data:`SETTLING_BAND_DEG`).

    Returns
    -------
    dict of numpy.ndarray
        ``fuel_Nms`` (B, 3), ``settling_time_s`` (B, 3, relative band), ``settling_band_s``
        (B, 3, absolute band), ``fuel_to_settle_Nms`` (B, 3, fuel until the slowest angle
        settles in the absolute band; the whole horizon if it does not), ``peak_torque_Nm``
        (B, 3), ``overshoot`` (B, 3, fraction), ``final_error_deg`` (B, 3),
        ``total_variation_Nm`` (B, 3); the angle metrics are per 3-2-1 Euler angle (φ, θ, ψ).
    """
    t = as_array(time, "time")
    err = euler_error(q, q_cmd)
    dt = float(t[1] - t[0])
    in_band = settling_time(err, t, band=np.deg2rad(positive_float(band_deg, "band_deg")))
    return {
        "fuel_Nms": fuel(torque, dt),
        "fuel_to_settle_Nms": fuel_until(torque, dt, in_band.max(axis=1)),
        "peak_torque_Nm": peak_torque(torque),
        "settling_time_s": settling_time(err, t, tol=tol),
        "settling_band_s": in_band,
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
