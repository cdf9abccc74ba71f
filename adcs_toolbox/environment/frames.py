"""Frames: inertial (mean equator and equinox of date), Earth-fixed, geodetic (WGS-84).

The toolbox's one inertial frame is the **mean equator and equinox of date** (MOD) of the
scenario's epoch: Vallado's sun algorithm gives the sun in it, orbits are defined in it,
and Earth-fixed vectors (the IGRF field) are brought into it by the Greenwich mean
sidereal rotation. Nutation (< 0.005° on the equinox) and polar motion (< 0.0001°) are
neglected, far below the sensors' noise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.environment.time import gmst
from adcs_toolbox.errors import ShapeError, ValidationError

__all__ = ["R_EARTH_KM", "eci_to_ecef", "ecef_to_eci", "ecef_to_geodetic", "geodetic_to_ecef"]

R_EARTH_KM = 6378.137  # WGS-84 equatorial radius, km
_F = 1.0 / 298.257223563  # WGS-84 flattening
_E2 = _F * (2.0 - _F)


def _rot3(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack((c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]), axis=-1)


def _rotate(v: ArrayLike, name: str, jd: ArrayLike, sign: float) -> np.ndarray:
    """``R3(sign · GMST(jd)) v`` after checking the shapes: ``jd`` of the vectors' leading shape (or one date)."""
    vectors = as_array(v, name, tail=(3,))
    angle = gmst(jd)
    try:
        lead = np.broadcast_shapes(np.shape(angle), vectors.shape[:-1])
    except ValueError:
        raise ShapeError(
            f"Expected `jd` of shape () or {vectors.shape[:-1]} (one date per vector of `{name}` {vectors.shape}), "
            f"got {np.shape(angle)}."
        ) from None
    return _rot3(np.broadcast_to(sign * angle, lead), np.broadcast_to(vectors, (*lead, 3)))


def eci_to_ecef(v_eci: ArrayLike, jd: ArrayLike) -> np.ndarray:
    """Rotate inertial (MOD) vectors to Earth-fixed axes at Julian dates ``jd`` (UT1).

    Parameters
    ----------
    v_eci : array_like, shape (..., 3)
        Vectors in inertial components (any unit).
    jd : array_like, shape () or (...)
        Julian dates, days: one for all vectors, or one per vector (broadcast against the
        vectors' leading axes: a ``(3,)`` vector and one date give ``(3,)``; ``(N, 3)``
        and ``(N,)`` give ``(N, 3)``). Within :data:`~adcs_toolbox.environment.time.JD_RANGE`.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The vectors in Earth-fixed components (same unit).

    Raises
    ------
    ShapeError
        ``v_eci`` not ``(..., 3)``, or ``jd`` of a shape that does not broadcast to its leading axes.
    ValidationError
        A non-finite vector, or a date that is not finite or outside the range.
    """
    return _rotate(v_eci, "v_eci", jd, 1.0)


def ecef_to_eci(v_ecef: ArrayLike, jd: ArrayLike) -> np.ndarray:
    """Rotate Earth-fixed vectors to inertial (MOD) axes; inverse of :func:`eci_to_ecef`.

    Parameters
    ----------
    v_ecef : array_like, shape (..., 3)
        Vectors in Earth-fixed components (any unit).
    jd : array_like, shape () or (...)
        Julian dates (UT1), as for :func:`eci_to_ecef`.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The vectors in inertial components (same unit).

    Raises
    ------
    ShapeError, ValidationError
        As :func:`eci_to_ecef`.
    """
    return _rotate(v_ecef, "v_ecef", jd, -1.0)


def geodetic_to_ecef(lat_deg: ArrayLike, lon_deg: ArrayLike, alt_km: ArrayLike) -> np.ndarray:
    """Earth-fixed position of a geodetic latitude, longitude and height on WGS-84.

    Parameters
    ----------
    lat_deg, lon_deg : array_like
        Geodetic latitude and longitude, degrees.
    alt_km : array_like
        Height above the ellipsoid, km; broadcast against the angles.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Earth-fixed positions, km.
    """
    lat_deg = as_array(lat_deg, "lat_deg")
    if np.any(np.abs(lat_deg) > 90.0):  # a latitude of 100° is a typo, not 80° on the other side
        bad = float(lat_deg[np.abs(lat_deg) > 90.0][0])
        raise ValidationError(f"Expected `lat_deg` in [-90, 90] degrees, got {bad!r}.")
    lat, lon = np.deg2rad(lat_deg), np.deg2rad(as_array(lon_deg, "lon_deg"))
    h = as_array(alt_km, "alt_km")
    n = R_EARTH_KM / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    return np.stack(
        ((n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon), (n * (1 - _E2) + h) * np.sin(lat)),
        axis=-1,
    )


def ecef_to_geodetic(r_ecef) -> tuple:
    """Geodetic latitude (deg), longitude (deg) and height (km) on WGS-84.

    Parameters
    ----------
    r_ecef : array_like, shape (..., 3)
        Earth-fixed positions, km.

    Returns
    -------
    tuple of numpy.ndarray
        ``(lat_deg, lon_deg, alt_km)``; Bowring's iteration, converged to < 1 mm.
    """
    r = as_array(r_ecef, "r_ecef", tail=(3,))
    if np.any(np.linalg.norm(r, axis=-1) < 1.0):  # within 1 km of the centre: no latitude (it was NaN)
        raise ValidationError("Expected `r_ecef` at least 1 km from the Earth's centre (km), got a point within it.")
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1 - _E2))
    for _ in range(6):
        n = R_EARTH_KM / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
        alt = np.where(np.abs(np.cos(lat)) > 1e-9, p / np.maximum(np.cos(lat), 1e-300) - n, np.abs(z) - n * (1 - _E2))
        lat = np.arctan2(z, p * (1 - _E2 * n / (n + alt)))
    n = R_EARTH_KM / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    alt = np.where(np.abs(np.cos(lat)) > 1e-9, p / np.maximum(np.cos(lat), 1e-300) - n, np.abs(z) - n * (1 - _E2))
    return np.rad2deg(lat), np.rad2deg(np.arctan2(y, x)), alt
