"""Fixed-step integrators for batched states (numpy only)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["rk4_step"]


def rk4_step(f: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One classical fourth-order Runge–Kutta step.

    Parameters
    ----------
    f : callable
        Derivative ``f(t, x) -> dx/dt`` with ``dx/dt`` of the shape of ``x``.
    t : float
        Time at the start of the step, s.
    x : numpy.ndarray
        State at ``t``, any shape (a batch ``(B, n)`` in the engine).
    h : float
        Step length, s.

    Returns
    -------
    numpy.ndarray
        State at ``t + h``; local error O(h⁵).
    """
    half = 0.5 * h
    k1 = f(t, x)
    k2 = f(t + half, x + half * k1)
    k3 = f(t + half, x + half * k2)
    k4 = f(t + h, x + h * k3)
    step = k2 + k3  # x + h/6 (k1 + 2 k2 + 2 k3 + k4), in place on one temporary
    step *= 2.0
    step += k1
    step += k4
    step *= h / 6.0
    step += x
    return step
