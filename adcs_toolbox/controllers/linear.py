"""Deprecated alias of :mod:`adcs_toolbox.design.linear` (moved in 0.2.0; removed in the next release)."""

import warnings

from adcs_toolbox.design.linear import (
    axis_controller,
    axis_plant,
    closed_loop,
    loop_analysis,
    loop_transfer,
    lqr_gains,
    pole_placement_gains,
)

__all__ = [
    "axis_plant",
    "axis_controller",
    "loop_transfer",
    "closed_loop",
    "loop_analysis",
    "lqr_gains",
    "pole_placement_gains",
]

warnings.warn(
    "adcs_toolbox.controllers.linear is deprecated since 0.2.0; import from adcs_toolbox.design.linear "
    "(or adcs_toolbox.design).",
    DeprecationWarning,
    stacklevel=2,
)
