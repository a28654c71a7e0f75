"""Hop Designer's core: the hop planner and the physics, pure Python (no GUI)."""

from core.chirp_log import ChirpLog, read_chirp_log, write_chirp_log
from core.chirp_sim import ChirpExperiment, simulate_chirp, simulate_chirp_linear
from core.errors import (
    HopDesignerError,
    InfeasibleHop,
    InvalidParameter,
    JointLimitExceeded,
    LogError,
    RobotDescriptionError,
    SingularPosture,
    UnreachableTarget,
)
from core.identify import IdentificationResult, ModeEstimate, identify_resonance
from core.params import DERIVABLE, PARAMETER_KEYS, HopParams
from core.planner import Derived, HopPlan, HopSummary, PhaseInfo, plan_hop
from core.presets import PRESETS, preset
from core.resonance import ReducedModel, ResonanceMode, ResonanceResult, reduced_model, resonance_frequencies
from core.samples import PHASES, PlanSamples

__all__ = [
    "DERIVABLE",
    "PARAMETER_KEYS",
    "PHASES",
    "PRESETS",
    "ChirpExperiment",
    "ChirpLog",
    "Derived",
    "HopDesignerError",
    "HopParams",
    "HopPlan",
    "HopSummary",
    "IdentificationResult",
    "InfeasibleHop",
    "InvalidParameter",
    "JointLimitExceeded",
    "LogError",
    "ModeEstimate",
    "PhaseInfo",
    "PlanSamples",
    "ReducedModel",
    "ResonanceMode",
    "ResonanceResult",
    "RobotDescriptionError",
    "SingularPosture",
    "UnreachableTarget",
    "identify_resonance",
    "plan_hop",
    "preset",
    "read_chirp_log",
    "reduced_model",
    "resonance_frequencies",
    "simulate_chirp",
    "simulate_chirp_linear",
    "write_chirp_log",
]
