"""Closed loop (rigid body + quaternion PD + saturation), 20 s at 0.01 s, B = 1 and 200.

Side by side in one run:

* ``adcs_toolbox`` — the block-diagram engine (``simulate``), its blocks' numba kernels;
* hand-fused batched RK4 — the same loop written as one numpy function, no blocks;
* naive per-step numpy — the same loop written plainly (``np.cross``, ``einsum``, a
  Hamilton product per stage), batched;
* python-control ``input_output_response`` on the exported plant interconnected with a
  static PD (one run at a time; a few runs timed and scaled to 200).

Usage: ``python benchmarks/bench_closed_loop.py [--write]`` (``--write`` records the table
in ``benchmarks/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import time

import control
import numpy as np
from _common import machine, median_time, write_section

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import attitude_angle, euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.sim import Diagram, simulate, to_nlsys

SC = Scenario()
INERTIA = np.array(SC.inertia_kgm2)
GAINS = PIDGains.from_natural_frequency(INERTIA, SC.omega_n_radps, SC.zeta)
T_FINAL, DT = 20.0, 0.01
N = int(round(T_FINAL / DT))


def initial(batch: int):
    rng = np.random.default_rng(0)
    eul = np.deg2rad(rng.uniform(-15, 15, size=(batch, 3)))
    eul[0] = np.deg2rad(SC.euler0_deg)
    return euler321_to_quat(eul), np.tile(SC.omega0_radps, (batch, 1))


def run_toolbox(q0, w0):
    d = Diagram([RigidBody(INERTIA, q0, w0), QuaternionPID(GAINS, SC.q_cmd, SC.torque_max_nm)])
    return simulate(d, T_FINAL, DT, batch=q0.shape[0]).signals["q"][:, -1]


def _pd(q, w, qc_conj):
    # error quaternion vector part, shorter rotation
    q1, q2, q3, q4 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    p1, p2, p3, p4 = qc_conj
    e = np.stack(
        (
            p4 * q1 + p1 * q4 + p2 * q3 - p3 * q2,
            p4 * q2 + p2 * q4 + p3 * q1 - p1 * q3,
            p4 * q3 + p3 * q4 + p1 * q2 - p2 * q1,
        ),
        axis=1,
    )
    e4 = p4 * q4 - p1 * q1 - p2 * q2 - p3 * q3
    e *= np.where(e4 < 0, -1.0, 1.0)[:, None]
    return np.clip(-(GAINS.kp * e + GAINS.kd * w), -SC.torque_max_nm, SC.torque_max_nm)


def bilinear_tensor(tensor: np.ndarray) -> np.ndarray:
    """Coefficients ``T`` with ``dx/dt|torque-free = (ω ⊗ x) @ T`` for ``x = [q, ω]``.

    ``(ω ⊗ x)`` is the flattened outer product ``ω_j x_b`` (21 terms): the torque-free
    dynamics are bilinear in ω and the state. Its ``(ω_j, q_k)`` terms carry the
    kinematics ``dq/dt = ½ Ω(ω) q``; its ``(ω_j, ω_k)`` terms carry the gyroscopic
    acceleration ``-I⁻¹ (ω × I ω)``.
    """
    inv = np.linalg.inv(tensor)
    out = np.zeros((21, 7))
    eye = np.eye(3)
    # Ω(e_j) for unit rates: columns of the kinematics.
    omegas = [
        np.array([[0, w[2], -w[1], w[0]], [-w[2], 0, w[0], w[1]], [w[1], -w[0], 0, w[2]], [-w[0], -w[1], -w[2], 0]])
        for w in eye
    ]
    for j in range(3):
        for k in range(4):
            out[j * 7 + k, :4] = 0.5 * omegas[j][:, k]
        for k in range(3):
            out[j * 7 + 4 + k, 4:] = -inv @ np.cross(eye[j], tensor @ eye[k])
    return out


def run_fused(q0, w0):
    """Hand-fused: the engine's own math inlined, no blocks.

    Component-major state ``(7, B)``, the bilinear matmul of the 21 products ω_j x_b,
    the torque term computed once per step, a time-major log.
    """
    p1, p2, p3, p4 = SC.q_cmd * np.array([-1, -1, -1, 1.0])
    tensor_t = np.ascontiguousarray(bilinear_tensor(np.diag(INERTIA)).T)
    inv, kp, kd, limit = (1.0 / INERTIA)[:, None], GAINS.kp[:, None], GAINS.kd[:, None], SC.torque_max_nm
    xt = np.concatenate([q0, w0], axis=1).T.copy()
    batch = xt.shape[1]
    log = np.empty((N + 1, 7, batch))

    def f(xt, accel):
        dxt = tensor_t @ (xt[4:, None, :] * xt[None, :, :]).reshape(21, batch)
        dxt[4:] += accel
        return dxt

    for k in range(N + 1):
        log[k] = xt
        if k == N:
            break
        q1, q2, q3, q4 = xt[:4]
        e = np.stack(
            (
                p4 * q1 + p1 * q4 + p2 * q3 - p3 * q2,
                p4 * q2 + p2 * q4 + p3 * q1 - p1 * q3,
                p4 * q3 + p3 * q4 + p1 * q2 - p2 * q1,
            )
        )
        e *= np.where(p4 * q4 - p1 * q1 - p2 * q2 - p3 * q3 < 0, -1.0, 1.0)
        accel = np.clip(-(kp * e + kd * xt[4:]), -limit, limit) * inv
        k1 = f(xt, accel)
        k2 = f(xt + 0.5 * DT * k1, accel)
        k3 = f(xt + 0.5 * DT * k2, accel)
        k4 = f(xt + DT * k3, accel)
        xt = xt + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xt[:4] /= np.sqrt(np.einsum("ib,ib->b", xt[:4], xt[:4]))
    return log[-1, :4].T


def run_naive(q0, w0):
    """Naive: textbook formulas with np.cross / einsum / Ω matrices at every stage."""
    qc = SC.q_cmd
    tensor = np.diag(INERTIA)
    inv = np.linalg.inv(tensor)
    x = np.concatenate([q0, w0], axis=1)
    log = []

    def omega_mat(w):
        z = np.zeros(w.shape[0])
        return np.array(
            [
                [z, w[:, 2], -w[:, 1], w[:, 0]],
                [-w[:, 2], z, w[:, 0], w[:, 1]],
                [w[:, 1], -w[:, 0], z, w[:, 2]],
                [-w[:, 0], -w[:, 1], -w[:, 2], z],
            ]
        ).transpose(2, 0, 1)

    def f(x, m):
        q, w = x[:, :4], x[:, 4:]
        qdot = 0.5 * np.einsum("bij,bj->bi", omega_mat(w), q)
        wdot = np.einsum("ij,bj->bi", inv, m - np.cross(w, np.einsum("ij,bj->bi", tensor, w)))
        return np.concatenate([qdot, wdot], axis=1)

    for k in range(N + 1):
        log.append(x.copy())
        if k == N:
            break
        q, w = x[:, :4], x[:, 4:]
        e_mat = np.array(
            [
                [qc[3], qc[2], -qc[1], -qc[0]],
                [-qc[2], qc[3], qc[0], -qc[1]],
                [qc[1], -qc[0], qc[3], -qc[2]],
                [qc[0], qc[1], qc[2], qc[3]],
            ]
        )
        qe = np.einsum("ij,bj->bi", e_mat, q)
        qe = np.where(qe[:, 3:] < 0, -qe, qe)
        m = np.clip(-(GAINS.kp * qe[:, :3] + GAINS.kd * w), -SC.torque_max_nm, SC.torque_max_nm)
        k1 = f(x, m)
        k2 = f(x + 0.5 * DT * k1, m)
        k3 = f(x + 0.5 * DT * k2, m)
        k4 = f(x + DT * k3, m)
        x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[:, :4] /= np.linalg.norm(x[:, :4], axis=1, keepdims=True)
    return np.stack(log, axis=1)[:, -1, :4]


def python_control_system():
    plant = to_nlsys(RigidBody(INERTIA))
    qc_conj = SC.q_cmd * np.array([-1, -1, -1, 1.0])

    def pd_out(t, x, u, params):
        return _pd(u[:4][None], u[4:][None], qc_conj)[0]

    pd = control.nlsys(
        None, pd_out, inputs=plant.output_labels, outputs=["torque[0]", "torque[1]", "torque[2]"], name="pd"
    )
    return control.interconnect(
        [plant, pd],
        inplist=[f"plant.disturbance[{i}]" for i in range(3)],
        outlist=plant.output_labels,
        name="loop",
        connections=[[f"plant.torque[{i}]", f"pd.torque[{i}]"] for i in range(3)]
        + [[f"pd.{lbl}", f"plant.{lbl}"] for lbl in plant.output_labels],
    )


def run_python_control(q0, w0, sys):
    t = np.linspace(0, T_FINAL, N + 1)
    finals = []
    for i in range(q0.shape[0]):
        res = control.input_output_response(sys, t, 0, np.concatenate([q0[i], w0[i]]))
        finals.append(res.outputs[:4, -1])
    return np.array(finals)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="record the table in benchmarks/RESULTS.md")
    parser.add_argument("--pc-runs", type=int, default=3, help="python-control runs timed (scaled to 200)")
    args = parser.parse_args()

    rows = {}
    for batch in (1, 200):
        q0, w0 = initial(batch)
        ref = run_fused(q0, w0)
        for label, func in (
            ("adcs_toolbox simulate", run_toolbox),
            ("hand-fused batched RK4", run_fused),
            ("naive per-step numpy", run_naive),
        ):
            out = func(q0, w0)
            assert np.abs(out - ref).max() < 1e-9, label
            rows.setdefault(label, {})[batch] = median_time(lambda: func(q0, w0), repeat=5 if batch == 1 else 3)
    sys = python_control_system()
    q0, w0 = initial(args.pc_runs)
    start = time.perf_counter()
    pc = run_python_control(q0, w0, sys)
    per_run = (time.perf_counter() - start) / args.pc_runs
    # python-control integrates the loop in continuous time (no ZOH): agreement to ~1e-3
    agree = np.rad2deg(attitude_angle(pc / np.linalg.norm(pc, axis=1, keepdims=True), run_fused(q0, w0))).max()
    rows["python-control input_output_response"] = {1: per_run, 200: 200 * per_run}

    ours = rows["adcs_toolbox simulate"]
    lines = [
        "## Closed loop: rigid body + quaternion PD, 20 s at 0.01 s (2000 RK4 steps)",
        "",
        f"Machine: {machine()}. Median of repeated runs, all measured in one run of "
        "`python benchmarks/bench_closed_loop.py --write`.",
        "",
        "| implementation | B = 1 [s] | B = 200 [s] | B = 200 per run [ms] | vs adcs_toolbox (B = 200) |",
        "|---|---|---|---|---|",
    ]
    for label, t in rows.items():
        note = f" (scaled from {args.pc_runs} runs)" if label.startswith("python-control") else ""
        lines.append(
            f"| {label}{note} | {t[1]:.3f} | {t[200]:.3f} | {1000 * t[200] / 200:.2f} | {t[200] / ours[200]:.2f}x |"
        )
    lines += [
        "",
        f"Block diagram / hand-fused loop: {ours[1] / rows['hand-fused batched RK4'][1]:.2f}x at B = 1, "
        f"{ours[200] / rows['hand-fused batched RK4'][200]:.2f}x at B = 200 (below 1x the blocks' compiled kernels — "
        "the rigid body's RK4 step and the PID, one per-run loop each — beat this numpy fusion of the same math; above "
        "1x it is the price of the blocks). Speed-up per run over python-control: "
        f"{rows['python-control input_output_response'][200] / ours[200]:.0f}x. "
        f"All numpy variants agree to 1e-9 on the final attitude; python-control (adaptive RK45, "
        f"continuous feedback without zero-order hold) ends within {agree:.1e} deg of the engine's final attitude.",
    ]
    table = "\n".join(lines)
    print(table)
    if args.write:
        write_section("closed_loop", table)


if __name__ == "__main__":
    main()
