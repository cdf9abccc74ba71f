"""Validation helpers shared by every layer.

Each helper names the parameter it checks and the form it expected, so that a bad
argument fails at the public boundary with a readable message instead of deep inside
numpy.
"""

from __future__ import annotations

import errno
import math
import os
import stat
import tempfile
from collections.abc import Sequence
from numbers import Real
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.errors import InputTypeError, OutputPathError, ResourceLimitError, ShapeError, ValidationError

__all__ = [
    "as_array",
    "as_vector_batch",
    "positive_float",
    "nonnegative_float",
    "positive_int",
    "time_grid",
    "writable_path",
    "read_only",
    "memory_budget_bytes",
    "check_memory",
    "MEMORY_BUDGET_ENV",
    "MEMORY_FRACTION",
]

MEMORY_BUDGET_ENV = "ADCS_TOOLBOX_MEMORY_BUDGET"
"""Environment variable with the memory budget of logs: bytes, or a number with K/M/G/T (binary) suffix."""
MEMORY_FRACTION = 0.5
"""Default budget: this fraction of the memory available when the check runs."""
_MAX_STEPS = 2.0**53  # beyond this a step count is not an exact float, so n * dt == t_final cannot be checked
_NEVER_REFUSED_BYTES = 16 * 2**20  # check_memory passes smaller work without reading the system


def _shape_text(tail: Sequence[int]) -> str:
    inner = ", ".join(str(n) for n in tail)
    return f"(..., {inner})" if tail else "(...)"


def _holds_bool(value: object) -> bool:
    """Whether ``value`` is a bool, a bool array, or a (nested) list or tuple holding one."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == np.bool_
    if isinstance(value, (list, tuple)):
        return any(_holds_bool(v) for v in value)
    return False


def as_array(value: ArrayLike, name: str, *, tail: Sequence[int] = (), finite: bool = True) -> np.ndarray:
    """Convert ``value`` to a float array whose trailing axes are ``tail``.

    Parameters
    ----------
    value : array_like
        The value to convert.
    name : str
        Parameter name used in error messages.
    tail : sequence of int, optional
        Required trailing shape, e.g. ``(4,)`` for quaternions.
    finite : bool, optional
        If true (default), NaN and infinity are refused.

    Returns
    -------
    numpy.ndarray
        A float64 array (a view when no conversion was needed).

    Raises
    ------
    InputTypeError
        If ``value`` is not numeric, or holds booleans (``True`` is not the number 1 here).
    ShapeError
        If the trailing shape differs from ``tail``.
    ValidationError
        If ``finite`` and the array holds NaN or infinity.
    """
    if value is None:
        raise InputTypeError(f"Expected `{name}` to be a numeric array of shape {_shape_text(tail)}, got None.")
    if _holds_bool(value):  # numpy reads True as 1.0: a TOML `true` in an array of numbers is a typo
        raise InputTypeError(
            f"Expected `{name}` to be a numeric array of shape {_shape_text(tail)}, got booleans in {value!r}."
        )
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(
            f"Expected `{name}` to be a numeric array of shape {_shape_text(tail)}, got {type(value).__name__}."
        ) from exc
    tail = tuple(tail)
    if tail and (arr.ndim < len(tail) or arr.shape[arr.ndim - len(tail) :] != tail):
        raise ShapeError(f"Expected `{name}` to have shape {_shape_text(tail)}, got {arr.shape}.")
    if finite and not np.isfinite(arr).all():
        raise ValidationError(f"Expected `{name}` to be finite, got NaN or infinity.")
    return arr


def as_vector_batch(value: ArrayLike, name: str, size: int) -> np.ndarray:
    """Return ``value`` as a batch of vectors of shape ``(B, size)``.

    A single vector of shape ``(size,)`` becomes ``(1, size)``.

    Parameters
    ----------
    value : array_like
        Vector ``(size,)`` or batch ``(B, size)``.
    name : str
        Parameter name used in error messages.
    size : int
        Length of each vector.

    Returns
    -------
    numpy.ndarray
        Array of shape ``(B, size)``, in the unit of ``value``.

    Raises
    ------
    ShapeError
        If ``value`` is neither ``(size,)`` nor ``(B, size)``.
    """
    arr = as_array(value, name, tail=(size,))
    if arr.ndim == 1:
        return arr[None, :]
    if arr.ndim != 2:
        raise ShapeError(f"Expected `{name}` to have shape ({size},) or (B, {size}), got {arr.shape}.")
    if arr.shape[0] == 0:
        raise ShapeError(f"Expected `{name}` to hold at least one row of {size} values, got shape {arr.shape}.")
    return arr


def _real(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputTypeError(f"Expected `{name}` to be a real number, got {value!r}.")
    out = float(value)
    if not math.isfinite(out):
        raise ValidationError(f"Expected `{name}` to be finite, got {value!r}.")
    return out


def positive_float(value: float, name: str) -> float:
    """Return ``value`` as a float after checking it is finite and > 0.

    Parameters
    ----------
    value : float or int
        The number to check (a bool is refused), in the unit of the parameter.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number.
    ValidationError
        If ``value`` is not finite or is <= 0.
    """
    out = _real(value, name)
    if out <= 0.0:
        raise ValidationError(f"Expected `{name}` > 0, got {value!r}.")
    return out


def nonnegative_float(value: float, name: str) -> float:
    """Return ``value`` as a float after checking it is finite and >= 0.

    Parameters
    ----------
    value : float or int
        The number to check (a bool is refused), in the unit of the parameter.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number.
    ValidationError
        If ``value`` is not finite or is < 0.
    """
    out = _real(value, name)
    if out < 0.0:
        raise ValidationError(f"Expected `{name}` >= 0, got {value!r}.")
    return out


def positive_int(value: int, name: str) -> int:
    """Return ``value`` as an int after checking it is an integer >= 1.

    Parameters
    ----------
    value : int
        The count to check (a bool or a float is refused).
    name : str
        Parameter name used in error messages.

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    InputTypeError
        If ``value`` is not an integer.
    ValidationError
        If ``value`` < 1.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"Expected `{name}` to be an integer >= 1, got {value!r}.")
    if value < 1:
        raise ValidationError(f"Expected `{name}` to be an integer >= 1, got {value!r}.")
    return int(value)


def time_grid(t_final: float, dt: float) -> tuple[float, float, int]:
    """Check a fixed-step time grid and return ``(t_final, dt, n_steps)``.

    Parameters
    ----------
    t_final : float
        Final time, s. Must be at least ``dt`` and a whole multiple of it.
    dt : float
        Step, s. Must be > 0.

    Returns
    -------
    tuple of (float, float, int)
        ``(t_final, dt, n_steps)``: times in s, ``n_steps * dt == t_final`` to 1e-9 relative.

    Raises
    ------
    ValidationError
        If ``dt <= 0``, ``t_final < dt`` or ``t_final`` is not a whole multiple of ``dt``.
    """
    dt = positive_float(dt, "dt")
    t_final = _real(t_final, "t_final")
    if dt < np.finfo(float).tiny:  # a subnormal step: t_final / dt overflows or loses its digits
        raise ValidationError(f"Expected `dt` to be a normal float >= {np.finfo(float).tiny:.3g} s, got {dt!r}.")
    if t_final < dt:
        raise ValidationError(f"Expected `t_final` >= `dt` = {dt!r} s, got {t_final!r}.")
    ratio = t_final / dt
    if not math.isfinite(ratio) or ratio > _MAX_STEPS:
        raise ValidationError(
            f"Expected at most {_MAX_STEPS:.3g} steps of `dt` in `t_final`, got t_final / dt = {ratio:.3g} "
            f"(`dt` = {dt!r} s, `t_final` = {t_final!r} s): use a larger `dt`."
        )
    n_steps = int(round(ratio))
    if abs(n_steps * dt - t_final) > 1e-9 * max(t_final, 1.0):
        raise ValidationError(f"Expected `t_final` to be a whole multiple of `dt` = {dt!r} s, got {t_final!r}.")
    return t_final, dt, n_steps


def read_only(path: str | os.PathLike) -> bool:
    """Whether an existing file has no write permission bit (``chmod a-w``): protected, not to be replaced.

    The mode bits are read rather than :func:`os.access`, which says yes to root.

    Parameters
    ----------
    path : path-like
        An existing file.

    Returns
    -------
    bool
    """
    return not os.stat(path).st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)


def _existing_ancestor(path: Path) -> Path:
    for parent in (path, *path.parents):
        if parent.exists():
            return parent
    return Path(".")


def writable_path(path: str | os.PathLike, name: str, *, kind: str = "dir") -> Path:
    """Check, before any work, that ``path`` can be created and written; return it.

    Nothing is created: a trial file is made and removed in the nearest existing folder
    (so a read-only or full file system is found, whatever the permissions say to root).

    Parameters
    ----------
    path : path-like
        An output folder (``kind="dir"``) or file (``kind="file"``).
    name : str
        The parameter or flag named in errors (e.g. ``"--out"``).
    kind : {"dir", "file"}, keyword-only
        What ``path`` is meant to be.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputTypeError
        If ``path`` is not a string or path.
    OutputPathError
        If ``path`` (or a folder on the way) exists as the other kind, or the nearest
        existing folder cannot be written.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise InputTypeError(f"Expected `{name}` to be a path, got {path!r}.")
    path = Path(path)
    try:
        os.stat(path)
    except FileNotFoundError:
        pass
    except OSError as exc:  # a name too long, a loop of links, a file on the way (ENOTDIR: reported below)
        if exc.errno != errno.ENOTDIR:
            raise OutputPathError(f"`{name}` {str(path)!r} cannot be used: {exc.strerror or exc}.") from None
    if kind == "file" and path.is_file() and read_only(path):
        raise OutputPathError(
            f"`{name}` {str(path)!r} is protected read-only (no write permission bit): it is not replaced; "
            "make it writable or choose another path."
        )
    if kind == "dir" and path.exists() and not path.is_dir():
        raise OutputPathError(f"`{name}` {str(path)!r} is an existing file; expected a folder.")
    if kind == "file" and path.is_dir():
        raise OutputPathError(f"`{name}` {str(path)!r} is an existing folder; expected a file name.")
    folder = _existing_ancestor(path if kind == "dir" else path.parent)
    if not folder.is_dir():
        raise OutputPathError(f"`{name}` {str(path)!r} lies under {str(folder)!r}, which is a file, not a folder.")
    try:
        fd, trial = tempfile.mkstemp(dir=folder, prefix=".adcs-write-check.", suffix=".tmp")
        os.close(fd)
        os.unlink(trial)
    except OSError as exc:
        raise OutputPathError(
            f"`{name}` {str(path)!r} cannot be written ({exc.strerror or exc} in {str(folder)!r})."
        ) from None
    return path


def _parse_bytes(text: str) -> float:
    units = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
    t = text.strip().upper().removesuffix("IB").removesuffix("B")
    number, unit = (t[:-1], t[-1]) if t and t[-1] in units else (t, "")
    try:
        value = float(number) * units[unit]
    except ValueError:
        raise ValidationError(
            f"Expected {MEMORY_BUDGET_ENV} to be a size such as 2000000000 or 4G, got {text!r}."
        ) from None
    if not math.isfinite(value) or value <= 0:
        raise ValidationError(f"Expected {MEMORY_BUDGET_ENV} > 0, got {text!r}.")
    return value


def _available_bytes() -> float | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_budget_bytes(budget: float | None = None) -> float | None:
    """The memory budget of a simulation's logs, bytes.

    Parameters
    ----------
    budget : float, optional
        An explicit budget, bytes (wins over the rest).

    Returns
    -------
    float or None
        ``budget``; else :data:`MEMORY_BUDGET_ENV` if set; else :data:`MEMORY_FRACTION`
        of the available memory; ``None`` when that is unknown (no check).
    """
    if budget is not None:
        return positive_float(budget, "memory_budget")
    text = os.environ.get(MEMORY_BUDGET_ENV)
    if text:
        return _parse_bytes(text)
    available = _available_bytes()
    return None if available is None else MEMORY_FRACTION * available


def check_memory(estimate: float, what: str, advice: str, budget: float | None = None) -> None:
    """Refuse, before allocating, what would need more than the memory budget.

    Parameters
    ----------
    estimate : float
        Bytes the work would allocate.
    what : str
        What needs them (e.g. ``"the logs of 200 runs x 2001 samples"``).
    advice : str
        What to change to need less (e.g. ``"log fewer signals (`log`) or every n-th step (`log_every`)"``).
    budget : float, optional
        Explicit budget, bytes (default :func:`memory_budget_bytes`; without a budget or
        ``ADCS_TOOLBOX_MEMORY_BUDGET``, up to 16 MiB is never refused).

    Raises
    ------
    ResourceLimitError
        If ``estimate`` exceeds the budget.
    """
    if budget is None and estimate <= _NEVER_REFUSED_BYTES and MEMORY_BUDGET_ENV not in os.environ:
        return  # the default budget is read from the system, which costs more than a small run
    limit = memory_budget_bytes(budget)
    if limit is not None and estimate > limit:
        raise ResourceLimitError(
            f"{what} would need {estimate / 2**30:.3g} GiB, over the memory budget of {limit / 2**30:.3g} GiB; "
            f"{advice}, or raise the budget ({MEMORY_BUDGET_ENV}, e.g. 16G; default {MEMORY_FRACTION:.0%} of the "
            "available memory)."
        )
