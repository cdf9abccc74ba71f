"""What :func:`~adcs_toolbox.design.tuning.tune_pid` takes and returns: the objective's options
(:class:`TuningCost`) and its answer (:class:`TuningResult`), without casadi.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.errors import InputTypeError

__all__ = ["TuningResult", "TuningCost"]


@dataclass(frozen=True)
class TuningResult:
    """What :func:`~adcs_toolbox.design.tuning.tune_pid` found.

    Attributes
    ----------
    gains : PIDGains
        Optimal gains.
    cost : float
        Predicted mean Eq. 11 cost per initial condition with exact ``|x|`` (the casadi
        model evaluated at the optimum), rad·s + s.
    cost_smoothed : float
        The objective IPOPT minimised (smoothed ``|x|``), per initial condition.
    initial_gains : PIDGains
        The starting point (pole placement unless given).
    initial_cost : float
        Predicted mean cost of the starting point.
    peak_torque_nm : numpy.ndarray, shape (n, 3)
        Predicted largest ``|M_c|`` per run and axis.
    success : bool
        IPOPT reported success.
    status, message : str
        IPOPT's return status, and a one-line summary.
    iterations : int
        IPOPT iterations.
    build_time_s, solve_time_s : float
        Wall time to build the symbolic problem and to solve it.
    stats : dict
        IPOPT's scalar statistics.
    source : {"solver", "best iterate", "start"}
        Where the gains come from: IPOPT's last point, the best iterate whose torque
        constraint held (IPOPT ended worse or infeasible), or the feasible starting point.
    feasible : bool
        The unsaturated peak torque respects the limit on every run, axis and step.
    objective : float
        The exact objective per initial condition (Eq. 11 plus the fuel and settling terms).
    structure : {"paper", "full", "pd"}
        The tuned structure (which gains were free).
    """

    gains: PIDGains
    cost: float
    cost_smoothed: float
    initial_gains: PIDGains
    initial_cost: float
    peak_torque_nm: np.ndarray
    success: bool
    status: str
    message: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    stats: dict = field(default_factory=dict, repr=False)
    source: str = "solver"
    feasible: bool = True
    objective: float = float("nan")
    structure: str = "paper"


@dataclass(frozen=True)
class TuningCost:
    """The objective: Eq. 11 plus optional fuel and settling terms, per initial condition.

    ``J = ∫ (Σ|ω_i| + Σ|q_e,i|) dt + λ ∫ Σ|M_c,i| dt + μ ∫ t Σ|q_e,i| dt``.

    Attributes
    ----------
    fuel_weight : float
        λ, rad/(N·m) (a unit of fuel costs λ units of Eq. 11). 0: the paper's Eq. 11.
    settling_weight : float
        μ, 1/s: the time-weighted error ``∫ t |q_e| dt`` (ITAE), a smooth surrogate of the
        settling time (late error costs more than early error). 0: none.
    """

    fuel_weight: float = 0.0
    settling_weight: float = 0.0

    def __post_init__(self) -> None:
        for name in ("fuel_weight", "settling_weight"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0:
                raise InputTypeError(f"Expected `{name}` to be a finite float >= 0, got {value!r}.")
