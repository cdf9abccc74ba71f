"""The quaternion-feedback PID law as printed, one run at a time (the reference of ``controllers._kernels``).

Wie, *Space Vehicle Dynamics and Control* (2nd ed., 2008), Sec. 7.3 (quaternion feedback
control), and the source paper's Eqs. 9, 10 and 12 with the sign of Eq. 9 corrected
(``seed/NOTES.md``): the torque opposes the error,

    q_e = q_c* ⊗ q,  taken with q_e4 >= 0 (the shorter rotation)        (Eq. 10)
    M   = -(K_p q_e,v + K_d ω + K_q ∫q_e,v dt + K_ω ∫ω dt)               (Eq. 9)
    M_c = clip(M, -M_max, +M_max) on each axis                            (Eq. 12)

Integrators: forward Euler at the sample period, with conditional integration as the
anti-windup (Åström & Hägglund, *Advanced PID Control*, 2006, Sec. 3.5): on an axis whose
command is saturated, the integration stops while it would drive the command further
into saturation.
"""

from __future__ import annotations

import numpy as np

from reference.attitude import conjugate, multiply


def error_quaternion(q, q_cmd) -> np.ndarray:
    """``q_e = q_c* ⊗ q`` with the sign that makes ``q_e4 >= 0`` (Eq. 10; Wie, Sec. 7.3)."""
    q_e = multiply(conjugate(q_cmd), q)
    return -q_e if q_e[3] < 0 else q_e


def unsaturated_torque(q_e_vector, omega, q_integral, omega_integral, gains) -> np.ndarray:
    """Eq. 9 with negative feedback: ``-(K_p q_e + K_d ω + K_q ∫q_e + K_ω ∫ω)``, N·m."""
    return -(
        gains.kp * np.asarray(q_e_vector)
        + gains.kd * np.asarray(omega)
        + gains.kq * np.asarray(q_integral)
        + gains.kw * np.asarray(omega_integral)
    )


def pid_output(q, omega, q_integral, omega_integral, q_cmd, gains, torque_max):
    """``(M_c, q_e)`` of one run: the saturated command (N·m) and the error vector part."""
    q_e = error_quaternion(q, q_cmd)[:3]
    m = unsaturated_torque(q_e, omega, q_integral, omega_integral, gains)
    return np.clip(m, -torque_max, torque_max), q_e


def pid_update(q, omega, q_integral, omega_integral, q_cmd, gains, torque_max, dt):
    """The integrators ``(∫q_e dt, ∫ω dt)`` of one run one sample of ``dt`` s later."""
    q_e = error_quaternion(q, q_cmd)[:3]
    m = unsaturated_torque(q_e, omega, q_integral, omega_integral, gains)
    q_next, w_next = np.array(q_integral, float), np.array(omega_integral, float)
    for i in range(3):
        integrand_effect = -(gains.kq[i] * q_e[i] + gains.kw[i] * omega[i])  # d M_i / d(integration)
        saturated = abs(m[i]) >= torque_max
        if saturated and np.sign(integrand_effect) == np.sign(m[i]):
            continue  # anti-windup: integration would deepen the saturation
        q_next[i] += q_e[i] * dt
        w_next[i] += omega[i] * dt
    return q_next, w_next
