"""Plots shared by the command line, the reports and the notebooks (matplotlib)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.attitude import quat_to_euler321
from adcs_toolbox.core.validation import as_array

__all__ = ["plot_euler_and_torque", "plot_pwpf", "plot_monte_carlo", "plot_tradeoff"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_AXES = ("φ (roll)", "θ (pitch)", "ψ (yaw)")


def plot_euler_and_torque(
    time: ArrayLike,
    runs: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    euler_cmd_deg: Sequence[float] | None = None,
    torque_limit: float | None = None,
    title: str | None = None,
) -> Figure:
    """Euler angles (deg) and torques (N·m) against time, one line per labelled run.

    Parameters
    ----------
    time : array_like, shape (T,)
        Sample times, s.
    runs : mapping of str to (q, torque)
        Label → ``(q (T, 4), torque (T, 3))`` of one run each.
    euler_cmd_deg : sequence of float, optional
        Desired Euler angles drawn as dashed lines, degrees.
    torque_limit : float, optional
        ``M_c,max`` drawn as dotted lines, N·m.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two columns: Euler angles (left) and torques (right), one row per axis.
    """
    import matplotlib.pyplot as plt

    t = as_array(time, "time")
    fig, axes = plt.subplots(3, 2, sharex=True, figsize=(10, 7))
    for label, (q, torque) in runs.items():
        euler = np.rad2deg(quat_to_euler321(q))
        torque = as_array(torque, "torque", tail=(3,))
        for i in range(3):
            axes[i, 0].plot(t, euler[:, i], lw=1.2, label=label)
            axes[i, 1].plot(t, torque[:, i], lw=1.0, label=label)
    for i in range(3):
        axes[i, 0].set_ylabel(f"{_AXES[i]} [deg]")
        axes[i, 1].set_ylabel(f"M_c{'xyz'[i]} [N·m]")
        if euler_cmd_deg is not None:
            axes[i, 0].axhline(euler_cmd_deg[i], color="k", ls="--", lw=0.8)
        if torque_limit is not None:
            for sign in (-1, 1):
                axes[i, 1].axhline(sign * torque_limit, color="k", ls=":", lw=0.8)
        for ax in axes[i]:
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[2, 0].set_xlabel("time [s]")
    axes[2, 1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_pwpf(
    time: ArrayLike, runs: Mapping[str, tuple[ArrayLike, ArrayLike]], *, euler_cmd_deg: Sequence[float] | None = None
) -> Figure:
    """Euler angles (deg) and thruster commands (-1/0/+1) of PWPF-driven runs (Figures 11–12).

    Parameters
    ----------
    time : array_like, shape (T,)
        Sample times, s.
    runs : mapping of str to (q, thruster_cmd)
        Label → ``(q (T, 4), thruster_cmd (T, 3))``.
    euler_cmd_deg : sequence of float, optional
        Desired Euler angles, degrees.

    Returns
    -------
    matplotlib.figure.Figure
        Two columns: Euler angles in deg (left) and thruster commands (right), one row per axis.
    """
    import matplotlib.pyplot as plt

    t = as_array(time, "time")
    fig, axes = plt.subplots(3, 2, sharex=True, figsize=(10, 7))
    for k, (label, (q, cmd)) in enumerate(runs.items()):
        euler = np.rad2deg(quat_to_euler321(q))
        for i in range(3):
            axes[i, 0].plot(t, euler[:, i], lw=1.2, label=label)
            axes[i, 1].step(t, np.asarray(cmd)[:, i] * (1 - 0.15 * k), where="post", lw=0.8, label=label)
    for i in range(3):
        axes[i, 0].set_ylabel(f"{_AXES[i]} [deg]")
        axes[i, 1].set_ylabel(f"thruster {'xyz'[i]} [-1/0/+1]")
        if euler_cmd_deg is not None:
            axes[i, 0].axhline(euler_cmd_deg[i], color="k", ls="--", lw=0.8)
        for ax in axes[i]:
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[0, 1].legend(fontsize="small")
    axes[2, 0].set_xlabel("time [s]")
    axes[2, 1].set_xlabel("time [s]")
    fig.suptitle("Figures 11–12: Euler angles and thruster commands with the PWPF modulator")
    fig.tight_layout()
    return fig


def plot_monte_carlo(frame: Any, *, threshold_deg: float = 0.02) -> Figure:
    """Final Euler errors of Monte Carlo runs with running mean and 3σ (Figure 13).

    Parameters
    ----------
    frame : pandas.DataFrame
        Columns ``system``, ``run``, ``final_phi_deg``, ``final_theta_deg``, ``final_psi_deg``.
    threshold_deg : float, keyword-only
        Final-error threshold drawn as a dashed line, deg (default: the paper's 0.02°).

    Returns
    -------
    matplotlib.figure.Figure
        One row per Euler angle: each run's final error (deg, log scale), the running
        mean and mean + 3σ per system.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for system, group in frame.groupby("system", sort=False):
        for ax, angle in zip(axes, ("phi", "theta", "psi")):
            v = group[f"final_{angle}_deg"].to_numpy()
            n = np.arange(1, v.size + 1)
            mean = np.cumsum(v) / n
            std = np.sqrt(np.maximum(np.cumsum(v**2) / n - mean**2, 0.0))
            line = ax.plot(n, v, ".", ms=3, alpha=0.5)[0]
            ax.plot(n, mean, color=line.get_color(), lw=1.2, label=f"{system}: running mean")
            ax.plot(n, mean + 3 * std, color=line.get_color(), lw=0.8, ls=":", label=f"{system}: mean + 3σ")
    for ax, angle in zip(axes, ("φ", "θ", "ψ")):
        ax.axhline(threshold_deg, color="k", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_ylabel(f"|{angle} error| at 20 s [deg]")
        ax.grid(True, alpha=0.3, which="both")
    axes[0].legend(fontsize="x-small", ncol=2)
    axes[-1].set_xlabel("run")
    fig.suptitle("Figure 13: Monte Carlo final errors, running mean and 3σ")
    fig.tight_layout()
    return fig


def plot_tradeoff(frame: Any) -> Figure:
    """Fuel against settling time of every design and system (the trade-off front).

    Parameters
    ----------
    frame : pandas.DataFrame
        ``tradeoff.csv``: columns ``name``, ``kind`` (design or system), ``family``,
        ``on_front``, ``fuel_mean_Nms`` (N·m·s) and ``settling_mean_s`` (s).

    Returns
    -------
    matplotlib.figure.Figure
        Designs as points by family, the non-dominated front as a line, systems as
        labelled stars; a design or system some run of which did not settle is left out
        (its mean settling time is infinite).
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    finite = np.isfinite(frame["settling_mean_s"].to_numpy(dtype=float))
    designs = frame[(frame["kind"] == "design") & finite]
    for family, group in designs.groupby("family", sort=False):
        ax.plot(group["settling_mean_s"], group["fuel_mean_Nms"], "o", ms=4, alpha=0.7, label=family)
    front = designs[designs["on_front"].astype(bool)].sort_values("settling_mean_s")
    ax.plot(front["settling_mean_s"], front["fuel_mean_Nms"], "k-", lw=1, label="non-dominated front")
    for _, row in frame[(frame["kind"] == "system") & finite].iterrows():
        ax.plot(row["settling_mean_s"], row["fuel_mean_Nms"], "*", ms=11)
        ax.annotate(
            row["name"],
            (row["settling_mean_s"], row["fuel_mean_Nms"]),
            fontsize=8,
            xytext=(4, 4),
            textcoords="offset points",
        )
    ax.set_xlabel("mean settling time, slowest Euler angle [s]")
    ax.set_ylabel("mean fuel ∫|M_c| dt [N·m·s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
