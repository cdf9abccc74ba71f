"""Make ``docs/_static/closed_loop.png``, the landing page's figure: the README's ten-line closed loop.

Run from the repository root: ``python docs/_ext/landing_figure.py`` (commit the PNG it writes).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from adcs_toolbox.controllers import PIDGains, QuaternionPID  # noqa: E402
from adcs_toolbox.core.attitude import euler321_to_quat  # noqa: E402
from adcs_toolbox.core.io import write_atomic  # noqa: E402
from adcs_toolbox.dynamics import RigidBody  # noqa: E402
from adcs_toolbox.plotting import plot_euler_and_torque  # noqa: E402
from adcs_toolbox.sim import Diagram, simulate  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "_static" / "closed_loop.png"

# the README's "Ten lines to a closed loop"
inertia = [1.5, 2.6, 3.0]  # kg·m², principal axes
plant = RigidBody(inertia, q0=euler321_to_quat(np.deg2rad([10, 5, 10])), omega0=[0.0125, 0.05, 0.075])
pd = QuaternionPID(
    PIDGains.from_natural_frequency(inertia, 0.7, 0.9), q_cmd=euler321_to_quat(np.deg2rad([5, 0, 0])), torque_max=0.3
)
result = simulate(Diagram([plant, pd]), t_final=20.0, dt=0.01, batch=1)

fig = plot_euler_and_torque(
    result.time,
    {"PD, ω_n = 0.7 rad/s, ζ = 0.9": (result.signals["q"][0], result.signals["torque"][0])},
    euler_cmd_deg=[5, 0, 0],
    torque_limit=0.3,
    title="The README's ten lines: a quaternion PD slews the Table 2 case to (5°, 0°, 0°)",
)
write_atomic(OUT, lambda tmp: fig.savefig(tmp, dpi=100, format="png"))
print(OUT)
