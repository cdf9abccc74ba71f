"""Geomagnetic field from the IGRF through ppigrf, in the inertial frame of date.

Package choice (compared on PyPI in 2026): **ppigrf** (pure numpy/pandas, ships the IGRF-14
and IGRF-13 coefficient files, maintained, vectorised over positions, tested by its authors
against NOAA's calculator); ``pyIGRF``/``pyigrf14`` (single-point loops, less used);
``igrf`` (Fortran build step); ``chaosmagpy`` (the CHAOS model, not the IGRF). The paper
used IGRF-11; the default here is the current generation, IGRF-14 (valid 1900–2030).
"""

from __future__ import annotations

import datetime as _dt
import importlib.util
import os

import numpy as np

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.environment.frames import ecef_to_eci, eci_to_ecef
from adcs_toolbox.environment.time import to_datetime
from adcs_toolbox.errors import ValidationError

__all__ = ["field_ecef", "field_eci", "coefficient_file", "MODELS"]

# ppigrf (and the pandas it imports at its top) loads at the first field evaluation: its coefficient files are found
# without importing it
_PPIGRF_FILES = os.path.dirname(importlib.util.find_spec("ppigrf").origin or "")  # type: ignore[union-attr]
MODELS = {
    "IGRF14": (os.path.join(_PPIGRF_FILES, "IGRF14.shc"), 1900.0, 2030.0),
    "IGRF13": (os.path.join(_PPIGRF_FILES, "IGRF13.shc"), 1900.0, 2025.0),
}


def _decimal_year(date: _dt.datetime) -> float:
    start = _dt.datetime(date.year, 1, 1)
    return date.year + (date - start).total_seconds() / (_dt.datetime(date.year + 1, 1, 1) - start).total_seconds()


def coefficient_file(model: str, date: _dt.datetime | str) -> str:
    """Path of the coefficient file of ``model``, after checking ``date`` is within its validity.

    Parameters
    ----------
    model : {"IGRF14", "IGRF13"}
        Coefficient generation.
    date : datetime or str
        UTC epoch the coefficients are wanted for.

    Returns
    -------
    str
        Path of the ``.shc`` coefficient file.
    """
    date = to_datetime(date)
    if model not in MODELS:
        raise ValidationError(f"Expected `model` in {sorted(MODELS)}, got {model!r}.")
    path, first, last = MODELS[model]
    year = _decimal_year(date)
    if not first <= year < last:
        raise ValidationError(
            f"`epoch` {date.isoformat()} is outside the validity of {model} ({first:.0f}–{last:.0f})."
        )
    return path


def field_ecef(r_ecef_km, date, *, model: str = "IGRF14") -> np.ndarray:
    """Main-field vector at Earth-fixed positions, Earth-fixed components, nT.

    Parameters
    ----------
    r_ecef_km : array_like, shape (N, 3)
        Earth-fixed positions, km (above the surface).
    date : datetime or str
        Epoch of the coefficients (UTC); one date for all positions.
    model : {"IGRF14", "IGRF13"}, keyword-only
        Coefficient generation.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
    """
    date = to_datetime(date)
    path = coefficient_file(model, date)
    r = np.atleast_2d(as_array(r_ecef_km, "r_ecef_km", tail=(3,)))
    radius = np.linalg.norm(r, axis=-1)
    if np.any(radius < 6356.0):
        raise ValidationError("Expected `r_ecef_km` above the Earth's surface (|r| >= 6356 km).")
    colat = np.arccos(np.clip(r[:, 2] / radius, -1, 1))
    lon = np.arctan2(r[:, 1], r[:, 0])
    import ppigrf

    b_r, b_t, b_p = ppigrf.igrf_gc(radius, np.rad2deg(colat), np.rad2deg(lon), date, coeff_fn=path)
    b_r, b_t, b_p = (np.asarray(b).reshape(-1) for b in (b_r, b_t, b_p))
    st, ct, sp, cp = np.sin(colat), np.cos(colat), np.sin(lon), np.cos(lon)
    e_r = np.stack((st * cp, st * sp, ct), axis=-1)
    e_t = np.stack((ct * cp, ct * sp, -st), axis=-1)
    e_p = np.stack((-sp, cp, np.zeros_like(sp)), axis=-1)
    return b_r[:, None] * e_r + b_t[:, None] * e_t + b_p[:, None] * e_p


def field_eci(r_eci_km, jd, date, *, model: str = "IGRF14") -> np.ndarray:
    """Main-field vector at inertial positions, inertial (MOD) components, nT.

    Parameters
    ----------
    r_eci_km : array_like, shape (N, 3)
        Inertial positions, km.
    jd : array_like, shape (N,)
        Julian dates (UT1) of the positions, for the Earth's rotation.
    date : datetime or str
        Epoch of the coefficients (the secular variation over a run is negligible).
    model : str, keyword-only
        Coefficient generation, see :func:`field_ecef`.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
    """
    jd = as_array(jd, "jd")
    return ecef_to_eci(field_ecef(eci_to_ecef(r_eci_km, jd), date, model=model), jd)
