"""The sensors in the compiled engine against the Python loop: the same bits, noise, dropouts and faults included.

The diagrams are a rigid body under a PID reading the truth, a test source of the inertial
field, sun line and eclipse (``_Sky``, per-run field phases), and the three sensors with
their options: white noise, bias, random walk, the gyro's bias jump, dropouts, the
"dropout" and "stuck" faults, sample times. Every logged signal must agree to the bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.estimation import TriadEstimator
from adcs_toolbox.experiments import Scenario, sensor_blocks
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sensors._kernels import tilt
from adcs_toolbox.sim import Block, CompiledStep, Diagram, Draw, Port, simulate
from adcs_toolbox.sim.block import StepContext

INERTIA = np.array([10.0, 12.0, 8.0])
PD = PIDGains.from_natural_frequency(INERTIA, 0.6, 0.8)
T_FINAL, DT = 4.0, 0.01


@numba.njit(cache=True)
def _sky_step(t, x, phase, mag_eci, sun_eci, eclipse):
    """A turning field (nT), a turning sun line and an eclipse from 1.0 to 1.7 s, for one run."""
    a = 0.3 * t + phase[0]
    mag_eci[0], mag_eci[1], mag_eci[2] = 20000.0 * math.cos(a), 20000.0 * math.sin(a), 30000.0
    s1, s2, s3 = math.cos(0.2 * t), 0.3, math.sin(0.2 * t)
    norm = math.sqrt(s1 * s1 + s2 * s2 + s3 * s3)
    sun_eci[0], sun_eci[1], sun_eci[2] = s1 / norm, s2 / norm, s3 / norm
    eclipse[0] = 1.0 if 1.0 <= t < 1.7 else 0.0


class _Sky(Block):
    """Inertial field, sun line and eclipse; the field's phase per run (rad), one kernel for both engines."""

    outputs = (Port("mag_eci", (3,), "nT"), Port("sun_eci", (3,)), Port("eclipse", (1,)))
    feedthrough = False

    def __init__(self, phase) -> None:
        super().__init__("sky")
        self.phase = np.ascontiguousarray(np.reshape(phase, (-1, 1)), dtype=float)

    def output(self, t, x, u, ctx):
        batch = x.shape[0]
        mag, sun, eclipse = np.empty((batch, 3)), np.empty((batch, 3)), np.empty((batch, 1))
        for b in range(batch):
            _sky_step(t, x[b], self.phase[b if len(self.phase) > 1 else 0], mag[b], sun[b], eclipse[b])
        return {"mag_eci": mag, "sun_eci": sun, "eclipse": eclipse}

    def compiled(self) -> CompiledStep:
        return CompiledStep(params=(self.phase,), batched=(True,), output=_sky_step)


def _diagram(batch: int, mag: dict, sun: dict, gyro: dict, *, runs=None) -> Diagram:
    """Rigid body (per-run initial states), the sky (per-run phases), the sensors and a PID on the truth."""
    rng = np.random.default_rng(11)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-90, 90, (8, 3))))
    omega0 = rng.uniform(-0.2, 0.2, (8, 3))
    phase = rng.uniform(0, 2 * np.pi, 8)
    pick = slice(0, batch) if runs is None else list(runs)
    blocks = [
        RigidBody(INERTIA, q0[pick], omega0[pick]),
        _Sky(phase[pick]),
        Magnetometer(**mag),
        SunSensor(**sun),
        RateGyro(**gyro),
        QuaternionPID(PD, [0.0, 0.0, 0.0, 1.0], 0.3),
    ]
    return Diagram(blocks, connections={"controller.q": "plant.q", "controller.omega": "plant.omega"})


NOISY = (
    {
        "noise_std_nT": 100.0,
        "bias_nT": (30.0, -20.0, 10.0),
        "dropout_probability": 0.1,
        "fault": "stuck",
        "fault_start_s": 1.5,
        "sample_time": 0.05,
    },
    {
        "noise_std_deg": 0.5,
        "fov_half_angle_deg": 60.0,
        "boresight": (1.0, 1.0, 0.0),
        "dropout_probability": 0.2,
        "fault": "dropout",
        "fault_start_s": 3.0,
        "sample_time": 0.02,
    },
    {
        "noise_std_radps": 5e-4,
        "bias_radps": (1e-3, 0.0, -1e-3),
        "bias_std_radps": 2e-3,
        "bias_walk_radps_per_sqrt_s": 1e-4,
        "bias_jump_radps": (0.01, 0.0, 0.02),
        "bias_jump_s": 2.0,
        "sample_time": 0.03,
    },
)
CASES = {
    "noisy, faults, sample times": NOISY,
    "noise-free": (
        {"noise_std_nT": 0.0},
        {"noise_std_deg": 0.0},
        {"noise_std_radps": 0.0, "bias_walk_radps_per_sqrt_s": 0.0},
    ),
    "defaults": ({}, {}, {}),
    "dropout faults, jump without walk": (
        {"fault": "dropout", "fault_start_s": 2.0, "dropout_probability": 0.3},
        {"dropout_probability": 0.5, "fov_half_angle_deg": 100.0},
        {"bias_jump_radps": (0.0, 0.05, 0.0), "bias_jump_s": 1.0, "bias_walk_radps_per_sqrt_s": 0.0},
    ),
    "stuck from the start, no noise": (
        {"fault": "stuck", "fault_start_s": 0.0, "noise_std_nT": 0.0, "dropout_probability": 0.4},
        {"fov_half_angle_deg": 100.0, "fault": "dropout", "fault_start_s": 0.0},
        {"bias_std_radps": 5e-4, "sample_time": 0.02},
    ),
}


def _bits(values) -> np.ndarray:
    """The float64 values as their bit patterns (so -0.0 differs from 0.0, as one NaN from another)."""
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)


def _same(fast, slow) -> None:
    assert fast.engine == "compiled" and slow.engine.startswith("python")
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(_bits(fast.signals[key]), _bits(slow.signals[key]), err_msg=key)
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures and fast.notes == slow.notes


def _both(diagram, batch, **options):
    fast = simulate(diagram, T_FINAL, DT, batch=batch, seed=3, engine="compiled", **options)
    slow = simulate(diagram, T_FINAL, DT, batch=batch, seed=3, engine="python", **options)
    return fast, slow


@pytest.mark.parametrize("batch", [1, 6])
@pytest.mark.parametrize("case", list(CASES))
def test_sensors_bit_identical(case, batch):
    fast, slow = _both(_diagram(batch, *CASES[case]), batch)
    _same(fast, slow)
    if case.startswith("noisy") and batch > 1:  # the options did something
        signals = slow.signals
        assert 0 < signals["mag_valid"].mean() < 1 and 0 < signals["sun_valid"].mean() < 1
        held = signals["mag_body"][:, int(1.5 / DT) :]
        assert np.all(held == held[:, :1]), "stuck from 1.5 s"
        assert np.all(signals["sun_valid"][:, int(3.0 / DT) :] == 0.0), "dropout fault from 3 s"
        assert np.ptp(signals["gyro_bias"][:, :, 0], axis=1).min() > 0.005, "bias jump"


def test_substeps_and_decimated_logs():
    fast, slow = _both(_diagram(6, *NOISY), 6, substeps=3, log_every=5)
    _same(fast, slow)


def test_run_does_not_depend_on_its_batch():
    whole = simulate(_diagram(6, *NOISY), T_FINAL, DT, batch=6, seed=3, engine="compiled")
    alone = simulate(_diagram(1, *NOISY, runs=[4]), T_FINAL, DT, seed=3, runs=[4], engine="compiled")
    for key in alone.signals:
        np.testing.assert_array_equal(_bits(whole.signals[key][4:5]), _bits(alone.signals[key]), err_msg=key)


def test_draws_that_share_a_stream_buffer():
    """Equal scales share one buffer of the block's stream: initial bias, white noise and walk (0.5 = 1 · √0.25)."""
    gyro = {"noise_std_radps": 0.5, "bias_std_radps": 0.5, "bias_walk_radps_per_sqrt_s": 1.0, "sample_time": 0.25}
    mag = {"noise_std_nT": 1.0, "dropout_probability": 0.5}  # a normal and a uniform of one scale
    fast, slow = _both(_diagram(3, mag, {}, gyro), 3)
    _same(fast, slow)


def test_non_finite_run_marked_alike():
    diagram = _diagram(4, *NOISY)
    diagram.blocks[0].omega0[2] = 1e200  # run 2 overflows, and its sensors read NaN
    with pytest.warns(Warning):
        fast, slow = _both(diagram, 4, on_nonfinite="mark", log_every=2)
    _same(fast, slow)
    assert list(fast.failed) == [False, False, True, False]


def test_closed_loop_through_triad_and_gyro_with_the_orbit_environment():
    """The shipped sensor chain (environment with run-shared outputs, noisy sensors, TRIAD) closing the loop."""
    scenario = Scenario()
    plant = RigidBody(
        INERTIA, euler321_to_quat(np.deg2rad([[20.0, -10.0, 30.0], [-5.0, 40.0, 0.0]])), [0.01, 0.0, -0.02]
    )
    blocks = [plant, *sensor_blocks(scenario), TriadEstimator(), QuaternionPID(PD, scenario.q_cmd, 0.3)]
    diagram = Diagram(blocks, connections={"controller.q": "triad.q_est", "controller.omega": "gyro.omega_meas"})
    fast = simulate(diagram, 3.0, 0.1, batch=2, seed=5, engine="compiled")
    slow = simulate(diagram, 3.0, 0.1, batch=2, seed=5, engine="python")
    _same(fast, slow)


def test_draw_entries_follow_the_python_draws():
    """Noise-free or drop-free sensors declare constant rows (the Python method's zero noise / one draw)."""
    assert Magnetometer(noise_std_nT=0.0).compiled().draws == (
        Draw("output", "constant", (3,), value=0.0),
        Draw("output", "constant", (1,), value=1.0),
    )
    assert Magnetometer(dropout_probability=0.2).compiled().draws == (
        Draw("output", "normal", (3,), 100.0),
        Draw("output", "uniform", (1,)),
    )
    assert SunSensor(noise_std_deg=0.0).compiled().draws[0] == Draw("output", "normal", (3,), 0.0)  # always drawn
    walk = RateGyro(noise_std_radps=0.0, bias_walk_radps_per_sqrt_s=2e-6).compiled()
    assert walk.draws == (
        Draw("output", "constant", (3,), value=0.0),
        Draw("update", "normal", (3,), 2e-6, sqrt_dt=True),
    )
    # no update kernel where the Python update returns the state unchanged
    assert Magnetometer().compiled().update is None and Magnetometer(fault="stuck").compiled().update is not None
    # the gyro keeps its update kernel (a copy without walk or jump): noisy and noise-free gyros share a loop
    assert RateGyro(bias_walk_radps_per_sqrt_s=0.0).compiled().update is RateGyro().compiled().update


def test_stuck_reading_kept_for_the_update_is_per_simulation():
    """The buffer that carries a sample's reading from the output to the update kernel is new for each call."""
    mag = Magnetometer(fault="stuck")
    first, second = mag.compiled(), mag.compiled()
    assert first.params[-1] is not second.params[-1]


def test_python_methods_run_the_batched_kernels_on_one_row_as_on_many():
    """A run's sample is the same alone and in a batch (the per-run kernel under the batched one)."""
    rng = np.random.default_rng(2)
    q = euler321_to_quat(rng.uniform(-3, 3, (5, 3)))
    u = {"q": q, "mag_eci": rng.normal(size=(5, 3)) * 3e4, "sun_eci": np.tile([0.6, 0.8, 0.0], (5, 1))}
    u |= {"eclipse": np.zeros((5, 1)), "omega": rng.normal(size=(5, 3))}
    for block in (Magnetometer(dropout_probability=0.3), SunSensor(fov_half_angle_deg=80.0), RateGyro()):
        many = _sample(block, u, range(5))
        for b in range(5):
            one = _sample(block, {k: v[b : b + 1] for k, v in u.items()}, [b])
            for key in many:
                np.testing.assert_array_equal(
                    _bits(many[key][b : b + 1]), _bits(one[key]), err_msg=f"{block.name}.{key}"
                )


def _sample(block, u, runs):
    ctx = StepContext(BatchGenerator(9, block.name, runs))
    x = block.initial_state(len(runs), ctx.rng)
    ctx.outputs = block.output(0.5, x, u, ctx)
    return {**ctx.outputs, "<state>": block.update(0.5, x, u, 0.01, ctx)}


def test_tilt_of_no_direction_is_nan_not_an_exception():
    """``s + n⊥ = 0`` (a zero sun vector and zero noise) has no direction: NaN, which the engines report."""
    assert all(math.isnan(c) for c in tilt(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    np.testing.assert_array_equal(tilt(0.0, 0.0, 1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
