"""Typed results the steps hand to the report, and their files in the reproduction folder.

The steps write ``evaluation.json`` / ``evaluation_series.npz`` and ``pwpf.json`` /
``pwpf_series.npz`` (the 0.1 layout, unchanged); the report reads them back as
:class:`Evaluation` and :class:`PWPFComparison`, looked up by ``(condition, system)``, so no
code outside this module spells a file key.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import SupportsInt

import numpy as np
import pandas as pd

from adcs_toolbox import metrics
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.design.tradeoff import mark_front, summarize
from adcs_toolbox.sim.result import SimulationResult

__all__ = [
    "RunMetrics",
    "RunRecord",
    "Evaluation",
    "PWPFRun",
    "PWPFComparison",
    "CONDITIONS",
    "tradeoff_table",
    "save_npz",
    "count_text",
]

CONDITIONS = ("nominal", "noise", "uncertainty")
_FIGURES = (
    "fuel_Nms",
    "settling_time_s",
    "overshoot",
    "final_error_deg",
    "total_variation_Nm",
    "settling_band_s",
    "fuel_to_settle_Nms",
    "peak_torque_Nm",
)
_SEP = "|"  # the files' key separator: "<condition>|<system>[|<signal>]"


def count_text(k: SupportsInt, n: SupportsInt) -> str:
    """A share of runs as the count it is, ``"k/N"`` (never a rounded percentage: 199/200 is not 100 %).

    Parameters
    ----------
    k : int-like
        Runs that meet the condition (e.g. a numpy count).
    n : int-like
        Runs in all.

    Returns
    -------
    str
    """
    return f"{int(k)}/{int(n)}"


def save_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write arrays to an ``.npz`` file atomically.

    Parameters
    ----------
    path : pathlib.Path
        Destination.
    arrays : mapping
        Name -> array.
    """

    def writer(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    write_atomic(path, writer)


def _save_json(path: Path, data: object) -> None:
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")


@dataclass(frozen=True)
class RunMetrics:
    """Closed-loop figures of one run, per axis (x, y, z) or Euler angle (φ, θ, ψ).

    Attributes
    ----------
    fuel_Nms : tuple of float
        ``∫|M| dt`` per axis, N·m·s.
    settling_time_s : tuple of float
        1 % settling time per Euler angle, s (inf: not settled).
    overshoot : tuple of float
        Overshoot per Euler angle, fraction of the initial error.
    final_error_deg : tuple of float
        Final Euler-angle error, degrees.
    total_variation_Nm : tuple of float
        Total variation of the torque per axis, N·m.
    fuel_total_Nms : float
        Fuel over the three axes, N·m·s.
    failed : bool
        The run was marked non-finite by the engine.
    settling_band_s : tuple of float
        Settling time in the absolute band (``metrics.SETTLING_BAND_DEG``) per Euler angle, s.
    fuel_to_settle_Nms : tuple of float
        Fuel per axis until the slowest angle settles in the absolute band, N·m·s.
    peak_torque_Nm : tuple of float
        Largest ``|M_c|`` per axis, N·m.

    Not settled is ``inf`` here and ``null`` in the files (strict JSON).
    """

    fuel_Nms: tuple
    settling_time_s: tuple
    overshoot: tuple
    final_error_deg: tuple
    total_variation_Nm: tuple
    fuel_total_Nms: float
    failed: bool = False
    settling_band_s: tuple = ()
    fuel_to_settle_Nms: tuple = ()
    peak_torque_Nm: tuple = ()

    @classmethod
    def of(cls, result: SimulationResult, q_cmd: np.ndarray, torque_signal: str) -> RunMetrics:
        """The figures of run 0 of a simulation.

        Parameters
        ----------
        result : SimulationResult
            With ``plant.q`` and ``torque_signal`` logged.
        q_cmd : numpy.ndarray, shape (4,)
            Commanded attitude.
        torque_signal : str
            The torque measured (e.g. ``"controller.torque"``, ``"thrusters.torque"``), N·m.

        Returns
        -------
        RunMetrics
        """
        s = metrics.closed_loop_summary(result.signals["plant.q"], result.signals[torque_signal], result.time, q_cmd)
        row = {k: tuple(v[0].tolist()) for k, v in s.items() if k in _FIGURES}
        failed = bool(result.failed[0])
        return cls(**row, fuel_total_Nms=float(s["fuel_Nms"].sum(axis=1)[0]), failed=failed)

    def to_json(self, *, with_failed: bool = True) -> dict:
        """The file layout: each figure as a list of one run's row.

        Parameters
        ----------
        with_failed : bool, keyword-only
            Write the ``failed`` flag first (the evaluation file does, the PWPF file not).

        Returns
        -------
        dict
            JSON-ready.
        """
        out: dict = {"failed": self.failed} if with_failed else {}
        for name in _FIGURES:
            out[name] = [list(getattr(self, name))]
        out["fuel_total_Nms"] = [self.fuel_total_Nms]
        return metrics.json_ready(out)  # type: ignore[return-value]

    @classmethod
    def from_json(cls, data: Mapping) -> RunMetrics:
        """Read :meth:`to_json`'s layout.

        Parameters
        ----------
        data : mapping
            One run's entry of ``evaluation.json`` or ``pwpf.json``.

        Returns
        -------
        RunMetrics
        """
        row = {k: tuple(np.inf if v is None else v for v in data[k][0]) for k in _FIGURES if k in data}
        return cls(**row, fuel_total_Nms=float(data["fuel_total_Nms"][0]), failed=bool(data.get("failed", False)))


@dataclass(frozen=True)
class RunRecord:
    """One system in one condition: figures and time histories.

    Attributes
    ----------
    metrics : RunMetrics
        The figures.
    q : numpy.ndarray, shape (T, 4)
        True attitude.
    torque : numpy.ndarray, shape (T, 3)
        Commanded torque, N·m.
    """

    metrics: RunMetrics
    q: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True)
class Evaluation:
    """Step 4: every compared system in every condition (Tables 3-4, Figures 7-10).

    Attributes
    ----------
    time : numpy.ndarray, shape (T,)
        Sample times, s.
    runs : mapping
        ``(condition, system) -> RunRecord``, in the order run.
    """

    time: np.ndarray
    runs: Mapping[tuple, RunRecord]

    def __getitem__(self, key: tuple) -> RunRecord:
        return self.runs[key]

    def metrics(self, condition: str, system: str) -> RunMetrics:
        """The figures of one system in one condition.

        Parameters
        ----------
        condition : {"nominal", "noise", "uncertainty"}
            The condition.
        system : str
            A compared system's name.

        Returns
        -------
        RunMetrics
        """
        return self.runs[(condition, system)].metrics

    def save(self, out: Path) -> None:
        """Write ``evaluation.json`` and ``evaluation_series.npz`` into ``out``.

        Parameters
        ----------
        out : pathlib.Path
            The reproduction folder.
        """
        table = {f"{c}{_SEP}{s}": r.metrics.to_json() for (c, s), r in self.runs.items()}
        series: dict = {}
        for (c, s), r in self.runs.items():
            series[f"{c}{_SEP}{s}{_SEP}q"] = r.q
            series[f"{c}{_SEP}{s}{_SEP}torque"] = r.torque
        series["time"] = self.time
        _save_json(out / "evaluation.json", table)
        save_npz(out / "evaluation_series.npz", series)

    @classmethod
    def load(cls, out: Path) -> Evaluation:
        """Read what :meth:`save` wrote.

        Parameters
        ----------
        out : pathlib.Path
            The reproduction folder.

        Returns
        -------
        Evaluation
        """
        table = json.loads((out / "evaluation.json").read_text())
        with np.load(out / "evaluation_series.npz", allow_pickle=False) as s:
            runs = {
                tuple(key.split(_SEP)): RunRecord(RunMetrics.from_json(v), s[f"{key}{_SEP}q"], s[f"{key}{_SEP}torque"])
                for key, v in table.items()
            }
            return cls(time=s["time"], runs=runs)


@dataclass(frozen=True)
class PWPFRun:
    """One system through the PWPF modulator and thrusters.

    Attributes
    ----------
    commanded, applied : RunMetrics
        Figures of the controller's command and of the thrusters' torque.
    pulses : int
        Thruster firings (OFF -> ON edges over the three axes).
    q : numpy.ndarray, shape (T, 4)
        True attitude.
    thruster_cmd : numpy.ndarray, shape (T, 3)
        Thruster commands (-1, 0, 1).
    torque_cmd : numpy.ndarray, shape (T, 3)
        Commanded torque, N·m.
    """

    commanded: RunMetrics
    applied: RunMetrics
    pulses: int
    q: np.ndarray
    thruster_cmd: np.ndarray
    torque_cmd: np.ndarray


@dataclass(frozen=True)
class PWPFComparison:
    """Step 5: PID and ANFIS through the PWPF modulator (Figures 11-12).

    Attributes
    ----------
    time : numpy.ndarray, shape (T,)
        Sample times, s.
    runs : mapping
        ``system -> PWPFRun``.
    """

    time: np.ndarray
    runs: Mapping[str, PWPFRun]

    def __getitem__(self, system: str) -> PWPFRun:
        return self.runs[system]

    def save(self, out: Path) -> None:
        """Write ``pwpf.json`` and ``pwpf_series.npz`` into ``out``.

        Parameters
        ----------
        out : pathlib.Path
            The reproduction folder.
        """
        table = {
            name: {
                "commanded": r.commanded.to_json(with_failed=False),
                "applied": r.applied.to_json(with_failed=False),
                "pulses": r.pulses,
            }
            for name, r in self.runs.items()
        }
        series: dict = {}
        for name, r in self.runs.items():
            series[f"{name}{_SEP}q"] = r.q
            series[f"{name}{_SEP}thruster_cmd"] = r.thruster_cmd
            series[f"{name}{_SEP}torque_cmd"] = r.torque_cmd
        series["time"] = self.time
        _save_json(out / "pwpf.json", table)
        save_npz(out / "pwpf_series.npz", series)

    @classmethod
    def load(cls, out: Path) -> PWPFComparison:
        """Read what :meth:`save` wrote.

        Parameters
        ----------
        out : pathlib.Path
            The reproduction folder.

        Returns
        -------
        PWPFComparison
        """
        table = json.loads((out / "pwpf.json").read_text())
        with np.load(out / "pwpf_series.npz", allow_pickle=False) as s:
            runs = {
                name: PWPFRun(
                    RunMetrics.from_json(v["commanded"]),
                    RunMetrics.from_json(v["applied"]),
                    int(v["pulses"]),
                    s[f"{name}{_SEP}q"],
                    s[f"{name}{_SEP}thruster_cmd"],
                    s[f"{name}{_SEP}torque_cmd"],
                )
                for name, v in table.items()
            }
            return cls(time=s["time"], runs=runs)


def _run_columns(runs: pd.DataFrame, names: pd.Index) -> dict:
    """Per-name ``batch`` (first simulated batch, -1 when not batched) and ``feedback`` of a per-run table."""
    groups = runs.groupby("design", sort=False)
    batch = groups["batch"].min() if "batch" in runs else pd.Series(-1, index=names)
    feedback = groups["feedback"].first() if "feedback" in runs else pd.Series("unknown", index=names)
    return {
        "batch": batch.reindex(names).fillna(-1).astype(int).to_numpy(),
        "feedback": feedback.reindex(names).fillna("unknown").to_numpy(),
    }


def tradeoff_table(
    designs: Sequence, design_runs: pd.DataFrame, system_runs: pd.DataFrame, table2_run: int
) -> pd.DataFrame:
    """``tradeoff.csv``: one row per design and per system, over the Monte Carlo starts and on Table 2.

    Parameters
    ----------
    designs : sequence of Design
        The swept designs (their family and parameters are written).
    design_runs, system_runs : pandas.DataFrame
        Per-run tables of :func:`~adcs_toolbox.design.tradeoff.evaluate_designs` and of the
        systems, with the same columns.
    table2_run : int
        The run index of the Table 2 case (the Monte Carlo starts are the runs before it).

    Returns
    -------
    pandas.DataFrame
        ``name``, ``kind`` (design or system), ``family``, ``parameters`` (JSON), the
        :func:`~adcs_toolbox.design.tradeoff.summarize` columns over the Monte Carlo starts,
        ``table2_fuel_Nms``, ``table2_settling_s`` (absolute band), ``table2_settling_1pct_s``,
        ``batch`` (the simulated batch of a design, -1 for a system), ``feedback`` (``"true
        state"`` or ``"noise-free sensors"``: what the loop reads), ``on_front`` (designs
        only), ``dominated_by``, ``dominates`` and ``ties`` (front designs equal within
        :data:`~adcs_toolbox.design.tradeoff.TIE_RTOL` in both).
    """
    families = {d.name: (d.family, json.dumps(dict(d.parameters), sort_keys=True)) for d in designs}
    rows = []
    for kind, runs in (("design", design_runs), ("system", system_runs)):
        mc = summarize(runs, runs=range(table2_run))
        t2 = runs[runs["run"] == table2_run].set_index("design")
        part = mc.assign(
            kind=kind,
            family=[families.get(n, ("system", "{}"))[0] for n in mc.index],
            parameters=[families.get(n, ("system", "{}"))[1] for n in mc.index],
            table2_fuel_Nms=t2["fuel_Nms"].reindex(mc.index).to_numpy(),
            table2_settling_s=t2["settling_band_s"].reindex(mc.index).to_numpy(),
            table2_settling_1pct_s=t2["settling_1pct_s"].reindex(mc.index).to_numpy(),
            **_run_columns(runs, mc.index),
        )
        rows.append(part)
    frame = pd.concat(rows).rename_axis("name").reset_index()
    mark_front(frame)
    first = ["name", "kind", "family", "on_front", "dominated_by", "dominates", "ties"]
    return frame[first + [c for c in frame.columns if c not in first]]
