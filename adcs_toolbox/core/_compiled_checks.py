"""Deprecated location of ``all_finite_rows``: it lives in :mod:`adcs_toolbox.core._kernels`.

Kept as a thin re-export while the engine moves its import; removed afterwards.
"""

from __future__ import annotations

from adcs_toolbox.core._kernels import all_finite_rows

__all__ = ["all_finite_rows"]
