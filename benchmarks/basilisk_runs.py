"""Basilisk doing the bare plant + PD runs of ``bench_montecarlo.py`` (run inside the Basilisk venv).

Each run is one Basilisk simulation of C modules: the ``Spacecraft`` hub (rigid body, RK4
at the task rate), ``extForceTorque``, ``simpleNav`` (errors off), ``inertial3D``,
``attTrackingError`` and ``mrpPD`` (``L = -K σ - P ω`` for an inertial target). Basilisk
has no per-run batching, so the runs go one after another, as its own Monte Carlo
controller would run them in one worker.

Usage: ``python basilisk_runs.py IN.json OUT.json``; ``IN.json`` holds ``inertia`` (3,),
``q0`` (R, 4) and ``omega0`` (R, 3) (scalar-last quaternions, body w.r.t. inertial),
``q_cmd`` (4,), ``K``, ``P``, ``t_final`` and ``dt``; ``OUT.json`` gets the wall time and
each run's final quaternion. Kept free of adcs_toolbox imports: the Basilisk venv does
not have the toolbox.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.fswAlgorithms import attTrackingError, inertial3D, mrpPD
from Basilisk.simulation import extForceTorque, simpleNav, spacecraft
from Basilisk.utilities import SimulationBaseClass, macros


def quat_to_mrp(q: np.ndarray) -> np.ndarray:
    """Scalar-last quaternion to modified Rodrigues parameters (the short rotation)."""
    q = q if q[3] >= 0 else -q
    return q[:3] / (1.0 + q[3])


def mrp_to_quat(s: np.ndarray) -> np.ndarray:
    """Modified Rodrigues parameters to a scalar-last quaternion."""
    n2 = float(s @ s)
    return np.append(2.0 * s, 1.0 - n2) / (1.0 + n2)


def one_run(inertia, q0, w0, sigma_cmd, gain_k, gain_p, t_final, dt) -> np.ndarray:
    sim = SimulationBaseClass.SimBaseClass()
    process = sim.CreateNewProcess("process")
    process.addTask(sim.CreateNewTask("task", macros.sec2nano(dt)))
    body = spacecraft.Spacecraft()
    body.hub.IHubPntBc_B = np.diag(inertia).tolist()
    body.hub.sigma_BNInit = [[v] for v in quat_to_mrp(q0)]
    body.hub.omega_BN_BInit = [[v] for v in w0]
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
    torque.cmdTorqueInMsg.subscribeTo(control.cmdTorqueOutMsg)
    for module in (body, torque, nav, target, error, control):
        sim.AddModelToTask("task", module)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(t_final))
    sim.ExecuteSimulation()
    return mrp_to_quat(np.array(body.scStateOutMsg.read().sigma_BN))


def main() -> None:
    spec = json.load(open(sys.argv[1]))
    inertia = np.array(spec["inertia"])
    q0, w0 = np.array(spec["q0"]), np.array(spec["omega0"])
    sigma_cmd = quat_to_mrp(np.array(spec["q_cmd"]))
    start = time.perf_counter()
    final = [one_run(inertia, q, w, sigma_cmd, spec["K"], spec["P"], spec["t_final"], spec["dt"])
             for q, w in zip(q0, w0)]
    wall = time.perf_counter() - start
    json.dump({"wall_s": wall, "q_final": np.array(final).tolist()}, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
