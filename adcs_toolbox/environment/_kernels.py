"""The environment's per-step kernel: each run's row of its own table, interpolated.

Written as in :mod:`adcs_toolbox.core._kernels`: a loop over the runs, results into a
caller-supplied array, no allocation, no ``fastmath``, so a run's numbers depend only on
its own table; a table of one run is shared by all rows. ``NUMBA_DISABLE_JIT=1`` runs this
source as Python. The tests hold it to ``numpy.interp`` and to
:func:`adcs_toolbox.environment.in_eclipse`.
"""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core._kernels import kernel, unit_rows

__all__ = ["environment_rows"]


@kernel
def environment_rows(
    stacked: np.ndarray, slope: np.ndarray, k: int, w: float, r_earth_km: float, out: np.ndarray
) -> None:
    """Every run's environment row at ``w`` table steps after row ``k`` of its table.

    ``row = stacked[k] + w slope[k]`` (linear interpolation), the sun part scaled to unit
    length, and the cylindrical-shadow flag: 1 when ``r·s < 0`` and ``|r|² - (r·s)² < R²``
    (behind the Earth, within one Earth radius of the shadow axis), else 0.

    Parameters
    ----------
    stacked : numpy.ndarray, shape (N, R, 10)
        Each run's table rows ``(r km, sun, field nT, free)`` at the table times; R = 1
        (one table for all runs) or the batch.
    slope : numpy.ndarray, shape (N - 1, R, 10)
        Row differences, ``stacked[k + 1] - stacked[k]``.
    k : int
        Table row before the instant.
    w : float
        Fraction of a table step after row ``k``, in [0, 1].
    r_earth_km : float
        Radius of the shadow cylinder, km.
    out : numpy.ndarray, shape (B, 10)
        Written: position (km), unit sun vector, field (nT), shadow flag.
    """
    for b in range(out.shape[0]):
        j = b if stacked.shape[1] > 1 else 0
        for c in range(9):
            out[b, c] = stacked[k, j, c] + w * slope[k, j, c]
    unit_rows(out[:, 3:6], out[:, 3:6])
    radius2 = r_earth_km * r_earth_km
    for b in range(out.shape[0]):
        r1, r2, r3 = out[b, 0], out[b, 1], out[b, 2]
        along = r1 * out[b, 3] + r2 * out[b, 4] + r3 * out[b, 5]
        out[b, 9] = 1.0 if along < 0.0 and (r1 * r1 + r2 * r2 + r3 * r3) - along * along < radius2 else 0.0
