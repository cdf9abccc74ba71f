"""Davenport's q-method, one set of observations at a time (the reference of ``estimation.quest``).

Wahba's problem: find the attitude matrix minimising ``L(C) = ½ Σ a_i |b_i - C r_i|²``.
Davenport's q-method (Markley & Crassidis 2014, ch. 5): with

    B = Σ a_i b_i r_iᵀ,   S = B + Bᵀ,   z = Σ a_i b_i × r_i,   σ = tr B,
    K = [[S - σ I3, z], [zᵀ, σ]]       (scalar-last quaternion order)

the loss is ``L = λ0 - qᵀ K q`` with ``λ0 = Σ a_i``, so the optimal quaternion is the
eigenvector of ``K`` for its largest eigenvalue. The QUEST covariance of the small
rotation error is ``P = [Σ a_i (I - b_i b_iᵀ)]⁻¹`` (Shuster 1981).
"""

from __future__ import annotations

import numpy as np

from reference.sensors import attitude_matrix


def davenport_k(body, ref, weights) -> np.ndarray:
    """Davenport's 4x4 matrix ``K`` of one set of ``m`` observations (unit vectors)."""
    bmat = sum(a * np.outer(b, r) for a, b, r in zip(weights, body, ref))
    z = sum(a * np.cross(b, r) for a, b, r in zip(weights, body, ref))
    sigma = np.trace(bmat)
    k = np.zeros((4, 4))
    k[:3, :3] = bmat + bmat.T - sigma * np.eye(3)
    k[:3, 3] = z
    k[3, :3] = z
    k[3, 3] = sigma
    return k


def q_method(body, ref, weights) -> np.ndarray:
    """The optimal quaternion (scalar last, ``q4 >= 0``): eigenvector of the largest eigenvalue of ``K``."""
    values, vectors = np.linalg.eig(davenport_k(body, ref, weights))
    q = np.real(vectors[:, np.argmax(np.real(values))])
    q = q / np.linalg.norm(q)
    return -q if q[3] < 0 else q


def wahba_loss(q, body, ref, weights) -> float:
    """``L(C(q)) = ½ Σ a_i |b_i - C(q) r_i|²``."""
    c = attitude_matrix(q)
    return 0.5 * sum(a * np.sum((b - c @ r) ** 2) for a, b, r in zip(weights, body, ref))


def quest_covariance(body, weights) -> np.ndarray:
    """``P = [Σ a_i (I - b_i b_iᵀ)]⁻¹``, rad², body axes."""
    return np.linalg.inv(sum(a * (np.eye(3) - np.outer(b, b)) for a, b in zip(weights, body)))
