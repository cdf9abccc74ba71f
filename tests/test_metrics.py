"""Metrics against hand-computed values."""

import numpy as np
import pytest

from adcs_toolbox import metrics
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.errors import ShapeError, ValidationError


def test_fuel_of_constant_torque_is_exact():
    m = np.broadcast_to([0.1, -0.2, 0.0], (2, 101, 3))
    np.testing.assert_allclose(metrics.fuel(m, 0.01), [[0.1, 0.2, 0.0]] * 2, rtol=1e-12)


def test_settling_time_of_exponential_decay():
    t = np.linspace(0, 10, 1001)
    e = np.exp(-t)[None, :, None]
    # |e| <= 0.01 from t = ln(100) = 4.605 s on; first sample inside the band is 4.61
    assert metrics.settling_time(e, t)[0, 0] == pytest.approx(4.61, abs=1e-9)
    never = np.ones((1, 1001, 1))
    assert metrics.settling_time(never, t)[0, 0] == np.inf
    zero = np.zeros((1, 1001, 1))
    assert metrics.settling_time(zero, t)[0, 0] == 0.0


def test_settling_time_counts_late_excursions():
    t = np.arange(11.0)
    e = np.array([1.0, 0.5, 0.001, 0.001, 0.02, 0.001, 0.001, 0.0, 0.0, 0.0, 0.0])[None, :, None]
    assert metrics.settling_time(e, t)[0, 0] == 5.0


def test_overshoot_final_error_and_total_variation():
    e = np.array([[2.0, 1.0, -0.5, 0.1]])[:, :, None]
    assert metrics.overshoot(e)[0, 0] == pytest.approx(0.25)
    assert metrics.final_error(e)[0, 0] == pytest.approx(0.1)
    m = np.array([[0.0, 1.0, -1.0, -1.0]])[:, :, None]
    assert metrics.total_variation(m)[0, 0] == pytest.approx(3.0)


def test_euler_error_wraps():
    q = euler321_to_quat(np.deg2rad([[[179.0, 0, 0]]]))
    qc = euler321_to_quat(np.deg2rad([-179.0, 0, 0]))
    np.testing.assert_allclose(np.rad2deg(metrics.euler_error(q, qc))[0, 0], [-2.0, 0, 0], atol=1e-9)


def test_bad_inputs():
    with pytest.raises(ShapeError, match="`torque`"):
        metrics.fuel(np.zeros(5), 0.1)
    with pytest.raises(ValidationError, match="`dt`"):
        metrics.fuel(np.zeros((1, 5, 3)), 0.0)
    with pytest.raises(ShapeError, match="`time`"):
        metrics.settling_time(np.zeros((1, 5, 3)), np.arange(4.0))


def test_attitude_error_and_summary():
    from scipy.spatial.transform import Rotation

    q = Rotation.from_rotvec([[0, 0, 0.0], [0.01, 0, 0]]).as_quat()
    ref = np.tile([0, 0, 0, 1.0], (2, 1))
    np.testing.assert_allclose(metrics.attitude_error_deg(q, ref), [0.0, np.rad2deg(0.01)], atol=1e-12)
    e = np.array([[3.0, 4.0, 0.0, 0.0]])
    s = metrics.error_summary(e, skip=1)
    assert s["rms"][0] == pytest.approx(np.sqrt(16 / 3)) and s["max"][0] == 4.0 and s["final"][0] == 0.0


def test_attitude_error_matches_scipy_over_batches_and_names_its_arguments():
    from scipy.spatial.transform import Rotation

    q_est = Rotation.random(24, random_state=1).as_quat().reshape(2, 12, 4)
    q_true = Rotation.random(24, random_state=2).as_quat().reshape(2, 12, 4)
    expected = (Rotation.from_quat(q_est.reshape(-1, 4)).inv() * Rotation.from_quat(q_true.reshape(-1, 4))).magnitude()
    np.testing.assert_allclose(
        metrics.attitude_error_deg(q_est, q_true), np.rad2deg(expected).reshape(2, 12), atol=1e-12
    )
    np.testing.assert_allclose(metrics.attitude_error_deg(q_est, -q_est), 0.0, atol=1e-6)
    with pytest.raises(ValidationError, match="`q_est` to be unit quaternion"):
        metrics.attitude_error_deg([0, 0, 0, 2.0], [0, 0, 0, 1.0])
    with pytest.raises(ValidationError, match="`q_true` to be unit quaternion"):
        metrics.attitude_error_deg([0, 0, 0, 1.0], [0, 0, 0, 2.0])


def test_euler_error_is_the_difference_of_3_2_1_angles():
    angles = np.deg2rad([[[10.0, 5.0, 10.0], [6.0, 1.0, -3.0]]])
    q_cmd = euler321_to_quat(np.deg2rad([5.0, 0.0, 0.0]))
    err = metrics.euler_error(euler321_to_quat(angles), q_cmd)
    np.testing.assert_allclose(err, angles - np.deg2rad([5.0, 0.0, 0.0]), atol=1e-14)
    with pytest.raises(ShapeError, match="`q`"):
        metrics.euler_error(q_cmd, q_cmd)
    with pytest.raises(ValidationError, match="`q_cmd`"):
        metrics.euler_error(euler321_to_quat(angles), np.tile(q_cmd, (3, 1)))


def test_settling_band_rationale_is_the_true_attitude_jitter_not_the_sensor_noise():
    import adcs_toolbox.metrics as m

    doc = " ".join(m.__doc__.split())
    assert "above the TRIAD" not in doc and "true* attitude" in doc and "residual jitter" in doc
    assert m.SETTLING_BAND_DEG == 0.1
