"""The report's section on the ablations: a table per learned model and what it computes, from ``ablation.json``."""

from __future__ import annotations

import json
from pathlib import Path

from adcs_toolbox.experiments.reproduce.ablation import ABLATION_FILE

__all__ = ["ablation_lines", "ablation_sentences"]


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
            f"({linear['parameters']} parameters, fitted on the teacher's data) is {linear['rmse_to_pd_Nm']:.2g} N·m "
            "RMSE from the PD law."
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
