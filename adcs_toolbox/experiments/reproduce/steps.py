"""The reproduction's steps; each a function a notebook can call, each writing into ``out``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from adcs_toolbox import metrics
from adcs_toolbox.anfis.model import ANFISRegressor
from adcs_toolbox.controllers.anfis_controller import controller_features
from adcs_toolbox.design.cost import training_conditions
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.controllers.pid import QuaternionPID
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.dynamics.rigid_body import RigidBody
from adcs_toolbox.estimation.anfis_observer import generate_observer_data, observer_features
from adcs_toolbox.experiments.closed_loop import sensor_blocks
from adcs_toolbox.experiments.reproduce.config import PAPER_UNCERTAIN_INERTIA, ReproConfig
from adcs_toolbox.experiments.reproduce.systems import SYSTEMS, system_diagram
from adcs_toolbox.experiments.tune_job import tune_job
from adcs_toolbox.sim.diagram import Diagram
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
]

CONDITIONS = ("nominal", "noise", "uncertainty")


def _save_npz(path: Path, **arrays) -> None:
    def writer(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    write_atomic(path, writer)


def _json(path: Path, data) -> None:
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")


def tune(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 1: casadi-optimal PID on ``n_training`` initial conditions (Table 2 not among them)."""
    return tune_job(
        out / "gains.json", scenario=cfg.scenario, n_conditions=cfg.n_training, seed=cfg.seed, progress=progress
    )


def _pid_runs(cfg: ReproConfig, gains: PIDGains, q0, w0, *, sensors: bool, seed: int):
    sc = cfg.scenario
    blocks = [RigidBody(sc.inertia_kgm2, q0, w0), QuaternionPID(gains, sc.q_cmd, sc.torque_max_nm)]
    if sensors:  # the teacher acts on true states while the (noisy) sensors record what it would see
        blocks += sensor_blocks(sc)
    res = simulate(Diagram(blocks), sc.t_final_s, sc.dt_s, batch=q0.shape[0], seed=seed)
    return res.signals


def controller_data(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 2: PID closed loops, 15 initial conditions x 20 s x 0.01 s: inputs (q_e, ω), output M_c (§4.1)."""
    gains = PIDGains.load(out / "gains.json")
    arrays = {}
    for label, seed in (("train", cfg.seed), ("val", cfg.seed + 1000)):
        n = cfg.n_training if label == "train" else cfg.n_validation
        q0, w0 = training_conditions(n, seed=seed)
        s = _pid_runs(cfg, gains, q0, w0, sensors=True, seed=seed)
        arrays[f"X_{label}"] = controller_features(s["plant.q"], s["plant.omega"], cfg.scenario.q_cmd).reshape(-1, 6)
        arrays[f"Y_{label}"] = s["controller.torque"].reshape(-1, 3)
        arrays[f"F_{label}"] = observer_features(
            s["sun_body"].reshape(-1, 3),
            s["mag_dir"].reshape(-1, 3),
            s["sun_eci"].reshape(-1, 3),
            s["mag_eci"].reshape(-1, 3),
            s["omega_meas"].reshape(-1, 3),
            cfg.scenario.q_cmd,
        )
    _save_npz(out / "pid_data.npz", **arrays)
    return {"samples_train": int(arrays["X_train"].shape[0]), "samples_val": int(arrays["X_val"].shape[0])}


def _fit_and_save(x, y, xv, yv, rules: int, cfg: ReproConfig, path: Path) -> tuple:
    """Fit an FCM-initialised Gaussian ANFIS with checking data, save it; ``(model, fit report)``."""
    model = ANFISRegressor(
        init="fcm", n_rules=rules, mf="gauss", epochs=cfg.epochs, validation_data=(xv, yv), random_state=cfg.seed
    ).fit(x, y)
    model.save(path)
    rmse = lambda a, b: float(np.sqrt(np.mean((model.predict(a) - b) ** 2)))  # noqa: E731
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
    return _fit_and_save(x, y, xv, yv, rules, cfg, out / f"anfis_{name}.npz")[1]


def train_controller(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3a: the ANFIS controller (6 inputs q_e, ω -> 3 torques), held-out validation runs."""
    return _train_on_pid_data(cfg, out, "X", cfg.controller_rules, "controller")


def train_observer(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3b: the ANFIS observer (15 sensor features -> δθ, ω) on many situations along the orbit."""
    sc = cfg.scenario
    n = sc.sensors
    kwargs = dict(mag_noise_nT=n.mag_noise_nT, sun_noise_deg=n.sun_noise_deg, gyro_noise_radps=n.gyro_noise_radps)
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
        seed=cfg.seed + 1000,
        **kwargs,
    )
    model, report = _fit_and_save(x, y, xv, yv, cfg.observer_rules, cfg, out / "anfis_observer.npz")
    err = np.rad2deg(np.linalg.norm(model.predict(xv)[:, :3] - yv[:, :3], axis=1))
    report["validation_attitude_error_deg_rms"] = float(np.sqrt(np.mean(err**2)))
    return report


def train_integrated(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 3c: the integrated ANFIS (15 noisy sensor features -> 3 torques) from the PID closed loops."""
    return _train_on_pid_data(cfg, out, "F", cfg.integrated_rules, "integrated")


def load_models(out: Path) -> dict:
    """The three fitted ANFIS models of a reproduction folder."""
    return {name: ANFISRegressor.load(out / f"anfis_{name}.npz") for name in ("controller", "observer", "integrated")}


def _condition(cfg: ReproConfig, condition: str) -> dict:
    noisy = condition == "noise"
    inertia = PAPER_UNCERTAIN_INERTIA if condition == "uncertainty" else cfg.scenario.inertia_kgm2
    return {"noisy": noisy, "inertia": inertia}


def _run_metrics(res, cfg: ReproConfig, torque_signal: str) -> dict:
    s = metrics.closed_loop_summary(res.signals["plant.q"], res.signals[torque_signal], res.time, cfg.scenario.q_cmd)
    return {k: v.tolist() for k, v in s.items()} | {"fuel_total_Nms": s["fuel_Nms"].sum(axis=1).tolist()}


def evaluate(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 4: Table 2 case, three conditions, every system: metrics and time histories (Tables 3–4, Figs 7–10)."""
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    results, series = {}, {}
    for condition in CONDITIONS:
        c = _condition(cfg, condition)
        for system in SYSTEMS:
            d = system_diagram(system, cfg.scenario, gains=gains, models=models, noisy=c["noisy"], inertia=c["inertia"])
            res = simulate(d, cfg.scenario.t_final_s, cfg.scenario.dt_s, seed=cfg.seed, on_nonfinite="mark")
            key = f"{condition}|{system}"
            results[key] = {"failed": bool(res.failed[0]), **_run_metrics(res, cfg, "controller.torque")}
            series[f"{key}|q"] = res.signals["plant.q"][0]
            series[f"{key}|torque"] = res.signals["controller.torque"][0]
    series["time"] = res.time
    _json(out / "evaluation.json", results)
    _save_npz(out / "evaluation_series.npz", **series)
    return {"runs": len(results)}


def pwpf(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 5: PID and ANFIS through the PWPF modulator and ON/OFF thrusters (Figures 11–12)."""
    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    results, series = {}, {}
    for system in ("PID", "ANFIS"):
        d = system_diagram(system, cfg.scenario, gains=gains, models=models, noisy=False, modulator=True)
        res = simulate(d, cfg.scenario.t_final_s, cfg.scenario.dt_s, seed=cfg.seed, on_nonfinite="mark")
        results[system] = {
            "commanded": _run_metrics(res, cfg, "controller.torque"),
            "applied": _run_metrics(res, cfg, "thrusters.torque"),
            "pulses": int((np.diff(np.abs(res.signals["thruster_cmd"][0]), axis=0) > 0).sum()),
        }
        series[f"{system}|q"] = res.signals["plant.q"][0]
        series[f"{system}|thruster_cmd"] = res.signals["thruster_cmd"][0]
        series[f"{system}|torque_cmd"] = res.signals["controller.torque"][0]
    series["time"] = res.time
    _json(out / "pwpf.json", results)
    _save_npz(out / "pwpf_series.npz", **series)
    return {"systems": 2}


def monte_carlo(cfg: ReproConfig, out: Path, progress: bool) -> dict:
    """Step 6: §5.3 Monte Carlo: Euler angles ±15°, sensor noise, inertia ±1 kg·m² (physical draws only)."""
    from adcs_toolbox.experiments.montecarlo_job import paper_study

    gains, models = PIDGains.load(out / "gains.json"), load_models(out)
    tables = []
    for system in ("integrated ANFIS", "PID", "EKF + PID"):
        study = paper_study(
            system,
            cfg.scenario,
            gains,
            models,
            seed=cfg.seed + 7,
            euler_deg=cfg.mc_euler_deg,
            inertia_kgm2=cfg.mc_inertia_kgm2,
        )
        tables.append(study.run(cfg.mc_runs, chunk_size=cfg.mc_runs, progress=progress).table.assign(system=system))
    frame = pd.concat(tables, ignore_index=True)
    write_atomic(out / "monte_carlo.csv", lambda tmp: frame.to_csv(tmp, index=False))
    return {"runs": cfg.mc_runs, "inertia_redrawn": int(tables[0]["inertia_redraws"].sum())}
