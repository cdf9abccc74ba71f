"""Rate gyro with white noise, bias and bias random walk."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import nonnegative_float, positive_float
from adcs_toolbox.sensors._common import vector3
from adcs_toolbox.sensors._gyro_kernels import gyro_output_rows, gyro_output_step, gyro_update_rows, gyro_update_step
from adcs_toolbox.sim.block import Block, CompiledStep, Draw, Port, StateLayout, StepContext

__all__ = ["RateGyro"]


class RateGyro(Block):
    """``ω_m = ω + β + n_v``, ``β_{k+1} = β_k + σ_u √Δt n_u`` (Farrenkopf's model, discretised).

    Parameters
    ----------
    noise_std_radps : float
        White rate noise σ_v per axis and sample, rad/s. Default 5e-4 rad/s (0.03°/s):
        a MEMS gyro of angle random walk ≈ 0.2°/√h sampled at 100 Hz.
    bias_radps : array_like, shape (3,)
        Bias common to all runs at t = 0, rad/s. Default zero.
    bias_std_radps : float
        Standard deviation of a per-run random initial bias added to ``bias_radps``,
        rad/s. Default 0.
    bias_walk_radps_per_sqrt_s : float
        Bias random-walk intensity σ_u, rad/s/√s. Default 1e-6 (a few °/h of bias
        drift per hour, MEMS class).
    bias_jump_radps : array_like, shape (3,)
        Step change of the bias at ``bias_jump_s`` (an injected fault), rad/s. Default none.
    bias_jump_s : float
        Time of the bias jump, s.
    sample_time : float, optional
        Sample period, s.
    name : str
        Block name (default ``"gyro"``).

    Notes
    -----
    State: the bias β (B, 3), rad/s. It is part of the state so estimators can be
    scored against the true bias (output ``gyro_bias``).

    A run's reading and bias step are computed by the per-run kernels
    :func:`adcs_toolbox.sensors._gyro_kernels.gyro_output_row` and ``gyro_update_row``, which
    both engines run (the Python loop through their batched loops, the compiled loop through
    :meth:`compiled`). The initial bias is drawn in :meth:`initial_state`, before either loop.

    ==============  =====  =====  ==================================
    port            shape  unit   meaning
    ==============  =====  =====  ==================================
    in  omega       (3,)   rad/s  true body rate
    out omega_meas  (3,)   rad/s  measured body rate
    out gyro_bias   (3,)   rad/s  true bias (for scoring estimators)
    ==============  =====  =====  ==================================
    """

    inputs = (Port("omega", (3,), "rad/s", "true body angular rate"),)
    outputs = (
        Port("omega_meas", (3,), "rad/s", "measured body angular rate"),
        Port("gyro_bias", (3,), "rad/s", "true gyro bias"),
    )
    state = StateLayout(bias=3)

    def __init__(
        self,
        *,
        noise_std_radps: float = 5e-4,
        bias_radps: ArrayLike = (0.0, 0.0, 0.0),
        bias_std_radps: float = 0.0,
        bias_walk_radps_per_sqrt_s: float = 1e-6,
        bias_jump_radps: ArrayLike = (0.0, 0.0, 0.0),
        bias_jump_s: float = 0.0,
        sample_time: float | None = None,
        name: str = "gyro",
    ) -> None:
        super().__init__(name)
        self.noise_std_radps = nonnegative_float(noise_std_radps, "noise_std_radps")
        self.bias_radps = vector3(bias_radps, "bias_radps")
        self.bias_std_radps = nonnegative_float(bias_std_radps, "bias_std_radps")
        self.bias_walk_radps_per_sqrt_s = nonnegative_float(bias_walk_radps_per_sqrt_s, "bias_walk_radps_per_sqrt_s")
        self.bias_jump_radps = vector3(bias_jump_radps, "bias_jump_radps")
        self.bias_jump_s = nonnegative_float(bias_jump_s, "bias_jump_s")
        self.sample_time = None if sample_time is None else positive_float(sample_time, "sample_time")
        self._jump = self.bias_jump_radps.copy()  # writable: one kernel signature with the other arrays
        self._jumps = bool(np.any(self.bias_jump_radps))
        self._no_noise = np.zeros((1, 3))  # the noise row of a noise-free gyro (not added)

    def initial_state(self, batch: int, rng: BatchGenerator) -> np.ndarray:
        """Initial bias per run.

        Parameters
        ----------
        batch : int
            Number of runs B.
        rng : BatchGenerator
            The block's random streams (for ``bias_std_radps``).

        Returns
        -------
        numpy.ndarray, shape (B, 3)
            The bias β, rad/s.
        """
        bias = np.broadcast_to(self.bias_radps, (batch, 3)).copy()
        if self.bias_std_radps:
            bias += rng.normal((3,), self.bias_std_radps)
        return self.state.pack(batch, bias=bias)

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Measured rate ``ω_m = ω + β + n_v``.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, 3)
            The bias β, rad/s.
        u : mapping of str to numpy.ndarray
            ``omega`` (B, 3), rad/s.
        ctx : StepContext
            The block's random streams.

        Returns
        -------
        dict
            ``omega_meas`` and ``gyro_bias``, (B, 3) rad/s each.
        """
        bias = self.state.get(x, "bias")
        noise = ctx.rng.normal((3,), self.noise_std_radps) if self.noise_std_radps else self._no_noise
        w = np.empty((x.shape[0], 3))
        gyro_output_rows(u["omega"], bias, noise, bool(self.noise_std_radps), w)
        return {"omega_meas": w, "gyro_bias": bias}

    def update(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], dt: float, ctx: StepContext) -> np.ndarray:
        """Bias random walk over one sample of ``dt`` seconds (plus the injected jump, if due).

        Parameters
        ----------
        t : float
            Time of this sample, s.
        x : numpy.ndarray, shape (B, 3)
            The bias β at ``t``, rad/s.
        u : mapping of str to numpy.ndarray
            Inputs (unused).
        dt : float
            Time to the next sample, s.
        ctx : StepContext
            The block's random streams.

        Returns
        -------
        numpy.ndarray, shape (B, 3)
            The bias at ``t + dt``, rad/s.
        """
        walks = bool(self.bias_walk_radps_per_sqrt_s)
        if not (walks or self._jumps):
            return x
        noise = ctx.rng.normal((3,), self.bias_walk_radps_per_sqrt_s * math.sqrt(dt)) if walks else self._no_noise
        x_next = np.empty_like(x)
        gyro_update_rows(t, dt, x, self._jump, self.bias_jump_s, self._jumps, noise, walks, x_next)
        return x_next

    def compiled(self) -> CompiledStep:
        """The reading and the bias step as kernels (the compiled engine).

        Returns
        -------
        CompiledStep
            The per-run kernels :meth:`output` and :meth:`update` run, with whether to add
            the white noise, the bias jump (rad/s), its time (s), whether it is non-zero and
            whether the bias walks as parameters, and this sample's white noise and walk
            increment (rad/s; zero rows, not added, when off) as draws.
        """
        walks = bool(self.bias_walk_radps_per_sqrt_s)
        noise = (
            Draw("output", "normal", (3,), self.noise_std_radps)
            if self.noise_std_radps
            else Draw("output", "constant", (3,), value=0.0)
        )
        walk = (
            Draw("update", "normal", (3,), self.bias_walk_radps_per_sqrt_s, sqrt_dt=True)
            if walks
            else Draw("update", "constant", (3,), value=0.0)
        )
        return CompiledStep(
            params=(bool(self.noise_std_radps), self._jump, self.bias_jump_s, self._jumps, walks),
            batched=(False,) * 5,
            output=gyro_output_step,
            # always the update kernel (without walk or jump it copies the bias, as update() returns x): noisy and
            # noise-free gyros share one compiled loop
            update=gyro_update_step,
            draws=(noise, walk),
        )
