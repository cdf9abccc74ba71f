"""Three-axis magnetometer (the paper's Eq. 4 and 6)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import nonnegative_float, positive_float
from adcs_toolbox.sensors._common import check_fault, probability, vector3
from adcs_toolbox.sensors._kernels import (
    magnetometer_hold,
    magnetometer_output_step,
    magnetometer_sample,
    magnetometer_update_step,
)
from adcs_toolbox.sim.block import Block, CompiledStep, Draw, Port, StateLayout, StepContext

__all__ = ["Magnetometer"]


class Magnetometer(Block):
    """``B_B = C(q) B_I + b + n`` and its direction ``u_B = B_B / |B_B|``.

    The sample of one run is computed by one per-run kernel,
    :func:`adcs_toolbox.sensors._kernels.magnetometer_row`, which both engines run (the
    Python loop through ``magnetometer_sample``, the compiled loop through
    :meth:`compiled`).

    Parameters
    ----------
    noise_std_nT : float
        Standard deviation of the white noise ``n`` per axis, nT. Default 100 nT, the
        class of the magnetoresistive magnetometers flown on small satellites
        (10–200 nT rms at 10–100 Hz); about 0.2° of direction error in a 30 μT field.
    bias_nT : array_like, shape (3,)
        Constant bias ``b`` in body axes, nT. Default zero (a calibrated sensor).
    dropout_probability : float
        Chance that a sample is lost (output zero, ``mag_valid = 0``). Default 0.
    fault : {None, "dropout", "stuck"}
        Injected failure from ``fault_start_s`` on: no samples (``mag_valid = 0``), or the
        reading frozen at its last value (still reported valid: a stuck sensor does not
        know it is stuck).
    fault_start_s : float
        Time the fault begins, s.
    sample_time : float, optional
        Sample period, s (default every engine step).
    name : str
        Block name (default ``"magnetometer"``).

    =============  =====  ====  ============================================
    port           shape  unit  meaning
    =============  =====  ====  ============================================
    in  q          (4,)   -     true attitude quaternion
    in  mag_eci    (3,)   nT    field in inertial axes
    out mag_body   (3,)   nT    measured field in body axes
    out mag_dir    (3,)   -     unit direction of the measured field (Eq. 6)
    out mag_valid  (1,)   -     1 when the sample is valid, else 0
    =============  =====  ====  ============================================
    """

    inputs = (
        Port("q", (4,), "-", "true attitude quaternion, body w.r.t. inertial"),
        Port("mag_eci", (3,), "nT", "geomagnetic field, inertial axes"),
    )
    outputs = (
        Port("mag_body", (3,), "nT", "measured field, body axes"),
        Port("mag_dir", (3,), "-", "unit direction of the measured field, body axes"),
        Port("mag_valid", (1,), "-", "1 for a valid sample, 0 for a dropout"),
    )
    # the last reading and a per-run flag that one was taken, for the stuck fault (a reading
    # can be exactly zero, e.g. a dropped sample, so the reading cannot be its own flag)
    state = StateLayout(reading=3, taken=1)

    def __init__(
        self,
        *,
        noise_std_nT: float = 100.0,
        bias_nT: ArrayLike = (0.0, 0.0, 0.0),
        dropout_probability: float = 0.0,
        fault: str | None = None,
        fault_start_s: float = 0.0,
        sample_time: float | None = None,
        name: str = "magnetometer",
    ) -> None:
        super().__init__(name)
        self.noise_std_nT = nonnegative_float(noise_std_nT, "noise_std_nT")
        self.bias_nT = vector3(bias_nT, "bias_nT")
        self.dropout_probability = probability(dropout_probability, "dropout_probability")
        self._bias_row = self.bias_nT.reshape(1, 3).copy()
        self._no_noise = np.zeros((1, 3))  # the noise row of a noise-free sensor
        self._no_draw = np.ones((1, 1))  # the dropout draw of a sensor that never drops a sample
        self.fault, self.fault_start_s = check_fault(fault, fault_start_s)
        self._fault_start = 0.0 if self.fault_start_s is None else self.fault_start_s  # unread without a fault
        self.sample_time = None if sample_time is None else positive_float(sample_time, "sample_time")

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Measured field, its direction and validity.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, 4)
            The last reading (nT) and whether one was taken (used by the stuck fault).
        u : mapping of str to numpy.ndarray
            ``q`` (B, 4) and ``mag_eci`` (B, 3), nT.
        ctx : StepContext
            The block's random streams.

        Returns
        -------
        dict
            ``mag_body`` (B, 3) nT, ``mag_dir`` (B, 3) and ``mag_valid`` (B, 1).
        """
        batch = x.shape[0]
        noise = ctx.rng.normal((3,), self.noise_std_nT) if self.noise_std_nT else self._no_noise
        draw = ctx.rng.uniform((1,)) if self.dropout_probability else self._no_draw
        reading, direction, valid = np.empty((batch, 3)), np.empty((batch, 3)), np.empty((batch, 1))
        magnetometer_sample(
            t,
            u["q"],
            u["mag_eci"],
            self._bias_row,
            noise,
            draw,
            self.dropout_probability,
            self.state.get(x, "reading"),
            self.state.get(x, "taken"),
            self.fault == "dropout",
            self.fault == "stuck",  # stuck at the last reading before the fault, in the runs that took one
            self._fault_start,
            reading,
            direction,
            valid,
        )
        return {"mag_body": reading, "mag_dir": direction, "mag_valid": valid}

    def update(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], dt: float, ctx: StepContext) -> np.ndarray:
        """Remember the last reading and that one was taken (only with a stuck fault); frozen once stuck.

        Parameters
        ----------
        t : float
            Time of this sample, s.
        x : numpy.ndarray, shape (B, 4)
            The last reading (nT) and its flag.
        u : mapping of str to numpy.ndarray
            Inputs at ``t`` (unused).
        dt : float
            Time to the next sample, s.
        ctx : StepContext
            This step's outputs (``ctx.outputs["mag_body"]``).

        Returns
        -------
        numpy.ndarray, shape (B, 4)
        """
        if self.fault != "stuck":
            return x
        assert ctx.outputs is not None  # set by the engine before update()
        x_next = np.empty_like(x)
        magnetometer_hold(
            t,
            self.state.get(x, "reading"),
            self.state.get(x, "taken"),
            ctx.outputs["mag_body"],
            self._fault_start,
            x_next[:, self.state.slice("reading")],
            x_next[:, self.state.slice("taken")],
        )
        return x_next

    def compiled(self) -> CompiledStep:
        """The sample and the stuck fault's memory as kernels (the compiled engine).

        Returns
        -------
        CompiledStep
            The per-run kernels :meth:`output` and :meth:`update` run, with the bias (nT),
            the dropout probability, the fault flags, the fault's start (s) and a (3,) buffer
            for the last reading (nT) as parameters, and this sample's noise (nT; zero
            without noise) and dropout uniform (one without dropouts) as draws.
        """
        noise = (
            Draw("output", "normal", (3,), self.noise_std_nT)
            if self.noise_std_nT
            else Draw("output", "constant", (3,), value=0.0)
        )
        draw = (
            Draw("output", "uniform", (1,)) if self.dropout_probability else Draw("output", "constant", (1,), value=1.0)
        )
        return CompiledStep(
            params=(
                self._bias_row,
                self.dropout_probability,
                self.fault == "dropout",
                self.fault == "stuck",
                self._fault_start,
                np.zeros(3),  # this sample's reading, from the output kernel to the update kernel
            ),
            batched=(True, False, False, False, False, False),
            output=magnetometer_output_step,
            update=magnetometer_update_step if self.fault == "stuck" else None,
            draws=(noise, draw),
        )
