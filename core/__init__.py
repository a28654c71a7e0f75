"""Hop Designer's core: the hop planner and the physics, pure Python (no GUI)."""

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
from core.params import DERIVABLE, PARAMETER_KEYS, HopParams
from core.planner import Derived, HopPlan, HopSummary, PhaseInfo, plan_hop
from core.presets import PRESETS, preset
from core.samples import PHASES, PlanSamples

__all__ = [
    "DERIVABLE",
    "PARAMETER_KEYS",
    "PHASES",
    "PRESETS",
    "Derived",
    "HopDesignerError",
    "HopParams",
    "HopPlan",
    "HopSummary",
    "InfeasibleHop",
    "InvalidParameter",
    "JointLimitExceeded",
    "LogError",
    "PhaseInfo",
    "PlanSamples",
    "RobotDescriptionError",
    "SingularPosture",
    "UnreachableTarget",
    "plan_hop",
    "preset",
]
