"""Linear analysis of the quaternion PID loop with python-control.

Per axis, near the commanded attitude, ``θ ≈ 2 q_e`` and the plant is the double
integrator ``I θ'' = M``, so from torque to the error-quaternion component
``P(s) = 1 / (2 I s²)``. With ``ω = 2 dq_e/dt`` the law
``M = -(K_p q_e + K_d ω + K_q ∫q_e + K_ω ∫ω)`` is ``-C(s) q_e`` with
``C(s) = K_p + 2 K_d s + K_q / s + 2 K_ω``: the ``K_ω ∫ω = 2 K_ω q_e`` term adds to the
proportional gain.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.validation import as_array, positive_float
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = [
    "axis_plant",
    "axis_controller",
    "loop_transfer",
    "closed_loop",
    "loop_analysis",
    "lqr_gains",
    "pole_placement_gains",
]


def _axis(axis: int) -> int:
    if axis not in (0, 1, 2):
        raise ValidationError(f"Expected `axis` in (0, 1, 2), got {axis!r}.")
    return axis


def _moment(inertia, axis: int) -> float:
    moments = as_array(inertia, "inertia", tail=(3,))
    return positive_float(float(moments[_axis(axis)]), "inertia")


def axis_plant(inertia: ArrayLike, axis: int) -> control.TransferFunction:
    """``P(s) = 1 / (2 I s²)``: torque (N·m) to error-quaternion component, one axis.

    Parameters
    ----------
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    control.TransferFunction
        Input ``M`` (N·m), output ``q_e`` (dimensionless).
    """
    return control.tf([1.0], [2.0 * _moment(inertia, axis), 0.0, 0.0], inputs="M", outputs="q_e")


def axis_controller(gains: PIDGains, axis: int) -> control.TransferFunction:
    """``C(s) = K_p + 2 K_ω + 2 K_d s + K_q / s`` on one axis (acting on ``q_e``, negative feedback).

    Parameters
    ----------
    gains : PIDGains
        The PID's gains.
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    control.TransferFunction
        Input ``q_e``, output ``M`` (N·m).
    """
    if not isinstance(gains, PIDGains):
        raise InputTypeError(f"Expected `gains` to be PIDGains, got {type(gains).__name__}.")
    a = _axis(axis)
    kp, kd, kq, kw = gains.kp[a], gains.kd[a], gains.kq[a], gains.kw[a]
    if kq == 0.0:  # no integrator: keep the realisation minimal (no pole-zero pair at 0)
        return control.tf([2.0 * kd, kp + 2.0 * kw], [1.0], inputs="q_e", outputs="M")
    return control.tf([2.0 * kd, kp + 2.0 * kw, kq], [1.0, 0.0], inputs="q_e", outputs="M")


def loop_transfer(gains: PIDGains, inertia: ArrayLike, axis: int) -> control.TransferFunction:
    """Open loop ``L(s) = C(s) P(s)`` of one axis.

    Parameters
    ----------
    gains : PIDGains
        The PID's gains.
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    control.TransferFunction
    """
    return control.series(axis_plant(inertia, axis), axis_controller(gains, axis))


def closed_loop(gains: PIDGains, inertia: ArrayLike, axis: int) -> control.TransferFunction:
    """``T(s) = L / (1 + L)``: commanded to actual error-quaternion component, one axis.

    Parameters
    ----------
    gains : PIDGains
        The PID's gains.
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    control.TransferFunction
    """
    return control.feedback(loop_transfer(gains, inertia, axis), 1)


def loop_analysis(gains: PIDGains, inertia: ArrayLike, axis: int) -> dict:
    """Margins, bandwidth, closed-loop poles and step response figures of one axis.

    Parameters
    ----------
    gains : PIDGains
        The PID's gains.
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    dict
        ``gain_margin`` (ratio, inf if none), ``phase_margin_deg``, ``crossover_radps`` (gain
        crossover),
        ``bandwidth_radps`` (closed loop, -3 dB), ``poles`` (complex array),
        ``natural_frequency_radps`` and ``damping`` of the dominant pair, and
        ``step_info`` (python-control's dict: rise, settling time, overshoot in %).
    """
    loop = loop_transfer(gains, inertia, axis)
    gm, pm, _, _, wc, _ = control.stability_margins(loop)
    cl = closed_loop(gains, inertia, axis)
    poles = control.poles(cl)
    wn, zeta, _ = control.damp(cl, doprint=False)
    dominant = int(np.argmin(np.abs(poles.real)))
    return {
        "gain_margin": float(gm),
        "phase_margin_deg": float(pm),
        "crossover_radps": float(wc),
        "bandwidth_radps": float(control.bandwidth(cl)),
        "poles": poles,
        "natural_frequency_radps": float(wn[dominant]),
        "damping": float(zeta[dominant]),
        "step_info": control.step_info(cl),
    }


def pole_placement_gains(inertia: ArrayLike, omega_n: float, zeta: float) -> PIDGains:
    """PD gains that place every linearised axis at ``ω_n`` (rad/s) and damping ``ζ``.

    From ``2 I s² + 2 K_d s + K_p = 0``: ``K_p = 2 I ω_n²``, ``K_d = 2 ζ ω_n I``; computed
    with :func:`control.place` on the axis state-space model ``[q_e, ω]`` and checked
    against that closed form by the tests.

    Parameters
    ----------
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    omega_n : float
        Natural frequency, rad/s.
    zeta : float
        Damping ratio.

    Returns
    -------
    PIDGains
        ``K_p`` (N·m), ``K_d`` (N·m·s); integral gains zero.
    """
    moments = as_array(inertia, "inertia", tail=(3,))
    omega_n = positive_float(omega_n, "omega_n")
    zeta = positive_float(zeta, "zeta")
    kp, kd = np.zeros(3), np.zeros(3)
    root = np.sqrt(complex(zeta**2 - 1.0))
    poles = omega_n * np.array([-zeta + root, -zeta - root])
    if abs(root.imag) < 1e-12 and abs(root.real) < 1e-12:  # critical damping: place needs distinct poles
        poles = omega_n * np.array([-1.0 + 1e-6, -1.0 - 1e-6])
    for i, inertia_i in enumerate(moments):
        a = np.array([[0.0, 0.5], [0.0, 0.0]])
        b = np.array([[0.0], [1.0 / inertia_i]])
        k = control.place(a, b, poles)
        kp[i], kd[i] = k[0, 0], k[0, 1]
    return PIDGains(kp=kp, kd=kd)


def lqr_gains(inertia: ArrayLike, *, q_weight: float = 1.0, w_weight: float = 1.0, r_weight: float = 1.0) -> PIDGains:
    """PD gains of the per-axis LQR on ``[q_e, ω]`` (:func:`control.lqr`).

    Minimises ``∫ (q_weight q_e² + w_weight ω² + r_weight M²) dt`` on each linearised axis.

    Parameters
    ----------
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    q_weight : float, keyword-only
        Weight on ``q_e²`` (dimensionless error).
    w_weight : float, keyword-only
        Weight on ``ω²``, per (rad/s)².
    r_weight : float, keyword-only
        Weight on ``M²``, per (N·m)².

    Returns
    -------
    PIDGains
        ``K_p``, ``K_d`` (integral gains zero).
    """
    moments = as_array(inertia, "inertia", tail=(3,))
    kp, kd = np.zeros(3), np.zeros(3)
    for i, inertia_i in enumerate(moments):
        a = np.array([[0.0, 0.5], [0.0, 0.0]])
        b = np.array([[0.0], [1.0 / inertia_i]])
        k, _, _ = control.lqr(
            a,
            b,
            np.diag([positive_float(q_weight, "q_weight"), positive_float(w_weight, "w_weight")]),
            np.array([[positive_float(r_weight, "r_weight")]]),
        )
        kp[i], kd[i] = k[0, 0], k[0, 1]
    return PIDGains(kp=kp, kd=kd)
