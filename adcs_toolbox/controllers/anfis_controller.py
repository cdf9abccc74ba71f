"""ANFIS controllers as blocks: the paper's ANFIS controller (§4.1) and integrated ANFIS (§4.4)."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.core.attitude import _error_matrix, _unit_quat
from adcs_toolbox.core.validation import as_vector_batch, positive_float
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.estimation.anfis_observer import N_FEATURES, observer_features
from adcs_toolbox.sensors.ports import GYRO_PORT, VECTOR_OBSERVATION_PORTS
from adcs_toolbox.sim.block import Block, Port

__all__ = ["ANFISController", "IntegratedANFIS", "controller_features"]


def _check_model(model, n_in: int, n_out: int):
    if not callable(getattr(model, "predict", None)):
        raise InputTypeError(f"Expected `model` to have predict(), got {type(model).__name__}.")
    got_in = getattr(model, "n_features_in_", n_in)
    got_out = getattr(model, "n_outputs_", n_out)
    if got_in != n_in or got_out != n_out:
        raise ShapeError(f"Expected a model trained for {n_in} inputs and {n_out} outputs, got {got_in} and {got_out}.")
    return model


def controller_features(q, omega, q_cmd) -> np.ndarray:
    """The ANFIS controller's inputs ``[q_e (3), ω (3)]`` (Figure 2): error vector part, shorter rotation."""
    err = q @ _error_matrix(q_cmd).T
    q_e = np.where(err[..., 3:] < 0, -err[..., :3], err[..., :3])
    return np.concatenate((q_e, omega), axis=-1)


class ANFISController(Block):
    """Torque from the quaternion error and rate by a fitted model (6 inputs, 3 outputs), saturated.

    ==========  =====  =====  ===========================================
    port        shape  unit   meaning
    ==========  =====  =====  ===========================================
    in  q       (4,)   -      attitude quaternion (measured or estimated)
    in  omega   (3,)   rad/s  body rate (measured or estimated)
    out torque  (3,)   N·m    saturated torque command
    ==========  =====  =====  ===========================================
    """

    inputs = (
        Port("q", (4,), "-", "attitude quaternion, body w.r.t. inertial"),
        Port("omega", (3,), "rad/s", "body angular rate"),
    )
    outputs = (Port("torque", (3,), "N·m", "saturated control torque command"),)

    def __init__(self, model, q_cmd, torque_max: float, *, name: str = "controller"):
        super().__init__(name)
        self.model = _check_model(model, 6, 3)
        self.q_cmd = _unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]
        self.torque_max = positive_float(torque_max, "torque_max")

    def output(self, t, x, u):
        """Model torque, clipped to ``±M_c,max``."""
        m = np.asarray(self.model.predict(controller_features(u["q"], u["omega"], self.q_cmd))).reshape(-1, 3)
        return {"torque": np.clip(m, -self.torque_max, self.torque_max)}


class IntegratedANFIS(Block):
    """The integrated estimator-controller (Figures 5–6): sensor readings in, torque out.

    Inputs are what the spacecraft measures and knows: the measured sun and field
    directions, the same reference directions in the commanded frame and the gyro (the
    15 features of :func:`~adcs_toolbox.estimation.observer_features`).

    ==============  =====  =====  ===================================
    port            shape  unit   meaning
    ==============  =====  =====  ===================================
    in  sun_body    (3,)   -      measured sun direction, body axes
    in  mag_dir     (3,)   -      measured field direction, body axes
    in  sun_eci     (3,)   -      sun direction, inertial axes
    in  mag_eci     (3,)   nT     field, inertial axes
    in  omega_meas  (3,)   rad/s  gyro reading
    out torque      (3,)   N·m    saturated torque command
    ==============  =====  =====  ===================================
    """

    inputs = (*VECTOR_OBSERVATION_PORTS, GYRO_PORT)
    outputs = (Port("torque", (3,), "N·m", "saturated control torque command"),)

    def __init__(self, model, q_cmd, torque_max: float, *, name: str = "controller"):
        super().__init__(name)
        self.model = _check_model(model, N_FEATURES, 3)
        self.q_cmd = _unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]
        self.torque_max = positive_float(torque_max, "torque_max")

    def output(self, t, x, u):
        """Model torque from this sample's readings, clipped to ``±M_c,max``."""
        features = observer_features(
            u["sun_body"], u["mag_dir"], u["sun_eci"], u["mag_eci"], u["omega_meas"], self.q_cmd
        )
        m = np.asarray(self.model.predict(features)).reshape(-1, 3)
        return {"torque": np.clip(m, -self.torque_max, self.torque_max)}
