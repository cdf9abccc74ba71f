"""Deprecated alias of :mod:`adcs_toolbox.design.classical` (moved in 0.2.0; removed in the next release)."""

import warnings

from adcs_toolbox.design.classical import (
    ClassicalDesign,
    best_classical_design,
)

__all__ = ["ClassicalDesign", "best_classical_design"]

warnings.warn(
    "adcs_toolbox.controllers.classical is deprecated since 0.2.0; import from adcs_toolbox.design.classical "
    "(or adcs_toolbox.design).",
    DeprecationWarning,
    stacklevel=2,
)
