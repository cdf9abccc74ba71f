"""Cost of the environment and sensors beside the dynamics, B = 1 and 200, 20 s at 0.01 s.

Side by side in one run: the bare rigid body (torque-free), the PD loop on true states,
the environment + sensors alone (fed a constant attitude), and the PD loop through the
environment, sensors and TRIAD. Usage: ``python benchmarks/bench_sensors.py [--write]``.
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import machine, median_time, write_section
from scipy.spatial.transform import Rotation

from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.experiments import Scenario, pd_loop, sensor_blocks, sensor_loop
from adcs_toolbox.sim import Constant, Diagram, simulate

SC = Scenario()


def batch_scenario_blocks(batch):
    q0 = euler321_to_quat(np.deg2rad(np.random.default_rng(0).uniform(-15, 15, (batch, 3))))
    return q0


def draw_noise(batch: int, steps: int) -> None:
    """The sensors' per-step draws (magnetometer, sun sensor, gyro noise and bias walk), nothing else."""
    streams = [BatchGenerator(0, name, range(batch)) for name in ("magnetometer", "sun_sensor", "gyro")]
    mag, sun, gyro = streams
    noise = SC.sensors
    walk = noise.gyro_bias_walk_radps_per_sqrt_s * np.sqrt(SC.dt_s)
    for _ in range(steps):
        mag.normal((3,), noise.mag_noise_nT)
        sun.normal((3,), np.deg2rad(noise.sun_noise_deg))
        gyro.normal((3,), noise.gyro_noise_radps)
        gyro.normal((3,), walk)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows = {}
    for batch in (1, 200):
        q0 = batch_scenario_blocks(batch)
        plant = RigidBody(SC.inertia_kgm2, q0, SC.omega0_radps)
        truth = pd_loop(SC)
        truth = Diagram([plant, *[b for b in truth.blocks if b.name != "plant"]])
        sensed = sensor_loop(SC)
        sensed = Diagram([plant, *[b for b in sensed.blocks if b.name != "plant"]], connections=sensed.connections)
        only_sensors = Diagram(
            [
                Constant("att", "q", Rotation.random(batch, random_state=1).as_quat()),
                Constant("rate", "omega", np.zeros(3)),
                *sensor_blocks(SC),
            ]
        )
        measuring = Diagram([*truth.blocks, *sensor_blocks(SC)])
        cases = {
            "rigid body alone (torque-free)": Diagram([plant, Constant("zero", "torque", np.zeros(3))]),
            "PD loop on true states": truth,
            "PD loop on true states + environment": Diagram(
                [*truth.blocks, *[b for b in sensor_blocks(SC) if b.name == "environment"]]
            ),
            "PD loop on true states + environment + 3 sensors measuring": measuring,
            "environment + 3 sensors alone (constant attitude)": only_sensors,
            "PD loop through environment, sensors, TRIAD": sensed,
        }
        for label, diagram in cases.items():
            rows.setdefault(label, {})[batch] = median_time(
                lambda: simulate(diagram, SC.t_final_s, SC.dt_s, batch=batch), repeat=5
            )
        for label in ("PD loop on true states", "PD loop on true states + environment + 3 sensors measuring"):
            rows.setdefault(label + ", logging the plant only", {})[batch] = median_time(
                lambda: simulate(cases[label], SC.t_final_s, SC.dt_s, batch=batch, log=["plant.q", "plant.omega"]),
                repeat=5,
            )
    for batch in (1, 200):
        rows.setdefault("their noise alone: 4 draws of 3 normals per step from per-run streams", {})[batch] = (
            median_time(lambda: draw_noise(batch, int(round(SC.t_final_s / SC.dt_s))), repeat=3)
        )
    body = rows["rigid body alone (torque-free)"]
    added = {
        b: rows["PD loop on true states + environment + 3 sensors measuring"][b] - rows["PD loop on true states"][b]
        for b in (1, 200)
    }
    noise = rows["their noise alone: 4 draws of 3 normals per step from per-run streams"]
    environment = {
        b: rows["PD loop on true states + environment"][b] - rows["PD loop on true states"][b] for b in (1, 200)
    }
    lean = {
        b: rows["PD loop on true states + environment + 3 sensors measuring, logging the plant only"][b]
        - rows["PD loop on true states, logging the plant only"][b]
        for b in (1, 200)
    }
    lines = [
        "## Environment and sensors beside the dynamics (20 s at 0.01 s)",
        "",
        f"Machine: {machine()}. Median of 5, one run of `python benchmarks/bench_sensors.py --write`.",
        "",
        "| diagram | B = 1 [s] | B = 200 [s] |",
        "|---|---|---|",
        *[f"| {label} | {t[1]:.3f} | {t[200]:.3f} |" for label, t in rows.items()],
        "",
        f"Adding the environment and the three sensors to the PD loop costs {added[200]:.3f} s at B = 200 "
        f"({added[200] / body[200]:.2f}x the rigid body alone) and {added[1]:.3f} s at B = 1 "
        f"({added[1] / body[1]:.2f}x): the orbit, sun and IGRF field are tabulated once per "
        "trajectory (1 s spacing, interpolated) and shared by all runs; per run and step only the "
        "rotations into body axes and the noise are computed.",
        "",
        f"The environment alone (orbit, sun, IGRF field, eclipse: one table row per step shared by all runs) adds "
        f"{environment[200]:.3f} s at B = 200 ({environment[200] / body[200]:.2f}x the rigid body) and "
        f"{environment[1]:.3f} s at B = 1.",
        "",
        f"Logging only the plant's signals (what a Monte Carlo keeps), the environment and sensors add "
        f"{lean[200]:.3f} s at B = 200 ({lean[200] / body[200]:.2f}x the rigid body) and {lean[1]:.3f} s at B = 1.",
        "",
        f"Target (issue 3): the added cost below the rigid body's at B = 200 — with every signal logged "
        f"{'met' if added[200] < body[200] else 'not met'}, with the plant logged "
        f"{'met' if lean[200] < body[200] else 'not met'} in this run. The environment block computes "
        "one table interpolation per step whatever B (in its row above, what grows with B is the logging of its "
        "four outputs); what grows with B in the sensors is per-run work: two attitude "
        "rotations, the noise and the unit-vector normalisations. Drawing the noise alone (12 normals per "
        f"run and step, each run from its own seeded stream, as bit-identical chunking requires) costs "
        f"{noise[200]:.3f} s at B = 200, {noise[200] / body[200]:.2f}x the rigid body, whose RK4 step is one "
        "compiled per-run loop (the blocks' kernels).",
    ]
    table = "\n".join(lines)
    print(table)
    if args.write:
        write_section("sensors", table)


if __name__ == "__main__":
    main()
