"""The PWPF modulator's and the thrusters' equations, written once: per-run numba kernels.

Private module of :mod:`adcs_toolbox.actuators`; :class:`~adcs_toolbox.actuators.PWPFModulator`
and :class:`~adcs_toolbox.actuators.Thrusters` call these kernels, and the tests hold them
to the textbook reference in ``tests/reference/pwpf.py``.

State rows, as the blocks' ``StateLayout`` names them:

* PWPF: ``[filter f (3), trigger u (3)]``;
* thrusters: ``[firing sign (3), on_time (3) s]``.

One source per equation: each ``*_row`` kernel is one run's step; the batched kernels the
blocks' Python methods call (``pwpf_output``, ``pwpf_update``, ``thrusters_output``,
``thrusters_update``) loop over it, and the ``*_step`` kernels adapt it to the compiled
engine's convention (``sim.block.CompiledStep``). Every run and axis is computed on its own
(no fastmath); with ``NUMBA_DISABLE_JIT=1`` the same source runs as plain Python.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import kernel, row_kernel

__all__ = [
    "pwpf_gains",
    "pwpf_output_row",
    "pwpf_output",
    "pwpf_update_row",
    "pwpf_update",
    "pwpf_output_step",
    "pwpf_update_step",
    "thrusters_output_row",
    "thrusters_output",
    "thrusters_update_row",
    "thrusters_update",
    "thrusters_output_step",
    "thrusters_update_step",
]


@kernel
def sign(value: float) -> float:
    """``numpy.sign`` of one number: -1, 0 or +1, and NaN for NaN."""
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else value)


# --------------------------------------------------------------------------------------
# PWPF modulator
# --------------------------------------------------------------------------------------


@kernel
def pwpf_gains(dt: float, t_m_s: float, k_m: float) -> tuple:
    """``(a, (1 - a) K_m)`` with ``a = exp(-dt / T_m)``: the filter's exact ZOH discretisation.

    ``dt`` the sample period (s), ``t_m_s`` the time constant ``T_m`` (s), ``k_m`` the gain
    ``K_m``; see :func:`pwpf_update`. (The exponential is libm's, in both engines.)
    """
    decay = math.exp(-dt / t_m_s)
    return decay, (1.0 - decay) * k_m


@row_kernel
def pwpf_output_row(x, u_on, u_off, cmd) -> None:
    """:func:`pwpf_output` of one run: state ``x`` (6,), into ``cmd`` (3,)."""
    for i in range(3):
        f = x[i]
        if abs(f) >= u_on:
            cmd[i] = 1.0 if f > 0.0 else -1.0
        elif abs(f) <= u_off:
            cmd[i] = 0.0
        else:
            cmd[i] = x[3 + i]


@kernel
def pwpf_output(x: np.ndarray, u_on: float, u_off: float, cmd: np.ndarray) -> None:
    """Schmitt trigger with hysteresis (Wie 2008, ch. 7; Sidi 1997, ch. 7), into ``cmd`` (B, 3).

    Per axis, from the filter output ``f = x[b, i]`` and the previous trigger output
    ``u⁻ = x[b, 3 + i]``::

        u = sign(f)   if |f| >= U_on      (switch ON, with the sign of f)
        u = 0         if |f| <= U_off     (switch OFF)
        u = u⁻        otherwise           (hysteresis: keep the previous output)

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 6)
        State ``[filter (3), trigger (3)]``.
    u_on, u_off : float
        ON and OFF thresholds (dimensionless, ``U_off < U_on``).
    cmd : numpy.ndarray, shape (B, 3)
        Out: -1, 0 or +1 per axis.
    """
    for b in range(x.shape[0]):
        pwpf_output_row(x[b], u_on, u_off, cmd[b])


@row_kernel
def pwpf_update_row(x, torque_cmd, level, cmd, decay, gain, out) -> None:
    """:func:`pwpf_update` of one run: ``x`` (6,), ``torque_cmd``, ``level``, ``cmd`` (3,), into ``out`` (6,).

    ``cmd`` may be ``out[3:6]`` (each axis reads it before writing ``out[3 + i]``, the same value).
    """
    for i in range(3):
        out[i] = decay * x[i] + gain * (torque_cmd[i] / level[i] - cmd[i])
        out[3 + i] = cmd[i]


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
    ``(1 - a) K_m`` (``gain``), both from :func:`pwpf_gains`: the exact discretisation of
    ``T_m df/dt = K_m (r - u) - f`` (Wie 2008, ch. 7) for ``r = M / level`` and the trigger
    output ``u`` (``cmd``) held over the sample. The trigger part of ``out`` is ``u``.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 6)
        State at the sample.
    torque_cmd : numpy.ndarray, shape (B, 3)
        Commanded torque ``M``, N·m.
    level : numpy.ndarray, shape (3,)
        Torque of one firing per axis, N·m.
    cmd : numpy.ndarray, shape (B, 3)
        This sample's trigger output ``u``.
    decay, gain : float
        ``a`` and ``(1 - a) K_m``.
    out : numpy.ndarray, shape (B, 6)
        Out: the state at the next sample.
    """
    for b in range(x.shape[0]):
        pwpf_update_row(x[b], torque_cmd[b], level, cmd[b], decay, gain, out[b])


@kernel
def pwpf_output_step(t, x, torque_cmd, level, u_on, u_off, t_m_s, k_m, thruster_cmd) -> None:
    """:func:`pwpf_output_row` in the compiled engine's convention (``sim.block.CompiledStep``).

    ``x`` (6,) the run's state, input ``torque_cmd`` (3,) N·m (unused: the trigger reads the
    state), parameters ``level`` (3,) N·m, ``u_on``, ``u_off``, ``t_m_s`` (s), ``k_m``; output
    ``thruster_cmd`` (3,); ``t`` (s) unused.
    """
    pwpf_output_row(x, u_on, u_off, thruster_cmd)


@kernel
def pwpf_update_step(t, x, torque_cmd, level, u_on, u_off, t_m_s, k_m, dt, x_next) -> None:
    """:func:`pwpf_update_row` in the compiled engine's convention, into ``x_next`` (6,).

    This sample's trigger output (a function of ``x`` alone: :func:`pwpf_output_row`, the
    same bits as the output) is computed into ``x_next[3:6]``, its place in the next state,
    and the filter advances with :func:`pwpf_gains` of the sample period ``dt`` (s).
    Arguments as :func:`pwpf_output_step`.
    """
    cmd = x_next[3:6]
    pwpf_output_row(x, u_on, u_off, cmd)
    decay, gain = pwpf_gains(dt, t_m_s, k_m)
    pwpf_update_row(x, torque_cmd, level, cmd, decay, gain, x_next)


# --------------------------------------------------------------------------------------
# Thrusters
# --------------------------------------------------------------------------------------


@row_kernel
def thrusters_output_row(x, thruster_cmd, stuck_off, min_on_s, level, torque) -> None:
    """:func:`thrusters_output` of one run: ``x`` (6,), ``thruster_cmd``, ``stuck_off`` (3,), into ``torque`` (3,)."""
    for i in range(3):
        firing = x[i]
        if firing != 0.0 and x[3 + i] < min_on_s:
            s = firing
        else:
            s = sign(thruster_cmd[i])  # 0 and NaN pass through
        if stuck_off[i]:
            s = 0.0
        torque[i] = s * level[i]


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
    thruster stuck off gives 0.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 6)
        State ``[firing sign (3), on_time (3) s]``.
    thruster_cmd : numpy.ndarray, shape (B, 3)
        -1, 0 or +1 per axis.
    stuck_off : numpy.ndarray of bool, shape (1, 3) or (B, 3)
        Thrusters that never fire (for all runs, or per run).
    min_on_s : float
        Minimum ON time, s (less a rounding tolerance).
    level : numpy.ndarray, shape (3,)
        Torque of one firing per axis, N·m.
    torque : numpy.ndarray, shape (B, 3)
        Out: the applied torque, N·m.
    """
    per_run = stuck_off.shape[0] > 1
    for b in range(x.shape[0]):
        thrusters_output_row(x[b], thruster_cmd[b], stuck_off[b if per_run else 0], min_on_s, level, torque[b])


@row_kernel
def thrusters_update_row(x, torque, dt, out) -> None:
    """:func:`thrusters_update` of one run: ``x`` (6,), ``torque`` (3,), into ``out`` (6,).

    ``torque`` may be ``out[0:3]`` (each axis reads it before writing ``out[i]``).
    """
    for i in range(3):
        s = sign(torque[i])
        out[i] = s
        if s != 0.0 and s == x[i]:
            out[3 + i] = x[3 + i] + dt
        elif s != 0.0:
            out[3 + i] = dt
        else:
            out[3 + i] = 0.0


@kernel
def thrusters_update(x: np.ndarray, torque: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Firing sign of this sample's torque and how long it has been on, s, into ``out`` (B, 6).

    The ON time grows by ``dt`` (s) while the sign stays the same and non-zero, restarts at
    ``dt`` when a firing starts or reverses, and is 0 when off.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 6)
        State at the sample.
    torque : numpy.ndarray, shape (B, 3)
        This sample's torque, N·m.
    dt : float
        Sample period, s.
    out : numpy.ndarray, shape (B, 6)
        Out: the state at the next sample.
    """
    for b in range(x.shape[0]):
        thrusters_update_row(x[b], torque[b], dt, out[b])


@kernel
def thrusters_output_step(t, x, thruster_cmd, stuck_off, min_on_s, level, torque) -> None:
    """:func:`thrusters_output_row` in the compiled engine's convention (``sim.block.CompiledStep``).

    ``x`` (6,) the run's state, input ``thruster_cmd`` (3,), parameters ``stuck_off`` (3,)
    bool (the run's row), ``min_on_s`` (s) and ``level`` (3,) N·m; output ``torque`` (3,)
    N·m; ``t`` (s) unused.
    """
    thrusters_output_row(x, thruster_cmd, stuck_off, min_on_s, level, torque)


@kernel
def thrusters_update_step(t, x, thruster_cmd, stuck_off, min_on_s, level, dt, x_next) -> None:
    """:func:`thrusters_update_row` in the compiled engine's convention, into ``x_next`` (6,).

    This sample's torque (:func:`thrusters_output_row` on the same state and command: the
    same bits as the output) is computed into ``x_next[0:3]``, which the update then
    overwrites axis by axis with the firing signs. Arguments as :func:`thrusters_output_step`,
    ``dt`` the sample period (s).
    """
    torque = x_next[0:3]
    thrusters_output_row(x, thruster_cmd, stuck_off, min_on_s, level, torque)
    thrusters_update_row(x, torque, dt, x_next)
