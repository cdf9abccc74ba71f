"""The environment as a block: orbit position, sun direction, field and eclipse along one orbit."""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Mapping
from functools import lru_cache

import numpy as np

from adcs_toolbox.core.validation import positive_float
from adcs_toolbox.environment.frames import R_EARTH_KM
from adcs_toolbox.environment.magnetic import MODELS, field_eci
from adcs_toolbox.environment.orbit import KeplerOrbit
from adcs_toolbox.environment.sun import sun_direction_jd
from adcs_toolbox.environment.time import julian_date, to_datetime
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.sim.block import Block, Port, StepContext

__all__ = ["OrbitEnvironment", "EnvironmentTable"]


class EnvironmentTable:
    """Orbit, sun and field sampled on a time grid, interpolated in between.

    Evaluated once per trajectory, not per run: every run of a batch that shares the
    orbit reads the same table. Linear interpolation over ``step_s`` = 1 s is exact to
    ~1e-7 rad in direction (the field turns at about twice the orbital rate, 2e-3 rad/s).

    Parameters
    ----------
    orbit : KeplerOrbit
        The orbit.
    epoch : datetime or str
        UTC instant of ``t = 0``.
    duration_s : float
        Time span covered, s.
    step_s : float
        Table spacing, s.
    model : str
        IGRF generation (``"IGRF14"`` or ``"IGRF13"``).

    Attributes
    ----------
    time : numpy.ndarray, shape (N,)
        Table times, s after epoch.
    r_eci_km, sun_eci, mag_eci_nT : numpy.ndarray, shape (N, 3)
        Position (km), unit sun vector and field (nT), inertial frame of date.
    """

    def __init__(
        self,
        orbit: KeplerOrbit,
        epoch: _dt.datetime | str,
        duration_s: float,
        step_s: float = 1.0,
        model: str = "IGRF14",
    ) -> None:
        self.epoch = to_datetime(epoch)
        duration_s = positive_float(duration_s, "duration_s")
        step_s = positive_float(step_s, "step_s")
        n = int(np.ceil(duration_s / step_s)) + 1
        self.time = np.arange(n) * step_s
        self.step_s = step_s
        dates = np.datetime64(self.epoch, "us") + (self.time * 1e6).astype("timedelta64[us]")
        self.jd = julian_date(dates)
        self.r_eci_km, _ = orbit.state(self.time)
        self.sun_eci = sun_direction_jd(self.jd)
        middle = self.epoch + _dt.timedelta(seconds=float(self.time[-1]) / 2)
        self.mag_eci_nT = field_eci(self.r_eci_km, self.jd, middle, model=model)
        # columns r (3), sun (3), field (3) and a free slot the block fills with the shadow flag
        self._stacked = np.concatenate((self.r_eci_km, self.sun_eci, self.mag_eci_nT, np.zeros((n, 1))), axis=1)
        self._slope = np.diff(self._stacked, axis=0)  # per table step: row(k + w) = row(k) + w slope(k)
        for arr in (self.time, self.jd, self.r_eci_km, self.sun_eci, self.mag_eci_nT, self._stacked, self._slope):
            arr.setflags(write=False)  # shared by every block built on the same orbit (see _shared_table)

    def at(self, t: float) -> tuple:
        """Position, sun direction and field at one instant.

        Parameters
        ----------
        t : float
            Time after epoch, s.

        Returns
        -------
        tuple of numpy.ndarray
            ``(r_eci_km, sun_eci, mag_eci_nT)``, each ``(3,)``: km, unit vector, nT.
        """
        row = self.row(t)
        return row[:3], row[3:6], row[6:9]

    def row(self, t: float) -> np.ndarray:
        """The interpolated row ``(r, unit sun, field, 0)`` at ``t``, a fresh array.

        The last slot is free for the caller (the block writes its shadow flag there).

        Parameters
        ----------
        t : float
            Time after epoch, s, within the table.

        Returns
        -------
        numpy.ndarray, shape (10,)
            Position (km), unit sun vector, field (nT), 0.
        """
        x = t / self.step_s
        if x < 0 or x > self.time.size - 1 + 1e-9:
            raise ValidationError(
                f"Time {t} s is outside the environment table (0 to {self.time[-1]} s); raise `duration_s`."
            )
        k = min(int(x), self.time.size - 2)
        row = self._stacked[k] + (x - k) * self._slope[k]
        row[3:6] /= math.sqrt(row[3:6] @ row[3:6])
        return row


@lru_cache(maxsize=16)
def _shared_table(
    orbit: KeplerOrbit, epoch: _dt.datetime, duration_s: float, step_s: float, model: str
) -> EnvironmentTable:
    """One table per (orbit, epoch, span, spacing, model), read-only.

    A Monte Carlo builds a diagram per chunk; the IGRF evaluation behind the table is then
    done once per study, not once per chunk.
    """
    return EnvironmentTable(orbit, epoch, duration_s, step_s, model)


class OrbitEnvironment(Block):
    """Source block of the environment seen along one orbit (shared by all runs).

    Parameters
    ----------
    orbit : KeplerOrbit
        The orbit.
    epoch : datetime or str
        UTC instant of ``t = 0``.
    duration_s : float
        Longest simulated time, s (the table's span).
    step_s : float
        Table spacing, s (default 1).
    model : str
        IGRF generation (default ``"IGRF14"``).
    name : str
        Block name (default ``"environment"``).

    ===========  =====  ====  ===========================================
    port         shape  unit  meaning
    ===========  =====  ====  ===========================================
    out r_eci    (3,)   km    spacecraft position, inertial (MOD)
    out sun_eci  (3,)   -     unit Earth-to-Sun vector, inertial (MOD)
    out mag_eci  (3,)   nT    geomagnetic field (IGRF), inertial (MOD)
    out eclipse  (1,)   -     1 in the Earth's cylindrical shadow, else 0
    ===========  =====  ====  ===========================================
    """

    outputs = (
        Port("r_eci", (3,), "km", "spacecraft position, inertial frame of date"),
        Port("sun_eci", (3,), "-", "unit Earth-to-Sun vector, inertial frame of date"),
        Port("mag_eci", (3,), "nT", "geomagnetic field vector, inertial frame of date"),
        Port("eclipse", (1,), "-", "1 in the Earth's shadow, else 0"),
    )
    feedthrough = False
    shared_outputs = frozenset({"r_eci", "sun_eci", "mag_eci", "eclipse"})

    def __init__(
        self,
        orbit: KeplerOrbit,
        epoch: _dt.datetime | str,
        duration_s: float,
        *,
        step_s: float = 1.0,
        model: str = "IGRF14",
        name: str = "environment",
    ) -> None:
        super().__init__(name)
        if not isinstance(orbit, KeplerOrbit):
            raise InputTypeError(f"Expected `orbit` to be a KeplerOrbit, got {type(orbit).__name__}.")
        if model not in MODELS:
            raise ValidationError(f"Expected `model` in {sorted(MODELS)}, got {model!r}.")
        self.table = _shared_table(
            orbit, to_datetime(epoch), positive_float(duration_s, "duration_s"), positive_float(step_s, "step_s"), model
        )

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Interpolated environment at ``t``, the same for every run.

        Parameters
        ----------
        t : float
            Time after epoch, s.
        x : numpy.ndarray, shape (B, 0)
            No state (gives the batch size).
        u : mapping of str to numpy.ndarray
            No inputs.
        ctx : StepContext
            Unused.

        Returns
        -------
        dict
            ``r_eci`` (B, 3) km, ``sun_eci`` (B, 3), ``mag_eci`` (B, 3) nT and ``eclipse``
            (B, 1): one row broadcast to the batch (read-only, no copies; the engine tells
            the readers through ``ctx.shared``).
        """
        row = self.table.row(t)
        r, sun = row[:3], row[3:6]
        along = float(r @ sun)
        row[9] = 1.0 if along < 0.0 and float(r @ r) - along * along < R_EARTH_KM**2 else 0.0
        shared = np.broadcast_to(row, (x.shape[0], 10))
        return {"r_eci": shared[:, 0:3], "sun_eci": shared[:, 3:6], "mag_eci": shared[:, 6:9], "eclipse": shared[:, 9:]}
