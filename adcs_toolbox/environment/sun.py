"""Sun direction by Vallado's low-precision algorithm (the paper's Eq. 7, corrected)."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.environment.frames import R_EARTH_KM
from adcs_toolbox.environment.time import DateLike, julian_centuries, julian_date
from adcs_toolbox.errors import ValidationError

__all__ = ["sun_direction", "sun_direction_jd", "sun_distance_au", "in_eclipse", "AU_KM"]

AU_KM = 149597870.7  # astronomical unit, km


def _ecliptic(jd):
    t = julian_centuries(jd)
    mean_longitude = np.deg2rad(280.4606184 + 36000.77005361 * t)
    mean_anomaly = np.deg2rad(357.5277233 + 35999.05034 * t)
    longitude = mean_longitude + np.deg2rad(1.914666471 * np.sin(mean_anomaly) + 0.019994643 * np.sin(2 * mean_anomaly))
    obliquity = np.deg2rad(23.439291 - 0.0130042 * t)
    return longitude, obliquity, mean_anomaly


def sun_direction_jd(jd) -> np.ndarray:
    """Unit vector from the Earth to the Sun at Julian dates ``jd`` (UT1), inertial (MOD).

    ``u = (cos λ, cos ε sin λ, sin ε sin λ)`` with the ecliptic longitude λ and the
    obliquity ε of Vallado's algorithm; accurate to about 0.01°.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    lam, eps, _ = _ecliptic(as_array(jd, "jd"))
    return np.stack((np.cos(lam), np.cos(eps) * np.sin(lam), np.sin(eps) * np.sin(lam)), axis=-1)


def sun_direction(dates: DateLike) -> np.ndarray:
    """Unit Earth-to-Sun vector at UTC instants, inertial frame (mean equator/equinox of date).

    Parameters
    ----------
    dates : datetime, str, sequence or datetime64 array
        UTC instants.

    Returns
    -------
    numpy.ndarray, shape (3,) for one instant, (..., 3) for a sequence of them
    """
    return sun_direction_jd(julian_date(dates))


def sun_distance_au(jd) -> np.ndarray:
    """Earth–Sun distance, AU, from the same algorithm."""
    _, _, m = _ecliptic(as_array(jd, "jd"))
    return 1.000140612 - 0.016708617 * np.cos(m) - 0.000139589 * np.cos(2 * m)


def in_eclipse(r_eci_km, sun_unit) -> np.ndarray:
    """Whether positions are in the Earth's cylindrical shadow.

    Parameters
    ----------
    r_eci_km : array_like, shape (..., 3)
        Spacecraft positions, km, inertial.
    sun_unit : array_like, shape (..., 3)
        Unit Earth-to-Sun vectors, same frame.

    Returns
    -------
    numpy.ndarray of bool, shape (...)
        True behind the Earth (``r·s < 0``) within one Earth radius of the shadow axis.

    Raises
    ------
    ValidationError
        A position within the Earth (``|r| < R_EARTH_KM``: the shadow test means nothing there; a unit
        vector passed as ``r_eci_km`` is the usual cause), or a ``sun_unit`` not of unit length.
    """
    r = as_array(r_eci_km, "r_eci_km", tail=(3,))
    s = as_array(sun_unit, "sun_unit", tail=(3,))
    inside = np.linalg.norm(r, axis=-1) < R_EARTH_KM
    if np.any(inside):
        first = r.reshape(-1, 3)[int(np.argmax(inside.reshape(-1)))]
        raise ValidationError(
            f"Expected `r_eci_km` outside the Earth (|r| >= {R_EARTH_KM} km), got {first.tolist()} "
            f"(|r| = {np.linalg.norm(first):.6g} km): positions are in km, not unit vectors."
        )
    norms = np.linalg.norm(s, axis=-1)
    if not np.all(np.abs(norms - 1.0) <= 1e-3):  # unit to float32 rounding and interpolation, not a raw vector
        raise ValidationError(
            f"Expected `sun_unit` of unit length, got lengths from {norms.min():.6g} to {norms.max():.6g}."
        )
    return _in_eclipse(r, s)


def _in_eclipse(r: np.ndarray, s: np.ndarray) -> np.ndarray:
    along = np.sum(r * s, axis=-1)
    perp = np.linalg.norm(r - along[..., None] * s, axis=-1)
    return (along < 0.0) & (perp < R_EARTH_KM)
