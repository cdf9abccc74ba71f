"""Compiled diagram engine vs the Python loop vs a hand-written numba loop: the Table 2 PD loop.

Rigid body + quaternion PD with saturation (the paper's Table 2 scenario), 20 s at 0.01 s,
RK4 with the torque held over each step, the quaternion renormalised. Side by side in one
process, medians of 5 calls (after one warm-up):

* ``hand-written numba`` — one ``njit`` function, the same arithmetic in the same order as
  the blocks' kernels (full 3x3 inertia products, ``torque + disturbance``, the RK4
  combination of ``dynamics._kernels.rk4_rows``), runs one at a time; its results are
  checked equal to the bit with ``simulate``'s;
* ``simulate (compiled)`` — ``simulate(..., engine="compiled")``, the generated loop;
* ``simulate (Python loop)`` — ``simulate(..., engine="python")``, the loop of today.

Both sides log the same signals: q, ω and the torque at every step (B = 1 and 200), or at
B = 10 000 only summaries — the initial and the final sample (``log_every`` = all steps).
At B = 1 ``simulate`` is timed with the diagram built in the call and built once.

Usage: ``python benchmarks/bench_compiled_engine.py [--write]`` (``--write`` records the
table in ``benchmarks/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np
from _common import machine, median_time, write_section

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.sim import Diagram, simulate

SC = Scenario()
INERTIA = np.array(SC.inertia_kgm2)
GAINS = PIDGains.from_natural_frequency(INERTIA, SC.omega_n_radps, SC.zeta)
T_FINAL, DT = 20.0, 0.01
N = int(round(T_FINAL / DT))
LOGGED = ["q", "omega", "torque"]


def initial(batch: int):
    """Per-run initial attitudes (Euler angles within ±15°, run 0 the paper's), one rate."""
    rng = np.random.default_rng(0)
    eul = np.deg2rad(rng.uniform(-15, 15, size=(batch, 3)))
    eul[0] = np.deg2rad(SC.euler0_deg)
    return euler321_to_quat(eul), np.tile(SC.omega0_radps, (batch, 1))


def diagram(q0, w0) -> Diagram:
    """The Table 2 PD loop, as ``design/cost.py`` and the README build it."""
    return Diagram([RigidBody(INERTIA, q0, w0), QuaternionPID(GAINS, SC.q_cmd, SC.torque_max_nm)])


@numba.njit(cache=True, nogil=True)
def _derivative(x, inertia, inverse, a1, a2, a3, dx):
    q1, q2, q3, q4, w1, w2, w3 = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    dx[0] = 0.5 * (w3 * q2 - w2 * q3 + w1 * q4)
    dx[1] = 0.5 * (-w3 * q1 + w1 * q3 + w2 * q4)
    dx[2] = 0.5 * (w2 * q1 - w1 * q2 + w3 * q4)
    dx[3] = 0.5 * (-w1 * q1 - w2 * q2 - w3 * q3)
    h1 = inertia[0, 0] * w1 + inertia[0, 1] * w2 + inertia[0, 2] * w3
    h2 = inertia[1, 0] * w1 + inertia[1, 1] * w2 + inertia[1, 2] * w3
    h3 = inertia[2, 0] * w1 + inertia[2, 1] * w2 + inertia[2, 2] * w3
    c1, c2, c3 = w2 * h3 - w3 * h2, w3 * h1 - w1 * h3, w1 * h2 - w2 * h1
    dx[4] = a1 - (inverse[0, 0] * c1 + inverse[0, 1] * c2 + inverse[0, 2] * c3)
    dx[5] = a2 - (inverse[1, 0] * c1 + inverse[1, 1] * c2 + inverse[1, 2] * c3)
    dx[6] = a3 - (inverse[2, 0] * c1 + inverse[2, 1] * c2 + inverse[2, 2] * c3)


@numba.njit(cache=True, nogil=True)
def _pd(x, c, kp, kd, limit, m):
    """Saturated PD torque into ``m`` from the state ``x`` and the command ``c`` (Eq. 10 as E(q_c) q)."""
    q1, q2, q3, q4 = x[0], x[1], x[2], x[3]
    c1, c2, c3, c4 = c[0], c[1], c[2], c[3]
    e1 = c4 * q1 + c3 * q2 + -c2 * q3 + -c1 * q4
    e2 = -c3 * q1 + c4 * q2 + c1 * q3 + -c2 * q4
    e3 = c2 * q1 + -c1 * q2 + c4 * q3 + -c3 * q4
    e4 = c1 * q1 + c2 * q2 + c3 * q3 + c4 * q4
    if e4 < 0.0:
        e1, e2, e3 = -e1, -e2, -e3
    for i, e in enumerate((e1, e2, e3)):
        v = -kp[i] * e - kd[i] * x[4 + i]
        m[i] = max(min(v, limit), -limit)


@numba.njit(cache=True, nogil=True)
def hand_loop(q0, w0, inertia, inverse, q_cmd, kp, kd, limit, dt, n_steps, log_every, log_q, log_w, log_m):
    """The PD loop of every run, one at a time, logging into ``(B, T, k)`` buffers."""
    x, m = np.empty(7), np.empty(3)
    k1, k2, k3, k4, stage = np.empty(7), np.empty(7), np.empty(7), np.empty(7), np.empty(7)
    half, sixth = 0.5 * dt, dt / 6.0
    for b in range(q0.shape[0]):
        x[:4], x[4:] = q0[b], w0[b]
        for k in range(n_steps + 1):
            _pd(x, q_cmd, kp, kd, limit, m)
            if k % log_every == 0:
                row = k // log_every
                log_q[b, row], log_w[b, row], log_m[b, row] = x[:4], x[4:], m
            if k == n_steps:
                break
            m1, m2, m3 = m[0] + 0.0, m[1] + 0.0, m[2] + 0.0  # + the (zero) disturbance, as the block adds it
            a1 = inverse[0, 0] * m1 + inverse[0, 1] * m2 + inverse[0, 2] * m3
            a2 = inverse[1, 0] * m1 + inverse[1, 1] * m2 + inverse[1, 2] * m3
            a3 = inverse[2, 0] * m1 + inverse[2, 1] * m2 + inverse[2, 2] * m3
            _derivative(x, inertia, inverse, a1, a2, a3, k1)
            for i in range(7):
                stage[i] = x[i] + half * k1[i]
            _derivative(stage, inertia, inverse, a1, a2, a3, k2)
            for i in range(7):
                stage[i] = x[i] + half * k2[i]
            _derivative(stage, inertia, inverse, a1, a2, a3, k3)
            for i in range(7):
                stage[i] = x[i] + dt * k3[i]
            _derivative(stage, inertia, inverse, a1, a2, a3, k4)
            for i in range(7):
                x[i] = ((k2[i] + k3[i]) * 2.0 + k1[i] + k4[i]) * sixth + x[i]
            norm = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
            for i in range(4):
                x[i] /= norm


def run_hand(q0, w0, log_every: int = 1) -> dict:
    """The hand-written loop with its buffers: ``{"q", "omega", "torque"}`` as ``(B, T, k)``."""
    batch, samples = q0.shape[0], N // log_every + 1
    logs = {"q": np.empty((batch, samples, 4)), "omega": np.empty((batch, samples, 3))}
    logs["torque"] = np.empty((batch, samples, 3))
    tensor = np.diag(INERTIA)
    hand_loop(
        q0, w0, tensor, np.linalg.inv(tensor), SC.q_cmd, GAINS.kp, GAINS.kd, SC.torque_max_nm, DT, N, log_every,
        logs["q"], logs["omega"], logs["torque"],
    )  # fmt: skip
    return logs


def run_simulate(d: Diagram, batch: int, engine: str, log_every: int = 1) -> dict:
    """``simulate`` logging q, ω and the torque."""
    res = simulate(d, T_FINAL, DT, batch=batch, log=LOGGED, log_every=log_every, engine=engine)
    return {name: res.signals[name] for name in LOGGED}


def compile_times() -> tuple:
    """Seconds of the first ``simulate`` with an empty engine cache, and in a new process reading it."""
    folder = tempfile.mkdtemp(prefix="adcs_engine_")
    os.environ["ADCS_TOOLBOX_ENGINE_CACHE"] = folder
    q0, w0 = initial(1)
    start = time.perf_counter()
    simulate(diagram(q0, w0), 1.0, DT, log=["q", "omega"], engine="compiled")  # a structure not compiled yet
    fresh = time.perf_counter() - start
    code = (
        "import time, sys; sys.path.insert(0, 'benchmarks'); import bench_compiled_engine as b; "
        "q0, w0 = b.initial(1); d = b.diagram(q0, w0); s = time.perf_counter(); "
        "b.simulate(d, 1.0, b.DT, log=['q', 'omega'], engine='compiled'); print(time.perf_counter() - s)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=os.environ)
    del os.environ["ADCS_TOOLBOX_ENGINE_CACHE"]
    return fresh, float(out.stdout.strip().splitlines()[-1])


def cases():
    """``(label, batch, log_every, built_in_call, target)`` of the table's rows."""
    return [
        ("B = 1, diagram built in the call", 1, 1, True, 5.0),
        ("B = 1, diagram built once", 1, 1, False, 3.0),
        ("B = 200", 200, 1, False, 1.5),
        ("B = 10 000, summaries only", 10_000, N, False, 1.5),
    ]


def measure(label, batch, log_every, built_in_call, python_too: bool) -> dict:
    """Times (s) of the three loops on one row, after checking them equal to the bit."""
    q0, w0 = initial(batch)
    d = diagram(q0, w0)
    ref = run_hand(q0, w0, log_every)
    for engine in ("compiled", "python"):
        out = run_simulate(d, batch, engine, log_every)
        for name in LOGGED:
            assert np.array_equal(out[name], ref[name]), (label, engine, name)
    row = {"hand": median_time(lambda: run_hand(q0, w0, log_every))}
    if built_in_call:
        row["compiled"] = median_time(lambda: run_simulate(diagram(q0, w0), batch, "compiled", log_every))
        row["python"] = median_time(lambda: run_simulate(diagram(q0, w0), batch, "python", log_every))
    else:
        row["compiled"] = median_time(lambda: run_simulate(d, batch, "compiled", log_every))
        row["python"] = median_time(lambda: run_simulate(d, batch, "python", log_every)) if python_too else math.nan
    row["build"] = median_time(lambda: diagram(q0, w0))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="record the table in benchmarks/RESULTS.md")
    parser.add_argument("--skip-python-10000", action="store_true", help="skip the Python loop at B = 10 000")
    args = parser.parse_args()
    fresh, cached = compile_times()
    rows = []
    for label, batch, log_every, built, target in cases():
        python_too = not (batch == 10_000 and args.skip_python_10000)
        rows.append((label, target, measure(label, batch, log_every, built, python_too)))
    lines = [
        "## Compiled diagram engine: Table 2 PD loop, 20 s at 0.01 s (2000 RK4 steps)",
        "",
        f"Machine: {machine()}. Medians of 5 calls, all measured in one run of "
        "`python benchmarks/bench_compiled_engine.py`. Every loop logs q, ω and the torque at every step "
        "(B = 10 000: the first and last sample only); all three give the same bits.",
        "",
        "| case | hand-written numba [ms] | simulate compiled [ms] | simulate Python loop [ms] "
        "| compiled / hand | Python loop / hand | issue target (compiled / hand) |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, target, t in rows:
        lines.append(
            f"| {label} | {1e3 * t['hand']:.3f} | {1e3 * t['compiled']:.3f} | {1e3 * t['python']:.1f} "
            f"| {t['compiled'] / t['hand']:.2f}x | {t['python'] / t['hand']:.0f}x | within {target:g}x |"
        )
    lines += [
        "",
        f"Building the `Diagram` (RigidBody + QuaternionPID): {1e3 * rows[0][2]['build']:.3f} ms. "
        f"Compiling the loop of a new diagram structure: {fresh:.1f} s the first time (kernels already in numba's "
        f"cache); {1e3 * cached:.0f} ms in a new process that finds it on disk (import and load included).",
    ]
    table = "\n".join(lines)
    print(table)
    if args.write:
        write_section("compiled_engine", table)


if __name__ == "__main__":
    main()
