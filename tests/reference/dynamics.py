"""Rigid-body attitude dynamics as printed, one run at a time (the reference of ``dynamics._kernels``).

Wie, *Space Vehicle Dynamics and Control* (2nd ed., 2008), ch. 6 (Euler's rotational
equations of motion) and ch. 5 (quaternion kinematics); Markley & Crassidis, *Fundamentals
of Spacecraft Attitude Determination and Control* (2014), ch. 3 (the same two equations,
scalar-last quaternions); the source paper's Eqs. 1 and 3:

    I dω/dt = M - ω × (I ω)                    (Euler's equations, Eq. 1)
    dq/dt   = ½ Ω(ω) q                          (kinematics, Eq. 3)

with ``q = [q1, q2, q3, q4]`` scalar last, the attitude of the body relative to the
inertial frame, ``ω`` the body rate (rad/s, body axes) and ``M`` the body torque (N·m).
Integrated by the classical fourth-order Runge-Kutta method (Press et al., *Numerical
Recipes*, 3rd ed., 2007, Sec. 17.1) with the torque held over the step, then the
quaternion renormalised.

Torque-free closed form used as an independent truth: an axisymmetric body
``I = diag(I_t, I_t, I_3)`` spins at constant ``ω3`` while its transverse rate turns at
``λ = (I_3 - I_t) / I_t ω3``: ``ω1 + i ω2 = (ω1(0) + i ω2(0)) e^{iλt}`` (Wie 2008, ch. 6, torque-free motion).
"""

from __future__ import annotations

import math

import numpy as np

from reference.attitude import cross, omega_matrix


def euler_equations(inertia, omega, torque) -> np.ndarray:
    """``dω/dt = I⁻¹ (M - ω × I ω)`` (rad/s²) for ``I`` (3, 3) kg·m², ``ω`` rad/s, ``M`` N·m."""
    inertia = np.asarray(inertia, float)
    omega = np.asarray(omega, float)
    return np.linalg.solve(inertia, np.asarray(torque, float) - cross(omega, inertia @ omega))


def kinematics(q, omega) -> np.ndarray:
    """``dq/dt = ½ Ω(ω) q`` (1/s) for a scalar-last quaternion ``q`` and body rate ``ω`` rad/s."""
    return 0.5 * omega_matrix(omega) @ np.asarray(q, float)


def state_derivative(x, inertia, torque) -> np.ndarray:
    """``d[q, ω]/dt`` of one state ``x = [q1, q2, q3, q4, ω1, ω2, ω3]``."""
    x = np.asarray(x, float)
    return np.concatenate((kinematics(x[:4], x[4:]), euler_equations(inertia, x[4:], torque)))


def rk4(f, x, h: float) -> np.ndarray:
    """One classical Runge-Kutta step of ``h`` seconds of ``dx/dt = f(x)``."""
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def step(x, inertia, torque, h: float) -> np.ndarray:
    """One engine step of the rigid body: RK4 with ``M`` held, then ``q / |q|``."""
    x_next = rk4(lambda s: state_derivative(s, inertia, torque), np.asarray(x, float), h)
    x_next[:4] /= math.sqrt(x_next[:4] @ x_next[:4])
    return x_next


def angular_momentum(inertia, omega) -> np.ndarray:
    """Body-frame angular momentum ``H = I ω`` (N·m·s)."""
    return np.asarray(inertia, float) @ np.asarray(omega, float)


def kinetic_energy(inertia, omega) -> float:
    """Rotational kinetic energy ``T = ½ ωᵀ I ω`` (J)."""
    omega = np.asarray(omega, float)
    return 0.5 * float(omega @ angular_momentum(inertia, omega))


def axisymmetric_rates(transverse_inertia: float, axial_inertia: float, omega0, t) -> np.ndarray:
    """Torque-free rates ``(len(t), 3)`` of an axisymmetric body, rad/s (closed form above)."""
    w1, w2, w3 = np.asarray(omega0, float)
    lam = (axial_inertia - transverse_inertia) / transverse_inertia * w3
    turn = (w1 + 1j * w2) * np.exp(1j * lam * np.asarray(t, float))
    return np.column_stack((turn.real, turn.imag, np.full(turn.shape, w3)))
