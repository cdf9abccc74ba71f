"""The ``adcs-toolbox estimate`` job: QUEST, the MEKF and the ANFIS observer on one sensor stream."""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.anfis.model import ANFISRegressor
from adcs_toolbox.core.attitude import unit_vectors
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.core.validation import positive_int, writable_path
from adcs_toolbox.estimation.anfis_observer import ERROR_FEATURES, PREMISE_FEATURES
from adcs_toolbox.estimation.quest import q_method
from adcs_toolbox.experiments.datasets import generate_observer_data
from adcs_toolbox.experiments.scenario import Scenario
from adcs_toolbox.experiments.systems import SystemSpec, build_system, mag_direction_noise_rad
from adcs_toolbox.sim.engine import simulate

__all__ = ["estimate_job"]


# the PD flies the Table 2 manoeuvre on true states; the MEKF and the ANFIS observer ride along
_SPEC = SystemSpec("pid", "truth", monitors=("ekf", "anfis"), name="PD on truth, observers alongside")


def _observer_model(sc: Scenario, model_path: str | PathLike | None, seed: int) -> ANFISRegressor:
    """A saved ANFIS observer, or one trained here on a small data set."""
    if model_path is not None:
        return ANFISRegressor.load(model_path)
    n = sc.sensors
    x, y = generate_observer_data(
        sc.orbit,
        sc.epoch,
        sc.q_cmd,
        n_times=12,
        per_time=300,
        seed=seed,
        mag_noise_nT=n.mag_noise_nT,
        sun_noise_deg=n.sun_noise_deg,
        gyro_noise_radps=n.gyro_noise_radps,
    )
    model = ANFISRegressor(
        init="fcm",
        n_rules=12,
        mf="gauss",
        epochs=10,
        optimizer="lbfgs",
        fit_intercept=False,
        consequent_inputs=ERROR_FEATURES,
        premise_inputs=PREMISE_FEATURES,
        random_state=seed,
    )
    return model.fit(x, y)


def _plot(out: Path, time: np.ndarray, errors: dict, runs: int) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for name, err in errors.items():
        ax.semilogy(time, np.maximum(err.mean(axis=0), 1e-6), label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"attitude error, mean of {runs} runs [deg]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    write_atomic(out / "estimate.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def estimate_job(
    out_dir: str | PathLike,
    *,
    scenario: Scenario | None = None,
    model_path: str | PathLike | None = None,
    runs: int = 20,
    seed: int = 0,
    progress: bool = True,
) -> dict:
    """Run the three observers on the same noisy readings and write ``estimate.json`` and ``estimate.png``.

    The spacecraft flies the Table 2 manoeuvre under the PD on true states (so the
    attitude moves); ``runs`` noise realisations are simulated at once. QUEST (the q-method
    with weights 1/σ²) works sample by sample, the MEKF filters the stream, the ANFIS
    observer maps each sample's readings (trained here unless ``model_path`` names a saved
    model, e.g. ``out/reproduce/anfis_observer.npz``).

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    scenario : Scenario, optional, keyword-only
        Default: the paper's Table 1/Table 2 case.
    model_path : path-like, optional, keyword-only
        A saved ANFIS observer (default: train one here).
    runs : int, keyword-only
        Noise realisations, simulated as one batch.
    seed : int, keyword-only
        Master seed (noise, and the observer's data when trained here).
    progress : bool, keyword-only
        Show a progress bar.

    Returns
    -------
    dict
        Per observer: attitude error (deg) RMS / max / final, averaged over runs, the
        first second skipped (filter convergence), and the rate error RMS (rad/s).
    """
    runs = positive_int(runs, "runs")
    out = writable_path(out_dir, "out_dir")
    sc = Scenario() if scenario is None else scenario
    models = {"observer": _observer_model(sc, model_path, seed)}
    res = simulate(
        build_system(_SPEC, sc, models=models), sc.t_final_s, sc.dt_s, batch=runs, seed=seed, progress=progress
    )
    s = res.signals
    truth, rate = s["plant.q"], s["plant.omega"]
    body = np.stack((s["sun_body"], s["mag_dir"]), axis=-2)
    ref = np.stack((unit_vectors(s["sun_eci"]), unit_vectors(s["mag_eci"])), axis=-2)
    weights = (
        1.0 / np.array([np.deg2rad(sc.sensors.sun_noise_deg), mag_direction_noise_rad(sc.sensors.mag_noise_nT)]) ** 2
    )
    estimates = {
        "QUEST (q-method)": (q_method(body, ref, weights), s["omega_meas"]),
        "MEKF (one numba kernel per run; filterpy is its reference)": (s["ekf.q_est"], s["ekf.omega_est"]),
        "ANFIS observer": (s["anfis_observer.q_est"], s["anfis_observer.omega_est"]),
    }
    skip = int(round(1.0 / sc.dt_s))
    report: dict[str, Any] = {}
    errors = {}
    for name, (q_est, w_est) in estimates.items():
        err = metrics.attitude_error_deg(q_est, truth)
        errors[name] = err
        summary = metrics.error_summary(err, skip=skip)
        report[name] = {f"attitude_{k}_deg": float(v.mean()) for k, v in summary.items()}
        report[name]["rate_rms_radps"] = float(metrics.error_summary(w_est - rate, skip=skip)["rms"].mean())
    best = min(report, key=lambda k: report[k]["attitude_rms_deg"])
    report["best_attitude_rms"] = best
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "estimate.json", json.dumps(report, indent=2) + "\n")
    _plot(out, res.time, errors, runs)
    return report
