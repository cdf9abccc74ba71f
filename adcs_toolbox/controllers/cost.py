"""Deprecated alias of :mod:`adcs_toolbox.design.cost` (moved in 0.2.0; removed in the next release)."""

import warnings

from adcs_toolbox.design.cost import (
    closed_loop_cost,
    training_conditions,
)

__all__ = ["training_conditions", "closed_loop_cost"]

warnings.warn(
    "adcs_toolbox.controllers.cost is deprecated since 0.2.0; import from adcs_toolbox.design.cost "
    "(or adcs_toolbox.design).",
    DeprecationWarning,
    stacklevel=2,
)
