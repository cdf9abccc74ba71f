"""The reproduction's steps; each a function a notebook can call, each writing into ``out``.

Every step has the signature ``step(cfg, out, progress) -> dict``:

Parameters
----------
cfg : ReproConfig
    The settings.
out : pathlib.Path
    The reproduction folder (inputs of earlier steps are read from it, outputs written to it).
progress : bool
    Show progress bars.

Returns
-------
dict
    A JSON-ready summary for the manifest.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from adcs_toolbox.anfis.model import ANFISRegressor
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.design.cost import training_conditions
from adcs_toolbox.design.tradeoff import Design, design_sweep, evaluate_designs, run_metrics
from adcs_toolbox.experiments.datasets import generate_observer_data, held_out_seed, pid_teacher_data
from adcs_toolbox.experiments.models import load_models, model_path
from adcs_toolbox.experiments.montecarlo_job import paper_study
from adcs_toolbox.experiments.reproduce.config import PAPER_UNCERTAIN_INERTIA, ReproConfig
from adcs_toolbox.experiments.reproduce.results import (
    CONDITIONS,
    Evaluation,
    PWPFComparison,
    PWPFRun,
    RunMetrics,
    RunRecord,
    save_npz,
    tradeoff_table,
)
from adcs_toolbox.experiments.systems import PAPER_SYSTEMS, build_system, paper_system
from adcs_toolbox.experiments.tune_job import tune_job
from adcs_toolbox.sim.engine import simulate

__all__ = [
    "tune",
    "controller_data",
    "train_controller",
    "train_observer",
    "train_integrated",
    "evaluate",
    "pwpf",
    "monte_carlo",
    "CONDITIONS",
    "load_models",
    "MONTE_CARLO_SYSTEMS",
    "BASELINE",
    "TABLE_SYSTEMS",
    "tradeoff",
    "baseline_gains",
]

MONTE_CARLO_SYSTEMS = ("integrated ANFIS", "PID", "EKF + PID")  # §5.3 reports the first; the others as baselines
BASELINE = "PD baseline"  # the tables' classical baseline beside the paper-literal PID (docs/errata.md)
TABLE_SYSTEMS = (*PAPER_SYSTEMS, BASELINE)
_PWPF_SYSTEMS = ("PID", "ANFIS")  # Figures 11-12


def tune(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 1: casadi-optimal PID on ``n_training`` initial conditions (Table 2 not among them).

    Parameters and returns as in the module docstring; writes ``gains.json`` and ``gains.report.json``.
    """
    return tune_job(
        out / "gains.json",
        scenario=cfg.scenario,
        n_conditions=cfg.n_training,
        seed=cfg.seed,
        structure=cfg.teacher_structure,
        progress=progress,
    )


def controller_data(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 2: PID closed loops, 15 initial conditions x 20 s x 0.01 s: inputs (q_e, ω), output M_c (§4.1).

    Parameters and returns as in the module docstring; writes ``pid_data.npz``.
    """
    gains = PIDGains.load(out / "gains.json")
    arrays = {}
    for label, seed, n in (
        ("train", cfg.seed, cfg.n_training),
        ("val", held_out_seed(cfg.seed), cfg.n_validation),
    ):
        data = pid_teacher_data(cfg.scenario, gains, n, seed=seed)
        arrays[f"X_{label}"] = data.controller_features
        arrays[f"Y_{label}"] = data.torque
        arrays[f"F_{label}"] = data.sensor_features
    save_npz(out / "pid_data.npz", arrays)
    return {"samples_train": int(arrays["X_train"].shape[0]), "samples_val": int(arrays["X_val"].shape[0])}


def _fit_and_save(x, y, xv, yv, rules: int, cfg: ReproConfig, path: Path) -> tuple:
    """Fit an FCM-initialised Gaussian ANFIS with checking data, save it; ``(model, fit report)``."""
    model = ANFISRegressor(
        init="fcm", n_rules=rules, mf="gauss", epochs=cfg.epochs, validation_data=(xv, yv), random_state=cfg.seed
    ).fit(x, y)
    model.save(path)

    def rmse(a, b):
        return float(np.sqrt(np.mean((model.predict(a) - b) ** 2)))

    return model, {
        "rules": int(model.n_rules_),
        "epochs_run": int(model.train_error_.size - 1),
        "best_epoch": int(model.best_epoch_),
        "train_rmse": rmse(x, y),
        "validation_rmse": rmse(xv, yv),
    }


def _train_on_pid_data(cfg: ReproConfig, out: Path, features: str, rules: int, name: str) -> dict:
    """Fit a torque model on the PID closed-loop data, from the feature set ``X`` or ``F``."""
    with np.load(out / "pid_data.npz", allow_pickle=False) as d:
        x, y, xv, yv = d[f"{features}_train"], d["Y_train"], d[f"{features}_val"], d["Y_val"]
    return _fit_and_save(x, y, xv, yv, rules, cfg, model_path(out, name))[1]


def train_controller(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3a: the ANFIS controller (6 inputs q_e, ω -> 3 torques), held-out validation runs.

    Parameters and returns as in the module docstring; writes ``anfis_controller.npz``.
    """
    return _train_on_pid_data(cfg, out, "X", cfg.controller_rules, "controller")


def train_observer(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3b: the ANFIS observer (15 sensor features -> δθ, ω) on many situations along the orbit.

    Parameters and returns as in the module docstring; writes ``anfis_observer.npz``.
    """
    sc = cfg.scenario
    n = sc.sensors
    kwargs: dict[str, Any] = dict(
        mag_noise_nT=n.mag_noise_nT, sun_noise_deg=n.sun_noise_deg, gyro_noise_radps=n.gyro_noise_radps
    )
    x, y = generate_observer_data(
        sc.orbit,
        sc.epoch,
        sc.q_cmd,
        n_times=cfg.observer_times,
        per_time=cfg.observer_per_time,
        seed=cfg.seed,
        **kwargs,
    )
    xv, yv = generate_observer_data(
        sc.orbit,
        sc.epoch,
        sc.q_cmd,
        n_times=max(cfg.observer_times // 3, 2),
        per_time=cfg.observer_per_time // 2,
        seed=held_out_seed(cfg.seed),
        **kwargs,
    )
    model, report = _fit_and_save(x, y, xv, yv, cfg.observer_rules, cfg, model_path(out, "observer"))
    err = np.rad2deg(np.linalg.norm(model.predict(xv)[:, :3] - yv[:, :3], axis=1))
    report["validation_attitude_error_deg_rms"] = float(np.sqrt(np.mean(err**2)))
    return report


def train_integrated(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3c: the integrated ANFIS (15 noisy sensor features -> 3 torques) from the PID closed loops.

    Parameters and returns as in the module docstring; writes ``anfis_integrated.npz``.
    """
    return _train_on_pid_data(cfg, out, "F", cfg.integrated_rules, "integrated")


def _condition_inertia(cfg: ReproConfig, condition: str) -> tuple:
    return PAPER_UNCERTAIN_INERTIA if condition == "uncertainty" else cfg.scenario.inertia_kgm2


def baseline_gains(cfg: ReproConfig) -> PIDGains:
    """The tables' classical baseline: the scenario's PD (ω_n, ζ of the Scenario, 0.7 rad/s and 0.9 by default).

    Parameters
    ----------
    cfg : ReproConfig
        The settings.

    Returns
    -------
    PIDGains
    """
    sc = cfg.scenario
    return PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta)


def _table_system(name: str, noisy: bool, gains: PIDGains, cfg: ReproConfig) -> tuple:
    """``(spec, gains)`` of a table row: a paper system with the teacher's gains, or the PD baseline."""
    if name == BASELINE:
        return replace(paper_system("PID", noisy=noisy), name=BASELINE), baseline_gains(cfg)
    return paper_system(name, noisy=noisy), gains


def evaluate(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 4: Table 2 case, three conditions, every system: metrics and time histories (Tables 3–4, Figs 7–10).

    Parameters and returns as in the module docstring; writes :class:`Evaluation` files.
    """
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    sc = cfg.scenario
    runs = {}
    for condition in CONDITIONS:
        for system in TABLE_SYSTEMS:
            spec, system_gains = _table_system(system, condition == "noise", gains, cfg)
            inertia = _condition_inertia(cfg, condition)
            diagram = build_system(spec, sc, gains=system_gains, models=models, inertia=inertia)
            res = simulate(diagram, sc.t_final_s, sc.dt_s, seed=cfg.seed, on_nonfinite="mark")
            runs[(condition, system)] = RunRecord(
                RunMetrics.of(res, sc.q_cmd, "controller.torque"),
                res.signals["plant.q"][0],
                res.signals["controller.torque"][0],
            )
    Evaluation(time=res.time, runs=runs).save(out)
    return {"runs": len(runs)}


def pwpf(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 5: PID and ANFIS through the PWPF modulator and ON/OFF thrusters (Figures 11–12).

    Parameters and returns as in the module docstring; writes :class:`PWPFComparison` files.
    """
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    sc = cfg.scenario
    runs = {}
    for system in _PWPF_SYSTEMS:
        spec = paper_system(system, noisy=False, modulator="pwpf")
        res = simulate(
            build_system(spec, sc, gains=gains, models=models),
            sc.t_final_s,
            sc.dt_s,
            seed=cfg.seed,
            on_nonfinite="mark",
        )
        thruster_cmd = res.signals["thruster_cmd"][0]
        runs[system] = PWPFRun(
            commanded=RunMetrics.of(res, sc.q_cmd, "controller.torque"),
            applied=RunMetrics.of(res, sc.q_cmd, "thrusters.torque"),
            pulses=int((np.diff(np.abs(thruster_cmd), axis=0) > 0).sum()),
            q=res.signals["plant.q"][0],
            thruster_cmd=thruster_cmd,
            torque_cmd=res.signals["controller.torque"][0],
        )
    PWPFComparison(time=res.time, runs=runs).save(out)
    return {"systems": len(runs)}


def monte_carlo(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 6: §5.3 Monte Carlo: Euler angles ±15°, sensor noise, inertia ±1 kg·m² (physical draws only).

    Parameters and returns as in the module docstring; writes ``monte_carlo.csv``.
    """
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    tables = []
    for system in MONTE_CARLO_SYSTEMS:
        study = paper_study(
            system,
            cfg.scenario,
            gains,
            models,
            seed=cfg.monte_carlo_seed,
            euler_deg=cfg.mc_euler_deg,
            inertia_kgm2=cfg.mc_inertia_kgm2,
        )
        tables.append(study.run(cfg.mc_runs, chunk_size=cfg.mc_runs, progress=progress).table.assign(system=system))
    frame = pd.concat(tables, ignore_index=True)
    write_atomic(out / "monte_carlo.csv", lambda tmp: frame.to_csv(tmp, index=False))
    return {"runs": cfg.mc_runs, "inertia_redrawn": int(tables[0]["inertia_redraws"].sum())}


def _monte_carlo_starts(cfg: ReproConfig, out: Path) -> tuple:
    """The Monte Carlo's initial attitudes and inertias (from ``monte_carlo.csv``), then the Table 2 case.

    Returns ``(inertia (n+1, 3), q0 (n+1, 4), omega0 (n+1, 3))``; row ``n`` is Table 2.
    """
    mc = pd.read_csv(out / "monte_carlo.csv")
    mc = mc[mc["system"] == mc["system"].iloc[0]].sort_values("run")
    sc = cfg.scenario
    inertia = np.vstack((mc[[f"inertia[{i}]" for i in range(3)]].to_numpy(), sc.inertia_kgm2))
    q0 = np.vstack((mc[[f"q0[{i}]" for i in range(4)]].to_numpy(), sc.q0))
    return inertia, q0, np.tile(sc.omega0_radps, (q0.shape[0], 1))


def _designs(cfg: ReproConfig, out: Path) -> list:
    """The sweep: the teacher, the PD grid (with the baseline), LQR, and casadi tunings at the fuel weights."""
    sc = cfg.scenario
    teacher = Design(f"PID teacher ({cfg.teacher_structure}, λ=0)", "tuned PID", PIDGains.load(out / "gains.json"))
    q0, w0 = training_conditions(cfg.n_training, seed=cfg.seed)
    return design_sweep(
        sc.inertia_kgm2,
        sc.q_cmd,
        q0,
        w0,
        sc.torque_max_nm,
        omega_ns=cfg.tradeoff_omega_ns,
        zetas=cfg.tradeoff_zetas,
        lqr_weights=cfg.tradeoff_lqr_weights,
        fuel_weights=cfg.tradeoff_fuel_weights,
        tuned_pid_structure=cfg.teacher_structure if cfg.tradeoff_tuned_pid else None,
        first=(teacher,),
        t_final=sc.t_final_s,
        dt=sc.dt_s,
    )


def _system_runs(cfg: ReproConfig, out: Path, starts: tuple) -> pd.DataFrame:
    """Every table system (noise-free sensors, as Table 3's nominal case) on the same starts."""
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    sc = cfg.scenario
    frames = []
    for name in TABLE_SYSTEMS:
        spec, system_gains = _table_system(name, False, gains, cfg)
        diagram = build_system(spec, sc, gains=system_gains, models=models, inertia=starts[0], q0=starts[1])
        res = simulate(diagram, sc.t_final_s, sc.dt_s, batch=starts[1].shape[0], seed=cfg.seed, on_nonfinite="mark")
        values = run_metrics(
            res.signals["plant.q"], res.signals["controller.torque"], res.time, sc.q_cmd, cfg.settling_band_deg
        )
        feedback = "noise-free sensors" if spec.uses_sensors else "true state"
        frames.append(
            pd.DataFrame({"design": name, "run": np.arange(starts[1].shape[0]), **values}).assign(feedback=feedback)
        )
    return pd.concat(frames, ignore_index=True)


def tradeoff(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 7: every classical design and every system on the Monte Carlo starts; the fuel–settling front.

    Parameters and returns as in the module docstring; writes ``tradeoff.csv`` (one row per
    design or system: fuel and settling over the Monte Carlo starts and on the Table 2 case,
    whether it is on the non-dominated front of the designs).
    """
    sc = cfg.scenario
    starts = _monte_carlo_starts(cfg, out)
    designs = _designs(cfg, out)
    runs = evaluate_designs(
        designs,
        starts[0],
        starts[1],
        starts[2],
        sc.q_cmd,
        sc.torque_max_nm,
        t_final=sc.t_final_s,
        dt=sc.dt_s,
        band_deg=cfg.settling_band_deg,
    )
    frame = tradeoff_table(designs, runs, _system_runs(cfg, out, starts), starts[1].shape[0] - 1)
    write_atomic(out / "tradeoff.csv", lambda tmp: frame.to_csv(tmp, index=False))
    front = frame[frame["on_front"]]
    return {"designs": len(designs), "runs_per_design": int(starts[1].shape[0]), "front": int(len(front))}
