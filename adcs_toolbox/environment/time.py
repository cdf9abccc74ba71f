"""Time scales: Julian date (Vallado's algorithm) and Greenwich mean sidereal time.

UT1 is taken equal to UTC (|UT1 - UTC| < 0.9 s, i.e. < 0.004° of Earth rotation).
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["julian_date", "julian_centuries", "gmst", "to_datetime", "epoch_text", "J2000", "JD_RANGE"]

J2000 = 2451545.0  # Julian date of 2000-01-01 12:00 TT (used here on the UT1 scale)
JD_RANGE = (2415079.5, 2488069.5)
"""Julian dates of 1900-03-01 00:00 and 2100-03-01 00:00: the range of :func:`julian_date`'s algorithm."""

DateLike = _dt.datetime | Sequence[_dt.datetime] | np.ndarray


def to_datetime(value, name: str = "epoch") -> _dt.datetime:
    """Parse an instant as naive UTC.

    Parameters
    ----------
    value : datetime, date or str
        A :class:`datetime.datetime` (naive: UTC; aware: converted), a
        :class:`datetime.date` (its midnight, UTC) or an ISO-8601 string.
    name : str, optional
        The parameter named in errors (default ``"epoch"``).

    Returns
    -------
    datetime.datetime
        Naive, UTC.

    Raises
    ------
    ValidationError
        An unparseable string, or a time of day without a date.
    InputTypeError
        Any other type.
    """
    if isinstance(value, str):
        try:
            value = _dt.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError as exc:
            raise ValidationError(
                f"Expected `{name}` as ISO 8601 (e.g. '2025-06-21T12:00:00'), got {value!r}."
            ) from exc
    if isinstance(value, _dt.date) and not isinstance(value, _dt.datetime):
        value = _dt.datetime(value.year, value.month, value.day)
    if isinstance(value, _dt.time):
        raise ValidationError(
            f"Expected `{name}` to be a date and time (e.g. 2025-06-21T12:00:00), got the time of day {value} "
            "without a date."
        )
    if not isinstance(value, _dt.datetime):
        raise InputTypeError(f"Expected `{name}` to be a datetime or ISO string, got {type(value).__name__}.")
    if value.tzinfo is not None:
        value = value.astimezone(_dt.timezone.utc).replace(tzinfo=None)
    return value


def epoch_text(value, name: str = "epoch") -> str:
    """An epoch as the ISO-8601 text a scenario keeps (and writes to JSON and TOML).

    A TOML file's unquoted date-time (``epoch = 2025-06-21T12:00:00``, with or without an
    offset) or date (``2025-06-21``, midnight) reads as the quoted string would.

    Parameters
    ----------
    value : str, datetime or date
        The epoch.
    name : str, optional
        The parameter named in errors (default ``"epoch"``).

    Returns
    -------
    str
        ``value`` itself for a string, else its ``isoformat()`` (an offset kept).

    Raises
    ------
    ValidationError, InputTypeError
        As :func:`to_datetime` (a time of day without a date is refused).
    """
    to_datetime(value, name)
    return value if isinstance(value, str) else value.isoformat()


def _components(dates) -> tuple:
    if isinstance(dates, np.ndarray) and np.issubdtype(dates.dtype, np.datetime64):
        if np.isnat(dates).any():
            raise ValidationError("Expected `dates` to be instants, got NaT (not a time).")
        stamps = dates.astype("datetime64[us]")
        days = stamps.astype("datetime64[D]")
        years = days.astype("datetime64[Y]").astype(int) + 1970
        months = days.astype("datetime64[M]").astype(int) % 12 + 1
        dom = (days - days.astype("datetime64[M]")).astype(int) + 1
        seconds = (stamps - days).astype("timedelta64[us]").astype(np.int64) / 1e6
        return years, months, dom, seconds
    items = None if isinstance(dates, (bytes, dict, set)) else np.asarray(dates, dtype=object)
    if items is None or items.ndim == 0:  # not a sequence (a number, None, a mapping)
        raise InputTypeError(
            f"Expected `dates` to be datetime(s), ISO strings or numpy datetime64, got {type(dates).__name__}."
        )
    parsed = [to_datetime(d, "dates") for d in items.reshape(-1)]
    shape = items.shape
    years = np.array([d.year for d in parsed], dtype=int).reshape(shape)
    months = np.array([d.month for d in parsed], dtype=int).reshape(shape)
    dom = np.array([d.day for d in parsed], dtype=int).reshape(shape)
    seconds = np.array(
        [d.hour * 3600 + d.minute * 60 + d.second + d.microsecond / 1e6 for d in parsed], dtype=float
    ).reshape(shape)
    return years, months, dom, seconds


def _is_one_date(dates) -> bool:
    return isinstance(dates, (_dt.date, str, np.datetime64)) or (isinstance(dates, np.ndarray) and dates.ndim == 0)


def julian_date(dates: DateLike) -> np.ndarray | float:
    """Julian date of UTC instants, by Vallado's algorithm (the paper's Eq. 7, first line).

    ``JD = 367 y - ⌊7 (y + ⌊(m + 9) / 12⌋) / 4⌋ + ⌊275 m / 9⌋ + d + 1721013.5 + h / 24``
    with ``h`` the hours of the day (fractional).

    Parameters
    ----------
    dates : datetime, date, str, numpy datetime64, or a sequence or array of them
        Instants in UTC (naive datetimes are read as UTC; a date is its midnight).

    Returns
    -------
    float or numpy.ndarray
        Julian dates, days: a float for one instant, an array of the sequence's shape
        (``(N,)`` for ``N`` instants) otherwise. Valid from 1900-03-01 to 2100-02-28.

    Raises
    ------
    ValidationError
        For dates outside that range, NaT, or an unparseable string (naming `dates`).
    InputTypeError
        For anything that is not an instant or a sequence of them.
    """
    one = _is_one_date(dates)
    y, m, d, s = _components(np.array([dates]) if isinstance(dates, np.datetime64) else [dates] if one else dates)
    if np.any((y < 1900) | (y > 2100) | ((y == 1900) & (m < 3)) | ((y == 2100) & (m > 2))):
        raise ValidationError("Expected `dates` between 1900-03-01 and 2100-02-28 (the algorithm's validity).")
    jd = 367 * y - np.floor(7 * (y + np.floor((m + 9) / 12)) / 4) + np.floor(275 * m / 9) + d + 1721013.5 + s / 86400.0
    return float(jd.reshape(-1)[0]) if one else jd


def _jd_array(jd: ArrayLike) -> np.ndarray:
    """``jd`` as a float array after checking it is finite and within :data:`JD_RANGE`."""
    arr = as_array(jd, "jd")
    if np.any((arr < JD_RANGE[0]) | (arr > JD_RANGE[1])):
        bad = float(arr[(arr < JD_RANGE[0]) | (arr > JD_RANGE[1])].reshape(-1)[0])
        raise ValidationError(
            f"Expected `jd` (Julian dates, days) in [{JD_RANGE[0]}, {JD_RANGE[1]}] (1900-03-01 to 2100-03-01), "
            f"got {bad!r}."
        )
    return arr


def julian_centuries(jd) -> np.ndarray:
    """Julian centuries since J2000, ``T = (JD - 2451545.0) / 36525``."""
    return (_jd_array(jd) - J2000) / 36525.0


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
