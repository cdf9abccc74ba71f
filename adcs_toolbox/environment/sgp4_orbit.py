"""An orbit from a two-line element set (TLE), propagated by SGP4 through the maintained ``sgp4`` package.

SGP4 (Hoots & Roehrich 1980, *Spacetrack Report #3*; as revised by Vallado, Crawford,
Hujsak & Kelso 2006, "Revisiting Spacetrack Report #3", AIAA 2006-6753) is the model TLEs
are fitted with, so a TLE must be propagated with it. ``sgp4`` (Brandon Rhodes) wraps
Vallado's C++ code and reproduces that paper's verification output; it is used here as it
is: ``Satrec.twoline2rv`` (WGS-72 constants, the "improved" mode, the paper's settings) and
the vectorised ``Satrec.sgp4_array``.

Frame: SGP4 gives the position and velocity in TEME (true equator, mean equinox of date),
whose pseudo-Earth-fixed axes are ``R3(GMST82) · TEME`` (Vallado et al. 2006, their
discussion of TEME; astropy's ``TEME`` → ``ITRS`` is that rotation and polar motion). The
toolbox's Earth-fixed rotation (:func:`~adcs_toolbox.environment.eci_to_ecef`) is exactly
``R3(GMST82)``, so the toolbox's inertial frame *is* TEME as far as the Earth-fixed field is
concerned, and the TEME output is used unrotated: the IGRF field is then evaluated where
the spacecraft is (to polar motion, < 20 m). TEME differs from the mean-of-date frame in
which the sun is given by the nutation (< 0.006°, below the sun algorithm's 0.01°). See
docs/orbits.md; tested against astropy's ``TEME`` → ``ITRS`` and → mean of date.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike
from sgp4 import io as _tle_io
from sgp4.api import SGP4_ERRORS, WGS72, Satrec
from sgp4.conveniences import jday_datetime, sat_epoch_datetime
from sgp4.earth_gravity import wgs72

from adcs_toolbox.core.validation import as_array, positive_float
from adcs_toolbox.environment.orbit import _offset, _times
from adcs_toolbox.environment.time import to_datetime
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["SGP4Orbit"]

_TLE_LENGTH = 69  # characters of a TLE line, the checksum digit last
_SGP4_EPOCH_JD = 2433281.5  # sgp4init's epoch origin: 1949 December 31, 00:00 UTC


def _check_line(line: object, name: str, number: str) -> str:
    """``line`` without trailing blanks, if it is a TLE line ``number`` of 69 characters with a right checksum."""
    if not isinstance(line, str):
        raise InputTypeError(f"Expected `{name}` to be a str (TLE line {number}), got {type(line).__name__}.")
    text = line.rstrip()
    if not text.isascii():
        raise ValidationError(f"Expected `{name}` in ASCII (TLE line {number}), got {text!r}.")
    if len(text) != _TLE_LENGTH:
        raise ValidationError(
            f"Expected `{name}` to have {_TLE_LENGTH} characters (TLE line {number}, the checksum last), "
            f"got {len(text)}: {text!r}."
        )
    if not text.startswith(f"{number} "):
        raise ValidationError(f"Expected `{name}` to start with its line number {number!r} and a blank, got {text!r}.")
    if not text[-1].isdigit():
        raise ValidationError(f"Expected `{name}` to end with its checksum digit, got {text[-1]!r}.")
    try:
        _tle_io.verify_checksum(text)
    except ValueError as exc:
        raise ValidationError(f"Bad checksum in `{name}`: {exc}") from exc
    return text


# line 2's angles and mean motion: (name, 0-based slice, low, high, high included)
_LINE2_FIELDS = (
    ("inclination", slice(8, 16), 0.0, 180.0, True),
    ("right ascension of the node", slice(17, 25), 0.0, 360.0, False),
    ("argument of perigee", slice(34, 42), 0.0, 360.0, False),
    ("mean anomaly", slice(43, 51), 0.0, 360.0, False),
)


def _columns(part: slice) -> str:
    return f"columns {part.start + 1}-{part.stop}"


def _check_fields(line1: str, line2: str) -> None:
    """The fields the ``sgp4`` parser reads without checking their range (or divides by): named when out of range."""
    if line1[7] not in "UCS ":
        raise ValidationError(f"Expected the classification in `line1` (column 8) to be U, C or S, got {line1[7]!r}.")
    for name, part, low, high, closed in _LINE2_FIELDS:
        text = line2[part]
        try:
            value = float(text)
        except ValueError:
            continue  # not a number: the reference parser says so, naming the lines
        if not (low <= value <= high if closed else low <= value < high):
            bound = "]" if closed else ")"
            raise ValidationError(
                f"Expected the {name} in `line2` ({_columns(part)}) in [{low:g}, {high:g}{bound} degrees, got {text!r}."
            )
    ecc = line2[26:33]
    if not ecc.isdigit():
        raise ValidationError(
            f"Expected the eccentricity in `line2` (columns 27-33) as 7 digits (decimal point assumed), got {ecc!r}."
        )
    motion = line2[52:63]
    try:
        revs = float(motion)
    except ValueError:
        return  # not a number: the reference parser says so
    if not 0.0 < revs < float("inf"):
        raise ValidationError(
            f"Expected the mean motion in `line2` (columns 53-63) finite and > 0 revolutions/day, got {motion!r}."
        )


@dataclass(frozen=True)
class SGP4Orbit:
    """The orbit of a two-line element set, propagated by SGP4 (the ``sgp4`` package).

    The TLE fixes the orbit in time: a scenario at epoch ``E`` sees, at ``t`` seconds, the
    spacecraft where SGP4 puts it at ``E + t`` (propagated from the TLE's own epoch, forwards
    or backwards), so a run of :class:`~adcs_toolbox.environment.OrbitStarts` with an epoch
    offset sees the satellite where it is at its own instant.

    Parameters
    ----------
    line1, line2 : str
        The TLE's two lines (69 characters each; trailing blanks and newlines are dropped).
    max_age_days : float
        Longest propagation from the TLE's epoch the orbit accepts, days (default 30): a TLE
        is good to about 1 km at its epoch, and its error grows by one to a few km a day.
    anomaly_offset_deg : float
        Degrees added to the TLE's mean anomaly at its epoch (default 0, the TLE as given);
        set by :meth:`with_anomaly_offset`.

    Attributes
    ----------
    satrec : sgp4.api.Satrec
        The initialised SGP4 record.

    Raises
    ------
    InputTypeError
        A line that is not a str.
    ValidationError
        A line of the wrong length, line number or checksum, fields out of the TLE format
        (the ``sgp4`` parser's message, naming the line), a classification other than U, C,
        S, an inclination outside [0, 180]°, a node, perigee argument or mean anomaly outside
        [0, 360)°, an eccentricity not of 7 digits, a mean motion <= 0, an epoch day outside 1..366, lines
        of two satellites, or elements SGP4 refuses (its error, e.g. a decayed orbit).
    """

    line1: str
    line2: str
    max_age_days: float = 30.0
    anomaly_offset_deg: float = 0.0
    satrec: Satrec = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        line1, line2 = _check_line(self.line1, "line1", "1"), _check_line(self.line2, "line2", "2")
        if line1[2:7] != line2[2:7]:
            raise ValidationError(
                f"Expected `line1` and `line2` of one satellite, got numbers {line1[2:7]!r} and {line2[2:7]!r}."
            )
        day = line1[20:32]
        if not day.strip().replace(".", "", 1).isdigit() or not 1.0 <= float(day) < 367.0:
            raise ValidationError(
                f"Expected the epoch day of year in `line1` (columns 21-32) in [1, 367), got {day!r}."
            )
        _check_fields(line1, line2)
        try:
            _tle_io.twoline2rv(line1, line2, wgs72)  # the reference parser: checks every field's columns
        except ValueError as exc:
            raise ValidationError(f"Expected `line1` and `line2` in the TLE format: {exc}") from exc
        offset = float(as_array(self.anomaly_offset_deg, "anomaly_offset_deg"))
        object.__setattr__(self, "line1", line1)
        object.__setattr__(self, "line2", line2)
        object.__setattr__(self, "max_age_days", positive_float(self.max_age_days, "max_age_days"))
        object.__setattr__(self, "anomaly_offset_deg", offset)
        satrec = Satrec.twoline2rv(line1, line2, WGS72)
        if offset != 0.0:
            satrec = _shifted(satrec, offset)
        if satrec.error != 0:
            raise ValidationError(f"SGP4 refuses the TLE's elements: {SGP4_ERRORS.get(satrec.error, satrec.error)}.")
        object.__setattr__(self, "satrec", satrec)

    def __reduce__(self) -> tuple:
        """Pickled by its lines and options (a Monte Carlo worker rebuilds the record; ``Satrec`` does not pickle)."""
        return SGP4Orbit, (self.line1, self.line2, self.max_age_days, self.anomaly_offset_deg)

    @property
    def epoch(self) -> _dt.datetime:
        """The TLE's epoch, naive UTC (to 1 µs)."""
        return to_datetime(sat_epoch_datetime(self.satrec))

    def state_at(self, epoch: _dt.datetime, t_s: ArrayLike) -> tuple:
        """TEME position (km) and velocity (km/s) at ``t_s`` seconds after the UTC instant ``epoch``.

        Parameters
        ----------
        epoch : datetime.datetime or str
            UTC instant of ``t = 0`` (the scenario's epoch).
        t_s : array_like, shape (N,)
            Seconds after ``epoch``.

        Returns
        -------
        tuple of numpy.ndarray
            ``(r, v)``, each ``(N, 3)``, km and km/s, TEME (the toolbox's inertial frame).

        Raises
        ------
        ValidationError
            Times further than ``max_age_days`` from the TLE's epoch, or an SGP4 error
            (e.g. the orbit decays) at one of them.
        """
        t = _times(t_s)
        jd, fr = jday_datetime(to_datetime(epoch).replace(tzinfo=_dt.timezone.utc))
        age = (jd - self.satrec.jdsatepoch) + (fr - self.satrec.jdsatepochF) + t / 86400.0  # days
        if np.abs(age).max() > self.max_age_days:
            raise ValidationError(
                f"The scenario reaches {np.abs(age).max():.2f} days from the TLE's epoch {self.epoch.isoformat()}; "
                f"expected at most `max_age_days` = {self.max_age_days} (use a newer TLE, or raise `max_age_days`)."
            )
        errors, r, v = self.satrec.sgp4_array(np.full(t.shape, jd), fr + t / 86400.0)
        if np.any(errors):
            k = int(np.flatnonzero(errors)[0])
            raise ValidationError(f"SGP4 fails at t = {t[k]} s: {SGP4_ERRORS.get(int(errors[k]), errors[k])}.")
        return r, v

    def with_anomaly_offset(self, offset_deg: float) -> SGP4Orbit:
        """The orbit with the TLE's mean anomaly at its epoch advanced by ``offset_deg``, deg.

        Parameters
        ----------
        offset_deg : float
            Degrees added to the mean anomaly (the spacecraft moves that far ahead in mean
            anomaly at every instant: SGP4's mean-anomaly rate does not depend on it).

        Returns
        -------
        SGP4Orbit
        """
        return replace(self, anomaly_offset_deg=self.anomaly_offset_deg + _offset(offset_deg))


def _shifted(satrec: Satrec, offset_deg: float) -> Satrec:
    """A new record of ``satrec``'s elements with the mean anomaly advanced by ``offset_deg`` (``sgp4init``)."""
    moved = Satrec()
    moved.sgp4init(
        WGS72,
        "i",
        satrec.satnum,
        satrec.jdsatepoch - _SGP4_EPOCH_JD + satrec.jdsatepochF,
        satrec.bstar,
        satrec.ndot,
        satrec.nddot,
        satrec.ecco,
        satrec.argpo,
        satrec.inclo,
        np.mod(satrec.mo + np.deg2rad(offset_deg), 2 * np.pi),
        satrec.no_kozai,
        satrec.nodeo,
    )
    return moved
