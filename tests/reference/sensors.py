"""Textbook sensor models, one run at a time (the reference of ``sensors._kernels``).

Every vector sensor measures ``v_B = C(q) v_I + noise``: the inertial vector in body axes
plus an error (Markley & Crassidis 2014, ch. 4, attitude sensors; Wie 2008, ch. 5 for
``C(q)``). Here ``C(q)`` is written in its vector form (Markley & Crassidis, ch. 2)::

    C(q) = (q4² - |q_v|²) I3 - 2 q4 [q_v×] + 2 q_v q_vᵀ

which is not the expanded matrix the kernels use, so the two check each other.
"""

from __future__ import annotations

import math

import numpy as np


def skew(v) -> np.ndarray:
    """``[v×]``, with ``[v×] w = v × w``."""
    v1, v2, v3 = v
    return np.array([[0.0, -v3, v2], [v3, 0.0, -v1], [-v2, v1, 0.0]])


def attitude_matrix(q) -> np.ndarray:
    """``C(q)``, inertial to body, from the vector form above."""
    q = np.asarray(q, float)
    qv, q4 = q[:3], q[3]
    return (q4 * q4 - qv @ qv) * np.eye(3) - 2.0 * q4 * skew(qv) + 2.0 * np.outer(qv, qv)


def magnetometer(q, field_inertial, bias, noise, kept=True):
    """Magnetometer sample: ``B_B = C(q) B_I + b + n`` (the paper's Eq. 4) and ``B_B / |B_B|`` (Eq. 6).

    Parameters: attitude ``q``, field ``B_I`` (nT), bias ``b`` (nT), this sample's noise
    ``n`` (nT), and whether the sample was kept (a dropped sample reads zero, invalid).
    Returns ``(reading (nT), direction, valid)``.
    """
    if not kept:
        return np.zeros(3), np.zeros(3), 0.0
    reading = (
        attitude_matrix(q) @ np.asarray(field_inertial, float) + np.asarray(bias, float) + np.asarray(noise, float)
    )
    return reading, reading / math.sqrt(reading @ reading), 1.0


def tilted(s, noise) -> np.ndarray:
    """A unit vector ``s`` rotated by a small random angle: ``(s + n⊥) / |s + n⊥|``, ``n⊥ = (I - s sᵀ) n``.

    For ``n`` normal with σ per axis, ``n⊥`` is an isotropic normal in the plane normal to
    ``s``: the tangent of the error angle is Rayleigh(σ) distributed.
    """
    s = np.asarray(s, float)
    t = s + (np.eye(3) - np.outer(s, s)) @ np.asarray(noise, float)
    return t / math.sqrt(t @ t)


def sun_sensor(q, sun_inertial, noise, *, eclipse=False, boresight=(0.0, 0.0, 1.0), fov_deg=180.0, kept=True):
    """Sun-sensor sample: ``u_B = C(q) u_I`` tilted by the noise (the paper's Eq. 8).

    Valid outside the Earth's shadow, when kept, and inside the field of view: the angle
    between ``u_B`` and the boresight at most ``fov_deg``. An invalid sample reads zero.
    Returns ``(reading, valid)``.
    """
    s = tilted(attitude_matrix(q) @ np.asarray(sun_inertial, float), noise)
    axis = np.asarray(boresight, float) / np.linalg.norm(boresight)
    in_view = fov_deg >= 180.0 or math.degrees(math.acos(min(1.0, max(-1.0, s @ axis)))) <= fov_deg
    valid = kept and not eclipse and in_view
    return (s, 1.0) if valid else (np.zeros(3), 0.0)


def gyro(omega, bias, noise) -> np.ndarray:
    """Rate-gyro reading ``ω_m = ω + β + η_v`` (Farrenkopf 1978; Markley & Crassidis 2014, gyro model)."""
    return np.asarray(omega, float) + np.asarray(bias, float) + np.asarray(noise, float)


def gyro_bias_step(bias, walk, dt, draw) -> np.ndarray:
    """Bias random walk over one sample: ``β_{k+1} = β_k + σ_u √Δt n_u``, ``n_u`` standard normal."""
    return np.asarray(bias, float) + walk * math.sqrt(dt) * np.asarray(draw, float)
