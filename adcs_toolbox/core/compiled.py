"""Compiled kernels (numba) beside the numpy reference, and the switch between them.

A few blocks spend their step in many small numpy calls on ``(B, 3)`` arrays (TRIAD, the
sensors' rotations, the PWPF modulator and thrusters, the rigid body's RK4 stages); at a
Monte Carlo's batch sizes the call overhead, not the arithmetic, sets their cost. For
those blocks a per-run loop compiled with numba does the same arithmetic; the numpy path
stays the reference, and the tests check that both agree.

Compiled kernels are used when numba imports and the environment variable
``ADCS_TOOLBOX_COMPILED`` is not ``0`` (nor ``false``, ``no``, ``off``);
:func:`compiled_kernels` switches them for a block of code, and a Monte Carlo's workers
follow the caller's setting. Each kernel treats the runs one at a time and uses only ``+ - * /`` and
``sqrt`` (correctly rounded, no fused multiply-add without ``fastmath``), so a run's
numbers do not depend on the batch it is simulated in, as the Monte Carlo's bit-identical
chunking requires. Kernels are compiled at their first call and cached on disk.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from adcs_toolbox.errors import ValidationError

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; its absence falls back to numpy
    numba = None

__all__ = ["available", "enabled", "set_enabled", "compiled_kernels", "kernel"]

_OFF = ("0", "false", "no", "off")  # values of ADCS_TOOLBOX_COMPILED that select the numpy reference
_state = {"enabled": numba is not None and os.environ.get("ADCS_TOOLBOX_COMPILED", "1").strip().lower() not in _OFF}


def available() -> bool:
    """True when numba imports (compiled kernels can be used)."""
    return numba is not None


def enabled() -> bool:
    """True when blocks use their compiled kernels."""
    return _state["enabled"]


def set_enabled(flag: bool) -> bool:
    """Use compiled kernels (``True``) or the numpy reference (``False``); return the previous setting.

    Raises
    ------
    ValidationError
        If ``flag`` is not a bool, or is true without numba installed.
    """
    if not isinstance(flag, bool):
        raise ValidationError(f"Expected `flag` to be True or False, got {flag!r}.")
    if flag and numba is None:
        raise ValidationError("Compiled kernels need numba: `pip install numba`.")
    previous, _state["enabled"] = _state["enabled"], flag
    return previous


@contextmanager
def compiled_kernels(flag: bool) -> Iterator[None]:
    """Context manager: run the enclosed code with compiled kernels on (``True``) or off.

    Examples
    --------
    >>> from adcs_toolbox.core.compiled import compiled_kernels
    >>> with compiled_kernels(False):  # the numpy reference
    ...     pass
    """
    previous = set_enabled(flag)
    try:
        yield
    finally:
        _state["enabled"] = previous


def kernel(function: Callable) -> Callable:
    """Compile ``function`` with ``numba.njit`` (disk cache, no fastmath); unchanged without numba.

    Without numba the function is returned as it is; blocks then never call it, since
    :func:`enabled` is false.
    """
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=True)(function)
