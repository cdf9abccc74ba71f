"""Settings of the reproduction, one frozen value, with the quick and full presets."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from adcs_toolbox.core.validation import nonnegative_float, positive_float, positive_int
from adcs_toolbox.errors import InputTypeError, ValidationError
from adcs_toolbox.experiments.scenario import Scenario

__all__ = ["ReproConfig", "PAPER_UNCERTAIN_INERTIA", "MONTE_CARLO_SEED_OFFSET"]

PAPER_UNCERTAIN_INERTIA = (2.5, 4.0, 3.3)  # Table 1, "in case of uncertainty", kg·m²
MONTE_CARLO_SEED_OFFSET = 7  # the Monte Carlo step's seed is the master seed + 7 (its own streams)


# fields that count something: integers >= 1
_COUNTS = (
    "n_training",
    "n_validation",
    "controller_rules",
    "observer_rules",
    "integrated_rules",
    "epochs",
    "observer_times",
    "observer_per_time",
    "mc_runs",
)


def _nonempty_tuple(value: Any, name: str) -> tuple:
    """``value`` as a non-empty tuple, or an error naming the field ``name``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
        raise InputTypeError(f"Expected `{name}` to be a tuple of values, got {type(value).__name__} {value!r}.")
    if not value:
        raise ValidationError(f"Expected `{name}` to hold at least one value, got an empty {type(value).__name__}.")
    return tuple(value)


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
    teacher_structure : {"paper", "full", "pd"}
        Gains tuned for the PID that teaches the ANFIS (and is the tables' "PID"): the
        paper's (K_p, K_d, K_q) by default, see ``docs/errata.md``.
    tradeoff_omega_ns : tuple of float
        Natural frequencies of the trade-off's PD grid, rad/s.
    tradeoff_zetas : tuple of float
        Damping ratios of the PD grid.
    tradeoff_lqr_weights : tuple of (float, float)
        LQR state weights (on q_e, on ω) of the trade-off's LQR designs (R = 1).
    tradeoff_fuel_weights : tuple of float
        Fuel weights λ (rad/(N·m)) of the casadi-tuned PD designs of the trade-off.
    tradeoff_tuned_pid : bool
        Also tune PIDs (the teacher's structure) at those fuel weights, and the "full"
        structure (with K_ω) at λ = 0.
    settling_band_deg : float
        Absolute settling band, degrees (beside the paper's 1 %).

    Every field is checked at construction; a bad value raises
    :class:`~adcs_toolbox.errors.ValidationError` naming the field.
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
    teacher_structure: str = "paper"
    tradeoff_omega_ns: tuple = (0.3, 0.4, 0.5, 0.6, 0.7, 0.85, 1.0, 1.2)
    tradeoff_zetas: tuple = (0.6, 0.7, 0.8, 0.9, 1.0)
    tradeoff_lqr_weights: tuple = ((0.25, 1.0), (1.0, 1.0), (4.0, 1.0), (1.0, 4.0), (4.0, 4.0), (16.0, 4.0))
    tradeoff_fuel_weights: tuple = (0.5, 1.0, 2.0)
    tradeoff_tuned_pid: bool = True
    settling_band_deg: float = 0.1

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            raise InputTypeError(f"Expected `scenario` to be a Scenario, got {type(self.scenario).__name__}.")
        for name in _COUNTS:
            positive_int(getattr(self, name), name)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValidationError(f"Expected `seed` to be an integer >= 0, got {self.seed!r}.")
        positive_float(self.mc_euler_deg, "mc_euler_deg")
        nonnegative_float(self.mc_inertia_kgm2, "mc_inertia_kgm2")
        positive_float(self.settling_band_deg, "settling_band_deg")
        if self.teacher_structure not in ("paper", "full", "pd"):
            raise ValidationError(
                f"Expected `teacher_structure` in ('paper', 'full', 'pd'), got {self.teacher_structure!r}."
            )
        for name in ("tradeoff_omega_ns", "tradeoff_zetas", "tradeoff_fuel_weights"):
            check = nonnegative_float if name == "tradeoff_fuel_weights" else positive_float
            values = _nonempty_tuple(getattr(self, name), name)
            for v in values:
                check(v, name)
            object.__setattr__(self, name, values)
        pairs = _nonempty_tuple(self.tradeoff_lqr_weights, "tradeoff_lqr_weights")
        if any(not isinstance(p, (tuple, list)) or len(p) != 2 for p in pairs):
            raise ValidationError(
                f"Expected `tradeoff_lqr_weights` to be (q, ω) pairs, got {self.tradeoff_lqr_weights!r}."
            )
        pairs = tuple(tuple(p) for p in pairs)
        for q, w in pairs:
            positive_float(q, "tradeoff_lqr_weights")
            positive_float(w, "tradeoff_lqr_weights")
        object.__setattr__(self, "tradeoff_lqr_weights", pairs)
        if not isinstance(self.tradeoff_tuned_pid, bool):
            raise ValidationError(f"Expected `tradeoff_tuned_pid` to be a bool, got {self.tradeoff_tuned_pid!r}.")

    @property
    def n_designs(self) -> int:
        """Designs of the trade-off sweep: the PD grid, LQR, tuned PDs, tuned PIDs and the teacher."""
        tuned = len(self.tradeoff_fuel_weights) * (2 if self.tradeoff_tuned_pid else 1)
        grid = len(self.tradeoff_omega_ns) * len(self.tradeoff_zetas)
        return grid + len(self.tradeoff_lqr_weights) + tuned + 1 + int(self.tradeoff_tuned_pid)

    @classmethod
    def quick(cls, **changes: Any) -> ReproConfig:
        """The README's first command: few epochs, 20 Monte Carlo runs, 10 trade-off designs (run times: the manifest).

        Parameters
        ----------
        **changes
            Fields to set besides the quick preset (``dataclasses.replace``).

        Returns
        -------
        ReproConfig
        """
        quick = cls(
            epochs=6,
            observer_times=12,
            observer_per_time=250,
            mc_runs=20,
            tradeoff_omega_ns=(0.4, 0.7, 1.0),
            tradeoff_zetas=(0.7, 0.9),
            tradeoff_lqr_weights=((1.0, 1.0), (4.0, 1.0)),
            tradeoff_fuel_weights=(1.0,),
            tradeoff_tuned_pid=False,
        )
        return replace(quick, **changes)

    @property
    def monte_carlo_seed(self) -> int:
        """The seed of the Monte Carlo step, ``seed + MONTE_CARLO_SEED_OFFSET``."""
        return self.seed + MONTE_CARLO_SEED_OFFSET

    def to_dict(self) -> dict:
        """JSON-ready settings (the manifest's configuration)."""
        out = asdict(self)
        out["scenario"] = self.scenario.to_dict()
        return out
