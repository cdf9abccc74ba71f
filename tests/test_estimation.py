"""Estimators: q-method/QUEST, the MEKF (filterpy and batched), the ANFIS observer."""

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from adcs_toolbox.core.attitude import attitude_angle, euler321_to_quat, inertial_to_body, quat_conjugate, quat_multiply
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.errors import ShapeError, ValidationError
from adcs_toolbox.estimation import ANFISObserver, MEKFEstimator, generate_observer_data, q_method, quest_covariance
from adcs_toolbox.experiments import Scenario, sensor_blocks
from adcs_toolbox.sensors import RateGyro, SunSensor
from adcs_toolbox.sim import Constant, Diagram, simulate

RNG = np.random.default_rng(0)


def small_angle(q_est, q_true):
    d = quat_multiply(quat_conjugate(q_est), q_true)
    return 2 * d[..., :3] * np.sign(d[..., 3:])


def test_q_method_exact_without_noise_and_nees_with_noise():
    n = 3000
    q = Rotation.random(n, random_state=1).as_quat()
    ref = RNG.normal(size=(n, 2, 3))
    ref /= np.linalg.norm(ref, axis=-1, keepdims=True)
    body = inertial_to_body(q[:, None, :], ref)
    assert attitude_angle(q, q_method(body, ref)).max() < 1e-9
    sigma = np.array([1e-3, 4e-3])
    noisy = body + RNG.normal(size=body.shape) * sigma[None, :, None]
    weights = np.broadcast_to(1 / sigma**2, (n, 2))
    est = q_method(noisy, ref, weights)
    cov = quest_covariance(noisy / np.linalg.norm(noisy, axis=-1, keepdims=True), weights)
    err = small_angle(est, q)
    nees = np.einsum("ni,nij,nj->n", err, np.linalg.inv(cov), err)
    # mean of n chi-square(3) values: 3 ± 4σ of the mean
    assert abs(nees.mean() - 3.0) < 4 * np.sqrt(6.0 / n)


def test_q_method_refuses_degenerate_observations():
    with pytest.raises(ValidationError, match="non-parallel"):
        q_method([[[1, 0, 0], [-2, 0, 0]]], [[[0, 1, 0], [0, -1, 0]]])
    with pytest.raises(ValidationError, match="non-zero"):
        q_method([[[0, 0, 0], [1, 0, 0]]], [[[0, 1, 0], [1, 0, 0]]])


def ekf_diagram(backend, batch_q0, bias, *, sun_outage=None, sc=Scenario(t_final_s=30.0)):
    blocks = sensor_blocks(sc)
    blocks[3] = RateGyro(bias_radps=bias)
    if sun_outage is not None:

        class Outage(SunSensor):
            def output(self, t, x, u, rng):
                y = super().output(t, x, u, rng)
                if sun_outage[0] <= t < sun_outage[1]:
                    y = {"sun_body": 0 * y["sun_body"], "sun_valid": 0 * y["sun_valid"]}
                return y

        blocks[2] = Outage()
    truth = euler321_to_quat(np.deg2rad([10.0, 5.0, 10.0]))
    return Diagram(
        [
            RigidBody(sc.inertia_kgm2, truth, [0.01, 0.02, -0.01]),
            Constant("zero", "torque", np.zeros(3)),
            *blocks,
            MEKFEstimator(q0=batch_q0, backend=backend),
        ]
    ), truth


def initial_errors(n):
    axes = RNG.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    half = np.deg2rad(10.0) / 2
    return np.concatenate((np.sin(half) * axes, np.full((n, 1), np.cos(half))), axis=1)


def test_batched_mekf_matches_filterpy_to_1e9():
    truth = euler321_to_quat(np.deg2rad([10.0, 5.0, 10.0]))
    q0 = quat_multiply(truth, initial_errors(3))
    runs = {}
    for backend in ("batched", "filterpy"):
        d, _ = ekf_diagram(backend, q0, [0.002, -0.001, 0.003], sun_outage=(2.0, 3.0))
        runs[backend] = simulate(d, 5.0, 0.01, batch=3, log=["ekf_state"]).signals["ekf_state"]
    assert np.abs(runs["batched"] - runs["filterpy"]).max() < 1e-9


@pytest.fixture(scope="module")
def ekf_monte_carlo():
    n = 40
    truth = euler321_to_quat(np.deg2rad([10.0, 5.0, 10.0]))
    d, _ = ekf_diagram(
        "batched", quat_multiply(truth, initial_errors(n)), [0.002, -0.001, 0.003], sun_outage=(10.0, 20.0)
    )
    return simulate(d, 30.0, 0.01, batch=n, seed=3, log=["plant.q", "q_est", "bias_est", "ekf_state"])


def test_mekf_converges_from_10_deg_and_a_gyro_bias(ekf_monte_carlo):
    s = ekf_monte_carlo.signals
    err = np.rad2deg(attitude_angle(s["plant.q"], s["q_est"]))
    assert err[:, 0].max() < 10.0  # the prior was 10° off in every run; the first update corrects most of it
    assert np.median(err[:, 500:1000]) < 0.05  # before the outage
    np.testing.assert_allclose(s["bias_est"][:, 999].mean(axis=0), [0.002, -0.001, 0.003], atol=2e-4)


def test_mekf_keeps_working_through_a_10_s_sun_outage(ekf_monte_carlo):
    s = ekf_monte_carlo.signals
    err = np.rad2deg(attitude_angle(s["plant.q"], s["q_est"]))
    assert np.isfinite(err).all()
    assert err[:, 1000:2000].max() < 1.0  # magnetometer + gyro alone
    assert np.median(err[:, 2500:]) < 0.05  # sun back


def test_mekf_nees_is_consistent(ekf_monte_carlo):
    s = ekf_monte_carlo.signals
    p = s["ekf_state"][:, :, 7:43].reshape(*s["ekf_state"].shape[:2], 6, 6)[:, :, :3, :3]
    err = small_angle(s["q_est"], s["plant.q"])
    nees = np.einsum("bti,btij,btj->bt", err, np.linalg.inv(p), err)[:, 300:1000]
    mean = nees.mean(axis=0)  # over runs at each time: chi2(3 n)/n
    n = err.shape[0]
    lo, hi = stats.chi2.ppf([0.005, 0.995], 3 * n) / n
    assert np.mean((mean > lo) & (mean < hi)) > 0.9


def test_anfis_observer_beats_no_estimate_on_held_out_attitudes():
    from adcs_toolbox.anfis import ANFISRegressor

    sc = Scenario()
    x, y = generate_observer_data(sc.orbit, sc.epoch, sc.q_cmd, n_times=8, per_time=200, seed=0)
    # held out: new attitudes, rates and noise at the orbit positions of the training set
    xv, yv = generate_observer_data(sc.orbit, sc.epoch, sc.q_cmd, n_times=8, per_time=100, seed=9)
    model = ANFISRegressor(init="fcm", n_rules=6, mf="gauss", epochs=3, random_state=0).fit(x, y)
    err = np.linalg.norm(model.predict(xv)[:, :3] - yv[:, :3], axis=1)
    assert np.sqrt(np.mean(err**2)) < 0.3 * np.sqrt(np.mean(np.sum(yv[:, :3] ** 2, axis=1)))
    block = ANFISObserver(model, sc.q_cmd)
    out = block.output(
        0.0,
        np.zeros((2, 0)),
        {
            "sun_body": xv[:2, :3],
            "mag_dir": xv[:2, 3:6],
            "sun_eci": np.tile([1.0, 0, 0], (2, 1)),
            "mag_eci": np.tile([0, 1.0, 0], (2, 1)),
            "omega_meas": xv[:2, 12:],
        },
    )
    np.testing.assert_allclose(np.linalg.norm(out["q_est"], axis=1), 1.0)
    with pytest.raises(ShapeError, match="15 inputs"):
        ANFISObserver(ANFISRegressor(epochs=0).fit(x[:, :4], y), sc.q_cmd)


def test_bad_estimator_parameters():
    with pytest.raises(ValidationError, match="`backend`"):
        MEKFEstimator(backend="ukf")
    with pytest.raises(ValidationError, match="`sun_sigma_rad`"):
        MEKFEstimator(sun_sigma_rad=0.0)
    not_pd = np.eye(6)
    not_pd[0, 0] = -1e-4
    with pytest.raises(ValidationError, match="positive definite"):
        MEKFEstimator(p0=not_pd)
    with pytest.raises(ValidationError, match="symmetric"):
        MEKFEstimator(p0=np.eye(6) + np.triu(np.ones((6, 6)), 1))


def test_triad_block_with_references_shared_by_all_runs_matches_per_run_references():
    from adcs_toolbox.estimation.triad import _triad

    q = Rotation.random(20, random_state=9).as_quat()
    sun, mag = np.array([0.3, 0.5, 0.81]), np.array([2e4, -3e3, 3e4])
    sun_b = Rotation.from_quat(q).inv().apply(sun / np.linalg.norm(sun))
    mag_b = Rotation.from_quat(q).inv().apply(mag / np.linalg.norm(mag))
    shared = _triad(sun_b, mag_b, np.broadcast_to(sun, (20, 3)), np.broadcast_to(mag, (20, 3)))
    per_run = _triad(sun_b, mag_b, np.tile(sun, (20, 1)), np.tile(mag, (20, 1)))
    np.testing.assert_allclose(shared[0], per_run[0], atol=1e-14)
    assert np.all(np.abs(np.abs(np.sum(shared[0] * q, axis=1)) - 1) < 1e-12)  # the true attitude (up to sign)
    bad = _triad(sun_b, mag_b, np.broadcast_to(np.zeros(3), (20, 3)), np.broadcast_to(mag, (20, 3)))
    assert not bad[1].any() and np.isfinite(bad[0]).all()


def test_triad_block_holds_its_last_estimate_when_a_sample_reads_zero():
    """An eclipsed sun sensor or a dropped magnetometer sample reads zero: TRIAD holds, flags invalid."""
    from adcs_toolbox.estimation.triad import TriadEstimator

    q = Rotation.random(3, random_state=4).as_quat()
    sun, mag = np.array([0.3, 0.5, 0.81]) / np.linalg.norm([0.3, 0.5, 0.81]), np.array([2e4, -3e3, 3e4])
    sun_b = Rotation.from_quat(q).inv().apply(sun)
    mag_b = Rotation.from_quat(q).inv().apply(mag / np.linalg.norm(mag))
    sun_b[1] = 0.0  # run 1: eclipse (zero reading, sun_valid 0)
    mag_b[2] = 0.0  # run 2: magnetometer dropout (zero reading, mag_valid 0)
    block = TriadEstimator()
    held = block.initial_state(3, None)
    u = {
        "sun_body": sun_b,
        "mag_dir": mag_b,
        "sun_eci": np.tile(sun, (3, 1)),
        "mag_eci": np.tile(mag, (3, 1)),
        "sun_valid": np.array([[1.0], [0.0], [1.0]]),
        "mag_valid": np.array([[1.0], [1.0], [0.0]]),
    }
    y = block.output(0.0, held, u)
    np.testing.assert_array_equal(y["att_valid"][:, 0], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(y["q_est"][1:], held[1:])  # the held (initial) estimate
    assert abs(abs(np.dot(y["q_est"][0], q[0])) - 1.0) < 1e-12


def test_triad_loop_runs_through_magnetometer_dropouts():
    from adcs_toolbox.experiments.closed_loop import sensor_loop
    from adcs_toolbox.experiments.scenario import Scenario
    from adcs_toolbox.sensors.magnetometer import Magnetometer
    from adcs_toolbox.sim.diagram import Diagram
    from adcs_toolbox.sim.engine import simulate

    base = sensor_loop(Scenario())
    blocks = [Magnetometer(dropout_probability=0.5) if b.name == "magnetometer" else b for b in base.blocks]
    result = simulate(Diagram(blocks, connections=base.connections), 2.0, 0.01, seed=1)
    valid = result.signals["triad.att_valid"]
    assert 0.2 < valid.mean() < 0.8  # about half the samples lost, the others used
    assert np.isfinite(result.signals["plant.q"]).all()
