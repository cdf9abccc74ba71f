"""Quaternion PID block and gains."""

import json

import numpy as np
import pytest

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import attitude_angle, euler321_to_quat
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.experiments import Scenario, run_pd_loop
from adcs_toolbox.sim import Diagram, simulate


def test_pd_loop_reaches_desired_attitude_within_limit():
    sc = Scenario()
    res = run_pd_loop(sc)
    q, w, m = res.signals["q"][0], res.signals["omega"][0], res.signals["torque"][0]
    assert np.rad2deg(attitude_angle(q[-1], sc.q_cmd)) < 1e-3
    assert np.abs(w[-1]).max() < 1e-5
    assert np.abs(m).max() <= sc.torque_max_nm + 1e-15
    assert np.isclose(np.abs(m).max(), sc.torque_max_nm)  # the Table 2 case saturates


def test_torque_opposes_error():
    gains = PIDGains(kp=1.0, kd=0.0)
    ctrl = QuaternionPID(gains, [0, 0, 0, 1], 10.0)
    q = euler321_to_quat([0.1, -0.2, 0.3])[None]
    y = ctrl.output(0.0, np.zeros((1, 6)), {"q": q, "omega": np.zeros((1, 3))})
    assert np.all(np.sign(y["torque"]) == -np.sign(q[:, :3]))
    y2 = ctrl.output(0.0, np.zeros((1, 6)), {"q": -q, "omega": np.zeros((1, 3))})
    np.testing.assert_allclose(y2["torque"], y["torque"])  # same attitude, same torque


def test_integral_gain_removes_constant_disturbance_offset():
    sc = Scenario()
    disturbance = np.array([0.0, 0.0, 0.01])
    from adcs_toolbox.dynamics import RigidBody
    from adcs_toolbox.sim import Constant

    def final_error(gains):
        plant = RigidBody(sc.inertia_kgm2, sc.q0, sc.omega0_radps)
        ctrl = QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)
        d = Diagram([plant, ctrl, Constant("dist", "disturbance", disturbance)])
        res = simulate(d, 60.0, 0.01)
        return attitude_angle(res.signals["q"][0, -1], sc.q_cmd)

    pd = PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9)
    pid = PIDGains(pd.kp, pd.kd, kq=0.3 * pd.kp)
    # PD leaves the static offset q_e = M_d / K_p, i.e. angle 2 M_d / K_p
    assert final_error(pd) == pytest.approx(2 * 0.01 / pd.kp[2], rel=0.02)
    assert final_error(pid) < 1e-2 * final_error(pd)


def test_anti_windup_freezes_integrator_when_saturated():
    gains = PIDGains(kp=1.0, kd=0.0, kq=1.0)
    ctrl = QuaternionPID(gains, [0, 0, 0, 1], 0.01)
    q = euler321_to_quat([0.5, 0.0, 0.0])[None]
    x = ctrl.update(0.0, np.zeros((1, 6)), {"q": q, "omega": np.zeros((1, 3))}, 0.1)
    assert x[0, 0] == 0.0  # saturated and pushing further: frozen
    ctrl_free = QuaternionPID(gains, [0, 0, 0, 1], 100.0)
    x = ctrl_free.update(0.0, np.zeros((1, 6)), {"q": q, "omega": np.zeros((1, 3))}, 0.1)
    assert x[0, 0] == pytest.approx(0.1 * q[0, 0])


def test_gains_round_trip_and_bad_files(tmp_path):
    g = PIDGains(kp=[1, 2, 3], kd=0.5, kq=[0, 0.1, 0])
    path = g.save(tmp_path / "gains.json")
    assert PIDGains.load(path) == g
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValidationError, match="Cannot read"):
        PIDGains.load(tmp_path / "bad.json")
    doc = json.loads(path.read_text())
    doc["version"] = 99
    (tmp_path / "new.json").write_text(json.dumps(doc))
    with pytest.raises(ValidationError, match="version 99"):
        PIDGains.load(tmp_path / "new.json")
    (tmp_path / "other.json").write_text(json.dumps({"kp": 1}))
    with pytest.raises(ValidationError, match="Not a PID gains"):
        PIDGains.load(tmp_path / "other.json")


@pytest.mark.parametrize(
    "kwargs, match",
    [({"kp": -1.0, "kd": 1.0}, "`kp`"), ({"kp": 1.0, "kd": [1, 2]}, "`kd`"), ({"kp": 1.0, "kd": np.nan}, "`kd`")],
)
def test_bad_gains(kwargs, match):
    with pytest.raises(ValidationError, match=match):
        PIDGains(**kwargs)


def test_bad_torque_limit():
    with pytest.raises(ValidationError, match="`torque_max`"):
        QuaternionPID(PIDGains(1.0, 1.0), [0, 0, 0, 1], 0.0)


def test_batched_loop_equals_single_runs():
    sc = Scenario()
    rng = np.random.default_rng(5)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-15, 15, size=(5, 3))))
    from adcs_toolbox.dynamics import RigidBody

    gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9)
    batch = simulate(
        Diagram([RigidBody(sc.inertia_kgm2, q0, sc.omega0_radps), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)]),
        5.0,
        0.01,
        batch=5,
    )
    for i in (0, 3):
        single = simulate(
            Diagram(
                [RigidBody(sc.inertia_kgm2, q0[i], sc.omega0_radps), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)]
            ),
            5.0,
            0.01,
        )
        np.testing.assert_allclose(batch.signals["q"][i], single.signals["q"][0], atol=1e-14)
