"""The compared systems as diagrams: PID, ANFIS, EKF + PID, combined ANFIS, integrated ANFIS."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.actuators.pwpf import PWPFModulator
from adcs_toolbox.actuators.thrusters import Thrusters
from adcs_toolbox.controllers.anfis_controller import ANFISController, IntegratedANFIS
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation.anfis_observer import ANFISObserver
from adcs_toolbox.estimation.ekf_block import MEKFEstimator
from adcs_toolbox.estimation.triad import TriadEstimator
from adcs_toolbox.experiments.closed_loop import sensor_blocks
from adcs_toolbox.experiments.scenario import Scenario
from adcs_toolbox.sim.diagram import Diagram

__all__ = ["SYSTEMS", "system_diagram", "ekf_for_scenario"]

SYSTEMS = ("PID", "ANFIS", "EKF + PID", "combined ANFIS", "integrated ANFIS")


def ekf_for_scenario(scenario: Scenario) -> MEKFEstimator:
    """The MEKF tuned to the scenario's sensor noise, started at the commanded attitude (σ 20°)."""
    n = scenario.sensors
    return MEKFEstimator(
        sun_sigma_rad=max(np.deg2rad(n.sun_noise_deg), 1e-5),
        mag_sigma_rad=max(n.mag_noise_nT / 30_000.0, 1e-5),  # direction noise in a ~30 μT field
        gyro_noise_radps=n.gyro_noise_radps,
        gyro_bias_walk=n.gyro_bias_walk_radps_per_sqrt_s,
        q0=scenario.q_cmd,
        attitude_sigma0_rad=np.deg2rad(20.0),
    )


def system_diagram(
    system: str,
    scenario: Scenario,
    *,
    gains: PIDGains,
    models: dict,
    noisy: bool,
    inertia=None,
    q0=None,
    modulator: bool = False,
) -> Diagram:
    """Diagram of one compared system.

    Parameters
    ----------
    system : str
        One of :data:`SYSTEMS`.
    scenario : Scenario
        Case, orbit, sensors (their noise is used when ``noisy``).
    gains : PIDGains
        The tuned PID.
    models : dict
        Fitted ``"controller"``, ``"observer"`` and ``"integrated"`` ANFIS models.
    noisy : bool
        Whether controllers read noisy measurements (PID and ANFIS then read TRIAD + gyro)
        or, if false, true states (PID, ANFIS) and noise-free sensors (the others).
    inertia : array_like, optional
        Principal moments (default the scenario's), ``(3,)`` or per run ``(B, 3)`` — rows are
        always moments here, even for B = 3 — e.g. Table 1's uncertain case or dispersions.
    q0 : array_like, optional
        Initial attitudes (default the scenario's).
    modulator : bool
        Put PWPF + thrusters between controller and plant.
    """
    if system not in SYSTEMS:
        raise ValidationError(f"Expected `system` in {SYSTEMS}, got {system!r}.")
    moments = np.asarray(scenario.inertia_kgm2 if inertia is None else inertia, dtype=float)
    if moments.ndim == 2:  # per-run moments as diagonal tensors: no (3, 3) ambiguity for 3 runs
        moments = moments[:, :, None] * np.eye(3)
    plant = RigidBody(moments, scenario.q0 if q0 is None else q0, scenario.omega0_radps)
    q_cmd, limit = scenario.q_cmd, scenario.torque_max_nm
    noise = scenario.sensors if noisy else scenario.sensors.noise_free()
    uses_sensors = noisy or system not in ("PID", "ANFIS")
    blocks = [plant, *(sensor_blocks(scenario, noise) if uses_sensors else [])]
    connections = {}
    if system in ("PID", "ANFIS", "EKF + PID"):
        blocks.append(
            QuaternionPID(gains, q_cmd, limit)
            if system != "ANFIS"
            else ANFISController(models["controller"], q_cmd, limit)
        )
        if system == "EKF + PID":
            blocks.append(ekf_for_scenario(scenario))
            connections = {"controller.q": "ekf.q_est", "controller.omega": "ekf.omega_est"}
        elif uses_sensors:
            blocks.append(TriadEstimator())
            connections = {"controller.q": "triad.q_est", "controller.omega": "gyro.omega_meas"}
        else:
            connections = {"controller.q": "plant.q", "controller.omega": "plant.omega"}
    elif system == "combined ANFIS":
        blocks += [ANFISObserver(models["observer"], q_cmd), ANFISController(models["controller"], q_cmd, limit)]
        connections = {"controller.q": "anfis_observer.q_est", "controller.omega": "anfis_observer.omega_est"}
    else:
        blocks.append(IntegratedANFIS(models["integrated"], q_cmd, limit))
    if modulator:
        blocks += [PWPFModulator(limit), Thrusters(limit)]
        connections.update({"plant.torque": "thrusters.torque", "pwpf.torque_cmd": "controller.torque"})
    else:
        connections["plant.torque"] = "controller.torque"
    return Diagram(blocks, connections=connections)
