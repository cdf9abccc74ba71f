"""Views of a :class:`~adcs_toolbox.sim.result.SimulationResult` that keep names and units.

The methods ``to_dataframe``, ``to_csv``, ``read_csv``, ``to_xarray`` and ``plot`` of
:class:`~adcs_toolbox.sim.result.SimulationResult` call the functions here. Every unit and
description comes from the :class:`~adcs_toolbox.sim.block.Port` that outputs the signal.

Components are named the way a GNC engineer reads them:

* a quaternion (a ``(4,)`` port named ``q`` or ``q_...``, or described as a quaternion):
  ``q1, q2, q3, q4``, scalar last (the toolbox's convention, as scipy's);
* any other ``(3,)`` signal: ``x, y, z``, the axes of the frame its description names
  (body axes for ``omega`` and ``torque``, inertial for ``mag_eci``);
* a scalar ``(1,)`` signal has no component axis;
* other shapes: integer indices along each axis.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from adcs_toolbox.core.io import write_atomic
from adcs_toolbox.errors import BackendError, ValidationError

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["SignalInfo", "component_labels", "read_csv"]

_QUATERNION = ("q1", "q2", "q3", "q4")
_AXES = ("x", "y", "z")
_HEADER = re.compile(r"^(?P<name>.*) \[(?P<unit>[^\[\]]*)\]$")
_UNIT_ONLY = re.compile(r"^\[[^\[\]]*\]$")


class SignalInfo(NamedTuple):
    """What a logged signal is: names, unit, description and the shape of one run's sample.

    Parameters
    ----------
    name : str
        Qualified name ``"block.port"``.
    label : str
        The bare port name when it is unambiguous, else the qualified name.
    unit : str
        The port's unit (``"-"`` dimensionless; ``""`` when the result has no port for it).
    description : str
        The port's one-line description.
    shape : tuple of int
        Shape of one run's value at one sample.
    """

    name: str
    label: str
    unit: str
    description: str
    shape: tuple


def component_labels(port_name: str, shape: tuple, description: str = "") -> tuple[str, ...] | None:
    """Names of a signal's components (see the module docstring).

    Parameters
    ----------
    port_name : str
        Bare port name, e.g. ``"q"`` or ``"omega"``.
    shape : tuple of int
        Shape of one run's sample.
    description : str, optional
        The port's description (``"quaternion"`` in it marks a quaternion).

    Returns
    -------
    tuple of str or None
        ``("q1", "q2", "q3", "q4")``, ``("x", "y", "z")``, ``("0", "1", ...)`` for a
        one-axis signal; ``None`` for a scalar or a signal of several axes.
    """
    shape = tuple(shape)
    if shape in ((), (1,)) or len(shape) > 1:
        return None
    quaternion = port_name == "q" or port_name.startswith("q_") or "quaternion" in description.lower()
    if shape == (4,) and quaternion:
        return _QUATERNION
    if shape == (3,):
        return _AXES
    return tuple(str(j) for j in range(shape[0]))


def signal_info(result: Any, name: str) -> SignalInfo:
    """The :class:`SignalInfo` of logged signal ``name`` (qualified or bare).

    Parameters
    ----------
    result : SimulationResult
        The simulation's result (its time, signals, ports and run status).
    name : str
        A logged signal.

    Returns
    -------
    SignalInfo
    """
    data = result.signals[name]
    qualified = result.signals.qualified_name(name)
    port = result.ports.get(qualified)
    unit, description = (port.unit, port.description) if port is not None else ("", "")
    return SignalInfo(qualified, result.signals.display_name(name), unit, description, tuple(data.shape[2:]))


def _flat_labels(info: SignalInfo) -> list[str]:
    """One legend label per flattened component: ``q1``, ``x``, ``[i,j]``; ``""`` for a scalar."""
    labels = component_labels(info.name.split(".", 1)[1], info.shape, info.description)
    if labels is not None:
        return list(labels)
    if info.shape in ((), (1,)):
        return [""]
    return ["[" + ",".join(str(i) for i in index) + "]" for index in np.ndindex(*info.shape)]


def columns(result: Any, names: Sequence[str], *, qualified: bool = False) -> tuple[dict, dict, dict]:
    """Tidy columns of ``names``: ``run``, ``time`` (s), then ``label[j]`` per component.

    Parameters
    ----------
    result : SimulationResult
        The result.
    names : sequence of str
        Signals to include.
    qualified : bool, keyword-only
        Name columns ``block.port[j]`` rather than by the display label.

    Returns
    -------
    (dict, dict, dict)
        Column name to values, to unit and to description.
    """
    b, t = result.batch, result.time.size
    data: dict[str, np.ndarray] = {"run": np.repeat(np.arange(b), t), "time": np.tile(result.time, b)}
    units = {"run": "-", "time": "s"}
    descriptions = {"run": "run index in the batch", "time": "simulation time"}
    for name in names:
        info = signal_info(result, name)
        flat = result.signals[name].reshape(b * t, -1)
        base = info.name if qualified else info.label
        for j in range(flat.shape[1]):
            column = f"{base}[{j}]" if flat.shape[1] > 1 else base
            data[column], units[column], descriptions[column] = flat[:, j], info.unit, info.description
    return data, units, descriptions


def to_dataframe(result: Any, names: Sequence[str]) -> pd.DataFrame:
    """The tidy frame of :meth:`SimulationResult.to_dataframe`, units in ``attrs``.

    Parameters
    ----------
    result : SimulationResult
        The simulation's result (its time, signals, ports and run status).
    names : sequence of str
        Logged signals.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    data, units, descriptions = columns(result, names)
    frame = pd.DataFrame(data)
    frame.attrs["units"] = units
    frame.attrs["descriptions"] = descriptions
    return frame


def write_csv(result: Any, path: str | os.PathLike, names: Sequence[str]) -> Path:
    """Write the tidy table of ``names`` as CSV, headers ``block.port[j] [unit]``, atomically.

    Parameters
    ----------
    result : SimulationResult
        The simulation's result (its time, signals, ports and run status).
    path : str or os.PathLike
        The CSV file.
    names : sequence of str
        Logged signals.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import pandas as pd

    data, units, _ = columns(result, names, qualified=True)
    headers = [column if column == "run" else f"{column} [{units[column]}]" for column in data]
    frame = pd.DataFrame(dict(zip(headers, data.values())))
    return write_atomic(path, lambda tmp: frame.to_csv(tmp, index=False))


def _header_names(path: str, headers: list[str]) -> tuple[list[str], dict[str, str]]:
    """Column names and units of a result table's header row, refusing a malformed header by column."""
    names: list[str] = []
    units: dict[str, str] = {}
    for k, header in enumerate(headers, start=1):
        text = header.strip()
        match = _HEADER.match(text)
        if match:
            name, unit = match["name"].strip(), match["unit"].strip()
        elif _UNIT_ONLY.match(text):
            name, unit = "", text
        elif "[" in text or "]" in text:
            raise ValidationError(
                f"{path!r}: header of column {k} {header!r} has a broken unit bracket; expected 'name [unit]'."
            )
        else:
            name, unit = text, "-"
        if not name:
            raise ValidationError(f"{path!r}: column {k} has no name (header {header!r}).")
        if name in units:
            raise ValidationError(f"{path!r}: column {name!r} appears twice (columns {names.index(name) + 1} and {k}).")
        names.append(name)
        units[name] = unit
    for required in ("run", "time"):
        if required not in units:
            raise ValidationError(f"{path!r} is not a result table: no {required!r} column (header {headers!r}).")
    return names, units


def _numbers(path: str, names: list[str], cells: np.ndarray, first_line: int) -> np.ndarray:
    """The table's cells as floats (an empty cell is NaN, as pandas writes it), refusing text by row and column."""
    try:
        return np.where(cells == "", "nan", cells).astype(float)
    except ValueError:
        pass
    for i, row in enumerate(cells):
        for j, cell in enumerate(row):
            try:
                float(cell or "nan")
            except ValueError:
                raise ValidationError(
                    f"{path!r}, line {first_line + i}, column {names[j]!r}: expected a number, got {str(cell)!r}."
                ) from None
    raise AssertionError("unreachable")  # pragma: no cover


def read_csv(path: str | os.PathLike) -> pd.DataFrame:
    """Read a CSV written by :meth:`SimulationResult.to_csv` (plain text: no code is run).

    The file is checked whole before a table is returned: UTF-8 (a byte-order mark is
    skipped), a header of distinct names each ``name`` or ``name [unit]`` with ``run`` and
    ``time`` among them, at least one row, every row as long as the header and ending in a
    line break (a file cut short is refused), every cell a number (an empty cell is NaN,
    as pandas writes a failed run's samples), ``run`` whole numbers >= 0 and ``time`` finite.

    Parameters
    ----------
    path : path-like
        The CSV file.

    Returns
    -------
    pandas.DataFrame
        Columns ``run`` (int), ``time`` (s) and ``block.port[j]`` (floats), the units taken
        out of the headers into ``attrs["units"]`` (a header without one, such as ``run``, is ``"-"``).

    Raises
    ------
    ValidationError
        Naming the file, and the line and column where it can: unreadable, not UTF-8,
        empty, a malformed or repeated header, no rows, a row cut short or too long, a file
        that does not end with a line break, a cell that is not a number, a bad ``run`` or
        ``time``.
    """
    import csv
    import io

    import pandas as pd

    where = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ValidationError(f"Cannot read result table {where!r}: {exc.strerror or exc}.") from exc
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValidationError(f"{where!r} is not UTF-8 text (byte {exc.start}): not a result table.") from None
    if not text.strip():
        raise ValidationError(f"{where!r} is empty: not a result table.")
    if not text.endswith("\n"):
        raise ValidationError(f"{where!r} does not end with a line break: the file was cut short (truncated?).")
    try:
        rows = list(csv.reader(io.StringIO(text, newline=""), strict=True))
    except csv.Error as exc:
        raise ValidationError(f"Cannot read result table {where!r}: {exc}.") from None
    names, units = _header_names(where, rows[0])
    body = rows[1:]
    blank = next((i for i, row in enumerate(body) if not row), None)
    if blank is not None:
        raise ValidationError(f"{where!r}, line {blank + 2}: an empty line inside the table.")
    if not body:
        raise ValidationError(f"{where!r} has a header but no rows (truncated?).")
    bad = next((i for i, row in enumerate(body) if len(row) != len(names)), None)
    if bad is not None:
        raise ValidationError(
            f"{where!r}, line {bad + 2}: {len(body[bad])} cells, expected {len(names)} as in the header "
            "(a row cut short or too long)."
        )
    values = _numbers(where, names, np.array(body, dtype=str), 2)
    run = values[:, names.index("run")]
    wrong = ~(np.isfinite(run) & (run >= 0) & (run == np.round(run)) & (run <= 2**53))  # 1e20 is no int64
    if wrong.any():
        i = int(np.argmax(wrong))
        raise ValidationError(
            f"{where!r}, line {i + 2}, column 'run': expected a run index, a whole number in [0, 2**53], "
            f"got {body[i][0]!r}."
        )
    time = values[:, names.index("time")]
    if not np.isfinite(time).all():
        i = int(np.argmax(~np.isfinite(time)))
        raise ValidationError(f"{where!r}, line {i + 2}, column 'time': expected a finite time in s.")
    frame = pd.DataFrame({name: values[:, j] for j, name in enumerate(names)})
    frame["run"] = frame["run"].astype(np.int64)
    frame.attrs["units"] = units
    return frame


def _dims(info: SignalInfo) -> tuple[list[str], dict[str, Any]]:
    """Component dimensions of a signal and their coordinates."""
    labels = component_labels(info.name.split(".", 1)[1], info.shape, info.description)
    if labels is not None:
        return [f"{info.label}_component"], {f"{info.label}_component": list(labels)}
    if info.shape in ((), (1,)):
        return [], {}
    names = [f"{info.label}_row", f"{info.label}_column"] if len(info.shape) == 2 else None
    names = names or [f"{info.label}_axis{k}" for k in range(len(info.shape))]
    return names, {dim: np.arange(n) for dim, n in zip(names, info.shape)}


def to_xarray(result: Any, names: Sequence[str]) -> xr.Dataset:
    """The dataset of :meth:`SimulationResult.to_xarray`.

    Parameters
    ----------
    result : SimulationResult
        The simulation's result (its time, signals, ports and run status).
    names : sequence of str
        Logged signals.

    Returns
    -------
    xarray.Dataset
    """
    try:
        import xarray as xr
    except ImportError as exc:
        raise BackendError(
            f"SimulationResult.to_xarray needs xarray ({exc}); pip install 'adcs_toolbox[xarray]'."
        ) from None
    coords: dict[str, Any] = {
        "run": ("run", np.arange(result.batch), {"description": "run index in the batch"}),
        "time": ("time", result.time, {"units": "s", "description": "simulation time"}),
        "failed": ("run", np.asarray(result.failed, bool), {"description": "run stopped by a non-finite value"}),
    }
    variables = {}
    for name in names:
        info = signal_info(result, name)
        dims, component_coords = _dims(info)
        data = result.signals[name].reshape(result.batch, result.time.size, *info.shape)
        if not dims:
            data = data.reshape(result.batch, result.time.size)
        coords.update(component_coords)
        attrs = {"units": info.unit, "description": info.description, "long_name": info.name, "signal": info.name}
        variables[info.label] = xr.Variable(["run", "time", *dims], data, attrs)
    return xr.Dataset(variables, coords=coords, attrs={"engine": result.engine, "notes": "; ".join(result.notes)})


def plot(result: Any, names: Sequence[str], runs: Sequence[int]) -> Figure:
    """The figure of :meth:`SimulationResult.plot`: one subplot per signal, legends by component.

    Parameters
    ----------
    result : SimulationResult
        The simulation's result (its time, signals, ports and run status).
    names : sequence of str
        Logged signals, one subplot each.
    runs : sequence of int
        Runs drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 2.2 * len(names)), squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        info = signal_info(result, name)
        flat = result.signals[name].reshape(result.batch, result.time.size, -1)
        labels = _flat_labels(info)
        for r in runs:  # a component keeps its colour across runs; a scalar's runs take the cycle's colours
            for j, label in enumerate(labels):
                colour = f"C{j % 10}" if len(labels) > 1 else None
                ax.plot(result.time, flat[r, :, j], lw=1, color=colour, label=label if r == runs[0] else None)
        ax.set_ylabel(f"{info.name} [{info.unit}]" if info.unit else info.name)
        if len(labels) > 1:
            ax.legend(loc="upper right", fontsize="small", ncol=min(len(labels), 6))
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    return fig
