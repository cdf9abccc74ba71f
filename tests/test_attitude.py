"""Attitude kernels against scipy's Rotation and textbook identities."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from adcs_toolbox.core import attitude as att
from adcs_toolbox.errors import ShapeError, ValidationError

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
quat_arrays = arrays(np.float64, st.tuples(st.integers(1, 6), st.just(4)), elements=finite).filter(
    lambda a: np.all(np.linalg.norm(a, axis=-1) > 1e-3)
)


def unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


@settings(max_examples=200, deadline=None)
@given(quat_arrays)
def test_dcm_is_transpose_of_scipy_matrix(q):
    q = unit(q)
    np.testing.assert_allclose(att.quat_to_dcm(q), Rotation.from_quat(q).as_matrix().transpose(0, 2, 1), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(quat_arrays, quat_arrays)
def test_multiply_matches_scipy_composition(p, q):
    n = min(len(p), len(q))
    p, q = unit(p[:n]), unit(q[:n])
    ours = att.quat_multiply(p, q)
    theirs = (Rotation.from_quat(p) * Rotation.from_quat(q)).as_quat()
    sign = np.sign(np.sum(ours * theirs, axis=-1, keepdims=True))
    np.testing.assert_allclose(ours, sign * theirs, atol=1e-12)
    np.testing.assert_allclose(att.quat_to_dcm(ours), att.quat_to_dcm(q) @ att.quat_to_dcm(p), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (5, 3), elements=st.floats(-3.1, 3.1)))
def test_euler321_matches_scipy_intrinsic_zyx(angles):
    angles[:, 1] = np.clip(angles[:, 1], -1.5, 1.5)  # away from gimbal lock
    q = att.euler321_to_quat(angles)
    ref = Rotation.from_euler("ZYX", angles[:, ::-1]).as_quat()
    sign = np.sign(np.sum(q * ref, axis=-1, keepdims=True))
    np.testing.assert_allclose(q, sign * ref, atol=1e-12)
    np.testing.assert_allclose(att.quat_to_euler321(q), angles, atol=1e-9)


def test_euler321_is_yaw_then_pitch_then_roll():
    phi, theta, psi = 0.3, -0.4, 1.2
    rx = lambda a: np.array([[1, 0, 0], [0, np.cos(a), np.sin(a)], [0, -np.sin(a), np.cos(a)]])
    ry = lambda a: np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])
    rz = lambda a: np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1]])
    c = att.quat_to_dcm(att.euler321_to_quat([phi, theta, psi]))
    np.testing.assert_allclose(c, rx(phi) @ ry(theta) @ rz(psi), atol=1e-14)


def test_euler_round_trip_at_gimbal_lock_reproduces_attitude():
    q = att.euler321_to_quat([0.2, np.pi / 2, -0.7])
    back = att.euler321_to_quat(att.quat_to_euler321(q))
    assert att.attitude_angle(q, back) < 1e-6


@settings(max_examples=100, deadline=None)
@given(quat_arrays)
def test_rotation_round_trip(q):
    q = unit(q)
    back = att.quat_from_rotation(att.quat_to_rotation(q))
    assert np.all(att.attitude_angle(q, back) < 1e-7)


def test_inertial_to_body_equals_dcm_product():
    rng = np.random.default_rng(1)
    q = Rotation.random(10, random_state=2).as_quat()
    v = rng.normal(size=(10, 3))
    np.testing.assert_allclose(att.inertial_to_body(q, v), np.einsum("bij,bj->bi", att.quat_to_dcm(q), v), atol=1e-12)
    np.testing.assert_allclose(att.inertial_to_body(q, v), Rotation.from_quat(q).inv().apply(v), atol=1e-12)


def test_rotating_a_vector_shared_by_all_runs_matches_scipy():
    # the environment hands sensors zero-stride (B, 3) views; that path folds v into the table
    q = Rotation.random(50, random_state=3).as_quat()
    v = np.array([0.3, -2.0, 5.0])
    shared = np.broadcast_to(v, (50, 3))
    assert shared.strides[0] == 0
    expected = Rotation.from_quat(q).inv().apply(v)
    np.testing.assert_allclose(att._rotate(q, shared), expected, atol=1e-12)
    np.testing.assert_allclose(att._rotate(q, np.ascontiguousarray(shared)), expected, atol=1e-12)


def test_quat_error_is_relative_attitude_and_shortest():
    q_cmd = att.euler321_to_quat(np.deg2rad([5, 0, 0]))
    q = att.euler321_to_quat(np.deg2rad([10, 5, 10]))
    err = att.quat_error(q, q_cmd)
    # Eq. 10 printed as a matrix: rows of [[q4c, q3c, -q2c, -q1c], ...] applied to q
    q1c, q2c, q3c, q4c = q_cmd
    eq10 = np.array([[q4c, q3c, -q2c, -q1c], [-q3c, q4c, q1c, -q2c], [q2c, -q1c, q4c, -q3c], [q1c, q2c, q3c, q4c]])
    np.testing.assert_allclose(err, eq10 @ q, atol=1e-15)
    ref = (Rotation.from_quat(q_cmd).inv() * Rotation.from_quat(q)).as_quat()
    np.testing.assert_allclose(err, ref * np.sign(ref[3]), atol=1e-14)
    flipped = att.quat_error(-q, q_cmd)
    assert flipped[3] >= 0
    np.testing.assert_allclose(flipped, err, atol=1e-15)
    assert att.quat_error(-q, q_cmd, shortest=False)[3] < 0


def test_omega_matrix_gives_kinematics_of_hamilton_product():
    rng = np.random.default_rng(3)
    q = unit(rng.normal(size=(7, 4)))
    w = rng.normal(size=(7, 3))
    lhs = 0.5 * np.einsum("bij,bj->bi", att.omega_matrix(w), q)
    rhs = 0.5 * att.quat_multiply(q, np.concatenate([w, np.zeros((7, 1))], axis=1))
    np.testing.assert_allclose(lhs, rhs, atol=1e-14)
    skew = att.omega_matrix(w)
    np.testing.assert_allclose(skew, -skew.transpose(0, 2, 1), atol=0)


def test_attitude_angle_of_known_rotation():
    q = Rotation.from_rotvec([0, 0, 0.3]).as_quat()
    assert att.attitude_angle([0, 0, 0, 1], q) == pytest.approx(0.3, abs=1e-14)
    assert att.attitude_angle(q, -q) == pytest.approx(0.0, abs=1e-14)


def test_normalize_and_conjugate():
    q = att.quat_normalize([[1, 2, 3, 4], [0, 0, 0, 2]])
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0)
    np.testing.assert_allclose(att.quat_multiply(q, att.quat_conjugate(q)), [[0, 0, 0, 1]] * 2, atol=1e-15)


@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [np.nan, 0, 0, 1]])
def test_normalize_refuses_zero_and_nan(bad):
    with pytest.raises(ValidationError, match="`q`"):
        att.quat_normalize(bad)


@pytest.mark.parametrize("func", [att.quat_to_dcm, att.quat_to_euler321, att.quat_conjugate])
def test_wrong_shape_names_parameter(func):
    with pytest.raises(ShapeError, match=r"Expected `q` to have shape \(\.\.\., 4\), got \(5, 3\)"):
        func(np.ones((5, 3)))


def test_non_unit_quaternion_is_refused():
    with pytest.raises(ValidationError, match="unit quaternion"):
        att.quat_to_dcm([0, 0, 0, 2])


def test_rotation_type_is_checked():
    with pytest.raises(TypeError, match="`rotation`"):
        att.quat_from_rotation([0, 0, 0, 1])
