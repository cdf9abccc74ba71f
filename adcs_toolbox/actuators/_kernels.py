"""The PWPF modulator's and the thrusters' equations, written once: per-run numba kernels.

Private module of :mod:`adcs_toolbox.actuators`; :class:`~adcs_toolbox.actuators.PWPFModulator`
and :class:`~adcs_toolbox.actuators.Thrusters` call these kernels, and the tests hold them
to the textbook reference in ``tests/reference/pwpf.py``.

State rows, as the blocks' ``StateLayout`` names them:

* PWPF: ``[filter f (3), trigger u (3)]``;
* thrusters: ``[firing sign (3), on_time (3) s]``.

Every run and axis is computed on its own (no fastmath); with ``NUMBA_DISABLE_JIT=1`` the
same source runs as plain Python.
"""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core._kernels import kernel

__all__ = ["pwpf_output", "pwpf_update", "thrusters_output", "thrusters_update"]


@kernel
def sign(value: float) -> float:
    """``numpy.sign`` of one number: -1, 0 or +1, and NaN for NaN."""
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else value)


@kernel
def pwpf_output(x: np.ndarray, u_on: float, u_off: float, cmd: np.ndarray) -> None:
    """Schmitt trigger with hysteresis (Wie 2008, ch. 7; Sidi 1997, ch. 7), into ``cmd`` (B, 3).

    Per axis, from the filter output ``f = x[b, i]`` and the previous trigger output
    ``u⁻ = x[b, 3 + i]``::

        u = sign(f)   if |f| >= U_on      (switch ON, with the sign of f)
        u = 0         if |f| <= U_off     (switch OFF)
        u = u⁻        otherwise           (hysteresis: keep the previous output)
    """
    for b in range(x.shape[0]):
        for i in range(3):
            f = x[b, i]
            if abs(f) >= u_on:
                cmd[b, i] = 1.0 if f > 0.0 else -1.0
            elif abs(f) <= u_off:
                cmd[b, i] = 0.0
            else:
                cmd[b, i] = x[b, 3 + i]


@kernel
def pwpf_update(
    x: np.ndarray,
    torque_cmd: np.ndarray,
    level: np.ndarray,
    cmd: np.ndarray,
    decay: float,
    gain: float,
    out: np.ndarray,
) -> None:
    """First-order filter ``K_m / (T_m s + 1)`` on ``r - u``, one zero-order-hold step, into ``out`` (B, 6).

    ``f⁺ = a f + (1 - a) K_m (r - u)`` with ``a = exp(-dt / T_m)`` (``decay``) and
    ``(1 - a) K_m`` (``gain``): the exact discretisation of ``T_m df/dt = K_m (r - u) - f``
    (Wie 2008, ch. 7) for ``r = M / level`` (``torque_cmd`` N·m over ``level`` (3,) N·m)
    and the trigger output ``u`` (``cmd``) held over the sample. The trigger part of
    ``out`` is ``u``.
    """
    for b in range(x.shape[0]):
        for i in range(3):
            out[b, i] = decay * x[b, i] + gain * (torque_cmd[b, i] / level[i] - cmd[b, i])
            out[b, 3 + i] = cmd[b, i]


@kernel
def thrusters_output(
    x: np.ndarray,
    thruster_cmd: np.ndarray,
    stuck_off: np.ndarray,
    min_on_s: float,
    level: np.ndarray,
    torque: np.ndarray,
) -> None:
    """Body torque of ON/OFF thruster pairs, into ``torque`` (B, 3), N·m.

    Per axis: ``M = s level`` with ``s = sign(cmd)``, except that a firing shorter than
    the minimum ON time ``min_on_s`` (s) keeps its sign (the minimum impulse bit), and a
    thruster stuck off (``stuck_off``, (1, 3) or (B, 3)) gives 0.
    """
    per_run = stuck_off.shape[0] > 1
    for b in range(x.shape[0]):
        for i in range(3):
            firing = x[b, i]
            if firing != 0.0 and x[b, 3 + i] < min_on_s:
                s = firing
            else:
                s = sign(thruster_cmd[b, i])  # 0 and NaN pass through
            if stuck_off[b if per_run else 0, i]:
                s = 0.0
            torque[b, i] = s * level[i]


@kernel
def thrusters_update(x: np.ndarray, torque: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Firing sign of this sample's ``torque`` (B, 3) and how long it has been on, s, into ``out`` (B, 6).

    The ON time grows by ``dt`` (s) while the sign stays the same and non-zero, restarts at
    ``dt`` when a firing starts or reverses, and is 0 when off.
    """
    for b in range(x.shape[0]):
        for i in range(3):
            s = sign(torque[b, i])
            out[b, i] = s
            if s != 0.0 and s == x[b, i]:
                out[b, 3 + i] = x[b, 3 + i] + dt
            elif s != 0.0:
                out[b, 3 + i] = dt
            else:
                out[b, 3 + i] = 0.0
