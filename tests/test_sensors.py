"""Sensor models: exact without noise, matching statistics with noise, seeded."""

import numpy as np
import pytest
from reference import sensors as ref
from scipy import stats
from scipy.spatial.transform import Rotation

from adcs_toolbox.core.attitude import attitude_angle, quat_to_dcm
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation import triad
from adcs_toolbox.experiments import Scenario, run_pd_loop, sensor_loop
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sim import Constant, Diagram, simulate
from adcs_toolbox.sim.block import StepContext

N_RUNS = 200
Q = Rotation.random(N_RUNS, random_state=4).as_quat()
MAG = np.array([21000.0, -4000.0, 33000.0])
SUN = np.array([0.2, 0.9, 0.39]) / np.linalg.norm([0.2, 0.9, 0.39])


def sources():
    return [
        Constant("att", "q", Q),
        Constant("field", "mag_eci", MAG),
        Constant("sun", "sun_eci", SUN),
        Constant("rate", "omega", np.array([0.01, -0.02, 0.03])),
    ]


def run(*sensors, t_final=1.0, seed=0):
    return simulate(Diagram([*sources(), *sensors]), t_final, 0.01, batch=N_RUNS, seed=seed)


def chi2_ok(total, dof):
    """Two-sided 1e-4 test of a chi-square statistic."""
    return stats.chi2.ppf(1e-4, dof) < total < stats.chi2.ppf(1 - 1e-4, dof)


def test_noise_free_outputs_are_the_rotated_reference():
    res = run(
        Magnetometer(noise_std_nT=0.0),
        SunSensor(noise_std_deg=0.0),
        RateGyro(noise_std_radps=0.0, bias_walk_radps_per_sqrt_s=0.0),
    )
    c = quat_to_dcm(Q)
    np.testing.assert_allclose(res.signals["mag_body"][:, 0], c @ MAG, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.signals["mag_dir"][:, 0], c @ MAG / np.linalg.norm(MAG), atol=1e-15)
    np.testing.assert_allclose(res.signals["sun_body"][:, 5], c @ SUN, atol=1e-15)
    np.testing.assert_array_equal(res.signals["omega_meas"][:, 3], np.broadcast_to([0.01, -0.02, 0.03], (N_RUNS, 3)))


def test_magnetometer_noise_statistics():
    sigma = 150.0
    res = run(Magnetometer(noise_std_nT=sigma, bias_nT=[10.0, 0.0, -20.0]))
    resid = res.signals["mag_body"] - (quat_to_dcm(Q) @ MAG)[:, None, :] - np.array([10.0, 0.0, -20.0])
    assert chi2_ok(np.sum((resid / sigma) ** 2), resid.size)
    assert np.abs(resid.mean(axis=(0, 1))).max() < 5 * sigma / np.sqrt(resid.shape[0] * resid.shape[1])


def test_sun_sensor_angular_noise_is_chi_square_2():
    sigma_deg = 0.5
    res = run(SunSensor(noise_std_deg=sigma_deg))
    truth = (quat_to_dcm(Q) @ SUN)[:, None, :]
    angle = np.arccos(np.clip(np.sum(res.signals["sun_body"] * truth, axis=-1), -1, 1))
    np.testing.assert_allclose(np.linalg.norm(res.signals["sun_body"], axis=-1), 1.0, atol=1e-12)
    assert chi2_ok(np.sum((np.tan(angle) / np.deg2rad(sigma_deg)) ** 2), 2 * angle.size)


def test_sun_sensor_eclipse_and_field_of_view():
    shadow = Constant("shadow", "eclipse", np.array([1.0]))
    res = simulate(Diagram([*sources(), shadow, SunSensor()]), 0.1, 0.01, batch=N_RUNS)
    assert np.all(res.signals["sun_valid"] == 0) and np.all(res.signals["sun_body"] == 0)
    res = run(SunSensor(noise_std_deg=0.0, fov_half_angle_deg=60.0), t_final=0.1)
    inside = (quat_to_dcm(Q) @ SUN)[:, 2] >= np.cos(np.deg2rad(60.0))
    np.testing.assert_array_equal(res.signals["sun_valid"][:, 0, 0], inside.astype(float))


def test_gyro_noise_and_bias_walk():
    sigma, walk, t_final = 1e-3, 2e-4, 20.0
    res = run(RateGyro(noise_std_radps=sigma, bias_walk_radps_per_sqrt_s=0.0, bias_std_radps=0.0))
    resid = res.signals["omega_meas"] - np.array([0.01, -0.02, 0.03])
    assert chi2_ok(np.sum((resid / sigma) ** 2), resid.size)
    res = run(RateGyro(noise_std_radps=0.0, bias_walk_radps_per_sqrt_s=walk), t_final=t_final)
    final_bias = res.signals["gyro_bias"][:, -1]
    # the walk after 1999 updates of 0.01 s has variance σ_u² · 19.99 s per axis
    assert chi2_ok(np.sum(final_bias**2 / (walk**2 * 19.99)), final_bias.size)


def test_same_seed_same_samples():
    a = run(Magnetometer(), SunSensor(), RateGyro(bias_std_radps=1e-3), seed=11)
    b = run(Magnetometer(), SunSensor(), RateGyro(bias_std_radps=1e-3), seed=11)
    c = run(Magnetometer(), SunSensor(), RateGyro(bias_std_radps=1e-3), seed=12)
    for name in ("mag_body", "sun_body", "omega_meas"):
        np.testing.assert_array_equal(a.signals[name], b.signals[name])
        assert not np.array_equal(a.signals[name], c.signals[name])


@pytest.mark.parametrize(
    "factory, match",
    [
        (lambda: Magnetometer(noise_std_nT=-1.0), "`noise_std_nT`"),
        (lambda: SunSensor(noise_std_deg=-0.1), "`noise_std_deg`"),
        (lambda: SunSensor(fov_half_angle_deg=200.0), "`fov_half_angle_deg`"),
        (lambda: RateGyro(noise_std_radps=-1e-3), "`noise_std_radps`"),
        (lambda: Magnetometer(dropout_probability=1.0), "`dropout_probability`"),
        (lambda: RateGyro(bias_radps=[1.0, 2.0]), "`bias_radps`"),
    ],
)
def test_bad_sensor_parameters(factory, match):
    with pytest.raises(ValidationError, match=match):
        factory()


def test_triad_recovers_attitude_without_noise_and_refuses_parallel_pairs():
    rng = np.random.default_rng(2)
    r1, r2 = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    q = Rotation.random(50, random_state=9).as_quat()
    est = triad(np.einsum("bij,bj->bi", quat_to_dcm(q), r1), np.einsum("bij,bj->bi", quat_to_dcm(q), r2), r1, r2)
    assert attitude_angle(q, est).max() < 1e-9
    with pytest.raises(ValidationError, match="parallel"):
        triad([1.0, 0, 0], [-2.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0])
    with pytest.raises(ValidationError, match="`b2`"):
        triad([1.0, 0, 0], [0.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0])


def test_closed_loop_through_sensors_reaches_the_target():
    sc = Scenario()
    res = run_pd_loop(sc, feedback="sensors")
    final = np.rad2deg(attitude_angle(res.signals["plant.q"][0, -1], sc.q_cmd))
    assert final < 0.5  # sensor-noise limited, not zero
    quiet = simulate(sensor_loop(sc, noise=sc.sensors.noise_free()), sc.t_final_s, sc.dt_s)
    assert np.rad2deg(attitude_angle(quiet.signals["plant.q"][0, -1], sc.q_cmd)) < 1e-3


def _stuck_readings(before_field, after_field):
    from adcs_toolbox.sensors.magnetometer import Magnetometer
    from adcs_toolbox.sim.block import StepContext

    mag = Magnetometer(noise_std_nT=0.0, fault="stuck", fault_start_s=1.0)
    q = np.tile([0.0, 0.0, 0.0, 1.0], (len(before_field), 1))
    before, after = {"q": q, "mag_eci": np.array(before_field)}, {"q": q, "mag_eci": np.array(after_field)}
    ctx = StepContext(None)
    x = mag.initial_state(len(q), None)
    ctx.outputs = mag.output(0.5, x, before, ctx)
    x = mag.update(0.5, x, before, 0.01, ctx)
    ctx.outputs = y = mag.output(1.5, x, after, ctx)
    x = mag.update(1.5, x, after, 0.01, ctx)
    return y["mag_body"], mag.output(2.0, x, after, ctx)["mag_body"]


@pytest.mark.parametrize("before", [[[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0], [1e4, 2e4, 3e4]]])
def test_stuck_magnetometer_holds_a_genuine_zero_reading_per_run(before):
    """The last reading before the fault is held even when it is exactly zero, run by run."""
    after = [[5e3, 5e3, 5e3], [7e3, 8e3, 9e3]][: len(before)]
    first, later = _stuck_readings(before, after)
    np.testing.assert_array_equal(first, before)  # stuck at the last reading before the fault
    np.testing.assert_array_equal(later, before)


def one_sample(sensor, u, *, t=0.0, shared=frozenset(), seed=5):
    """``sensor``'s outputs at ``t`` for the inputs ``u``, with the random streams of ``seed``."""
    ctx = StepContext(BatchGenerator(seed, sensor.name, range(N_RUNS)), shared)
    return sensor.output(t, sensor.initial_state(N_RUNS, ctx.rng), u, ctx)


def rows(v):
    return np.broadcast_to(np.asarray(v, float), (N_RUNS, np.size(v)))


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"noise_std_nT": 0.0}, {"bias_nT": (50.0, 0.0, -20.0), "dropout_probability": 0.3}],
    ids=["default", "noise-free", "bias+dropout"],
)
def test_magnetometer_matches_the_textbook_model(kwargs):
    mag = Magnetometer(**kwargs)
    y = one_sample(mag, {"q": Q, "mag_eci": rows(MAG)})
    draws = BatchGenerator(5, mag.name, range(N_RUNS))  # the same streams, drawn in the same order
    noise = draws.normal((3,), mag.noise_std_nT) if mag.noise_std_nT else np.zeros((N_RUNS, 3))
    kept = draws.uniform((1,))[:, 0] >= mag.dropout_probability if mag.dropout_probability else np.ones(N_RUNS, bool)
    for b in range(N_RUNS):
        reading, direction, valid = ref.magnetometer(Q[b], MAG, mag.bias_nT, noise[b], kept[b])
        np.testing.assert_allclose(y["mag_body"][b], reading, rtol=1e-13, atol=1e-9)  # nT
        np.testing.assert_allclose(y["mag_dir"][b], direction, rtol=0, atol=1e-14)
        assert y["mag_valid"][b, 0] == valid
    assert 0 < kept.sum() < N_RUNS or not mag.dropout_probability


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"noise_std_deg": 0.0}, {"fov_half_angle_deg": 60.0, "dropout_probability": 0.2, "boresight": (1, 1, 0)}],
    ids=["default", "noise-free", "fov+dropout"],
)
@pytest.mark.parametrize("shared_eclipse", [True, False])
def test_sun_sensor_matches_the_textbook_model(kwargs, shared_eclipse):
    sun = SunSensor(**kwargs)
    eclipse = rows([0.0]) if shared_eclipse else (np.arange(N_RUNS) % 5 == 0).astype(float)[:, None]
    u = {"q": Q, "sun_eci": rows(SUN), "eclipse": eclipse}
    y = one_sample(sun, u, shared=frozenset({"sun_eci", "eclipse"} if shared_eclipse else {"sun_eci"}))
    draws = BatchGenerator(5, sun.name, range(N_RUNS))
    noise = draws.normal((3,), np.deg2rad(sun.noise_std_deg))
    kept = draws.uniform((1,))[:, 0] >= sun.dropout_probability if sun.dropout_probability else np.ones(N_RUNS, bool)
    for b in range(N_RUNS):
        reading, valid = ref.sun_sensor(
            Q[b],
            SUN,
            noise[b],
            eclipse=eclipse[b, 0] > 0.5,
            boresight=sun.boresight,
            fov_deg=sun.fov_half_angle_deg,
            kept=kept[b],
        )
        np.testing.assert_allclose(y["sun_body"][b], reading, rtol=0, atol=1e-14)
        assert y["sun_valid"][b, 0] == valid
    assert 0 < y["sun_valid"].sum() < N_RUNS or (shared_eclipse and "fov_half_angle_deg" not in kwargs)


def test_noise_free_sensors_agree_with_scipy():
    y = one_sample(Magnetometer(noise_std_nT=0.0), {"q": Q, "mag_eci": rows(MAG)})
    np.testing.assert_allclose(y["mag_body"], Rotation.from_quat(Q).inv().apply(MAG), rtol=1e-14, atol=1e-9)
    y = one_sample(SunSensor(noise_std_deg=0.0), {"q": Q, "sun_eci": rows(SUN), "eclipse": rows([0.0])})
    np.testing.assert_allclose(y["sun_body"], Rotation.from_quat(Q).inv().apply(SUN), rtol=0, atol=1e-15)


def test_gyro_matches_the_textbook_model():
    gyro = RateGyro(bias_radps=(1e-3, 0.0, -2e-3), bias_std_radps=1e-3, bias_walk_radps_per_sqrt_s=1e-4)
    omega = np.random.default_rng(1).normal(size=(N_RUNS, 3)) * 0.01
    ctx = StepContext(BatchGenerator(5, gyro.name, range(N_RUNS)))
    x = gyro.initial_state(N_RUNS, ctx.rng)
    assert gyro.state.fields == {"bias": (3,)}
    y = gyro.output(0.0, x, {"omega": omega}, ctx)
    x_next = gyro.update(0.0, x, {"omega": omega}, 0.01, ctx)
    draws = BatchGenerator(5, gyro.name, range(N_RUNS))
    bias = gyro.bias_radps + draws.normal((3,), 1e-3)
    noise = draws.normal((3,), gyro.noise_std_radps)
    walk = draws.standard_normal((3,))
    for b in range(N_RUNS):
        np.testing.assert_allclose(y["omega_meas"][b], ref.gyro(omega[b], bias[b], noise[b]), rtol=1e-15, atol=1e-18)
        np.testing.assert_allclose(x_next[b], ref.gyro_bias_step(bias[b], 1e-4, 0.01, walk[b]), rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(y["gyro_bias"], bias)


_NO_JIT_SCRIPT = """
import sys
import numpy as np
from scipy.spatial.transform import Rotation
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.estimation import TriadEstimator
from adcs_toolbox.sensors import Magnetometer, SunSensor
from adcs_toolbox.sim.block import StepContext

n = 16
q = Rotation.random(n, random_state=3).as_quat()
sun, field = np.array([0.6, 0.8, 0.0]), np.array([2e4, -1e4, 3e4])
out = {}
mag, sen = Magnetometer(dropout_probability=0.3), SunSensor(fov_half_angle_deg=70.0, dropout_probability=0.2)
for block, u in ((mag, {"q": q, "mag_eci": np.tile(field, (n, 1))}),
                 (sen, {"q": q, "sun_eci": np.tile(sun, (n, 1)), "eclipse": np.zeros((n, 1))})):
    ctx = StepContext(BatchGenerator(4, block.name, range(n)))
    out.update(block.output(0.0, block.initial_state(n, ctx.rng), u, ctx))
triad = TriadEstimator()
u = {"sun_body": out["sun_body"], "mag_dir": out["mag_dir"], "sun_eci": np.tile(sun, (n, 1)),
     "mag_eci": np.tile(field, (n, 1)), "sun_valid": out["sun_valid"], "mag_valid": out["mag_valid"]}
out.update(triad.output(0.0, triad.initial_state(n, None), u, StepContext(None)))
np.savez(sys.argv[1], **out)
"""


def test_kernels_run_the_same_source_without_jit(tmp_path):
    """``NUMBA_DISABLE_JIT=1`` runs the kernels as Python: the same numbers as compiled."""
    import os
    import subprocess
    import sys

    results = {}
    for jit in ("0", "1"):
        path = tmp_path / f"jit{jit}.npz"
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        subprocess.run([sys.executable, "-c", _NO_JIT_SCRIPT, str(path)], check=True, env=env, timeout=300)
        results[jit] = dict(np.load(path))
    assert results["0"].keys() == results["1"].keys() and "q_est" in results["0"]
    for key, value in results["0"].items():
        np.testing.assert_array_equal(value, results["1"][key], err_msg=key)
