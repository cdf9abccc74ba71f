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

from adcs_toolbox.anfis._kernels import InferenceParameters, anfis_row
from adcs_toolbox.core._kernels import cross, kernel, multiply, quat_exp_rows, rotate, row_kernel, unit_rows
from adcs_toolbox.core.attitude import as_unit_quat, quat_error, quat_exp, quat_multiply
from adcs_toolbox.core.validation import as_array, as_vector_batch
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.sensors.ports import GYRO_PORT, VECTOR_OBSERVATION_PORTS
from adcs_toolbox.sim.block import Block, Declaration, Port, StepContext, python_fallback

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


FEATURE_WORK = 6  # columns of observer_feature_row's (1, n) scratch: the two reference directions


@row_kernel
def observer_feature_row(
    sun_body: np.ndarray,
    mag_dir: np.ndarray,
    sun_eci: np.ndarray,
    mag_eci: np.ndarray,
    omega_meas: np.ndarray,
    q_cmd: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`observer_features` of one run (the module docstring's equations).

    The reference directions are made unit by :func:`~adcs_toolbox.core._kernels.unit_rows`
    and expressed in the commanded frame by :func:`~adcs_toolbox.core._kernels.rotate`;
    ``s`` is zero when the sun is not seen (``|sun_body|² <= 0.5``).

    Parameters
    ----------
    sun_body, mag_dir : numpy.ndarray, shape (3,)
        Measured sun and field directions, body axes (the sun zero when not seen).
    sun_eci : numpy.ndarray, shape (3,)
        Sun direction, inertial axes.
    mag_eci : numpy.ndarray, shape (3,)
        Field, inertial axes, nT.
    omega_meas : numpy.ndarray, shape (3,)
        Gyro reading, rad/s.
    q_cmd : numpy.ndarray, shape (4,)
        Commanded attitude (unit quaternion, scalar last).
    work : numpy.ndarray, shape (1, >= FEATURE_WORK)
        Scratch (overwritten).
    out : numpy.ndarray, shape (41,)
        Out: the features of :data:`FEATURE_NAMES`.
    """
    seen = 1.0 if sun_body[0] * sun_body[0] + sun_body[1] * sun_body[1] + sun_body[2] * sun_body[2] > 0.5 else 0.0
    for i in range(3):
        work[0, i] = sun_eci[i]
        work[0, 3 + i] = mag_eci[i]
    unit_rows(work[:, 0:3], work[:, 0:3])
    unit_rows(work[:, 3:6], work[:, 3:6])
    c1, c2, c3, c4 = q_cmd[0], q_cmd[1], q_cmd[2], q_cmd[3]
    s1, s2, s3 = rotate(c1, c2, c3, c4, work[0, 0], work[0, 1], work[0, 2])
    s = (s1 * seen, s2 * seen, s3 * seen)
    m = rotate(c1, c2, c3, c4, work[0, 3], work[0, 4], work[0, 5])
    v_s = cross(s[0], s[1], s[2], sun_body[0], sun_body[1], sun_body[2])
    v_m = cross(m[0], m[1], m[2], mag_dir[0], mag_dir[1], mag_dir[2])
    m_vs = m[0] * v_s[0] + m[1] * v_s[1] + m[2] * v_s[2]
    s_vm = s[0] * v_m[0] + s[1] * v_m[1] + s[2] * v_m[2]
    for i in range(3):
        out[i] = v_s[i]
        out[3 + i] = m[i] * m_vs
        out[6 + i] = s[i] * m_vs
        out[9 + i] = v_m[i]
        out[12 + i] = s[i] * s_vm
        out[15 + i] = m[i] * s_vm
    cosine = s[0] * m[0] + s[1] * m[1] + s[2] * m[2]
    sin2 = 1.0 - cosine * cosine
    if sin2 < SIN2_FLOOR:  # NaN stays NaN
        sin2 = SIN2_FLOOR
    for i in range(18):
        out[18 + i] = out[i] / sin2
    for i in range(3):
        out[36 + i] = omega_meas[i]
    out[39] = cosine
    out[40] = seen


@kernel
def observer_feature_rows(
    sun_body: np.ndarray,
    mag_dir: np.ndarray,
    sun_eci: np.ndarray,
    mag_eci: np.ndarray,
    omega_meas: np.ndarray,
    q_cmd: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`observer_feature_row` of every run, with one scratch for the call.

    Parameters
    ----------
    sun_body, mag_dir, sun_eci, mag_eci, omega_meas : numpy.ndarray, shape (N, 3) or (1, 3)
        As for :func:`observer_feature_row`, one row per run or one for all (``mag_eci``
        in nT, ``omega_meas`` in rad/s).
    q_cmd : numpy.ndarray, shape (N, 4) or (1, 4)
        Commanded attitudes.
    out : numpy.ndarray, shape (N, 41)
        Out: the features.
    """
    work = np.empty((1, FEATURE_WORK))
    for b in range(out.shape[0]):
        observer_feature_row(
            sun_body[b if sun_body.shape[0] > 1 else 0],
            mag_dir[b if mag_dir.shape[0] > 1 else 0],
            sun_eci[b if sun_eci.shape[0] > 1 else 0],
            mag_eci[b if mag_eci.shape[0] > 1 else 0],
            omega_meas[b if omega_meas.shape[0] > 1 else 0],
            q_cmd[b if q_cmd.shape[0] > 1 else 0],
            work,
            out[b],
        )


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
        the sun is not seen). NaN is let through (a failed run's samples).
    sun_eci : array_like, shape (B, 3)
        Sun direction, inertial axes.
    mag_eci : array_like, shape (B, 3)
        Field, inertial axes, nT (only its direction is used).
    omega_meas : array_like, shape (B, 3)
        Gyro readings, rad/s.
    q_cmd : array_like, shape (4,) or (B, 4)
        Commanded attitude (unit quaternion, scalar last).

    Returns
    -------
    numpy.ndarray, shape (B, 41)
        The features of :data:`FEATURE_NAMES` (module docstring); dimensionless but for
        the rates (rad/s). Any of the inputs may also be one row for all ``B``.
    """
    rows = [
        as_array(value, name, tail=(3,), finite=name in ("sun_eci", "mag_eci")).reshape(-1, 3)
        for name, value in (
            ("sun_body", sun_body),
            ("mag_dir", mag_dir),
            ("sun_eci", sun_eci),
            ("mag_eci", mag_eci),
            ("omega_meas", omega_meas),
        )
    ]
    commands = as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")
    batch = max(r.shape[0] for r in (*rows, commands))
    for name, r in zip(("sun_body", "mag_dir", "sun_eci", "mag_eci", "omega_meas", "q_cmd"), (*rows, commands)):
        if r.shape[0] not in (1, batch):
            raise ShapeError(f"Expected `{name}` with 1 or {batch} rows, got {r.shape[0]}.")
    out = np.empty((batch, N_FEATURES))
    observer_feature_rows(*rows, commands, out)  # type: ignore[call-arg]  # star-args over kernels
    return out


_OUTPUT_WORK = N_FEATURES + 6 + 4 + FEATURE_WORK  # _observer_output_row's scratch before the ANFIS's own


@row_kernel
def _observer_output_row(
    sun_body: np.ndarray,
    mag_dir: np.ndarray,
    sun_eci: np.ndarray,
    mag_eci: np.ndarray,
    omega_meas: np.ndarray,
    q_cmd: np.ndarray,
    family: int,
    mf_input: np.ndarray,
    premises: np.ndarray,
    rule_mfs: np.ndarray,
    rule_ops: np.ndarray,
    log_weights: np.ndarray,
    defuzz: int,
    term_inputs: np.ndarray,
    theta: np.ndarray,
    work: np.ndarray,
    q_est: np.ndarray,
    omega_est: np.ndarray,
) -> None:
    """The observer's outputs of one run: features, ANFIS ``[δθ, ω]``, ``q = q_cmd ⊗ exp(δθ)``.

    ``exp(δθ)`` is :func:`~adcs_toolbox.core._kernels.quat_exp_rows` over 1 s and the product
    :func:`~adcs_toolbox.core._kernels.multiply`, as :func:`from_rotation_vector`.

    Parameters
    ----------
    sun_body, mag_dir, sun_eci, mag_eci, omega_meas : numpy.ndarray, shape (3,)
        Readings and references as :func:`observer_feature_row` (``mag_eci`` in nT,
        ``omega_meas`` in rad/s).
    q_cmd : numpy.ndarray, shape (4,)
        The commanded attitude the model was trained around.
    family, mf_input, premises, rule_mfs, rule_ops, log_weights, defuzz, term_inputs, theta
        The fitted model, as :func:`adcs_toolbox.anfis._kernels.anfis_row` takes it
        (:class:`~adcs_toolbox.anfis._kernels.InferenceParameters`).
    work : numpy.ndarray, shape (1, >= _OUTPUT_WORK + M + R)
        Scratch (overwritten).
    q_est : numpy.ndarray, shape (4,)
        Out: the attitude estimate (unit quaternion, scalar last).
    omega_est : numpy.ndarray, shape (3,)
        Out: the rate estimate, rad/s.
    """
    features = work[0, 0:N_FEATURES]
    pred = work[0, N_FEATURES : N_FEATURES + 6]
    dq = work[:, N_FEATURES + 6 : N_FEATURES + 10]
    observer_feature_row(
        sun_body, mag_dir, sun_eci, mag_eci, omega_meas, q_cmd, work[:, N_FEATURES + 10 : _OUTPUT_WORK], features
    )
    anfis_row(
        features,
        family,
        mf_input,
        premises,
        rule_mfs,
        rule_ops,
        log_weights,
        defuzz,
        term_inputs,
        theta,
        work[0, _OUTPUT_WORK:],
        pred,
    )
    quat_exp_rows(work[:, N_FEATURES : N_FEATURES + 3], 1.0, dq)
    r1, r2, r3, r4 = multiply(q_cmd[0], q_cmd[1], q_cmd[2], q_cmd[3], dq[0, 0], dq[0, 1], dq[0, 2], dq[0, 3])
    q_est[0] = r1
    q_est[1] = r2
    q_est[2] = r3
    q_est[3] = r4
    for i in range(3):
        omega_est[i] = pred[3 + i]


class ANFISObserver(Block):
    """A fitted ANFIS (41 inputs, 6 outputs) as an attitude and rate observer block.

    Parameters
    ----------
    model : ANFISRegressor or any regressor
        Trained on :func:`adcs_toolbox.experiments.learning.datasets.generate_observer_data`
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
        self.q_cmd = np.ascontiguousarray(as_unit_quat(as_vector_batch(q_cmd, "q_cmd", 4), "q_cmd")[0])
        self._inference = anfis_inference(model)

    def declaration(self) -> Declaration | None:
        """The observer's per-run kernel (both engines), for an ANFISRegressor model.

        Returns
        -------
        Declaration or None
            ``output`` ``_observer_output_row`` with ``q_cmd``, the fields of
            ``model.kernel_parameters()`` (passed as they are) and a work buffer as parameters
            (one for all runs); None for a model that is not an
            :class:`~adcs_toolbox.anfis.ANFISRegressor` (its ``predict`` runs in the Python loop).
        """
        if self._inference is None:
            return None
        work = np.zeros((1, _OUTPUT_WORK + self._inference.work_size))
        return Declaration(
            params={"q_cmd": self.q_cmd, **self._inference._asdict(), "work": work}, output=_observer_output_row
        )

    @python_fallback
    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray], ctx: StepContext) -> dict:
        """``output`` for a regressor that is not an ANFISRegressor (the declared kernel's otherwise): its ``predict``.

        As :meth:`Block.output <adcs_toolbox.sim.Block.output>` (``u``: observations, references and the gyro
        reading (port table)); returns ``q_est`` (B, 4) and ``omega_est`` (B, 3), rad/s.
        """
        features = np.empty((x.shape[0], N_FEATURES))
        observer_feature_rows(*(u[p.name] for p in self.inputs), self.q_cmd[None], features)  # type: ignore[call-arg]  # star-args over kernels
        pred = np.asarray(self.model.predict(features)).reshape(-1, 6)
        return {"q_est": from_rotation_vector(pred[:, :3], self.q_cmd), "omega_est": pred[:, 3:]}


def anfis_inference(model: Any) -> InferenceParameters | None:
    """The inference-kernel parameters of an :class:`~adcs_toolbox.anfis.ANFISRegressor`, else None.

    The ANFIS blocks read them once, when they are built (a model refitted afterwards
    needs a new block).

    Parameters
    ----------
    model : object
        A fitted regressor.

    Returns
    -------
    InferenceParameters or None
        ``model.kernel_parameters()``; None for any other regressor (it runs through its
        ``predict``, in the Python loop only).
    """
    from adcs_toolbox.anfis.model import ANFISRegressor  # with scikit-learn: imported when an ANFIS block is built

    return model.kernel_parameters() if isinstance(model, ANFISRegressor) else None
