"""The paper's experiments as one pipeline: ``reproduce(out_dir, ReproConfig.quick())``."""

from adcs_toolbox.experiments.reproduce.config import ReproConfig
from adcs_toolbox.experiments.reproduce.pipeline import STEPS, StepFailed, reproduce
from adcs_toolbox.experiments.reproduce.results import Evaluation, PWPFComparison, RunMetrics
from adcs_toolbox.experiments.reproduce.systems import SYSTEMS, system_diagram

__all__ = [
    "ReproConfig",
    "reproduce",
    "STEPS",
    "StepFailed",
    "Evaluation",
    "PWPFComparison",
    "RunMetrics",
    "SYSTEMS",
    "system_diagram",
]
