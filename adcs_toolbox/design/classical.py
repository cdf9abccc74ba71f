"""The best feasible classical PD: pole placement or LQR, pushed to the torque limit.

This is the baseline the casadi-tuned PID must beat (with the same care): for each
damping ratio, the largest natural frequency whose PD respects ``|M_c| <= M_c,max`` on
every given initial condition (bisection; higher bandwidth lowers Eq. 11 until the limit
binds), and LQR gains scaled down until they respect the limit; the design with the
lowest Eq. 11 cost wins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.design.cost import closed_loop_cost
from adcs_toolbox.design.linear import lqr_gains, pole_placement_gains

__all__ = ["ClassicalDesign", "best_classical_design"]


@dataclass(frozen=True)
class ClassicalDesign:
    """A classical design and its measured cost.

    Attributes
    ----------
    gains : PIDGains
        PD gains.
    method : str
        ``"pole placement (ω_n=…, ζ=…)"`` or ``"LQR × scale"``.
    cost : float
        Mean Eq. 11 cost over the initial conditions (engine), rad·s + s.
    peak_torque_nm : float
        Largest commanded ``|M_c|`` over runs, axes and time, N·m.
    """

    gains: PIDGains
    method: str
    cost: float
    peak_torque_nm: float


def best_classical_design(
    inertia: ArrayLike,
    q_cmd: ArrayLike,
    q0: ArrayLike,
    omega0: ArrayLike,
    torque_max: float,
    *,
    t_final: float = 20.0,
    dt: float = 0.01,
    zetas: tuple = (0.7, 0.9, 1.1),
    bisections: int = 7,
) -> ClassicalDesign:
    """Search pole-placement and LQR PD designs for the lowest feasible Eq. 11 cost.

    Parameters
    ----------
    inertia : array_like, shape (3,)
        Principal moments, kg·m².
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last).
    q0, omega0 : array_like, shape (n, 4) and (n, 3)
        Initial attitudes and rates (rad/s) the designs must respect the limit on.
    torque_max : float
        ``M_c,max`` per axis, N·m.
    t_final, dt : float, keyword-only
        Horizon and step, s.
    zetas : sequence of float, keyword-only
        Damping ratios tried for pole placement.
    bisections : int, keyword-only
        Bisection steps on the natural frequency (LQR scale: two more).

    Returns
    -------
    ClassicalDesign
        The design with the lowest mean Eq. 11 cost (rad·s + s) among the feasible ones.
    """
    moments = np.asarray(inertia, dtype=float)

    def measure(gains):
        c = closed_loop_cost(gains, moments, q_cmd, q0, omega0, torque_max, t_final=t_final, dt=dt)
        return c["J_mean"], float(c["peak_torque_nm"].max()), c["feasible"]

    def largest_feasible(make, lo, hi, steps, geometric):
        """Bisection on a design parameter: the largest value whose design respects the limit."""
        best = None
        for _ in range(steps):
            mid = np.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
            gains = make(mid)
            cost, peak, ok = measure(gains)
            if ok:
                best, lo = (gains, cost, peak, mid), mid
            else:
                hi = mid
        return best

    candidates = []
    for zeta in zetas:
        best = largest_feasible(
            lambda wn, zeta=zeta: pole_placement_gains(moments, wn, zeta), 0.02, 3.0, bisections, True
        )
        if best is not None:
            gains, cost, peak, wn = best
            candidates.append(ClassicalDesign(gains, f"pole placement (ω_n={wn:.3f} rad/s, ζ={zeta})", cost, peak))
    base = lqr_gains(moments, q_weight=1.0, w_weight=1.0, r_weight=1.0)
    best = largest_feasible(lambda k: PIDGains(kp=k * base.kp, kd=k * base.kd), 0.0, 4.0, bisections + 2, False)
    if best is not None:
        gains, cost, peak, k = best
        candidates.append(ClassicalDesign(gains, f"LQR (Q = I, R = 1) x {k:.3f}", cost, peak))
    return min(candidates, key=lambda c: c.cost)
