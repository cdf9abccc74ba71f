"""TRIAD: attitude from two vector observations (Black 1964; Markley & Crassidis §5.2)."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core import compiled
from adcs_toolbox.core.attitude import _cross, _dcm_to_quat
from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation._compiled_triad import triad_estimate
from adcs_toolbox.sensors.ports import VALIDITY_PORTS, VECTOR_OBSERVATION_PORTS
from adcs_toolbox.sim.block import Block, Port

__all__ = ["triad", "TriadEstimator"]

_MIN_SINE = 1e-6  # |v1 × v2| below which two unit vectors are treated as parallel


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]


def _frame(v1: np.ndarray, v2: np.ndarray) -> tuple:
    """Orthonormal triad [t1 t2 t3] (as columns) and the sine between v1 and v2.

    ``t2 = t1 × v2 / |t1 × v2|`` and ``t3 = t1 × t2 = ((t1·v2) t1 - v2) / |t1 × v2|``
    (the double cross product expanded: one cross product instead of two).
    """
    t1 = v1 / _norm(v1)
    cross = _cross(t1, v2)
    size = _norm(cross)
    sine = size / _norm(v2)
    inverse = 1.0 / np.where(size > 0, size, 1.0)
    t3 = np.einsum("...i,...i->...", t1, v2)[..., None] * t1
    t3 -= v2
    return np.stack((t1, cross * inverse, t3 * inverse), axis=-1), sine[..., 0]


def _shared_rows(v: np.ndarray) -> bool:
    """True for a zero-stride ``(B, 3)`` view: one vector common to all runs."""
    return v.ndim == 2 and v.strides[0] == 0


def _triad(b1, b2, r1, r2):
    """Quaternions and validity (no argument checks); invalid rows get the identity."""
    with np.errstate(invalid="ignore", divide="ignore"):
        mb, sb = _frame(b1, b2)
        if _shared_rows(r1) and _shared_rows(r2):  # the environment's vectors: one inertial triad for all runs
            mr, sr = _frame(r1[:1], r2[:1])
        else:
            mr, sr = _frame(r1, r2)
    valid = (sb > _MIN_SINE) & (sr > _MIN_SINE) & np.isfinite(sb) & np.isfinite(sr)
    c = mb @ np.swapaxes(mr, -1, -2)  # inertial -> body
    if not valid.all():
        c = np.where(valid[..., None, None], c, np.eye(3))
    return _dcm_to_quat(c), valid


def triad(b1, b2, r1, r2) -> np.ndarray:
    """Attitude from two body-frame observations of two known inertial directions.

    Parameters
    ----------
    b1, b2 : array_like, shape (..., 3)
        Observed directions in body axes; ``b1`` is the more accurate one (it is matched
        exactly), e.g. the sun.
    r1, r2 : array_like, shape (..., 3)
        The same directions in inertial axes.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Attitude quaternions (scalar last) with ``b1 = C(q) r1`` exactly.

    Raises
    ------
    ValidationError
        If a pair is zero, parallel or anti-parallel (the attitude is then not
        determined).
    """
    arrays = [as_array(v, n, tail=(3,)) for v, n in ((b1, "b1"), (b2, "b2"), (r1, "r1"), (r2, "r2"))]
    for v, n in zip(arrays, ("b1", "b2", "r1", "r2")):
        if np.any(np.linalg.norm(v, axis=-1) == 0):
            raise ValidationError(f"Expected `{n}` to be non-zero vectors.")
    q, valid = _triad(*np.broadcast_arrays(*arrays))
    if not np.all(valid):
        raise ValidationError(
            "Expected non-parallel vector pairs (b1, b2) and (r1, r2); a pair is parallel or anti-parallel, "
            "so the attitude is not determined."
        )
    return q


class TriadEstimator(Block):
    """TRIAD from the sun sensor (primary) and magnetometer, as a block.

    When a sample cannot give an attitude (sun or field invalid, or the two directions
    parallel) the block holds its last valid estimate and reports ``att_valid = 0``.

    =============  =====  ====  ========================================
    port           shape  unit  meaning
    =============  =====  ====  ========================================
    in  sun_body   (3,)   -     measured sun direction, body axes
    in  mag_dir    (3,)   -     measured field direction, body axes
    in  sun_eci    (3,)   -     sun direction, inertial axes
    in  mag_eci    (3,)   nT    field, inertial axes
    in  sun_valid  (1,)   -     sun sample validity (default 1)
    in  mag_valid  (1,)   -     magnetometer sample validity (default 1)
    out q_est      (4,)   -     estimated attitude quaternion
    out att_valid  (1,)   -     1 if ``q_est`` comes from this sample
    =============  =====  ====  ========================================
    """

    inputs = (*VECTOR_OBSERVATION_PORTS, *VALIDITY_PORTS)
    outputs = (
        Port("q_est", (4,), "-", "estimated attitude quaternion, body w.r.t. inertial"),
        Port("att_valid", (1,), "-", "1 when this sample gave the estimate"),
    )
    n_states = 4

    def __init__(self, *, name: str = "triad"):
        super().__init__(name)

    def initial_state(self, batch, rng):
        """Last valid estimate; identity until the first valid sample."""
        x = np.zeros((batch, 4))
        x[:, 3] = 1.0
        return x

    def output(self, t, x, u):
        """Estimate of this sample, or the held one."""
        if compiled.enabled():
            q, valid = np.empty_like(x), np.empty((x.shape[0], 1))
            r1, r2 = u["sun_eci"], u["mag_eci"]
            triad_estimate(
                u["sun_body"],
                u["mag_dir"],
                r1,
                r2,
                _shared_rows(r1) and _shared_rows(r2),
                u["sun_valid"],
                u["mag_valid"],
                x,
                _MIN_SINE,
                q,
                valid,
            )
            return {"q_est": q, "att_valid": valid}
        q, valid = _triad(u["sun_body"], u["mag_dir"], u["sun_eci"], u["mag_eci"])
        valid = valid & (u["sun_valid"][:, 0] > 0.5) & (u["mag_valid"][:, 0] > 0.5)
        return {"q_est": np.where(valid[:, None], q, x), "att_valid": valid[:, None].astype(float)}

    update_uses_output = True

    def update(self, t, x, u, dt, y=None):
        """Remember the latest valid estimate (this step's output)."""
        return y["q_est"]
