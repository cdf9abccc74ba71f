"""What the command line's ``simulate`` imports: its job, scenario and catalogue without the analysis libraries.

scikit-learn (the ANFIS regressor), python-control and casadi (the design tools), pandas (through ppigrf and the
tables), scipy.stats (through filterpy) and matplotlib load where they are used, not when the command's modules
are imported (issue 31: they were about three seconds of every ``simulate``). The lazily exported names stay the
packages' public API: each is the object its module defines.
"""

import importlib
import os
import subprocess
import sys

import pytest

HEAVY = ("sklearn", "control", "pandas", "matplotlib", "casadi", "scipy.stats", "scipy.signal", "filterpy", "ppigrf")

SIMULATE_IMPORTS = f"""
import sys
import adcs_toolbox.cli
from adcs_toolbox.experiments.jobs.simulate import OUTPUT_FILES, simulate_job  # what cli._simulate imports
from adcs_toolbox.experiments.scenarios.scenario import Scenario, check_output_path, load_gains
from adcs_toolbox.experiments import SystemSpec, build_system, loop_spec
print(" ".join(sorted(name for name in {HEAVY!r} if name in sys.modules)))
"""


def test_the_simulate_command_imports_load_no_analysis_library():
    loaded = subprocess.run([sys.executable, "-c", SIMULATE_IMPORTS], capture_output=True, text=True, timeout=300)
    assert loaded.returncode == 0, loaded.stderr[-3000:]
    assert loaded.stdout.strip() == "", f"the simulate command's imports loaded {loaded.stdout.strip()}"


def test_importing_the_command_line_loads_no_analysis_library():
    code = f"import sys, adcs_toolbox.cli; print(' '.join(n for n in {HEAVY!r} if n in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert loaded.returncode == 0, loaded.stderr[-3000:]
    assert loaded.stdout.strip() == ""


@pytest.mark.parametrize("package", ["adcs_toolbox.experiments", "adcs_toolbox.anfis"])
def test_every_lazy_name_is_its_modules_own_object(package):
    mod = importlib.import_module(package)
    assert set(mod._LAZY) == set(mod.__all__)  # every public name has a home, and nothing else is lazy
    for name, home in mod._LAZY.items():
        assert getattr(mod, name) is getattr(importlib.import_module(f"{package}.{home}"), name)
        assert name in dir(mod)
    with pytest.raises(AttributeError, match="no_such_name"):
        mod.no_such_name  # noqa: B018


def test_from_imports_of_the_lazy_names_work():
    from adcs_toolbox.anfis import ANFISRegressor, read_fis
    from adcs_toolbox.anfis.model import ANFISRegressor as Defined
    from adcs_toolbox.experiments import Scenario, dagger
    from adcs_toolbox.experiments.learning.imitation import dagger as defined_dagger

    assert ANFISRegressor is Defined and dagger is defined_dagger
    assert callable(read_fis) and Scenario().t_final_s > 0


def test_the_igrf_coefficient_files_are_ppigrfs_own():
    """Found without importing ppigrf, they are the files ppigrf itself names."""
    import ppigrf.ppigrf as files

    from adcs_toolbox.environment.magnetic import MODELS

    assert os.path.samefile(MODELS["IGRF14"][0], files.shc_fn_igrf14)
    assert os.path.samefile(MODELS["IGRF13"][0], files.shc_fn_igrf13)


def test_the_anfis_blocks_still_recognise_a_fitted_regressor():
    """``anfis_inference`` imports the regressor class at its call: a fitted ANFIS gives its kernel parameters,
    any other regressor None."""
    import numpy as np
    from sklearn.linear_model import LinearRegression

    from adcs_toolbox.anfis import ANFISRegressor
    from adcs_toolbox.estimation.anfis_observer import anfis_inference

    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (200, 2))
    y = x[:, 0] - 0.5 * x[:, 1]
    model = ANFISRegressor(n_rules=2, epochs=2, random_state=0).fit(x, y)
    assert anfis_inference(model) is not None
    assert anfis_inference(LinearRegression().fit(x, y)) is None
