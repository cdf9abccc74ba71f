"""The optimal-control teacher (``adcs_toolbox.design.optimal_control``) against independent truths.

The engine (the rigid body's numba kernel, not casadi) replays the optimal torques; the
saturated PD flown in the engine on the same grid is a feasible point the optimum must
beat; Bellman's principle of optimality checks the receding-horizon action; the
single-axis rest-to-rest slew has the bang-bang closed form.
"""

import numpy as np
import pytest

from adcs_toolbox.controllers.anfis_controller import controller_features
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat, quat_error
from adcs_toolbox.design import (
    OptimalTrajectories,
    optimal_action,
    optimal_trajectories,
    time_optimal_trajectory,
    training_conditions,
    training_samples,
)
from adcs_toolbox.design.cost import eq11_cost
from adcs_toolbox.dynamics import RigidBody, propagate
from adcs_toolbox.errors import InputTypeError, ShapeError, ValidationError
from adcs_toolbox.sim import Diagram, simulate

INERTIA = (2.5, 4.0, 3.3)  # kg·m²
Q_CMD = euler321_to_quat(np.deg2rad([5.0, 0.0, 0.0]))
TORQUE_MAX = 0.3  # N·m
T_FINAL, DT = 6.0, 0.1  # s: short horizons keep the tests fast


@pytest.fixture(scope="module")
def starts():
    return training_conditions(2, seed=3)


@pytest.fixture(scope="module")
def solved(starts):
    q0, w0 = starts
    return optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, t_final=T_FINAL, dt=DT, progress=False)


def _replay(traj: OptimalTrajectories, dt: float):
    """The trajectories' torques held piecewise constant, flown in the engine at step ``dt``."""
    ratio = int(round(traj.dt / dt))
    held = np.repeat(traj.torque, ratio, axis=1)
    res = propagate(
        INERTIA,
        traj.q[:, 0],
        traj.omega[:, 0],
        traj.time[-1],
        dt,
        lambda t, q, w: held[:, min(int(round(t / dt)), held.shape[1] - 1)],
    )
    return res.signals["q"][:, ::ratio], res.signals["omega"][:, ::ratio]


def _pd_objective(q0, w0, fuel_weight):
    """Eq. 11 + λ fuel of the saturated PD sampled on the OCP grid, flown in the engine."""
    gains = PIDGains.from_natural_frequency(INERTIA, 0.7, 0.9)
    diagram = Diagram([RigidBody(INERTIA, q0, w0), QuaternionPID(gains, Q_CMD, TORQUE_MAX)])
    res = simulate(diagram, T_FINAL, DT, batch=q0.shape[0], log=["omega", "q_error", "torque"])
    j = eq11_cost(res.signals["omega"], res.signals["q_error"], DT)
    fuel = np.abs(res.signals["torque"][:, :-1]).sum(axis=(1, 2)) * DT
    return j + fuel_weight * fuel, res.signals["torque"]


def test_result_shapes_and_solver_success(solved):
    n_steps = int(round(T_FINAL / DT))
    assert solved.time.shape == (n_steps + 1,) and solved.q.shape == (2, n_steps + 1, 4)
    assert solved.omega.shape == (2, n_steps + 1, 3) and solved.torque.shape == (2, n_steps, 3)
    assert solved.success.all() and set(solved.status) == {"Solve_Succeeded"}
    assert np.allclose(np.linalg.norm(solved.q, axis=-1), 1.0)


def test_engine_replay_of_the_torques_reproduces_the_states(solved):
    q, w = _replay(solved, DT)
    assert np.max(np.abs(q - solved.q)) < 1e-7
    assert np.max(np.abs(w - solved.omega)) < 1e-7


def test_substeps_reproduce_the_engine_on_its_own_step(starts):
    q0, w0 = starts
    traj = optimal_trajectories(
        INERTIA, Q_CMD, q0[:1], w0[:1], TORQUE_MAX, t_final=2.0, dt=0.1, substeps=10, progress=False
    )
    q, w = _replay(traj, 0.01)
    assert np.max(np.abs(q - traj.q)) < 1e-7 and np.max(np.abs(w - traj.omega)) < 1e-7


def test_torque_bound_holds_and_binds(solved):
    peak = np.abs(solved.torque).max()
    assert peak <= TORQUE_MAX
    assert peak > TORQUE_MAX * (1 - 1e-6)  # the bound is active: the optimum saturates


def test_cost_and_fuel_are_measured_on_the_replayed_trajectory(solved):
    q, w = _replay(solved, DT)
    j = eq11_cost(w, quat_error(q / np.linalg.norm(q, axis=-1, keepdims=True), Q_CMD)[..., :3], DT)
    assert np.allclose(solved.cost, j, rtol=1e-7)
    assert np.allclose(solved.fuel, np.abs(solved.torque).sum(axis=(1, 2)) * DT)
    assert np.allclose(solved.objective, solved.cost + 0.5 * solved.fuel)


@pytest.mark.parametrize("fuel_weight", [0.5, 0.0])
def test_the_optimum_beats_the_saturated_pd_on_the_same_grid(starts, solved, fuel_weight):
    q0, w0 = starts
    traj = solved
    if fuel_weight == 0.0:
        traj = optimal_trajectories(
            INERTIA, Q_CMD, q0, w0, TORQUE_MAX, fuel_weight=0.0, t_final=T_FINAL, dt=DT, progress=False
        )
    pd, pd_torque = _pd_objective(q0, w0, fuel_weight)
    assert np.abs(pd_torque).max() <= TORQUE_MAX  # the PD is a feasible point of the problem
    assert np.all(traj.objective < pd)


def test_receding_horizon_action_obeys_the_principle_of_optimality(solved):
    k = 10  # from the state reached at t_k, the rest of the optimal trajectory is optimal
    actions = optimal_action(
        solved.q[:, k], solved.omega[:, k], INERTIA, Q_CMD, TORQUE_MAX, horizon=T_FINAL - k * DT, progress=False
    )
    assert actions.torque.shape == (2, 3)
    assert np.max(np.abs(actions.torque - solved.torque[:, k])) < 1e-4
    assert np.max(np.abs(actions.solutions.torque - solved.torque[:, k:])) < 1e-3


def test_warm_start_from_a_solution_returns_it(starts, solved):
    q0, w0 = starts
    again = optimal_trajectories(
        INERTIA, Q_CMD, q0, w0, TORQUE_MAX, t_final=T_FINAL, dt=DT, initial=solved, progress=False
    )
    assert np.allclose(again.objective, solved.objective, rtol=1e-6)


def test_two_processes_give_the_serial_answer(starts, solved):
    q0, w0 = starts
    parallel = optimal_trajectories(
        INERTIA, Q_CMD, q0, w0, TORQUE_MAX, t_final=T_FINAL, dt=DT, processes=2, progress=False
    )
    assert np.allclose(parallel.torque, solved.torque, atol=1e-9)


def test_training_samples_on_the_simulation_step(solved):
    samples = training_samples(solved, INERTIA, dt=0.01)
    n_fine = int(round(T_FINAL / 0.01))
    assert samples.features.shape == (2 * n_fine, 6) and samples.torque.shape == (2 * n_fine, 3)
    expected = controller_features(solved.q[1, :-1], solved.omega[1, :-1], Q_CMD)
    assert np.allclose(samples.features[samples.start == 1][::10], expected, atol=1e-7)  # at the nodes
    assert np.allclose(samples.time[samples.start == 1], np.arange(n_fine) * 0.01)
    assert np.array_equal(samples.torque[samples.start == 0][::10], solved.torque[0])
    assert np.array_equal(samples.torque[samples.start == 0][9::10], solved.torque[0])


def test_single_axis_time_optimal_slew_is_the_bang_bang_closed_form():
    theta = np.deg2rad(20.0)
    q_cmd = [np.sin(theta / 2), 0.0, 0.0, np.cos(theta / 2)]
    single = time_optimal_trajectory(INERTIA, q_cmd, [0, 0, 0, 1.0], [0, 0, 0], (TORQUE_MAX, 0.0, 0.0), n_steps=20)
    t_f = 2.0 * np.sqrt(theta * INERTIA[0] / TORQUE_MAX)
    assert single.success[0]
    assert single.time[-1] == pytest.approx(t_f, rel=1e-6)
    assert np.allclose(single.torque[0, :10, 0], TORQUE_MAX, atol=1e-6)  # accelerate, switch at t_f / 2,
    assert np.allclose(single.torque[0, 10:, 0], -TORQUE_MAX, atol=1e-6)  # then brake
    assert np.allclose(single.torque[0, :, 1:], 0.0)
    three = time_optimal_trajectory(INERTIA, q_cmd, [0, 0, 0, 1.0], [0, 0, 0], TORQUE_MAX, n_steps=20)
    assert three.time[-1] <= single.time[-1] * (1 + 1e-9)  # more authority is never slower


def test_bad_inputs_are_refused_by_name(starts, solved):
    q0, w0 = starts
    with pytest.raises(ValidationError, match="fuel_weight"):
        optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, fuel_weight=-1.0, progress=False)
    with pytest.raises(ValidationError, match="substeps"):
        optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, substeps=0, progress=False)
    with pytest.raises(InputTypeError, match="processes"):
        optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, processes=1.5, progress=False)
    with pytest.raises(ValidationError, match="t_final"):
        optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, t_final=1.05, dt=0.1, progress=False)
    with pytest.raises(ShapeError, match="initial"):
        optimal_trajectories(INERTIA, Q_CMD, q0[:1], w0[:1], TORQUE_MAX, t_final=T_FINAL, initial=solved)
    with pytest.raises(InputTypeError, match="initial"):
        optimal_trajectories(INERTIA, Q_CMD, q0, w0, TORQUE_MAX, initial="pd", progress=False)
    with pytest.raises(InputTypeError, match="trajectories"):
        training_samples({"q": q0}, INERTIA)
    with pytest.raises(ValidationError, match="`dt`"):
        training_samples(solved, INERTIA, dt=0.03)
    with pytest.raises(ValidationError, match="torque_max"):
        time_optimal_trajectory(INERTIA, Q_CMD, q0[0], w0[0], (0.0, 0.0, 0.0))
    with pytest.raises(ShapeError, match="one start"):
        time_optimal_trajectory(INERTIA, Q_CMD, q0, w0, TORQUE_MAX)
