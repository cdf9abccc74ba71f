"""Rigid-body attitude dynamics: Euler's equations (Eq. 1) and quaternion kinematics (Eq. 3)."""

from __future__ import annotations

from functools import partial

import control
import numpy as np

from adcs_toolbox.core import compiled
from adcs_toolbox.core._compiled_attitude import normalize_quaternions
from adcs_toolbox.core.attitude import _unit_quat
from adcs_toolbox.core.validation import as_vector_batch
from adcs_toolbox.dynamics._compiled import rigid_body_rk4
from adcs_toolbox.dynamics.inertia import inertia_matrix
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.block import ContinuousBlock, Port, batch_parameter

__all__ = ["RigidBody"]


def _bilinear_tensor(tensor: np.ndarray) -> np.ndarray:
    """Coefficients ``T`` with ``dx/dt|torque-free = (ω ⊗ x) @ T`` for ``x = [q, ω]``.

    ``(ω ⊗ x)`` is the flattened outer product ``ω_j x_b`` (21 terms): the torque-free
    dynamics are bilinear in ω and the state. Its ``(ω_j, q_k)`` terms carry the
    kinematics ``dq/dt = ½ Ω(ω) q``; its ``(ω_j, ω_k)`` terms carry the gyroscopic
    acceleration ``-I⁻¹ (ω × I ω)``.
    """
    inv = np.linalg.inv(tensor)
    out = np.zeros((21, 7))
    eye = np.eye(3)
    # Ω(e_j) for unit rates: columns of the kinematics.
    omegas = [
        np.array([[0, w[2], -w[1], w[0]], [-w[2], 0, w[0], w[1]], [w[1], -w[0], 0, w[2]], [-w[0], -w[1], -w[2], 0]])
        for w in eye
    ]
    for j in range(3):
        for k in range(4):
            out[j * 7 + k, :4] = 0.5 * omegas[j][:, k]
        for k in range(3):
            out[j * 7 + 4 + k, 4:] = -inv @ np.cross(eye[j], tensor @ eye[k])
    return out


_GYRO_PRODUCTS = [13, 18, 5]  # rows ω2ω3, ω3ω1, ω1ω2 of the products ω_j x_k (row 7 j + k)


def _diagonal(tensors: np.ndarray) -> np.ndarray:
    """The diagonal parts of ``(n, 3, 3)`` tensors, as tensors."""
    return np.einsum("bii->bi", tensors)[:, :, None] * np.eye(3)


def _compiled_step(torque, inertia, inverse, t, x, h):
    out = np.empty_like(x)  # keeps the state's layout (component-major: Fortran order)
    rigid_body_rk4(x, torque, inertia, inverse, h, out)
    return out


class RigidBody(ContinuousBlock):
    """Rotational dynamics of a rigid spacecraft, a continuous block.

    State per run: ``[q1, q2, q3, q4, ω1, ω2, ω3]``, the attitude quaternion of the body
    relative to the inertial frame (scalar last) and the body rate ω_B (rad/s).

    Parameters
    ----------
    inertia : array_like
        Principal moments ``(3,)`` or per run ``(B, 3)``, or symmetric tensors ``(3, 3)``
        or ``(B, 3, 3)``, kg·m², body axes.
    q0 : array_like, shape (4,) or (B, 4)
        Initial attitude (unit quaternion, scalar last). Default: identity.
    omega0 : array_like, shape (3,) or (B, 3)
        Initial body rate, rad/s. Default: zero.
    name : str
        Block name (default ``"plant"``).

    Notes
    -----
    ``I dω/dt = M_c + M_d - ω × (I ω)`` (Eq. 1; the paper's principal-axis form for a
    diagonal I) and ``dq/dt = ½ Ω(ω) q`` (Eq. 3). After each engine step the quaternion is
    renormalised (a projection that changes nothing the integrator got right, and keeps
    ``|q| = 1`` to machine precision over long runs).

    ===============  =====  =====  =============================================
    port             shape  unit   meaning
    ===============  =====  =====  =============================================
    in  torque       (3,)   N·m    control torque M_c, body axes
    in  disturbance  (3,)   N·m    disturbance torque M_d, body axes (default 0)
    out q            (4,)   -      attitude quaternion, body w.r.t. inertial
    out omega        (3,)   rad/s  body angular rate ω_B
    ===============  =====  =====  =============================================
    """

    inputs = (
        Port("torque", (3,), "N·m", "control torque M_c in body axes"),
        Port("disturbance", (3,), "N·m", "disturbance torque M_d in body axes", default=(0.0, 0.0, 0.0)),
    )
    outputs = (
        Port("q", (4,), "-", "attitude quaternion of body w.r.t. inertial, scalar last"),
        Port("omega", (3,), "rad/s", "body angular rate w.r.t. inertial, body axes"),
    )
    n_states = 7

    def __init__(self, inertia, q0=(0.0, 0.0, 0.0, 1.0), omega0=(0.0, 0.0, 0.0), *, name: str = "plant"):
        super().__init__(name)
        self.inertia = inertia_matrix(inertia)
        self.q0 = _unit_quat(as_vector_batch(q0, "q0", 4), "q0")
        self.omega0 = as_vector_batch(omega0, "omega0", 3)
        self._inverse = np.linalg.inv(self.inertia)
        self._shared = self.inertia.shape[0] == 1
        # one shared body, or per-run principal-axis bodies (a Monte Carlo's dispersed
        # moments), run component-major: one table for all runs, plus for per-run moments
        # three per-run gyroscopic coefficients (the table then holds the kinematics only)
        diagonal = not self._shared and bool(np.all(self.inertia == _diagonal(self.inertia)))
        self._component_major = self._shared or diagonal
        self._gyro_t = None
        if not self._component_major:  # (n, 21, 7): the per-run general path
            self._tensor = np.stack([_bilinear_tensor(t) for t in self.inertia])
        if self._shared:
            self._tensor_t = np.ascontiguousarray(_bilinear_tensor(self.inertia[0]).T)  # (7, 21)
        elif diagonal:
            kinematics = _bilinear_tensor(np.eye(3))
            kinematics[:, 4:] = 0.0
            self._tensor_t = np.ascontiguousarray(kinematics.T)
            m = np.einsum("bii->bi", self.inertia)  # moments (B, 3)
            self._gyro_t = np.stack(
                ((m[:, 1] - m[:, 2]) / m[:, 0], (m[:, 2] - m[:, 0]) / m[:, 1], (m[:, 0] - m[:, 1]) / m[:, 2])
            )  # (3, B)
            self._inverse_moments_t = np.ascontiguousarray((1.0 / m).T)

    @property
    def moments(self) -> np.ndarray:
        """Principal moments of inertia, kg·m², shape ``(n, 3)``."""
        return np.linalg.eigvalsh(self.inertia)

    def initial_state(self, batch, rng):
        """Initial ``[q, ω]`` of every run, shape ``(B, 7)``."""
        for value, label in ((self.q0, "q0"), (self.omega0, "omega0"), (self.inertia, "inertia")):
            batch_parameter(value, label, batch)
        # component-major: Fortran order, each of the 7 components contiguous over the runs,
        # which the derivative keeps, so RK4 combines contiguous rows
        x = np.empty((batch, 7), order="F" if self._component_major else "C")
        x[:, :4] = self.q0
        x[:, 4:] = self.omega0
        return x

    def derivative(self, t, x, u):
        """``d[q, ω]/dt`` of shape ``(B, 7)`` (1/s and rad/s²)."""
        return self.held_derivative(u)(t, x)

    def held_derivative(self, u):
        """``f(t, x)`` with the torques held: ``I⁻¹ (M_c + M_d)`` is computed once per step."""
        torque = u["torque"] + u["disturbance"]
        if self._shared:
            return partial(self._component_major_derivative, self._inverse[0] @ torque.T)
        if self._component_major:
            return partial(self._component_major_derivative, self._inverse_moments_t * torque.T)
        return partial(self._per_run_derivative, np.matmul(self._inverse, torque[:, :, None])[:, :, 0])

    def held_step(self, u):
        """One RK4 step ``step(t, x, h)`` with the torques held (compiled per run when kernels are on)."""
        if not compiled.enabled():
            return super().held_step(u)
        return partial(_compiled_step, u["torque"] + u["disturbance"], self.inertia, self._inverse)

    def _component_major_derivative(self, accel_t, t, x):
        xt = x.T  # (7, B), contiguous rows for the component-major state
        products = (xt[4:, None, :] * xt[None, :, :]).reshape(21, -1)  # row 7 j + k: ω_j x_k
        dxt = self._tensor_t @ products
        dxt[4:] += accel_t
        if self._gyro_t is not None:  # per-run moments: the table holds no rate rows
            dxt[4:] += self._gyro_t * products[_GYRO_PRODUCTS]
        return dxt.T

    def _per_run_derivative(self, accel, t, x):
        outer = (x[:, 4:, None] * x[:, None, :]).reshape(x.shape[0], 21)
        dx = np.matmul(outer[:, None, :], self._tensor)[:, 0]
        dx[:, 4:] += accel
        return dx

    def project(self, x):
        """Renormalise the quaternion part of the state."""
        if compiled.enabled():
            normalize_quaternions(x)
            return x
        q = x.T[:4]  # (4, B): contiguous rows for the component-major state
        norm = np.sqrt(np.einsum("ib,ib->b", q, q))
        np.divide(q, norm, out=q, where=norm > 0.0)  # a zeroed (failed) run stays zero
        return x

    def output(self, t, x, u):
        """Attitude and rate read from the state."""
        return {"q": x[:, :4], "omega": x[:, 4:]}

    def angular_momentum(self, omega) -> np.ndarray:
        """Body-frame angular momentum ``I ω`` (N·m·s) for rates ``(B, ..., 3)`` (rad/s)."""
        if self._shared:
            return omega @ self.inertia[0].T
        return np.einsum("bij,b...j->b...i", self.inertia, omega)

    def kinetic_energy(self, omega) -> np.ndarray:
        """Rotational kinetic energy ``½ ωᵀ I ω`` (J) for rates ``(B, ..., 3)`` (rad/s)."""
        return 0.5 * np.sum(omega * self.angular_momentum(omega), axis=-1)

    def linearize(self) -> control.StateSpace:
        """Linear model about rest at a fixed attitude (one shared inertia).

        States ``[q1, q2, q3, ω1, ω2, ω3]`` of the error quaternion relative to the rest
        attitude (``q4 ≈ 1`` drops out), the same for every rest attitude, input ``M_c`` (N·m),
        outputs the states: ``dq_v/dt = ½ ω``, ``dω/dt = I⁻¹ M_c``; each axis is a double
        integrator ``θ'' = M / I`` with ``θ ≈ 2 q``.

        Returns
        -------
        control.StateSpace
            Continuous-time model with 6 states, 3 inputs and 6 outputs.
        """
        if not self._shared:
            raise ValidationError("linearize() needs one `inertia` shared by all runs; got per-run inertias.")
        a = np.zeros((6, 6))
        a[:3, 3:] = 0.5 * np.eye(3)
        b = np.zeros((6, 3))
        b[3:, :] = self._inverse[0]
        return control.ss(
            a,
            b,
            np.eye(6),
            np.zeros((6, 3)),
            inputs=["M1", "M2", "M3"],
            outputs=["q1", "q2", "q3", "w1", "w2", "w3"],
            states=["q1", "q2", "q3", "w1", "w2", "w3"],
            name=f"{self.name}_linear",
        )
