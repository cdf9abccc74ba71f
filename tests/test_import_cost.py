"""What the README's imports load: the simulator without python-control, pandas, matplotlib, scipy.signal or casadi.

Those libraries are for analysis (python-control models, tables, plots, the casadi tuning) and load where they are
used; a user running a closed loop does not wait for them (about a second and a half together).
"""

import subprocess
import sys

README_IMPORTS = """
import sys
import numpy as np
from adcs_toolbox.core.attitude import euler321_to_quat
from adcs_toolbox.dynamics import RigidBody
from adcs_toolbox.controllers import PIDGains, QuaternionPID
from adcs_toolbox.sim import Diagram, simulate
heavy = ("control", "pandas", "matplotlib", "scipy.signal", "casadi", "sklearn", "dask", "filterpy")
print(" ".join(sorted(name for name in heavy if name in sys.modules)))
"""


def test_the_readme_imports_load_no_analysis_library():
    loaded = subprocess.run([sys.executable, "-c", README_IMPORTS], capture_output=True, text=True, timeout=120)
    assert loaded.returncode == 0, loaded.stderr[-3000:]
    assert loaded.stdout.strip() == "", f"the README's imports loaded {loaded.stdout.strip()}"


def test_the_python_control_bridges_still_load_on_first_use():
    from adcs_toolbox import sim
    from adcs_toolbox.sim.control_export import from_control, to_control
    from adcs_toolbox.sim.interop import to_nlsys

    assert sim.to_control is to_control and sim.from_control is from_control and sim.to_nlsys is to_nlsys
    assert {"to_control", "from_control", "to_nlsys"} <= set(dir(sim))
