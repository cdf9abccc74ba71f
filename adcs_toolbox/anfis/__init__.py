"""A general adaptive neuro-fuzzy inference system (ANFIS) library.

Knows nothing of spacecraft: numpy, scipy, scikit-learn and numba (its inference kernel),
with the toolbox's core helpers, so it can be lifted out as a package of its own.

>>> from adcs_toolbox.anfis import ANFISRegressor
"""

from adcs_toolbox.anfis.clustering import fuzzy_cmeans, subtractive_clustering
from adcs_toolbox.anfis.membership import FAMILIES
from adcs_toolbox.anfis.model import ANFISRegressor

__all__ = ["ANFISRegressor", "FAMILIES", "fuzzy_cmeans", "subtractive_clustering"]
