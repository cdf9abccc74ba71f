"""Closed loops of the paper's spacecraft: on true states, and through the sensors."""

from __future__ import annotations

from adcs_toolbox.actuators.pwpf import PWPFModulator
from adcs_toolbox.actuators.thrusters import Thrusters
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.environment.block import OrbitEnvironment
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.estimation.triad import TriadEstimator
from adcs_toolbox.experiments.scenario import Scenario, SensorNoise
from adcs_toolbox.sensors.gyro import RateGyro
from adcs_toolbox.sensors.magnetometer import Magnetometer
from adcs_toolbox.sensors.sun_sensor import SunSensor
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate
from adcs_toolbox.sim.result import SimulationResult

__all__ = ["pd_loop", "sensor_blocks", "sensor_loop", "build_loop", "run_pd_loop", "FEEDBACKS", "MODULATORS"]

FEEDBACKS = ("truth", "sensors")
MODULATORS = ("none", "pwpf")


def _check(scenario) -> Scenario:
    if not isinstance(scenario, Scenario):
        raise InputTypeError(f"Expected `scenario` to be a Scenario, got {type(scenario).__name__}.")
    return scenario


def _controller(scenario: Scenario, gains: PIDGains | None) -> QuaternionPID:
    if gains is None:
        gains = PIDGains.from_natural_frequency(scenario.inertia_kgm2, scenario.omega_n_radps, scenario.zeta)
    return QuaternionPID(gains, scenario.q_cmd, scenario.torque_max_nm)


def _plant(scenario: Scenario) -> RigidBody:
    return RigidBody(scenario.inertia_kgm2, scenario.q0, scenario.omega0_radps)


def pd_loop(scenario: Scenario, gains: PIDGains | None = None) -> Diagram:
    """Plant and quaternion PD (or PID) on true states.

    Parameters
    ----------
    scenario : Scenario
        Inertia, initial and desired states, torque limit.
    gains : PIDGains, optional
        Controller gains; default the scenario's PD design.

    Returns
    -------
    Diagram
        Blocks ``plant`` (:class:`RigidBody`) and ``controller`` (:class:`QuaternionPID`).
    """
    scenario = _check(scenario)
    return Diagram([_plant(scenario), _controller(scenario, gains)])


def sensor_blocks(scenario: Scenario, noise: SensorNoise | None = None) -> list:
    """Environment and sensor blocks of a scenario (environment, magnetometer, sun sensor, gyro).

    Parameters
    ----------
    scenario : Scenario
        Orbit, epoch, field model and sensor errors.
    noise : SensorNoise, optional
        Overrides ``scenario.sensors`` (e.g. ``scenario.sensors.noise_free()``).
    """
    scenario = _check(scenario)
    n = scenario.sensors if noise is None else noise
    return [
        OrbitEnvironment(scenario.orbit, scenario.epoch, scenario.t_final_s, model=scenario.field_model),
        Magnetometer(noise_std_nT=n.mag_noise_nT, bias_nT=n.mag_bias_nT),
        SunSensor(noise_std_deg=n.sun_noise_deg, fov_half_angle_deg=n.sun_fov_half_angle_deg),
        RateGyro(
            noise_std_radps=n.gyro_noise_radps,
            bias_radps=n.gyro_bias_radps,
            bias_std_radps=n.gyro_bias_std_radps,
            bias_walk_radps_per_sqrt_s=n.gyro_bias_walk_radps_per_sqrt_s,
        ),
    ]


def sensor_loop(scenario: Scenario, gains: PIDGains | None = None, *, noise: SensorNoise | None = None) -> Diagram:
    """Plant, environment, sensors, TRIAD and PD: the controller sees only measurements.

    The controller reads the TRIAD attitude (sun sensor primary, magnetometer secondary)
    and the gyro rate.
    """
    scenario = _check(scenario)
    blocks = [_plant(scenario), *sensor_blocks(scenario, noise), TriadEstimator(), _controller(scenario, gains)]
    return Diagram(blocks, connections={"controller.q": "triad.q_est", "controller.omega": "gyro.omega_meas"})


def build_loop(
    scenario: Scenario,
    gains: PIDGains | None = None,
    *,
    feedback: str = "truth",
    modulator: str = "none",
    noise: SensorNoise | None = None,
) -> Diagram:
    """The scenario's closed loop, from true states or sensors, with continuous torque or thrusters.

    Parameters
    ----------
    scenario : Scenario
        The case.
    gains : PIDGains, optional
        Default: the scenario's PD design.
    feedback : {"truth", "sensors"}
        The controller reads true states, or TRIAD + gyro measurements.
    modulator : {"none", "pwpf"}
        ``"pwpf"`` puts a PWPF modulator and ON/OFF thrusters of torque ``M_c,max``
        between the controller and the plant.
    noise : SensorNoise, optional
        Overrides the scenario's sensor errors.
    """
    scenario = _check(scenario)
    if feedback not in FEEDBACKS:
        raise ValidationError(f"Expected `feedback` in {FEEDBACKS}, got {feedback!r}.")
    if modulator not in MODULATORS:
        raise ValidationError(f"Expected `modulator` in {MODULATORS}, got {modulator!r}.")
    base = pd_loop(scenario, gains) if feedback == "truth" else sensor_loop(scenario, gains, noise=noise)
    if modulator == "none":
        return base
    actuators = [PWPFModulator(scenario.torque_max_nm), Thrusters(scenario.torque_max_nm)]
    connections = {**base.connections, "plant.torque": "thrusters.torque", "pwpf.torque_cmd": "controller.torque"}
    return Diagram([*base.blocks, *actuators], connections=connections)


def run_pd_loop(
    scenario: Scenario | None = None,
    *,
    gains: PIDGains | None = None,
    feedback: str = "truth",
    modulator: str = "none",
    seed: int = 0,
    progress: bool = False,
) -> SimulationResult:
    """Simulate the scenario's closed loop (one run); see :func:`build_loop` for the options."""
    scenario = Scenario() if scenario is None else _check(scenario)
    diagram = build_loop(scenario, gains, feedback=feedback, modulator=modulator)
    return simulate(diagram, scenario.t_final_s, scenario.dt_s, seed=seed, progress=progress, scenario=scenario)
