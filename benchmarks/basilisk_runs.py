"""Basilisk doing the runs of ``bench_montecarlo.py`` (run inside the Basilisk venv).

Each run is one Basilisk simulation of C modules: the ``Spacecraft`` hub (rigid body, RK4
at the task rate), ``simpleNav`` (errors off), ``inertial3D``, ``attTrackingError`` and
``mrpPD`` (``L = -K σ - P ω`` for an inertial target), and then either

* ``loop = "bare"``: ``extForceTorque`` applies the command (the bare plant + PD loop), or
* ``loop = "sensors"``: the nearest Basilisk has to the §5.3 loop — an IMU, a magnetometer
  on a centred-dipole field and three coarse sun sensors run (their outputs feed nothing:
  Basilisk has no TRIAD module), ``thrForceMapping`` and ``thrFiringSchmitt`` turn the
  command into on-times for 12 thrusters in couples (Basilisk has no PWPF module).

* ``loop = "same"``: the toolbox's §5.3 loop. Basilisk has no TRIAD, no quaternion PD
  with per-axis gains and no PWPF module, so one Python module (``FlightSoftware``, a
  ``sysModel.SysModel``, the way Basilisk users add what its C library lacks) does TRIAD
  from the sun heading and the magnetometer, the PD on TRIAD and the gyro rate, and the
  PWPF modulator, and sends on-times to the 12 thrusters. The magnetometer's noise is
  Basilisk's own (C); the sun sensor's 0.1° tilt and the gyro's white noise are drawn in
  the module (Basilisk's IMU and navigation errors are Gauss-Markov walks, not white noise).

Basilisk has no per-run batching, so the runs go one after another, as its own Monte
Carlo controller would run them in one worker.

Usage: ``python basilisk_runs.py IN.json OUT.json``; ``IN.json`` holds ``inertia`` (3,) or
``inertias`` (R, 3), ``q0`` (R, 4) and ``omega0`` (R, 3) (scalar-last quaternions, body
w.r.t. inertial), ``q_cmd`` (4,), ``K``, ``P``, ``t_final``, ``dt`` and ``loop``;
``"same"`` also needs ``fsw``: ``kp``, ``kd`` (3,), ``torque_max``, ``k_m``, ``t_m``,
``u_on``, ``u_off``, ``sun_noise_rad``, ``gyro_noise_radps``. ``OUT.json`` gets the wall
time and each run's final quaternion. Kept free of
adcs_toolbox imports: the Basilisk venv does not have the toolbox.
"""

from __future__ import annotations

import json
import math
import random
import sys
import time

import numpy as np
from Basilisk.architecture import messaging, sysModel
from Basilisk.fswAlgorithms import attTrackingError, inertial3D, mrpPD, thrFiringSchmitt, thrForceMapping
from Basilisk.simulation import (
    coarseSunSensor,
    extForceTorque,
    imuSensor,
    magneticFieldCenteredDipole,
    magnetometer,
    simpleNav,
    spacecraft,
    thrusterDynamicEffector,
)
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
COUPLES = [
    ((0, 1, 0), (0, 0, 1)),
    ((0, -1, 0), (0, 0, -1)),
    ((0, 1, 0), (0, 0, -1)),
    ((0, -1, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0)),
    ((0, 0, -1), (-1, 0, 0)),
    ((0, 0, 1), (-1, 0, 0)),
    ((0, 0, -1), (1, 0, 0)),
    ((1, 0, 0), (0, 1, 0)),
    ((-1, 0, 0), (0, -1, 0)),
    ((1, 0, 0), (0, -1, 0)),
    ((-1, 0, 0), (0, 1, 0)),
]


def add_sensors(body, coarse_sun: bool = True) -> tuple:
    """Gyro (IMU), magnetometer on a centred-dipole field and (optionally) three coarse sun sensors, all C modules."""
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
    for axis in np.eye(3) if coarse_sun else ():
        css = coarseSunSensor.CoarseSunSensor()
        css.nHat_B = axis.tolist()
        css.fov = np.deg2rad(90.0)
        css.sunInMsg.subscribeTo(sun_msg)
        css.stateInMsg.subscribeTo(body.scStateOutMsg)
        modules.append(css)
    return modules, sun_msg


SUN_POSITION_M = (1.496e11, 0.0, 0.0)


def _unit(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _frame(v1, v2):
    """TRIAD frame (t1, t2, t3) of two directions, or None if they are parallel."""
    t1 = _unit(v1)
    c = _cross(t1, v2)
    if math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) <= 1e-6 * math.sqrt(v2[0] ** 2 + v2[1] ** 2 + v2[2] ** 2):
        return None
    t2 = _unit(c)
    return t1, t2, _cross(t1, t2)


def triad_quaternion(b1, b2, r1, r2):
    """TRIAD (b1 = C r1 exactly): scalar-last quaternion of C = M_b M_r^T with q4 >= 0, or None if degenerate.

    Plain-float arithmetic (no numpy on 3-vectors): the cheapest Python a Basilisk user would write.
    """
    mb, mr = _frame(b1, b2), _frame(r1, r2)
    if mb is None or mr is None:
        return None
    c = [[sum(mb[k][i] * mr[k][j] for k in range(3)) for j in range(3)] for i in range(3)]  # sum_k t_k^B t_k^I^T
    d = (
        1 + c[0][0] - c[1][1] - c[2][2],
        1 - c[0][0] + c[1][1] - c[2][2],
        1 - c[0][0] - c[1][1] + c[2][2],
        1 + c[0][0] + c[1][1] + c[2][2],
    )
    best = max(range(4), key=d.__getitem__)  # Shepperd: the largest 4 q_i^2
    rows = (
        (d[0], c[0][1] + c[1][0], c[0][2] + c[2][0], c[1][2] - c[2][1]),
        (c[0][1] + c[1][0], d[1], c[1][2] + c[2][1], c[2][0] - c[0][2]),
        (c[0][2] + c[2][0], c[1][2] + c[2][1], d[2], c[0][1] - c[1][0]),
        (c[1][2] - c[2][1], c[2][0] - c[0][2], c[0][1] - c[1][0], d[3]),
    )
    q = rows[best]
    n = math.sqrt(sum(v * v for v in q)) * (1.0 if q[3] >= 0 else -1.0)
    return [v / n for v in q]


class FlightSoftware(sysModel.SysModel):
    """TRIAD + quaternion PD + PWPF of the toolbox's §5.3 loop, as one Basilisk Python module."""

    def __init__(self, fsw: dict, q_cmd, dt: float, seed: int):
        super().__init__()
        self.navInMsg = messaging.NavAttMsgReader()
        self.tamInMsg = messaging.TAMSensorMsgReader()
        self.fieldInMsg = messaging.MagneticFieldMsgReader()
        self.imuInMsg = messaging.IMUSensorMsgReader()
        self.stateInMsg = messaging.SCStatesMsgReader()
        self.onTimeOutMsg = messaging.THRArrayOnTimeCmdMsg()
        self.kp, self.kd = list(fsw["kp"]), list(fsw["kd"])
        self.limit, self.k_m, self.u_on, self.u_off = fsw["torque_max"], fsw["k_m"], fsw["u_on"], fsw["u_off"]
        self.decay = math.exp(-dt / fsw["t_m"])
        self.sun_sigma, self.gyro_sigma = fsw["sun_noise_rad"], fsw["gyro_noise_radps"]
        self.p = (-q_cmd[0], -q_cmd[1], -q_cmd[2], q_cmd[3])  # q_cmd*
        self.dt, self.rng = dt, random.Random(seed)
        self.filter, self.trigger, self.q = [0.0] * 3, [0.0] * 3, [0.0, 0.0, 0.0, 1.0]

    def UpdateState(self, CurrentSimNanos):
        gauss = self.rng.gauss
        s = self.navInMsg().vehSunPntBdy
        tilt = [gauss(0.0, self.sun_sigma) for _ in range(3)]
        along = tilt[0] * s[0] + tilt[1] * s[1] + tilt[2] * s[2]
        sun_b = [s[i] + tilt[i] - along * s[i] for i in range(3)]
        r = self.stateInMsg().r_BN_N
        sun_n = [SUN_POSITION_M[i] - r[i] for i in range(3)]
        q = triad_quaternion(sun_b, self.tamInMsg().tam_S, sun_n, self.fieldInMsg().magField_N)
        if q is not None:
            self.q = q
        w = self.imuInMsg().AngVelPlatform
        p, q = self.p, self.q  # error quaternion q_cmd* ⊗ q on the shorter rotation
        e = (
            p[3] * q[0] + p[0] * q[3] + p[1] * q[2] - p[2] * q[1],
            p[3] * q[1] + p[1] * q[3] + p[2] * q[0] - p[0] * q[2],
            p[3] * q[2] + p[2] * q[3] + p[0] * q[1] - p[1] * q[0],
            p[3] * q[3] - p[0] * q[0] - p[1] * q[1] - p[2] * q[2],
        )
        sign = 1.0 if e[3] >= 0 else -1.0
        on_time = [0.0] * 12  # couples: thrusters 4i, 4i+1 give +axis i, 4i+2, 4i+3 give -axis i
        for i in range(3):
            torque = -self.kp[i] * sign * e[i] - self.kd[i] * (w[i] + gauss(0.0, self.gyro_sigma))
            torque = max(-self.limit, min(self.limit, torque))
            f = self.filter[i]
            if abs(f) >= self.u_on:
                self.trigger[i] = 1.0 if f > 0 else -1.0
            elif abs(f) <= self.u_off:
                self.trigger[i] = 0.0
            self.filter[i] = self.decay * f + (1 - self.decay) * self.k_m * (torque / self.limit - self.trigger[i])
            if self.trigger[i]:
                first = 4 * i + (0 if self.trigger[i] > 0 else 2)
                on_time[first] = on_time[first + 1] = self.dt
        payload = messaging.THRArrayOnTimeCmdMsgPayload()
        payload.OnTimeRequest = on_time
        self.onTimeOutMsg.write(payload, CurrentSimNanos, self.moduleID)


def thruster_couples(body):
    """12 thrusters in couples on the hub (0.15 N at 1 m: 0.3 N·m per couple), and the factory that owns them."""
    factory = simIncludeThruster.thrusterFactory()
    for r_b, t_b in COUPLES:
        factory.create("Blank_Thruster", list(r_b), list(t_b), MaxThrust=0.15, MinOnTime=0.01)
    thrusters = thrusterDynamicEffector.ThrusterDynamicEffector()
    factory.addToSpacecraft("thrusters", thrusters, body)
    return thrusters, factory


def add_thrusters(body, control, vehicle_msg) -> tuple:
    """Torque command -> thruster forces -> Schmitt-trigger on-times -> 12 thrusters in couples."""
    thrusters, factory = thruster_couples(body)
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


def new_simulation(inertia, q0, w0, dt):
    """A Basilisk simulation with one task at ``dt`` and the spacecraft hub."""
    sim = SimulationBaseClass.SimBaseClass()
    process = sim.CreateNewProcess("process")
    process.addTask(sim.CreateNewTask("task", macros.sec2nano(dt)))
    body = spacecraft.Spacecraft()
    body.hub.IHubPntBc_B = np.diag(inertia).tolist()
    body.hub.sigma_BNInit = [[v] for v in quat_to_mrp(q0)]
    body.hub.omega_BN_BInit = [[v] for v in w0]
    body.hub.r_CN_NInit = [[6378.137e3 + 500e3], [0.0], [0.0]]  # a LEO position for the field model
    body.hub.mHub = 50.0  # kg (the thruster forces need a mass; the attitude does not depend on it)
    return sim, body


def run_to(sim, modules, t_final, body) -> np.ndarray:
    """Add the modules, run to ``t_final`` s, return the final scalar-last quaternion."""
    for module in modules:
        sim.AddModelToTask("task", module)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(t_final))
    sim.ExecuteSimulation()
    return mrp_to_quat(np.array(body.scStateOutMsg.read().sigma_BN))


def same_run(inertia, q0, w0, q_cmd, fsw, t_final, dt, seed) -> np.ndarray:
    """The §5.3 loop: C sensors and thrusters, TRIAD + PD + PWPF in one Python module."""
    sim, body = new_simulation(inertia, q0, w0, dt)
    (imu, field, tam), sun_msg = add_sensors(body, coarse_sun=False)
    nav = simpleNav.SimpleNav()  # errors off: the body-frame sun heading the module tilts by the sensor noise
    nav.scStateInMsg.subscribeTo(body.scStateOutMsg)
    nav.sunStateInMsg.subscribeTo(sun_msg)
    software = FlightSoftware(fsw, q_cmd, dt, seed)
    software.navInMsg.subscribeTo(nav.attOutMsg)
    software.tamInMsg.subscribeTo(tam.tamDataOutMsg)
    software.fieldInMsg.subscribeTo(field.envOutMsgs[0])
    software.imuInMsg.subscribeTo(imu.sensorOutMsg)
    software.stateInMsg.subscribeTo(body.scStateOutMsg)
    thrusters, factory = thruster_couples(body)
    thrusters.cmdsInMsg.subscribeTo(software.onTimeOutMsg)
    return run_to(sim, [body, imu, field, tam, nav, software, thrusters], t_final, body)


def one_run(inertia, q0, w0, sigma_cmd, gain_k, gain_p, t_final, dt, loop="bare") -> np.ndarray:
    sim, body = new_simulation(inertia, q0, w0, dt)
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
    if loop == "bare":
        torque.cmdTorqueInMsg.subscribeTo(control.cmdTorqueOutMsg)
    else:
        sensors, sun_msg = add_sensors(body)
        actuators, owners = add_thrusters(body, control, vehicle_msg)
        modules = [*sensors, *modules, *actuators]  # sun_msg, owners: locals, alive until run_to returns
    return run_to(sim, modules, t_final, body)


def main() -> None:
    spec = json.load(open(sys.argv[1]))
    q0, w0 = np.array(spec["q0"]), np.array(spec["omega0"])
    sigma_cmd = quat_to_mrp(np.array(spec["q_cmd"]))
    start = time.perf_counter()
    inertias = np.array(spec.get("inertias", [spec["inertia"]] * len(q0)))
    if spec.get("loop") == "same":
        final = [
            same_run(i, q, w, spec["q_cmd"], spec["fsw"], spec["t_final"], spec["dt"], seed)
            for seed, (i, q, w) in enumerate(zip(inertias, q0, w0))
        ]
    else:
        final = [
            one_run(i, q, w, sigma_cmd, spec["K"], spec["P"], spec["t_final"], spec["dt"], spec.get("loop", "bare"))
            for i, q, w in zip(inertias, q0, w0)
        ]
    wall = time.perf_counter() - start
    json.dump({"wall_s": wall, "q_final": np.array(final).tolist()}, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
