"""Deprecated alias of :mod:`adcs_toolbox.design.tuning` (moved in 0.2.0; removed in the next release)."""

import warnings

from adcs_toolbox.design.tuning import (
    TuningResult,
    limit_clause,
    tune_pid,
)

__all__ = ["TuningResult", "tune_pid", "limit_clause"]

warnings.warn(
    "adcs_toolbox.controllers.tuning is deprecated since 0.2.0; import from adcs_toolbox.design.tuning "
    "(or adcs_toolbox.design).",
    DeprecationWarning,
    stacklevel=2,
)
