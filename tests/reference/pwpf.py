"""The PWPF modulator as printed, one axis and one sample at a time (the reference of ``actuators._kernels``).

Wie, *Space Vehicle Dynamics and Control* (2nd ed., 2008), ch. 7 (pulse-width
pulse-frequency modulation); Sidi, *Spacecraft Dynamics and Control* (Cambridge, 1997),
ch. 7 (reaction thruster control, the PWPF modulator); Krøvel, *Optimal Tuning of PWPF
Modulator for Attitude Control* (NTNU, 2005). The modulator is a first-order lag on the
error between the input and its own output, closed by a Schmitt trigger:

    T_m df/dt = K_m (r - u) - f                          (filter K_m / (T_m s + 1))
    u = +1 or -1 (sign of f)   when |f| >= U_on         (Schmitt trigger: ON)
    u = 0                      when |f| <= U_off        (OFF)
    u unchanged                otherwise                 (hysteresis)

Sampled every ``dt`` with ``r - u`` held over the sample, the filter's exact solution is
``f(t + dt) = e^{-dt/T_m} f(t) + (1 - e^{-dt/T_m}) K_m (r - u)``.

For a constant ``r`` between the dead zone ``U_on / K_m`` and the saturation
``1 + U_off / K_m`` the output is a periodic pulse train: ``f`` climbs from ``U_off`` to
``U_on`` towards ``K_m r`` while off and falls back towards ``K_m (r - 1)`` while on, so

    T_off = T_m ln((K_m r - U_off) / (K_m r - U_on))
    T_on  = T_m ln((U_on - K_m (r - 1)) / (U_off - K_m (r - 1)))

(the first-order step response solved for the time between the two thresholds).
"""

from __future__ import annotations

import math


def schmitt_trigger(f: float, previous: float, u_on: float, u_off: float) -> float:
    """Trigger output ``u`` (-1, 0 or +1) for the filter output ``f`` and the previous ``u``."""
    if abs(f) >= u_on:
        return math.copysign(1.0, f)
    if abs(f) <= u_off:
        return 0.0
    return previous


def filter_step(f: float, r: float, u: float, k_m: float, t_m: float, dt: float) -> float:
    """Filter output ``dt`` seconds later, ``r - u`` held: the exact solution of the lag."""
    a = math.exp(-dt / t_m)
    return a * f + (1.0 - a) * k_m * (r - u)


def modulate(r, k_m: float, t_m: float, u_on: float, u_off: float, dt: float) -> list:
    """Trigger outputs of one axis for the inputs ``r[k]`` at samples ``k dt``, from rest."""
    f, u, out = 0.0, 0.0, []
    for r_k in r:
        u = schmitt_trigger(f, u, u_on, u_off)
        out.append(u)
        f = filter_step(f, r_k, u, k_m, t_m, dt)
    return out


def off_time(r: float, k_m: float, t_m: float, u_on: float, u_off: float) -> float:
    """Time the filter needs to climb from ``U_off`` to ``U_on`` with the thruster off, s."""
    return t_m * math.log((k_m * r - u_off) / (k_m * r - u_on))


def on_time(r: float, k_m: float, t_m: float, u_on: float, u_off: float) -> float:
    """Time the filter needs to fall from ``U_on`` to ``U_off`` with the thruster on, s."""
    low = k_m * (r - 1.0)
    return t_m * math.log((u_on - low) / (u_off - low))


def thrusters(cmd: float, firing: float, on_s: float, min_on_s: float, level: float, stuck: bool, dt: float):
    """One sample of one ON/OFF thruster pair: ``(torque N·m, firing, on time s)`` after it.

    The commanded sign, except that a firing shorter than the minimum ON time goes on
    (the minimum impulse bit); a thruster stuck off gives no torque.
    """
    cmd = float(cmd)
    s = firing if firing != 0.0 and on_s < min_on_s else float((cmd > 0) - (cmd < 0))
    s = 0.0 if stuck else s
    torque = s * level
    if s == 0.0:
        return torque, 0.0, 0.0
    return torque, s, on_s + dt if s == firing else dt
