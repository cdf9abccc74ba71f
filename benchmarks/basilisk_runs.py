"""Basilisk doing the runs of ``bench_montecarlo.py`` (run inside the Basilisk venv).

Each run is one Basilisk simulation of C modules: the ``Spacecraft`` hub (rigid body, RK4
at the task rate), ``simpleNav`` (errors off), ``inertial3D``, ``attTrackingError`` and
``mrpPD`` (``L = -K σ - P ω`` for an inertial target), and then either

* ``loop = "bare"``: ``extForceTorque`` applies the command (the bare plant + PD loop), or
* ``loop = "sensors"``: the nearest Basilisk has to the §5.3 loop — an IMU, a magnetometer
  on a centred-dipole field and three coarse sun sensors run (their outputs feed nothing:
  Basilisk has no TRIAD module), ``thrForceMapping`` and ``thrFiringSchmitt`` turn the
  command into on-times for 12 thrusters in couples (Basilisk has no PWPF module).

Basilisk has no per-run batching, so the runs go one after another, as its own Monte
Carlo controller would run them in one worker.

Usage: ``python basilisk_runs.py IN.json OUT.json``; ``IN.json`` holds ``inertia`` (3,) or
``inertias`` (R, 3), ``q0`` (R, 4) and ``omega0`` (R, 3) (scalar-last quaternions, body
w.r.t. inertial), ``q_cmd`` (4,), ``K``, ``P``, ``t_final``, ``dt`` and ``loop``;
``OUT.json`` gets the wall time and each run's final quaternion. Kept free of
adcs_toolbox imports: the Basilisk venv does not have the toolbox.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.fswAlgorithms import attTrackingError, inertial3D, mrpPD, thrFiringSchmitt, thrForceMapping
from Basilisk.simulation import (coarseSunSensor, extForceTorque, imuSensor, magneticFieldCenteredDipole,
                                 magnetometer, simpleNav, spacecraft, thrusterDynamicEffector)
from Basilisk.utilities import SimulationBaseClass, macros, simIncludeThruster


def quat_to_mrp(q: np.ndarray) -> np.ndarray:
    """Scalar-last quaternion to modified Rodrigues parameters (the short rotation)."""
    q = q if q[3] >= 0 else -q
    return q[:3] / (1.0 + q[3])


def mrp_to_quat(s: np.ndarray) -> np.ndarray:
    """Modified Rodrigues parameters to a scalar-last quaternion."""
    n2 = float(s @ s)
    return np.append(2.0 * s, 1.0 - n2) / (1.0 + n2)


# pure couples: per axis and sign two thrusters 1 m from the centre, 0.15 N each (0.3 N·m per couple)
COUPLES = [((0, 1, 0), (0, 0, 1)), ((0, -1, 0), (0, 0, -1)), ((0, 1, 0), (0, 0, -1)), ((0, -1, 0), (0, 0, 1)),
           ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0)), ((0, 0, 1), (-1, 0, 0)), ((0, 0, -1), (1, 0, 0)),
           ((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, -1, 0)), ((1, 0, 0), (0, -1, 0)), ((-1, 0, 0), (0, 1, 0))]


def add_sensors(sim, body) -> list:
    """Gyro (IMU), magnetometer on a centred-dipole field and three coarse sun sensors, all C modules."""
    imu = imuSensor.ImuSensor()
    imu.scStateInMsg.subscribeTo(body.scStateOutMsg)
    field = magneticFieldCenteredDipole.MagneticFieldCenteredDipole()
    field.g10, field.g11, field.h11, field.planetRadius = -29404.8e-9, -1450.9e-9, 4652.5e-9, 6371.2e3
    field.addSpacecraftToModel(body.scStateOutMsg)
    tam = magnetometer.Magnetometer()
    tam.magInMsg.subscribeTo(field.envOutMsgs[0])
    tam.stateInMsg.subscribeTo(body.scStateOutMsg)
    tam.senNoiseStd = [100e-9] * 3
    sun = messaging.SpicePlanetStateMsgPayload()
    sun.PositionVector = [1.496e11, 0.0, 0.0]
    sun_msg = messaging.SpicePlanetStateMsg().write(sun)
    modules = [imu, field, tam]
    for axis in np.eye(3):
        css = coarseSunSensor.CoarseSunSensor()
        css.nHat_B = axis.tolist()
        css.fov = np.deg2rad(90.0)
        css.sunInMsg.subscribeTo(sun_msg)
        css.stateInMsg.subscribeTo(body.scStateOutMsg)
        modules.append(css)
    return modules, sun_msg


def add_thrusters(body, control, vehicle_msg) -> list:
    """Torque command -> thruster forces -> Schmitt-trigger on-times -> 12 thrusters in couples."""
    factory = simIncludeThruster.thrusterFactory()
    for r_b, t_b in COUPLES:
        factory.create("Blank_Thruster", list(r_b), list(t_b), MaxThrust=0.15, MinOnTime=0.01)
    thrusters = thrusterDynamicEffector.ThrusterDynamicEffector()
    factory.addToSpacecraft("thrusters", thrusters, body)
    config_msg = factory.getConfigMessage()
    mapping = thrForceMapping.thrForceMapping()
    mapping.cmdTorqueInMsg.subscribeTo(control.cmdTorqueOutMsg)
    mapping.thrConfigInMsg.subscribeTo(config_msg)
    mapping.vehConfigInMsg.subscribeTo(vehicle_msg)
    mapping.controlAxes_B = np.eye(3).ravel().tolist()
    mapping.thrForceSign = 1
    firing = thrFiringSchmitt.thrFiringSchmitt()
    firing.thrForceInMsg.subscribeTo(mapping.thrForceCmdOutMsg)
    firing.thrConfInMsg.subscribeTo(config_msg)
    firing.level_on, firing.level_off, firing.thrMinFireTime, firing.baseThrustState = 0.1, 0.05, 0.01, 0
    thrusters.cmdsInMsg.subscribeTo(firing.onTimeOutMsg)
    return [thrusters, mapping, firing], (config_msg, factory)  # the factory owns the thruster objects


def one_run(inertia, q0, w0, sigma_cmd, gain_k, gain_p, t_final, dt, loop="bare") -> np.ndarray:
    sim = SimulationBaseClass.SimBaseClass()
    process = sim.CreateNewProcess("process")
    process.addTask(sim.CreateNewTask("task", macros.sec2nano(dt)))
    body = spacecraft.Spacecraft()
    body.hub.IHubPntBc_B = np.diag(inertia).tolist()
    body.hub.sigma_BNInit = [[v] for v in quat_to_mrp(q0)]
    body.hub.omega_BN_BInit = [[v] for v in w0]
    body.hub.r_CN_NInit = [[6378.137e3 + 500e3], [0.0], [0.0]]  # a LEO position for the field model
    body.hub.mHub = 50.0  # kg (the thruster forces need a mass; the attitude does not depend on it)
    torque = extForceTorque.ExtForceTorque()
    body.addDynamicEffector(torque)
    nav = simpleNav.SimpleNav()
    nav.scStateInMsg.subscribeTo(body.scStateOutMsg)
    target = inertial3D.inertial3D()
    target.sigma_R0N = list(sigma_cmd)
    error = attTrackingError.attTrackingError()
    error.attNavInMsg.subscribeTo(nav.attOutMsg)
    error.attRefInMsg.subscribeTo(target.attRefOutMsg)
    vehicle = messaging.VehicleConfigMsgPayload()
    vehicle.ISCPntB_B = np.diag(inertia).ravel().tolist()
    vehicle_msg = messaging.VehicleConfigMsg().write(vehicle)
    control = mrpPD.mrpPD()
    control.K, control.P = gain_k, gain_p
    control.guidInMsg.subscribeTo(error.attGuidOutMsg)
    control.vehConfigInMsg.subscribeTo(vehicle_msg)
    modules = [body, torque, nav, target, error, control]
    keep = []  # Python handles of messages the modules read (kept alive for the run)
    if loop == "bare":
        torque.cmdTorqueInMsg.subscribeTo(control.cmdTorqueOutMsg)
    else:
        sensors, sun_msg = add_sensors(sim, body)
        actuators, owners = add_thrusters(body, control, vehicle_msg)
        modules = [*sensors, *modules, *actuators]
        keep += [sun_msg, *owners]
    for module in modules:
        sim.AddModelToTask("task", module)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(t_final))
    sim.ExecuteSimulation()
    return mrp_to_quat(np.array(body.scStateOutMsg.read().sigma_BN))


def main() -> None:
    spec = json.load(open(sys.argv[1]))
    q0, w0 = np.array(spec["q0"]), np.array(spec["omega0"])
    sigma_cmd = quat_to_mrp(np.array(spec["q_cmd"]))
    start = time.perf_counter()
    inertias = np.array(spec.get("inertias", [spec["inertia"]] * len(q0)))
    final = [one_run(i, q, w, sigma_cmd, spec["K"], spec["P"], spec["t_final"], spec["dt"], spec.get("loop", "bare"))
             for i, q, w in zip(inertias, q0, w0)]
    wall = time.perf_counter() - start
    json.dump({"wall_s": wall, "q_final": np.array(final).tolist()}, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
