"""The compiled engine against the Python loop: same bits, same failures, same notes.

Every test here runs one diagram structure (rigid body + quaternion PID, every signal
logged), so the generated loop compiles once (and numba caches it on disk).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core._kernels import kernel
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.errors import NonFiniteSignalError, StepSizeWarning, ValidationError
from adcs_toolbox.sim import Block, Constant, Diagram, Port, StateLayout, compiled, simulate
from adcs_toolbox.sim.block import CompiledStep, Draw

INERTIA = np.array([10.0, 12.0, 8.0])
PD = PIDGains.from_natural_frequency(INERTIA, 0.6, 0.8)


def _loop(batch: int, *, integral: bool = False, sample_time: float | None = None, omega_scale: float = 1.0):
    """The PD (or PID) loop with per-run initial conditions, gains and commands when ``batch`` > 1."""
    rng = np.random.default_rng(batch)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-40, 40, (batch, 3))))
    omega0 = rng.uniform(-0.05, 0.05, (batch, 3)) * omega_scale
    q_cmd = euler321_to_quat(np.deg2rad(rng.uniform(-10, 10, (batch, 3))))
    gains = [
        PIDGains(PD.kp * s, PD.kd * s, PD.kp * 0.05 * integral, PD.kd * 0.02 * integral)
        for s in rng.uniform(0.5, 2.0, batch)
    ]
    pid = QuaternionPID(gains if batch > 1 else gains[0], q_cmd, 0.3, sample_time=sample_time)
    return Diagram([RigidBody(INERTIA, q0, omega0), pid])


def _both(diagram, batch, **options):
    fast = simulate(diagram, 6.0, 0.01, batch=batch, engine="compiled", **options)
    slow = simulate(diagram, 6.0, 0.01, batch=batch, engine="python", **options)
    return fast, slow


def _same(fast, slow) -> None:
    assert fast.engine == "compiled" and slow.engine.startswith("python")
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key], err_msg=key)  # to the bit, NaN = NaN
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures
    assert fast.notes == slow.notes


@pytest.mark.parametrize("batch", [1, 7])
def test_pd_loop_bit_identical(batch):
    _same(*_both(_loop(batch), batch))


def test_pid_with_integrators_sample_time_substeps_decimation():
    _same(*_both(_loop(7, integral=True, sample_time=0.05), 7, substeps=3, log_every=5))


def test_run_does_not_depend_on_its_batch():
    whole = simulate(_loop(7), 6.0, 0.01, batch=7, engine="compiled")
    rng = np.random.default_rng(7)  # rebuild run 4 alone from the same draws
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-40, 40, (7, 3))))[4:5]
    omega0 = rng.uniform(-0.05, 0.05, (7, 3))[4:5]
    q_cmd = euler321_to_quat(np.deg2rad(rng.uniform(-10, 10, (7, 3))))[4:5]
    s = rng.uniform(0.5, 2.0, 7)[4]
    pid = QuaternionPID(PIDGains(PD.kp * s, PD.kd * s), q_cmd, 0.3)
    alone = simulate(Diagram([RigidBody(INERTIA, q0, omega0), pid]), 6.0, 0.01, engine="compiled")
    for key in alone.signals:
        np.testing.assert_array_equal(whole.signals[key][4:5], alone.signals[key])


def test_parameter_sweep_reuses_the_compiled_loop():
    simulate(_loop(1), 1.0, 0.01, engine="compiled")  # compiled: "auto" then runs it (estimated cheapest)
    before = compiled.compile_stats()
    for scale in (0.5, 1.5, 3.0):  # new blocks, new values, one structure
        pid = QuaternionPID(PIDGains(PD.kp * scale, PD.kd), [0, 0, 0, 1.0], 0.1 * scale)
        assert simulate(Diagram([RigidBody(INERTIA * scale), pid]), 1.0, 0.01).engine == "compiled"
    after = compiled.compile_stats()
    assert after["compiled"] == before["compiled"] and after["reused"] == before["reused"] + 3


class _Scale(Block):
    """A user's block without a compiled step."""

    inputs = (Port("torque", (3,)),)
    outputs = (Port("scaled", (3,)),)

    def output(self, t, x, u, ctx):
        return {"scaled": 2.0 * u["torque"]}


def test_a_block_without_kernels_keeps_the_python_loop_and_is_named():
    diagram = Diagram([*_loop(1).blocks, _Scale("doubler")])
    result = simulate(diagram, 1.0, 0.01)
    assert result.engine.startswith("python") and "'doubler' (_Scale)" in result.engine
    with pytest.raises(ValidationError, match="doubler"):
        simulate(diagram, 1.0, 0.01, engine="compiled")


def test_non_finite_runs_marked_alike():
    diagram = _loop(4)
    diagram.blocks[0].omega0[2] = 1e200  # run 2 overflows to inf, then NaN
    with pytest.warns(StepSizeWarning):
        fast, slow = _both(diagram, 4, on_nonfinite="mark", log_every=2)
    _same(fast, slow)
    assert list(fast.failed) == [False, False, True, False]


def test_non_finite_raises_alike():
    diagram = _loop(4)
    diagram.blocks[0].omega0[1:3] = 1e200
    errors = []
    for engine in ("compiled", "python"):
        with pytest.warns(StepSizeWarning), pytest.raises(NonFiniteSignalError) as info:
            simulate(diagram, 6.0, 0.01, batch=4, engine=engine)
        errors.append((info.value.block, info.value.signal, info.value.runs, info.value.time))
    assert errors[0] == errors[1] and errors[0][2] == (1, 2)


@kernel
def _jitter_output(t, x, torque, offset, noise, dropped, y):
    for i in range(3):
        y[i] = x[i] + offset + torque[i] + (noise[i] if dropped[0] > 0.2 else 0.0)


@kernel
def _jitter_update(t, x, torque, offset, walk, dt, x_next):
    for i in range(3):
        x_next[i] = x[i] + walk[i]


class _Jitter(Block):
    """A user's noisy block that draws in both methods, with its compiled step (the ``Draw`` contract)."""

    inputs = (Port("offset", (3,), default=(0.1, 0.2, 0.3)),)  # unconnected: the run's result is its draws'
    outputs = (Port("jittered", (3,)),)
    state = StateLayout(walk=3)
    sample_time = 0.03

    def __init__(self, noise: float, walk: float, *, quiet: bool = False) -> None:
        super().__init__("jitter")
        self.noise, self.walk, self.quiet = noise, walk, quiet

    def output(self, t, x, u, ctx):
        noise = np.zeros((1, 3)) if self.quiet else ctx.rng.normal((3,), self.noise)
        dropped = ctx.rng.uniform((1,))
        y = np.empty_like(x)
        for b in range(x.shape[0]):
            _jitter_output(t, x[b], u["offset"][b], 0.5, noise[b % noise.shape[0]], dropped[b], y[b])
        return {"jittered": y}

    def update(self, t, x, u, dt, ctx):
        return x + ctx.rng.normal((3,), self.walk * math.sqrt(dt))

    def compiled(self):
        noise = Draw("output", "constant", (3,)) if self.quiet else Draw("output", "normal", (3,), self.noise)
        return CompiledStep(
            params=(0.5,),
            batched=(False,),
            output=_jitter_output,
            update=_jitter_update,
            draws=(noise, Draw("output", "uniform", (1,)), Draw("update", "normal", (3,), self.walk, sqrt_dt=True)),
        )


@pytest.mark.parametrize("quiet", [False, True])
def test_random_draws_match_the_python_streams(quiet):
    diagram = Diagram([*_loop(5).blocks, _Jitter(0.2, 0.05, quiet=quiet)])
    _same(*_both(diagram, 5, seed=11, log_every=3))
    whole = simulate(diagram, 6.0, 0.01, batch=5, seed=11, runs=range(10, 15), engine="compiled")
    alone = simulate(Diagram([*_loop(1).blocks, _Jitter(0.2, 0.05, quiet=quiet)]), 6.0, 0.01, seed=11, runs=[13])
    np.testing.assert_array_equal(whole.signals["jitter.jittered"][3], alone.signals["jitter.jittered"][0])


def test_progress_bar_counts_runs_and_keeps_the_bits(capsys):
    quiet = simulate(_loop(7), 2.0, 0.01, batch=7, engine="compiled")
    shown = simulate(_loop(7), 2.0, 0.01, batch=7, engine="compiled", progress=True)
    assert "simulate (compiled)" in capsys.readouterr().err
    for key in quiet.signals:
        np.testing.assert_array_equal(shown.signals[key], quiet.signals[key])
    assert shown.compile_seconds == 0.0  # the loop of this structure was ready


@pytest.mark.parametrize("drawn_before", [0, 1, 7])
def test_draw_rounds_are_the_calls_one_by_one(drawn_before):
    """The engine's bulk draws against the same calls made one at a time (shared keys, kinds interleaved)."""
    calls = [("normal", (3,), 0.5), ("uniform", (1,), 1.0), ("normal", (3,), 0.5), ("normal", (2, 2), 2.0)]
    counts = [300, 300, 299, 5]
    one, bulk = BatchGenerator(3, "x", [4, 9, 2]), BatchGenerator(3, "x", [4, 9, 2])
    for rng in (one, bulk) * drawn_before:  # buffers part-used before, of a drawn key and of another
        rng.normal((3,), 0.5), rng.normal((3,), 9.0)
    expected = [[] for _ in calls]
    for r in range(max(counts)):
        for j, (kind, tail, scale) in enumerate(calls):
            if r < counts[j]:
                expected[j].append((one.normal(tail, scale) if kind == "normal" else one.uniform(tail)).copy())
    for want, got in zip(expected, bulk.draw_rounds(calls, counts)):
        np.testing.assert_array_equal(got, np.stack(want))
    for _ in range(40):  # and the streams go on alike
        np.testing.assert_array_equal(bulk.normal((3,), 0.5), one.normal((3,), 0.5))
        np.testing.assert_array_equal(bulk.uniform((1,)), one.uniform((1,)))
        np.testing.assert_array_equal(bulk.normal((3,), 9.0), one.normal((3,), 9.0))


@pytest.mark.parametrize("drawn_before", [0, 3])
def test_a_subset_of_runs_draws_what_each_run_alone_would(drawn_before):
    """``subset`` continues the runs' own streams (buffers part-used included): the rows of the whole batch's draws,
    and the draws of a batch of those runs alone (a run's numbers do not depend on its batch)."""
    calls, counts = [("normal", (3,), 0.5), ("uniform", (1,), 1.0)], [120, 77]
    runs = [4, 9, 2, 7, 11]
    whole, split = BatchGenerator(3, "x", runs), BatchGenerator(3, "x", runs)
    alone = BatchGenerator(3, "x", runs[1:4])
    for rng in (whole, split, alone) * drawn_before:
        rng.normal((3,), 0.5)
    expected = whole.draw_rounds(calls, counts)
    for got, want in zip(split.subset(1, 4).draw_rounds(calls, counts), expected):
        np.testing.assert_array_equal(got, want[:, 1:4])
    for got, want in zip(alone.draw_rounds(calls, counts), expected):
        np.testing.assert_array_equal(got, want[:, 1:4])
    with pytest.raises(ValidationError, match="start < stop"):
        split.subset(3, 3)


@kernel
def _double(t, x, u, gain, y):
    y[0] = 2.0 * u[0] * gain


@kernel
def _triple(t, x, u, gain, y):
    y[0] = 3.0 * u[0] * gain


class _Times(Block):
    """Look-alike user blocks: the same ports and parameters, another kernel (and a scalar input, unwired)."""

    inputs = (Port("u", (), default=(1.5,)),)
    outputs = (Port("y", (1,)),)

    def __init__(self, factor: float, kern) -> None:
        super().__init__("times")
        self.factor, self.kern = factor, kern

    def output(self, t, x, u, ctx):
        return {"y": self.factor * np.asarray(u["u"]).reshape(-1, 1)}

    def compiled(self):
        return CompiledStep(params=(1.0,), batched=(False,), output=self.kern)


def test_look_alike_blocks_do_not_share_a_compiled_loop(tmp_path, monkeypatch):
    monkeypatch.setenv("ADCS_TOOLBOX_ENGINE_CACHE", str(tmp_path))
    for factor, kern in ((2.0, _double), (3.0, _triple)):
        result = simulate(Diagram([*_loop(1).blocks, _Times(factor, kern)]), 0.1, 0.01, engine="compiled")
        np.testing.assert_array_equal(result.signals["times.y"], 1.5 * factor)


def test_compiled_run_leaves_the_blocks_initial_states_alone():
    diagram = _loop(3)
    q0 = diagram.blocks[0].q0.copy()
    first = simulate(diagram, 2.0, 0.01, batch=3, engine="compiled")
    np.testing.assert_array_equal(diagram.blocks[0].q0, q0)
    second = simulate(diagram, 2.0, 0.01, batch=3, engine="compiled")
    np.testing.assert_array_equal(first.signals["plant.q"], second.signals["plant.q"])


@pytest.mark.parametrize(
    ("step", "match"),
    [
        (dict(params=(1.0, 2.0), batched=(False,)), "one bool per parameter"),
        (dict(params=([1.0, 2.0],), batched=(False,)), r"params\[0\]"),
        (dict(params=(1.0,), batched=(True,)), r"params\[0\]"),
        (dict(params=(1.0,), batched=(False,), output=3), "numba kernel"),
        (dict(draws=("normal",)), "Draw entries"),
    ],
)
def test_a_malformed_compiled_step_is_refused_by_name(step, match):
    with pytest.raises((ValidationError, TypeError), match=match):
        CompiledStep(**step)


def test_a_kernel_of_the_wrong_arity_is_refused_naming_the_block():
    class _Wrong(_Times):
        def compiled(self):
            return CompiledStep(params=(), batched=(), output=_double)  # takes 5 arguments, is given 4

    with pytest.raises(ValidationError, match="'times'.*takes 5 arguments.*passes 4"):
        simulate(Diagram([*_loop(1).blocks, _Wrong(2.0, _double)]), 0.1, 0.01)


def test_a_parameter_of_another_type_is_counted_as_a_compilation():
    class _IntGain(_Times):
        def compiled(self):
            return CompiledStep(params=(2,), batched=(False,), output=self.kern)  # an int where _Times has 1.0

    simulate(Diagram([*_loop(1).blocks, _Times(2.0, _double)]), 0.1, 0.01, engine="compiled")
    before = compiled.compile_stats()["specialised"]
    result = simulate(Diagram([*_loop(1).blocks, _IntGain(4.0, _double)]), 0.1, 0.01, engine="compiled")
    assert compiled.compile_stats()["specialised"] == before + 1 and result.compile_seconds > 0
    np.testing.assert_array_equal(result.signals["times.y"], 6.0)  # 2 * 1.5 * 2


def test_draw_rounds_random_plans():
    """Random mixes of kinds, shapes, shared keys, zero counts and part-used buffers: bulk = one by one."""
    pick = np.random.default_rng(7)
    for _ in range(60):
        n = int(pick.integers(1, 5))
        calls = [
            (
                ("normal", "uniform")[pick.integers(2)],
                ((3,), (1,), (2, 2))[pick.integers(3)],
                float(pick.choice([0.5, 2])),
            )
            for _ in range(n)
        ]
        counts = [int(pick.integers(0, 300)) for _ in range(n)]
        one, bulk = BatchGenerator(3, "x", [4, 9]), BatchGenerator(3, "x", [4, 9])
        for rng in (one, bulk) * int(pick.integers(0, 5)):
            rng.normal((3,), 0.5), rng.uniform((1,))
        expected = [[] for _ in calls]
        for r in range(max(counts)):
            for j, (kind, tail, scale) in enumerate(calls):
                if r < counts[j]:
                    expected[j].append((one.normal(tail, scale) if kind == "normal" else one.uniform(tail)).copy())
        for (_, tail, _), want, got in zip(calls, expected, bulk.draw_rounds(calls, counts)):
            np.testing.assert_array_equal(got, np.stack(want) if want else np.empty((0, 2, *tail)))
        np.testing.assert_array_equal(bulk.normal((3,), 0.5), one.normal((3,), 0.5))
        np.testing.assert_array_equal(bulk.uniform((1,)), one.uniform((1,)))


@pytest.mark.parametrize("per_run", [False, True])
def test_constant_sources_compile_and_drive_the_body_as_the_python_loop(per_run):
    """A Constant (one value for all runs, or one per run) runs in the compiled loop: the body
    spinning up about its principal axes under it matches the Python loop to the bit and the
    closed form ω(t) = ω0 + (M / I) t (no gyroscopic term while only one axis spins per run)."""
    batch = 3
    torque = np.eye(3) * 0.02 if per_run else np.array([0.0, 0.0, 0.02])
    gain = np.arange(4.0).reshape(2, 2)  # a 2-D port, logged
    diagram = Diagram(
        [
            RigidBody(INERTIA),
            Constant("source", "torque", torque, shape=(3,), unit="N·m"),
            Constant("k", "g", gain, shape=(2, 2)),
        ],
        connections={"plant.torque": "source.torque"},
    )
    fast = simulate(diagram, 2.0, 0.01, batch=batch, engine="compiled")
    slow = simulate(diagram, 2.0, 0.01, batch=batch, engine="python")
    assert fast.engine == "compiled"
    for name in ("plant.omega", "plant.q", "source.torque", "k.g"):
        np.testing.assert_array_equal(fast.signals[name], slow.signals[name])
    np.testing.assert_array_equal(fast.signals["k.g"][:, -1], np.broadcast_to(gain, (batch, 2, 2)))
    expected = np.broadcast_to(torque, (batch, 3)) / INERTIA * 2.0
    np.testing.assert_allclose(fast.signals["plant.omega"][:, -1], expected, rtol=1e-12, atol=1e-15)


def test_a_constant_subclass_with_its_own_output_stays_in_the_python_loop():
    class Ramp(Constant):
        def output(self, t, x, u, ctx):
            return {"torque": np.full((x.shape[0], 3), 0.01 * t)}

    result = simulate(Diagram([RigidBody(INERTIA), Ramp("ramp", "torque", np.zeros(3))]), 0.1, 0.01)
    assert result.engine.startswith("python") and "ramp" in result.engine
    np.testing.assert_allclose(result.signals["ramp.torque"][0, -1], 0.01 * 0.1 * np.ones(3))


def test_a_subclass_overriding_a_step_method_of_a_compiled_block_stays_in_the_python_loop():
    """A PID whose output is overridden (here: a torque cut after 0.05 s) inherits the PID's
    compiled step, which would compute the PID's torque; the engine runs it in the Python loop."""

    class CutOff(QuaternionPID):
        def output(self, t, x, u, ctx):
            y = super().output(t, x, u, ctx)
            return {**y, "torque": y["torque"] * (t < 0.05)}

    pid = CutOff(PD, euler321_to_quat(np.deg2rad([5.0, 0.0, 0.0])), 0.3)
    result = simulate(Diagram([RigidBody(INERTIA, omega0=[0.0, 0.0, 0.01]), pid]), 0.2, 0.01)
    assert result.engine.startswith("python") and "overrides `output` of QuaternionPID" in result.engine
    assert np.all(result.signals["torque"][0, 6:] == 0.0) and np.any(result.signals["torque"][0, :5] != 0.0)
    with pytest.raises(ValidationError, match="overrides `output`"):
        simulate(Diagram([RigidBody(INERTIA), pid]), 0.2, 0.01, engine="compiled")
