"""The result of a simulation: time, logged signals ``(B, T, ...)``, run status."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from adcs_toolbox.errors import ValidationError

__all__ = ["SignalMap", "SimulationResult"]


class SignalMap(Mapping):
    """Logged signals by name, each an array of shape ``(B, T, *port.shape)``.

    Keys are qualified names ``"block.port"``; a bare port name works too when only one
    block outputs it.
    """

    def __init__(self, data: dict, aliases: dict) -> None:
        self._data = data
        self._aliases = {k: v for k, v in aliases.items() if v in data}

    def _key(self, name: str) -> str:
        if name in self._data:
            return name
        if name in self._aliases:
            return self._aliases[name]
        raise KeyError(
            f"No logged signal {name!r}; logged: {', '.join(sorted(self._data))}"
            + (f" (or by bare name: {', '.join(sorted(self._aliases))})" if self._aliases else "")
        )

    def __getitem__(self, name: str) -> np.ndarray:
        return self._data[self._key(name)]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self._data or name in self._aliases)

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def display_name(self, name: str) -> str:
        """The bare name of a signal when it is unambiguous, else its qualified name."""
        key = self._key(name)
        bare = key.split(".", 1)[1]
        return bare if self._aliases.get(bare) == key else key


class SimulationResult:
    """Time histories of a batched simulation.

    Attributes
    ----------
    time : numpy.ndarray, shape (T,)
        Sample times, s, from 0 to ``t_final`` inclusive.
    signals : SignalMap
        Logged signals, ``(B, T, ...)`` each: one documented axis order, batch first.
    failed : numpy.ndarray of bool, shape (B,)
        Runs stopped by a non-finite value (only with ``on_nonfinite="mark"``); their
        samples from the failure on are NaN.
    failures : tuple of dict
        For each failed run: ``run``, ``block``, ``signal``, ``time`` (s).
    scenario : object
        What was simulated (a scenario object or ``None``), kept for reports.
    notes : tuple of str
        What the engine warned about during the run (e.g. a step too coarse for the
        body rate, :class:`~adcs_toolbox.errors.StepSizeWarning`).
    engine : str
        ``"compiled"`` (one numba loop), or ``"python (<reason>)"`` naming why the Python
        loop ran, e.g. the block without a compiled step.
    compile_seconds : float
        Seconds this call spent on the first call of a newly planned compiled loop: its
        compilation (or load from numba's disk cache) and that call's runs; 0 when the
        loop was ready (or the Python loop ran).
    """

    def __init__(
        self,
        time: np.ndarray,
        signals: SignalMap,
        *,
        failed: np.ndarray | None = None,
        failures: Sequence[dict] = (),
        scenario: Any = None,
        notes: Sequence[str] = (),
        engine: str = "python",
        compile_seconds: float = 0.0,
    ) -> None:
        self.engine = engine
        self.compile_seconds = float(compile_seconds)
        self.time = time
        self.notes = tuple(notes)
        self.signals = signals
        self.batch = next(iter(signals.values())).shape[0] if len(signals) else 0
        self.failed = np.zeros(self.batch, bool) if failed is None else failed
        self.failures = tuple(failures)
        self.scenario = scenario

    @property
    def success(self) -> bool:
        """True when every run reached ``t_final`` with finite values."""
        return not bool(self.failed.any())

    @property
    def message(self) -> str:
        """A one-line summary of how the runs ended."""
        if self.success:
            return f"{self.batch} run(s) completed"
        first = self.failures[0]
        return (
            f"{int(self.failed.sum())} of {self.batch} run(s) failed; first: run {first['run']}, "
            f"block {first['block']!r}, signal {first['signal']!r}, t = {first['time']:.6g} s"
        )

    @property
    def dt(self) -> float:
        """Sample interval, s."""
        return float(self.time[1] - self.time[0])

    def __repr__(self) -> str:
        return f"SimulationResult(batch={self.batch}, samples={self.time.size}, signals=[{', '.join(self.signals)}])"

    def _pick(self, signals) -> list:
        names = list(self.signals) if signals is None else [signals] if isinstance(signals, str) else list(signals)
        for name in names:
            self.signals[name]  # raises KeyError naming what exists
        return names

    def to_dataframe(self, signals: str | Sequence[str] | None = None):
        """A tidy :class:`pandas.DataFrame`: one row per run and sample.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Signals to include (default: all). A vector signal ``"omega"`` becomes
            columns ``omega[0]``, ``omega[1]``, ...

        Returns
        -------
        pandas.DataFrame
            Columns ``run``, ``time`` (s) and the signal components.
        """
        import pandas as pd

        names = self._pick(signals)
        b, t = self.batch, self.time.size
        columns: dict[str, np.ndarray] = {
            "run": np.repeat(np.arange(b), t),
            "time": np.tile(self.time, b),
        }
        for name in names:
            data = self.signals[name].reshape(b * t, -1)
            label = self.signals.display_name(name)
            for j in range(data.shape[1]):
                columns[f"{label}[{j}]" if data.shape[1] > 1 else label] = data[:, j]
        return pd.DataFrame(columns)

    def plot(self, signals: str | Sequence[str] | None = None, *, runs: Sequence[int] | None = None):
        """Plot signals against time, one subplot per signal.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Signals to plot (default: all).
        runs : sequence of int, optional
            Runs to draw (default: all, up to 20).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        names = self._pick(signals)
        runs = list(range(min(self.batch, 20))) if runs is None else list(runs)
        for r in runs:
            if not 0 <= r < self.batch:
                raise ValidationError(f"Expected `runs` within [0, {self.batch}), got {r}.")
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 2.2 * len(names)), squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            data = self.signals[name]
            flat = data.reshape(self.batch, self.time.size, -1)
            for r in runs:
                for j in range(flat.shape[2]):
                    ax.plot(
                        self.time, flat[r, :, j], lw=1, label=f"[{j}]" if r == runs[0] and flat.shape[2] > 1 else None
                    )
            ax.set_ylabel(self.signals.display_name(name))
            if flat.shape[2] > 1:
                ax.legend(loc="upper right", fontsize="small", ncol=flat.shape[2])
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        return fig
