"""The §5.3 Monte Carlo as a :class:`~adcs_toolbox.sim.montecarlo.MonteCarlo` study, and its command."""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.dynamics.dispersion import first_physical
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.experiments.reproduce.systems import SYSTEMS, system_diagram
from adcs_toolbox.experiments.scenario import Scenario
from adcs_toolbox.sim.montecarlo import MonteCarlo, MonteCarloResult, summary_statistics

__all__ = ["paper_study", "sample_paper_dispersions", "montecarlo_job", "SYSTEM_CHOICES"]

_CANDIDATES = 64  # inertia candidates per run; the first physical one is used

# (controller, observer) of the command line -> compared system
SYSTEM_CHOICES = {
    ("pid", "triad"): "PID",
    ("pid", "ekf"): "EKF + PID",
    ("anfis", "triad"): "ANFIS",
    ("anfis", "anfis"): "combined ANFIS",
    ("integrated", "none"): "integrated ANFIS",
}


def sample_paper_dispersions(runs, rng, *, nominal, euler_deg: float, inertia_kgm2: float) -> dict:
    """Per-run draws: Euler angles uniform in ±``euler_deg`` and physical inertias ±``inertia_kgm2``.

    Every run draws 64 inertia candidates from its own stream and keeps the first that
    satisfies the triangle inequality, so the draws do not depend on the chunking;
    ``inertia_redraws`` counts the refused candidates of each run.
    """
    euler = rng.uniform((3,), -euler_deg, euler_deg)
    inertia, first = first_physical(np.asarray(nominal) + rng.uniform((_CANDIDATES, 3), -inertia_kgm2, inertia_kgm2))
    return {
        "euler0_deg": euler,
        "q0": euler321_to_quat(np.deg2rad(euler)),
        "inertia": inertia,
        "inertia_redraws": first.astype(float),
    }


def _build(draws, *, system, scenario, gains, models, modulator=False):
    return system_diagram(
        system,
        scenario,
        gains=gains,
        models=models,
        noisy=True,
        inertia=draws["inertia"],
        q0=draws["q0"],
        modulator=modulator,
    )


def _summarize(result, draws, *, scenario):
    err = metrics.euler_error(result.signals["plant.q"][:, -2:], scenario.q_cmd)  # only the final sample is used
    final = np.rad2deg(metrics.final_error(err))
    fuel = metrics.fuel(result.signals["controller.torque"], scenario.dt_s).sum(axis=1)
    return {
        "final_phi_deg": final[:, 0],
        "final_theta_deg": final[:, 1],
        "final_psi_deg": final[:, 2],
        "fuel_Nms": fuel,
    }


def paper_study(
    system: str,
    scenario: Scenario,
    gains: PIDGains,
    models: dict | None = None,
    *,
    seed: int = 1,
    euler_deg: float = 15.0,
    inertia_kgm2: float = 1.0,
    modulator: bool = False,
) -> MonteCarlo:
    """The §5.3 study for one compared system (see :data:`~adcs_toolbox.experiments.reproduce.SYSTEMS`).

    ``modulator`` puts the PWPF modulator and thrusters between controller and plant.
    """
    if system not in SYSTEMS:
        raise ValidationError(f"Expected `system` in {SYSTEMS}, got {system!r}.")
    return MonteCarlo(
        sample=partial(
            sample_paper_dispersions, nominal=scenario.inertia_kgm2, euler_deg=euler_deg, inertia_kgm2=inertia_kgm2
        ),
        build=partial(_build, system=system, scenario=scenario, gains=gains, models=models or {}, modulator=modulator),
        summarize=partial(_summarize, scenario=scenario),
        t_final=scenario.t_final_s,
        dt=scenario.dt_s,
        seed=seed,
        log=("plant.q", "controller.torque"),
    )


def montecarlo_job(
    out_dir,
    *,
    system: str,
    runs: int,
    models_dir=None,
    scenario: Scenario | None = None,
    seed: int = 1,
    chunk_size: int = 500,
    backend: str = "inprocess",
    scheduler: str | None = None,
    progress: bool = True,
) -> dict:
    """Run one system's §5.3 Monte Carlo; write ``montecarlo.csv``, ``summary.json``, ``montecarlo.png``."""
    from adcs_toolbox.experiments.reproduce.steps import load_models
    from adcs_toolbox.plotting import plot_monte_carlo

    sc = Scenario() if scenario is None else scenario
    models = {}
    if models_dir is not None:
        gains = PIDGains.load(Path(models_dir) / "gains.json")
        if system in ("ANFIS", "combined ANFIS", "integrated ANFIS"):
            models = load_models(Path(models_dir))
    elif system in ("PID", "EKF + PID"):
        gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, sc.omega_n_radps, sc.zeta)
    else:
        raise ValidationError(f"System {system!r} needs trained models: pass `models_dir` (a reproduce folder).")
    study = paper_study(system, sc, gains, models, seed=seed)
    result = study.run(runs, chunk_size=chunk_size, backend=backend, scheduler=scheduler, progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = result.table.assign(system=system)
    MonteCarloResult(table).save(out / "montecarlo.csv")
    columns = ["final_phi_deg", "final_theta_deg", "final_psi_deg", "fuel_Nms"]
    stats = summary_statistics(table, columns)
    summary = {
        "system": system,
        "runs": runs,
        "failed": int(table["failed"].sum()),
        "inertia_redraws": int(table["inertia_redraws"].sum()),
        "below_0.02_deg": float(np.mean(np.all(table[columns[:3]].to_numpy() < 0.02, axis=1))),
        "statistics": stats.to_dict(orient="index"),
    }
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    import matplotlib.pyplot as plt

    fig = plot_monte_carlo(table)
    write_atomic(out / "montecarlo.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    return summary
