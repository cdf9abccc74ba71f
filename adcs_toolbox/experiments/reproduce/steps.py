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

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from adcs_toolbox.anfis.model import ANFISRegressor
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.io import write_atomic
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
    _save_npz,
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
]

MONTE_CARLO_SYSTEMS = ("integrated ANFIS", "PID", "EKF + PID")  # §5.3 reports the first; the others as baselines
_PWPF_SYSTEMS = ("PID", "ANFIS")  # Figures 11-12


def tune(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 1: casadi-optimal PID on ``n_training`` initial conditions (Table 2 not among them).

    Parameters and returns as in the module docstring; writes ``gains.json`` and ``gains.report.json``.
    """
    return tune_job(
        out / "gains.json", scenario=cfg.scenario, n_conditions=cfg.n_training, seed=cfg.seed, progress=progress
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
    _save_npz(out / "pid_data.npz", arrays)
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


def evaluate(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 4: Table 2 case, three conditions, every system: metrics and time histories (Tables 3–4, Figs 7–10).

    Parameters and returns as in the module docstring; writes :class:`Evaluation` files.
    """
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    sc = cfg.scenario
    runs = {}
    for condition in CONDITIONS:
        for system in PAPER_SYSTEMS:
            spec = paper_system(system, noisy=condition == "noise")
            diagram = build_system(spec, sc, gains=gains, models=models, inertia=_condition_inertia(cfg, condition))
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
