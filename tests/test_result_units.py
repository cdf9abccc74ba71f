"""Results that carry names and units (issue 21): xarray, DataFrame attrs, CSV headers, plots, Euler angles.

Every truth here is independent of the code under test: values are ``result.signals``,
units and descriptions are the blocks' ports, Euler angles are scipy's.
"""

from __future__ import annotations

import sys

import matplotlib
import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.errors import BackendError, ShapeError, ValidationError
from adcs_toolbox.sim import Diagram, SignalMap, SimulationResult, simulate
from adcs_toolbox.sim.result_export import component_labels

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

INERTIA = np.array([10.0, 12.0, 8.0])


@pytest.fixture(scope="module")
def loop():
    """The PD loop from two attitudes, 1.5 s at 0.01 s, batch 2 (Python loop: no compilation)."""
    q0 = euler321_to_quat(np.deg2rad([[20.0, -10.0, 30.0], [-35.0, 15.0, -60.0]]))
    plant = RigidBody(INERTIA, q0, [[0.01, -0.02, 0.03], [0.0, 0.01, -0.01]])
    pid = QuaternionPID(PIDGains.from_natural_frequency(INERTIA, 0.6, 0.8), [0, 0, 0, 1.0], 0.3)
    diagram = Diagram([plant, pid])
    return diagram, simulate(diagram, 1.5, 0.01, batch=2, engine="python")


def _port(diagram, qualified):
    block, port = qualified.split(".")
    return next(p for p in diagram.block(block).outputs if p.name == port)


def test_result_knows_every_signals_port(loop):
    diagram, result = loop
    assert (
        set(result.ports)
        == set(result.signals)
        == {"plant.q", "plant.omega", "controller.torque", "controller.q_error"}
    )
    for name in result.signals:
        assert result.ports[name] is _port(diagram, name)
    assert result.ports["plant.omega"].unit == "rad/s" and result.ports["controller.torque"].unit == "N·m"
    logged = simulate(diagram, 0.1, 0.01, batch=2, engine="python", log=["omega"])
    assert list(logged.ports) == ["plant.omega"]  # the logged signals' ports only


def test_xarray_values_dims_and_units(loop):
    pytest.importorskip("xarray")
    diagram, result = loop
    ds = result.to_xarray()
    assert ds.sizes["run"] == 2 and ds.sizes["time"] == 151
    np.testing.assert_array_equal(ds["time"].values, result.time)
    assert ds["time"].attrs["units"] == "s"
    assert ds["q"].dims == ("run", "time", "q_component")
    assert list(ds["q_component"].values) == ["q1", "q2", "q3", "q4"]
    assert ds["omega"].dims == ("run", "time", "omega_component")
    assert list(ds["omega_component"].values) == ["x", "y", "z"]
    for label, qualified in [("q", "plant.q"), ("omega", "plant.omega"), ("torque", "controller.torque")]:
        np.testing.assert_array_equal(ds[label].values, result.signals[qualified])
        port = _port(diagram, qualified)
        assert ds[label].attrs["units"] == port.unit and ds[label].attrs["description"] == port.description
        assert ds[label].attrs["signal"] == qualified
    # a named selection reads the same number as the raw index
    assert float(ds["omega"].sel(run=1, omega_component="z").isel(time=-1)) == result.signals["omega"][1, -1, 2]
    assert ds.attrs["engine"] == result.engine
    assert ds["failed"].dims == ("run",) and ds["failed"].values.tolist() == [False, False]


def test_xarray_subset_and_failed_runs_and_scalars():
    pytest.importorskip("xarray")
    time = np.arange(3) * 0.5
    data = {"b.x": np.ones((2, 3, 1)), "b.cov": np.zeros((2, 3, 2, 2))}
    result = SimulationResult(time, SignalMap(data, {"x": "b.x", "cov": "b.cov"}), failed=np.array([False, True]))
    ds = result.to_xarray("x")
    assert list(ds.data_vars) == ["x"] and ds["x"].dims == ("run", "time")
    assert ds["failed"].values.tolist() == [False, True]
    assert ds["x"].attrs["units"] == ""  # built without ports: the unit is unknown, not invented
    assert result.to_xarray("cov")["cov"].dims == ("run", "time", "cov_row", "cov_column")


def test_missing_xarray_names_the_extra(loop, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)  # `import xarray` now raises ImportError
    with pytest.raises(BackendError, match=r"pip install 'adcs_toolbox\[xarray\]'"):
        loop[1].to_xarray()


def test_dataframe_units_from_the_ports(loop):
    diagram, result = loop
    frame = result.to_dataframe(["q", "omega"])
    assert list(frame.columns) == ["run", "time"] + [f"q[{j}]" for j in range(4)] + [f"omega[{j}]" for j in range(3)]
    units = frame.attrs["units"]
    assert set(units) == set(frame.columns)
    assert units["time"] == "s" and units["omega[2]"] == _port(diagram, "plant.omega").unit == "rad/s"
    assert units["q[0]"] == "-"
    assert frame.attrs["descriptions"]["omega[0]"] == _port(diagram, "plant.omega").description


def test_csv_headers_carry_units_and_round_trip(loop, tmp_path):
    _, result = loop
    path = result.to_csv(tmp_path / "sub" / "result.csv")
    raw = pd.read_csv(path)  # plain text: pandas alone reads it
    assert list(raw.columns[:3]) == ["run", "time [s]", "plant.q[0] [-]"]
    assert "plant.omega[0] [rad/s]" in raw.columns and "controller.torque[2] [N·m]" in raw.columns
    np.testing.assert_array_equal(raw["time [s]"].to_numpy(), np.tile(result.time, 2))
    omega = raw["plant.omega[1] [rad/s]"].to_numpy().reshape(2, -1)
    np.testing.assert_allclose(omega, result.signals["plant.omega"][:, :, 1], rtol=1e-15, atol=0)
    loaded = SimulationResult.read_csv(path)
    assert loaded.attrs["units"]["plant.omega[1]"] == "rad/s" and loaded.attrs["units"]["time"] == "s"
    np.testing.assert_allclose(loaded["plant.q[3]"].to_numpy(), result.signals["plant.q"][..., 3].ravel(), rtol=1e-15)
    assert not list(tmp_path.joinpath("sub").glob(".*.tmp"))  # written atomically, no leftovers


def test_read_csv_refuses_another_table(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(ValidationError, match="no 'run' column"):
        SimulationResult.read_csv(path)


def test_euler_deg_matches_scipy(loop):
    _, result = loop
    euler = result.euler_deg()
    q = result.signals["plant.q"]
    assert euler.shape == (2, 151, 3)
    # scalar-last body-w.r.t.-inertial quaternion, as scipy's; intrinsic ZYX gives (ψ, θ, φ)
    truth = Rotation.from_quat(q.reshape(-1, 4)).as_euler("ZYX", degrees=True)[:, ::-1].reshape(euler.shape)
    np.testing.assert_allclose(euler, truth, atol=1e-9)
    np.testing.assert_allclose(euler[:, 0], [[20.0, -10.0, 30.0], [-35.0, 15.0, -60.0]], atol=1e-9)
    np.testing.assert_array_equal(result.euler_deg("q"), euler)


def test_euler_deg_refuses_a_non_quaternion_by_name(loop):
    with pytest.raises(ShapeError, match=r"'plant\.omega' has shape \(2, 151, 3\)"):
        loop[1].euler_deg("plant.omega")
    with pytest.raises(KeyError, match="nope"):
        loop[1].euler_deg("nope")


def test_euler_deg_nan_for_failed_samples_and_checks_the_norm():
    q = np.tile([0.0, 0.0, np.sin(0.25), np.cos(0.25)], (2, 3, 1))
    q[1, 2] = np.nan
    result = SimulationResult(np.arange(3.0), SignalMap({"b.q": q}, {"q": "b.q"}))
    euler = result.euler_deg("b.q")
    assert np.isnan(euler[1, 2]).all() and np.isfinite(euler[:, :2]).all()
    np.testing.assert_allclose(euler[0, 0], [0.0, 0.0, np.rad2deg(0.5)], atol=1e-12)
    bad = SimulationResult(np.arange(3.0), SignalMap({"b.q": 2 * np.ones((1, 3, 4))}, {}))
    with pytest.raises(ValidationError, match=r"Signal 'b\.q' is not a unit quaternion"):
        bad.euler_deg("b.q")


def test_plot_legends_and_axes_name_components_and_units(loop):
    _, result = loop
    fig = result.plot(["q", "omega", "controller.torque"])
    try:
        q_ax, omega_ax, torque_ax = fig.axes
        assert q_ax.get_ylabel() == "plant.q [-]"
        assert omega_ax.get_ylabel() == "plant.omega [rad/s]"
        assert torque_ax.get_ylabel() == "controller.torque [N·m]"
        assert torque_ax.get_xlabel() == "time [s]"
        assert [t.get_text() for t in q_ax.get_legend().get_texts()] == ["q1", "q2", "q3", "q4"]
        assert [t.get_text() for t in omega_ax.get_legend().get_texts()] == ["x", "y", "z"]
        lines = omega_ax.get_lines()  # 2 runs x 3 components, each component one colour across runs
        assert len(lines) == 6 and lines[0].get_color() == lines[3].get_color() != lines[1].get_color()
        np.testing.assert_array_equal(lines[4].get_ydata(), result.signals["omega"][1, :, 1])
    finally:
        plt.close(fig)


def test_component_labels():
    assert component_labels("q", (4,)) == ("q1", "q2", "q3", "q4")
    assert component_labels("q_est", (4,), "attitude estimate") == ("q1", "q2", "q3", "q4")
    assert component_labels("wheel_speed", (4,), "wheel speeds") == ("0", "1", "2", "3")
    assert component_labels("mag_eci", (3,)) == ("x", "y", "z")
    assert component_labels("nis", (1,)) is None and component_labels("covariance", (6, 6)) is None
