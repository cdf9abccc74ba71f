"""A general adaptive neuro-fuzzy inference system (ANFIS) library.

Knows nothing of spacecraft: numpy, scipy, scikit-learn and numba (its inference kernel),
with the toolbox's core helpers, so it can be lifted out as a package of its own.

>>> from adcs_toolbox.anfis import ANFISRegressor

The names load on first use: the regressor brings scikit-learn (about a second and a half), which a block
running a fitted model's inference kernel (``adcs_toolbox.anfis._kernels``) does not need.
"""

from typing import TYPE_CHECKING

from adcs_toolbox.core.lazy import lazy_exports

__all__ = [
    "ANFISRegressor",
    "FAMILIES",
    "FisLayout",
    "fis_from_text",
    "fis_text",
    "fuzzy_cmeans",
    "read_fis",
    "subtractive_clustering",
    "write_fis",
]

# public name -> the module of adcs_toolbox.anfis that defines it (imported when the name is first asked for)
_LAZY = {
    **dict.fromkeys(["fuzzy_cmeans", "subtractive_clustering"], "clustering"),
    **dict.fromkeys(["fis_from_text", "fis_text", "read_fis", "write_fis"], "fis"),
    "FisLayout": "fis_layout",
    "FAMILIES": "membership",
    "ANFISRegressor": "model",
}

if TYPE_CHECKING:
    from adcs_toolbox.anfis.clustering import fuzzy_cmeans, subtractive_clustering
    from adcs_toolbox.anfis.fis import fis_from_text, fis_text, read_fis, write_fis
    from adcs_toolbox.anfis.fis_layout import FisLayout
    from adcs_toolbox.anfis.membership import FAMILIES
    from adcs_toolbox.anfis.model import ANFISRegressor


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)
