"""Offline design tools: casadi optimal PID tuning (the only casadi importer), python-control
linear analysis, the best feasible classical PD, the Eq. 11 cost measured in the engine, and
the fuel–settling trade-off front of classical designs (:mod:`adcs_toolbox.design.tradeoff`).

These run the engine or an optimiser themselves; the blocks they design live in
:mod:`adcs_toolbox.controllers`.
"""

from adcs_toolbox.design.anfis_casadi import anfis_expression, anfis_function
from adcs_toolbox.design.anfis_tuning import ANFISTuningReport, anfis_closed_loop_cost, tune_anfis_controller
from adcs_toolbox.design.classical import ClassicalDesign, best_classical_design
from adcs_toolbox.design.cost import closed_loop_cost, training_conditions
from adcs_toolbox.design.linear import (
    axis_controller,
    axis_plant,
    closed_loop,
    loop_analysis,
    loop_transfer,
    lqr_gains,
    pole_placement_gains,
)
from adcs_toolbox.design.optimal_control import (
    OptimalActions,
    OptimalTrajectories,
    TrainingSamples,
    optimal_action,
    optimal_trajectories,
    time_optimal_trajectory,
    training_samples,
)
from adcs_toolbox.design.tradeoff import (
    TIE_RTOL,
    Design,
    compare,
    design_sweep,
    dominance_counts,
    evaluate_designs,
    lqr_family,
    non_dominated,
    pd_grid,
    summarize,
    tuned_family,
)
from adcs_toolbox.design.tuning import TuningCost, TuningResult, limit_clause, tune_pid

__all__ = [
    "axis_plant",
    "axis_controller",
    "loop_transfer",
    "closed_loop",
    "loop_analysis",
    "lqr_gains",
    "pole_placement_gains",
    "ClassicalDesign",
    "best_classical_design",
    "closed_loop_cost",
    "training_conditions",
    "TuningCost",
    "TuningResult",
    "limit_clause",
    "tune_pid",
    "Design",
    "pd_grid",
    "lqr_family",
    "tuned_family",
    "design_sweep",
    "evaluate_designs",
    "summarize",
    "non_dominated",
    "dominance_counts",
    "compare",
    "TIE_RTOL",
    "anfis_expression",
    "anfis_function",
    "ANFISTuningReport",
    "anfis_closed_loop_cost",
    "tune_anfis_controller",
    "OptimalTrajectories",
    "OptimalActions",
    "TrainingSamples",
    "optimal_trajectories",
    "optimal_action",
    "training_samples",
    "time_optimal_trajectory",
]
