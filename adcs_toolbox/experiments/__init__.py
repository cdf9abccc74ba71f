"""The paper's experiments, in parts that build on each other (imports point from later parts to earlier ones).

* :mod:`~adcs_toolbox.experiments.scenarios`: the scenario files and their sections, and the seeded starts;
* :mod:`~adcs_toolbox.experiments.catalogue`: the one catalogue of closed-loop systems (``SystemSpec`` -> ``Diagram``);
* :mod:`~adcs_toolbox.experiments.learning`: training data, teachers and imitation of the learned systems;
* :mod:`~adcs_toolbox.experiments.missions`: the detumble + slew mission;
* :mod:`~adcs_toolbox.experiments.jobs`: the jobs behind the command line;
* :mod:`~adcs_toolbox.experiments.reproduce`: the paper's reproduction.

The names below are the experiments' public API. The modules' old paths (``experiments.scenario``,
``experiments.systems``, ...) are deprecated aliases of their new homes (:mod:`~adcs_toolbox.experiments._aliases`).

The names load on first use (``from adcs_toolbox.experiments import Scenario`` imports the scenario module
only): the learning methods bring python-control, scikit-learn and casadi with them (about two seconds), which
the command line's ``simulate`` does not need.
"""

from typing import TYPE_CHECKING

from adcs_toolbox.core.lazy import lazy_exports
from adcs_toolbox.experiments._aliases import MOVED as _MOVED

# public name -> the module of adcs_toolbox.experiments that defines it (imported when the name is first asked for)
_LAZY = {
    **dict.fromkeys(
        ["build_loop", "loop_spec", "pd_loop", "run_pd_loop", "sensor_blocks", "sensor_loop"], "catalogue.closed_loop"
    ),
    "replay_observer": "catalogue.replay",
    **dict.fromkeys(
        ["PAPER_SYSTEMS", "SystemSpec", "build_system", "ekf_for_scenario", "paper_system", "ukf_for_scenario"],
        "catalogue.systems",
    ),
    **dict.fromkeys(["generate_observer_data", "held_out_seed"], "learning.datasets"),
    **dict.fromkeys(["PolicyTeacher", "dagger"], "learning.imitation"),
    "DisturbanceSettings": "scenarios.disturbances",
    **dict.fromkeys(["Scenario", "SensorNoise"], "scenarios.scenario"),
    **dict.fromkeys(["Starts", "along_the_orbit", "draw_starts"], "scenarios.starts"),
    "WheelSizing": "scenarios.wheels",
}

if TYPE_CHECKING:
    from adcs_toolbox.experiments.catalogue.closed_loop import (
        build_loop,
        loop_spec,
        pd_loop,
        run_pd_loop,
        sensor_blocks,
        sensor_loop,
    )
    from adcs_toolbox.experiments.catalogue.replay import replay_observer
    from adcs_toolbox.experiments.catalogue.systems import (
        PAPER_SYSTEMS,
        SystemSpec,
        build_system,
        ekf_for_scenario,
        paper_system,
        ukf_for_scenario,
    )
    from adcs_toolbox.experiments.learning.datasets import generate_observer_data, held_out_seed
    from adcs_toolbox.experiments.learning.imitation import PolicyTeacher, dagger
    from adcs_toolbox.experiments.scenarios.disturbances import DisturbanceSettings
    from adcs_toolbox.experiments.scenarios.scenario import Scenario, SensorNoise
    from adcs_toolbox.experiments.scenarios.starts import Starts, along_the_orbit, draw_starts
    from adcs_toolbox.experiments.scenarios.wheels import WheelSizing

__all__ = [
    "Scenario",
    "SensorNoise",
    "DisturbanceSettings",
    "WheelSizing",
    "SystemSpec",
    "build_system",
    "PAPER_SYSTEMS",
    "paper_system",
    "ekf_for_scenario",
    "ukf_for_scenario",
    "replay_observer",
    "loop_spec",
    "pd_loop",
    "sensor_loop",
    "sensor_blocks",
    "run_pd_loop",
    "build_loop",
    "generate_observer_data",
    "held_out_seed",
    "PolicyTeacher",
    "Starts",
    "draw_starts",
    "along_the_orbit",
    "dagger",
]


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY, _MOVED)  # old modules: deprecated aliases
