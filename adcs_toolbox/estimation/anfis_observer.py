"""The paper's ANFIS observer (§4.2, Figure 3): sensor data in, attitude and rates out.

Output parameterisation: the attitude is learned as the rotation vector ``δθ`` (rad) of
the body relative to the *commanded* attitude, ``q = q_cmd ⊗ exp(δθ)``. Near the operating
point this is smooth and one-to-one: no quaternion sign ambiguity (``q`` and ``-q``
would be two targets for one input) and no Euler-angle singularity; rates are the
body rates (rad/s).

Inputs (15): the measured sun and field directions in body axes (6), the same reference
directions rotated into the commanded frame, ``C(q_cmd) r`` (6) — so the model sees how
far each measurement is from where it would be at the commanded attitude, which is
nearly linear in ``δθ`` and suits first-order Takagi–Sugeno rules — and the gyro (3).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import (
    _unit_quat,
    as_unit_quat,
    inertial_to_body,
    quat_error,
    quat_exp,
    quat_multiply,
    unit_vectors,
)
from adcs_toolbox.core.validation import as_vector_batch, positive_int
from adcs_toolbox.environment.block import EnvironmentTable
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.sensors.gyro import RateGyro
from adcs_toolbox.sensors.magnetometer import Magnetometer
from adcs_toolbox.sensors.ports import GYRO_PORT, VECTOR_OBSERVATION_PORTS
from adcs_toolbox.sensors.sun_sensor import SunSensor
from adcs_toolbox.sim.block import Block, Port, StepContext
from adcs_toolbox.sim.blocks import Constant
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate

__all__ = [
    "observer_features",
    "rotation_vector",
    "from_rotation_vector",
    "generate_observer_data",
    "ANFISObserver",
    "N_FEATURES",
]

N_FEATURES = 15


def _unit(v):  # used by generate_observer_data, which moves to adcs_toolbox.experiments.datasets
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 0, norm, 1.0)


def rotation_vector(q: ArrayLike, q_cmd: ArrayLike) -> np.ndarray:
    """Rotation vector of the attitude relative to the command, the shorter rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Attitudes, unit quaternions (scalar last).
    q_cmd : array_like, shape (..., 4)
        Commanded attitudes; broadcast against ``q``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``δθ`` (rad, body axes) with ``q = q_cmd ⊗ exp(δθ)``, ``|δθ| <= π``.
    """
    e = quat_error(q, q_cmd)  # q_cmd* ⊗ q with e4 >= 0
    s = np.linalg.norm(e[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, e[..., 3:4])
    return e[..., :3] * np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0)


def from_rotation_vector(dtheta: ArrayLike, q_cmd: ArrayLike) -> np.ndarray:
    """The attitude a rotation vector away from the command, ``q_cmd ⊗ exp(δθ)``.

    Parameters
    ----------
    dtheta : array_like, shape (..., 3)
        Rotation vectors ``δθ``, rad, body axes.
    q_cmd : array_like, shape (4,) or (..., 4)
        Commanded attitude(s), unit quaternions (scalar last).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar last.
    """
    dq = quat_exp(dtheta, 1.0)  # the rotation by δθ: ω = δθ over 1 s
    return quat_multiply(np.broadcast_to(q_cmd, dq.shape), dq)


def observer_features(
    sun_body: ArrayLike,
    mag_dir: ArrayLike,
    sun_eci: ArrayLike,
    mag_eci: ArrayLike,
    omega_meas: ArrayLike,
    q_cmd: ArrayLike,
) -> np.ndarray:
    """The 15 observer inputs from sensor readings and reference vectors.

    Parameters
    ----------
    sun_body, mag_dir : array_like, shape (B, 3)
        Measured sun and field directions, body axes (unit).
    sun_eci : array_like, shape (B, 3)
        Sun direction, inertial axes.
    mag_eci : array_like, shape (B, 3)
        Field, inertial axes, nT (only its direction is used).
    omega_meas : array_like, shape (B, 3)
        Gyro readings, rad/s.
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last).

    Returns
    -------
    numpy.ndarray, shape (B, 15)
        ``[sun_body, mag_dir, C(q_cmd) sun_eci/|.|, C(q_cmd) mag_eci/|.|, omega_meas]``.
    """
    qc = np.broadcast_to(q_cmd, (np.shape(sun_body)[0], 4))
    return np.concatenate(
        (
            sun_body,
            mag_dir,
            inertial_to_body(qc, unit_vectors(sun_eci)),
            inertial_to_body(qc, unit_vectors(mag_eci)),
            omega_meas,
        ),
        axis=1,
    )


def generate_observer_data(
    orbit,
    epoch,
    q_cmd,
    *,
    n_times: int = 24,
    per_time: int = 400,
    max_angle_deg: float = 25.0,
    max_rate_radps: float = 0.1,
    mag_noise_nT: float = 100.0,
    sun_noise_deg: float = 0.1,
    gyro_noise_radps: float = 5e-4,
    noise_levels=(0.0, 0.5, 1.0, 1.5),
    seed: int = 0,
) -> tuple:
    """Training data for the observer from many simulated situations.

    ``n_times`` instants spread over one orbit (so the sun and field directions, and the
    angle between them, vary as along the orbit) × ``per_time`` attitudes within
    ``max_angle_deg`` of the command and rates within ``±max_rate_radps``. The samples are
    split evenly over ``noise_levels`` (multiples of the given sensor noise), so the model
    sees quiet and noisy readings. The sensors are the toolbox's sensor blocks, run by the
    engine (one step, every sample a run).

    Returns
    -------
    tuple of numpy.ndarray
        ``(X (n, 15), y (n, 6) = [δθ (rad), ω (rad/s)])`` with ``n = n_times · per_time``.
    """
    n_times = positive_int(n_times, "n_times")
    per_time = positive_int(per_time, "per_time")
    q_cmd = _unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]
    rng = np.random.default_rng(seed)
    table = EnvironmentTable(orbit, epoch, orbit.period_s, step_s=orbit.period_s / n_times)
    idx = np.repeat(np.arange(n_times), per_time)
    n = idx.size
    direction = _unit(rng.normal(size=(n, 3)))
    dtheta = direction * np.deg2rad(max_angle_deg) * rng.uniform(0, 1, size=(n, 1)) ** (1 / 3)
    q = from_rotation_vector(dtheta, q_cmd)
    omega = rng.uniform(-max_rate_radps, max_rate_radps, size=(n, 3))
    level = np.arange(n) % len(noise_levels)
    features = np.empty((n, N_FEATURES))
    for k, factor in enumerate(noise_levels):
        rows = np.flatnonzero(level == k)
        blocks = [
            Constant("att", "q", q[rows]),
            Constant("rate", "omega", omega[rows]),
            Constant("sun", "sun_eci", table.sun_eci[idx[rows]]),
            Constant("field", "mag_eci", table.mag_eci_nT[idx[rows]]),
            Magnetometer(noise_std_nT=mag_noise_nT * factor),
            SunSensor(noise_std_deg=sun_noise_deg * factor),
            RateGyro(noise_std_radps=gyro_noise_radps * factor, bias_walk_radps_per_sqrt_s=0.0),
        ]
        s = simulate(Diagram(blocks), 0.01, 0.01, batch=rows.size, seed=seed + k).signals
        features[rows] = observer_features(
            s["sun_body"][:, 0],
            s["mag_dir"][:, 0],
            table.sun_eci[idx[rows]],
            table.mag_eci_nT[idx[rows]],
            s["omega_meas"][:, 0],
            q_cmd,
        )
    return features, np.concatenate((dtheta, omega), axis=1)


class ANFISObserver(Block):
    """A fitted ANFIS (15 inputs, 6 outputs) as an attitude and rate observer block.

    Parameters
    ----------
    model : ANFISRegressor or any regressor
        Trained on :func:`generate_observer_data` (15 features, outputs ``[δθ, ω]``).
    q_cmd : array_like, shape (4,)
        The commanded attitude the model was trained around.
    name : str
        Block name (default ``"anfis_observer"``).

    ==============  =====  =====  ===================================
    port            shape  unit   meaning
    ==============  =====  =====  ===================================
    in  sun_body    (3,)   -      measured sun direction, body axes
    in  mag_dir     (3,)   -      measured field direction, body axes
    in  sun_eci     (3,)   -      sun direction, inertial axes
    in  mag_eci     (3,)   nT     field, inertial axes
    in  omega_meas  (3,)   rad/s  gyro reading
    out q_est       (4,)   -      attitude estimate
    out omega_est   (3,)   rad/s  rate estimate
    ==============  =====  =====  ===================================
    """

    inputs = (*VECTOR_OBSERVATION_PORTS, GYRO_PORT)
    outputs = (
        Port("q_est", (4,), "-", "attitude estimate"),
        Port("omega_est", (3,), "rad/s", "body-rate estimate"),
    )

    def __init__(self, model: Any, q_cmd: ArrayLike, *, name: str = "anfis_observer") -> None:
        super().__init__(name)
        if not callable(getattr(model, "predict", None)):
            raise InputTypeError(f"Expected `model` to have predict(), got {type(model).__name__}.")
        n_in = getattr(model, "n_features_in_", N_FEATURES)
        n_out = getattr(model, "n_outputs_", 6)
        if n_in != N_FEATURES or n_out != 6:
            raise ShapeError(f"Expected a model trained for {N_FEATURES} inputs and 6 outputs, got {n_in} and {n_out}.")
        self.model = model
        self.q_cmd = as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Attitude and rate from this sample's readings.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, 0)
            No state.
        u : mapping of str to numpy.ndarray
            Observations, references and the gyro reading (port table).
        ctx : StepContext
            Unused.

        Returns
        -------
        dict
            ``q_est`` (B, 4) and ``omega_est`` (B, 3), rad/s.
        """
        features = observer_features(
            u["sun_body"], u["mag_dir"], u["sun_eci"], u["mag_eci"], u["omega_meas"], self.q_cmd
        )
        pred = np.asarray(self.model.predict(features)).reshape(-1, 6)
        return {"q_est": from_rotation_vector(pred[:, :3], self.q_cmd), "omega_est": pred[:, 3:]}
