"""TRIAD, the PWPF modulator, the thrusters and the environment in the compiled engine: same bits.

Each block's compiled adapters are held to the batched kernels its Python methods run
(one run at a time, to the bit), then closed loops with all of them are simulated with
``engine="compiled"`` and ``engine="python"`` and every logged signal compared with
``assert_array_equal``. The loops are a rigid body, the environment (one orbit for all
runs, or per-run starts), body-frame readings of the environment's vectors with eclipses
and magnetometer dropouts (a small test block, so that the loop does not wait for the
sensors' kernels), TRIAD fed back to a quaternion PID, the PWPF modulator and the
thrusters. Two loop structures (shared and per-run environment) compile once each, and
numba caches them on disk.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_bit_identity import case_group

from adcs_toolbox.actuators import PWPFModulator, PWPFParameters, Thrusters
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core._kernels import kernel, rotate
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.environment import KeplerOrbit, OrbitEnvironment, OrbitStarts
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation import TriadEstimator
from adcs_toolbox.sim import Block, Diagram, Port, compiled, simulate
from adcs_toolbox.sim.block import CompiledStep, StepContext

EPOCH = "2025-06-21T12:00:00"
# a noon-midnight orbit at the June solstice, placed so that the shared run enters the
# Earth's shadow about 10 s in; run offsets of 136.1° leave it about 6 s in
ORBIT = KeplerOrbit(raan_deg=90.0, true_anomaly_deg=134.69)
ANOMALY_OFFSETS = np.array([0.0, 136.1, 60.0, 180.0, 0.0])  # enters, leaves, shadow, sunlit, enters (later date)
EPOCH_OFFSETS = np.array([0.0, 0.0, 0.0, 3600.0 * 24 * 30, 0.5])
INERTIA = np.array([1.5, 2.6, 3.0])
PD = PIDGains.from_natural_frequency(INERTIA, 0.7, 0.9)
T_FINAL = 20.0
DT = 0.01
N_RUNS = 5


# ---- the readings: the environment's vectors in body axes, with eclipses and dropouts --------------------------


@kernel
def _observe_step(t, x, q, sun_eci, mag_eci, eclipse, window, sun_body, mag_dir, sun_valid, mag_valid):
    """Body-frame sun (zero in eclipse) and field (zero in the run's dropout window ``[window[0], window[1])`` s)."""
    s = rotate(q[0], q[1], q[2], q[3], sun_eci[0], sun_eci[1], sun_eci[2])
    m = rotate(q[0], q[1], q[2], q[3], mag_eci[0], mag_eci[1], mag_eci[2])
    lit = eclipse[0] < 0.5
    heard = not (window[0] <= t < window[1])
    for i in range(3):
        sun_body[i] = s[i] if lit else 0.0
        mag_dir[i] = m[i] if heard else 0.0
    sun_valid[0] = 1.0 if lit else 0.0
    mag_valid[0] = 1.0 if heard else 0.0


class _Observe(Block):
    """Perfect sun sensor and magnetometer with eclipses and per-run dropout windows (its own compiled step)."""

    inputs = (Port("q", (4,)), Port("sun_eci", (3,)), Port("mag_eci", (3,)), Port("eclipse", (1,)))
    outputs = (Port("sun_body", (3,)), Port("mag_dir", (3,)), Port("sun_valid", (1,)), Port("mag_valid", (1,)))

    def __init__(self, windows: np.ndarray, sample_time: float | None = None) -> None:
        super().__init__("observe")
        self.windows = np.atleast_2d(np.asarray(windows, dtype=float))
        self.sample_time = sample_time

    def output(self, t, x, u, ctx):
        batch = x.shape[0]
        y = {p.name: np.empty((batch, *p.shape)) for p in self.outputs}
        for b in range(batch):
            row = [u[p.name][b] for p in self.inputs]
            window = self.windows[b if self.windows.shape[0] > 1 else 0]
            _observe_step(t, x[b], *row, window, *(y[p.name][b] for p in self.outputs))
        return y

    def compiled(self):
        return CompiledStep(params=(self.windows,), batched=(True,), output=_observe_step)


# ---- the loop ---------------------------------------------------------------------------------------------------


def _loop(runs, *, starts: bool, sample_times: bool = False, duration_s: float = T_FINAL) -> Diagram:
    """The closed loop of the runs ``runs`` (indices into one set of per-run draws), as one batch."""
    rng = np.random.default_rng(19)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-30, 30, (N_RUNS, 3))))
    omega0 = rng.uniform(-0.05, 0.05, (N_RUNS, 3))
    q_cmd = euler321_to_quat(np.deg2rad(rng.uniform(-10, 10, (N_RUNS, 3))))
    scale = rng.uniform(0.6, 1.6, N_RUNS)
    windows = np.sort(rng.uniform(0.0, T_FINAL, (N_RUNS, 2)), axis=1)
    stuck = np.zeros((N_RUNS, 3), dtype=bool)
    stuck[2, 1] = stuck[4, 0] = True
    runs = list(runs)
    gains = [PIDGains(PD.kp * scale[r], PD.kd * scale[r], 0.02 * PD.kp, 0.0) for r in runs]
    env_starts = OrbitStarts(EPOCH_OFFSETS[runs], ANOMALY_OFFSETS[runs]) if starts else None
    observe_s, pid_s, pwpf_s = (0.1, 0.02, 0.05) if sample_times else (None, None, None)  # sample periods, s
    blocks = [
        RigidBody(INERTIA, q0[runs], omega0[runs]),
        OrbitEnvironment(ORBIT, EPOCH, duration_s, starts=env_starts),
        _Observe(windows[runs], sample_time=observe_s),
        TriadEstimator(),
        QuaternionPID(gains if len(runs) > 1 else gains[0], q_cmd[runs], 0.3, sample_time=pid_s),
        PWPFModulator(0.3, PWPFParameters(k_m=4.0, t_m_s=0.3), sample_time=pwpf_s),
        Thrusters([0.3, 0.25, 0.3], min_on_time_s=0.03, stuck_off=stuck[runs]),
    ]
    connections = {
        "controller.q": "triad.q_est",
        "controller.omega": "plant.omega",
        "pwpf.torque_cmd": "controller.torque",
        "plant.torque": "thrusters.torque",
    }
    return Diagram(blocks, connections=connections)


def _same(fast, slow) -> None:
    assert fast.engine == "compiled" and slow.engine.startswith("python")
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key], err_msg=key)  # to the bit, NaN = NaN
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures and fast.notes == slow.notes


def _both(diagram, batch, t_final=T_FINAL, **options):
    fast = simulate(diagram, t_final, DT, batch=batch, engine="compiled", **options)
    slow = simulate(diagram, t_final, DT, batch=batch, engine="python", **options)
    return fast, slow


@pytest.mark.parametrize("starts", [False, True], ids=["shared-orbit", "per-run-starts"])
@pytest.mark.parametrize(
    "runs, options",
    [([0], {}), (range(N_RUNS), {}), (range(N_RUNS), {"sample_times": True, "substeps": 2, "log_every": 5})],
    ids=["B1", "B5", "B5-sample-times-substeps-decimated"],
)
def test_closed_loop_with_triad_pwpf_thrusters_is_bit_identical(starts, runs, options):
    sample_times = options.pop("sample_times", False)
    diagram = _loop(runs, starts=starts, sample_times=sample_times)
    fast, slow = _both(diagram, len(runs), **options)
    _same(fast, slow)
    # the loop went through the shadow's edge and TRIAD's hold (eclipses, dropouts), and the thrusters fired
    assert 0.0 < slow.signals["environment.eclipse"].mean() < 1.0
    assert 0.0 < slow.signals["triad.att_valid"].mean() < 1.0
    assert np.any(slow.signals["thrusters.torque"] != 0.0)


@pytest.mark.parametrize("starts", [False, True], ids=["shared-orbit", "per-run-starts"])
def test_a_run_does_not_depend_on_its_batch(starts):
    whole = simulate(_loop(range(N_RUNS), starts=starts), T_FINAL, DT, batch=N_RUNS, engine="compiled")
    for r in (1, 4):
        alone = simulate(_loop([r], starts=starts), T_FINAL, DT, engine="compiled")
        for key in alone.signals:
            np.testing.assert_array_equal(whole.signals[key][r : r + 1], alone.signals[key], err_msg=key)


def test_other_orbits_and_parameters_reuse_the_compiled_loop():
    simulate(_loop([0], starts=False), 1.0, DT, engine="compiled")
    before = compiled.compile_stats()
    for duration in (5.0, 30.0):  # other tables (sizes), gains, commands: one structure
        diagram = _loop([3], starts=False, duration_s=duration)
        assert simulate(diagram, 1.0, DT, engine="compiled").engine == "compiled"
    after = compiled.compile_stats()
    assert after["compiled"] == before["compiled"] and after["reused"] == before["reused"] + 2


@pytest.mark.parametrize("starts", [False, True], ids=["shared-orbit", "per-run-starts"])
def test_a_run_past_the_environment_table_raises_alike(starts):
    diagram = _loop(range(2), starts=starts, duration_s=4.0)
    messages = []
    for engine in ("compiled", "python"):
        with pytest.raises(ValidationError, match="outside the environment table") as info:
            simulate(diagram, 6.0, DT, batch=2, engine=engine)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


@pytest.mark.xdist_group(case_group("pid_triad_pwpf_direct_noisy"))  # its loop is that case's (conftest.py)
def test_the_shipped_triad_pwpf_system_with_sensors_is_bit_identical():
    """The §5.3 loop of the catalogue (noisy sensors, TRIAD + gyro, PID, PWPF, thrusters), through eclipses."""
    from dataclasses import replace

    from adcs_toolbox.experiments.catalogue.systems import SystemSpec, build_system
    from adcs_toolbox.experiments.scenarios.scenario import Scenario

    scenario = replace(Scenario(t_final_s=10.0), orbit=ORBIT)
    starts = OrbitStarts(EPOCH_OFFSETS[:4], ANOMALY_OFFSETS[:4])
    diagram = build_system(SystemSpec("pid", "triad", "pwpf"), scenario, starts=starts)
    missing = [b.name for b in diagram.blocks if b.compiled() is None]
    if missing:
        pytest.skip(f"blocks without a compiled step yet: {missing}")
    _same(*_both(diagram, 4, t_final=scenario.t_final_s, seed=7))


# ---- the adapters against the batched kernels, one run at a time ---------------------------------------------------


def _observations(rng, batch):
    """Random observation pairs of random attitudes: noisy, some flagged off, zero, parallel or NaN."""
    q = Rotation.random(batch, random_state=rng.integers(2**31)).as_quat()
    r1, r2 = rng.normal(size=(batch, 3)), rng.normal(size=(batch, 3)) * 3e4
    r1 /= np.linalg.norm(r1, axis=1, keepdims=True)
    b1 = Rotation.from_quat(q).inv().apply(r1)  # b = C(q) r: the passive rotation, scipy's inverse
    b2 = Rotation.from_quat(q).inv().apply(r2) + rng.normal(scale=300.0, size=(batch, 3))
    valid1, valid2 = np.ones((batch, 1)), np.ones((batch, 1))
    valid1[1], valid2[2] = 0.0, 0.0  # flagged off
    b1[3] = 0.0  # an eclipsed reading
    b2[4] = 5.0 * b1[4]  # parallel in the body frame
    r2[5] = -2.0 * r1[5]  # anti-parallel references
    b2[6, 1] = np.nan  # a non-finite reading
    return q, b1, b2, r1, r2, valid1, valid2


def test_triad_kernel_is_the_block_output_and_agrees_with_scipy():
    from adcs_toolbox.estimation._kernels import triad_output_row

    rng = np.random.default_rng(3)
    batch = 40
    q_true, b1, b2, r1, r2, valid1, valid2 = _observations(rng, batch)
    held = Rotation.random(batch, random_state=4).as_quat()
    block = TriadEstimator()
    u = {"sun_body": b1, "mag_dir": b2, "sun_eci": r1, "mag_eci": r2, "sun_valid": valid1, "mag_valid": valid2}
    python = block.output(0.0, held, u, StepContext(None))
    python_next = block.update(0.0, held, u, DT, StepContext(None, outputs=python))
    np.testing.assert_array_equal(python_next, python["q_est"])  # the hold: this sample's estimate
    q_est, att_valid = np.empty(4), np.empty(1)
    for b in range(batch):
        rows = [u[p.name][b] for p in block.inputs]
        triad_output_row(*rows, held[b], 1e-6, q_est, att_valid)
        np.testing.assert_array_equal(q_est, python["q_est"][b])
        np.testing.assert_array_equal(att_valid, python["att_valid"][b])
    valid = python["att_valid"][:, 0] == 1.0
    assert list(np.flatnonzero(~valid)) == [1, 2, 3, 4, 5, 6]  # held: flags off, zero, parallel pairs, NaN
    np.testing.assert_array_equal(python["q_est"][~valid], held[~valid])
    # a TRIAD matches the primary exactly and the secondary as well as it can: scipy's infinite first weight
    for b in np.flatnonzero(valid):
        estimate, _ = Rotation.align_vectors([b1[b], b2[b]], [r1[b], r2[b]], weights=[np.inf, 1.0])
        angle = (estimate * Rotation.from_quat(python["q_est"][b])).magnitude()  # C(q) is scipy's inverse
        assert angle < 1e-12
    # references common to all runs, one (1, 3) row: every run gets the bits of its own copy of them
    shared = block.output(0.0, held, {**u, "sun_eci": r1[:1], "mag_eci": r2[:1]}, StepContext(None))
    for b in range(batch):
        rows = [b1[b], b2[b], r1[0], r2[0], valid1[b], valid2[b]]
        triad_output_row(*rows, held[b], 1e-6, q_est, att_valid)
        np.testing.assert_array_equal(q_est, shared["q_est"][b])
        np.testing.assert_array_equal(att_valid, shared["att_valid"][b])


def _step_rows(block, t, x, u, dt):
    """The block's compiled output and update, run by run: ``(y, x_next)`` stacked like its Python methods'."""
    spec = block.compiled()
    y = np.empty((x.shape[0], 3))
    x_next = np.empty_like(x)
    for b in range(x.shape[0]):
        params = [p[b if p.shape[0] > 1 else 0] if cut else p for p, cut in zip(spec.params, spec.batched)]
        rows = [u[p.name][b] for p in block.inputs]
        spec.output(t, x[b], *rows, *params, y[b])
        spec.update(t, x[b], *rows, *params, dt, x_next[b])
    return y, x_next


@pytest.mark.parametrize("dt", [0.01, 5 * 0.01, 3 * 0.01, 0.003])  # the engines pass ticks * dt
def test_pwpf_steps_are_the_batched_kernels(dt):
    rng = np.random.default_rng(5)
    batch = 64
    block = PWPFModulator([0.3, 0.2, 0.25], PWPFParameters(k_m=4.5, t_m_s=0.85))
    x = np.concatenate([rng.uniform(-1.0, 1.0, (batch, 3)), rng.integers(-1, 2, (batch, 3)).astype(float)], axis=1)
    x[:4, :3] = [[0.45, -0.45, 0.15], [-0.15, 0.3, -0.3], [0.0, -0.0, 0.449], [0.151, -0.16, 0.44]]  # thresholds
    u = {"torque_cmd": rng.uniform(-0.4, 0.4, (batch, 3))}
    y, x_next = _step_rows(block, 1.0, x, u, dt)
    python = block.output(1.0, x, u, StepContext(None))
    np.testing.assert_array_equal(y, python["thruster_cmd"])
    np.testing.assert_array_equal(x_next, block.update(1.0, x, u, dt, StepContext(None, outputs=python)))


def test_thruster_steps_are_the_batched_kernels():
    rng = np.random.default_rng(6)
    batch = 64
    stuck = rng.uniform(size=(batch, 3)) < 0.2
    for stuck_off in (stuck, [False, True, False]):
        block = Thrusters([0.3, 0.2, 0.25], min_on_time_s=0.03, stuck_off=stuck_off)
        firing = rng.integers(-1, 2, (batch, 3)).astype(float)
        on_time = np.where(firing != 0.0, rng.choice([0.01, 0.02, 0.03 - 1e-13, 0.03, 0.05], (batch, 3)), 0.0)
        x = np.concatenate([firing, on_time], axis=1)
        cmd = rng.integers(-1, 2, (batch, 3)).astype(float)
        cmd[0] = [np.nan, 0.0, -0.0]
        u = {"thruster_cmd": cmd}
        y, x_next = _step_rows(block, 1.0, x, u, 0.01)
        python = block.output(1.0, x, u, StepContext(None))
        np.testing.assert_array_equal(y, python["torque"])
        np.testing.assert_array_equal(x_next, block.update(1.0, x, u, 0.01, StepContext(None, outputs=python)))


@pytest.mark.parametrize("starts", [False, True], ids=["shared-orbit", "per-run-starts"])
def test_environment_step_is_the_block_output(starts):
    env_starts = OrbitStarts(EPOCH_OFFSETS, ANOMALY_OFFSETS) if starts else None
    block = OrbitEnvironment(ORBIT, EPOCH, 30.0, step_s=2.0, starts=env_starts)
    spec = block.compiled()
    outputs = [np.empty(p.shape) for p in block.outputs]
    x = np.zeros((N_RUNS, 0))
    for t in (0.0, 0.01, 1.999, 2.0, 10.37, 29.99, 30.0):
        python = block.output(t, x, {}, StepContext(None))
        for b in range(N_RUNS):
            params = [p[b if p.shape[0] > 1 else 0] if cut else p for p, cut in zip(spec.params, spec.batched)]
            spec.output(t, x[b], *params, *outputs)
            for port, row in zip(block.outputs, outputs):
                np.testing.assert_array_equal(row, python[port.name][b], err_msg=f"{port.name} t={t}")
    with pytest.raises(ValidationError, match="outside the environment table") as python_error:
        block.output(30.5, x, {}, StepContext(None))
    with pytest.raises(ValidationError, match="outside the environment table") as kernel_error:
        spec.output(30.5, x[0], *[p[0] if cut else p for p, cut in zip(spec.params, spec.batched)], *outputs)
    assert str(kernel_error.value) == str(python_error.value)
