"""TRIAD as in the textbook, one pair of observations at a time (the reference of ``estimation._kernels``).

Black (1964); Markley & Crassidis 2014, ch. 5 (the TRIAD algorithm): from body-frame
observations ``b1, b2`` of directions known in the inertial frame, ``r1, r2``,

    v1 = b1/|b1|,  v2 = (b1 × b2)/|b1 × b2|,  v3 = v1 × v2          (the same with r for w)
    C = v1 w1ᵀ + v2 w2ᵀ + v3 w3ᵀ = [v1 v2 v3] [w1 w2 w3]ᵀ

``C`` maps inertial to body components and ``C r1 ∥ b1`` exactly.
"""

from __future__ import annotations

import numpy as np


def frame(a, b) -> np.ndarray:
    """The orthonormal triad of the pair ``(a, b)`` as the columns of a 3x3 matrix."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v1 = a / np.linalg.norm(a)
    v2 = np.cross(a, b)
    v2 = v2 / np.linalg.norm(v2)
    v3 = np.cross(v1, v2)
    return np.column_stack((v1, v2, v3))


def triad(b1, b2, r1, r2) -> np.ndarray:
    """The attitude matrix ``C`` (inertial to body) of one TRIAD."""
    return frame(b1, b2) @ frame(r1, r2).T
