"""ANFIS rules that read a subset of the inputs (``premise_inputs``): fit, zero at rest, files, .fis."""

import numpy as np
import pytest

from adcs_toolbox.anfis import ANFISRegressor
from adcs_toolbox.errors import InputTypeError, ValidationError


def scheduled_data(n=3000, seed=0):
    """y = a(s)·x0 + b(s)·x1 with gains scheduled on s: linear in x for each s (a gain-scheduled law)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 3))
    s = x[:, 2]
    return x, (1.0 + s**2) * x[:, 0] - np.cos(2 * s) * x[:, 1]


def model(**kw):
    base = dict(init="fcm", n_rules=6, mf="gauss", epochs=5, optimizer="lbfgs", random_state=0)
    return ANFISRegressor(**{**base, **kw})


def test_rules_on_the_schedule_and_consequents_on_the_signals_fit_a_scheduled_law():
    x, y = scheduled_data()
    scheduled = model(premise_inputs=[2], consequent_inputs=[0, 1], fit_intercept=False).fit(x, y)
    assert scheduled.rule_mfs_.shape == (6, 1) and set(scheduled.mf_input_) == {2}
    linear = ANFISRegressor(init="fcm", n_rules=1, epochs=0).fit(x, y)  # one global linear model
    xt, yt = scheduled_data(1000, seed=1)
    err = np.sqrt(np.mean((scheduled.predict(xt) - yt) ** 2))
    assert err < 0.1 * np.sqrt(np.mean((linear.predict(xt) - yt) ** 2))
    rest = xt.copy()
    rest[:, :2] = 0.0
    np.testing.assert_array_equal(scheduled.predict(rest), 0.0)  # exactly zero where the signals vanish


def test_grid_over_premise_inputs_only():
    x, y = scheduled_data(500)
    grid = ANFISRegressor(init="grid", n_mfs=4, epochs=0, premise_inputs=[2]).fit(x, y)
    assert grid.n_rules_ == 4 and grid.rule_mfs_.shape == (4, 1)


def test_saved_model_and_fis_keep_the_premise_inputs(tmp_path):
    x, y = scheduled_data(800)
    m = model(premise_inputs=[2], consequent_inputs=[0, 1], fit_intercept=False, n_rules=3).fit(x, y)
    again = ANFISRegressor.load(m.save(tmp_path / "m.npz"))
    np.testing.assert_array_equal(again.predict(x), m.predict(x))
    fis = m.to_fis()
    assert "[Input1]" in fis and fis.count("NumMFs=0") == 2  # inputs 1 and 2 have no MFs
    rules = fis.split("[Rules]\n")[1].strip().splitlines()
    assert [line.split(",")[0].split()[:2] for line in rules] == [["0", "0"]] * 3  # "don't care"
    assert "x2 is gauss" in m.rules_text() and "x0 is" not in m.rules_text().split("THEN")[0]


def test_a_file_whose_rules_read_other_inputs_is_refused(tmp_path):
    x, y = scheduled_data(400)
    m = model(premise_inputs=[2], n_rules=2, epochs=0).fit(x, y)
    path = m.save(tmp_path / "m.npz")
    with np.load(path) as z:
        arrays = dict(z)
    arrays["mf_input_"] = np.zeros_like(arrays["mf_input_"])  # claims the rules read input 0
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ValidationError, match="premise inputs"):
        ANFISRegressor.load(tmp_path / "bad.npz")


@pytest.mark.parametrize(
    ("value", "error"),
    [
        ([3], ValidationError),
        ([], ValidationError),
        ([1, 1], ValidationError),
        ("2", InputTypeError),
        ([1.5], InputTypeError),
    ],
)
def test_bad_premise_inputs_are_named(value, error):
    x, y = scheduled_data(100)
    with pytest.raises(error, match="`premise_inputs`"):
        model(premise_inputs=value, epochs=0).fit(x, y)
