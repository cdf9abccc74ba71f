"""The ``adcs-toolbox simulate`` job: one closed-loop run written to files."""

from __future__ import annotations

import io
import json
import warnings
from dataclasses import replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.core.validation import writable_path
from adcs_toolbox.experiments.catalogue.closed_loop import loop_spec
from adcs_toolbox.experiments.catalogue.systems import SystemSpec, build_system
from adcs_toolbox.experiments.scenarios.scenario import Scenario
from adcs_toolbox.plotting import plot_euler_and_torque
from adcs_toolbox.sim.engine import simulate
from adcs_toolbox.sim.result import SimulationResult
from adcs_toolbox.sim.result_export import columns

__all__ = ["simulate_job", "OUTPUT_FILES"]


OUTPUT_FILES = ("timeseries.csv", "metrics.json", "closed_loop.png")
"""The files :func:`simulate_job` writes into its folder."""


def _plot_png(result: SimulationResult, scenario: Scenario, spec: SystemSpec, feedback: str) -> bytes:
    """``closed_loop.png``'s bytes: the Euler angles and torques of run 0."""
    q, torque = result.signals["plant.q"], result.signals["controller.torque"]
    if spec.modulator == "pwpf":
        runs = {"command": (q[0], torque[0]), "thrusters": (q[0], result.signals["thrusters.torque"][0])}
    else:
        runs = {"PD": (q[0], torque[0])}
    fig = plot_euler_and_torque(
        result.time,
        runs,
        euler_cmd_deg=scenario.euler_cmd_deg,
        torque_limit=scenario.torque_max_nm,
        title=f"Quaternion PID on {feedback}, modulator {spec.modulator}, Table 2 case",
    )
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, dpi=120, format="png")
    finally:
        plt.close(fig)
    return buffer.getvalue()


def _timeseries_text(result: SimulationResult, spec: SystemSpec) -> str:
    """``timeseries.csv``: the logged signals with units in the headers, then the 3-2-1 Euler angles.

    Headers read as those of :meth:`SimulationResult.to_csv` (``run``, ``time [s]``,
    ``plant.omega[0] [rad/s]``, ...), followed by ``phi [deg]``, ``theta [deg]``,
    ``psi [deg]`` (:meth:`SimulationResult.euler_deg` of ``plant.q``), so
    :meth:`SimulationResult.read_csv` loads the file with its units.
    """
    import pandas as pd

    names = ["plant.q", "plant.omega", "controller.torque"]
    names += ["thrusters.torque", "pwpf.thruster_cmd"] if spec.modulator == "pwpf" else []
    data, units, _ = columns(result, names, qualified=True)
    frame = pd.DataFrame(
        {column if column == "run" else f"{column} [{units[column]}]": v for column, v in data.items()}
    )
    euler = result.euler_deg("plant.q").reshape(-1, 3)
    for i, angle in enumerate(("phi", "theta", "psi")):
        frame[f"{angle} [deg]"] = euler[:, i]
    return str(frame.to_csv(index=False))


def _write_bytes(path: Path, content: bytes) -> None:
    def writer(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(content)

    write_atomic(path, writer)


def _renamed(new: float | None, old: float | None, old_name: str, new_name: str) -> float | None:
    """A deprecated keyword's value, with a warning (the new keyword wins when both are given)."""
    if old is None:
        return new
    warnings.warn(f"`{old_name}` is deprecated since 0.2.0; use `{new_name}`.", DeprecationWarning, stacklevel=3)
    return old if new is None else new


def _report(
    result: SimulationResult, scenario: Scenario, spec: SystemSpec, *, seed: int, feedback: str, modulator: str,
    gains: PIDGains | None,
) -> dict:  # fmt: skip
    """``metrics.json``'s content: the run's settings and the metrics of run 0 (:func:`simulate_job`'s return)."""
    q, torque = result.signals["plant.q"], result.signals["controller.torque"]
    applied = result.signals["thrusters.torque"] if spec.modulator == "pwpf" else torque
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
        "settling_band_deg": metrics.SETTLING_BAND_DEG,
        "applied_fuel_Nms": metrics.fuel(applied, scenario.dt_s)[0].tolist(),
    }
    if spec.observer == "triad":  # the share of samples TRIAD had an attitude (0 all through an eclipse)
        report["attitude_valid_fraction"] = float(np.mean(result.signals["triad.att_valid"][0] > 0.5))
    return report


def simulate_job(
    out_dir: str | PathLike,
    *,
    t_final_s: float | None = None,
    dt_s: float | None = None,
    seed: int = 0,
    scenario: Scenario | None = None,
    feedback: str = "truth",
    modulator: str = "none",
    gains: PIDGains | None = None,
    progress: bool = True,
    t_final: float | None = None,
    dt: float | None = None,
) -> dict:
    """Run the PID closed loop and write ``timeseries.csv``, ``metrics.json``, ``closed_loop.png``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    t_final_s, dt_s : float, optional, keyword-only
        Override the scenario's duration and step (its ``t_final_s``, ``dt_s``), s.
    seed : int, keyword-only
        Master seed.
    scenario : Scenario, optional, keyword-only
        Default: the paper's Table 1/Table 2 case.
    feedback : {"truth", "sensors"}, keyword-only
        The controller reads true states, or TRIAD + gyro measurements.
    modulator : {"none", "pwpf"}, keyword-only
        Continuous torque, or PWPF + ON/OFF thrusters.
    gains : PIDGains, optional, keyword-only
        Controller gains (e.g. from ``tune-pid``); default the scenario's PD design.
    progress : bool, keyword-only
        Show a progress bar.
    t_final, dt : float, optional, keyword-only
        Deprecated (0.2.0) spellings of ``t_final_s`` and ``dt_s``.

    Returns
    -------
    dict
        The metrics written to ``metrics.json`` (fuel N·m·s, settling time s, overshoot,
        final error degrees, total variation N·m; with ``feedback="sensors"`` also
        ``attitude_valid_fraction``, the fraction of samples with a valid TRIAD estimate, 0-1).
    """
    t_final_s = _renamed(t_final_s, t_final, "t_final", "t_final_s")
    dt_s = _renamed(dt_s, dt, "dt", "dt_s")
    scenario = Scenario() if scenario is None else scenario
    changes: dict[str, Any] = {k: v for k, v in (("t_final_s", t_final_s), ("dt_s", dt_s)) if v is not None}
    scenario = replace(scenario, **changes) if changes else scenario
    spec = loop_spec(feedback, modulator)
    out = writable_path(out_dir, "out_dir")
    for name in OUTPUT_FILES:  # an existing folder or a read-only file in its place is refused before the run
        writable_path(out / name, "out_dir", kind="file")
    diagram = build_system(spec, scenario, gains=gains)
    result = simulate(diagram, scenario.t_final_s, scenario.dt_s, seed=seed, progress=progress, scenario=scenario)
    report = _report(result, scenario, spec, seed=seed, feedback=feedback, modulator=modulator, gains=gains)
    # every output is made in memory first (the strict JSON refuses what it cannot write), then written:
    # a failure leaves the folder as it was, never a new CSV beside an older run's metrics and plot
    contents = {
        "timeseries.csv": _timeseries_text(result, spec).encode("utf-8"),
        # strict JSON: a run that did not settle is null ("not settled"), never Infinity
        "metrics.json": (json.dumps(metrics.json_ready(report), indent=2, allow_nan=False) + "\n").encode("utf-8"),
        "closed_loop.png": _plot_png(result, scenario, spec, feedback),
    }
    out.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES:
        _write_bytes(out / name, contents[name])
    return report
