"""Settings of the reproduction, one frozen value, with the quick and full presets."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from adcs_toolbox.experiments.scenario import Scenario

__all__ = ["ReproConfig", "PAPER_UNCERTAIN_INERTIA", "MONTE_CARLO_SEED_OFFSET"]

PAPER_UNCERTAIN_INERTIA = (2.5, 4.0, 3.3)  # Table 1, "in case of uncertainty", kg·m²
MONTE_CARLO_SEED_OFFSET = 7  # the Monte Carlo step's seed is the master seed + 7 (its own streams)


@dataclass(frozen=True)
class ReproConfig:
    """What the pipeline does and how much.

    Attributes
    ----------
    scenario : Scenario
        The Table 1/Table 2 case, orbit, epoch and sensors.
    n_training : int
        Initial conditions for tuning and ANFIS training data (paper: 15).
    n_validation : int
        Held-out initial conditions for the ANFIS validation sets.
    seed : int
        Master seed (initial conditions, noise, clustering, Monte Carlo).
    controller_rules, observer_rules, integrated_rules : int
        Rules of the three ANFIS models (fuzzy c-means initialisation).
    epochs : int
        ANFIS training epochs (hybrid learning, Jang's step rule).
    observer_times, observer_per_time : int
        Observer training data: instants along the orbit x attitudes per instant.
    mc_runs : int
        Monte Carlo runs (paper: 200).
    mc_euler_deg : float
        Monte Carlo initial Euler angles uniform in ±this, degrees (paper: 15).
    mc_inertia_kgm2 : float
        Monte Carlo inertia dispersion ±this per principal moment, kg·m² (paper: 1).
    """

    scenario: Scenario = field(default_factory=Scenario)
    n_training: int = 15
    n_validation: int = 5
    seed: int = 1
    controller_rules: int = 12
    observer_rules: int = 12
    integrated_rules: int = 12
    epochs: int = 30
    observer_times: int = 24
    observer_per_time: int = 400
    mc_runs: int = 200
    mc_euler_deg: float = 15.0
    mc_inertia_kgm2: float = 1.0

    @classmethod
    def quick(cls, **changes: Any) -> ReproConfig:
        """The README's first command: few epochs, 20 Monte Carlo runs (a few minutes on 2 cores).

        Parameters
        ----------
        **changes
            Fields to set besides the quick preset (``dataclasses.replace``).

        Returns
        -------
        ReproConfig
        """
        return replace(cls(epochs=6, observer_times=12, observer_per_time=250, mc_runs=20), **changes)

    @property
    def monte_carlo_seed(self) -> int:
        """The seed of the Monte Carlo step, ``seed + MONTE_CARLO_SEED_OFFSET``."""
        return self.seed + MONTE_CARLO_SEED_OFFSET

    def to_dict(self) -> dict:
        """JSON-ready settings (the manifest's configuration)."""
        out = asdict(self)
        out["scenario"] = self.scenario.to_dict()
        return out
