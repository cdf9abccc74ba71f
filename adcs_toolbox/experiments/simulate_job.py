"""The ``adcs-toolbox simulate`` job: one closed-loop run written to files."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.attitude import quat_to_euler321
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.experiments.closed_loop import run_pd_loop
from adcs_toolbox.experiments.scenario import Scenario
from adcs_toolbox.plotting import plot_euler_and_torque

__all__ = ["simulate_job"]


def simulate_job(
    out_dir,
    *,
    t_final: float | None = None,
    dt: float | None = None,
    seed: int = 0,
    scenario: Scenario | None = None,
    feedback: str = "truth",
    modulator: str = "none",
    gains: PIDGains | None = None,
    progress: bool = True,
) -> dict:
    """Run the default closed loop and write ``timeseries.csv``, ``metrics.json``, ``closed_loop.png``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    t_final, dt : float, optional
        Override the scenario's duration and step, s.
    seed : int
        Master seed.
    scenario : Scenario, optional
        Default: the paper's Table 1/Table 2 case.
    feedback : {"truth", "sensors"}
        The controller reads true states, or TRIAD + gyro measurements.
    modulator : {"none", "pwpf"}
        Continuous torque, or PWPF + ON/OFF thrusters.
    gains : PIDGains, optional
        Controller gains (e.g. from ``tune-pid``); default the scenario's PD design.
    progress : bool
        Show a progress bar.

    Returns
    -------
    dict
        The metrics written to ``metrics.json``.
    """
    scenario = Scenario() if scenario is None else scenario
    changes = {k: v for k, v in (("t_final_s", t_final), ("dt_s", dt)) if v is not None}
    scenario = replace(scenario, **changes) if changes else scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = run_pd_loop(scenario, gains=gains, feedback=feedback, modulator=modulator, seed=seed, progress=progress)
    q, torque = result.signals["plant.q"], result.signals["controller.torque"]
    applied = result.signals["thrusters.torque"] if modulator == "pwpf" else torque
    summary = metrics.closed_loop_summary(q, torque, result.time, scenario.q_cmd)
    report = {
        "scenario": scenario.to_dict(),
        "seed": seed,
        "feedback": feedback,
        "modulator": modulator,
        "gains": (gains.to_dict() if gains is not None else None),
        "axes": ["x/phi", "y/theta", "z/psi"],
        **{k: v[0].tolist() for k, v in summary.items()},
        "fuel_total_Nms": float(summary["fuel_Nms"][0].sum()),
        "applied_fuel_Nms": metrics.fuel(applied, scenario.dt_s)[0].tolist(),
    }
    frame = result.to_dataframe(
        ["plant.q", "plant.omega", "controller.torque"]
        + (["thrusters.torque", "pwpf.thruster_cmd"] if modulator == "pwpf" else [])
    )
    euler = np.rad2deg(quat_to_euler321(q[0]))
    for i, name in enumerate(("phi_deg", "theta_deg", "psi_deg")):
        frame[name] = euler[:, i]
    write_atomic(out / "timeseries.csv", lambda tmp: frame.to_csv(tmp, index=False))
    write_text_atomic(out / "metrics.json", json.dumps(report, indent=2) + "\n")
    runs = {"command": (q[0], torque[0])} if modulator == "pwpf" else {"PD": (q[0], torque[0])}
    if modulator == "pwpf":
        runs["thrusters"] = (q[0], applied[0])
    fig = plot_euler_and_torque(
        result.time,
        runs,
        euler_cmd_deg=scenario.euler_cmd_deg,
        torque_limit=scenario.torque_max_nm,
        title=f"Quaternion PID on {feedback}, modulator {modulator}, Table 2 case",
    )
    write_atomic(out / "closed_loop.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    import matplotlib.pyplot as plt

    plt.close(fig)
    return report
