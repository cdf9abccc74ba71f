"""The attitude kernels and the public API against textbook references, scipy and invariants.

``reference.attitude`` holds the formulas as printed (one quaternion at a time); every
kernel of ``core._kernels`` and every public function of ``core.attitude`` is held to it,
to scipy's ``Rotation``, and to invariants (norms, orthonormality, round trips), over
several batch shapes including a single ``(1, k)`` row shared by a whole batch.
"""

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from reference import attitude as ref
from scipy.spatial.transform import Rotation

from adcs_toolbox.core import _kernels as K
from adcs_toolbox.core import attitude as att
from adcs_toolbox.errors import ShapeError, ValidationError

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
quat_arrays = arrays(np.float64, st.tuples(st.integers(1, 6), st.just(4)), elements=finite).filter(
    lambda a: np.all(np.linalg.norm(a, axis=-1) > 1e-3)
)
SHAPES = [(), (1,), (7,), (2, 3)]  # leading axes of the public functions' arguments


def unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def quats(shape, seed=0):
    """Random unit quaternions of leading shape ``shape`` (both signs of q4)."""
    n = int(np.prod(shape))
    q = Rotation.random(n, random_state=seed).as_quat()
    q[::2] *= -1.0
    return q.reshape(*shape, 4)


def vectors(shape, seed=1, k=3):
    return np.random.default_rng(seed).normal(size=(*shape, k))


def same_sign(q, reference):
    """``reference`` with the sign of ``q`` (a quaternion and its negative are one attitude)."""
    return reference * np.sign(np.sum(q * reference, axis=-1, keepdims=True))


def each(func, *arrays):
    """Apply a one-quaternion reference to every leading index of ``arrays`` (broadcast)."""
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    flat = [np.broadcast_to(a, (*lead, a.shape[-1])).reshape(-1, a.shape[-1]) for a in arrays]
    out = [np.asarray(func(*row)) for row in zip(*flat, strict=True)]
    return np.array(out).reshape((*lead, *out[0].shape)) if out else np.empty(lead)


# --- the references themselves: independent forms agree -----------------------------


def test_reference_forms_agree_with_each_other_and_scipy():
    for q in quats((20,), seed=4):
        np.testing.assert_allclose(ref.dcm(q), ref.dcm_vector_form(q), atol=1e-15)
        np.testing.assert_allclose(ref.dcm(q), Rotation.from_quat(q).as_matrix().T, atol=1e-15)
        np.testing.assert_allclose(ref.error_matrix(q) @ q, [0, 0, 0, 1], atol=1e-15)
        np.testing.assert_allclose(ref.shepperd(ref.dcm(q)), q * np.sign(q[3]), atol=1e-15)
        angles = Rotation.from_quat(q).as_euler("ZYX")[::-1]
        np.testing.assert_allclose(ref.euler321_dcm(*angles), ref.dcm(q), atol=1e-14)


# --- kernels and public functions against the references, over batch shapes ----------


@pytest.mark.parametrize("shape", SHAPES)
def test_multiply_matches_hamilton_matrix_and_scipy(shape):
    p, q = quats(shape, 1), quats(shape, 2)
    ours = att.quat_multiply(p, q)
    np.testing.assert_allclose(ours, each(ref.multiply, p, q), atol=1e-15)
    scipy = (Rotation.from_quat(p.reshape(-1, 4)) * Rotation.from_quat(q.reshape(-1, 4))).as_quat()
    np.testing.assert_allclose(ours, same_sign(ours, scipy.reshape(ours.shape)), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(ours, axis=-1), 1.0, atol=1e-15)


def test_multiply_composes_matrices_in_reverse_order():
    p, q = quats((9,), 1), quats((9,), 2)
    np.testing.assert_allclose(
        att.quat_to_dcm(att.quat_multiply(p, q)), att.quat_to_dcm(q) @ att.quat_to_dcm(p), atol=1e-15
    )


@pytest.mark.parametrize("shape", SHAPES)
def test_dcm_is_eq5_and_scipy_transpose_and_orthonormal(shape):
    q = quats(shape, 3)
    c = att.quat_to_dcm(q)
    assert c.shape == (*shape, 3, 3)
    np.testing.assert_allclose(c, each(ref.dcm, q), atol=1e-15)
    np.testing.assert_allclose(
        c, Rotation.from_quat(q.reshape(-1, 4)).as_matrix().transpose(0, 2, 1).reshape(c.shape), atol=1e-15
    )
    np.testing.assert_allclose(np.swapaxes(c, -1, -2) @ c, np.broadcast_to(np.eye(3), c.shape), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(c), 1.0, atol=1e-14)


@pytest.mark.parametrize("shape", SHAPES)
def test_dcm_to_quat_is_shepperd_and_round_trips(shape):
    q = quats(shape, 5)
    c = att.quat_to_dcm(q)
    back = att.dcm_to_quat(c)
    assert np.all(back[..., 3] >= 0)
    expected = np.array([ref.shepperd(m) for m in c.reshape(-1, 3, 3)]).reshape(back.shape)
    np.testing.assert_allclose(back, expected, atol=1e-15)
    np.testing.assert_allclose(back, q * np.where(q[..., 3:] < 0, -1.0, 1.0), atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-8, np.pi / 2, np.pi - 1e-9, np.pi])
@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -2, 0.5]])
def test_dcm_to_quat_is_accurate_for_every_branch(angle, axis):
    # rotations by π about each axis exercise each of Shepperd's four candidate rows
    q = Rotation.from_rotvec(unit(np.array(axis, float)) * angle).as_quat()
    back = att.dcm_to_quat(att.quat_to_dcm(q))
    np.testing.assert_allclose(back, same_sign(back, q), atol=2e-15)
    np.testing.assert_allclose(back, ref.shepperd(ref.dcm(q)), atol=1e-15)


@pytest.mark.parametrize(
    "q_shape, v_shape", [((), ()), ((7,), (7,)), ((7,), ()), ((), (7,)), ((2, 3), (3,)), ((1,), (5,))]
)
def test_inertial_to_body_is_c_times_v(q_shape, v_shape):
    q, v = quats(q_shape, 6), vectors(v_shape, 7)
    ours = att.inertial_to_body(q, v)
    np.testing.assert_allclose(ours, each(ref.rotate, q, v), atol=1e-14)
    lead = np.broadcast_shapes(q_shape, v_shape)
    qb = np.broadcast_to(q, (*lead, 4)).reshape(-1, 4).copy()
    vb = np.broadcast_to(v, (*lead, 3)).reshape(-1, 3).copy()
    np.testing.assert_allclose(ours, Rotation.from_quat(qb).inv().apply(vb).reshape(ours.shape), atol=1e-14)
    np.testing.assert_allclose(
        np.linalg.norm(ours, axis=-1), np.linalg.norm(np.broadcast_to(v, ours.shape), axis=-1), rtol=1e-14
    )


def test_rotating_a_vector_shared_by_all_runs_matches_scipy():
    # the environment hands sensors zero-stride (B, 3) views of one vector
    q = Rotation.random(50, random_state=3).as_quat()
    v = np.array([0.3, -2.0, 5.0])
    shared = np.broadcast_to(v, (50, 3))
    assert shared.strides[0] == 0
    expected = Rotation.from_quat(q).inv().apply(v)
    np.testing.assert_allclose(att._rotate(q, shared), expected, atol=1e-14)
    np.testing.assert_array_equal(att._rotate(q, shared), att._rotate(q, np.ascontiguousarray(shared)))
    np.testing.assert_array_equal(att._rotate(q, shared), att._rotate(q, v[None]))


@pytest.mark.parametrize("q_shape, c_shape", [((), ()), ((7,), (7,)), ((7,), ()), ((7,), (1,)), ((2, 3), (2, 3))])
def test_quat_error_is_eq10_with_shorter_rotation(q_shape, c_shape):
    q, q_cmd = quats(q_shape, 8), quats(c_shape, 9)
    err = att.quat_error(q, q_cmd)
    np.testing.assert_allclose(err, each(ref.error, q, q_cmd), atol=1e-15)
    # independent of Eq. 10's matrix form: the Hamilton product q_cmd* ⊗ q, and scipy's composition
    product = each(lambda a, b: ref.multiply(ref.conjugate(b), a), q, q_cmd)
    np.testing.assert_allclose(err, product * np.where(product[..., 3:] < 0, -1.0, 1.0), atol=1e-15)
    flat_q, flat_c = np.broadcast_arrays(q, q_cmd)
    composed = (Rotation.from_quat(flat_c.reshape(-1, 4)).inv() * Rotation.from_quat(flat_q.reshape(-1, 4))).as_quat()
    np.testing.assert_allclose(err, same_sign(err, composed.reshape(err.shape)), atol=1e-15)
    assert np.all(err[..., 3] >= 0)
    np.testing.assert_allclose(att.quat_error(-q, q_cmd), err, atol=0)
    np.testing.assert_allclose(att.quat_error(q, -q_cmd), err, atol=0)
    raw = att.quat_error(q, q_cmd, shortest=False)
    np.testing.assert_allclose(np.abs(raw), np.abs(err), atol=0)
    np.testing.assert_allclose(raw, each(lambda a, b: ref.error_matrix(b) @ a, q, q_cmd), atol=1e-15)


def test_quat_error_of_paper_case_matches_scipy():
    q_cmd = att.euler321_to_quat(np.deg2rad([5, 0, 0]))
    q = att.euler321_to_quat(np.deg2rad([10, 5, 10]))
    err = att.quat_error(q, q_cmd)
    expected = (Rotation.from_quat(q_cmd).inv() * Rotation.from_quat(q)).as_quat()
    np.testing.assert_allclose(err, expected * np.sign(expected[3]), atol=1e-15)
    assert att.quat_error(-q, q_cmd, shortest=False)[3] < 0


@pytest.mark.parametrize("shape", SHAPES)
def test_quat_error_matrix_is_eq10_as_printed(shape):
    q_cmd, q = quats(shape, 10), quats(shape, 11)
    e = att.quat_error_matrix(q_cmd)
    assert e.shape == (*shape, 4, 4)
    np.testing.assert_allclose(e, each(ref.error_matrix, q_cmd), atol=0)
    np.testing.assert_allclose(
        np.einsum("...ij,...j->...i", e, q), att.quat_error(q, q_cmd, shortest=False), atol=1e-15
    )
    np.testing.assert_allclose(e @ np.swapaxes(e, -1, -2), np.broadcast_to(np.eye(4), e.shape), atol=1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_euler321_matches_elementary_rotations_and_scipy(shape):
    angles = vectors(shape, 12) * [1.0, 0.5, 1.0]
    q = att.euler321_to_quat(angles)
    np.testing.assert_allclose(q, each(lambda a: ref.euler321_to_quat(*a), angles), atol=1e-15)
    np.testing.assert_allclose(att.quat_to_dcm(q), each(lambda a: ref.euler321_dcm(*a), angles), atol=1e-14)
    scipy = Rotation.from_euler("ZYX", angles.reshape(-1, 3)[:, ::-1]).as_quat().reshape(q.shape)
    np.testing.assert_allclose(q, same_sign(q, scipy), atol=1e-15)
    back = att.quat_to_euler321(q)
    np.testing.assert_allclose(back, each(lambda x: ref.euler321_from_dcm(ref.dcm(x)), q), atol=1e-13)
    np.testing.assert_allclose(back, np.arctan2(np.sin(angles), np.cos(angles)), atol=1e-13)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (5, 3), elements=st.floats(-3.1, 3.1)))
def test_euler321_round_trip_property(angles):
    angles[:, 1] = np.clip(angles[:, 1], -1.5, 1.5)  # away from gimbal lock
    q = att.euler321_to_quat(angles)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(att.quat_to_euler321(q), angles, atol=1e-9)


@pytest.mark.parametrize("theta", [np.pi / 2, -np.pi / 2])
def test_euler_round_trip_at_gimbal_lock_reproduces_attitude(theta):
    q = att.euler321_to_quat([0.2, theta, -0.7])
    angles = att.quat_to_euler321(q)
    assert angles[0] == 0.0
    assert att.attitude_angle(q, att.euler321_to_quat(angles)) < 1e-6
    np.testing.assert_allclose(angles, ref.euler321_from_dcm(ref.dcm(q)), atol=1e-7)


@pytest.mark.parametrize("shape", SHAPES)
def test_omega_matrix_is_eq3_and_gives_kinematics_of_hamilton_product(shape):
    q, w = quats(shape, 13), vectors(shape, 14)
    om = att.omega_matrix(w)
    np.testing.assert_allclose(om, each(ref.omega_matrix, w), atol=0)
    lhs = 0.5 * np.einsum("...ij,...j->...i", om, q)
    rhs = 0.5 * att.quat_multiply(q, np.concatenate([w, np.zeros((*shape, 1))], axis=-1))
    np.testing.assert_allclose(lhs, rhs, atol=1e-15)
    np.testing.assert_allclose(om, -np.swapaxes(om, -1, -2), atol=0)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dt", [0.01, 1.0, -0.5])
def test_quat_exp_is_axis_angle_rotation(shape, dt):
    w = vectors(shape, 15)
    e = att.quat_exp(w, dt)
    np.testing.assert_allclose(e, each(lambda x: ref.quat_exp(x, dt), w), atol=1e-15)
    rotvec = (w * dt).reshape(-1, 3)
    np.testing.assert_allclose(e, same_sign(e, Rotation.from_rotvec(rotvec).as_quat().reshape(e.shape)), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(e, axis=-1), 1.0, atol=1e-15)


def test_quat_exp_of_zero_rate_is_identity():
    np.testing.assert_array_equal(att.quat_exp(np.zeros((3, 3)), 0.1), [[0, 0, 0, 1.0]] * 3)


@pytest.mark.parametrize("shape", SHAPES)
def test_attitude_angle_matches_reference_and_scipy(shape):
    a, b = quats(shape, 17), quats(shape, 18)
    ang = att.attitude_angle(a, b)
    assert np.shape(ang) == shape
    np.testing.assert_allclose(ang, each(ref.angle, a, b), atol=1e-7)
    scipy = (Rotation.from_quat(a.reshape(-1, 4)).inv() * Rotation.from_quat(b.reshape(-1, 4))).magnitude()
    np.testing.assert_allclose(ang, scipy.reshape(shape), atol=1e-14)


def test_attitude_angle_of_known_rotation():
    q = Rotation.from_rotvec([0, 0, 0.3]).as_quat()
    assert att.attitude_angle([0, 0, 0, 1], q) == pytest.approx(0.3, abs=1e-14)
    assert att.attitude_angle(q, -q) == pytest.approx(0.0, abs=1e-14)


@settings(max_examples=100, deadline=None)
@given(quat_arrays)
def test_rotation_round_trip(q):
    q = unit(q)
    back = att.quat_from_rotation(att.quat_to_rotation(q))
    assert np.all(att.attitude_angle(q, back) < 1e-7)


@settings(max_examples=200, deadline=None)
@given(quat_arrays, quat_arrays)
def test_multiply_property_against_scipy(p, q):
    n = min(len(p), len(q))
    p, q = unit(p[:n]), unit(q[:n])
    ours = att.quat_multiply(p, q)
    np.testing.assert_allclose(
        ours, same_sign(ours, (Rotation.from_quat(p) * Rotation.from_quat(q)).as_quat()), atol=1e-12
    )


def test_normalize_and_conjugate():
    q = att.quat_normalize([[1, 2, 3, 4], [0, 0, 0, 2], [1e-300, 0, 0, 1e-300]])
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0)
    np.testing.assert_allclose(att.quat_multiply(q, att.quat_conjugate(q)), [[0, 0, 0, 1]] * 3, atol=1e-15)
    np.testing.assert_array_equal(att.quat_conjugate([1.0, 2, 3, 4]), ref.conjugate([1.0, 2, 3, 4]))


@pytest.mark.parametrize("shape", SHAPES)
def test_unit_vectors_and_cross_product(shape):
    a, b = vectors(shape, 19), vectors(shape, 20)
    np.testing.assert_allclose(att.unit_vectors(a), each(ref.unit, a), atol=1e-16)
    np.testing.assert_allclose(att.cross_product(a, b), each(ref.cross, a, b), atol=1e-15)
    np.testing.assert_allclose(att.cross_product(a, b), np.cross(a, b), atol=1e-15)
    np.testing.assert_array_equal(att.unit_vectors(np.zeros((*shape, 3))), np.zeros((*shape, 3)))


# --- the row kernels directly: shared rows, aliasing, bit-identity across batches ------


def _kernel_cases(n):
    """``(name, kernel, inputs, extra args, out shape)`` for every row kernel, ``n`` rows."""
    q, p, w, v = quats((n,), 21), quats((n,), 22), vectors((n,), 23), vectors((n,), 24)
    c = att.quat_to_dcm(q)
    return [
        ("multiply_rows", K.multiply_rows, (p, q), (), (4,)),
        ("conjugate_rows", K.conjugate_rows, (q,), (), (4,)),
        ("error_rows", K.error_rows, (q, p), (), (4,)),
        ("error_matrix_rows", K.error_matrix_rows, (q,), (), (4, 4)),
        ("rotate_rows", K.rotate_rows, (q, v), (), (3,)),
        ("dcm_rows", K.dcm_rows, (q,), (), (3, 3)),
        ("dcm_to_quat_rows", K.dcm_to_quat_rows, (c,), (), (4,)),
        ("euler321_rows", K.euler321_rows, (q,), (), (3,)),
        ("euler321_to_quat_rows", K.euler321_to_quat_rows, (w,), (), (4,)),
        ("omega_matrix_rows", K.omega_matrix_rows, (w,), (), (4, 4)),
        ("angle_rows", K.angle_rows, (q, p), (), ()),
        ("quat_exp_rows", K.quat_exp_rows, (w,), (0.01,), (4,)),
        ("unit_rows", K.unit_rows, (v,), (), (3,)),
        ("cross_rows", K.cross_rows, (w, v), (), (3,)),
    ]


def _run(kernel, inputs, args, tail):
    out = np.empty((inputs[0].shape[0], *tail))
    kernel(*inputs, *args, out)
    return out


@pytest.mark.parametrize("case", range(len(_kernel_cases(1))), ids=[c[0] for c in _kernel_cases(1)])
def test_kernel_rows_are_bit_identical_alone_and_in_a_batch_of_200(case):
    _, kernel, inputs, args, tail = _kernel_cases(200)[case]
    batch = _run(kernel, inputs, args, tail)
    for row in (0, 1, 57, 199):
        alone = _run(kernel, tuple(np.ascontiguousarray(x[row : row + 1]) for x in inputs), args, tail)
        np.testing.assert_array_equal(alone[0], batch[row])
    chunks = np.concatenate([_run(kernel, tuple(x[i : i + 64] for x in inputs), args, tail) for i in range(0, 200, 64)])
    np.testing.assert_array_equal(chunks, batch)


@pytest.mark.parametrize(
    "kernel, tail", [(K.multiply_rows, 4), (K.error_rows, 4), (K.rotate_rows, 3), (K.cross_rows, 3), (K.angle_rows, 0)]
)
def test_a_single_row_operand_is_shared_by_all_rows(kernel, tail):
    n = 30
    first = quats((n,), 25) if tail != 3 or kernel is K.rotate_rows else vectors((n,), 25)
    second = (vectors if kernel in (K.rotate_rows, K.cross_rows) else quats)((1,), 26)
    shape = (n, tail) if tail else (n,)
    shared, copied = np.empty(shape), np.empty(shape)
    kernel(first, second, shared)
    kernel(first, np.repeat(second, n, axis=0), copied)
    np.testing.assert_array_equal(shared, copied)
    kernel(first, np.broadcast_to(second, (n, second.shape[1])), copied)  # a zero-stride view
    np.testing.assert_array_equal(shared, copied)


def test_kernels_may_write_over_their_input():
    q, p = quats((10,), 27), quats((10,), 28)
    expected = att._multiply(p, q)
    inplace = q.copy()
    K.multiply_rows(p, inplace, inplace)
    np.testing.assert_array_equal(inplace, expected)
    expected = att._error(q, p)
    inplace = q.copy()
    K.error_rows(inplace, p, inplace)
    np.testing.assert_array_equal(inplace, expected)


def test_normalize_quaternions_in_place_on_the_first_four_columns():
    x = np.concatenate((3.0 * quats((6,), 29), np.arange(18.0).reshape(6, 3)), axis=1)
    x[2, :4] = 0.0  # a failed run stays zero
    tail = x[:, 4:].copy()
    K.normalize_quaternions(x)
    np.testing.assert_allclose(np.linalg.norm(x[[0, 1, 3, 4, 5], :4], axis=-1), 1.0, atol=1e-15)
    np.testing.assert_array_equal(x[2, :4], 0.0)
    np.testing.assert_array_equal(x[:, 4:], tail)


def test_all_finite_rows():
    a = np.ones((4, 3))
    assert K.all_finite_rows(a)
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[3, 2] = bad
        assert not K.all_finite_rows(b)


@pytest.mark.slow
def test_kernels_run_as_plain_python_with_the_jit_disabled():
    code = (
        "import numpy as np, numba\n"
        "from adcs_toolbox.core import _kernels as K, attitude as att\n"
        "assert not isinstance(K.rotate_rows, numba.core.dispatcher.Dispatcher)\n"
        "q = np.array([[0.1, -0.2, 0.3, 0.9]]); q /= np.linalg.norm(q)\n"
        "print(repr(att.quat_error(q, q[:, [1, 0, 3, 2]]).tolist()), repr(att.quat_to_euler321(q).tolist()))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    plain = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    q = np.array([[0.1, -0.2, 0.3, 0.9]])
    q /= np.linalg.norm(q)
    jitted = f"{att.quat_error(q, q[:, [1, 0, 3, 2]]).tolist()!r} {att.quat_to_euler321(q).tolist()!r}\n"
    assert plain == jitted


# --- validation of the public API ------------------------------------------------------


@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [np.nan, 0, 0, 1]])
def test_normalize_refuses_zero_and_nan(bad):
    with pytest.raises(ValidationError, match="`q`"):
        att.quat_normalize(bad)


@pytest.mark.parametrize("func", [att.quat_to_dcm, att.quat_to_euler321, att.quat_conjugate, att.as_unit_quat])
def test_wrong_shape_names_parameter(func):
    with pytest.raises(ShapeError, match=r"Expected `q` to have shape \(\.\.\., 4\), got \(5, 3\)"):
        func(np.ones((5, 3)))


def test_non_unit_quaternion_is_refused():
    with pytest.raises(ValidationError, match="unit quaternion"):
        att.quat_to_dcm([0, 0, 0, 2])
    with pytest.raises(ValidationError, match="`q_cmd` to be unit quaternion"):
        att.quat_error_matrix([0, 0, 0, 2])
    with pytest.raises(ValidationError, match="`q_est` to be unit quaternion"):
        att.as_unit_quat([1, 1, 0, 0], "q_est")


def test_dcm_to_quat_refuses_non_rotations():
    with pytest.raises(ValidationError, match="`dcm`"):
        att.dcm_to_quat(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ShapeError, match="`dcm`"):
        att.dcm_to_quat(np.eye(4))


def test_quat_exp_checks_its_arguments():
    with pytest.raises(ShapeError, match="`omega`"):
        att.quat_exp(np.ones(4), 0.1)
    with pytest.raises(ValidationError, match="`dt`"):
        att.quat_exp(np.ones(3), [0.1, 0.2])
    with pytest.raises(ValidationError, match="`dt`"):
        att.quat_exp(np.ones(3), np.nan)


def test_rotation_type_is_checked():
    with pytest.raises(TypeError, match="`rotation`"):
        att.quat_from_rotation([0, 0, 0, 1])
