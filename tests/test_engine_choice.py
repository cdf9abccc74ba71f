"""How ``engine="auto"`` picks: the choice from injected cost estimates, where each engine's code is, and the bits.

The choice itself is tested with costs given here (no timing); the estimates' inputs (is the
loop compiled, on disk, or cold) on a one-block structure compiled in a fresh cache folder.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core import cache
from adcs_toolbox.core._tiered import compiling, ready_seconds
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.sensors import RateGyro
from adcs_toolbox.sim import Constant, Diagram, compiled, engine_choice, memory, simulate
from adcs_toolbox.sim.block_methods import derived_kernels
from adcs_toolbox.sim.codegen import kernels_of
from adcs_toolbox.sim.engine_choice import EngineCosts, choose

INERTIA = np.array([10.0, 12.0, 8.0])
PD = PIDGains.from_natural_frequency(INERTIA, 0.6, 0.8)

# a structure that compiles cold, as on a fresh machine: 4 s before the first step, then 100 ns a run-step;
# the Python loop's kernels compiled, 10 µs a step and 80 ns a run-step
COLD = EngineCosts(4.0, 100e-9, 0.0, 10e-6, 80e-9, 1e-3, "cold", "in memory")


@pytest.fixture(autouse=True)
def _own_measurements(monkeypatch):
    """Each test's runs refine only its own estimates (the injected costs are not the structure's)."""
    monkeypatch.setattr(engine_choice, "_MEASURED", {})
    monkeypatch.setattr(engine_choice, "_PYTHON_RAN", set())
    monkeypatch.setattr(engine_choice, "_SHAPES", {})


def _pd_loop(batch: int) -> Diagram:
    rng = np.random.default_rng(3)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-30, 30, (batch, 3))))
    omega0 = rng.uniform(-0.05, 0.05, (batch, 3))
    return Diagram([RigidBody(INERTIA, q0, omega0), QuaternionPID(PD, [0.0, 0.0, 0.0, 1.0], 0.3)])


def _written_out(costs: EngineCosts, batch: int, n_steps: int) -> str:
    """The choice as the docs state it: the smaller of the two sums (a tie goes to the compiled loop)."""
    fast = costs.compiled_ready_s + costs.compiled_call_s + batch * n_steps * costs.compiled_run_step_s
    slow = costs.python_ready_s + n_steps * costs.python_step_s + batch * n_steps * costs.python_run_step_s
    return "compiled" if fast <= slow else "python"


def test_a_cold_structure_with_a_short_run_stays_in_the_python_loop():
    chosen, reason = choose(COLD, 1, 2000)  # the README's ten lines: 20 s at 0.01 s
    assert chosen == "python"
    assert "0.0202 s in the Python loop (kernels in memory)" in reason and "4 s compiled (loop cold" in reason


def test_a_compiled_or_cached_structure_runs_compiled():
    assert choose(replace(COLD, compiled_ready_s=0.0, compiled_state="in memory"), 1, 2000)[0] == "compiled"
    # a new process: the loop and the Python loop's kernels both load from the disk cache (the Python loop's
    # interpreted until that pays: 100 µs a run-step interpreted, over the 0.05 s load after 50 run-steps)
    on_disk = replace(
        COLD,
        compiled_ready_s=0.03,
        compiled_state="on disk",
        python_ready_s=0.05,
        python_state="on disk",
        python_interpreted_s=100e-6,
    )
    chosen, reason = choose(on_disk, 10, 2000)
    assert chosen == "compiled" and "loop on disk: loads" in reason


def test_a_long_cold_run_waits_for_the_compiler_only_when_that_is_faster():
    """With batched numpy at 300 ns a run-step, 200 s at 0.01 s (N = 20 000): at B = 100 the Python loop
    takes 0.2 + 0.6 s against 4.0 + 0.2 s compiling; at B = 1 000, 0.2 + 6.0 s against 4.0 + 2.0 s."""
    slow_numpy = replace(COLD, python_run_step_s=300e-9)
    assert choose(slow_numpy, 100, 20_000)[0] == "python"
    assert choose(slow_numpy, 1_000, 20_000)[0] == "compiled"
    assert choose(COLD, 1_000, 20_000)[0] == "python"  # at 80 ns numpy never loses to this loop


@pytest.mark.parametrize("batch", [1, 10, 100, 1_000, 10_000, 100_000])
@pytest.mark.parametrize("n_steps", [2_000, 20_000])
def test_huge_batches_go_where_the_model_says(batch, n_steps):
    """Warm compiled loop at 100 ns a run-step against batched numpy at 80 ns: the crossover is where
    10 µs N + 80 ns B N = 1 ms + 100 ns B N, B = 475 at N = 2 000 and 497.5 at N = 20 000."""
    warm = replace(COLD, compiled_ready_s=0.0, compiled_state="in memory")
    assert choose(warm, batch, n_steps)[0] == _written_out(warm, batch, n_steps)
    assert choose(warm, batch, n_steps)[0] == ("compiled" if batch <= 500 else "python")


def test_the_estimates_are_the_documented_sums():
    assert COLD.compiled_seconds(10, 100) == pytest.approx(4.0 + 1e-3 + 10 * 100 * 100e-9, rel=1e-12)
    assert COLD.python_seconds(10, 100) == pytest.approx(100 * (10e-6 + 10 * 80e-9), rel=1e-12)


def test_auto_follows_the_estimate_and_says_why(monkeypatch):
    diagram = _pd_loop(3)
    warm = replace(COLD, compiled_ready_s=0.0, compiled_state="in memory")
    for costs, expected in ((COLD, "python"), (warm, "compiled")):
        monkeypatch.setattr(engine_choice, "estimate", lambda *args, costs=costs: costs)
        result = simulate(diagram, 2.0, 0.01, batch=3)
        assert result.engine.split(" ")[0] == expected and result.engine_reason.startswith("auto: ")
        assert result.engine_reason == choose(costs, 3, 200)[1]
    forced = simulate(diagram, 0.1, 0.01, batch=3, engine="python")
    assert forced.engine_reason == "engine='python'"


def test_noise_over_the_limit_is_drawn_a_chunk_of_runs_at_a_time_with_the_same_bits(monkeypatch):
    """Past the limit on pre-drawn noise the compiled loop runs the batch in chunks of runs (each run's own
    streams: the numbers of an unchunked run), and ``auto`` still picks by the estimates."""
    gyro_loop = Diagram([*_pd_loop(5).blocks, RateGyro(noise_std_radps=1e-3)])
    whole = simulate(gyro_loop, 0.5, 0.01, batch=5, seed=4, engine="compiled")
    python = simulate(gyro_loop, 0.5, 0.01, batch=5, seed=4, engine="python")
    specs = compiled.plan(gyro_loop)[1]
    per_run = memory.draw_bytes(gyro_loop, specs, 1, 50, 0.01)  # 51 samples x 3 normals x 8 B x 3
    monkeypatch.setattr(memory, "COMPILED_DRAW_BYTES", 2 * per_run)  # two runs a chunk: 2, 2, 1
    assert memory.draw_chunk(gyro_loop, specs, 5, 50, 0.01) == 2
    chunked = simulate(gyro_loop, 0.5, 0.01, batch=5, seed=4, engine="compiled")
    free = replace(COLD, compiled_ready_s=0.0, python_ready_s=9.0)
    monkeypatch.setattr(engine_choice, "estimate", lambda *args: free)
    picked = simulate(gyro_loop, 0.5, 0.01, batch=5, seed=4)
    assert picked.engine == "compiled" and chunked.engine == "compiled"
    for name in ("q", "omega", "omega_meas", "torque"):
        for other in (chunked, picked, python):
            np.testing.assert_array_equal(other.signals[name], whole.signals[name])
    assert not np.array_equal(whole.signals["omega_meas"][0], whole.signals["omega_meas"][1])  # noisy runs differ


def test_auto_gives_the_bits_of_both_engines(monkeypatch):
    diagram = _pd_loop(4)
    fast = simulate(diagram, 3.0, 0.01, batch=4, engine="compiled")
    slow = simulate(diagram, 3.0, 0.01, batch=4, engine="python")
    results = [simulate(diagram, 3.0, 0.01, batch=4)]
    for costs in (COLD, replace(COLD, compiled_ready_s=0.0)):  # auto made to pick each engine
        monkeypatch.setattr(engine_choice, "estimate", lambda *args, costs=costs: costs)
        results.append(simulate(diagram, 3.0, 0.01, batch=4))
    assert {r.engine.split(" ")[0] for r in results[1:]} == {"python", "compiled"}
    assert set(fast.signals) == set(slow.signals)
    for result in results:
        assert set(result.signals) == set(fast.signals)
        for key in fast.signals:
            np.testing.assert_array_equal(result.signals[key], fast.signals[key], err_msg=key)
            np.testing.assert_array_equal(result.signals[key], slow.signals[key], err_msg=key)


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    """An empty cache folder and no loop in memory: the compiled loop as in a new process on a fresh machine."""
    monkeypatch.setenv(cache.ENV, str(tmp_path / "engine"))
    monkeypatch.setattr(compiled, "_LOOPS", {})
    return tmp_path / "engine"


def _source() -> Diagram:
    return Diagram([Constant("source", "torque", np.array([0.0, 0.0, 0.02]), shape=(3,))])


def _estimate(diagram: Diagram) -> EngineCosts:
    loop, specs, _ = compiled.plan(diagram)
    return engine_choice.estimate(diagram, specs, loop, loop.source, 1)


def test_the_loop_is_cold_then_in_memory_then_on_disk(fresh, monkeypatch):
    diagram = _source()
    cold = _estimate(diagram)
    kernels = [k for k in kernels_of(diagram.blocks[0].compiled()) if k is not None]
    assert cold.compiled_state == "cold"
    cold_kernels = [k for k in kernels if not len(k.overloads) and not cache.has_entry(k)]
    expected = (
        engine_choice.LOOP_COMPILE_S
        + engine_choice.KERNEL_COMPILE_S_PER_OP * sum(engine_choice.compile_weight(k) for k in cold_kernels)
        + engine_choice.LOOP_LOAD_S * sum(1 for k in kernels if not len(k.overloads) and cache.has_entry(k))
    )
    assert cold.compiled_ready_s == pytest.approx(expected, rel=1e-12)
    short = simulate(diagram, 0.5, 0.01)  # cold and short: no wait for the compiler
    assert short.engine.startswith("python (auto: ") and short.compile_seconds == 0.0
    assert not len(compiled.plan(diagram)[0].function.overloads)  # nothing was compiled for it
    simulate(diagram, 0.5, 0.01, engine="compiled")
    assert _estimate(diagram).compiled_state == "in memory" and _estimate(diagram).compiled_ready_s == 0.0
    assert simulate(diagram, 20.0, 0.01).engine == "compiled"  # 2 000 steps: its setup against 11 ms or more
    monkeypatch.setattr(compiled, "_LOOPS", {})  # a new process: the loop's machine code is on disk
    on_disk = _estimate(diagram)
    assert on_disk.compiled_state == "on disk" and on_disk.compiled_ready_s == engine_choice.LOOP_LOAD_S
    [index] = (fresh / "__pycache__").glob("*.nbi")
    index.write_bytes(b"damaged")  # a damaged index holds nothing usable: cold again, nothing removed
    monkeypatch.setattr(compiled, "_LOOPS", {})
    assert _estimate(diagram).compiled_state == "cold" and index.read_bytes() == b"damaged"


def test_a_measured_run_rescales_its_structure_and_engine_only(fresh):
    diagram = _source()
    key = compiled.plan(diagram)[0].source
    base = _estimate(diagram)
    engine_choice.record(key, "compiled", base, 1, 10, {"seconds": 1.0, "compiles": 0})  # its setup, mostly
    assert _estimate(diagram) == base
    model = base.compiled_call_s + 100 * 1000 * base.compiled_run_step_s
    engine_choice.record(key, "compiled", base, 100, 1000, {"seconds": 2.0 * model, "compiles": 0})
    again = _estimate(diagram)
    assert again.compiled_run_step_s == pytest.approx(2.0 * base.compiled_run_step_s, rel=1e-12)
    assert again.python_run_step_s == base.python_run_step_s
    engine_choice.record(key, "python", base, 10, 100, {"seconds": 1e9, "compiles": 3})  # it compiled: not kept
    assert _estimate(diagram).python_step_s == base.python_step_s
    engine_choice.record(key, "python", base, 10, 100, {"seconds": 1e9, "compiles": 0})  # clamped to 10x
    assert _estimate(diagram).python_step_s == pytest.approx(10.0 * base.python_step_s, rel=1e-12)
    assert _estimate(diagram).python_state == "in memory"  # the structure ran on the Python loop here


def test_cold_python_kernels_are_interpreted_when_that_is_cheaper_than_compiling_them():
    """The interpreted run while it costs at most the kernels' budget, else the budget and the compiled Python loop."""
    cold = replace(COLD, python_ready_s=2.0, python_state="cold", python_interpreted_s=50e-6)
    n_steps = 2000
    compiled_part = n_steps * (10e-6 + 80e-9)
    assert cold.python_seconds(1, n_steps) == pytest.approx(compiled_part + n_steps * 50e-6, rel=1e-12)  # 0.12 s
    assert cold.interpreting_pays(1, n_steps) and not cold.interpreting_pays(100, n_steps)  # 10 s interpreted
    assert cold.python_seconds(100, n_steps) == pytest.approx(2.0 + n_steps * (10e-6 + 100 * 80e-9), rel=1e-12)
    chosen, reason = choose(cold, 1, n_steps)
    assert chosen == "python" and "(kernels interpreted: compiling them is 2 s)" in reason
    assert "(kernels cold: compiles)" in choose(cold, 100, n_steps)[1]


def test_the_python_loop_is_as_ready_as_the_batched_kernels_its_blocks_derive(fresh):
    """Compiling the engine's loop (its adapters) leaves the Python loop's own batched kernels cold: its readiness is
    theirs, in memory only once they have machine code (read from the dispatchers, not from the adapters)."""
    diagram = Diagram([Constant("rate", "omega", np.array([0.0, 0.01, 0.0]), shape=(3,)), RateGyro()])
    batched = [kern for block in diagram.blocks for _, kern in derived_kernels(block)]
    assert batched and not any(len(kern.overloads) for kern in batched)  # the gyro's R_output and R_update
    simulate(diagram, 0.05, 0.01, engine="compiled")
    after_loop = _estimate(diagram)
    assert after_loop.compiled_state == "in memory" and after_loop.python_state == "cold"
    assert after_loop.python_ready_s == pytest.approx(sum(ready_seconds(kern) for kern in batched), rel=1e-12)
    with compiling():  # the Python loop's kernels compiled at their first call
        simulate(diagram, 0.05, 0.01, engine="python")
    assert all(len(kern.overloads) for kern in batched)
    engine_choice._PYTHON_RAN.clear()  # judged from the dispatchers alone
    ready = _estimate(diagram)
    assert ready.python_state == "in memory" and ready.python_ready_s == 0.0 and ready.python_interpreted_s == 0.0


def test_a_structure_s_kernels_are_walked_once(monkeypatch):
    """What the model reads of a structure (its kernels, their code, its blocks) is kept after the first estimate:
    walking every block's derived kernels at each call cost about a third of a warm B = 1 PD loop's 0.5 ms."""
    diagram = _pd_loop(1)
    simulate(diagram, 0.05, 0.01, engine="compiled")
    first = simulate(diagram, 0.05, 0.01)  # estimated: the structure's kernels walked and kept

    def walked(block):
        raise AssertionError(f"the kernels of {block.name!r} were walked again")

    monkeypatch.setattr(engine_choice, "derived_kernels", walked)
    again = simulate(diagram, 0.05, 0.01)
    assert again.engine_reason.startswith("auto:")
    np.testing.assert_array_equal(again.signals["q"], first.signals["q"])


def test_a_kernel_s_compile_weight_counts_the_kernels_it_inlines_once():
    """The compile estimate's measure of a kernel: its bytecode and its inlined kernels' (``dis``), each once."""
    import dis

    import numba

    def inner(x):
        return 2.0 * x + 1.0

    inlined = numba.njit(inline="always")(inner)

    def caller(x):
        return inlined(x) + inlined(x * x)

    called = numba.njit(caller)
    count = {f: sum(1 for _ in dis.get_instructions(f)) for f in (inner, caller)}
    assert engine_choice.compile_weight(called) == count[caller] + count[inner]
    assert engine_choice.compile_weight(inlined) == count[inner]
    assert engine_choice.compile_weight(numba.njit(inner)) == count[inner]
