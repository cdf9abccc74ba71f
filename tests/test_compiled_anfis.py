"""The ANFIS inference kernel and the compiled steps of the ANFIS blocks.

* the kernel against ``ANFISRegressor.predict`` for every membership-function family and
  every input and consequent option (to rounding: predict sums in another order);
* the blocks' Python methods against the numpy path they replaced (to rounding);
* ``engine="compiled"`` against ``engine="python"`` to the bit, on the plant truth (the
  controller and the PD + bounded correction) and on the shipped sensor-fed systems (the
  combined ANFIS observer + controller, the integrated ANFIS, with per-run attitudes,
  inertias and orbit starts as in ``test_bit_identity.py``, whose loops they share), several
  batches, sample times, substeps, decimation, noise, a limited sun-sensor field of view and
  the Earth's shadow; a run's result does not depend on its batch.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from _small_models import INERTIA, OBSERVER_X, OBSERVER_Y, PD, Q_CMD, SCENARIO, controller_model, sensor_model
from test_bit_identity import CATALOGUE_SCENARIO, case_group, system_name

from adcs_toolbox.anfis import ANFISRegressor, fis_from_text
from adcs_toolbox.anfis._kernels import FAMILY_CODES, anfis_rows
from adcs_toolbox.controllers.anfis_controller import (
    ANFISController,
    IntegratedANFIS,
    SafeANFISController,
    controller_features,
)
from adcs_toolbox.core.attitude import euler321_to_quat, inertial_to_body, unit_vectors
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.environment import OrbitStarts
from adcs_toolbox.errors import StepSizeWarning
from adcs_toolbox.estimation import ANFISObserver
from adcs_toolbox.estimation.anfis_observer import (
    from_rotation_vector,
    observer_features,
)
from adcs_toolbox.experiments.catalogue.systems import SystemSpec, build_system
from adcs_toolbox.sim import Diagram, compiled, simulate
from adcs_toolbox.sim.block import StepContext

RNG = np.random.default_rng(19)


def _close(kernel, predict) -> None:
    """Equal to rounding: 1e-12 relative, and 1e-12 of the outputs' scale near their zeros."""
    scale = np.nanmax(np.abs(predict)) if np.isfinite(predict).any() else 1.0
    np.testing.assert_allclose(kernel, predict, rtol=1e-12, atol=1e-12 * scale)


# --------------------------------------------------------------------------------------
# The kernel against predict
# --------------------------------------------------------------------------------------

_X = RNG.uniform(-1.0, 1.0, (240, 3))
_Y = np.stack((np.sin(2 * _X[:, 0]) * _X[:, 1], _X[:, 2] ** 2 - _X[:, 0], _X[:, 1] * _X[:, 2]), axis=1)
OPTIONS = {
    "grid": {},
    "no intercept": {"fit_intercept": False},
    "consequent inputs": {"consequent_inputs": [2, 0]},
    "premise inputs": {"premise_inputs": [2, 1], "n_mfs": 3},
    "order 0": {"order": 0},
    "fcm": {"init": "fcm", "n_rules": 5},
    "subclust, premises on one input": {"init": "subclust", "premise_inputs": [1], "fit_intercept": False},
}


@pytest.mark.parametrize("option", OPTIONS)
@pytest.mark.parametrize("mf", sorted(FAMILY_CODES))
def test_kernel_matches_predict(mf, option):
    model = ANFISRegressor(mf=mf, epochs=2, random_state=0, **OPTIONS[option]).fit(_X, _Y)
    x = np.vstack((_X, RNG.uniform(-2.0, 2.0, (60, 3))))  # beyond the training range too
    out = np.empty((x.shape[0], 3))
    anfis_rows(x, *model.kernel_parameters(), out)
    _close(out, model.predict(x))


def test_kernel_one_output_and_the_parameter_layout():
    model = ANFISRegressor(mf="gauss", consequent_inputs=[1], random_state=0, epochs=1).fit(_X, _Y[:, 0])
    params = model.kernel_parameters()
    assert params.family == FAMILY_CODES["gauss"] and params.theta.shape == (8, 2, 1)
    np.testing.assert_array_equal(params.term_inputs, [1, -1])  # x_1, then the constant
    assert all(a.flags.c_contiguous for a in params if isinstance(a, np.ndarray))
    assert not params.rule_ops.any() and not params.log_weights.any() and params.defuzz == 0  # prod, weight 1, wtaver
    params.premises[:] = 0.0  # copies: the model is untouched
    assert np.all(model.premises_[:, 0] > 0)
    params = model.kernel_parameters()
    out = np.empty((_X.shape[0], 1))
    anfis_rows(_X, *params, out)
    _close(out[:, 0], model.predict(_X))
    zero_order = ANFISRegressor(order=0, epochs=0).fit(_X, _Y).kernel_parameters()
    np.testing.assert_array_equal(zero_order.term_inputs, [-1])


def test_kernel_never_raises_and_follows_numpy_at_degenerate_mfs():
    """A shoulder (``a = b``) and a zero-width Gaussian divide by zero: IEEE results, as numpy's."""
    for mf, set_degenerate in (("trap", lambda p: p.__setitem__((0, 1), p[0, 0])), ("gauss", None)):
        model = ANFISRegressor(mf=mf, n_mfs=2, epochs=0).fit(_X, _Y)
        if set_degenerate is not None:
            set_degenerate(model.premises_)
        else:
            model.premises_[0, 0] = 0.0
            model.premises_[0, 1] = _X[3, 0]  # an input exactly on the zero-width centre: 0 / 0
        x = np.vstack((_X, [[np.nan, 0.0, 0.0]]))  # predict refuses NaN; the kernel passes it on
        out = np.empty((x.shape[0], 3))
        anfis_rows(x, *model.kernel_parameters(), out)
        with np.errstate(all="ignore"):
            expected = model.predict(_X)
        assert np.isnan(out[-1]).all()
        np.testing.assert_array_equal(np.isnan(out[:-1]), np.isnan(expected))
        finite = np.isfinite(expected)
        _close(out[:-1][finite], expected[finite])


# --------------------------------------------------------------------------------------
# Small fitted models for the blocks
# --------------------------------------------------------------------------------------


CONTROLLER = controller_model()
CORRECTION = controller_model(correction=True)
OBSERVER = sensor_model(torque=False)
INTEGRATED = sensor_model(torque=True)


# --------------------------------------------------------------------------------------
# The blocks' Python methods: the kernels compute what the numpy path computed
# --------------------------------------------------------------------------------------


def _truth_inputs(batch: int) -> dict:
    return {
        "q": euler321_to_quat(np.deg2rad(RNG.uniform(-60, 60, (batch, 3)))),
        "omega": RNG.uniform(-0.1, 0.1, (batch, 3)),
    }


def _sensor_inputs(batch: int) -> dict:
    rows = RNG.integers(0, OBSERVER_X.shape[0], batch)
    q = from_rotation_vector(OBSERVER_Y[rows, :3], SCENARIO.q_cmd)
    sun = RNG.normal(size=(batch, 3))
    mag = RNG.normal(size=(batch, 3)) * 3e4
    sun_body = inertial_to_body(q, unit_vectors(sun))
    sun_body[::3] = 0.0  # not seen
    mag_dir = inertial_to_body(q, unit_vectors(mag))
    return {
        "sun_body": sun_body,
        "mag_dir": mag_dir,
        "sun_eci": sun,
        "mag_eci": mag,
        "omega_meas": OBSERVER_Y[rows, 3:],
    }


def test_controller_blocks_compute_the_saturated_prediction():
    u, x, ctx = _truth_inputs(50), np.zeros((50, 0)), StepContext(None)
    features = controller_features(u["q"], u["omega"], Q_CMD)
    block = ANFISController(CONTROLLER, Q_CMD, 0.3)
    _close(block.output(0.0, x, u, ctx)["torque"], np.clip(CONTROLLER.predict(features), -0.3, 0.3))
    safe = SafeANFISController(CORRECTION, PD, Q_CMD, 0.3, correction_max=0.05)
    pd = -(PD.kp * features[:, :3] + PD.kd * features[:, 3:])
    expected = np.clip(pd + np.clip(CORRECTION.predict(features), -0.05, 0.05), -0.3, 0.3)
    _close(safe.output(0.0, x, u, ctx)["torque"], expected)


def test_sensor_blocks_compute_the_prediction():
    u, x, ctx = _sensor_inputs(60), np.zeros((60, 0)), StepContext(None)
    features = observer_features(
        *(u[k] for k in ("sun_body", "mag_dir", "sun_eci", "mag_eci", "omega_meas")), SCENARIO.q_cmd
    )
    out = ANFISObserver(OBSERVER, SCENARIO.q_cmd).output(0.0, x, u, ctx)
    pred = OBSERVER.predict(features)
    _close(out["q_est"], from_rotation_vector(pred[:, :3], SCENARIO.q_cmd))
    _close(out["omega_est"], pred[:, 3:])
    torque = IntegratedANFIS(INTEGRATED, SCENARIO.q_cmd, 0.05).output(0.0, x, u, ctx)["torque"]
    _close(torque, np.clip(INTEGRATED.predict(features), -0.05, 0.05))


class _Linear:
    """A regressor that is not an ANFIS: the blocks keep ``predict`` and the Python loop."""

    def __init__(self, n_in: int, n_out: int) -> None:
        self.weights = np.full((n_in, n_out), 1e-3)

    def predict(self, x):
        return x @ self.weights


def test_other_regressors_stay_in_the_python_loop():
    for block in (
        ANFISController(_Linear(6, 3), Q_CMD, 0.3),
        SafeANFISController(_Linear(6, 3), PD, Q_CMD, 0.3, correction_max=0.05),
        IntegratedANFIS(_Linear(41, 3), Q_CMD, 0.3),
        ANFISObserver(_Linear(41, 6), Q_CMD),
    ):
        assert block.compiled() is None
    result = simulate(Diagram([RigidBody(INERTIA), ANFISController(_Linear(6, 3), Q_CMD, 0.3)]), 0.1, 0.01)
    assert result.engine.startswith("python") and "'controller' (ANFISController)" in result.engine


# --------------------------------------------------------------------------------------
# Compiled against the Python loop, to the bit
# --------------------------------------------------------------------------------------


def _same(diagram, batch: int, t_final: float = 8.0, dt: float = 0.01, **options) -> tuple:
    fast = simulate(diagram, t_final, dt, batch=batch, engine="compiled", **options)
    slow = simulate(diagram, t_final, dt, batch=batch, engine="python", **options)
    assert fast.engine == "compiled" and slow.engine.startswith("python")
    assert set(fast.signals) == set(slow.signals)
    for key in slow.signals:
        np.testing.assert_array_equal(fast.signals[key], slow.signals[key], err_msg=key)
    np.testing.assert_array_equal(fast.failed, slow.failed)
    assert fast.failures == slow.failures and fast.notes == slow.notes
    return fast, slow


def _truth_loop(batch: int, controller: str, *, sample_time: float | None = None, seed: int = 0) -> Diagram:
    """The plant read by an ANFIS controller (per-run attitudes, rates and inertias when B > 1)."""
    rng = np.random.default_rng(seed)
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-40, 40, (batch, 3))))
    omega0 = rng.uniform(-0.05, 0.05, (batch, 3))
    inertia = INERTIA * rng.uniform(0.8, 1.2, (batch, 3)) if batch > 1 else INERTIA
    if controller == "anfis":
        block = ANFISController(CONTROLLER, Q_CMD, 0.3)
    else:
        block = SafeANFISController(CORRECTION, PD, Q_CMD, 0.3, correction_max=0.05)
    if sample_time is not None:
        block.sample_time = sample_time
    return Diagram([RigidBody(inertia, q0, omega0), block])


@pytest.mark.parametrize("controller", ["anfis", "safe"])
@pytest.mark.parametrize("batch", [1, 7])
def test_controllers_on_the_truth_bit_identical(controller, batch):
    fast, _ = _same(_truth_loop(batch, controller), batch)
    assert np.abs(fast.signals["controller.torque"]).max() > 0.01  # the controller acts


@pytest.mark.parametrize("controller", ["anfis", "safe"])
def test_sample_time_substeps_decimation(controller):
    _same(_truth_loop(5, controller, sample_time=0.05), 5, substeps=3, log_every=5)


def test_failed_runs_marked_alike():
    diagram = _truth_loop(4, "anfis")
    diagram.blocks[0].omega0[2] = 1e200  # run 2 overflows to inf, then NaN
    with pytest.warns(StepSizeWarning):
        fast, _ = _same(diagram, 4, on_nonfinite="mark", log_every=2)
    assert list(fast.failed) == [False, False, True, False]


def test_run_does_not_depend_on_its_batch():
    whole = simulate(_truth_loop(7, "safe", seed=4), 8.0, 0.01, batch=7, engine="compiled")
    rng = np.random.default_rng(4)  # run 5 alone, from the same draws
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-40, 40, (7, 3))))[5:6]
    omega0 = rng.uniform(-0.05, 0.05, (7, 3))[5:6]
    inertia = (INERTIA * rng.uniform(0.8, 1.2, (7, 3)))[5:6]
    block = SafeANFISController(CORRECTION, PD, Q_CMD, 0.3, correction_max=0.05)
    alone = simulate(Diagram([RigidBody(inertia, q0, omega0), block]), 8.0, 0.01, engine="compiled")
    for key in alone.signals:
        np.testing.assert_array_equal(whole.signals[key][5:6], alone.signals[key], err_msg=key)


def test_a_model_sweep_reuses_the_compiled_loop():
    simulate(_truth_loop(1, "anfis"), 0.5, 0.01, engine="compiled")
    before = compiled.compile_stats()
    for model in (CONTROLLER, controller_model(seed=20)):  # other values, the same structure
        block = ANFISController(model, Q_CMD, 0.2)
        simulate(Diagram([RigidBody(INERTIA), block]), 0.5, 0.01, engine="compiled")
    after = compiled.compile_stats()
    assert after["compiled"] == before["compiled"] and after["reused"] == before["reused"] + 2


def _file_variant(model: ANFISRegressor, and_method: str, defuzz: str) -> ANFISRegressor:
    """The model through its ``.fis`` text with another AND and defuzzification, two OR rules and weights."""
    text = model.to_fis().replace("AndMethod='prod'", f"AndMethod='{and_method}'")
    text = text.replace("DefuzzMethod='wtaver'", f"DefuzzMethod='{defuzz}'")
    rules = text.split("[Rules]\n")[1].splitlines()
    edited = [rules[0].replace("(1) : 1", "(0.6) : 2"), rules[1], rules[2].replace("(1) : 1", "(0.3) : 2"), *rules[3:]]
    return fis_from_text(text.split("[Rules]\n")[0] + "[Rules]\n" + "\n".join(edited) + "\n")


@pytest.mark.parametrize("and_method, defuzz", [("min", "wtaver"), ("prod", "wtsum")])
def test_weights_min_and_or_rules_and_wtsum_compiled_bit_identical_and_the_loop_reused(and_method, defuzz):
    """Rule weights, OR rules (probor) and min-AND or wtsum: the same kernel in both engines, no new compilation."""
    model = _file_variant(CONTROLLER, and_method, defuzz)
    assert model.rule_connections_.tolist() == [2, 1, 2, 1] and model.and_method == and_method
    x = controller_features(euler321_to_quat(RNG.uniform(-0.6, 0.6, (50, 3))), RNG.uniform(-0.08, 0.08, (50, 3)), Q_CMD)
    assert not np.allclose(model.predict(x), CONTROLLER.predict(x), rtol=1e-12, atol=0)  # they change the torque
    simulate(_truth_loop(1, "anfis"), 0.5, 0.01, engine="compiled")
    before = compiled.compile_stats()
    diagram = Diagram(
        [RigidBody(INERTIA, euler321_to_quat(np.deg2rad([30.0, -20.0, 10.0]))), ANFISController(model, Q_CMD, 0.3)]
    )
    fast, _ = _same(diagram, 1, t_final=2.0)
    assert compiled.compile_stats()["compiled"] == before["compiled"]
    assert np.abs(fast.signals["controller.torque"]).max() > 0.01


SENSOR_CASES = {
    "combined, noisy": (SystemSpec("anfis", "anfis", name="combined"), {}, 2),
    "combined, narrow sun sensor, along the orbit": (
        SystemSpec("anfis", "anfis", name="combined"),
        {"sun_fov_half_angle_deg": 50.0, "gyro_bias_std_radps": 1e-3},
        6,
    ),
    "integrated, noisy": (SystemSpec("integrated", "none", name="integrated"), {}, 6),
    "integrated, noise-free": (SystemSpec("integrated", "none", sensor_noise=False, name="integrated"), {}, 2),
}


def _sensor_system(spec: SystemSpec, noise: dict, batch: int) -> Diagram:
    """The system with per-run attitudes, inertias and orbit starts (some in the Earth's shadow, where the sun
    sensor reads zero): the layout of test_bit_identity's systems, so that both compile one loop."""
    rng = np.random.default_rng(batch)
    sensors = CATALOGUE_SCENARIO.sensors if spec.sensor_noise else CATALOGUE_SCENARIO.sensors.noise_free()
    sensors = replace(sensors, **noise)
    starts = OrbitStarts(rng.uniform(0, 3e7, batch), rng.uniform(0, 360, batch))
    models = {"controller": CONTROLLER, "observer": OBSERVER, "integrated": INTEGRATED}
    q0 = euler321_to_quat(np.deg2rad(rng.uniform(-15, 15, (batch, 3))))
    inertia = np.asarray(SCENARIO.inertia_kgm2) * rng.uniform(0.9, 1.1, (batch, 3))
    return build_system(spec, CATALOGUE_SCENARIO, models=models, q0=q0, inertia=inertia, noise=sensors, starts=starts)


def _sensor_case(case: str):
    """A case on the xdist worker of test_bit_identity's case of the same system (conftest.py): one compile."""
    group = case_group(system_name(SENSOR_CASES[case][0]))
    return pytest.param(case, marks=pytest.mark.xdist_group(group))


@pytest.mark.parametrize("case", [_sensor_case(case) for case in SENSOR_CASES])
def test_sensor_fed_systems_bit_identical(case):
    spec, noise, batch = SENSOR_CASES[case]
    diagram = _sensor_system(spec, noise, batch)
    reason = compiled.fallback_reason(diagram, [block.compiled() for block in diagram.blocks])
    if reason is not None:  # the sensors' compiled steps are being added beside these
        assert not any(name in reason for name in ("ANFISObserver", "IntegratedANFIS", "ANFISController"))
        pytest.skip(f"the diagram does not compile yet: {reason}")
    _same(diagram, batch, t_final=6.0, dt=SCENARIO.dt_s, seed=11)
