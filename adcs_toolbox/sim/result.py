"""The result of a simulation: time, logged signals ``(B, T, ...)``, run status."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adcs_toolbox.core.attitude import quat_to_euler321
from adcs_toolbox.errors import ShapeError, ValidationError
from adcs_toolbox.sim import result_export
from adcs_toolbox.sim.block import Port

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr
    from matplotlib.figure import Figure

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

    def qualified_name(self, name: str) -> str:
        """The qualified name ``"block.port"`` of a signal given by either name."""
        return self._key(name)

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
    engine_reason : str
        Why that engine ran: the engine asked for, the reason the diagram cannot compile,
        or ``engine="auto"``'s estimates of both engines' wall times
        (:mod:`adcs_toolbox.sim.engine_choice`).
    compile_seconds : float
        Seconds this call spent on the first call of a newly planned compiled loop: its
        compilation (or load from numba's disk cache) and that call's runs; 0 when the
        loop was ready (or the Python loop ran).
    ports : dict of str to Port
        The output port of each logged signal by qualified name ``"block.port"``: its ``unit``,
        ``description`` and ``shape``, which :meth:`to_dataframe`, :meth:`to_csv`,
        :meth:`to_xarray` and :meth:`plot` show.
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
        engine_reason: str = "",
        compile_seconds: float = 0.0,
        ports: Mapping[str, Port] | None = None,
    ) -> None:
        self.engine = engine
        self.engine_reason = engine_reason
        self.ports = {name: port for name, port in (ports or {}).items() if name in signals}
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

    def to_dataframe(self, signals: str | Sequence[str] | None = None) -> pd.DataFrame:
        """A tidy :class:`pandas.DataFrame`: one row per run and sample, units in ``attrs``.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Signals to include (default: all). A vector signal ``"omega"`` becomes
            columns ``omega[0]``, ``omega[1]``, ...

        Returns
        -------
        pandas.DataFrame
            Columns ``run``, ``time`` (s) and the signal components;
            ``attrs["units"]`` maps every column to its port's unit (``"-"``
            dimensionless, e.g. ``{"time": "s", "omega[0]": "rad/s"}``) and
            ``attrs["descriptions"]`` to its port's description.
        """
        return result_export.to_dataframe(self, self._pick(signals))

    def to_csv(self, path: str | os.PathLike, signals: str | Sequence[str] | None = None) -> Path:
        """Write the tidy table as CSV with units in the headers, atomically.

        Headers are ``run``, ``time [s]`` and ``block.port[j] [unit]``, e.g.
        ``plant.q[0] [-]``, ``plant.omega[2] [rad/s]`` (a scalar signal has no ``[j]``).
        The file is plain text: :meth:`read_csv` or :func:`pandas.read_csv` load it
        without running code.

        Parameters
        ----------
        path : path-like
            Destination file; its folder is created if needed.
        signals : str or sequence of str, optional
            Signals to include (default: all).

        Returns
        -------
        pathlib.Path
            The path written.
        """
        return result_export.write_csv(self, path, self._pick(signals))

    @staticmethod
    def read_csv(path: str | os.PathLike) -> pd.DataFrame:
        """Read a table written by :meth:`to_csv`, the header units into ``attrs["units"]``.

        Parameters
        ----------
        path : path-like
            The CSV file.

        Returns
        -------
        pandas.DataFrame
            Columns ``run``, ``time`` (s), ``block.port[j]``; ``attrs["units"]`` maps
            each to its unit.
        """
        return result_export.read_csv(path)

    def to_xarray(self, signals: str | Sequence[str] | None = None) -> xr.Dataset:
        """An :class:`xarray.Dataset` of the signals, with names, units and run status.

        Dimensions are ``run`` (0 .. B-1), ``time`` (s) and one component dimension per
        signal, named ``<signal>_component`` with coordinates ``q1, q2, q3, q4`` for a
        quaternion (scalar last) and ``x, y, z`` for a 3-vector (the axes of the frame in
        its description); a scalar signal has no component dimension, a matrix signal
        has ``<signal>_row`` and ``<signal>_column``. Variables are named as in
        :meth:`to_dataframe` (the bare port name when unambiguous) and share memory with
        :attr:`signals`.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Signals to include (default: all).

        Returns
        -------
        xarray.Dataset
            Each variable's ``attrs``: ``units`` and ``description`` (its port's),
            ``signal`` and ``long_name`` (the qualified name ``"block.port"``). The
            coordinate ``failed`` (along ``run``) marks failed runs; the dataset's
            ``attrs`` hold ``engine`` and ``notes``.

        Raises
        ------
        BackendError
            If xarray is not installed (``pip install 'adcs_toolbox[xarray]'``).

        Examples
        --------
        >>> ds = result.to_xarray()  # doctest: +SKIP
        >>> ds["omega"].sel(omega_component="z", run=0)  # doctest: +SKIP
        """
        return result_export.to_xarray(self, self._pick(signals))

    def euler_deg(self, signal: str = "plant.q") -> np.ndarray:
        """3-2-1 Euler angles of a logged quaternion signal, in degrees.

        Parameters
        ----------
        signal : str, optional
            A quaternion signal ``(B, T, 4)``, scalar last, body w.r.t. inertial
            (default ``"plant.q"``; bare names work as in :attr:`signals`).

        Returns
        -------
        numpy.ndarray, shape (B, T, 3)
            ``(φ, θ, ψ)`` = (roll about x, pitch about y, yaw about z) in degrees, as
            :func:`adcs_toolbox.core.attitude.quat_to_euler321`; NaN where the
            quaternion is not finite (a failed run's samples).

        Raises
        ------
        ShapeError
            If the signal's last axis is not of length 4.
        ValidationError
            If a finite sample is not a unit quaternion.
        """
        q = self.signals[signal]
        if q.ndim != 3 or q.shape[-1] != 4:
            raise ShapeError(f"euler_deg needs a quaternion signal (B, T, 4); {signal!r} has shape {q.shape}.")
        euler = np.full(q.shape[:-1] + (3,), np.nan)
        finite = np.isfinite(q).all(axis=-1)
        if finite.any():
            try:
                euler[finite] = np.rad2deg(quat_to_euler321(q[finite]))
            except ValidationError as exc:
                raise ValidationError(f"Signal {signal!r} is not a unit quaternion: {exc}") from None
        return euler

    def plot(self, signals: str | Sequence[str] | None = None, *, runs: Sequence[int] | None = None) -> Figure:
        """Plot signals against time, one subplot per signal, with names and units.

        Parameters
        ----------
        signals : str or sequence of str, optional
            Signals to plot (default: all).
        runs : sequence of int, optional
            Runs to draw (default: all, up to 20).

        Returns
        -------
        matplotlib.figure.Figure
            The y-axis of each subplot reads ``block.port [unit]`` (e.g.
            ``plant.omega [rad/s]``); the legend names the components (``q1`` .. ``q4``,
            ``x, y, z``), each in one colour across runs; the x-axis is ``time [s]``.
        """
        names = self._pick(signals)
        runs = list(range(min(self.batch, 20))) if runs is None else list(runs)
        for r in runs:
            if not 0 <= r < self.batch:
                raise ValidationError(f"Expected `runs` within [0, {self.batch}), got {r}.")
        return result_export.plot(self, names, runs)
