"""Two-body Keplerian orbits from classical elements, in the inertial frame of date; the orbit protocol.

:class:`Orbit` is what the environment (``EnvironmentTable``, ``OrbitEnvironment``,
``OrbitStarts``) asks of an orbit: :class:`KeplerOrbit` here, ``J2Orbit``
(:mod:`adcs_toolbox.environment.j2_orbit`) and ``SGP4Orbit``
(:mod:`adcs_toolbox.environment.sgp4_orbit`) are the three the toolbox ships.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, fields, replace
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array, nonnegative_float, positive_float
from adcs_toolbox.environment.frames import R_EARTH_KM
from adcs_toolbox.errors import InputTypeError, ShapeError, ValidationError

__all__ = ["KeplerOrbit", "MU_EARTH", "Orbit", "perifocal_state"]

MU_EARTH = 398600.4418  # km^3/s^2


@runtime_checkable
class Orbit(Protocol):
    """An orbit the environment can sample: hashable (the tables are cached by orbit), and

    - ``state_at(epoch, t_s) -> (r, v)``: inertial position (km) and velocity (km/s),
      each ``(N, 3)``, at ``t_s`` (s, shape ``(N,)``) after the UTC instant ``epoch`` (a
      naive :class:`datetime.datetime`, the scenario's ``t = 0``), in the toolbox's inertial
      frame (see :mod:`adcs_toolbox.environment.frames` and docs/orbits.md);
    - ``with_anomaly_offset(offset_deg) -> Orbit``: the same orbit with the spacecraft
      ``offset_deg`` degrees further along it (what :class:`~adcs_toolbox.environment.OrbitStarts`
      gives each run).
    """

    def __hash__(self) -> int:
        """Orbits key the environment's table cache."""
        ...  # pragma: no cover

    def state_at(self, epoch: _dt.datetime, t_s: ArrayLike) -> tuple:
        """Inertial position (km) and velocity (km/s), ``(N, 3)`` each, ``t_s`` seconds after ``epoch``."""
        ...  # pragma: no cover

    def with_anomaly_offset(self, offset_deg: float) -> Orbit:
        """The orbit with the spacecraft ``offset_deg`` degrees further along it."""
        ...  # pragma: no cover


def _times(t_s: ArrayLike) -> np.ndarray:
    """``t_s`` (s) as the 1-D float array an orbit is sampled at (a scalar: one time); refused by name otherwise."""
    t = np.atleast_1d(as_array(t_s, "t_s"))
    if t.ndim != 1:
        raise ShapeError(f"Expected `t_s` to be a 1-D array of times (s), shape (N,), got shape {t.shape}.")
    return t


def _offset(offset_deg: float) -> float:
    """``offset_deg`` as a finite float (deg); refused by name otherwise."""
    value = as_array(offset_deg, "offset_deg")
    if value.ndim != 0:
        raise ShapeError(f"Expected `offset_deg` to be one number (deg), got shape {value.shape}.")
    return float(value)


def perifocal_state(a: float, e: float, mean: np.ndarray, mean_rate: float) -> tuple:
    """Position (km) and velocity (km/s) in the perifocal frame from the mean anomaly.

    Kepler's equation ``M = E - e sin E`` solved by Newton's method, then
    ``r = a (cos E - e, √(1 - e²) sin E, 0)`` and ``v = dr/dE · Ė`` with
    ``Ė = Ṁ / (1 - e cos E)`` (Vallado 2013, *Fundamentals of Astrodynamics and
    Applications*, 4th ed., §2.2, Eqs. 2-4 and 2-6; Algorithm 2).

    Parameters
    ----------
    a : float
        Semi-major axis, km.
    e : float
        Eccentricity, in [0, 1).
    mean : numpy.ndarray, shape (N,)
        Mean anomalies, rad.
    mean_rate : float
        Rate of the mean anomaly, rad/s (the mean motion for a two-body orbit).

    Returns
    -------
    tuple of numpy.ndarray
        ``(r_pf, v_pf)``, each ``(N, 3)``, km and km/s.
    """
    ecc = mean.copy()
    for _ in range(30):  # Newton on Kepler's equation; e < 1 converges quadratically
        step = (ecc - e * np.sin(ecc) - mean) / (1 - e * np.cos(ecc))
        ecc -= step
        if np.max(np.abs(step)) < 1e-14:
            break
    cos_e, sin_e = np.cos(ecc), np.sin(ecc)
    zeros = np.zeros_like(mean)
    r_pf = np.stack((a * (cos_e - e), a * np.sqrt(1 - e * e) * sin_e, zeros), axis=-1)
    rate = mean_rate / (1 - e * cos_e)
    v_pf = np.stack((-a * sin_e * rate, a * np.sqrt(1 - e * e) * cos_e * rate, zeros), axis=-1)
    return r_pf, v_pf


@dataclass(frozen=True)
class KeplerOrbit:
    """A two-body orbit given by classical elements at the scenario epoch.

    Attributes
    ----------
    altitude_km : float
        Semi-major axis minus the Earth's equatorial radius (6378.137 km), km. Default 500 km.
    eccentricity : float
        In [0, 1). Default 0.001 (a near-circular small-satellite orbit).
    inclination_deg, raan_deg, arg_perigee_deg, true_anomaly_deg : float
        Inclination, right ascension of the ascending node, argument of perigee and true
        anomaly at epoch, degrees. Defaults: 97.4° (Sun-synchronous at 500 km, the most
        common small-satellite orbit), 0, 0, 0.

    Raises
    ------
    ValidationError
        ``eccentricity`` outside [0, 1), or a perigee below the Earth's surface.
    """

    altitude_km: float = 500.0
    eccentricity: float = 0.001
    inclination_deg: float = 97.4
    raan_deg: float = 0.0
    arg_perigee_deg: float = 0.0
    true_anomaly_deg: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise InputTypeError(f"Expected `{f.name}` to be a number, got {value!r}.")
            if not np.isfinite(value):
                raise ValidationError(f"Expected `{f.name}` to be finite, got {value!r}.")
            object.__setattr__(self, f.name, float(value))
        if not 0.0 <= self.inclination_deg <= 180.0:  # as the TLE's: 400 is a typo, not 40
            raise ValidationError(f"Expected `inclination_deg` in [0, 180] degrees, got {self.inclination_deg!r}.")
        e = nonnegative_float(self.eccentricity, "eccentricity")
        if e >= 1.0:
            raise ValidationError(f"Expected `eccentricity` in [0, 1) (a closed orbit), got {e!r}.")
        a = positive_float(self.altitude_km + R_EARTH_KM, "altitude_km + R_earth")
        perigee_alt = a * (1 - e) - R_EARTH_KM
        if perigee_alt <= 0.0:
            raise ValidationError(
                f"Perigee altitude {perigee_alt:.1f} km is below the Earth's surface; raise `altitude_km` "
                f"(got {self.altitude_km!r}) or lower `eccentricity` (got {e!r})."
            )

    @property
    def semi_major_axis_km(self) -> float:
        """Semi-major axis, km."""
        return self.altitude_km + R_EARTH_KM

    @property
    def period_s(self) -> float:
        """Orbital period, s."""
        return 2 * np.pi * np.sqrt(self.semi_major_axis_km**3 / MU_EARTH)

    @property
    def mean_motion_radps(self) -> float:
        """Mean motion, rad/s."""
        return 2 * np.pi / self.period_s

    def _mean_anomaly0(self) -> float:
        e, nu = self.eccentricity, np.deg2rad(self.true_anomaly_deg)
        ecc_anomaly = 2 * np.arctan2(np.sqrt(1 - e) * np.sin(nu / 2), np.sqrt(1 + e) * np.cos(nu / 2))
        return ecc_anomaly - e * np.sin(ecc_anomaly)

    def state(self, t_s) -> tuple:
        """Inertial position (km) and velocity (km/s) at times after epoch.

        Parameters
        ----------
        t_s : array_like, shape (N,)
            Seconds after the epoch.

        Returns
        -------
        tuple of numpy.ndarray
            ``(r, v)``, each of shape ``(N, 3)``, mean equator and equinox of date.
        """
        t = _times(t_s)
        mean = self._mean_anomaly0() + self.mean_motion_radps * t
        r_pf, v_pf = perifocal_state(self.semi_major_axis_km, self.eccentricity, mean, self.mean_motion_radps)
        rot = self._perifocal_to_inertial()
        return r_pf @ rot.T, v_pf @ rot.T

    def state_at(self, epoch: _dt.datetime, t_s: ArrayLike) -> tuple:
        """:meth:`state`: the elements are those at ``epoch`` (the scenario's ``t = 0``), whatever it is.

        Parameters
        ----------
        epoch : datetime.datetime
            UTC instant of ``t = 0`` (unused: the elements hold at every run's own epoch).
        t_s : array_like, shape (N,)
            Seconds after ``epoch``.

        Returns
        -------
        tuple of numpy.ndarray
            ``(r, v)``, each ``(N, 3)``, km and km/s.
        """
        return self.state(t_s)

    def with_anomaly_offset(self, offset_deg: float) -> KeplerOrbit:
        """The orbit with its true anomaly at epoch advanced by ``offset_deg``, deg.

        Parameters
        ----------
        offset_deg : float
            Degrees added to ``true_anomaly_deg``.

        Returns
        -------
        KeplerOrbit
            Of the same class (a :class:`~adcs_toolbox.environment.J2Orbit` stays one).
        """
        return replace(self, true_anomaly_deg=self.true_anomaly_deg + _offset(offset_deg))

    def _perifocal_to_inertial(self) -> np.ndarray:
        o, i, w = np.deg2rad([self.raan_deg, self.inclination_deg, self.arg_perigee_deg])

        def r3(a):
            return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

        r1 = np.array([[1, 0, 0], [0, np.cos(i), -np.sin(i)], [0, np.sin(i), np.cos(i)]])
        return r3(o) @ r1 @ r3(w)
