"""Pulse-width pulse-frequency (PWPF) modulator: torque command -> thruster ON/OFF.

A first-order filter ``K_m / (T_m s + 1)`` acts on the error between the (normalised)
command and the modulator's own output; a Schmitt trigger with thresholds ``U_on`` >
``U_off`` turns that into ``-1, 0, +1`` per axis (Wie 2008, §7.4; Krøvel 2005).

Defaults from Krøvel (2005), whose recommended ranges are 2 <= K_m <= 7,
0.1 <= T_m <= 1 s, U_on > 0.3, U_off < 0.8 U_on: K_m = 4.5, T_m = 0.85 s, U_on = 0.45,
U_off = 0.15.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_toolbox.actuators._compiled import pwpf_output, pwpf_update
from adcs_toolbox.core import compiled
from adcs_toolbox.core.validation import as_array, positive_float
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.block import Block, Port

__all__ = ["PWPFParameters", "PWPFModulator", "static_characteristic"]


@dataclass(frozen=True)
class PWPFParameters:
    """PWPF constants (the input is the command divided by the thruster torque, so U_m = 1).

    Attributes
    ----------
    k_m : float
        Filter gain K_m (default 4.5).
    t_m_s : float
        Filter time constant T_m, s (default 0.85).
    u_on, u_off : float
        Schmitt trigger ON and OFF thresholds, 0 <= U_off < U_on (defaults 0.45, 0.15).
    """

    k_m: float = 4.5
    t_m_s: float = 0.85
    u_on: float = 0.45
    u_off: float = 0.15

    def __post_init__(self) -> None:
        object.__setattr__(self, "k_m", positive_float(self.k_m, "k_m"))
        object.__setattr__(self, "t_m_s", positive_float(self.t_m_s, "t_m_s"))
        object.__setattr__(self, "u_on", positive_float(self.u_on, "u_on"))
        if not 0.0 <= self.u_off < self.u_on:
            raise ValidationError(f"Expected 0 <= `u_off` < `u_on` = {self.u_on}, got u_off = {self.u_off!r}.")

    @property
    def hysteresis(self) -> float:
        """``h = U_on - U_off``."""
        return self.u_on - self.u_off

    @property
    def dead_zone(self) -> float:
        """Smallest constant input that ever fires, ``U_on / K_m``."""
        return self.u_on / self.k_m

    @property
    def saturation(self) -> float:
        """Constant input above which the thruster stays on, ``1 + U_off / K_m``."""
        return 1.0 + self.u_off / self.k_m

    @property
    def minimum_pulse_s(self) -> float:
        """Minimum pulse width, ``Δ = -T_m ln(1 - h / K_m)`` s (at the dead-zone input)."""
        return -self.t_m_s * np.log(1.0 - self.hysteresis / self.k_m)


def static_characteristic(params: PWPFParameters, r) -> dict:
    """Closed-form response to a constant normalised input ``r`` (0 <= r), per Krøvel (2005).

    ``T_on = -T_m ln(1 - h / (U_on - K_m (r - 1)))``, ``T_off = -T_m ln(1 - h / (K_m r - U_off))``.

    Returns
    -------
    dict of numpy.ndarray
        ``t_on_s``, ``t_off_s``, ``duty_cycle`` (T_on / (T_on + T_off)) and
        ``frequency_hz``; 0 in the dead zone, duty 1 in saturation.
    """
    r = np.abs(as_array(r, "r"))
    h, km, tm = params.hysteresis, params.k_m, params.t_m_s
    firing = r > params.dead_zone
    saturated = r >= params.saturation
    with np.errstate(divide="ignore", invalid="ignore"):
        t_on = -tm * np.log(1.0 - h / (params.u_on - km * (r - 1.0)))
        t_off = -tm * np.log(1.0 - h / (km * r - params.u_off))
    active = firing & ~saturated
    t_on = np.where(active, t_on, np.where(saturated, np.inf, 0.0))
    t_off = np.where(active, t_off, np.where(saturated, 0.0, np.inf))
    period = t_on + t_off
    duty = np.where(active, t_on / np.where(active, period, 1.0), np.where(saturated, 1.0, 0.0))
    freq = np.where(active, 1.0 / np.where(active, period, 1.0), 0.0)
    return {"t_on_s": t_on, "t_off_s": t_off, "duty_cycle": duty, "frequency_hz": freq}


class PWPFModulator(Block):
    """PWPF modulator per axis, a discrete block.

    Parameters
    ----------
    thruster_torque_nm : float or array_like, shape (3,)
        Torque of one firing per axis, N·m; the command is divided by it (U_m = 1).
    params : PWPFParameters, optional
        Modulator constants (default Krøvel's recommendation, see module docs).
    sample_time : float, optional
        Sample period, s.
    name : str
        Block name (default ``"pwpf"``).

    Notes
    -----
    State per run: filter output ``f`` (3) and trigger output ``u`` (3). The filter is
    discretised exactly for a command held over the sample (zero-order hold):
    ``f⁺ = a f + (1 - a) K_m (r - u)`` with ``a = exp(-dt / T_m)``. At each sample the
    trigger switches ON when ``|f| >= U_on`` (with the sign of ``f``) and OFF when
    ``|f| <= U_off``; in between it keeps its state (hysteresis).

    ================  =====  ====  =========================
    port              shape  unit  meaning
    ================  =====  ====  =========================
    in  torque_cmd    (3,)   N·m   continuous torque command
    out thruster_cmd  (3,)   -     -1, 0 or +1 per axis
    ================  =====  ====  =========================
    """

    inputs = (Port("torque_cmd", (3,), "N·m", "continuous torque command"),)
    outputs = (Port("thruster_cmd", (3,), "-", "thruster command per axis: -1, 0 or +1"),)
    n_states = 6
    update_uses_output = True

    def __init__(
        self,
        thruster_torque_nm,
        params: PWPFParameters | None = None,
        *,
        sample_time: float | None = None,
        name: str = "pwpf",
    ):
        super().__init__(name)
        level = np.broadcast_to(as_array(thruster_torque_nm, "thruster_torque_nm"), (3,)).astype(float)
        if np.any(level <= 0):
            raise ValidationError(f"Expected `thruster_torque_nm` > 0 on every axis, got {level.tolist()}.")
        self.thruster_torque_nm = level
        self.params = PWPFParameters() if params is None else params
        if not isinstance(self.params, PWPFParameters):
            raise ValidationError(f"Expected `params` to be PWPFParameters, got {type(params).__name__}.")
        self.sample_time = None if sample_time is None else positive_float(sample_time, "sample_time")

    def output(self, t, x, u):
        """Trigger output from the filter state and the previous trigger state."""
        p = self.params
        if compiled.enabled():
            cmd = np.empty((x.shape[0], 3))
            pwpf_output(x, p.u_on, p.u_off, cmd)
            return {"thruster_cmd": cmd}
        f, previous = x[:, :3], x[:, 3:]
        on = np.abs(f) >= p.u_on
        off = np.abs(f) <= p.u_off
        cmd = np.where(on, np.sign(f), np.where(off, 0.0, previous))
        return {"thruster_cmd": cmd}

    def update(self, t, x, u, dt, y=None):
        """Advance the filter with the error between command and this sample's output."""
        a = np.exp(-dt / self.params.t_m_s)
        cmd = y["thruster_cmd"]
        if compiled.enabled():
            out = np.empty_like(x)
            pwpf_update(x, u["torque_cmd"], self.thruster_torque_nm, cmd, float(a), (1.0 - a) * self.params.k_m, out)
            return out
        r = u["torque_cmd"] / self.thruster_torque_nm
        f = a * x[:, :3] + (1.0 - a) * self.params.k_m * (r - cmd)
        return np.concatenate((f, cmd), axis=1)
