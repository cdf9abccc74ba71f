"""Time scales: Julian date (Vallado's algorithm) and Greenwich mean sidereal time.

UT1 is taken equal to UTC (|UT1 - UTC| < 0.9 s, i.e. < 0.004° of Earth rotation).
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence

import numpy as np

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["julian_date", "julian_centuries", "gmst", "to_datetime", "J2000"]

J2000 = 2451545.0  # Julian date of 2000-01-01 12:00 TT (used here on the UT1 scale)

DateLike = _dt.datetime | Sequence[_dt.datetime] | np.ndarray


def to_datetime(value) -> _dt.datetime:
    """Parse an epoch: a :class:`datetime.datetime` or an ISO-8601 string, as naive UTC."""
    if isinstance(value, str):
        try:
            value = _dt.datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError as exc:
            raise ValidationError(f"Expected `epoch` as ISO 8601 (e.g. '2025-06-21T12:00:00'), got {value!r}.") from exc
    if not isinstance(value, _dt.datetime):
        raise InputTypeError(f"Expected `epoch` to be a datetime or ISO string, got {type(value).__name__}.")
    if value.tzinfo is not None:
        value = value.astimezone(_dt.timezone.utc).replace(tzinfo=None)
    return value


def _components(dates) -> tuple:
    if isinstance(dates, (_dt.datetime, str)):
        dates = [dates]
    if isinstance(dates, np.datetime64):
        dates = np.array([dates])
    if isinstance(dates, np.ndarray) and np.issubdtype(dates.dtype, np.datetime64):
        stamps = dates.astype("datetime64[us]")
        days = stamps.astype("datetime64[D]")
        years = days.astype("datetime64[Y]").astype(int) + 1970
        months = days.astype("datetime64[M]").astype(int) % 12 + 1
        dom = (days - days.astype("datetime64[M]")).astype(int) + 1
        seconds = (stamps - days).astype("timedelta64[us]").astype(np.int64) / 1e6
        return years, months, dom, seconds
    try:
        parsed = [to_datetime(d) for d in dates]
    except TypeError as exc:
        raise InputTypeError("Expected `dates` to be datetime(s), ISO strings or numpy datetime64.") from exc
    years = np.array([d.year for d in parsed])
    months = np.array([d.month for d in parsed])
    dom = np.array([d.day for d in parsed])
    seconds = np.array([d.hour * 3600 + d.minute * 60 + d.second + d.microsecond / 1e6 for d in parsed])
    return years, months, dom, seconds


def julian_date(dates: DateLike) -> np.ndarray:
    """Julian date of UTC instants, by Vallado's algorithm (the paper's Eq. 7, first line).

    ``JD = 367 y - ⌊7 (y + ⌊(m + 9) / 12⌋) / 4⌋ + ⌊275 m / 9⌋ + d + 1721013.5 + h / 24``
    with ``h`` the hours of the day (fractional).

    Parameters
    ----------
    dates : datetime, str, sequence of them, or numpy datetime64 array
        Instants in UTC (naive datetimes are read as UTC).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Julian dates, days. Valid from 1900-03-01 to 2100-02-28.

    Raises
    ------
    ValidationError
        For dates outside that range.
    """
    y, m, d, s = _components(dates)
    if np.any((y < 1900) | (y > 2100) | ((y == 1900) & (m < 3)) | ((y == 2100) & (m > 2))):
        raise ValidationError("Expected `dates` between 1900-03-01 and 2100-02-28 (the algorithm's validity).")
    return (
        367 * y - np.floor(7 * (y + np.floor((m + 9) / 12)) / 4) + np.floor(275 * m / 9) + d + 1721013.5 + s / 86400.0
    )


def julian_centuries(jd) -> np.ndarray:
    """Julian centuries since J2000, ``T = (JD - 2451545.0) / 36525``."""
    return (as_array(jd, "jd") - J2000) / 36525.0


def gmst(jd) -> np.ndarray:
    """Greenwich mean sidereal angle (IAU-82, Vallado Eq. 3-47), rad in [0, 2π).

    Parameters
    ----------
    jd : array_like
        Julian dates on the UT1 (≈ UTC) scale.

    Returns
    -------
    numpy.ndarray
        The angle from the mean equinox of date to the Greenwich meridian.
    """
    t = julian_centuries(jd)
    seconds = 67310.54841 + (876600.0 * 3600.0 + 8640184.812866) * t + 0.093104 * t**2 - 6.2e-6 * t**3
    return np.mod(seconds, 86400.0) / 86400.0 * 2.0 * np.pi
