"""The paper's ANFIS observer (§4.2, Figure 3): sensor data in, attitude and rates out.

Output parameterisation: the attitude is learned as the rotation vector ``δθ`` (rad) of
the body relative to the *commanded* attitude, ``q = q_cmd ⊗ exp(δθ)``. Near the operating
point this is smooth and one-to-one: no quaternion sign ambiguity (``q`` and ``-q``
would be two targets for one input) and no Euler-angle singularity; rates are the
body rates (rad/s).

Inputs (41, :func:`observer_features`), all computed from what the spacecraft measures
and knows. With ``s`` and ``m`` the sun and field reference directions in the commanded
frame, ``C(q_cmd) r`` (``s = 0`` when the sun is not seen), and the *direction errors*
``v_s = s × sun_body`` and ``v_m = m × mag_dir`` (zero at the command; to first order
``v = -(I - r rᵀ) δθ``, the gradient of Wahba's cost):

* the direction errors and their products with the geometry (18): ``v_s, m(m·v_s),
  s(m·v_s), v_m, s(s·v_m), m(s·v_m)``, and the same divided by ``sin²`` of the sun–field
  angle, ``1 - (s·m)²`` floored at :data:`SIN2_FLOOR` (18);
* the gyro reading (3);
* the cosine of the sun–field angle ``s·m`` and whether the sun is seen (2).

Why these: the small-angle attitude error is ``δθ = -W⁻¹(a_s v_s + a_m v_m)`` with
``W = (a_s + a_m) I - a_s s sᵀ - a_m m mᵀ``. ``W`` and its inverse lie in the algebra
spanned by ``I, s sᵀ, m mᵀ, s mᵀ, m sᵀ``, whose structure depends on ``s·m`` alone, so
``δθ`` — and any PD torque of it — is *linear* in the 18 products with coefficients that
are functions of ``s·m`` only. Those coefficients grow like ``1 / (1 ∓ s·m)`` as the two
directions become parallel (the rotation about them becomes unobservable); with the
products also divided by ``1 - (s·m)²``, smooth coefficients on both sets follow them.
A first-order Takagi–Sugeno model whose rules read ``s·m`` and the sun flag
(:data:`PREMISE_FEATURES`) and whose consequents are linear in the products and the gyro
without a constant (:data:`ERROR_FEATURES`, or :data:`PRODUCT_FEATURES` without the
divided ones) can therefore represent the estimator, the controller or both, at every
orbit position and season, and outputs exactly zero at rest at the command. In the
Earth's shadow the sun terms vanish and the rotation about the field line is not
observable from one sample: the rules of the sun-not-seen region learn what the field
and the gyro still tell.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import (
    as_unit_quat,
    cross_product,
    inertial_to_body,
    quat_error,
    quat_exp,
    quat_multiply,
    unit_vectors,
)
from adcs_toolbox.core.validation import as_vector_batch
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.sensors.ports import GYRO_PORT, VECTOR_OBSERVATION_PORTS
from adcs_toolbox.sim.block import Block, Port, StepContext

__all__ = [
    "observer_features",
    "rotation_vector",
    "from_rotation_vector",
    "ANFISObserver",
    "N_FEATURES",
    "ERROR_FEATURES",
    "PREMISE_FEATURES",
    "PRODUCT_FEATURES",
    "FEATURE_NAMES",
    "SIN2_FLOOR",
]

_PRODUCTS = ("v_s", "m(m·v_s)", "s(m·v_s)", "v_m", "s(s·v_m)", "m(s·v_m)")
FEATURE_NAMES = (
    *(f"{name}[{i}]" for name in _PRODUCTS for i in range(3)),
    *(f"{name}[{i}]/sin²" for name in _PRODUCTS for i in range(3)),
    *(f"omega_meas[{i}]" for i in range(3)),
    "s·m",
    "sun_seen",
)
N_FEATURES = len(FEATURE_NAMES)
ERROR_FEATURES = tuple(range(N_FEATURES - 2))  # zero at rest at the command: the consequent inputs
# the products and the gyro without the ones divided by sin² (they amplify the sensor noise where
# the sun and the field are near parallel: the integrated controller flies worse with them)
PRODUCT_FEATURES = tuple(i for i in ERROR_FEATURES if not FEATURE_NAMES[i].endswith("/sin²"))
PREMISE_FEATURES = (N_FEATURES - 2, N_FEATURES - 1)  # the geometry the rules are scheduled on
SIN2_FLOOR = 0.05  # 1 - (s·m)² below this (sun and field within 13° of parallel) is held at it


def rotation_vector(q: ArrayLike, q_cmd: ArrayLike) -> np.ndarray:
    """Rotation vector of the attitude relative to the command, the shorter rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Attitudes, unit quaternions (scalar last).
    q_cmd : array_like, shape (..., 4)
        Commanded attitudes; broadcast against ``q``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``δθ`` (rad, body axes) with ``q = q_cmd ⊗ exp(δθ)``, ``|δθ| <= π``.
    """
    e = quat_error(q, q_cmd)  # q_cmd* ⊗ q with e4 >= 0
    s = np.linalg.norm(e[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, e[..., 3:4])
    return e[..., :3] * np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0)


def from_rotation_vector(dtheta: ArrayLike, q_cmd: ArrayLike) -> np.ndarray:
    """The attitude a rotation vector away from the command, ``q_cmd ⊗ exp(δθ)``.

    Parameters
    ----------
    dtheta : array_like, shape (..., 3)
        Rotation vectors ``δθ``, rad, body axes.
    q_cmd : array_like, shape (4,) or (..., 4)
        Commanded attitude(s), unit quaternions (scalar last).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar last.
    """
    dq = quat_exp(dtheta, 1.0)  # the rotation by δθ: ω = δθ over 1 s
    return quat_multiply(np.broadcast_to(q_cmd, dq.shape), dq)


def observer_features(
    sun_body: ArrayLike,
    mag_dir: ArrayLike,
    sun_eci: ArrayLike,
    mag_eci: ArrayLike,
    omega_meas: ArrayLike,
    q_cmd: ArrayLike,
) -> np.ndarray:
    """The 41 inputs of the sensor-fed ANFIS models from readings and reference vectors.

    Parameters
    ----------
    sun_body, mag_dir : array_like, shape (B, 3)
        Measured sun and field directions, body axes (unit; the sun reading is zero when
        the sun is not seen).
    sun_eci : array_like, shape (B, 3)
        Sun direction, inertial axes.
    mag_eci : array_like, shape (B, 3)
        Field, inertial axes, nT (only its direction is used).
    omega_meas : array_like, shape (B, 3)
        Gyro readings, rad/s.
    q_cmd : array_like, shape (4,)
        Commanded attitude (unit quaternion, scalar last).

    Returns
    -------
    numpy.ndarray, shape (B, 41)
        The features of :data:`FEATURE_NAMES` (module docstring); dimensionless but for
        the rates (rad/s).
    """
    sun_body = np.asarray(sun_body, dtype=float)
    mag_dir = np.asarray(mag_dir, dtype=float)
    qc = np.broadcast_to(q_cmd, (sun_body.shape[0], 4))
    seen = (np.einsum("ij,ij->i", sun_body, sun_body) > 0.5)[:, None]
    s = inertial_to_body(qc, unit_vectors(sun_eci)) * seen
    m = inertial_to_body(qc, unit_vectors(mag_eci))
    v_s, v_m = cross_product(s, sun_body), cross_product(m, mag_dir)

    def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", a, b)[:, None]

    m_vs, s_vm = dot(m, v_s), dot(s, v_m)
    products = np.concatenate((v_s, m * m_vs, s * m_vs, v_m, s * s_vm, m * s_vm), axis=1)
    cosine = dot(s, m)
    sin2 = np.maximum(1.0 - cosine**2, SIN2_FLOOR)
    return np.concatenate((products, products / sin2, omega_meas, cosine, seen.astype(float)), axis=1)


class ANFISObserver(Block):
    """A fitted ANFIS (41 inputs, 6 outputs) as an attitude and rate observer block.

    Parameters
    ----------
    model : ANFISRegressor or any regressor
        Trained on :func:`adcs_toolbox.experiments.datasets.generate_observer_data`
        (:data:`N_FEATURES` features, outputs ``[δθ, ω]``).
    q_cmd : array_like, shape (4,)
        The commanded attitude the model was trained around.
    name : str
        Block name (default ``"anfis_observer"``).

    ==============  =====  =====  ===================================
    port            shape  unit   meaning
    ==============  =====  =====  ===================================
    in  sun_body    (3,)   -      measured sun direction, body axes
    in  mag_dir     (3,)   -      measured field direction, body axes
    in  sun_eci     (3,)   -      sun direction, inertial axes
    in  mag_eci     (3,)   nT     field, inertial axes
    in  omega_meas  (3,)   rad/s  gyro reading
    out q_est       (4,)   -      attitude estimate
    out omega_est   (3,)   rad/s  rate estimate
    ==============  =====  =====  ===================================
    """

    inputs = (*VECTOR_OBSERVATION_PORTS, GYRO_PORT)
    outputs = (
        Port("q_est", (4,), "-", "attitude estimate"),
        Port("omega_est", (3,), "rad/s", "body-rate estimate"),
    )

    def __init__(self, model: Any, q_cmd: ArrayLike, *, name: str = "anfis_observer") -> None:
        super().__init__(name)
        if not callable(getattr(model, "predict", None)):
            raise InputTypeError(f"Expected `model` to have predict(), got {type(model).__name__}.")
        n_in = getattr(model, "n_features_in_", N_FEATURES)
        n_out = getattr(model, "n_outputs_", 6)
        if n_in != N_FEATURES or n_out != 6:
            raise ShapeError(f"Expected a model trained for {N_FEATURES} inputs and 6 outputs, got {n_in} and {n_out}.")
        self.model = model
        self.q_cmd = as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0]

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """Attitude and rate from this sample's readings.

        Parameters
        ----------
        t : float
            Time, s.
        x : numpy.ndarray, shape (B, 0)
            No state.
        u : mapping of str to numpy.ndarray
            Observations, references and the gyro reading (port table).
        ctx : StepContext
            Unused.

        Returns
        -------
        dict
            ``q_est`` (B, 4) and ``omega_est`` (B, 3), rad/s.
        """
        features = observer_features(
            u["sun_body"], u["mag_dir"], u["sun_eci"], u["mag_eci"], u["omega_meas"], self.q_cmd
        )
        pred = np.asarray(self.model.predict(features)).reshape(-1, 6)
        return {"q_est": from_rotation_vector(pred[:, :3], self.q_cmd), "omega_est": pred[:, 3:]}
