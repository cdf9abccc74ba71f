"""Sensor models: exact without noise, matching statistics with noise, seeded."""

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from adcs_toolbox.core.attitude import attitude_angle, quat_to_dcm
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation import triad
from adcs_toolbox.experiments import Scenario, run_pd_loop, sensor_loop
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sim import Constant, Diagram, simulate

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
