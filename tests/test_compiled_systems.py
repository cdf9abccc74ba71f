"""Every shipped system compiles, and the compiled engine gives the Python loop's results to the bit.

The catalogue (``experiments.catalogue.systems``): each controller (PID, ANFIS, PD + bounded ANFIS,
integrated ANFIS) on each observer it can read (truth, TRIAD + gyro, the MEKF, the ANFIS
observer), with and without PWPF + thrusters, plus the monitors and the noise-free
sensors. Every one of them compiles; a set covering each controller, observer, modulator
and option is compared with the Python loop to the bit, with runs of their own attitudes
and inertias, some starting in the Earth's shadow (per-run starts along the orbit): the
structures of ``test_bit_identity.py``'s cases of the same systems, run on their worker.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from _small_models import SCENARIO, controller_model, sensor_model
from test_bit_identity import case_group, system_name

from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.environment import OrbitStarts
from adcs_toolbox.experiments.catalogue.systems import CONTROLLERS, MODULATORS, OBSERVERS, SystemSpec, build_system
from adcs_toolbox.sim import compiled, simulate

MODELS = {
    "controller": controller_model(),
    "controller_safe": controller_model(correction=True),
    "observer": sensor_model(torque=False),
    "integrated": sensor_model(torque=True),
}


def _catalogue() -> list:
    specs = []
    for controller, observer, modulator in itertools.product(CONTROLLERS, OBSERVERS, MODULATORS):
        if (controller == "integrated") != (observer == "none"):
            continue
        specs.append(SystemSpec(controller, observer, modulator))
    specs += [
        SystemSpec("pid", "triad", monitors=("ekf", "anfis")),
        SystemSpec("pid", "truth", record_sensors=True, sensor_noise=False),
        SystemSpec("anfis", "ekf", "pwpf", sensor_noise=False),
    ]
    return specs


CATALOGUE = _catalogue()
# each controller, observer, modulator, monitor and the noise-free sensors at least once in the bit-for-bit
# comparison (each structure compiles in seconds on a fresh machine; every structure is checked to compile)
COMPARED = [
    SystemSpec("pid", "triad", "pwpf"),
    SystemSpec("pid", "ekf"),
    SystemSpec("anfis", "anfis"),
    SystemSpec("safe", "triad", "pwpf"),
    SystemSpec("integrated", "none", "pwpf"),
    SystemSpec("pid", "triad", monitors=("ekf", "anfis")),
    SystemSpec("anfis", "ekf", "pwpf", sensor_noise=False),
]


def _diagram(spec: SystemSpec, batch: int):
    rng = np.random.default_rng(batch)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-15, 15, (batch, 3))))
    inertia = SCENARIO.inertia_kgm2 + rng.uniform(-1.0, 1.0, (batch, 3))
    starts = OrbitStarts(rng.uniform(0.0, 3e7, batch), rng.uniform(0.0, 360.0, batch)) if batch > 1 else None
    return build_system(spec, SCENARIO, models=MODELS, q0=q0, inertia=inertia, starts=starts)


def test_every_shipped_block_compiles():
    for spec in CATALOGUE:
        diagram = _diagram(spec, 3)
        assert compiled.fallback_reason(diagram, [b.compiled() for b in diagram.blocks]) is None, spec.name


def _compared(spec: SystemSpec):
    """A compared system, on the xdist worker of test_bit_identity's case of it (conftest.py): one compiled loop."""
    name = spec.name + ("" if spec.sensor_noise else ", noise-free")
    return pytest.param(spec, id=name, marks=pytest.mark.xdist_group(case_group(system_name(spec))))


@pytest.mark.parametrize("spec", [_compared(spec) for spec in COMPARED])
def test_system_compiled_equals_python_loop(spec):
    batch = 4
    diagram = _diagram(spec, batch)
    options = dict(batch=batch, seed=5, on_nonfinite="mark", log_every=2)
    fast = simulate(diagram, 4.0, SCENARIO.dt_s, engine="compiled", **options)
    slow = simulate(diagram, 4.0, SCENARIO.dt_s, engine="python", **options)
    assert fast.engine == "compiled"
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key], err_msg=key)
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures and fast.notes == slow.notes
