"""Compiled per-run quaternion PID; the numpy reference is ``QuaternionPID``'s own methods."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["pid_law"]


@kernel
def _sign(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)


@kernel
def pid_law(
    q: np.ndarray,
    omega: np.ndarray,
    x: np.ndarray,
    error_matrix: np.ndarray,
    gains: np.ndarray,
    integral: bool,
    torque_max: float,
    dt: float,
    torque: np.ndarray,
    q_error: np.ndarray,
    x_next: np.ndarray,
) -> None:
    """``QuaternionPID`` for every run: the saturated command and error and, if ``dt > 0``, the next state.

    ``error_matrix`` is E(q_cmd) of Eq. 10, ``(1, 4, 4)`` or ``(B, 4, 4)``; ``gains`` the
    rows ``(kp, kd, kq, kw)`` ``(4, 3)``. With ``dt > 0`` the integrators advance by forward
    Euler, frozen on an axis whose command is saturated while their integrand pushes it
    further (conditional anti-windup); ``torque`` then receives the unsaturated command.
    """
    per_run = error_matrix.shape[0] > 1
    e = np.empty(4)
    for b in range(q.shape[0]):
        n = b if per_run else 0
        for i in range(4):
            e[i] = (
                error_matrix[n, i, 0] * q[b, 0]
                + error_matrix[n, i, 1] * q[b, 1]
                + error_matrix[n, i, 2] * q[b, 2]
                + error_matrix[n, i, 3] * q[b, 3]
            )
        flip = e[3] < 0.0
        for i in range(3):
            qe = -e[i] if flip else e[i]
            q_error[b, i] = qe
            m = -gains[0, i] * qe
            m -= gains[1, i] * omega[b, i]
            if integral:
                m -= gains[2, i] * x[b, i]
                m -= gains[3, i] * x[b, 3 + i]
            if dt > 0.0:
                push = -(gains[2, i] * qe + gains[3, i] * omega[b, i])
                freeze = abs(m) >= torque_max and _sign(push) == _sign(m)
                x_next[b, i] = x[b, i] + (0.0 if freeze else qe * dt)
                x_next[b, 3 + i] = x[b, 3 + i] + (0.0 if freeze else omega[b, i] * dt)
                torque[b, i] = m
            else:
                torque[b, i] = max(min(m, torque_max), -torque_max) if m == m else m
