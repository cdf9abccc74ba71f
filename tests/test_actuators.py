"""PWPF modulator against its closed-form static characteristic; thrusters."""

import numpy as np
import pytest

from adcs_toolbox.actuators import PWPFModulator, PWPFParameters, Thrusters, static_characteristic
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim import Constant, Diagram, simulate

PARAMS = PWPFParameters()
LEVELS = np.array([0.15, 0.3, 0.5, 0.7, 0.9])


@pytest.fixture(scope="module")
def pulse_trains():
    commands = np.zeros((LEVELS.size, 3))
    commands[:, 0] = LEVELS
    res = simulate(
        Diagram([Constant("cmd", "torque_cmd", commands), PWPFModulator(1.0)]),
        60.0,
        0.001,
        batch=LEVELS.size,
        log=["thruster_cmd"],
    )
    return res.signals["thruster_cmd"][:, 20_000:, 0]  # after 20 s of transient


def test_duty_cycle_and_frequency_match_closed_form(pulse_trains):
    theory = static_characteristic(PARAMS, LEVELS)
    duty = pulse_trains.mean(axis=1)
    np.testing.assert_allclose(duty, theory["duty_cycle"], rtol=0.02)
    rises = (np.diff(pulse_trains, axis=1) > 0).sum(axis=1) / 40.0
    np.testing.assert_allclose(rises, theory["frequency_hz"], rtol=0.03)


def test_constant_command_gives_a_regular_pulse_train(pulse_trains):
    train = pulse_trains[2]
    assert set(np.unique(train)) == {0.0, 1.0}
    edges = np.flatnonzero(np.diff(train) > 0)
    widths = np.diff(edges)
    assert widths.std() <= 1.0  # periodic to one sample


def test_minimum_pulse_width_and_dead_zone():
    r = PARAMS.dead_zone * np.array([0.98, 1.02])
    commands = np.zeros((2, 3))
    commands[:, 0] = r
    res = simulate(
        Diagram([Constant("cmd", "torque_cmd", commands), PWPFModulator(1.0)]),
        30.0,
        0.0005,
        batch=2,
        log=["thruster_cmd"],
    )
    u = res.signals["thruster_cmd"][:, :, 0]
    assert np.all(u[0] == 0)  # below the dead zone: never fires
    on = np.flatnonzero(np.diff(u[1]) > 0)
    off = np.flatnonzero(np.diff(u[1]) < 0)
    width = (off[off > on[0]][0] - on[0]) * 0.0005
    expected = static_characteristic(PARAMS, r[1])["t_on_s"]
    assert width == pytest.approx(float(expected), rel=0.02)
    assert PARAMS.minimum_pulse_s == pytest.approx(-0.85 * np.log(1 - 0.3 / 4.5))
    assert float(expected) == pytest.approx(PARAMS.minimum_pulse_s, rel=0.05)


def test_negative_commands_fire_negative_pulses():
    res = simulate(
        Diagram([Constant("cmd", "torque_cmd", [-0.5, 0.0, 0.5]), PWPFModulator(1.0)]),
        10.0,
        0.001,
        log=["thruster_cmd"],
    )
    u = res.signals["thruster_cmd"][0]
    assert set(np.unique(u[:, 0])) == {-1.0, 0.0} and np.all(u[:, 1] == 0) and set(np.unique(u[:, 2])) == {0.0, 1.0}


@pytest.mark.parametrize(
    "kwargs, match", [({"u_on": 0.3, "u_off": 0.3}, "`u_off`"), ({"t_m_s": 0.0}, "`t_m_s`"), ({"k_m": -1.0}, "`k_m`")]
)
def test_bad_pwpf_parameters(kwargs, match):
    with pytest.raises(ValidationError, match=match):
        PWPFParameters(**kwargs)


def test_thrusters_minimum_on_time_and_failure():
    pulse = np.zeros(3)
    cmd = Constant("cmd", "thruster_cmd", np.array([[1.0, -1.0, 1.0]]))
    res = simulate(Diagram([cmd, Thrusters(0.3, stuck_off=[False, False, True])]), 0.1, 0.01)
    torque = res.signals["torque"][0]
    np.testing.assert_allclose(torque[:, :2], np.tile([0.3, -0.3], (11, 1)))
    assert np.all(torque[:, 2] == 0)

    class Blip(Constant):
        def output(self, t, x, u):
            value = np.array([[1.0, 0.0, 0.0]]) if t < 0.015 else np.zeros((1, 3))
            return {"thruster_cmd": np.broadcast_to(value, (x.shape[0], 3))}

    res = simulate(Diagram([Blip("cmd", "thruster_cmd", pulse), Thrusters(0.3, min_on_time_s=0.05)]), 0.2, 0.01)
    on = res.signals["torque"][0, :, 0] > 0
    assert on.sum() == 5  # a 2-sample command lasts the 0.05 s minimum
