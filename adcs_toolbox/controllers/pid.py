"""Quaternion-feedback PID controller block (the paper's Eq. 9 and 10, sign corrected)."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.controllers._compiled import pid_law
from adcs_toolbox.controllers.gains import PIDGains
from adcs_toolbox.core import compiled
from adcs_toolbox.core.attitude import _error_matrix, _unit_quat
from adcs_toolbox.core.validation import as_vector_batch, positive_float
from adcs_toolbox.errors import InputTypeError
from adcs_toolbox.sim.block import Block, Port, batch_parameter

__all__ = ["QuaternionPID"]


class QuaternionPID(Block):
    """Quaternion-feedback PID with saturation and anti-windup, a discrete block.

    ``M_c = sat(-(K_p q_e + K_d ω + K_q ∫q_e dt + K_ω ∫ω dt), M_c,max)``, where ``q_e`` is
    the vector part of the error quaternion ``q_cmd* ⊗ q`` taken on the shorter rotation
    (``q_e4 >= 0``), ω the body rate (the desired rate is zero), and ``sat`` clips each
    axis to ``±M_c,max`` (Eq. 12).

    Parameters
    ----------
    gains : PIDGains
        Per-axis gains.
    q_cmd : array_like, shape (4,) or (B, 4)
        Commanded attitude (unit quaternion, scalar last).
    torque_max : float
        Saturation ``M_c,max`` per axis, N·m.
    sample_time : float, optional
        Sample period, s (default: every engine step).
    name : str
        Block name (default ``"controller"``).

    Notes
    -----
    State per run: ``[∫q_e dt (3), ∫ω dt (3)]``, integrated by forward Euler at the
    sample time. Anti-windup by conditional integration: on an axis whose command is
    saturated, the integrators are frozen while their integrand would push the command
    further into saturation.

    ===========  =====  =====  ===========================================
    port         shape  unit   meaning
    ===========  =====  =====  ===========================================
    in  q        (4,)   -      attitude quaternion (measured or estimated)
    in  omega    (3,)   rad/s  body rate (measured or estimated)
    out torque   (3,)   N·m    saturated torque command M_c
    out q_error  (3,)   -      error-quaternion vector part q_e
    ===========  =====  =====  ===========================================
    """

    inputs = (
        Port("q", (4,), "-", "attitude quaternion, body w.r.t. inertial"),
        Port("omega", (3,), "rad/s", "body angular rate"),
    )
    outputs = (
        Port("torque", (3,), "N·m", "saturated control torque command M_c, body axes"),
        Port("q_error", (3,), "-", "vector part of the error quaternion q_cmd* ⊗ q"),
    )
    n_states = 6

    def __init__(
        self, gains: PIDGains, q_cmd, torque_max: float, *, sample_time: float | None = None, name: str = "controller"
    ):
        super().__init__(name)
        if not isinstance(gains, PIDGains):
            raise InputTypeError(f"Expected `gains` to be PIDGains, got {type(gains).__name__}.")
        self.gains = gains
        self.q_cmd = _unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")
        self.torque_max = positive_float(torque_max, "torque_max")
        self.sample_time = None if sample_time is None else positive_float(sample_time, "sample_time")
        self._integral = bool(np.any(gains.kq) or np.any(gains.kw))
        # q_e = E(q_cmd) q (Eq. 10); q_cmd is fixed, so E is built once. Only the vector
        # part and the sign of q_e4 are needed: rows 0-2 and row 3.
        matrix = _error_matrix(self.q_cmd)
        self._shared = matrix.shape[0] == 1
        self._error_m = matrix[0] if self._shared else matrix.transpose(0, 2, 1)
        # gains as columns: the law is evaluated component-major, (3, B), like the plant state
        self._minus_kp, self._kd = -gains.kp[:, None], gains.kd[:, None]
        self._kq, self._kw = gains.kq[:, None], gains.kw[:, None]
        self._matrix = np.ascontiguousarray(matrix)  # (n, 4, 4) and gain rows (4, 3) for the compiled law
        self._gain_rows = np.stack((gains.kp, gains.kd, gains.kq, gains.kw)).astype(float)

    def _compiled_law(self, x, u, dt):
        b = x.shape[0]
        torque, q_e, x_next = np.empty((b, 3)), np.empty((b, 3)), np.empty_like(x) if dt > 0 else x
        pid_law(
            u["q"],
            u["omega"],
            x,
            self._matrix,
            self._gain_rows,
            self._integral,
            self.torque_max,
            dt,
            torque,
            q_e,
            x_next,
        )
        return torque, q_e, x_next

    def _error(self, q: np.ndarray) -> np.ndarray:
        """Vector part of the error quaternion on the shorter rotation, ``(B, 3)``."""
        if self._shared:
            err_t = self._error_m @ q.T  # (4, B)
            return np.where(err_t[3] < 0.0, -err_t[:3], err_t[:3]).T
        err = np.matmul(q[:, None, :], self._error_m)[:, 0]
        return np.where(err[:, 3:] < 0.0, -err[:, :3], err[:, :3])

    def initial_state(self, batch, rng):
        """Zero integrators, shape ``(B, 6)``."""
        batch_parameter(self.q_cmd, "q_cmd", batch)
        return np.zeros((batch, 6))

    def _unsaturated(self, x, q_e, omega):
        m_t = self._minus_kp * q_e.T  # (3, B)
        m_t -= self._kd * omega.T
        if self._integral:
            m_t -= self._kq * x[:, :3].T
            m_t -= self._kw * x[:, 3:].T
        return m_t.T

    def output(self, t, x, u):
        """Torque command and error from attitude and rate."""
        if compiled.enabled():
            torque, q_e, _ = self._compiled_law(x, u, 0.0)
            return {"torque": torque, "q_error": q_e}
        q_e = self._error(u["q"])
        m = self._unsaturated(x, q_e, u["omega"])
        np.minimum(m, self.torque_max, out=m)  # saturation, in place on the fresh command
        np.maximum(m, -self.torque_max, out=m)
        return {"torque": m, "q_error": q_e}

    def update(self, t, x, u, dt):
        """Advance the integrators one sample, with conditional anti-windup."""
        if not self._integral:
            return x
        if compiled.enabled():
            return self._compiled_law(x, u, dt)[2]
        q_e = self._error(u["q"])
        omega = u["omega"]
        m = self._unsaturated(x, q_e, omega)
        # the integrand's effect on m is -(kq q_e + kw ω); freeze where it deepens saturation
        push = -(self.gains.kq * q_e + self.gains.kw * omega)
        saturated = np.abs(m) >= self.torque_max
        freeze = saturated & (np.sign(push) == np.sign(m))
        step = np.concatenate((q_e, omega), axis=1) * dt
        step[:, :3][freeze] = 0.0
        step[:, 3:][freeze] = 0.0
        return x + step
