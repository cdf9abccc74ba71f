"""The block-diagram simulation API: blocks, diagrams, the batched engine, results.

>>> from adcs_toolbox.sim import Diagram, simulate

The python-control bridges (``to_control``, ``from_control``, ``to_nlsys``) load on first use: python-control
brings scipy.signal and matplotlib with it (about a second), which a simulation does not need.
"""

from typing import TYPE_CHECKING

from adcs_toolbox.core.lazy import lazy_exports
from adcs_toolbox.sim.block import (
    Block,
    CompiledStep,
    ContinuousBlock,
    Draw,
    Port,
    StateLayout,
    StepContext,
    python_fallback,
)
from adcs_toolbox.sim.blocks import Constant, FunctionBlock, RegressorBlock
from adcs_toolbox.sim.declaration import Declaration, kernel, row_kernel
from adcs_toolbox.sim.diagram import Diagram
from adcs_toolbox.sim.engine import simulate
from adcs_toolbox.sim.montecarlo import MonteCarlo, MonteCarloResult, summary_statistics
from adcs_toolbox.sim.result import SignalMap, SimulationResult

__all__ = [
    "Block",
    "ContinuousBlock",
    "Port",
    "StateLayout",
    "StepContext",
    "Declaration",
    "Draw",
    "kernel",
    "row_kernel",
    "python_fallback",
    "CompiledStep",
    "Constant",
    "FunctionBlock",
    "RegressorBlock",
    "Diagram",
    "simulate",
    "to_nlsys",
    "to_control",
    "from_control",
    "MonteCarlo",
    "MonteCarloResult",
    "summary_statistics",
    "SignalMap",
    "SimulationResult",
]

_LAZY = {"to_control": "control_export", "from_control": "control_export", "to_nlsys": "interop"}

if TYPE_CHECKING:
    from adcs_toolbox.sim.control_export import from_control, to_control
    from adcs_toolbox.sim.interop import to_nlsys


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)  # the python-control bridges
