"""The §5.3 study compiled, beside a hand-fused numba loop of the same arithmetic and noise.

The study: 200 runs of the PID on TRIAD + gyro with noisy sensors, PWPF + thrusters, the
paper's dispersed attitudes and inertias, 20 s at 0.01 s, logging what the study
summarises (``plant.q`` and ``controller.torque`` at every step). Side by side in one
process, medians of 5 calls after a warm-up:

* ``hand-fused numba`` — one ``njit`` function written for this diagram: the blocks'
  per-run kernels (the environment table, magnetometer, sun sensor, gyro, TRIAD, PID, PWPF,
  thrusters, RK4 and renormalisation) called in the engine's order, runs one at a time, no
  finiteness checks, no step-size guard, the TRIAD and PWPF updates reusing the sample's
  outputs and the PWPF filter constants computed once (what a hand-written loop can skip
  for this one diagram). Its noise is drawn from the blocks' own streams as the engine
  draws it, and its logs are checked equal to ``simulate``'s to the bit;
* ``simulate (compiled)`` — ``simulate(..., engine="compiled")``, the generated loop, with
  its checks, its guard and its drawing of the noise;
* ``simulate (Python loop)`` — ``simulate(..., engine="python")``;
* ``MonteCarlo.run`` — the whole study (dispersions, the diagram, ``simulate``, the
  summaries) on each engine.

Then the same study with the integrated ANFIS (a small model fitted here) compiled, beside
its Python loop.

Usage: ``python benchmarks/bench_study53.py [--write]`` (``--write`` records the tables in
``benchmarks/RESULTS.md``).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numba
import numpy as np
from _common import machine, median_time, write_section

from adcs_toolbox.actuators._kernels import (
    pwpf_output_row,
    pwpf_update_row,
    thrusters_output_row,
    thrusters_update_row,
)
from adcs_toolbox.controllers import PIDGains
from adcs_toolbox.controllers._kernels import pid_output_row, pid_update_row
from adcs_toolbox.core._kernels import normalize_quaternion
from adcs_toolbox.core._tiered import compiling
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.dynamics._kernels import rk4_row
from adcs_toolbox.environment._kernels import environment_row, table_step
from adcs_toolbox.estimation._kernels import triad_frame, triad_row
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.experiments.jobs.montecarlo import paper_study
from adcs_toolbox.sensors._gyro_kernels import gyro_output_row, gyro_update_row
from adcs_toolbox.sensors._kernels import magnetometer_row, sun_sensor_row
from adcs_toolbox.sim import compiled, simulate

SC = Scenario()
GAINS = PIDGains.from_natural_frequency(SC.inertia_kgm2, SC.omega_n_radps, SC.zeta)
RUNS = 200


@numba.njit(inline="always")
def _cut(table, k, b):
    """Row ``(k, b)`` of a ``(S or 1, B or 1, ...)`` table (a constant has leading axes of 1)."""
    return table[k if table.shape[0] > 1 else 0, b if table.shape[1] > 1 else 0]


@numba.njit(inline="always")
def _run(table, b):
    """Run ``b``'s row of a ``(B or 1, ...)`` table."""
    return table[b if table.shape[0] > 1 else 0]


@numba.njit(nogil=True)
def hand_fused(n_steps, dt, plant, env, mag, sun, gyro, triad, pid, pwpf, thr, q_log, torque_log):  # noqa: PLR0915
    """The §5.3 loop for this diagram, written out; logs q and the PID torque into ``(B, T, k)``."""
    x0, inertia, inverse, disturbance = plant
    stacked, slope, starts, step_s, r_earth = env
    xm0, mag_bias, p_drop_m, m_dropout, m_stuck, m_start, mag_noise, mag_draw = mag
    noisy_s, boresight, in_view, cos_fov, p_drop_s, s_dropout, s_start, sun_noise, sun_draw = sun
    xg0, g_noisy, jump, jump_s, jumps, walks, gyro_noise, gyro_walk = gyro
    xq0, min_sine, _ = triad  # the third: the derived step's buffer of this sample's q_est, for its hold (unused here)
    xc0, q_cmd, gains, integral, torque_max = pid
    xp0, level_p, u_on, u_off, t_m_s, k_m, _ = pwpf  # the last: the derived step's buffer of its output (unused)
    xt0, stuck_off, min_on_s, level_t, _ = thr  # as pwpf
    x, work = np.zeros(7), np.zeros((5, 7))
    xm, xg, xg_next, xc, xc_next = np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(6)
    xq, xp, xp_next, xt, xt_next = np.zeros(4), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    r_eci, sun_eci, mag_eci, eclipse = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1)
    reading, direction, mag_valid = np.zeros(3), np.zeros(3), np.zeros(1)
    sun_body, sun_valid, omega_meas = np.zeros(3), np.zeros(1), np.zeros(3)
    q_est, torque, q_error, thruster_cmd, applied = np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    for b in range(x0.shape[0]):
        x[:] = x0[b]
        xm[:], xg[:], xc[:], xq[:], xp[:], xt[:] = xm0[b], xg0[b], xc0[b], xq0[b], xp0[b], xt0[b]
        run, inertia_b, inverse_b, stuck_b = _run(starts, b), _run(inertia, b), _run(inverse, b), _run(stuck_off, b)
        bias_b, q_cmd_b, gains_b = _run(mag_bias, b), _run(q_cmd, b), _run(gains, b)
        for k in range(n_steps + 1):
            t = k * dt
            j, w = table_step(t, step_s, stacked.shape[0])
            environment_row(stacked, slope, run, j, w, r_earth, r_eci, sun_eci, mag_eci, eclipse)
            q, omega = x[0:4], x[4:7]
            magnetometer_row(
                t,
                q,
                mag_eci,
                bias_b,
                _cut(mag_noise, k, b),
                _cut(mag_draw, k, b),
                p_drop_m,
                xm[0:3],
                xm[3:4],
                m_dropout,
                m_stuck,
                m_start,
                reading,
                direction,
                mag_valid,
            )
            sun_sensor_row(
                t,
                q,
                sun_eci,
                _cut(sun_noise, k, b),
                noisy_s,
                eclipse,
                boresight,
                in_view,
                cos_fov,
                _cut(sun_draw, k, b),
                p_drop_s,
                s_dropout,
                s_start,
                sun_body,
                sun_valid,
            )
            gyro_output_row(omega, xg, _cut(gyro_noise, k, b), g_noisy, omega_meas)
            frame_r = triad_frame(sun_eci[0], sun_eci[1], sun_eci[2], mag_eci[0], mag_eci[1], mag_eci[2])
            triad_row(sun_body, direction, frame_r, sun_valid[0], mag_valid[0], xq, min_sine, q_est)
            pid_output_row(q_est, omega_meas, xc[0:3], xc[3:6], q_cmd_b, gains_b, integral, torque_max, torque, q_error)
            pwpf_output_row(xp, u_on, u_off, thruster_cmd)
            thrusters_output_row(xt, thruster_cmd, stuck_b, min_on_s, level_t, applied)
            q_log[b, k] = q
            torque_log[b, k] = torque
            if k == n_steps:
                break
            gyro_update_row(t, dt, xg, jump, jump_s, jumps, _cut(gyro_walk, k, b), walks, xg_next)
            xg[:] = xg_next
            xq[:] = q_est  # TRIAD holds this sample's estimate (its update recomputes the same)
            if integral:
                pid_update_row(
                    q_est, omega_meas, xc[0:3], xc[3:6], q_cmd_b, gains_b, torque_max, dt, xc_next[0:3], xc_next[3:6]
                )
                xc[:] = xc_next
            xp_next[3:6] = thruster_cmd
            pwpf_update_row(xp, torque, level_p, thruster_cmd, dt, t_m_s, k_m, xp_next)
            xp[:] = xp_next
            xt_next[0:3] = applied
            thrusters_update_row(xt, applied, dt, xt_next)
            xt[:] = xt_next
            rk4_row(x, applied, disturbance, inertia_b, inverse_b, dt, work, x)
            normalize_quaternion(x)


def study_diagram(study, n_runs: int):
    """The study's diagram of its first ``n_runs`` runs (their dispersions)."""
    runs = list(range(n_runs))
    draws = study.sample(runs, BatchGenerator(study.seed, "monte_carlo.dispersions", runs))
    return study.build(draws)


def hand_arguments(diagram, study, n_runs: int) -> tuple:
    """The hand-fused loop's arguments: every block's initial state, parameters and noise, as the engine makes them."""
    n_steps = int(round(study.t_final / study.dt))
    blocks = {b.name: b for b in diagram.blocks}
    packed = {}
    for name, block in blocks.items():
        rng = BatchGenerator(study.seed, name, range(n_runs))
        state = np.ascontiguousarray(block.initial_state(n_runs, rng))
        spec = block.compiled()
        assert block.sample_time is None, f"{name}: the hand-fused loop samples every block at every step"
        draws = compiled.draw_rows(spec, rng, n_steps + 1, n_steps, study.dt)
        packed[name] = (state, *[np.ascontiguousarray(p) if isinstance(p, np.ndarray) else p for p in spec.params])
        packed[name] += tuple(draws)
    assert not blocks["magnetometer"].fault and not blocks["sun_sensor"].fault, "no faults in the study"
    plant = packed["plant"] + (np.zeros(3),)  # the unconnected disturbance input
    mag = packed["magnetometer"]  # without a stuck fault the magnetometer has no update (no output-to-update buffer)
    logs = np.empty((n_runs, n_steps + 1, 4)), np.empty((n_runs, n_steps + 1, 3))
    return (
        (n_steps, study.dt, plant, packed["environment"][1:], mag, packed["sun_sensor"][1:], packed["gyro"])
        + (packed["triad"], packed["controller"], packed["pwpf"], packed["thrusters"])
        + logs
    )


def run_hand(diagram, study, n_runs: int) -> tuple:
    """The hand-fused loop with its noise drawn (timed together, as ``simulate`` draws its own)."""
    args = hand_arguments(diagram, study, n_runs)
    hand_fused(*args)
    return args[-2], args[-1]


def run_simulate(diagram, study, n_runs: int, engine: str):
    """``simulate`` of the study's diagram, as ``MonteCarlo`` calls it."""
    return simulate(
        diagram,
        study.t_final,
        study.dt,
        batch=n_runs,
        seed=study.seed,
        runs=range(n_runs),
        on_nonfinite="mark",
        log=study.log,
        log_every=study.log_every,
        engine=engine,
    )


def pid_section(repeat: int) -> list:
    """The §5.3 PID study: hand-fused, compiled, Python loop, and MonteCarlo.run on both engines."""
    study = paper_study("PID", SC, GAINS, modulator=True)
    diagram = study_diagram(study, RUNS)
    q_hand, torque_hand = run_hand(diagram, study, RUNS)
    fast = run_simulate(diagram, study, RUNS, "compiled")
    with compiling():  # the warm-up compiles (or loads) the Python loop's kernels: the timed calls run machine code
        slow = run_simulate(diagram, study, RUNS, "python")
    for result in (fast, slow):
        np.testing.assert_array_equal(result.signals["plant.q"], q_hand)
        np.testing.assert_array_equal(result.signals["controller.torque"], torque_hand)
    times = {
        "hand": median_time(lambda: run_hand(diagram, study, RUNS), repeat),
        "compiled": median_time(lambda: run_simulate(diagram, study, RUNS, "compiled"), repeat),
        "python": median_time(lambda: run_simulate(diagram, study, RUNS, "python"), repeat),
    }
    for engine in ("compiled", "python"):
        each = replace(study, engine=engine)
        times[f"mc {engine}"] = median_time(lambda e=each: e.run(RUNS, chunk_size=RUNS, progress=False), repeat)
    steps = RUNS * int(round(study.t_final / study.dt))
    rows = [
        ("hand-fused numba loop (noise drawn in the call)", times["hand"]),
        ("`simulate`, compiled", times["compiled"]),
        ("`simulate`, Python loop", times["python"]),
        ("`MonteCarlo.run`, compiled (dispersions, diagram, summaries)", times["mc compiled"]),
        ("`MonteCarlo.run`, Python loop", times["mc python"]),
    ]
    lines = [
        f"### PID on TRIAD + gyro, noisy sensors, PWPF + thrusters: {RUNS} runs x 20 s at 0.01 s",
        "",
        "| loop | wall [ms] | per run and step [µs] | / hand-fused |",
        "|---|---|---|---|",
    ]
    for label, seconds in rows:
        lines.append(
            f"| {label} | {1e3 * seconds:.1f} | {1e6 * seconds / steps:.3f} | {seconds / times['hand']:.2f}x |"
        )
    lines += [
        "",
        f"`simulate` compiled / hand-fused: **{times['compiled'] / times['hand']:.2f}x** (issue 19's goal: within 2x); "
        f"Python loop / compiled: {times['python'] / times['compiled']:.2f}x. The three loops' logs (q and the PID "
        "torque, every step, every run) are equal to the bit.",
    ]
    return lines


def integrated_section(repeat: int) -> list:
    """The same study flown by the integrated ANFIS (a small model fitted here), compiled and in the Python loop."""
    from adcs_toolbox.anfis import ANFISRegressor
    from adcs_toolbox.estimation.anfis_observer import PREMISE_FEATURES, PRODUCT_FEATURES
    from adcs_toolbox.experiments.learning.datasets import generate_observer_data

    x, y = generate_observer_data(SC.orbit, SC.epoch, SC.q_cmd, n_times=8, per_time=60, seed=3)
    torque = -(GAINS.kp * 0.5 * y[:, :3] + GAINS.kd * y[:, 3:])
    model = ANFISRegressor(
        init="fcm",
        n_rules=4,
        mf="gauss",
        epochs=0,
        fit_intercept=False,
        consequent_inputs=PRODUCT_FEATURES,
        premise_inputs=PREMISE_FEATURES,
        random_state=0,
    ).fit(x, torque)
    study = paper_study("integrated ANFIS", SC, GAINS, {"integrated": model}, modulator=True)
    diagram = study_diagram(study, RUNS)
    fast = run_simulate(diagram, study, RUNS, "compiled")
    with compiling():  # as in pid_section
        slow = run_simulate(diagram, study, RUNS, "python")
    assert fast.engine == "compiled", fast.engine
    for key in fast.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key])
    t_fast = median_time(lambda: run_simulate(diagram, study, RUNS, "compiled"), repeat)
    t_slow = median_time(lambda: run_simulate(diagram, study, RUNS, "python"), repeat)
    steps = RUNS * int(round(study.t_final / study.dt))
    return [
        "",
        f"### The integrated ANFIS on the same sensors, PWPF + thrusters: {RUNS} runs "
        f"({model.n_rules_} rules, {len(PRODUCT_FEATURES)} consequent inputs, 3 outputs)",
        "",
        "| loop | wall [ms] | per run and step [µs] |",
        "|---|---|---|",
        f"| `simulate`, compiled | {1e3 * t_fast:.1f} | {1e6 * t_fast / steps:.3f} |",
        f"| `simulate`, Python loop | {1e3 * t_slow:.1f} | {1e6 * t_slow / steps:.3f} |",
        "",
        f"Python loop / compiled: {t_slow / t_fast:.2f}x; the two engines' logs are equal to the bit.",
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="record the tables in benchmarks/RESULTS.md")
    parser.add_argument("--repeat", type=int, default=5, help="calls per median (default 5)")
    args = parser.parse_args()
    lines = [
        "## The §5.3 study, compiled, beside a hand-fused numba loop",
        "",
        f"Machine: {machine()}. Medians of {args.repeat} calls after a warm-up, all measured in one run of "
        "`python benchmarks/bench_study53.py`.",
        "",
        *pid_section(args.repeat),
        *integrated_section(args.repeat),
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section("study53", text)


if __name__ == "__main__":
    main()
