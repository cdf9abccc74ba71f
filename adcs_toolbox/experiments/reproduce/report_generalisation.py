"""The report's sections on the generalisation study and the ablations, every sentence from the run's files.

``generalisation.csv`` / ``generalisation_cases.csv`` (step ``generalisation``) and
``ablation.json`` (step ``ablation``); a share of runs is always printed as a count of N
(:func:`~adcs_toolbox.experiments.reproduce.results.count_text`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.experiments.reproduce.ablation import ABLATION_FILE
from adcs_toolbox.experiments.reproduce.config import ReproConfig
from adcs_toolbox.experiments.reproduce.results import count_text
from adcs_toolbox.experiments.starts import RATE_RANGE_RADPS

__all__ = [
    "generalisation_lines",
    "generalisation_summary",
    "ablation_lines",
    "training_envelopes",
    "outside_envelope",
    "plot_generalisation",
    "GENERALISATION_GOALS",
]

_ANGLES = ["final_phi_deg", "final_theta_deg", "final_psi_deg"]
# issue 27's goals for this study (sunlit runs): the integrated ANFIS at every commanded attitude,
# and every learned system within this many points of the PD baseline's share within 1° in every case
GENERALISATION_GOALS = {"integrated_within_0.1": 0.95, "integrated_within_1": 0.99, "points_of_baseline": 5.0}
_BASELINE = "PD baseline"
_LEARNED = (
    "ANFIS",
    "combined ANFIS",
    "integrated ANFIS",
    "ANFIS (closed-loop tuned)",
    "ANFIS (optimal teacher)",
    "PD + bounded ANFIS",
)


def _worst(frame: pd.DataFrame) -> np.ndarray:
    """Largest final Euler error per run, degrees; 180 for a failed run."""
    return np.nan_to_num(np.abs(frame[_ANGLES].to_numpy(dtype=float)).max(axis=1), nan=180.0)


def generalisation_summary(frame: pd.DataFrame) -> pd.DataFrame:
    """Per case and system: counts within 0.1° and 1° (sunlit and shadow apart), median, worst, fuel, settling.

    Parameters
    ----------
    frame : pandas.DataFrame
        ``generalisation.csv``.

    Returns
    -------
    pandas.DataFrame
        One row per (case, system), in the file's order, with ``runs``, ``sunlit``,
        ``sunlit_within_0.1``, ``sunlit_within_1``, ``shadow_within_0.1``, ``shadow_within_1``
        (counts), ``median_deg``, ``worst_deg``, ``fuel_mean_Nms``, ``settled`` (count) and
        ``settling_mean_s`` (over the settled runs; NaN for none).
    """
    rows = []
    for (case, system), g in frame.groupby(["case", "system"], sort=False):
        w, lit = _worst(g), g["sunlit0"].astype(bool).to_numpy()
        settle = g["settling_band_s"].to_numpy(dtype=float)
        done = np.isfinite(settle)
        rows.append(
            {
                "case": case,
                "group": g["group"].iloc[0],
                "system": system,
                "runs": int(w.size),
                "sunlit": int(lit.sum()),
                "sunlit_within_0.1": int(np.sum(w[lit] < 0.1)),
                "sunlit_within_1": int(np.sum(w[lit] < 1.0)),
                "shadow_within_0.1": int(np.sum(w[~lit] < 0.1)),
                "shadow_within_1": int(np.sum(w[~lit] < 1.0)),
                "median_deg": float(np.median(w)),
                "worst_deg": float(w.max()),
                "fuel_mean_Nms": float(np.nanmean(g["fuel_Nms"].to_numpy(dtype=float))),
                "settled": int(done.sum()),
                "settling_mean_s": float(settle[done].mean()) if done.any() else float("nan"),
            }
        )
    return pd.DataFrame(rows)


def training_envelopes(cfg: ReproConfig) -> dict:
    """What each learned system was trained on, in words, from the settings.

    Parameters
    ----------
    cfg : ReproConfig
        The settings the models were trained with.

    Returns
    -------
    dict
        Learned system name -> sentence.
    """
    sc = cfg.scenario
    cmd = f"the command {tuple(sc.euler_cmd_deg)}° only"
    state = (
        f"initial Euler error ±{cfg.mc_euler_deg:g}° (3-2-1, about that command), rates ±{RATE_RANGE_RADPS:g} rad/s, "
        f"principal moments {tuple(sc.inertia_kgm2)} ± {cfg.mc_inertia_kgm2:g} kg·m² (no products of inertia)"
    )
    controller = f"{cmd}; {state}; the true state (no sensor noise in its inputs)"
    observer = (
        f"{cmd}; attitudes within 25° of it, rates ±0.1 rad/s; the scenario's orbit at {cfg.observer_times} "
        f"positions × {cfg.observer_epochs} epochs over the year from {sc.epoch[:10]}; sensor noise 0–1.5× the "
        "scenario's"
    )
    integrated = (
        f"{cmd}; {state}; the scenario's orbit, starts anywhere on it at epochs over the year from {sc.epoch[:10]}; "
        "the scenario's sensor noise"
    )
    return {
        "ANFIS": controller,
        "ANFIS (closed-loop tuned)": controller + "; tuned in closed loop on the same envelope",
        "ANFIS (optimal teacher)": controller + "; labels of the optimal-control teacher",
        "PD + bounded ANFIS": "the PD (no envelope) plus a correction fitted on " + controller,
        "combined ANFIS": f"controller: {controller}. Observer: {observer}",
        "integrated ANFIS": integrated,
    }


def outside_envelope(case: pd.Series, cfg: ReproConfig) -> str:
    """What of a case lies beyond the learned systems' training envelope (empty when nothing does).

    Parameters
    ----------
    case : pandas.Series
        A row of ``generalisation_cases.csv``.
    cfg : ReproConfig
        The settings (the envelope).

    Returns
    -------
    str
    """
    sc = cfg.scenario
    parts = []
    command = tuple(float(v) for v in str(case["command_deg"]).strip("()").split(","))
    if not np.allclose(command, sc.euler_cmd_deg):
        parts.append("command (every learned system)")
    if float(case["euler_deg"]) > cfg.mc_euler_deg:
        parts.append("initial error (controllers, integrated; observer beyond 25°)")
    rate = case["rate_radps"]
    if pd.notna(rate) and float(rate) > RATE_RANGE_RADPS:
        parts.append("rates (controllers, integrated; observer beyond 0.1 rad/s)")
    if float(case["inertia_scale"]) != 1.0 or float(case["axes_tilt_deg"]) > 0:
        parts.append("inertia (controllers, integrated)")
    o = sc.orbit
    if any(
        not np.isclose(float(case[k]), getattr(o, k, np.nan))
        for k in ("altitude_km", "inclination_deg", "raan_deg")
        if hasattr(o, k)
    ):
        parts.append("orbit (observer, integrated)")
    if str(case["epoch"]) != sc.epoch:
        parts.append("epoch (observer, integrated: other years, same seasons)")
    scale = float(case["noise_scale"])
    if scale != 1.0:
        parts.append("noise (integrated" + ("; observer beyond 1.5×)" if scale > 1.5 else ")"))
    return "; ".join(parts)


def _cell(k: int, n: int) -> str:
    return count_text(k, n) if n else "–"


def _matrix(summary: pd.DataFrame, cases: pd.DataFrame, cfg: ReproConfig, lit: bool) -> list:
    """Cases × systems, each cell the runs within 1° (sunlit or shadow) as a count."""
    systems = list(dict.fromkeys(summary["system"]))
    where = "sunlit" if lit else "shadow"
    lines = [
        f"| case | beyond the training envelope | {' | '.join(systems)} |",
        "|---|---|" + "---|" * len(systems),
    ]
    beyond = {r["case"]: outside_envelope(r, cfg) for _, r in cases.iterrows()}
    for case, g in summary.groupby("case", sort=False):
        rows = g.set_index("system")
        n = rows["sunlit"] if lit else rows["runs"] - rows["sunlit"]
        if not lit and not n.any():
            continue
        cells = [_cell(int(rows.loc[s, f"{where}_within_1"]), int(n[s])) for s in systems]
        lines.append(f"| {case} | {beyond.get(case, '') or 'inside'} | {' | '.join(cells)} |")
    return lines


def _detail(summary: pd.DataFrame) -> list:
    lines = [
        "| case | system | sunlit < 0.1° | sunlit < 1° | shadow < 0.1° | shadow < 1° | median [deg] | worst [deg] "
        "| mean fuel [N·m·s] | settled | mean settling [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in summary.iterrows():
        dark = r["runs"] - r["sunlit"]
        settle = "–" if not np.isfinite(r["settling_mean_s"]) else f"{r['settling_mean_s']:.2f}"
        lines.append(
            f"| {r['case']} | {r['system']} | {_cell(r['sunlit_within_0.1'], r['sunlit'])} | "
            f"{_cell(r['sunlit_within_1'], r['sunlit'])} | {_cell(r['shadow_within_0.1'], dark)} | "
            f"{_cell(r['shadow_within_1'], dark)} | {r['median_deg']:.3g} | {r['worst_deg']:.3g} | "
            f"{r['fuel_mean_Nms']:.4f} | {count_text(r['settled'], r['runs'])} | {settle} |"
        )
    return lines


def _verdict(met: bool) -> str:
    return "met" if met else "**not met**"


def _goal_sentences(summary: pd.DataFrame) -> list:
    """Issue 27's goals for this study, each said met or not with the cases that miss it."""
    out = []
    g = GENERALISATION_GOALS
    integrated = summary[(summary["system"] == "integrated ANFIS") & (summary["group"] == "command")]
    if len(integrated):
        lit = integrated["sunlit"].to_numpy()
        low = integrated[
            (integrated["sunlit_within_0.1"] < g["integrated_within_0.1"] * lit)
            | (integrated["sunlit_within_1"] < g["integrated_within_1"] * lit)
        ]
        missed = ", ".join(
            f"{r['case']} ({count_text(r['sunlit_within_1'], r['sunlit'])} within 1°)" for _, r in low.iterrows()
        )
        out.append(
            f"* **Goal (this study): the integrated ANFIS at every commanded attitude**, ≥ "
            f"{g['integrated_within_0.1']:.0%} of sunlit runs within 0.1° and ≥ {g['integrated_within_1']:.0%} within "
            f"1°: {_verdict(low.empty)}"
            + (
                f"; missed at {len(low)} of {len(integrated)} commands: {missed}."
                if len(low)
                else f" at all {len(integrated)} commands."
            )
        )
    base = summary[summary["system"] == _BASELINE].set_index("case")
    for system in _LEARNED:
        rows = summary[summary["system"] == system]
        if not len(rows) or base.empty:
            continue
        short = []
        for _, r in rows.iterrows():
            b = base.loc[r["case"]]
            if r["sunlit"] == 0:
                continue
            gap = 100.0 * (b["sunlit_within_1"] / b["sunlit"] - r["sunlit_within_1"] / r["sunlit"])
            if gap > g["points_of_baseline"]:
                short.append(
                    f"{r['case']} ({count_text(r['sunlit_within_1'], r['sunlit'])} against "
                    f"{count_text(b['sunlit_within_1'], b['sunlit'])})"
                )
        shown = ", ".join(short[:6]) + (f" and {len(short) - 6} more" if len(short) > 6 else "")
        out.append(
            f"* **Goal (this study): {system} within {g['points_of_baseline']:g} points of the PD baseline's share "
            f"of sunlit runs within 1°, in every case**: {_verdict(not short)}"
            + (f"; below it in {len(short)} of {len(rows)} cases: {shown}." if short else f" ({len(rows)} cases).")
        )
    return out


def _shadow_sentence(summary: pd.DataFrame) -> str:
    """How the systems fare in runs that start in the shadow, from the counts."""
    dark = summary.assign(dark=summary["runs"] - summary["sunlit"])
    dark = dark[dark["dark"] > 0]
    if dark.empty:
        return "No run of the study starts in the Earth's shadow."
    totals = dark.groupby("system", sort=False)[["shadow_within_1", "dark"]].sum()
    parts = ", ".join(f"{s} {count_text(int(r['shadow_within_1']), int(r['dark']))}" for s, r in totals.iterrows())
    return (
        f"Runs starting in the Earth's shadow (the sun sensor blind), within 1° over all cases: {parts}; the goals "
        "above count sunlit runs only, and where every sun-sensor system falls short in the shadow the shortfall "
        "is the sensor's, not the learning's."
    )


def plot_generalisation(summary: pd.DataFrame) -> Any:
    """Heatmap of the share of sunlit runs within 1°, cases × systems (each cell labelled k/N).

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`generalisation_summary`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    cases = list(dict.fromkeys(summary["case"]))
    systems = list(dict.fromkeys(summary["system"]))
    table = summary.set_index(["case", "system"])
    share = np.full((len(cases), len(systems)), np.nan)
    for i, c in enumerate(cases):
        for j, s in enumerate(systems):
            r = table.loc[(c, s)]
            if r["sunlit"]:
                share[i, j] = r["sunlit_within_1"] / r["sunlit"]
    fig, ax = plt.subplots(figsize=(2.0 + 1.1 * len(systems), 1.5 + 0.28 * len(cases)))
    image = ax.imshow(share, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
    for i, c in enumerate(cases):
        for j, s in enumerate(systems):
            r = table.loc[(c, s)]
            ax.text(j, i, _cell(int(r["sunlit_within_1"]), int(r["sunlit"])), ha="center", va="center", fontsize=6)
    ax.set_xticks(range(len(systems)), systems, rotation=35, ha="right", fontsize=7)
    ax.set_yticks(range(len(cases)), cases, fontsize=6)
    ax.set_title("Sunlit runs ending within 1° of the command, by case and system")
    fig.colorbar(image, ax=ax, label="share within 1°")
    fig.tight_layout()
    return fig


def generalisation_lines(cfg: ReproConfig, out: Path) -> list:
    """The generalisation section (empty if the step's files are absent); writes ``figure_generalisation.png``.

    Parameters
    ----------
    cfg : ReproConfig
        The settings.
    out : pathlib.Path
        The reproduction folder.

    Returns
    -------
    list of str
        Markdown lines.
    """
    path, cases_path = out / "generalisation.csv", out / "generalisation_cases.csv"
    if not path.is_file() or not cases_path.is_file():
        return []
    summary = generalisation_summary(pd.read_csv(path))
    cases = pd.read_csv(cases_path)
    import matplotlib.pyplot as plt

    fig = plot_generalisation(summary)
    write_atomic(out / "figure_generalisation.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    envelopes = training_envelopes(cfg)
    n_cmd = int((cases["group"] == "command").sum())
    return [
        "## Generalisation: every system where the learned ones were not trained",
        "",
        f"{len(cases)} cases, each changing one thing of the §5.3 study: {n_cmd} commanded attitudes "
        f"({cfg.gen_commands} uniform over SO(3), seed {cfg.seed_for('generalisation_commands')}, and three named), "
        "initial errors and rates, inertias, orbits, epochs and seasons (before 2030.0, IGRF-14's end) and sensor "
        f"noise (the EKF keeps its filter tuned to the scenario's noise). {cfg.gen_runs} runs per case; every system "
        f"flies the same draws of a case (seed {cfg.seed_for('generalisation')} + case number). A case with a new "
        "command draws the initial attitude about that command as §5.3 draws it about the paper's. Counts are of runs "
        "whose three final Euler errors at t = 20 s are all within the bound; runs starting in sunlight and in the "
        "shadow are "
        "counted apart.",
        "",
        "**Training envelopes of the learned systems** (what each was fitted on; the table's second column says "
        "which of them a case leaves):",
        "",
        *[f"* {name}: {text}." for name, text in envelopes.items()],
        "",
        "**Sunlit runs within 1°** (k/N):",
        "",
        *_matrix(summary, cases, cfg, lit=True),
        "",
        *(
            ["**Shadow runs within 1°** (k/N; cases with runs starting in the shadow):", ""]
            if (summary["runs"] > summary["sunlit"]).any()
            else []
        ),
        *(_matrix(summary, cases, cfg, lit=False) + [""] if (summary["runs"] > summary["sunlit"]).any() else []),
        *_goal_sentences(summary),
        "",
        _shadow_sentence(summary),
        "",
        "![Generalisation](figure_generalisation.png)",
        "",
        "<details><summary>Every case and system: counts, median and worst final error, fuel, settling</summary>",
        "",
        *_detail(summary),
        "",
        "</details>",
        "",
    ]


def _fmt(value: float | None, digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}g}"


def _controller_sentences(rec: dict) -> list:
    rows, scale = rec["rows"], rec["teacher_rms_Nm"]
    pd_name = next(k for k in rows if k.startswith("PD law"))
    linear = rows["global linear map"]
    out = []
    for name, r in rows.items():
        if name in (pd_name, "global linear map"):
            continue
        gap = r["rmse_to_pd_Nm"]
        rel = gap / scale if scale else float("nan")
        if rel <= 1e-6:
            what = (
                f"equals the PD law to {gap:.2g} N·m RMSE ({rel:.1g} of the teacher's RMS torque, {scale:.3g} N·m): "
                "what it computes is the PD"
            )
        elif rel <= 0.01:
            what = f"is the PD law to within {rel:.2%} of the teacher's RMS torque ({gap:.2g} N·m RMSE)"
        else:
            what = (
                f"differs from the PD law by {gap:.3g} N·m RMSE ({rel:.1%} of the teacher's RMS torque, "
                f"{scale:.3g} N·m)"
            )
        out.append(
            f"* **{name}** ({r['parameters']} fitted parameters) {what}; one global linear map on the same inputs "
            f"({linear['parameters']} parameters) is {linear['rmse_to_pd_Nm']:.2g} N·m RMSE from it."
        )
    return out


def _observer_sentence(rec: dict) -> str:
    rows = rec["rows"]
    qm = rows[next(k for k in rows if k.startswith("small-angle"))]
    lin, anfis = rows["global linear map"], rows["ANFIS observer"]
    a, q = anfis["sunlit_rms_deg"], qm["sunlit_rms_deg"]
    if a is None or q is None:
        return "* **ANFIS observer**: no sunlit sample to compare."
    verdict = (
        f"the ANFIS is {q / a:.2f}× better than the formula its features encode"
        if a < q
        else f"the formula its features encode, with no fitted parameter, is {a / q:.2f}× better than the ANFIS"
    )
    return (
        f"* **ANFIS observer** ({anfis['parameters']} fitted parameters): sunlit attitude RMS {a:.3g}° against the "
        f"small-angle q-method's {q:.3g}° from the same features (no fitted parameter) and one global linear map's "
        f"{_fmt(lin['sunlit_rms_deg'])}° ({lin['parameters']} parameters): {verdict}. In the shadow: ANFIS "
        f"{_fmt(anfis['shadow_rms_deg'])}°, q-method {_fmt(qm['shadow_rms_deg'])}°, linear "
        f"{_fmt(lin['shadow_rms_deg'])}°. "
        f"Its rate output is {_fmt(anfis['rate_rmse_to_gyro_radps'])} rad/s RMS from the gyro reading it is given "
        f"(rate error {_fmt(anfis['rate_rms_radps'])} rad/s RMS; the gyro's own {_fmt(qm['rate_rms_radps'])})."
    )


def _integrated_sentence(rec: dict) -> str:
    rows = rec["rows"]
    zero = rows[next(k for k in rows if k.startswith("PD law"))]
    lin, anfis = rows["global linear map"], rows["integrated ANFIS"]
    a, z = anfis["sunlit_rmse_Nm"], zero["sunlit_rmse_Nm"]
    if a is None or z is None:
        return "* **Integrated ANFIS**: no sunlit sample to compare."
    closer = "closer to" if a < z else "further from"
    return (
        f"* **Integrated ANFIS** ({anfis['parameters']} fitted parameters): sunlit torque {a:.3g} N·m RMSE from the "
        f"teacher's label, against {z:.3g} N·m for the PD law of the small-angle q-method from the same features "
        f"(no fitted parameter) and {_fmt(lin['sunlit_rmse_Nm'])} N·m for one global linear map ({lin['parameters']} "
        f"parameters): the ANFIS is {closer} the teacher than the zero-parameter law, and "
        f"{anfis['rmse_to_zero_law_Nm']:.3g} N·m RMSE from it (teacher RMS torque {rec['teacher_rms_Nm']:.3g} N·m). "
        "In the shadow: ANFIS "
        f"{_fmt(anfis['shadow_rmse_Nm'])}, zero-parameter law {_fmt(zero['shadow_rmse_Nm'])}, linear "
        f"{_fmt(lin['shadow_rmse_Nm'])} N·m."
    )


def _ablation_table(rows: dict, columns: dict) -> list:
    lines = [
        "| model | fitted parameters | " + " | ".join(columns.values()) + " |",
        "|---|---|" + "---|" * len(columns),
    ]
    for name, r in rows.items():
        lines.append(f"| {name} | {r['parameters']} | " + " | ".join(_fmt(r[k], 4) for k in columns) + " |")
    return lines


def ablation_sentences(record: dict) -> list:
    """What each learned model computes, in words generated from ``ablation.json``'s numbers.

    Parameters
    ----------
    record : dict
        ``ablation.json``.

    Returns
    -------
    list of str
        Markdown bullets.
    """
    return [
        *_controller_sentences(record["controllers"]),
        _observer_sentence(record["observer"]),
        _integrated_sentence(record["integrated"]),
    ]


def ablation_lines(out: Path) -> list:
    """The ablation section (empty if ``ablation.json`` is absent).

    Parameters
    ----------
    out : pathlib.Path
        The reproduction folder.

    Returns
    -------
    list of str
        Markdown lines.
    """
    path = out / ABLATION_FILE
    if not path.is_file():
        return []
    rec = json.loads(path.read_text())
    c, o, i = rec["controllers"], rec["observer"], rec["integrated"]
    return [
        "## What the ANFIS adds: ablations",
        "",
        "Each learned model beside the law its inputs encode with no fitted parameter and one global linear map on "
        "the same inputs (least squares, no constant, on the model's training data), on the same samples. "
        f"Controllers: {c['samples']} samples of held-out teacher flights, against the teacher's (PD) label:",
        "",
        *_ablation_table(
            c["rows"], {"rmse_to_teacher_Nm": "RMSE to the teacher [N·m]", "rmse_to_pd_Nm": "RMSE to the PD law [N·m]"}
        ),
        "",
        f"Observer: its {o['samples']} selection situations ({o['sunlit']} sunlit; they chose it among its candidates, "
        "which favours it):",
        "",
        *_ablation_table(
            o["rows"],
            {
                "sunlit_rms_deg": "sunlit attitude RMS [deg]",
                "shadow_rms_deg": "shadow attitude RMS [deg]",
                "rate_rms_radps": "rate RMS [rad/s]",
                "rate_rmse_to_gyro_radps": "rate output − gyro RMS [rad/s]",
            },
        ),
        "",
        f"Integrated ANFIS: {i['samples']} samples of held-out sensor-fed teacher flights along the orbit "
        f"({i['sunlit']} sunlit), against the teacher's label:",
        "",
        *_ablation_table(
            i["rows"],
            {
                "sunlit_rmse_Nm": "sunlit RMSE [N·m]",
                "shadow_rmse_Nm": "shadow RMSE [N·m]",
                "rmse_to_zero_law_Nm": "RMSE to the zero-parameter law [N·m]",
            },
        ),
        "",
        *ablation_sentences(rec),
        "",
    ]
