"""The command line."""

import json
from pathlib import Path

import pandas as pd

from adcs_toolbox.cli import main


def test_simulate_writes_files(tmp_path, capsys):
    assert main(["simulate", "--t-final-s", "2", "--dt-s", "0.01", "--out", str(tmp_path), "--quiet"]) == 0
    frame = pd.read_csv(tmp_path / "timeseries.csv")
    assert len(frame) == 201 and "torque[2]" in frame.columns
    report = json.loads((tmp_path / "metrics.json").read_text())
    assert report["fuel_total_Nms"] > 0 and len(report["settling_time_s"]) == 3
    assert (tmp_path / "closed_loop.png").stat().st_size > 10_000
    assert "fuel" in capsys.readouterr().out


def test_bad_argument_is_a_clean_error(tmp_path, capsys):
    assert main(["simulate", "--dt", "-1", "--out", str(tmp_path), "--quiet"]) == 2
    assert "`dt`" in capsys.readouterr().err


def test_simulate_with_scenario_file_and_sensors(tmp_path):
    assert (
        main(
            [
                "simulate",
                "--scenario",
                str(Path(__file__).parents[1] / "examples" / "scenario.toml"),
                "--feedback",
                "sensors",
                "--t-final",
                "1",
                "--out",
                str(tmp_path),
                "--quiet",
            ]
        )
        == 0
    )
    report = json.loads((tmp_path / "metrics.json").read_text())
    assert report["feedback"] == "sensors" and report["scenario"]["orbit"]["raan_deg"] == 90.0


def test_bad_scenario_file_is_a_clean_error(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("inertia_kgm2 = [1.5, 2.6]\nwho = 1\n")
    assert main(["simulate", "--scenario", str(bad), "--out", str(tmp_path), "--quiet"]) == 2
    assert "who" in capsys.readouterr().err
    bad.write_text("inertia_kgm2 = [1.5, 2.6, 3.0\n")
    assert main(["simulate", "--scenario", str(bad), "--out", str(tmp_path), "--quiet"]) == 2
    assert "Cannot read scenario" in capsys.readouterr().err


def test_estimate_compares_three_observers(tmp_path, capsys):
    assert main(["estimate", "--runs", "2", "--out", str(tmp_path), "--quiet"]) == 0
    report = json.loads((tmp_path / "estimate.json").read_text())
    names = [k for k in report if isinstance(report[k], dict)]
    assert len(names) == 3 and report["best_attitude_rms"] in names
    for r in (report[n] for n in names):
        assert r["attitude_rms_deg"] > 0 and r["attitude_max_deg"] >= r["attitude_rms_deg"]
    assert (tmp_path / "estimate.png").exists()


def test_old_flag_spellings_still_work_with_a_note(tmp_path, capsys):
    from adcs_toolbox.cli import build_parser

    args = build_parser().parse_args(["simulate", "--t-final", "2", "--dt", "0.02"])
    assert (args.t_final_s, args.dt_s) == (2.0, 0.02)
    err = capsys.readouterr().err
    assert "--t-final is deprecated" in err and "use --t-final-s" in err and "--dt is deprecated" in err


def test_simulate_job_old_keywords_are_deprecated_aliases(tmp_path):
    import pytest

    from adcs_toolbox.experiments.simulate_job import simulate_job

    with pytest.warns(DeprecationWarning, match="t_final_s"):
        report = simulate_job(tmp_path, t_final=0.5, progress=False)
    assert report["scenario"]["t_final_s"] == 0.5
