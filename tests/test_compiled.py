"""Compiled kernels against the numpy reference they replace, block by block and in a whole study."""

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from adcs_toolbox.actuators import PWPFModulator, Thrusters
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core import compiled
from adcs_toolbox.core.compiled import compiled_kernels
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.estimation import TriadEstimator
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.experiments.montecarlo_job import paper_study
from adcs_toolbox.sensors import Magnetometer, RateGyro, SunSensor
from adcs_toolbox.sim import Diagram, simulate
from adcs_toolbox.sim.blocks import Constant

pytestmark = pytest.mark.skipif(not compiled.available(), reason="numba not installed")

B = 64
RNG = np.random.default_rng(7)


def both(call):
    """``call()`` with compiled kernels on, then with the numpy reference."""
    with compiled_kernels(True):
        fast = call()
    with compiled_kernels(False):
        reference = call()
    return fast, reference


def assert_same(fast, reference, atol=1e-13):
    if isinstance(reference, dict):
        assert fast.keys() == reference.keys()
        for key in reference:
            assert_same(fast[key], reference[key], atol)
        return
    if isinstance(reference, tuple):
        for f, r in zip(fast, reference, strict=True):
            assert_same(f, r, atol)
        return
    fast, reference = np.asarray(fast), np.asarray(reference)
    assert fast.shape == reference.shape
    np.testing.assert_allclose(fast, reference, rtol=0, atol=atol)
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(reference))


def quaternions(n=B, seed=3):
    return Rotation.random(n, random_state=seed).as_quat()


def shared(v, n=B):
    return np.broadcast_to(np.asarray(v, float), (n, len(v)))


def test_switch_refuses_non_bool_and_restores():
    before = compiled.enabled()
    with pytest.raises(ValidationError, match="flag"):
        compiled.set_enabled("yes")
    with compiled_kernels(not before):
        assert compiled.enabled() is (not before)
    assert compiled.enabled() is before


def test_triad_block_matches_numpy_and_scipy():
    q = quaternions()
    sun, field = np.array([0.3, -0.8, 0.52]), np.array([1.2e4, 2.5e4, -3.1e4])
    body_sun = Rotation.from_quat(q).inv().apply(sun / np.linalg.norm(sun))
    body_field = Rotation.from_quat(q).inv().apply(field)
    held = np.tile([0.0, 0.0, 0.0, 1.0], (B, 1))
    valid = np.ones((B, 1))
    valid[5] = 0.0  # a dropped sun sample: the held estimate
    body_field[7] = body_sun[7]  # parallel pair: no attitude
    body_sun[9] = np.nan  # a bad sample
    u = {
        "sun_body": body_sun,
        "mag_dir": body_field / np.linalg.norm(body_field, axis=1)[:, None],
        "sun_eci": shared(sun / np.linalg.norm(sun)),
        "mag_eci": shared(field),
        "sun_valid": valid,
        "mag_valid": shared([1.0]),
    }
    block = TriadEstimator()
    fast, reference = both(lambda: block.output(0.0, held, u))
    assert_same(fast, reference)
    good = fast["att_valid"][:, 0] == 1.0
    assert not good[[5, 7, 9]].any() and good.sum() == B - 3
    angle = Rotation.from_quat(fast["q_est"][good]).inv() * Rotation.from_quat(q[good])
    assert np.max(angle.magnitude()) < 1e-12
    per_run = dict(u, sun_eci=np.array(u["sun_eci"]), mag_eci=np.array(u["mag_eci"]))  # not shared
    assert_same(*both(lambda: block.output(0.0, held, per_run)))


@pytest.mark.parametrize(
    "sensor",
    [
        SunSensor(),
        SunSensor(fov_half_angle_deg=60.0, dropout_probability=0.2),
        Magnetometer(),
        Magnetometer(bias_nT=(50.0, 0.0, -20.0), dropout_probability=0.3),
        RateGyro(bias_std_radps=1e-3),
    ],
    ids=lambda s: repr(s),
)
def test_sensors_match_numpy(sensor):
    q = quaternions()
    u = {
        "q": q,
        "sun_eci": shared([0.6, 0.8, 0.0]),
        "eclipse": shared([0.0]),
        "mag_eci": shared([2e4, -1e4, 3e4]),
        "omega": RNG.normal(size=(B, 3)) * 0.01,
    }

    def run():
        rng = BatchGenerator(5, sensor.name, range(B))
        x = sensor.initial_state(B, rng)
        out = [sensor.output(0.01 * k, x, u, rng) for k in range(3)]
        return {f"{k}{i}": v for i, o in enumerate(out) for k, v in o.items()}

    assert_same(*both(run), atol=1e-9)  # nT-sized fields: 1e-9 nT


def test_rigid_body_step_matches_numpy_and_conserves_momentum():
    inertia = np.diag([10.0, 14.0, 8.0]) + np.array([[0, 0.4, -0.2], [0.4, 0, 0.3], [-0.2, 0.3, 0]])
    moments = np.column_stack((RNG.uniform(8, 12, B), RNG.uniform(8, 12, B), RNG.uniform(8, 12, B)))
    omega0 = RNG.normal(size=(B, 3)) * 0.2
    for body in (
        RigidBody(inertia, quaternions(), omega0),
        RigidBody(moments, quaternions(), omega0),
        RigidBody(moments[:, :, None] * np.eye(3) + 0.1, quaternions(), omega0),
    ):
        torque = RNG.normal(size=(B, 3)) * 0.1
        driven = Diagram([body, Constant("torquer", "torque", torque, shape=(3,))])
        fast, reference = both(lambda: simulate(driven, 2.0, 0.01, batch=B).signals)
        assert_same(fast["plant.q"], reference["plant.q"], atol=1e-12)
        assert_same(fast["plant.omega"], reference["plant.omega"], atol=1e-12)
        free = Diagram([body, Constant("torquer", "torque", np.zeros(3))])
        fast = simulate(free, 2.0, 0.01, batch=B).signals
        h = (
            Rotation.from_quat(fast["plant.q"].reshape(-1, 4))
            .apply(body.angular_momentum(fast["plant.omega"]).reshape(-1, 3))
            .reshape(B, -1, 3)
        )
        # inertial angular momentum kept by RK4 at 0.01 s
        np.testing.assert_allclose(h, np.broadcast_to(h[:, :1], h.shape), rtol=0, atol=1e-8)


def test_pid_with_saturation_and_anti_windup_matches_numpy():
    gains = PIDGains(kp=[2.0, 3.0, 1.5], kd=[4.0, 4.0, 3.0], kq=[0.2, 0.3, 0.1], kw=[0.05, 0.0, 0.02])
    for q_cmd in ([0.0, 0.0, 0.0, 1.0], quaternions()):
        block = QuaternionPID(gains, q_cmd, 0.3)
        x = RNG.normal(size=(B, 6))
        u = {"q": quaternions(seed=4), "omega": RNG.normal(size=(B, 3))}
        u["q"][3] *= -1.0  # the other hemisphere: shorter rotation
        assert_same(*both(lambda: (block.output(0.0, x, u), block.update(0.0, x, u, 0.01))))
        fast = both(lambda: block.output(0.0, x, u))[0]
        assert np.abs(fast["torque"]).max() == pytest.approx(0.3)


def test_pwpf_and_thrusters_match_numpy_over_a_pulse_train():
    pwpf, thrusters = (
        PWPFModulator(0.3),
        Thrusters(0.3, min_on_time_s=0.03, stuck_off=np.tile([False, True, False], (B, 1))),
    )
    command = RNG.uniform(-0.4, 0.4, size=(B, 3))

    def run():
        xp, xt, seen = np.zeros((B, 6)), np.zeros((B, 6)), []
        for k in range(200):
            yp = pwpf.output(0.0, xp, {})
            yt = thrusters.output(0.0, xt, yp)
            xp = pwpf.update(0.0, xp, {"torque_cmd": command}, 0.01, y=yp)
            xt = thrusters.update(0.0, xt, yp, 0.01, y=yt)
            seen.append(yt["torque"])
        return np.stack(seen), xp, xt

    fast, reference = both(run)
    assert_same(fast, reference)
    assert np.all(fast[0][:, :, 1] == 0.0) and np.any(fast[0][:, :, 0] != 0.0)  # stuck axis silent, others fire


@pytest.fixture(scope="module")
def modulated_study():
    sc = Scenario(t_final_s=2.0)
    return paper_study("PID", sc, PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9), modulator=True)


def test_whole_study_with_pwpf_matches_numpy(modulated_study):
    fast, reference = both(lambda: modulated_study.run(8, chunk_size=8, progress=False).table)
    columns = ["final_phi_deg", "final_theta_deg", "final_psi_deg", "fuel_Nms"]
    np.testing.assert_allclose(fast[columns], reference[columns], rtol=0, atol=1e-9)


def test_compiled_study_identical_whatever_the_chunks(modulated_study):
    with compiled_kernels(True):
        whole = modulated_study.run(9, chunk_size=9, progress=False).table
        pd.testing.assert_frame_equal(
            modulated_study.run(9, chunk_size=4, progress=False).table, whole, check_exact=True
        )


def test_workers_run_the_callers_kernels(modulated_study):
    with compiled_kernels(False):
        reference = modulated_study.run(6, chunk_size=6, progress=False).table
        pooled = modulated_study.run(6, chunk_size=3, backend="dask", workers=2, progress=False).table
    pd.testing.assert_frame_equal(
        pooled, reference, check_exact=True
    )  # bit-identical: the workers used the numpy path too


@pytest.mark.parametrize("value, expected", [("0", False), ("off", False), ("False", False), ("1", True), ("", True)])
def test_environment_variable_selects_the_path(value, expected):
    code = "from adcs_toolbox.core import compiled; print(compiled.enabled())"
    env = {**os.environ, "ADCS_TOOLBOX_COMPILED": value}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.strip() == str(expected)
