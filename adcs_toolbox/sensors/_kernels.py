"""The sensors' per-step kernels: one per sensor, a loop over the runs.

Each kernel does a sensor's whole sample for every run: the rotation into body axes
(``v_B = C(q) v_I`` by :func:`adcs_toolbox.core._kernels.rotate`), the noise, and the
validity of the sample. The noise is drawn by the block (seeded streams, one per run)
and passed in, so a run's numbers depend only on its own row.

Written as in :mod:`adcs_toolbox.core._kernels`: per-run loops over ``(B, k)`` arrays,
results into caller-supplied arrays, no allocation, no ``fastmath``; an input with one
row (``(1, k)``) is shared by all runs. ``NUMBA_DISABLE_JIT=1`` runs this source as Python.
The textbook forms the tests hold them to are in ``tests/reference/sensors.py``.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core._kernels import kernel, rotate, unit_rows

__all__ = ["tilt", "magnetometer_sample", "sun_sensor_sample"]


@kernel
def tilt(s1, s2, s3, n1, n2, n3):
    """Unit vector ``s`` tilted by the part of the noise ``n`` normal to it, as a 3-tuple.

    ``s' = (s + n⊥) / |s + n⊥|`` with ``n⊥ = n - (n·s) s``. For ``n`` normal with σ per
    axis, ``n⊥`` is an isotropic 2-D normal in the plane normal to ``s``, so the tangent
    of the angular error is Rayleigh(σ) distributed (``tan²(error) / σ²`` is chi-square
    with 2 degrees of freedom; for σ = 0.1° tangent and angle differ by 1e-6 relative).
    """
    along = n1 * s1 + n2 * s2 + n3 * s3
    t1 = s1 + (n1 - along * s1)
    t2 = s2 + (n2 - along * s2)
    t3 = s3 + (n3 - along * s3)
    norm = math.sqrt(t1 * t1 + t2 * t2 + t3 * t3)
    return t1 / norm, t2 / norm, t3 / norm


@kernel
def magnetometer_sample(
    q: np.ndarray,
    field: np.ndarray,
    bias: np.ndarray,
    noise: np.ndarray,
    draw: np.ndarray,
    p_drop: float,
    held: np.ndarray,
    taken: np.ndarray,
    dropped: bool,
    stuck: bool,
    reading: np.ndarray,
    direction: np.ndarray,
    valid: np.ndarray,
) -> None:
    """One magnetometer sample of every run: ``B_B = C(q) B_I + b + n`` (the paper's Eq. 4) and its direction (Eq. 6).

    Parameters
    ----------
    q : numpy.ndarray, shape (B, 4) or (1, 4)
        True attitude quaternions, scalar last.
    field : numpy.ndarray, shape (B, 3) or (1, 3)
        Field ``B_I`` in inertial axes, nT.
    bias : numpy.ndarray, shape (1, 3)
        Constant bias ``b``, body axes, nT (zeros: none added).
    noise : numpy.ndarray, shape (B, 3) or (1, 3)
        White noise ``n`` of this sample, nT (one zero row: none added).
    draw : numpy.ndarray, shape (B, 1) or (1, 1)
        Uniform draws in [0, 1) of this sample: it is dropped where ``draw < p_drop``.
    p_drop : float
        Dropout probability (0: no sample dropped).
    held, taken : numpy.ndarray, shapes (B, 3) and (B, 1)
        With ``stuck``: the last reading before the fault (nT) and whether one was taken.
    dropped : bool
        The sensor has failed (dropout fault): every reading zero and invalid.
    stuck : bool
        The sensor is stuck: runs that took a reading repeat it (still valid).
    reading, direction, valid : numpy.ndarray, shapes (B, 3), (B, 3), (B, 1)
        Out: the measured field (nT, zero when invalid), its unit direction (zero for a
        zero reading) and the validity flag.
    """
    for b in range(reading.shape[0]):
        i = b if q.shape[0] > 1 else 0
        k = b if field.shape[0] > 1 else 0
        m = b if noise.shape[0] > 1 else 0
        x1, x2, x3 = rotate(q[i, 0], q[i, 1], q[i, 2], q[i, 3], field[k, 0], field[k, 1], field[k, 2])
        x1, x2, x3 = x1 + bias[0, 0], x2 + bias[0, 1], x3 + bias[0, 2]
        x1, x2, x3 = x1 + noise[m, 0], x2 + noise[m, 1], x3 + noise[m, 2]
        ok = 0.0 if dropped or draw[b if draw.shape[0] > 1 else 0, 0] < p_drop else 1.0
        if ok == 0.0:
            x1, x2, x3 = 0.0, 0.0, 0.0
        if stuck and taken[b, 0] > 0.5:
            x1, x2, x3 = held[b, 0], held[b, 1], held[b, 2]
        reading[b, 0], reading[b, 1], reading[b, 2] = x1, x2, x3
        valid[b, 0] = ok
    unit_rows(reading, direction)


@kernel
def sun_sensor_sample(
    q: np.ndarray,
    sun: np.ndarray,
    noise: np.ndarray,
    noisy: bool,
    eclipse: np.ndarray,
    boresight: np.ndarray,
    in_view: bool,
    cos_fov: float,
    draw: np.ndarray,
    p_drop: float,
    failed: bool,
    out: np.ndarray,
    valid: np.ndarray,
) -> None:
    """One sun-sensor sample of every run: ``u_S^B = C(q) u_S^I`` tilted by the noise (the paper's Eq. 8).

    The sample is valid outside the Earth's shadow, inside the field of view
    (``u_S^B · boresight >= cos(half angle)``), when not dropped and the sensor has not
    failed; an invalid sample reads zero.

    Parameters
    ----------
    q : numpy.ndarray, shape (B, 4) or (1, 4)
        True attitude quaternions, scalar last.
    sun : numpy.ndarray, shape (B, 3) or (1, 3)
        Unit sun vector, inertial axes.
    noise : numpy.ndarray, shape (B, 3)
        Angular noise of this sample, rad per axis (see :func:`tilt`).
    noisy : bool
        Apply the noise (False for a noise-free sensor).
    eclipse : numpy.ndarray, shape (B, 1) or (1, 1)
        1.0 in the Earth's shadow.
    boresight : numpy.ndarray, shape (3,)
        Unit boresight, body axes.
    in_view : bool
        Check the field of view (False for a sensor that sees the whole sky).
    cos_fov : float
        Cosine of the field of view's half angle.
    draw : numpy.ndarray, shape (B, 1) or (1, 1)
        Uniform draws in [0, 1) of this sample: it is dropped where ``draw < p_drop``.
    p_drop : float
        Dropout probability (0: no sample dropped).
    failed : bool
        The sensor has failed (dropout fault).
    out, valid : numpy.ndarray, shapes (B, 3) and (B, 1)
        Out: the measured unit sun vector (zero when invalid) and the validity flag.
    """
    for b in range(out.shape[0]):
        i = b if q.shape[0] > 1 else 0
        k = b if sun.shape[0] > 1 else 0
        s1, s2, s3 = rotate(q[i, 0], q[i, 1], q[i, 2], q[i, 3], sun[k, 0], sun[k, 1], sun[k, 2])
        if noisy:
            s1, s2, s3 = tilt(s1, s2, s3, noise[b, 0], noise[b, 1], noise[b, 2])
        ok = eclipse[b if eclipse.shape[0] > 1 else 0, 0] < 0.5 and not failed
        ok = ok and draw[b if draw.shape[0] > 1 else 0, 0] >= p_drop
        if in_view:
            ok = ok and s1 * boresight[0] + s2 * boresight[1] + s3 * boresight[2] >= cos_fov
        if ok:
            out[b, 0], out[b, 1], out[b, 2] = s1, s2, s3
            valid[b, 0] = 1.0
        else:
            out[b, 0], out[b, 1], out[b, 2] = 0.0, 0.0, 0.0
            valid[b, 0] = 0.0
