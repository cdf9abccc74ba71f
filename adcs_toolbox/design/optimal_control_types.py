"""What :mod:`~adcs_toolbox.design.optimal_control` returns: optimal trajectories, receding-horizon
actions and training samples, without casadi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OptimalTrajectories", "OptimalActions", "TrainingSamples"]


@dataclass(frozen=True)
class OptimalTrajectories:
    """Optimal open-loop trajectories, one optimal-control problem per start.

    Attributes
    ----------
    time : numpy.ndarray, shape (N + 1,)
        Node times ``t_k = k dt``, s.
    q : numpy.ndarray, shape (n, N + 1, 4)
        Attitude quaternions at the nodes (scalar last, unit norm).
    omega : numpy.ndarray, shape (n, N + 1, 3)
        Body rates at the nodes, rad/s.
    torque : numpy.ndarray, shape (n, N, 3)
        Torque held over ``[t_k, t_{k+1})``, N·m, body axes; ``|τ| <= torque_max`` on every axis.
    cost : numpy.ndarray, shape (n,)
        Eq. 11 over the nodes ``k < N`` (rectangle rule, exact ``|x|``), rad·s + s.
    fuel : numpy.ndarray, shape (n,)
        ``Σ_k Σ_i |τ_k,i| dt``, N·m·s.
    objective : numpy.ndarray, shape (n,)
        What was minimised: ``cost + fuel_weight · fuel``; for :func:`time_optimal_trajectory`
        the final time, s.
    status : tuple of str
        IPOPT's return status per start.
    success : numpy.ndarray, shape (n,)
        IPOPT reported success (a start without success keeps IPOPT's last point).
    iterations : numpy.ndarray, shape (n,)
        IPOPT iterations per start.
    solve_time_s : numpy.ndarray, shape (n,)
        Wall time of each start's solve, s (in its worker process).
    wall_time_s : float
        Wall time of the whole call (warm starts, problem builds, solves), s.
    q_cmd : numpy.ndarray, shape (4,)
        Commanded attitude.
    torque_max : float
        Torque bound per axis, N·m (the largest one for per-axis bounds).
    fuel_weight : float
        λ, rad·s/(N·m·s).
    """

    time: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    torque: np.ndarray
    cost: np.ndarray
    fuel: np.ndarray
    objective: np.ndarray
    status: tuple
    success: np.ndarray
    iterations: np.ndarray
    solve_time_s: np.ndarray
    wall_time_s: float
    q_cmd: np.ndarray
    torque_max: float
    fuel_weight: float

    @property
    def dt(self) -> float:
        """The interval ``dt`` over which each torque is held, s."""
        return float(self.time[1] - self.time[0])


@dataclass(frozen=True)
class OptimalActions:
    """Receding-horizon actions: the first torque of the problem solved from each state.

    Attributes
    ----------
    torque : numpy.ndarray, shape (n, 3)
        The action ``τ_0`` at each state, N·m.
    solutions : OptimalTrajectories
        The full solutions over the horizon (a warm start for the next call).
    """

    torque: np.ndarray
    solutions: OptimalTrajectories


@dataclass(frozen=True)
class TrainingSamples:
    """OCP trajectories resampled on the simulation step as (features, torque) pairs.

    Attributes
    ----------
    features : numpy.ndarray, shape (M, 6)
        :func:`~adcs_toolbox.controllers.anfis_controller.controller_features`: ``[q_e, ω]``.
    torque : numpy.ndarray, shape (M, 3)
        The optimal torque applied at that sample, N·m.
    start : numpy.ndarray, shape (M,)
        Index of the start each sample comes from (for splits by trajectory).
    time : numpy.ndarray, shape (M,)
        Sample time, s.
    """

    features: np.ndarray
    torque: np.ndarray
    start: np.ndarray
    time: np.ndarray
