"""Deprecated location of the compiled attitude kernels: they live in :mod:`adcs_toolbox.core._kernels`.

Kept as a thin re-export while the blocks move their imports; removed afterwards.
"""

from __future__ import annotations

from adcs_toolbox.core._kernels import dcm_to_quat, normalize_quaternions, rotate, rotate_rows

__all__ = ["rotate", "rotate_rows", "dcm_to_quat", "normalize_quaternions"]
