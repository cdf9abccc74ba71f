"""The §5.3 Monte Carlo as a :class:`~adcs_toolbox.sim.montecarlo.MonteCarlo` study, and its command.

:func:`paper_study` starts every run at the scenario's epoch and orbit position, as the
paper does; :func:`orbit_study` draws the same attitudes and inertias and also starts each
run anywhere on the orbit, at any time of the year (:class:`~adcs_toolbox.environment.OrbitStarts`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from functools import partial
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.core.rng import BatchGenerator
from adcs_toolbox.core.validation import positive_float, positive_int, writable_path
from adcs_toolbox.dynamics.dispersion import first_physical
from adcs_toolbox.environment import OrbitStarts
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.experiments.catalogue.models import load_models
from adcs_toolbox.experiments.catalogue.systems import ACTUATORS, PAPER_SYSTEMS, SystemSpec, build_system, paper_system
from adcs_toolbox.experiments.scenarios.scenario import Scenario
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.montecarlo import MonteCarlo, MonteCarloResult, summary_statistics
from adcs_toolbox.sim.result import SimulationResult

__all__ = [
    "paper_study",
    "orbit_study",
    "sample_paper_dispersions",
    "sample_orbit_dispersions",
    "montecarlo_job",
    "SYSTEM_CHOICES",
    "monte_carlo_spec",
]

_CANDIDATES = 64  # inertia candidates per run; the first physical one is used
_FINAL_DEG = 0.02  # the paper's §5.3 claim: every final Euler error below 0.02°
_DAY_S = 86400.0

# (--controller, --observer) of the command line -> the compared system it is
SYSTEM_CHOICES: Mapping[tuple, SystemSpec] = {(s.controller, s.observer): s for s in PAPER_SYSTEMS.values()}


def monte_carlo_spec(system: str | SystemSpec, *, modulator: str = "none", actuator: str = "direct") -> SystemSpec:
    """The system of a Monte Carlo study (sensor noise on, as in §5.3).

    Parameters
    ----------
    system : str or SystemSpec
        A name of :data:`~adcs_toolbox.experiments.catalogue.systems.PAPER_SYSTEMS`, or a spec.
    modulator : {"none", "pwpf"}, keyword-only
        Overrides the spec's modulator when ``"pwpf"``.
    actuator : {"direct", "wheels"}, keyword-only
        Overrides the spec's actuator when ``"wheels"`` (the scenario's reaction-wheel pyramid).

    Returns
    -------
    SystemSpec
    """
    if actuator not in ACTUATORS:
        raise ValidationError(f"Expected `actuator` in {ACTUATORS}, got {actuator!r}.")
    if isinstance(system, SystemSpec):
        spec = replace(system, modulator=modulator) if modulator != "none" else system
        return replace(spec, actuator=actuator) if actuator != "direct" else spec
    if not isinstance(system, str):
        raise InputTypeError(f"Expected `system` to be a name or a SystemSpec, got {type(system).__name__}.")
    return paper_system(system, noisy=True, modulator=modulator, actuator=actuator)


def sample_paper_dispersions(
    runs: int, rng: BatchGenerator, *, nominal: Any, euler_deg: float, inertia_kgm2: float
) -> dict:
    """Per-run draws: Euler angles uniform in ±``euler_deg`` and physical inertias ±``inertia_kgm2``.

    Every run draws 64 inertia candidates from its own stream and keeps the first that
    satisfies the triangle inequality, so the draws do not depend on the chunking;
    ``inertia_redraws`` counts the refused candidates of each run.

    Parameters
    ----------
    runs : int
        Runs of this chunk (the rows ``rng`` draws).
    rng : BatchGenerator
        Per-run random streams.
    nominal : array_like, shape (3,)
        Nominal principal moments, kg·m².
    euler_deg : float, keyword-only
        Initial Euler angles uniform in ± this, degrees.
    inertia_kgm2 : float, keyword-only
        Principal moments uniform in nominal ± this, kg·m².

    Returns
    -------
    dict
        ``euler0_deg`` (runs, 3) degrees, ``q0`` (runs, 4), ``inertia`` (runs, 3) kg·m²,
        ``inertia_redraws`` (runs,).
    """
    euler = rng.uniform((3,), -euler_deg, euler_deg)
    inertia, first = first_physical(np.asarray(nominal) + rng.uniform((_CANDIDATES, 3), -inertia_kgm2, inertia_kgm2))
    return {
        "euler0_deg": euler,
        "q0": euler321_to_quat(np.deg2rad(euler)),
        "inertia": inertia,
        "inertia_redraws": first.astype(float),
    }


def sample_orbit_dispersions(
    runs: int, rng: BatchGenerator, *, nominal: Any, euler_deg: float, inertia_kgm2: float, epoch_span_s: float
) -> dict:
    """The draws of :func:`sample_paper_dispersions`, then where and when on the orbit each run starts.

    The start is drawn after the attitude and the inertia from each run's stream, so run
    ``k`` has the same attitude and inertia as run ``k`` of :func:`paper_study` with the
    same seed.

    Parameters
    ----------
    runs : int
        Runs of this chunk (the rows ``rng`` draws).
    rng : BatchGenerator
        Per-run random streams.
    nominal : array_like, shape (3,)
        Nominal principal moments, kg·m².
    euler_deg : float, keyword-only
        Initial Euler angles uniform in ± this, degrees.
    inertia_kgm2 : float, keyword-only
        Principal moments uniform in nominal ± this, kg·m².
    epoch_span_s : float, keyword-only
        Epoch offsets uniform in [0, this), s.

    Returns
    -------
    dict
        The paper draws plus ``epoch_offset_s`` (runs,) s and ``anomaly_offset_deg`` (runs,)
        uniform in [0, 360) degrees.
    """
    draws = sample_paper_dispersions(runs, rng, nominal=nominal, euler_deg=euler_deg, inertia_kgm2=inertia_kgm2)
    start = rng.uniform((2,), 0.0, np.array([epoch_span_s, 360.0]))
    return {**draws, "epoch_offset_s": start[:, 0], "anomaly_offset_deg": start[:, 1]}


def _build(
    draws: Mapping, *, spec: SystemSpec, scenario: Scenario, gains: PIDGains, models: Mapping, on_orbit: bool = False
) -> Diagram:
    starts = OrbitStarts(draws["epoch_offset_s"], draws["anomaly_offset_deg"]) if on_orbit else None
    return build_system(
        spec, scenario, gains=gains, models=models, inertia=draws["inertia"], q0=draws["q0"], starts=starts
    )


def _summarize(
    result: SimulationResult, draws: Mapping, *, scenario: Scenario, band_deg: float = metrics.SETTLING_BAND_DEG
) -> dict:
    """Final errors, fuel and settling per run; NaN (and settling ``inf``) for a run that failed."""
    q, torque = result.signals["plant.q"], result.signals["controller.torque"]
    ok = np.isfinite(q).all(axis=(1, 2)) & np.isfinite(torque).all(axis=(1, 2))
    final = np.full((q.shape[0], 3), np.nan)
    fuel = np.full(q.shape[0], np.nan)
    band = np.full(q.shape[0], np.inf)
    if ok.any():
        if not ok.all():  # the runs that finished (a copy: only when some failed)
            q, torque = q[ok], torque[ok]
        err = metrics.euler_error(q, scenario.q_cmd)
        final[ok] = np.rad2deg(metrics.final_error(err))
        fuel[ok] = metrics.fuel(torque, scenario.dt_s).sum(axis=1)
        band[ok] = metrics.settling_time(err, result.time, band=np.deg2rad(band_deg)).max(axis=1)
    return {
        "final_phi_deg": final[:, 0],
        "final_theta_deg": final[:, 1],
        "final_psi_deg": final[:, 2],
        "fuel_Nms": fuel,
        "settling_band_s": band,
    }


def _summarize_wheels(
    result: SimulationResult, draws: Mapping, *, scenario: Scenario, band_deg: float = metrics.SETTLING_BAND_DEG
) -> dict:
    """:func:`_summarize`'s columns and the wheels': peak speed and momentum, motor energy.

    ``wheel_energy_J`` is the motors' mechanical work ``∫ Σ_i |τ_i Ω_i| dt`` (each step's
    motor torque, the ``wheel_torque`` logged at its end, times the speed at its start: a
    rectangle rule), a measure of the electrical energy the wheels spend, as ``fuel_Nms``
    is of the thrusters' propellant.
    """
    speed, torque = result.signals["plant.wheel_speed"], result.signals["plant.wheel_torque"]
    momentum = np.linalg.norm(result.signals["plant.h_wheels"], axis=-1)
    return {
        **_summarize(result, draws, scenario=scenario, band_deg=band_deg),
        "wheel_speed_max_radps": np.abs(speed).max(axis=(1, 2)),
        "wheel_momentum_max_Nms": momentum.max(axis=1),
        "wheel_energy_J": np.abs(torque[:, 1:] * speed[:, :-1]).sum(axis=(1, 2)) * scenario.dt_s,
    }


def paper_study(
    system: str | SystemSpec,
    scenario: Scenario,
    gains: PIDGains,
    models: Mapping[str, Any] | None = None,
    *,
    seed: int = 1,
    euler_deg: float = 15.0,
    inertia_kgm2: float = 1.0,
    modulator: bool = False,
    actuator: str = "direct",
    band_deg: float = metrics.SETTLING_BAND_DEG,
) -> MonteCarlo:
    """The §5.3 study for one system: dispersed attitude and inertia, sensor noise.

    Parameters
    ----------
    system : str or SystemSpec
        A name of :data:`~adcs_toolbox.experiments.catalogue.systems.PAPER_SYSTEMS`, or any spec.
    scenario : Scenario
        Nominal case, run length, step, sensors.
    gains : PIDGains
        The PID's gains.
    models : mapping, optional
        Fitted ANFIS models, as the system needs them.
    seed : int, keyword-only
        Master seed of the study.
    euler_deg : float, keyword-only
        Initial Euler angles uniform in ± this, degrees.
    inertia_kgm2 : float, keyword-only
        Principal moments uniform in nominal ± this, kg·m².
    modulator : bool, keyword-only
        Put the PWPF modulator and thrusters between controller and plant.
    actuator : {"direct", "wheels"}, keyword-only
        Torque on a rigid body (default), or the scenario's reaction-wheel pyramid (the
        ``[wheels]`` table; see :class:`~adcs_toolbox.experiments.catalogue.systems.SystemSpec`).
    band_deg : float, keyword-only
        Absolute settling band of the ``settling_band_s`` column, degrees.

    Returns
    -------
    MonteCarlo
        Its table has ``final_phi_deg``, ``final_theta_deg``, ``final_psi_deg``, ``fuel_Nms``
        (``∫|M_c| dt`` of the commanded torque, N·m·s), ``settling_band_s`` (the slowest
        angle's settling time in the ``band_deg`` band, s; ``inf`` if it never settles) and
        the draws; with wheels also ``wheel_speed_max_radps`` (the largest wheel speed,
        rad/s), ``wheel_momentum_max_Nms`` (the largest ``|A h|``, N·m·s) and
        ``wheel_energy_J`` (the motors' work ``∫ Σ |τ_i Ω_i| dt``, J).
    """
    spec = monte_carlo_spec(system, modulator="pwpf" if modulator else "none", actuator=actuator)
    wheels = spec.actuator == "wheels"
    log = ("plant.q", "controller.torque") + (
        ("plant.wheel_speed", "plant.wheel_torque", "plant.h_wheels") if wheels else ()
    )
    summarize = _summarize_wheels if wheels else _summarize
    return MonteCarlo(
        sample=partial(
            sample_paper_dispersions, nominal=scenario.inertia_kgm2, euler_deg=euler_deg, inertia_kgm2=inertia_kgm2
        ),
        build=partial(_build, spec=spec, scenario=scenario, gains=gains, models=models or {}),
        summarize=partial(summarize, scenario=scenario, band_deg=positive_float(band_deg, "band_deg")),
        t_final=scenario.t_final_s,
        dt=scenario.dt_s,
        seed=seed,
        log=log,
    )


def _summarize_on_orbit(
    result: SimulationResult, draws: Mapping, *, scenario: Scenario, band_deg: float = metrics.SETTLING_BAND_DEG
) -> dict:
    return {
        **_summarize(result, draws, scenario=scenario, band_deg=band_deg),
        "sunlit0": result.signals["environment.eclipse"][:, 0, 0] < 0.5,
    }


def orbit_study(
    system: str | SystemSpec,
    scenario: Scenario,
    gains: PIDGains,
    models: Mapping[str, Any] | None = None,
    *,
    seed: int = 1,
    euler_deg: float = 15.0,
    inertia_kgm2: float = 1.0,
    epoch_span_days: float = 365.25,
    modulator: bool = False,
    band_deg: float = metrics.SETTLING_BAND_DEG,
) -> MonteCarlo:
    """The §5.3 study started anywhere on the orbit: each run at its own epoch and orbit position.

    Run ``k`` has the attitude and inertia of run ``k`` of :func:`paper_study` (same seed),
    and starts ``epoch_offset_s`` after the scenario's epoch (uniform over
    ``epoch_span_days``) with the orbit's true anomaly advanced by ``anomaly_offset_deg``
    (uniform in [0, 360) degrees); the orbit plane stays fixed in inertial space, so the
    scenario's dawn-dusk orbit meets the Earth's shadow at other seasons. A system that
    reads no sensor flies them anyway (``record_sensors``), so that every run sees its
    environment.

    Parameters
    ----------
    system : str or SystemSpec
        A name of :data:`~adcs_toolbox.experiments.catalogue.systems.PAPER_SYSTEMS`, or any spec.
    scenario : Scenario
        Nominal case, run length, step, sensors, orbit and epoch.
    gains : PIDGains
        The PID's gains.
    models : mapping, optional
        Fitted ANFIS models, as the system needs them.
    seed : int, keyword-only
        Master seed of the study.
    euler_deg : float, keyword-only
        Initial Euler angles uniform in ± this, degrees.
    inertia_kgm2 : float, keyword-only
        Principal moments uniform in nominal ± this, kg·m².
    epoch_span_days : float, keyword-only
        Epoch offsets uniform in [0, this) days (default a year).
    modulator : bool, keyword-only
        Put the PWPF modulator and thrusters between controller and plant.
    band_deg : float, keyword-only
        Absolute settling band of the ``settling_band_s`` column, degrees.

    Returns
    -------
    MonteCarlo
        Its table has the columns of :func:`paper_study`'s, plus ``epoch_offset_s`` (s),
        ``anomaly_offset_deg`` (degrees) and ``sunlit0`` (bool: the run starts outside the
        Earth's shadow, the environment's eclipse flag at ``t = 0`` is 0).
    """
    spec = monte_carlo_spec(system, modulator="pwpf" if modulator else "none")
    if not spec.uses_sensors:
        spec = replace(spec, record_sensors=True)
    span_s = positive_float(epoch_span_days, "epoch_span_days") * _DAY_S
    return MonteCarlo(
        sample=partial(
            sample_orbit_dispersions,
            nominal=scenario.inertia_kgm2,
            euler_deg=euler_deg,
            inertia_kgm2=inertia_kgm2,
            epoch_span_s=span_s,
        ),
        build=partial(_build, spec=spec, scenario=scenario, gains=gains, models=models or {}, on_orbit=True),
        summarize=partial(_summarize_on_orbit, scenario=scenario, band_deg=positive_float(band_deg, "band_deg")),
        t_final=scenario.t_final_s,
        dt=scenario.dt_s,
        seed=seed,
        log=("plant.q", "controller.torque", "environment.eclipse"),
    )


def _study_inputs(spec: SystemSpec, scenario: Scenario, models_dir: str | PathLike | None) -> tuple:
    """``(gains, models)``: from a reproduction folder, or the scenario's PD for a PID system."""
    if models_dir is not None:
        return PIDGains.load(Path(models_dir) / "gains.json"), (load_models(models_dir) if spec.needs_models else {})
    if spec.needs_models:
        raise ValidationError(f"System {spec.name!r} needs trained models: pass `models_dir` (a reproduce folder).")
    return PIDGains.from_natural_frequency(scenario.inertia_kgm2, scenario.omega_n_radps, scenario.zeta), {}


def _summary(table: Any, spec: SystemSpec, runs: int) -> dict:
    columns = ["final_phi_deg", "final_theta_deg", "final_psi_deg", "fuel_Nms"]
    columns += [c for c in ("wheel_speed_max_radps", "wheel_momentum_max_Nms", "wheel_energy_J") if c in table]
    return {
        "system": spec.name,
        "actuator": spec.actuator,
        "runs": runs,
        "failed": int(table["failed"].sum()),
        "inertia_redraws": int(table["inertia_redraws"].sum()),
        "below_0.02_deg": float(np.mean(np.all(table[columns[:3]].to_numpy() < _FINAL_DEG, axis=1))),
        "statistics": summary_statistics(table, columns).to_dict(orient="index"),
    }


#: The files :func:`montecarlo_job` writes into its folder (each checked before the runs).
OUTPUT_FILES = ("montecarlo.csv", "summary.json", "montecarlo.png")


def montecarlo_job(
    out_dir: str | PathLike,
    *,
    system: str | SystemSpec,
    runs: int,
    models_dir: str | PathLike | None = None,
    scenario: Scenario | None = None,
    seed: int = 1,
    chunk_size: int = 500,
    backend: str = "inprocess",
    scheduler: str | None = None,
    progress: bool = True,
    actuator: str = "direct",
) -> dict:
    """Run one system's §5.3 Monte Carlo; write ``montecarlo.csv``, ``summary.json``, ``montecarlo.png``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    system : str or SystemSpec, keyword-only
        A name of :data:`~adcs_toolbox.experiments.catalogue.systems.PAPER_SYSTEMS`, or a spec.
    runs : int, keyword-only
        Number of runs.
    models_dir : path-like, optional, keyword-only
        A reproduction folder with ``gains.json`` and the ANFIS models (needed for ANFIS
        systems; default for PID systems: the scenario's PD design).
    scenario : Scenario, optional, keyword-only
        Default: the paper's Table 1/Table 2 case.
    seed : int, keyword-only
        Master seed.
    chunk_size : int, keyword-only
        Runs per batched simulation.
    backend : {"inprocess", "processes", "dask"}, keyword-only
        Where the chunks run.
    scheduler : str, optional, keyword-only
        Dask scheduler address.
    progress : bool, keyword-only
        Show a progress bar.
    actuator : {"direct", "wheels"}, keyword-only
        Torque on a rigid body (default), or the scenario's reaction-wheel pyramid.

    Returns
    -------
    dict
        The summary written to ``summary.json``: runs, failures, share below 0.02°,
        statistics per column (degrees; fuel N·m·s).
    """
    from adcs_toolbox.plotting import plot_monte_carlo

    runs = positive_int(runs, "runs")
    chunk_size = positive_int(chunk_size, "chunk_size")
    out = writable_path(out_dir, "out_dir")
    for name in OUTPUT_FILES:  # an existing folder or a read-only file in its place is refused before the runs
        writable_path(out / name, "out_dir", kind="file")
    sc = Scenario() if scenario is None else scenario
    spec = monte_carlo_spec(system, actuator=actuator)
    gains, models = _study_inputs(spec, sc, models_dir)
    study = paper_study(spec, sc, gains, models, seed=seed)
    result = study.run(runs, chunk_size=chunk_size, backend=backend, scheduler=scheduler, progress=progress)
    out.mkdir(parents=True, exist_ok=True)
    table = result.table.assign(system=spec.name)
    MonteCarloResult(table).save(out / "montecarlo.csv")
    summary = _summary(table, spec, runs)
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    import matplotlib.pyplot as plt

    fig = plot_monte_carlo(table)
    write_atomic(out / "montecarlo.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    return summary
