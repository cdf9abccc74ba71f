"""Typed results the steps hand to the report, and their files in the reproduction folder.

The steps write ``evaluation.json`` / ``evaluation_series.npz`` and ``pwpf.json`` /
``pwpf_series.npz`` (the 0.1 layout, unchanged); the report reads them back as
:class:`Evaluation` and :class:`PWPFComparison`, looked up by ``(condition, system)``, so no
code outside this module spells a file key.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_toolbox import metrics
from adcs_toolbox.core.io import write_atomic, write_text_atomic
from adcs_toolbox.sim.result import SimulationResult

__all__ = ["RunMetrics", "RunRecord", "Evaluation", "PWPFRun", "PWPFComparison", "CONDITIONS"]

CONDITIONS = ("nominal", "noise", "uncertainty")
_SEP = "|"  # the files' key separator: "<condition>|<system>[|<signal>]"


def _save_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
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
    """

    fuel_Nms: tuple
    settling_time_s: tuple
    overshoot: tuple
    final_error_deg: tuple
    total_variation_Nm: tuple
    fuel_total_Nms: float
    failed: bool = False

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
        row = {k: tuple(v[0].tolist()) for k, v in s.items()}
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
        for name in ("fuel_Nms", "settling_time_s", "overshoot", "final_error_deg", "total_variation_Nm"):
            out[name] = [list(getattr(self, name))]
        out["fuel_total_Nms"] = [self.fuel_total_Nms]
        return out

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
        names = ("fuel_Nms", "settling_time_s", "overshoot", "final_error_deg", "total_variation_Nm")
        row = {k: tuple(data[k][0]) for k in names}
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
        _save_npz(out / "evaluation_series.npz", series)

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
        _save_npz(out / "pwpf_series.npz", series)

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
