"""Every shipped block and every system of the catalogue gives the bits recorded at a fixed commit, in both engines.

The references (``tests/data/bit_identity/references.npz``, written by
``tests/data/bit_identity/record.py``) hold every logged signal of a set of small diagrams
(B = 3 runs with their own states, inertias and orbit starts, noise on, short horizons,
fixed seeds) as the Python loop computed them at the recording commit, where the compiled
engine was checked to give the same bits. A refactor that is meant to change no
arithmetic must leave them as they are: each case compares one block's signals (or a
whole system's) with :func:`numpy.array_equal`.

* ``block``: the diagram that exercises each shipped block that compiles (and the UKF,
  which runs in the Python loop only) and that block's signals. The sensors with every
  option (noise, bias, random walk, the gyro's bias jump, dropouts, faults, sample times)
  close a loop through TRIAD, a PID with an integrator, the PWPF and thrusters with a
  stuck-off thruster and a minimum on-time, with the four disturbances and their sum, the
  rate-feedback B-dot into magnetorquers and a constant; the detumble and slew phases of
  the mission (:mod:`adcs_toolbox.experiments.missions.detumble_systems`) hold the wheeled body,
  the environment on one orbit, B-dot, the wheel allocation and momentum dumping; the
  MEKF, the ANFIS observer and the ANFIS controllers are taken from the catalogue.
* ``system``: every controller × observer × modulator × actuator of
  :mod:`adcs_toolbox.experiments.catalogue.systems` that builds, with noisy sensors and (for those
  with sensors) noise-free ones, plus the monitors.

The ANFIS models are the ones saved next to the references with
:mod:`adcs_toolbox.anfis.io` (refitting them here could change bits through the machine's
LAPACK, which has nothing to do with the blocks). Bits may legitimately differ on a machine
whose numpy or numba dispatch their maths to other CPU features, or with other numpy, numba
or llvmlite versions: the references record those, and where they differ from this
machine's the comparison is to 1e-12 relative (and 1e-12 of each signal's scale), with a
message saying why it is not exact.
"""

from __future__ import annotations

import functools
import itertools
import json
import platform
from dataclasses import replace
from pathlib import Path

import llvmlite.binding
import numba
import numpy as np
import pytest
from test_compiled_sensors import NOISY

from adcs_toolbox.actuators import Magnetorquers, PWPFModulator, PWPFParameters, Thrusters
from adcs_toolbox.anfis import ANFISRegressor
from adcs_toolbox.anfis.io import load_model
from adcs_toolbox.controllers import PIDGains, QuaternionPID, RateBDotController
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.environment import OrbitEnvironment, OrbitStarts
from adcs_toolbox.estimation import TriadEstimator
from adcs_toolbox.experiments.catalogue.systems import (
    ACTUATORS,
    CONTROLLERS,
    MODULATORS,
    OBSERVERS,
    SystemSpec,
    build_system,
)
from adcs_toolbox.experiments.missions.detumble_scenario import DetumbleScenario
from adcs_toolbox.experiments.missions.detumble_systems import detumble_diagram, slew_diagram, wheel_axes
from adcs_toolbox.experiments.scenarios.disturbances import DisturbanceSettings
from adcs_toolbox.experiments.scenarios.scenario import Scenario, SensorNoise
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sim import Diagram, simulate
from adcs_toolbox.sim.blocks import Constant

DATA = Path(__file__).parent / "data" / "bit_identity"
REFERENCES = DATA / "references.npz"
MANIFEST = DATA / "manifest.json"
MODEL_KEYS = ("controller", "controller_safe", "observer", "integrated")
BATCH = 3
SEED = 5
ENGINES = ("python", "compiled")
INFORMATIVE = ("platform", "python")  # recorded, but not what the floating-point results depend on

# the scenario of tests/_small_models.py, whose fitted models are saved here (importing it would regenerate its
# training data, seconds of work this test does not need)
SCENARIO = Scenario(t_final_s=20.0)
# the catalogue's scenario with sensor errors beyond the defaults (bias, initial-bias spread, a limited field of view)
NOISE = SensorNoise(
    mag_noise_nT=150.0,
    mag_bias_nT=(40.0, -25.0, 10.0),
    sun_noise_deg=0.2,
    sun_fov_half_angle_deg=100.0,
    gyro_noise_radps=6e-4,
    gyro_bias_radps=(1e-3, -5e-4, 2e-4),
    gyro_bias_std_radps=5e-4,
    gyro_bias_walk_radps_per_sqrt_s=2e-5,
)
CATALOGUE_SCENARIO = replace(SCENARIO, sensors=NOISE)
SYSTEM_RUN = {"t_final": 1.0, "dt": SCENARIO.dt_s, "log_every": 5}  # 100 steps, 21 logged samples


# ---- the machine the bits depend on ------------------------------------------------------------------------------


def machine() -> dict:
    """What numpy's and numba's floating-point results depend on here: platform, versions, CPU dispatch."""
    features = numpy_cpu_features()
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "libc": " ".join(platform.libc_ver()),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "numpy_cpu_features": features,
        "numba_cpu_name": numba.config.CPU_NAME or llvmlite.binding.get_host_cpu_name(),
        "numba_cpu_features": numba.config.CPU_FEATURES or llvmlite.binding.get_host_cpu_features().flatten(),
    }


def numpy_cpu_features() -> list:
    """The CPU features numpy's dispatch found on this machine (those it reports True)."""
    from numpy._core._multiarray_umath import __cpu_features__

    return sorted(name for name, present in __cpu_features__.items() if present)


# ---- the diagrams --------------------------------------------------------------------------------------------------


def _runs(seed: int) -> tuple:
    """B per-run attitudes, rates, inertias (principal moments) and orbit starts."""
    rng = np.random.default_rng(seed)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-30, 30, (BATCH, 3))))
    omega0 = rng.uniform(-0.05, 0.05, (BATCH, 3))
    inertia = np.asarray(SCENARIO.inertia_kgm2) * rng.uniform(0.9, 1.1, (BATCH, 3))
    starts = OrbitStarts(rng.uniform(0.0, 3e7, BATCH), rng.uniform(0.0, 360.0, BATCH))
    return q0, omega0, inertia, starts


def sensor_loop() -> Diagram:
    """The sensors with every option, TRIAD, a PID, PWPF and thrusters, the disturbances, rate B-dot, a constant."""
    q0, omega0, inertia, starts = _runs(1)
    mag, sun, gyro = NOISY
    pd = PIDGains.from_natural_frequency(SCENARIO.inertia_kgm2, 0.6, 0.8)
    gains = [PIDGains(pd.kp * s, pd.kd * s, 0.05 * pd.kp, 0.02) for s in (0.8, 1.0, 1.3)]
    stuck = np.zeros((BATCH, 3), dtype=bool)
    stuck[1, 2] = True
    moments = inertia[:, :, None] * np.eye(3)
    disturbances = DisturbanceSettings(terms=("gravity_gradient", "drag", "srp", "dipole"), dipole_Am2=(0.3, -0.2, 0.5))
    blocks = [
        RigidBody(moments, q0, omega0),
        OrbitEnvironment(SCENARIO.orbit, SCENARIO.epoch, 10.0, starts=starts),
        Magnetometer(**mag),
        SunSensor(**sun),
        RateGyro(**gyro),
        TriadEstimator(),
        QuaternionPID(gains, SCENARIO.q_cmd, 0.05, sample_time=0.02),
        PWPFModulator(0.05, PWPFParameters(k_m=4.0, t_m_s=0.3), sample_time=0.05),
        Thrusters([0.05, 0.04, 0.05], min_on_time_s=0.03, stuck_off=stuck),
        *disturbances.blocks(moments),
        RateBDotController(2.0, [5.0, 4.0, 6.0], sample_time=0.1),
        Magnetorquers([5.0, 4.0, 6.0]),
        Constant("offset", "offset_torque", [1e-4, -2e-4, 3e-5], unit="N·m"),
    ]
    connections = {
        "controller.q": "triad.q_est",
        "controller.omega": "gyro.omega_meas",
        "pwpf.torque_cmd": "controller.torque",
        "plant.torque": "thrusters.torque",
        "rate_bdot.omega": "gyro.omega_meas",
        "magnetorquers.dipole_cmd": "rate_bdot.dipole_cmd",
    }
    return Diagram(blocks, connections=connections)


def _mission() -> tuple:
    q0, omega0, _, _ = _runs(2)
    return DetumbleScenario(), q0, omega0 * 3.0


def detumble() -> Diagram:
    """The mission's phase 1: wheeled body, one orbit's environment, magnetometer, B-dot, magnetorquers."""
    scenario, q0, omega0 = _mission()
    return detumble_diagram(scenario, q0, omega0)


def slew() -> Diagram:
    """The mission's phase 2: PID through the wheel allocation, momentum dumping into the magnetorquers."""
    scenario, q0, omega0 = _mission()
    speeds = np.random.default_rng(3).uniform(-200.0, 200.0, (BATCH, wheel_axes(scenario).shape[0]))
    return slew_diagram(scenario, q0, omega0 * 0.1, speeds)


DIAGRAMS = {  # name -> (builder, simulate's arguments)
    "sensor_loop": (sensor_loop, {"t_final": 4.0, "dt": 0.01, "log_every": 10}),
    "detumble": (detumble, {"t_final": 20.0, "dt": 0.25, "log_every": 4}),
    "slew": (slew, {"t_final": 4.0, "dt": 0.05, "log_every": 4}),
}


def catalogue() -> list:
    """Every system that builds (controller × observer × modulator × actuator), noisy and noise-free, and monitors."""
    specs = []
    for controller, observer, modulator, actuator in itertools.product(CONTROLLERS, OBSERVERS, MODULATORS, ACTUATORS):
        if (controller == "integrated") != (observer == "none") or (actuator == "wheels" and modulator != "none"):
            continue
        spec = SystemSpec(controller, observer, modulator, actuator=actuator)
        specs.append(spec)
        if spec.uses_sensors:  # without sensors the noise-free system is the same diagram
            specs.append(replace(spec, sensor_noise=False))
    specs += [
        SystemSpec("pid", "triad", monitors=("ekf", "anfis")),
        SystemSpec("anfis", "truth", record_sensors=True),
        SystemSpec("pid", "triad", monitors=("ukf",)),  # the UKF has no compiled step: the Python loop only
    ]
    return specs


def system_name(spec: SystemSpec) -> str:
    """The case name of a catalogue system: its spec's fields."""
    extra = [f"monitors {'+'.join(spec.monitors)}"] if spec.monitors else []
    extra += ["record sensors"] if spec.record_sensors else []
    noise = "noisy" if spec.sensor_noise else "noise-free"
    return " ".join([spec.controller, spec.observer, spec.modulator, spec.actuator, noise, *extra]).replace(" ", "_")


SYSTEMS = {system_name(spec): spec for spec in catalogue()}


def system(spec: SystemSpec, models: dict) -> Diagram:
    """A catalogue system of B runs with their own attitudes, inertias and orbit starts."""
    q0, _, inertia, starts = _runs(7)
    return build_system(spec, CATALOGUE_SCENARIO, models=models, q0=q0, inertia=inertia, starts=starts)


# each shipped block -> (the diagram that exercises it, the block's name in it)
BLOCKS = {
    "rigid_body": ("sensor_loop", "plant"),
    "environment_orbit_starts": ("sensor_loop", "environment"),
    "magnetometer": ("sensor_loop", "magnetometer"),
    "sun_sensor": ("sensor_loop", "sun_sensor"),
    "gyro_noise_walk_jump": ("sensor_loop", "gyro"),
    "triad": ("sensor_loop", "triad"),
    "quaternion_pid": ("sensor_loop", "controller"),
    "pwpf": ("sensor_loop", "pwpf"),
    "thrusters": ("sensor_loop", "thrusters"),
    "gravity_gradient": ("sensor_loop", "gravity_gradient"),
    "drag": ("sensor_loop", "drag"),
    "srp": ("sensor_loop", "srp"),
    "residual_dipole": ("sensor_loop", "residual_dipole"),
    "disturbance_sum": ("sensor_loop", "disturbances"),
    "rate_bdot": ("sensor_loop", "rate_bdot"),
    "magnetorquers": ("sensor_loop", "magnetorquers"),
    "constant": ("sensor_loop", "offset"),
    "wheeled_body": ("slew", "plant"),
    "environment_one_orbit": ("detumble", "environment"),
    "bdot": ("detumble", "bdot"),
    "magnetorquers_detumble": ("detumble", "magnetorquers"),
    "wheel_allocation": ("slew", "allocation"),
    "momentum_dumping": ("slew", "dumping"),
    "mekf": ("pid_ekf_none_direct_noisy", "ekf"),
    "anfis_observer": ("anfis_anfis_none_direct_noisy", "anfis_observer"),
    "anfis_controller": ("anfis_anfis_none_direct_noisy", "controller"),
    "safe_anfis_controller": ("safe_triad_pwpf_direct_noisy", "controller"),
    "integrated_anfis": ("integrated_none_none_direct_noisy", "controller"),
    "ukf": ("pid_triad_none_direct_noisy_monitors_ukf", "ukf"),
}


# ---- running them ----------------------------------------------------------------------------------------------------


def build(name: str, models: dict) -> tuple:
    """The diagram of a case name and simulate's arguments."""
    if name in DIAGRAMS:
        builder, run = DIAGRAMS[name]
        return builder(), run
    return system(SYSTEMS[name], models), SYSTEM_RUN


def run(diagram: Diagram, options: dict, engine: str) -> dict:
    """Every logged signal of a simulation, and which runs failed, by name."""
    options = dict(options)
    t_final, dt = options.pop("t_final"), options.pop("dt")
    result = simulate(diagram, t_final, dt, batch=BATCH, seed=SEED, on_nonfinite="mark", engine=engine, **options)
    if engine == "compiled":
        assert result.engine == "compiled", result.engine
    arrays = {key: np.asarray(result.signals[key]) for key in result.signals}
    return {"signals": arrays, "failed": result.failed, "failures": list(result.failures), "notes": list(result.notes)}


def saved_models() -> dict:
    """The ANFIS models saved next to the references."""
    return {key: load_model(ANFISRegressor, DATA / "models" / f"{key}.npz") for key in MODEL_KEYS}


# ---- the test --------------------------------------------------------------------------------------------------------


@functools.cache
def _references() -> tuple:
    with np.load(REFERENCES, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    return arrays, json.loads(MANIFEST.read_text(encoding="utf-8"))


@functools.cache
def _models() -> dict:
    return saved_models()


@functools.cache
def _result(name: str, engine: str) -> dict:
    diagram, options = build(name, _models())
    return run(diagram, options, engine)


def _differences(recorded: dict) -> list:
    here = machine()
    return [key for key in recorded if key not in INFORMATIVE and recorded[key] != here.get(key)]


def _compare(name: str, engine: str, prefix: str = "") -> None:
    arrays, manifest = _references()
    recorded = manifest["cases"][name]
    result = _result(name, engine)
    keys = [key for key in recorded["signals"] if key.startswith(prefix)]
    assert keys, f"no recorded signal of {prefix!r} in {name}"
    assert sorted(k for k in result["signals"] if k.startswith(prefix)) == sorted(keys), "the logged signals changed"
    differ = _differences(manifest["machine"])
    for key in keys:
        expected, got = arrays[f"{name}/{key}"], result["signals"][key]
        assert got.shape == expected.shape, f"{key}: shape {got.shape}, recorded {expected.shape}"
        if not differ:
            same = np.array_equal(got, expected, equal_nan=True)
            same = same and np.array_equal(np.signbit(got), np.signbit(expected))  # -0.0 is not 0.0
            assert same, f"{name} ({engine}) {key}: differs from the recording by up to {_largest(got, expected)}"
        else:
            scale = float(np.nanmax(np.abs(expected))) if np.isfinite(expected).any() else 1.0
            np.testing.assert_allclose(
                got,
                expected,
                rtol=1e-12,
                atol=1e-12 * scale,
                equal_nan=True,
                err_msg=f"{name} ({engine}) {key}; compared to 1e-12, not to the bit: this machine differs from the "
                f"recording one in {', '.join(differ)}",
            )
    np.testing.assert_array_equal(result["failed"], arrays[f"{name}/<failed>"])
    assert result["notes"] == recorded["notes"] and result["failures"] == recorded["failures"]


def _largest(got: np.ndarray, expected: np.ndarray) -> float:
    with np.errstate(invalid="ignore"):
        return float(np.nanmax(np.abs(got - expected))) if got.size else 0.0


def _engines(name: str) -> list:
    """Both engines, or the Python loop only for a system holding a block without a compiled step (the UKF)."""
    return ["python"] if SYSTEMS.get(name, SystemSpec()).monitors == ("ukf",) else list(ENGINES)


# the systems whose compiled loops the reproduction (test_reproduce) and the notebooks (test_docs, 08 and 11) build
# too, with the same structure: their cases run in the group of those two modules, before them (conftest.py), so
# that the reproduction and the notebooks find these loops compiled on disk instead of compiling them again
REPRODUCTION_SYSTEMS = (
    "pid_ekf_none_direct_noisy",
    "pid_ekf_pwpf_direct_noisy",
    "pid_triad_none_direct_noisy",
    "pid_triad_pwpf_direct_noisy",
    "safe_triad_pwpf_direct_noisy",
    "anfis_anfis_none_direct_noisy",
    "integrated_none_none_direct_noisy",
    "pid_ekf_none_wheels_noisy",
    "pid_triad_none_wheels_noisy",
    "anfis_triad_none_direct_noisy",
    "anfis_triad_pwpf_direct_noisy",
    "anfis_triad_none_wheels_noisy",
)


def case_group(name: str) -> str:
    """The xdist group of the case ``name`` (conftest.py): shared with its noisy or noise-free twin (the same
    structure, the same compiled loop), and the reproduction's for :data:`REPRODUCTION_SYSTEMS`. Other modules
    flying a case's loop put their tests in its group."""
    structure = name.replace("_noise-free", "_noisy")
    return "reproduction" if structure in REPRODUCTION_SYSTEMS else f"bit_identity:{structure}"


def _case(name: str, *values: str):
    """A case's parameters, on the xdist worker of every test that reads the simulation ``name``."""
    return pytest.param(*values, id="-".join(values), marks=pytest.mark.xdist_group(case_group(name)))


BLOCK_CASES = [_case(name, block, engine) for block, (name, _) in BLOCKS.items() for engine in _engines(name)]
SYSTEM_CASES = [_case(name, name, engine) for name in SYSTEMS for engine in _engines(name)]


@pytest.mark.parametrize("block, engine", BLOCK_CASES)
def test_block_gives_the_recorded_bits(block, engine):
    name, block_name = BLOCKS[block]
    _compare(name, engine, prefix=f"{block_name}.")


@pytest.mark.parametrize("name, engine", SYSTEM_CASES)
def test_system_gives_the_recorded_bits(name, engine):
    _compare(name, engine)


def test_the_references_cover_every_case():
    arrays, manifest = _references()
    assert set(manifest["cases"]) == set(DIAGRAMS) | set(SYSTEMS)
    assert set(REPRODUCTION_SYSTEMS) <= set(SYSTEMS)  # a renamed system is not silently moved out of its group
    for name, case in manifest["cases"].items():
        assert {f"{name}/{key}" for key in case["signals"]} | {f"{name}/<failed>"} <= set(arrays), name
