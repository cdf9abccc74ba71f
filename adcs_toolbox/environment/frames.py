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

__all__ = ["R_EARTH_KM", "eci_to_ecef", "ecef_to_eci", "ecef_to_geodetic", "geodetic_to_ecef"]

R_EARTH_KM = 6378.137  # WGS-84 equatorial radius, km
_F = 1.0 / 298.257223563  # WGS-84 flattening
_E2 = _F * (2.0 - _F)


def _rot3(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack((c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]), axis=-1)


def eci_to_ecef(v_eci, jd) -> np.ndarray:
    """Rotate inertial (MOD) vectors to Earth-fixed axes at Julian dates ``jd`` (UT1).

    Parameters
    ----------
    v_eci : array_like, shape (..., 3)
        Vectors in inertial components (any unit).
    jd : array_like, shape (...)
        Julian dates, broadcast against the vectors' leading axes.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    return _rot3(gmst(jd), as_array(v_eci, "v_eci", tail=(3,)))


def ecef_to_eci(v_ecef: ArrayLike, jd: ArrayLike) -> np.ndarray:
    """Rotate Earth-fixed vectors to inertial (MOD) axes; inverse of :func:`eci_to_ecef`.

    Parameters
    ----------
    v_ecef : array_like, shape (..., 3)
        Vectors in Earth-fixed components (any unit).
    jd : array_like, shape (...)
        Julian dates (UT1), broadcast against the vectors' leading axes.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The vectors in inertial components (same unit).
    """
    return _rot3(-gmst(jd), as_array(v_ecef, "v_ecef", tail=(3,)))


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
    lat, lon = np.deg2rad(as_array(lat_deg, "lat_deg")), np.deg2rad(as_array(lon_deg, "lon_deg"))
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
