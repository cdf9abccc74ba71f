"""The reproduction pipeline end to end on a tiny configuration: report, caching, resume."""

import json
import re

import pandas as pd
import pytest

from adcs_toolbox.errors import ValidationError
from adcs_toolbox.experiments import Scenario
from adcs_toolbox.experiments.reproduce import ReproConfig, StepFailed, pipeline, reproduce

TINY = ReproConfig(
    scenario=Scenario(t_final_s=4.0),
    n_training=3,
    n_validation=2,
    epochs=1,
    controller_rules=3,
    observer_rules=3,
    integrated_rules=3,
    observer_times=4,
    observer_per_time=40,
    mc_runs=4,
)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    logs = []
    manifest = reproduce(out, TINY, progress=False, log=logs.append)
    return out, manifest, logs


def test_pipeline_writes_report_models_and_manifest(tiny_run):
    out, manifest, _ = tiny_run
    report = (out / "REPORT.md").read_text()
    for heading in ("Table 3", "Table 4", "Figure 13", "Discussion"):
        assert heading in report
    for name in (
        "gains.json",
        "anfis_controller.npz",
        "anfis_observer.npz",
        "anfis_integrated.npz",
        "monte_carlo.csv",
        "manifest.json",
        "figure_7_8_noise.png",
        "figure_11_12_pwpf.png",
        "figure_13_monte_carlo.png",
    ):
        assert (out / name).exists(), name
    saved = json.loads((out / "manifest.json").read_text())
    assert saved["fingerprint"] == manifest["fingerprint"] and saved["versions"]["numpy"]
    assert all("wall_time_s" in step for step in saved["steps"].values())


def test_report_tables_agree_with_the_metrics_files(tiny_run):
    out, _, _ = tiny_run
    evaluation = json.loads((out / "evaluation.json").read_text())
    report = (out / "REPORT.md").read_text()
    fuel = evaluation["noise|PID"]["fuel_Nms"][0]
    row = re.search(r"\| noise \| PID \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|", report)
    assert [float(v) for v in row.groups()[:3]] == [round(v, 4) for v in fuel]
    mc = pd.read_csv(out / "monte_carlo.csv")
    assert len(mc) == 3 * TINY.mc_runs
    worst = mc[mc.system == "PID"]["final_phi_deg"].max()
    assert "| PID | phi |" in report and f"{worst:.4f}" in report


def test_rerun_reuses_every_step_and_force_recomputes(tiny_run):
    out, manifest, _ = tiny_run
    logs = []
    again = reproduce(out, TINY, progress=False, log=logs.append)
    assert all(step["cached"] for step in again["steps"].values())
    assert sum("cached" in line for line in logs) == len(pipeline.STEPS)
    before = (out / "evaluation.json").read_text()
    forced = reproduce(out, TINY, force=True, progress=False, log=lambda _: None)
    assert not any(step["cached"] for step in forced["steps"].values())
    assert (out / "evaluation.json").read_text() == before  # same seed, same numbers


def test_same_seed_same_numbers_in_a_fresh_folder(tiny_run, tmp_path):
    out, _, _ = tiny_run
    reproduce(tmp_path, TINY, progress=False, log=lambda _: None)
    assert (tmp_path / "evaluation.json").read_text() == (out / "evaluation.json").read_text()
    assert (tmp_path / "monte_carlo.csv").read_text() == (out / "monte_carlo.csv").read_text()


def test_a_failed_step_keeps_earlier_ones_and_the_next_run_resumes(tmp_path, monkeypatch):
    def broken(cfg, out, progress):
        raise RuntimeError("simulated crash")

    steps = list(pipeline.STEPS)
    index = [name for name, _ in steps].index("evaluate")
    monkeypatch.setattr(pipeline, "STEPS", tuple(steps[:index] + [("evaluate", broken)] + steps[index + 1 :]))
    with pytest.raises(StepFailed, match="evaluate"):
        reproduce(tmp_path, TINY, progress=False, log=lambda _: None)
    assert (tmp_path / ".steps" / "train_integrated.json").exists()
    assert not (tmp_path / ".steps" / "evaluate.json").exists()
    assert "failed" in json.loads((tmp_path / "manifest.json").read_text())["steps"]["evaluate"]
    monkeypatch.setattr(pipeline, "STEPS", tuple(steps))
    resumed = reproduce(tmp_path, TINY, progress=False, log=lambda _: None)
    assert resumed["steps"]["train_integrated"]["cached"] and not resumed["steps"]["evaluate"]["cached"]


def test_catalogue_specs_build_the_compared_systems():
    from adcs_toolbox.experiments import PAPER_SYSTEMS, SystemSpec, build_system, paper_system
    from adcs_toolbox.experiments.systems import ekf_for_scenario

    sc = Scenario()
    assert tuple(PAPER_SYSTEMS) == ("PID", "ANFIS", "EKF + PID", "combined ANFIS", "integrated ANFIS")
    quiet = paper_system("PID", noisy=False)
    assert (quiet.observer, quiet.sensor_noise, quiet.name) == ("truth", False, "PID")
    assert paper_system("EKF + PID", noisy=False).observer == "ekf"  # noise-free sensors, still filtered
    names = {b.name for b in build_system(paper_system("EKF + PID", modulator="pwpf"), sc).blocks}
    assert {
        "plant",
        "environment",
        "magnetometer",
        "sun_sensor",
        "gyro",
        "ekf",
        "controller",
        "pwpf",
        "thrusters",
    } <= names
    truth = build_system(SystemSpec("pid", "truth"), sc)
    assert [b.name for b in truth.blocks] == ["plant", "controller"]
    assert truth.connections["controller.q"] == "plant.q"
    assert isinstance(ekf_for_scenario(sc), type(build_system(SystemSpec("pid", "ekf"), sc).blocks[-2]))
    for bad in (dict(controller="integrated", observer="triad"), dict(observer="none"), dict(modulator="x")):
        with pytest.raises(ValidationError):
            SystemSpec(**bad)
    with pytest.raises(ValidationError, match="'observer'"):
        build_system(SystemSpec("anfis", "anfis"), sc)  # needs the fitted models


def test_old_builders_are_deprecated_aliases_of_the_catalogue():
    from adcs_toolbox.controllers import PIDGains
    from adcs_toolbox.experiments import build_system, paper_system
    from adcs_toolbox.experiments.closed_loop import build_loop, loop_spec
    from adcs_toolbox.experiments.reproduce.systems import system_diagram

    sc = Scenario()
    gains = PIDGains.from_natural_frequency(sc.inertia_kgm2, 0.7, 0.9)
    with pytest.warns(DeprecationWarning, match="build_system"):
        old = system_diagram("PID", sc, gains=gains, models={}, noisy=True, modulator=True)
    new = build_system(paper_system("PID", modulator="pwpf"), sc, gains=gains)
    assert [b.name for b in old.blocks] == [b.name for b in new.blocks] and old.connections == new.connections
    with pytest.warns(DeprecationWarning, match="build_system"):
        loop = build_loop(sc, feedback="sensors")
    assert loop.connections == build_system(loop_spec("sensors"), sc).connections


def test_typed_results_read_back_what_the_steps_wrote(tiny_run):
    from adcs_toolbox.experiments.reproduce.results import Evaluation, PWPFComparison

    out = tiny_run[0]
    ev, pw = Evaluation.load(out), PWPFComparison.load(out)
    raw = json.loads((out / "evaluation.json").read_text())
    assert ev.metrics("noise", "PID").fuel_total_Nms == raw["noise|PID"]["fuel_total_Nms"][0]
    assert ev[("noise", "PID")].q.shape == (ev.time.size, 4)
    assert {k: r.metrics.to_json() for k, r in ev.runs.items()} == {tuple(k.split("|")): v for k, v in raw.items()}
    assert pw["PID"].pulses >= 0 and pw["ANFIS"].thruster_cmd.shape == (pw.time.size, 3)
