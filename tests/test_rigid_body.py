"""Rigid-body dynamics against the textbook reference, physical invariants and closed forms."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from reference import dynamics as ref
from scipy.spatial.transform import Rotation

from adcs_toolbox.core.attitude import quat_to_dcm
from adcs_toolbox.core.integrators import rk4_step
from adcs_toolbox.dynamics import RigidBody, inertia_matrix, is_physical_inertia, propagate
from adcs_toolbox.errors import ShapeError, ValidationError
from adcs_toolbox.sim import Constant, Diagram, simulate, to_nlsys

PAPER_INERTIA = np.array([1.5, 2.6, 3.0])
ROT = Rotation.from_euler("xyz", [0.3, -0.2, 0.5]).as_matrix()
TENSOR = ROT @ np.diag(PAPER_INERTIA) @ ROT.T  # a full tensor: every product of inertia on
RNG = np.random.default_rng(21)


def random_states(n, seed=3):
    q = Rotation.random(n, random_state=seed).as_quat()
    return np.hstack((q, np.random.default_rng(seed).normal(scale=0.3, size=(n, 3))))


def held(torque, disturbance=None):
    disturbance = np.zeros_like(torque) if disturbance is None else disturbance
    return {"torque": torque, "disturbance": disturbance}


@pytest.mark.parametrize("inertia", [PAPER_INERTIA, TENSOR], ids=["principal", "tensor"])
def test_derivative_matches_the_printed_equations(inertia):
    body = RigidBody(inertia)
    x = random_states(16)
    torque, disturbance = RNG.normal(size=(16, 3)), RNG.normal(scale=0.1, size=(16, 3))
    dx = body.derivative(0.0, x, held(torque, disturbance))
    tensor = inertia_matrix(inertia)[0]
    for b in range(16):
        expected = ref.state_derivative(x[b], tensor, torque[b] + disturbance[b])
        np.testing.assert_allclose(dx[b], expected, rtol=0, atol=1e-14)


def test_derivative_of_per_run_bodies_matches_each_body():
    moments = PAPER_INERTIA + RNG.uniform(-0.2, 0.2, size=(5, 3))
    x, torque = random_states(5), RNG.normal(size=(5, 3))
    dx = RigidBody(moments).derivative(0.0, x, held(torque))
    for b in range(5):
        np.testing.assert_allclose(dx[b], ref.state_derivative(x[b], np.diag(moments[b]), torque[b]), atol=1e-14)


@pytest.mark.parametrize("inertia", [PAPER_INERTIA, TENSOR], ids=["principal", "tensor"])
def test_rk4_step_matches_the_printed_step(inertia):
    body = RigidBody(inertia)
    x, torque = random_states(16), RNG.normal(size=(16, 3))
    step = body.held_step(held(torque))
    got = body.project(step(0.0, x, 0.05))
    tensor = inertia_matrix(inertia)[0]
    for b in range(16):
        np.testing.assert_allclose(got[b], ref.step(x[b], tensor, torque[b], 0.05), rtol=0, atol=1e-14)


def test_held_step_is_rk4_on_the_derivative_bit_for_bit():
    # one source: the engine's generic RK4 on derivative() gives the kernel's step exactly
    body = RigidBody(TENSOR)
    x, u = random_states(8), held(RNG.normal(size=(8, 3)), RNG.normal(size=(8, 3)))
    np.testing.assert_array_equal(body.held_step(u)(0.0, x, 0.01), rk4_step(body.held_derivative(u), 0.0, x, 0.01))


def test_a_run_is_bit_identical_whatever_its_batch():
    q0, w0 = random_states(6)[:, :4], random_states(6)[:, 4:]
    moments = PAPER_INERTIA + RNG.uniform(-0.2, 0.2, size=(6, 3))
    torque = RNG.normal(scale=0.05, size=(6, 3))
    whole = propagate(moments, q0, w0, 2.0, 0.01, torque=torque)
    for b in (0, 4):
        alone = propagate(moments[b], q0[b], w0[b], 2.0, 0.01, torque=torque[b])
        np.testing.assert_array_equal(alone.signals["q"][0], whole.signals["q"][b])
        np.testing.assert_array_equal(alone.signals["omega"][0], whole.signals["omega"][b])


def test_same_source_runs_as_plain_python():
    script = textwrap.dedent(
        """
        import numpy as np
        from adcs_toolbox.dynamics import propagate
        res = propagate([[1.5, 0.1, 0.0], [0.1, 2.6, 0.0], [0.0, 0.0, 3.0]], [0, 0, 0.6, 0.8], [0.1, -0.2, 0.3],
                        0.5, 0.01, torque=[0.01, 0.02, -0.03])
        np.save(__import__("sys").argv[1], np.concatenate((res.signals["q"], res.signals["omega"]), axis=-1))
        """
    )
    out = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"rigid_body_nojit_{os.getpid()}.npy")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    subprocess.run([sys.executable, "-W", "ignore", "-c", script, out], check=True, env=env)
    python = np.load(out)
    os.remove(out)
    res = propagate(
        [[1.5, 0.1, 0.0], [0.1, 2.6, 0.0], [0.0, 0.0, 3.0]],
        [0, 0, 0.6, 0.8],
        [0.1, -0.2, 0.3],
        0.5,
        0.01,
        torque=[0.01, 0.02, -0.03],
    )
    np.testing.assert_array_equal(python, np.concatenate((res.signals["q"], res.signals["omega"]), axis=-1))


def test_state_layout_and_run_major_logs():
    body = RigidBody(PAPER_INERTIA, [0, 0, 0.6, 0.8], [0.1, 0.2, 0.3])
    assert body.n_states == 7 and body.state.slice("omega") == slice(4, 7)
    x = body.initial_state(3, None)
    assert x.flags.c_contiguous and x.shape == (3, 7)
    np.testing.assert_array_equal(body.state.get(x, "q"), np.tile([0, 0, 0.6, 0.8], (3, 1)))
    np.testing.assert_array_equal(body.output(0.0, x, {}, None)["omega"], np.tile([0.1, 0.2, 0.3], (3, 1)))


def test_project_renormalises_and_leaves_a_zeroed_run_zero():
    body = RigidBody(PAPER_INERTIA)
    x = np.array([[0.0, 0.0, 0.0, 2.0, 1.0, 2.0, 3.0], [0.0] * 7])
    body.project(x)
    np.testing.assert_array_equal(x, [[0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 3.0], [0.0] * 7])


def test_python_control_export_uses_the_same_derivative():
    body = RigidBody(TENSOR, [0, 0, 0.6, 0.8], [0.1, -0.2, 0.3])
    sys_ = to_nlsys(body)
    x, u = random_states(1)[0], np.concatenate((RNG.normal(size=3), RNG.normal(size=3)))
    np.testing.assert_allclose(sys_.dynamics(0.0, x, u), ref.state_derivative(x, TENSOR, u[:3] + u[3:]), atol=1e-14)


@pytest.fixture(scope="module")
def torque_free():
    rng = np.random.default_rng(7)
    q0 = Rotation.random(4, random_state=8).as_quat()
    w0 = rng.normal(scale=0.1, size=(4, 3))
    w0[0] = [0.0125, 0.05, 0.075]
    return q0, w0, propagate(PAPER_INERTIA, q0, w0, 20.0, 0.01)


def test_torque_free_keeps_momentum_energy_and_norm(torque_free):
    q0, w0, res = torque_free
    body = RigidBody(PAPER_INERTIA)
    w, q = res.signals["omega"], res.signals["q"]
    h_body = body.angular_momentum(w)
    energy = body.kinetic_energy(w)
    h_norm = np.linalg.norm(h_body, axis=-1)
    np.testing.assert_allclose(h_norm, np.broadcast_to(h_norm[:, :1], h_norm.shape), rtol=1e-9)
    np.testing.assert_allclose(energy, np.broadcast_to(energy[:, :1], energy.shape), rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    # stronger: the inertial angular momentum vector C^T (I w) is constant
    h_inertial = np.einsum("btji,btj->bti", quat_to_dcm(q), h_body)
    np.testing.assert_allclose(h_inertial, np.broadcast_to(h_inertial[:, :1], h_inertial.shape), atol=1e-9)


def test_axisymmetric_body_matches_closed_form_nutation():
    it, i3 = 2.0, 3.5
    w0 = np.array([0.03, -0.02, 0.4])
    res = propagate([it, it, i3], [0, 0, 0, 1], w0, 20.0, 0.01)
    t = res.time
    lam = (i3 - it) / it * w0[2]
    transverse = (w0[0] + 1j * w0[1]) * np.exp(1j * lam * t)
    w = res.signals["omega"][0]
    np.testing.assert_allclose(w[:, 0], transverse.real, atol=1e-10)
    np.testing.assert_allclose(w[:, 1], transverse.imag, atol=1e-10)
    np.testing.assert_allclose(w[:, 2], w0[2], atol=1e-14)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_constant_torque_from_rest_gives_quadratic_angle(axis):
    torque = np.zeros(3)
    torque[axis] = 0.05
    res = propagate(PAPER_INERTIA, [0, 0, 0, 1], [0, 0, 0], 10.0, 0.01, torque=torque)
    q = res.signals["q"][0]
    angle = 2 * np.arctan2(q[:, axis], q[:, 3])
    expected = 0.05 * res.time**2 / (2 * PAPER_INERTIA[axis])
    np.testing.assert_allclose(angle, expected, atol=1e-10)


def test_callable_torque_and_per_run_inertia():
    inertia = np.array([[1.5, 2.6, 3.0], [2.5, 4.0, 3.3]])
    damping = lambda t, q, omega: -0.5 * omega
    res = propagate(inertia, [0, 0, 0, 1], [0.1, 0.0, 0.0], 4.0, 0.01, torque=damping)
    w = res.signals["omega"][:, -1, 0]
    # ω' = -0.5 ω / I_x, held over each step: ω_k = ω0 (1 - 0.5 dt / I)^k
    np.testing.assert_allclose(w, 0.1 * (1 - 0.005 / inertia[:, 0]) ** 400, rtol=1e-9)


def test_shared_and_per_run_inertia_give_the_same_bits(torque_free):
    # one kernel: a body shared by all runs and the same body given per run are one computation
    q0, w0, shared = torque_free
    per_run = propagate(np.tile(PAPER_INERTIA, (4, 1)), q0, w0, 20.0, 0.01)
    for name in ("q", "omega"):
        np.testing.assert_array_equal(shared.signals[name], per_run.signals[name])


def test_torque_free_axisymmetric_rates_match_the_reference_closed_form():
    w0 = np.array([0.05, 0.01, -0.3])
    res = propagate([2.2, 2.2, 1.4], [0, 0, 0, 1], w0, 10.0, 0.01)
    np.testing.assert_allclose(res.signals["omega"][0], ref.axisymmetric_rates(2.2, 1.4, w0, res.time), atol=1e-10)


def test_driven_per_run_bodies_keep_energy_balance():
    # dT/dt = ω · M: over one step the work of the held torque matches the energy change
    moments = PAPER_INERTIA + RNG.uniform(-0.2, 0.2, size=(8, 3))
    body = RigidBody(moments, random_states(8)[:, :4], random_states(8)[:, 4:])
    torque = RNG.normal(scale=0.05, size=(8, 3))
    res = simulate(Diagram([body, Constant("m", "torque", torque, shape=(3,))]), 5.0, 0.001, batch=8)
    w = res.signals["omega"]
    energy = body.kinetic_energy(w)
    work = np.cumsum(np.einsum("btj,bj->bt", 0.5 * (w[:, 1:] + w[:, :-1]), torque) * 0.001, axis=1)
    np.testing.assert_allclose(energy[:, 1:] - energy[:, :1], work, atol=1e-8)


def test_full_tensor_equals_rotated_principal_body():
    rot = Rotation.from_euler("xyz", [0.3, -0.2, 0.5]).as_matrix()
    tensor = rot @ np.diag(PAPER_INERTIA) @ rot.T
    w_principal = np.array([0.02, 0.05, -0.07])
    res_p = propagate(PAPER_INERTIA, [0, 0, 0, 1], w_principal, 5.0, 0.01)
    res_t = propagate(tensor, [0, 0, 0, 1], rot @ w_principal, 5.0, 0.01)
    np.testing.assert_allclose(res_t.signals["omega"][0], res_p.signals["omega"][0] @ rot.T, atol=1e-12)
    # per-run tensors against per-run principal moments
    per_run_t = propagate(
        np.stack([tensor, np.diag(PAPER_INERTIA)]), [0, 0, 0, 1], np.stack([rot @ w_principal, w_principal]), 5.0, 0.01
    )
    per_run_p = propagate(
        np.stack([PAPER_INERTIA, PAPER_INERTIA]), [0, 0, 0, 1], np.stack([w_principal, w_principal]), 5.0, 0.01
    )
    np.testing.assert_allclose(per_run_t.signals["omega"][0], per_run_p.signals["omega"][0] @ rot.T, atol=1e-12)
    np.testing.assert_allclose(per_run_t.signals["omega"][1], per_run_p.signals["omega"][1], atol=1e-12)


def test_linearize_is_double_integrator_per_axis():
    sys = RigidBody(PAPER_INERTIA).linearize()
    assert sys.nstates == 6 and sys.ninputs == 3
    np.testing.assert_allclose(sys.A[:3, 3:], 0.5 * np.eye(3))
    np.testing.assert_allclose(sys.B[3:], np.diag(1 / PAPER_INERTIA))
    np.testing.assert_allclose(np.linalg.eigvals(sys.A), 0)


def test_triangle_inequality_fraction_of_paper_dispersion():
    rng = np.random.default_rng(0)
    draws = PAPER_INERTIA + rng.uniform(-1, 1, size=(200_000, 3))
    ok = is_physical_inertia(draws)
    assert 0.10 < 1 - ok.mean() < 0.25  # "about 1 of 6"


@pytest.mark.parametrize(
    "inertia, match",
    [
        ([1.0, -2.0, 3.0], "positive definite"),
        ([1.0, 1.0, 3.0], "triangle inequality"),
        ([[1, 0.5, 0], [0, 2, 0], [0, 0, 2.5]], "symmetric"),
        ([[1, 0, 0], [0, -2, 0], [0, 0, 2.5]], "positive definite"),
    ],
)
def test_bad_inertia_names_parameter(inertia, match):
    with pytest.raises(ValidationError, match=match) as err:
        inertia_matrix(inertia)
    assert "`inertia`" in str(err.value)


def test_bad_shapes_and_quaternions():
    with pytest.raises(ShapeError, match="`inertia`"):
        RigidBody(np.ones(4))
    with pytest.raises(ValidationError, match="`q0`"):
        RigidBody(PAPER_INERTIA, q0=[0, 0, 0, 0])
    with pytest.raises(ValidationError, match="`q0`"):
        RigidBody(PAPER_INERTIA, q0=[np.nan, 0, 0, 1])
    with pytest.raises(ShapeError, match="`omega0`"):
        RigidBody(PAPER_INERTIA, omega0=[1, 2])


@pytest.mark.parametrize(
    "t_final, dt, match",
    [(1.0, 0.0, "`dt`"), (1.0, -0.1, "`dt`"), (0.001, 0.01, "`t_final`"), (1.005, 0.01, "whole multiple")],
)
def test_bad_time_grid(t_final, dt, match):
    with pytest.raises(ValidationError, match=match):
        propagate(PAPER_INERTIA, [0, 0, 0, 1], [0, 0, 0], t_final, dt)


def test_batch_mismatch_is_refused():
    with pytest.raises(ValidationError, match="`q0`"):
        propagate(np.tile(PAPER_INERTIA, (4, 1)), np.tile([0, 0, 0, 1.0], (2, 1)), [0, 0, 0], 1.0, 0.1)


def test_first_physical_takes_the_first_valid_candidate_and_counts_refusals():
    from adcs_toolbox.dynamics import first_physical, sample_inertia

    bad, good_a, good_b = [1.0, 1.0, 3.0], [1.5, 2.6, 3.0], [2.0, 2.0, 2.0]
    moments, redraws = first_physical([[bad, good_a, good_b], [good_b, bad, good_a]])
    np.testing.assert_array_equal(moments, [good_a, good_b])
    np.testing.assert_array_equal(redraws, [1, 0])
    with pytest.raises(ValidationError, match="No physical inertia"):
        first_physical([[bad, bad]])
    draws, refused = sample_inertia(PAPER_INERTIA, 1.0, 600, np.random.default_rng(0))
    assert is_physical_inertia(draws).all() and 0.1 < refused / (600 + refused) < 0.25


def _spin(dt, substeps=1):
    import warnings

    from adcs_toolbox.errors import StepSizeWarning

    diagram = Diagram([RigidBody([1.0, 2.0, 3.0], omega0=[100.0, 0.0, 0.0]), Constant("zero", "torque", np.zeros(3))])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate(diagram, 1.0, dt, substeps=substeps)
    exact = Rotation.from_rotvec([100.0, 0.0, 0.0])  # torque-free spin about a principal axis: exp of ω t
    error = np.rad2deg((Rotation.from_quat(res.signals["plant.q"][0, -1]) * exact.inv()).magnitude())
    return error, [w for w in caught if issubclass(w.category, StepSizeWarning)], res


def test_a_run_whose_rate_overflows_is_marked_failed_not_a_crash():
    """A diverging rate reaches inf: the guard's note has no finite substep count to give."""
    import warnings

    from adcs_toolbox.errors import StepSizeWarning

    spin = RigidBody([1.5, 2.6, 3.0], omega0=[1e200, 1e200, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StepSizeWarning)
        res = simulate(Diagram([spin, Constant("zero", "torque", np.zeros(3))]), 0.05, 0.01, on_nonfinite="mark")
    assert res.notes and "use a smaller dt" in res.notes[0]
    assert not np.isfinite(res.signals["plant.omega"][0, -1]).all()


def test_step_size_guard_warns_where_rk4_leaves_the_exact_spin():
    from adcs_toolbox.sim.engine import STEP_ANGLE_LIMIT_RAD

    error, warned, res = _spin(0.01)  # |ω| dt = 1 rad per step
    assert error > 2.0  # 2.7° off the exact spin after 1 s: the silent inaccuracy of #18
    assert len(warned) == 1 and "substeps >= 10" in str(warned[0].message)
    assert res.notes and "over the 0.1 rad limit" in res.notes[0]
    error, warned, res = _spin(0.01, substeps=10)  # |ω| h = 0.1 rad: at the limit, no warning, and accurate
    assert STEP_ANGLE_LIMIT_RAD == 0.1 and not warned and res.notes == ()
    assert error < 1e-3
