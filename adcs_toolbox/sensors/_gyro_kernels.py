"""The rate gyro's per-step kernels (Farrenkopf's model), in the form of :mod:`adcs_toolbox.sensors._kernels`.

Per-run kernels (``gyro_*_row``, inlined into their callers) on one run's (3,) rows, the
loops over the runs the block's Python methods call (``gyro_*_rows``), and adapters in
the compiled engine's convention (``gyro_*_step``, see
:class:`adcs_toolbox.sim.block.CompiledStep`). The white noise and the random-walk
increments are drawn by the block and passed in; the sums are formed in the order of the
model's equations, ``(ω + β) + n_v`` and ``(β + Δβ) + σ_u √Δt n_u``, so that both engines
give the same bits. The textbook forms are in ``tests/reference/sensors.py``.
"""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core._kernels import kernel, row_kernel

__all__ = [
    "gyro_output_row",
    "gyro_output_rows",
    "gyro_update_row",
    "gyro_update_rows",
    "gyro_output_step",
    "gyro_update_step",
]


@row_kernel
def gyro_output_row(omega, bias, noise, noisy, omega_meas) -> None:
    """:func:`gyro_output_rows` of one run, on its (3,) rows."""
    for i in range(3):
        w = omega[i] + bias[i]
        if noisy:
            w = w + noise[i]
        omega_meas[i] = w


@kernel
def gyro_output_rows(
    omega: np.ndarray, bias: np.ndarray, noise: np.ndarray, noisy: bool, omega_meas: np.ndarray
) -> None:
    """The measured rate ``ω_m = ω + β + n_v`` of every run (Farrenkopf's gyro model), added in that order.

    Parameters
    ----------
    omega : numpy.ndarray, shape (B, 3)
        True body rates, rad/s.
    bias : numpy.ndarray, shape (B, 3)
        Gyro biases β, rad/s.
    noise : numpy.ndarray, shape (B, 3) or (1, 3)
        White noise ``n_v`` of this sample, rad/s.
    noisy : bool
        Add the noise (False for a noise-free gyro).
    omega_meas : numpy.ndarray, shape (B, 3)
        Out: ``ω_m``, rad/s.
    """
    for b in range(omega_meas.shape[0]):
        gyro_output_row(omega[b], bias[b], noise[b if noise.shape[0] > 1 else 0], noisy, omega_meas[b])


@row_kernel
def gyro_update_row(t, dt, bias, jump, jump_s, jumps, noise, walks, bias_next) -> None:
    """:func:`gyro_update_rows` of one run, on its (3,) rows."""
    due = jumps and t < jump_s <= t + dt
    for i in range(3):
        v = bias[i]
        if due:
            v = v + jump[i]
        if walks:
            v = v + noise[i]
        bias_next[i] = v


@kernel
def gyro_update_rows(
    t: float,
    dt: float,
    bias: np.ndarray,
    jump: np.ndarray,
    jump_s: float,
    jumps: bool,
    noise: np.ndarray,
    walks: bool,
    bias_next: np.ndarray,
) -> None:
    """The gyro bias one sample later: ``β_{k+1} = β_k (+ Δβ) + σ_u √Δt n_u``, added in that order.

    Parameters
    ----------
    t : float
        Time of this sample, s.
    dt : float
        Sample period Δt, s.
    bias : numpy.ndarray, shape (B, 3)
        The biases β_k, rad/s.
    jump : numpy.ndarray, shape (3,)
        The injected bias step Δβ, rad/s, added once, at the sample whose interval
        ``(t, t + dt]`` holds ``jump_s``.
    jump_s : float
        Time of the bias step, s.
    jumps : bool
        The bias step is non-zero.
    noise : numpy.ndarray, shape (B, 3) or (1, 3)
        This sample's random-walk increments ``σ_u √Δt n_u``, rad/s.
    walks : bool
        Add the increments (False without a random walk).
    bias_next : numpy.ndarray, shape (B, 3)
        Out: β_{k+1}, rad/s.
    """
    for b in range(bias_next.shape[0]):
        gyro_update_row(t, dt, bias[b], jump, jump_s, jumps, noise[b if noise.shape[0] > 1 else 0], walks, bias_next[b])


@kernel
def gyro_output_step(t, x, omega, noisy, jump, jump_s, jumps, walks, noise, omega_meas, gyro_bias) -> None:
    """:func:`gyro_output_row` in the compiled engine's convention (``sim.block.CompiledStep``).

    ``x`` (3,) the run's bias (rad/s); input ``omega`` (3,, rad/s); the parameters of
    :func:`gyro_update_step` (``noisy`` is read here); this sample's ``noise`` (3,, rad/s);
    outputs ``omega_meas`` and ``gyro_bias`` (a copy of ``x``), rad/s; ``t`` (s) unused.
    """
    gyro_output_row(omega, x, noise, noisy, omega_meas)
    for i in range(3):
        gyro_bias[i] = x[i]


@kernel
def gyro_update_step(t, x, omega, noisy, jump, jump_s, jumps, walks, noise, dt, x_next) -> None:
    """:func:`gyro_update_row` in the compiled engine's convention, into ``x_next`` (3,).

    Arguments as :func:`gyro_output_step`; ``noise`` is this sample's random-walk increment
    (rad/s) and ``dt`` the sample period (s).
    """
    gyro_update_row(t, dt, x, jump, jump_s, jumps, noise, walks, x_next)
