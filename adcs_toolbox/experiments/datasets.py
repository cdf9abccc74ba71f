"""Training data sets: the ANFIS observer's sensor situations and the PID teacher's closed loops.

Data generation runs the engine, so it lives here in the experiments layer, not in the
block packages whose models it trains. Held-out (validation) sets are drawn with
:func:`held_out_seed` of the training seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.controllers.anfis_controller import controller_features
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.attitude import as_unit_quat, unit_vectors
from adcs_toolbox.core.validation import as_vector_batch, positive_int
from adcs_toolbox.design.cost import training_conditions
from adcs_toolbox.environment.block import EnvironmentTable
from adcs_toolbox.environment.orbit import KeplerOrbit
from adcs_toolbox.estimation.anfis_observer import N_FEATURES, from_rotation_vector, observer_features
from adcs_toolbox.experiments.scenario import Scenario
from adcs_toolbox.experiments.systems import SystemSpec, build_system
from adcs_toolbox.sensors.gyro import RateGyro
from adcs_toolbox.sensors.magnetometer import Magnetometer
from adcs_toolbox.sensors.sun_sensor import SunSensor
from adcs_toolbox.sim.blocks import Constant
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate

__all__ = ["generate_observer_data", "pid_teacher_data", "TeacherData", "held_out_seed", "HELD_OUT_SEED_OFFSET"]

HELD_OUT_SEED_OFFSET = 1000  # a held-out set of seed s is drawn with seed s + 1000


def held_out_seed(seed: int) -> int:
    """The seed of the held-out (validation) set beside a training set.

    Parameters
    ----------
    seed : int
        The training set's seed.

    Returns
    -------
    int
        ``seed + HELD_OUT_SEED_OFFSET``.
    """
    return seed + HELD_OUT_SEED_OFFSET


def _readings(table, idx, q, omega, q_cmd, noise: tuple, noise_levels: tuple, seed: int) -> np.ndarray:
    """The observer features of every sample, its sensors run by the engine at its noise level."""
    mag_noise_nT, sun_noise_deg, gyro_noise_radps = noise
    n = idx.size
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
    return features


def generate_observer_data(
    orbit: KeplerOrbit,
    epoch: str,
    q_cmd: ArrayLike,
    *,
    n_times: int = 24,
    per_time: int = 400,
    max_angle_deg: float = 25.0,
    max_rate_radps: float = 0.1,
    mag_noise_nT: float = 100.0,
    sun_noise_deg: float = 0.1,
    gyro_noise_radps: float = 5e-4,
    noise_levels: tuple = (0.0, 0.5, 1.0, 1.5),
    seed: int = 0,
) -> tuple:
    """Training data for the ANFIS observer from many simulated situations.

    ``n_times`` instants spread over one orbit (so the sun and field directions, and the
    angle between them, vary as along the orbit) × ``per_time`` attitudes within
    ``max_angle_deg`` of the command and rates within ``±max_rate_radps``. The samples are
    split evenly over ``noise_levels`` (multiples of the given sensor noise), so the model
    sees quiet and noisy readings. The sensors are the toolbox's sensor blocks, run by the
    engine (one step, every sample a run).

    Parameters
    ----------
    orbit : KeplerOrbit
        The orbit (one period is sampled).
    epoch : str
        UTC instant of t = 0, ISO 8601.
    q_cmd : array_like, shape (4,)
        Commanded attitude the observer is trained around (unit quaternion, scalar last).
    n_times, per_time : int, keyword-only
        Instants along the orbit, and attitudes per instant.
    max_angle_deg : float, keyword-only
        Largest attitude offset from the command, degrees (uniform in the ball).
    max_rate_radps : float, keyword-only
        Rates uniform in ``±max_rate_radps`` per axis, rad/s.
    mag_noise_nT, sun_noise_deg, gyro_noise_radps : float, keyword-only
        Sensor noise at level 1: nT per axis, degrees, rad/s.
    noise_levels : tuple of float, keyword-only
        Multiples of the sensor noise the samples are split over.
    seed : int, keyword-only
        Seed of the draws (level ``k`` simulates with seed ``seed + k``).

    Returns
    -------
    tuple of numpy.ndarray
        ``(X (n, 15), y (n, 6) = [δθ (rad), ω (rad/s)])`` with ``n = n_times · per_time``.
    """
    n_times = positive_int(n_times, "n_times")
    per_time = positive_int(per_time, "per_time")
    q_cmd = as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]
    rng = np.random.default_rng(seed)
    table = EnvironmentTable(orbit, epoch, orbit.period_s, step_s=orbit.period_s / n_times)
    idx = np.repeat(np.arange(n_times), per_time)
    n = idx.size
    direction = unit_vectors(rng.normal(size=(n, 3)))
    dtheta = direction * np.deg2rad(max_angle_deg) * rng.uniform(0, 1, size=(n, 1)) ** (1 / 3)
    q = from_rotation_vector(dtheta, q_cmd)
    omega = rng.uniform(-max_rate_radps, max_rate_radps, size=(n, 3))
    noise = (mag_noise_nT, sun_noise_deg, gyro_noise_radps)
    features = _readings(table, idx, q, omega, q_cmd, noise, noise_levels, seed)
    return features, np.concatenate((dtheta, omega), axis=1)


@dataclass(frozen=True)
class TeacherData:
    """Samples of PID closed loops, flattened over runs and time.

    Attributes
    ----------
    controller_features : numpy.ndarray, shape (n, 6)
        The ANFIS controller's inputs ``[q_e, ω]`` (true states).
    torque : numpy.ndarray, shape (n, 3)
        The PID's torque command, N·m (the target).
    sensor_features : numpy.ndarray, shape (n, 15)
        The integrated ANFIS's inputs from the noisy sensors that flew along.
    """

    controller_features: np.ndarray
    torque: np.ndarray
    sensor_features: np.ndarray


def pid_teacher_data(scenario: Scenario, gains: PIDGains, n_runs: int, *, seed: int) -> TeacherData:
    """PID closed loops from seeded initial conditions, the teacher of the ANFIS models (§4.1).

    The PID acts on true states while the (noisy) sensors record what it would see.

    Parameters
    ----------
    scenario : Scenario
        Case, run length and step, sensors.
    gains : PIDGains
        The teacher's gains.
    n_runs : int
        Initial conditions (:func:`~adcs_toolbox.design.cost.training_conditions`).
    seed : int, keyword-only
        Seed of the initial conditions and of the sensor noise.

    Returns
    -------
    TeacherData
        ``n_runs · (steps + 1)`` samples.
    """
    q0, omega0 = training_conditions(n_runs, seed=seed)
    spec = SystemSpec("pid", "truth", record_sensors=True)
    diagram = build_system(spec, scenario, gains=gains, q0=q0, omega0=omega0)
    s = simulate(diagram, scenario.t_final_s, scenario.dt_s, batch=q0.shape[0], seed=seed).signals
    return TeacherData(
        controller_features=controller_features(s["plant.q"], s["plant.omega"], scenario.q_cmd).reshape(-1, 6),
        torque=s["controller.torque"].reshape(-1, 3),
        sensor_features=observer_features(
            s["sun_body"].reshape(-1, 3),
            s["mag_dir"].reshape(-1, 3),
            s["sun_eci"].reshape(-1, 3),
            s["mag_eci"].reshape(-1, 3),
            s["omega_meas"].reshape(-1, 3),
            scenario.q_cmd,
        ),
    )
