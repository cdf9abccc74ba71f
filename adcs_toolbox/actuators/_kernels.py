"""Compiled per-run PWPF and thruster kernels; the numpy references are the blocks' own methods."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core.compiled import kernel

__all__ = ["pwpf_output", "pwpf_update", "thrusters_output", "thrusters_update"]


@kernel
def pwpf_output(x: np.ndarray, u_on: float, u_off: float, cmd: np.ndarray) -> None:
    """Schmitt trigger of ``PWPFModulator.output``: filter ``x[:, :3]``, previous trigger ``x[:, 3:]``."""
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
    """Filter step of ``PWPFModulator.update``: ``f⁺ = a f + ((1 - a) K_m) (r - u)``, ``r = M / level``."""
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
    """``Thrusters.output``: the commanded sign, held while a firing is shorter than the minimum."""
    per_run = stuck_off.shape[0] > 1
    for b in range(x.shape[0]):
        for i in range(3):
            firing = x[b, i]
            if firing != 0.0 and x[b, 3 + i] < min_on_s:
                sign = firing
            else:
                c = thruster_cmd[b, i]
                sign = 1.0 if c > 0.0 else (-1.0 if c < 0.0 else c)  # np.sign: 0 and NaN pass through
            if stuck_off[b if per_run else 0, i]:
                sign = 0.0
            torque[b, i] = sign * level[i]


@kernel
def thrusters_update(x: np.ndarray, torque: np.ndarray, dt: float, out: np.ndarray) -> None:
    """``Thrusters.update``: firing sign and how long it has been on, s."""
    for b in range(x.shape[0]):
        for i in range(3):
            m = torque[b, i]
            sign = 1.0 if m > 0.0 else (-1.0 if m < 0.0 else m)
            out[b, i] = sign
            if sign != 0.0 and sign == x[b, i]:
                out[b, 3 + i] = x[b, 3 + i] + dt
            elif sign != 0.0:
                out[b, 3 + i] = dt
            else:
                out[b, 3 + i] = 0.0
