"""The MEKF kernel: the compiled engine against the Python loop (same bits), and the kernel against filterpy.

The per-run kernels of ``estimation._mekf_kernels`` are the filter both engines run: the
block's batched Python methods loop over them, its compiled step adapts them. Closed loops
(rigid body, environment, noisy magnetometer / sun sensor / gyro, the MEKF fed back to a
quaternion PID, optionally PWPF + thrusters) are simulated with ``engine="compiled"`` and
``engine="python"`` and every logged signal compared with ``assert_array_equal``, through
eclipses (the sun sample invalid), magnetometer dropouts and faults, health windows and
sample times. The kernel is held to :class:`~adcs_toolbox.estimation.FilterpyMEKF`, the
independent reference, step by step, and its χ² tail to scipy.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation
from test_bit_identity import case_group

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core._kernels import kernel
from adcs_toolbox.core.attitude import euler321_to_quat, inertial_to_body, quat_multiply
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.environment import KeplerOrbit, OrbitEnvironment, OrbitStarts
from adcs_toolbox.errors import NonFiniteSignalError, ValidationError
from adcs_toolbox.estimation import FilterpyMEKF, MEKFEstimator, batched_propagate, batched_update_with_nis
from adcs_toolbox.estimation._mekf_kernels import STATE, WORK_SHAPE, chi2_log_sf, mekf_output_row, mekf_update_row
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sim import Block, Diagram, Port, simulate
from adcs_toolbox.sim.block import CompiledStep, StepContext

EPOCH = "2025-06-21T12:00:00"
# a noon-midnight orbit at the June solstice: the shared run enters the Earth's shadow about
# 10 s in; the offsets put the other runs out of it, in it, or leaving it
ORBIT = KeplerOrbit(raan_deg=90.0, true_anomaly_deg=134.69)
ANOMALY_OFFSETS = np.array([0.0, 136.1, 60.0, 180.0])
EPOCH_OFFSETS = np.array([0.0, 0.0, 0.0, 3600.0 * 24 * 30])
INERTIA = np.array([1.5, 2.6, 3.0])
PD = PIDGains.from_natural_frequency(INERTIA, 0.7, 0.9)
T_FINAL = 20.0
DT = 0.01
N_RUNS = 4
SEED = 5


def _loop(runs, *, ekf_s=None, dropouts=0.3, fault=None, health=None, duration_s=T_FINAL) -> Diagram:
    """The MEKF fed back to a PID, on noisy sensors, for the runs ``runs`` (indices into per-run draws)."""
    rng = np.random.default_rng(19)
    truth = euler321_to_quat(np.deg2rad(rng.uniform(-20, 20, (N_RUNS, 3))))
    omega0 = rng.uniform(-0.02, 0.02, (N_RUNS, 3))
    errors = euler321_to_quat(np.deg2rad(rng.uniform(-8, 8, (N_RUNS, 3))))  # each run's prior error
    q_cmd = euler321_to_quat(np.deg2rad(rng.uniform(-10, 10, (N_RUNS, 3))))
    scale = rng.uniform(0.7, 1.4, N_RUNS)
    runs = list(runs)
    gains = [PIDGains(PD.kp * scale[r], PD.kd * scale[r], 0.0, 0.0) for r in runs]
    blocks = [
        RigidBody(INERTIA, truth[runs], omega0[runs]),
        OrbitEnvironment(ORBIT, EPOCH, duration_s, starts=OrbitStarts(EPOCH_OFFSETS[runs], ANOMALY_OFFSETS[runs])),
        Magnetometer(dropout_probability=dropouts, fault=fault, fault_start_s=12.0),
        SunSensor(fov_half_angle_deg=100.0),  # the sun also leaves the field of view
        RateGyro(bias_radps=[0.002, -0.001, 0.003], bias_std_radps=1e-3),
        MEKFEstimator(
            q0=quat_multiply(truth[runs], errors[runs]),
            attitude_sigma0_rad=np.deg2rad(10.0),
            sample_time=ekf_s,
            **(health or {}),
        ),
        QuaternionPID(gains if len(runs) > 1 else gains[0], q_cmd[runs], 0.3, sample_time=ekf_s),
    ]
    connections = {"controller.q": "ekf.q_est", "controller.omega": "ekf.omega_est"}
    return Diagram(blocks, connections=connections)


def _same(fast, slow) -> None:
    assert fast.engine == "compiled" and slow.engine.startswith("python")
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key], err_msg=key)  # to the bit, NaN = NaN
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures and fast.notes == slow.notes


def _both(diagram, batch, t_final=T_FINAL, **options):
    fast = simulate(diagram, t_final, DT, batch=batch, seed=SEED, engine="compiled", **options)
    slow = simulate(diagram, t_final, DT, batch=batch, seed=SEED, engine="python", **options)
    return fast, slow


@pytest.mark.parametrize(
    "runs, loop, options",
    [
        ([0], {}, {}),
        (range(N_RUNS), {}, {}),
        (range(N_RUNS), {"ekf_s": 0.05, "fault": "dropout"}, {"substeps": 2, "log_every": 5}),
        (range(N_RUNS), {"fault": "stuck", "health": {"health_window_s": 1.0, "health_start_s": 3.0}}, {}),
    ],
    ids=["B1", "B4-eclipse-dropouts", "B4-sample-time-fault-decimated", "B4-stuck-field-health"],
)
def test_closed_loop_on_the_mekf_is_bit_identical(runs, loop, options):
    fast, slow = _both(_loop(runs, **loop), len(runs), **options)
    _same(fast, slow)
    s = slow.signals
    dof = s["ekf.nis_dof"]
    assert np.any(dof == 4.0) and np.any(dof < 4.0)  # both vectors, and samples with one or none
    if len(runs) > 1:
        assert 0.0 < s["environment.eclipse"].mean() < 1.0  # some runs in the shadow, some sunlit
        assert np.any(dof == 0.0) and np.any(s["ekf.time_since_update"] > 0.0)  # no vector at all: the gyro alone


def test_the_stuck_magnetometer_is_flagged_alike():
    """A field reading frozen from 12 s fails the innovation test in both engines (the health path is exercised)."""
    fast, slow = _both(_loop(range(N_RUNS), fault="stuck", health={"health_window_s": 1.0}), N_RUNS)
    _same(fast, slow)
    healthy = slow.signals["ekf.healthy"][:, :, 0]
    assert np.all(healthy[:, slow.time < 10.0] == 1.0) and np.any(healthy[:, slow.time > 15.0] == 0.0)


def test_a_run_does_not_depend_on_its_batch():
    whole = simulate(_loop(range(N_RUNS)), T_FINAL, DT, batch=N_RUNS, seed=SEED, engine="compiled")
    for r in (1, 3):
        alone = simulate(_loop([r]), T_FINAL, DT, seed=SEED, runs=[r], engine="compiled")
        for key in alone.signals:
            np.testing.assert_array_equal(whole.signals[key][r : r + 1], alone.signals[key], err_msg=key)


@pytest.mark.xdist_group(case_group("pid_ekf_pwpf_direct_noisy"))  # its loop is that case's (conftest.py)
def test_the_shipped_ekf_pwpf_system_is_bit_identical():
    """The §5.3 EKF + PID loop of the catalogue with PWPF and thrusters, per-run starts through eclipses."""
    from adcs_toolbox.experiments.catalogue.systems import SystemSpec, build_system
    from adcs_toolbox.experiments.scenarios.scenario import Scenario

    scenario = replace(Scenario(t_final_s=15.0), orbit=ORBIT)
    starts = OrbitStarts(EPOCH_OFFSETS, ANOMALY_OFFSETS)
    diagram = build_system(SystemSpec("pid", "ekf", "pwpf"), scenario, starts=starts)
    _same(*_both(diagram, N_RUNS, t_final=scenario.t_final_s))


def test_the_filterpy_backend_stays_in_the_python_loop():
    diagram = _loop([0])
    blocks = [MEKFEstimator(backend="filterpy") if b.name == "ekf" else b for b in diagram.blocks]
    reference = Diagram(blocks, connections={"controller.q": "ekf.q_est", "controller.omega": "ekf.omega_est"})
    with pytest.raises(ValidationError, match="'ekf' \\(MEKFEstimator\\) provides no compiled step"):
        simulate(reference, 1.0, DT, engine="compiled")
    assert "'ekf'" in simulate(reference, 0.1, DT).engine


@kernel
def _spin_step(t, x, omega, window, omega_out):
    """The gyro reading, with an absurd rate (1e300 rad/s about x) in the run's window ``[window[0], window[1])`` s."""
    for i in range(3):
        omega_out[i] = omega[i]
    if window[0] <= t < window[1]:
        omega_out[0] = 1e300


class _Spin(Block):
    """Passes the gyro reading on, absurd in a window of each run: the MEKF's propagation overflows there."""

    inputs = (Port("omega_meas", (3,), "rad/s"),)
    outputs = (Port("omega_out", (3,), "rad/s"),)

    def __init__(self, windows) -> None:
        super().__init__("spin")
        self.windows = np.atleast_2d(np.asarray(windows, dtype=float))

    def output(self, t, x, u, ctx):
        y = np.empty(u["omega_meas"].shape)
        for b in range(y.shape[0]):
            _spin_step(t, x[b], u["omega_meas"][b], self.windows[b if self.windows.shape[0] > 1 else 0], y[b])
        return {"omega_out": y}

    def compiled(self):
        return CompiledStep(params=(self.windows,), batched=(True,), output=_spin_step)


@pytest.mark.parametrize("on_nonfinite", ["mark", "raise"])
def test_a_diverging_filter_fails_alike(on_nonfinite):
    """The covariance of a run whose gyro reads 1e300 rad/s overflows: the same failure records, NaN logs, error."""
    base = _loop(range(N_RUNS))
    windows = np.array([[np.inf, np.inf], [5.0, 5.2], [np.inf, np.inf], [8.0, 9.0]])
    connections = {"controller.q": "ekf.q_est", "controller.omega": "ekf.omega_est", "ekf.omega_meas": "spin.omega_out"}
    diagram = Diagram([*base.blocks, _Spin(windows)], connections=connections)
    if on_nonfinite == "raise":
        messages = []
        for engine in ("compiled", "python"):
            with pytest.raises(NonFiniteSignalError, match="block .ekf., signal .<state>., run\\(s\\) 1,") as info:
                simulate(diagram, 10.0, DT, batch=N_RUNS, seed=SEED, engine=engine, on_nonfinite="raise")
            messages.append((type(info.value), str(info.value)))
        assert messages[0] == messages[1]
        return
    fast, slow = _both(diagram, N_RUNS, t_final=10.0, on_nonfinite="mark")
    _same(fast, slow)
    assert list(slow.failed) == [False, True, False, True]
    assert {f["block"] for f in slow.failures} == {"ekf"}


# ---- the adapters against the block's Python methods, and the kernel against filterpy ----------------------------


def _inputs(rng, batch, q_true):
    """One sample's inputs: noisy directions of random references, some flagged off, some zero, some NaN-free."""
    sun, mag = rng.normal(size=(batch, 3)), rng.normal(size=(batch, 3)) * 3e4
    sun_body = inertial_to_body(q_true, sun / np.linalg.norm(sun, axis=1, keepdims=True))
    mag_dir = inertial_to_body(q_true, mag / np.linalg.norm(mag, axis=1, keepdims=True))
    u = {
        "sun_body": sun_body + 2e-3 * rng.normal(size=(batch, 3)),
        "mag_dir": mag_dir + 4e-3 * rng.normal(size=(batch, 3)),
        "sun_eci": sun,
        "mag_eci": mag,
        "sun_valid": np.ones((batch, 1)),
        "mag_valid": np.ones((batch, 1)),
        "omega_meas": rng.normal(scale=0.05, size=(batch, 3)),
    }
    u["sun_valid"][1] = u["mag_valid"][2] = 0.0  # flagged off
    u["sun_body"][3] = 0.0  # eclipsed: a zero reading
    u["sun_valid"][4] = u["mag_valid"][4] = 0.0  # nothing at all
    u["mag_dir"][5] = 0.0
    return u


def _prior(rng, batch, q_true, **kwargs):
    """A block and a state ``(B, 48)`` with random priors near the truth, random covariances and windows."""
    block = MEKFEstimator(q0=quat_multiply(q_true, euler321_to_quat(rng.normal(scale=0.05, size=(batch, 3)))), **kwargs)
    x = block.initial_state(batch, None)
    a = rng.normal(size=(batch, 6, 6)) * np.array([3e-3] * 3 + [1e-3] * 3)
    STATE.get(x, "p")[:] = a @ np.swapaxes(a, 1, 2) + np.diag([1e-6] * 3 + [1e-8] * 3)
    STATE.get(x, "bias")[:] = rng.normal(scale=1e-3, size=(batch, 3))
    STATE.get(x, "since_update_s")[:] = rng.uniform(0, 12, (batch, 1))
    STATE.get(x, "nis_sum")[:] = rng.uniform(0, 60, (batch, 1))
    STATE.get(x, "dof_sum")[:] = 2.0 * rng.integers(0, 12, (batch, 1))
    STATE.get(x, "window_s")[:] = rng.choice([0.0, 1.0, 1.95, 2.0], (batch, 1))
    STATE.get(x, "verdict")[:] = rng.integers(0, 2, (batch, 1))
    return block, x


@pytest.mark.parametrize("t, dt", [(0.0, 0.01), (4.0, 0.05), (0.3, 0.003)])
def test_the_block_methods_are_the_per_run_kernels(t, dt):
    rng = np.random.default_rng(8)
    batch = 40
    q_true = Rotation.random(batch, random_state=9).as_quat()
    block, x = _prior(rng, batch, q_true, health_start_s=1.0, health_window_s=2.0)
    u = _inputs(rng, batch, q_true)
    python = block.output(t, x, u, StepContext(None))
    python_next = block.update(t, x, u, dt, StepContext(None, outputs=python))
    settings, work = block.declaration().params.values()
    assert work.shape == WORK_SHAPE
    y = {p.name: np.empty(p.shape) for p in block.outputs}
    x_next = np.empty(STATE.size)
    for b in range(batch):
        rows = [u[p.name][b] for p in block.inputs]
        mekf_output_row(x[b], *rows, settings, work, *y.values())
        read = [y[n] for n in ("q_est", "bias_est", "covariance", "time_since_update", "nis", "nis_dof")]
        mekf_update_row(t, x[b], u["omega_meas"][b], *read, settings, dt, work, x_next)
        for name, row in y.items():
            np.testing.assert_array_equal(row, python[name][b], err_msg=f"{name} run {b}")
        np.testing.assert_array_equal(x_next, python_next[b], err_msg=f"run {b}")
    assert list(python["nis_dof"][:6, 0]) == [4.0, 2.0, 2.0, 2.0, 0.0, 2.0]


def test_the_block_follows_filterpy_step_by_step():
    """One output and update of the batched kernel against one filterpy filter per run (the reference)."""
    rng = np.random.default_rng(10)
    batch = 12
    q_true = Rotation.random(batch, random_state=11).as_quat()
    kernel_block, x = _prior(rng, batch, q_true)
    reference = MEKFEstimator(q0=kernel_block.q0, backend="filterpy")
    u = _inputs(rng, batch, q_true)
    for t in (0.0, 0.1, 0.2):
        outs = [blk.output(t, x, u, StepContext(None)) for blk in (kernel_block, reference)]
        for name in ("q_est", "bias_est", "covariance", "att_sigma", "omega_est"):
            np.testing.assert_allclose(outs[0][name], outs[1][name], rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(outs[0]["nis"], outs[1]["nis"], rtol=1e-9, atol=1e-12)
        for name in ("time_since_update", "nis_dof", "healthy", "observable"):
            np.testing.assert_array_equal(outs[0][name], outs[1][name], err_msg=name)
        nexts = [
            blk.update(t, x, u, 0.1, StepContext(None, outputs=y)) for blk, y in zip((kernel_block, reference), outs)
        ]
        np.testing.assert_allclose(nexts[0], nexts[1], rtol=1e-12, atol=1e-12)
        x = nexts[0]


def test_batched_functions_are_the_kernel_and_match_filterpy():
    rng = np.random.default_rng(12)
    batch = 8
    q_true = Rotation.random(batch, random_state=13).as_quat()
    _, x = _prior(rng, batch, q_true)
    q, bias, p = (STATE.get(x, n).copy() for n in ("q", "bias", "p"))
    u = _inputs(rng, batch, q_true)
    ref = u["sun_eci"] / np.linalg.norm(u["sun_eci"], axis=1, keepdims=True)
    valid = np.arange(batch) % 3 != 1
    q1, b1, p1, nis = batched_update_with_nis(q, bias, p, u["sun_body"], ref, 2e-3, valid)
    q2, b2, p2 = batched_propagate(q1, b1, p1, u["omega_meas"], 0.1, 1.6e-4, 1e-6)
    for b in range(batch):
        kf = FilterpyMEKF(q[b], bias[b], p[b])
        if valid[b]:
            kf.update(u["sun_body"][b], ref[b], 2e-3)
            assert nis[b] == pytest.approx(kf.nis, rel=1e-9)
        else:
            assert nis[b] == 0.0 and np.array_equal(q1[b], q[b]) and np.array_equal(p1[b], p[b])
        np.testing.assert_allclose(q1[b], kf.q, atol=1e-13)
        np.testing.assert_allclose(p1[b], kf.covariance, atol=1e-14)
        kf.propagate(u["omega_meas"][b], 0.1, 1.6e-4, 1e-6)
        np.testing.assert_allclose(q2[b], kf.q, atol=1e-13)
        np.testing.assert_allclose(b2[b], kf.bias, atol=1e-15)
        np.testing.assert_allclose(p2[b], kf.covariance, atol=1e-14)
    np.testing.assert_array_equal(p1, np.swapaxes(p1, 1, 2))  # the Joseph form's lower triangle, mirrored
    assert np.all(np.linalg.eigvalsh(p2) > 0)
    shared = batched_update_with_nis(q, bias, p, u["sun_body"], ref[:1], 2e-3, valid)  # one reference for all runs
    expected = batched_update_with_nis(q, bias, p, u["sun_body"], np.repeat(ref[:1], batch, 0), 2e-3, valid)
    for got, want in zip(shared, expected):
        np.testing.assert_array_equal(got, want)


def test_chi_square_tail_matches_scipy_and_the_quantile_test():
    for dof in (2.0, 4.0, 10.0, 40.0, 400.0, 4000.0):
        x = stats.chi2.ppf(np.array([1e-12, 1e-3, 0.1, 0.5, 0.9, 1 - 1e-4, 1 - 1e-10]), dof)
        got = np.array([chi2_log_sf(v, dof) for v in x])
        # the log's absolute error is the tail's relative error: about 1e-16 per degree of freedom (lgamma's)
        np.testing.assert_allclose(got, stats.chi2.logsf(x, dof), rtol=0, atol=2e-15 * dof, err_msg=f"dof {dof}")
    assert chi2_log_sf(0.0, 4.0) == 0.0 and chi2_log_sf(np.nan, 4.0) == -np.inf and chi2_log_sf(np.inf, 4.0) == -np.inf
    assert chi2_log_sf(1e6, 2.0) == pytest.approx(-5e5)  # no underflow far out in the tail
    # the block's verdict, log P(χ² > total / margin) >= log(false alarm), is the quantile test
    rng = np.random.default_rng(14)
    margin, false_alarm = 2.0, 1e-4
    for _ in range(400):
        dof = 2.0 * rng.integers(1, 300)
        bound = margin * stats.chi2.ppf(1.0 - false_alarm, dof)
        total = bound * rng.choice([rng.uniform(0.0, 0.999), rng.uniform(1.001, 3.0)])
        assert (chi2_log_sf(total / margin, dof) >= np.log(false_alarm)) == (total <= bound)


_NO_JIT_SCRIPT = """
import sys
import numpy as np
from scipy.spatial.transform import Rotation
sys.path.insert(0, {tests!r})
from test_compiled_mekf import _inputs, _prior
from adcs_toolbox.sim.block import StepContext

rng = np.random.default_rng(8)
q_true = Rotation.random(8, random_state=9).as_quat()
block, x = _prior(rng, 8, q_true, health_window_s=0.2)
u = _inputs(rng, 8, q_true)
out = {{}}
for k in range(4):
    y = block.output(0.1 * k, x, u, StepContext(None))
    x = block.update(0.1 * k, x, u, 0.1, StepContext(None, outputs=y))
    out.update({{f"{{k}}|{{name}}": v for name, v in y.items()}})
out["x"] = x
np.savez(sys.argv[1], **out)
"""


def test_kernels_run_the_same_source_without_jit(tmp_path):
    """``NUMBA_DISABLE_JIT=1`` runs the kernels as Python: the same numbers as compiled."""
    results = {}
    script = _NO_JIT_SCRIPT.format(tests=os.path.dirname(__file__))
    for jit in ("0", "1"):
        path = tmp_path / f"jit{jit}.npz"
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        subprocess.run([sys.executable, "-c", script, str(path)], check=True, env=env, timeout=300)
        results[jit] = dict(np.load(path))
    assert results["0"].keys() == results["1"].keys() and "3|q_est" in results["0"]
    for key, value in results["0"].items():
        np.testing.assert_array_equal(value, results["1"][key], err_msg=key)
