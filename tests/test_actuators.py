"""PWPF modulator and thrusters against the textbook reference and the PWPF's closed-form static characteristic."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from reference import pwpf as ref

from adcs_toolbox.actuators import PWPFModulator, PWPFParameters, Thrusters, static_characteristic
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim import Constant, Diagram, StepContext, simulate

PARAMS = PWPFParameters()
LEVELS = np.array([0.15, 0.3, 0.5, 0.7, 0.9])
RNG = np.random.default_rng(17)
B = 32


def context(batch):
    return StepContext(BatchGenerator(0, "actuator", range(batch)))


def run_blocks(pwpf, thrusters, command, n_steps, dt=0.01):
    """Drive the two blocks by hand on the 0.2 protocol; the trigger outputs, torques and final states."""
    batch = command.shape[0]
    xp, xt = pwpf.initial_state(batch, None), thrusters.initial_state(batch, None)
    ctx_p, ctx_t = context(batch), context(batch)
    cmds, torques = [], []
    for k in range(n_steps):
        ctx_p.outputs = pwpf.output(k * dt, xp, {"torque_cmd": command}, ctx_p)
        ctx_t.outputs = thrusters.output(k * dt, xt, ctx_p.outputs, ctx_t)
        xp = pwpf.update(k * dt, xp, {"torque_cmd": command}, dt, ctx_p)
        xt = thrusters.update(k * dt, xt, ctx_p.outputs, dt, ctx_t)
        cmds.append(ctx_p.outputs["thruster_cmd"])
        torques.append(ctx_t.outputs["torque"])
    return np.stack(cmds, axis=1), np.stack(torques, axis=1), xp, xt


def test_pwpf_block_matches_the_printed_filter_and_trigger():
    level = 0.3
    command = RNG.uniform(-0.45, 0.45, size=(B, 3))
    cmds, _, xp, _ = run_blocks(PWPFModulator(level), Thrusters(level), command, 400)
    p = PARAMS
    for b in range(B):
        for i in range(3):
            expected = ref.modulate(np.full(400, command[b, i] / level), p.k_m, p.t_m_s, p.u_on, p.u_off, 0.01)
            np.testing.assert_array_equal(cmds[b, :, i], expected)
    assert np.any(cmds != 0.0) and np.any(cmds == 0.0)
    np.testing.assert_array_equal(PWPFModulator(level).state.get(xp, "trigger"), cmds[:, -1])


def test_thrusters_block_matches_the_printed_pair():
    stuck = np.tile([False, True, False], (B, 1))
    pwpf, thrusters = PWPFModulator(0.3), Thrusters(0.3, min_on_time_s=0.03, stuck_off=stuck)
    cmds, torques, _, xt = run_blocks(pwpf, thrusters, RNG.uniform(-0.4, 0.4, size=(B, 3)), 300)
    for b in range(B):
        for i in range(3):
            firing = on_s = 0.0
            for k in range(300):  # the block counts an ON time within 1e-12 s of the minimum as reaching it
                torque, firing, on_s = ref.thrusters(
                    cmds[b, k, i], firing, on_s, 0.03 - 1e-12, 0.3, bool(stuck[b, i]), 0.01
                )
                assert torques[b, k, i] == torque
            assert thrusters.state.get(xt, "firing")[b, i] == firing
            assert thrusters.state.get(xt, "on_time")[b, i] == pytest.approx(on_s, abs=1e-12)
    assert np.all(torques[:, :, 1] == 0.0) and np.any(torques[:, :, 0] != 0.0)  # stuck axis silent, others fire


def test_a_run_is_bit_identical_whatever_its_batch():
    command = RNG.uniform(-0.4, 0.4, size=(6, 3))
    whole = run_blocks(PWPFModulator(0.3), Thrusters(0.3, min_on_time_s=0.03), command, 200)
    alone = run_blocks(PWPFModulator(0.3), Thrusters(0.3, min_on_time_s=0.03), command[4:5], 200)
    for w, a in zip(whole, alone, strict=True):
        np.testing.assert_array_equal(w[4:5], a)


def test_same_source_runs_as_plain_python():
    script = textwrap.dedent(
        """
        import sys
        import numpy as np
        from adcs_toolbox.actuators import PWPFModulator, Thrusters
        from adcs_toolbox.sim import Constant, Diagram, simulate
        d = Diagram([Constant("cmd", "torque_cmd", [0.1, -0.2, 0.25]), PWPFModulator(0.3), Thrusters(0.3)])
        np.save(sys.argv[1], simulate(d, 2.0, 0.01, log=["torque"]).signals["torque"])
        """
    )
    out = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"actuators_nojit_{os.getpid()}.npy")
    subprocess.run(
        [sys.executable, "-W", "ignore", "-c", script, out], check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"}
    )
    python = np.load(out)
    os.remove(out)
    d = Diagram([Constant("cmd", "torque_cmd", [0.1, -0.2, 0.25]), PWPFModulator(0.3), Thrusters(0.3)])
    torque = simulate(d, 2.0, 0.01, log=["torque"]).signals["torque"]
    np.testing.assert_array_equal(python, torque)
    assert np.any(torque != 0.0)


def test_static_characteristic_is_the_printed_closed_form():
    p = PARAMS
    r = np.linspace(p.dead_zone * 1.001, p.saturation * 0.999, 50)
    theory = static_characteristic(p, -r)  # odd: the sign is ignored
    t_on = np.array([ref.on_time(v, p.k_m, p.t_m_s, p.u_on, p.u_off) for v in r])
    t_off = np.array([ref.off_time(v, p.k_m, p.t_m_s, p.u_on, p.u_off) for v in r])
    np.testing.assert_allclose(theory["t_on_s"], t_on, rtol=1e-12)
    np.testing.assert_allclose(theory["t_off_s"], t_off, rtol=1e-12)
    np.testing.assert_allclose(theory["duty_cycle"], t_on / (t_on + t_off), rtol=1e-12)
    np.testing.assert_allclose(theory["frequency_hz"], 1 / (t_on + t_off), rtol=1e-12)
    assert np.all(np.diff(theory["duty_cycle"]) > 0)  # the duty cycle grows with the input
    edges = static_characteristic(p, [0.5 * p.dead_zone, 2 * p.saturation])
    np.testing.assert_array_equal(edges["duty_cycle"], [0.0, 1.0])
    np.testing.assert_array_equal(edges["frequency_hz"], [0.0, 0.0])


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
        def output(self, t, x, u, ctx):
            value = np.array([[1.0, 0.0, 0.0]]) if t < 0.015 else np.zeros((1, 3))
            return {"thruster_cmd": np.broadcast_to(value, (x.shape[0], 3))}

    res = simulate(Diagram([Blip("cmd", "thruster_cmd", pulse), Thrusters(0.3, min_on_time_s=0.05)]), 0.2, 0.01)
    on = res.signals["torque"][0, :, 0] > 0
    assert on.sum() == 5  # a 2-sample command lasts the 0.05 s minimum
