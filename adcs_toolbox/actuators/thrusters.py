"""ON/OFF thrusters: commanded pulses to body torque, with minimum impulse bit and failures."""

from __future__ import annotations

import numpy as np

from adcs_toolbox.actuators._compiled import thrusters_output, thrusters_update
from adcs_toolbox.core import compiled
from adcs_toolbox.core.validation import as_array, nonnegative_float
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.block import Block, Port, batch_parameter

__all__ = ["Thrusters"]

_ON_TIME_TOL = 1e-12  # s: an on-time this close below the minimum counts as reaching it (sums of dt)


class Thrusters(Block):
    """Pairs of ON/OFF thrusters, one pair per body axis.

    Parameters
    ----------
    torque_nm : float or array_like, shape (3,)
        Torque of one firing per axis, N·m (default equal to the controller's
        ``M_c,max``, so the modulator reproduces the commanded torque on average).
    min_on_time_s : float
        Minimum impulse bit as an ON time, s: a firing lasts at least this long (valve
        opening/closing). Default 0.01 s (one sample).
    stuck_off : array_like of bool, shape (3,) or (B, 3)
        Failed thrusters that never fire, per axis (and per run). Default none.
    name : str
        Block name (default ``"thrusters"``).

    Notes
    -----
    State per run: the firing sign per axis (3) and the time it has been on (3), s.

    ================  =====  ====  ====================
    port              shape  unit  meaning
    ================  =====  ====  ====================
    in  thruster_cmd  (3,)   -     -1, 0 or +1 per axis
    out torque        (3,)   N·m   applied body torque
    ================  =====  ====  ====================
    """

    inputs = (Port("thruster_cmd", (3,), "-", "thruster command per axis: -1, 0 or +1"),)
    outputs = (Port("torque", (3,), "N·m", "applied body torque"),)
    n_states = 6
    update_uses_output = True

    def __init__(
        self, torque_nm, *, min_on_time_s: float = 0.01, stuck_off=(False, False, False), name: str = "thrusters"
    ):
        super().__init__(name)
        level = np.broadcast_to(as_array(torque_nm, "torque_nm"), (3,)).astype(float)
        if np.any(level <= 0):
            raise ValidationError(f"Expected `torque_nm` > 0 on every axis, got {level.tolist()}.")
        self.torque_nm = level
        self.min_on_time_s = nonnegative_float(min_on_time_s, "min_on_time_s")
        stuck = np.asarray(stuck_off, dtype=bool)
        if stuck.shape[-1:] != (3,) or stuck.ndim > 2:
            raise ValidationError(f"Expected `stuck_off` of shape (3,) or (B, 3), got {stuck.shape}.")
        self.stuck_off = np.atleast_2d(stuck)

    def initial_state(self, batch, rng):
        """Not firing."""
        batch_parameter(self.stuck_off, "stuck_off", batch)
        return np.zeros((batch, 6))

    def output(self, t, x, u):
        """Torque of this sample: the command, held on while a firing is shorter than the minimum."""
        if compiled.enabled():
            torque = np.empty((x.shape[0], 3))
            thrusters_output(
                x, u["thruster_cmd"], self.stuck_off, self.min_on_time_s - _ON_TIME_TOL, self.torque_nm, torque
            )
            return {"torque": torque}
        firing, on_time = x[:, :3], x[:, 3:]
        cmd = np.sign(u["thruster_cmd"])
        hold = (firing != 0) & (on_time < self.min_on_time_s - _ON_TIME_TOL)
        sign = np.where(hold, firing, cmd)
        sign = np.where(self.stuck_off, 0.0, sign)
        return {"torque": sign * self.torque_nm}

    def update(self, t, x, u, dt, y=None):
        """Track the firing sign and its duration."""
        if compiled.enabled():
            out = np.empty_like(x)
            thrusters_update(x, y["torque"], dt, out)
            return out
        sign = np.sign(y["torque"])
        on_time = np.where((sign != 0) & (sign == x[:, :3]), x[:, 3:] + dt, np.where(sign != 0, dt, 0.0))
        return np.concatenate((sign, on_time), axis=1)
