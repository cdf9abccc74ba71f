"""Compiled RK4 step of the rigid body per run; the numpy reference is ``RigidBody``'s derivative and ``rk4_step``."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["rigid_body_rk4"]


@kernel
def _derivative(x, inertia, inverse, accel, dx):
    """``dx = [½ Ω(ω) q, I⁻¹M - I⁻¹(ω × I ω)]`` for one run's state ``x`` (7,)."""
    q1, q2, q3, q4, w1, w2, w3 = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    dx[0] = 0.5 * (w3 * q2 - w2 * q3 + w1 * q4)
    dx[1] = 0.5 * (-w3 * q1 + w1 * q3 + w2 * q4)
    dx[2] = 0.5 * (w2 * q1 - w1 * q2 + w3 * q4)
    dx[3] = 0.5 * (-w1 * q1 - w2 * q2 - w3 * q3)
    h1 = inertia[0, 0] * w1 + inertia[0, 1] * w2 + inertia[0, 2] * w3
    h2 = inertia[1, 0] * w1 + inertia[1, 1] * w2 + inertia[1, 2] * w3
    h3 = inertia[2, 0] * w1 + inertia[2, 1] * w2 + inertia[2, 2] * w3
    c1, c2, c3 = w2 * h3 - w3 * h2, w3 * h1 - w1 * h3, w1 * h2 - w2 * h1
    for i in range(3):
        dx[4 + i] = accel[i] - (inverse[i, 0] * c1 + inverse[i, 1] * c2 + inverse[i, 2] * c3)


@kernel
def rigid_body_rk4(
    x: np.ndarray, torque: np.ndarray, inertia: np.ndarray, inverse: np.ndarray, h: float, out: np.ndarray
) -> None:
    """One classical RK4 step of ``h`` seconds of every run, torques ``(B, 3)`` held; into ``out`` (B, 7).

    ``inertia`` and ``inverse`` are ``(1, 3, 3)`` (one body) or ``(B, 3, 3)`` (per run).
    The stages combine as ``rk4_step`` does: ``x + h/6 (2 (k2 + k3) + k1 + k4)``.
    """
    per_run = inertia.shape[0] > 1
    accel = np.empty(3)
    k1, k2, k3, k4, stage = np.empty(7), np.empty(7), np.empty(7), np.empty(7), np.empty(7)
    half, sixth = 0.5 * h, h / 6.0
    for b in range(x.shape[0]):
        n = b if per_run else 0
        for i in range(3):
            accel[i] = (
                inverse[n, i, 0] * torque[b, 0] + inverse[n, i, 1] * torque[b, 1] + inverse[n, i, 2] * torque[b, 2]
            )
        _derivative(x[b], inertia[n], inverse[n], accel, k1)
        for i in range(7):
            stage[i] = x[b, i] + half * k1[i]
        _derivative(stage, inertia[n], inverse[n], accel, k2)
        for i in range(7):
            stage[i] = x[b, i] + half * k2[i]
        _derivative(stage, inertia[n], inverse[n], accel, k3)
        for i in range(7):
            stage[i] = x[b, i] + h * k3[i]
        _derivative(stage, inertia[n], inverse[n], accel, k4)
        for i in range(7):
            out[b, i] = ((k2[i] + k3[i]) * 2.0 + k1[i] + k4[i]) * sixth + x[b, i]
