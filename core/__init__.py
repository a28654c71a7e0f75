"""Hop Designer's core: the hop planner and the physics, pure Python (no GUI)."""

from core.chirp_log import ChirpLog, read_chirp_log, write_chirp_log
from core.chirp_sim import ChirpExperiment, simulate_chirp, simulate_chirp_linear
from core.design import design_params, for_robot, robot_presets
from core.dynamics import DynamicsCheck, check_dynamics
from core.errors import (
    HopDesignerError,
    InfeasibleHop,
    InvalidParameter,
    JointLimitExceeded,
    LogError,
    RobotDescriptionError,
    SimulationError,
    SingularPosture,
    UnreachableTarget,
)
from core.export import EXPORT_FILES, ExportData, ExportError, load_export, render_export, write_export
from core.identify import IdentificationResult, ModeEstimate, identify_resonance
from core.joint_limits import LimitViolation
from core.joint_refs import JointReferences, compute_joint_references
from core.params import DERIVABLE, PARAMETER_KEYS, HopParams
from core.pipeline import Design, design_hop, format_report
from core.planner import Derived, HopPlan, HopSummary, PhaseInfo, plan_hop
from core.presets import PRESETS, preset
from core.resonance import ReducedModel, ResonanceMode, ResonanceResult, reduced_model, resonance_frequencies
from core.samples import PHASES, PlanSamples

__all__ = [
    "DERIVABLE",
    "EXPORT_FILES",
    "PARAMETER_KEYS",
    "PHASES",
    "PRESETS",
    "ChirpExperiment",
    "ChirpLog",
    "Derived",
    "Design",
    "DynamicsCheck",
    "ExportData",
    "ExportError",
    "HopDesignerError",
    "HopParams",
    "HopPlan",
    "HopSummary",
    "IdentificationResult",
    "InfeasibleHop",
    "InvalidParameter",
    "JointLimitExceeded",
    "JointReferences",
    "LimitViolation",
    "LogError",
    "ModeEstimate",
    "PhaseInfo",
    "PlanSamples",
    "ReducedModel",
    "ResonanceMode",
    "ResonanceResult",
    "RobotDescriptionError",
    "SimulationError",
    "SingularPosture",
    "UnreachableTarget",
    "check_dynamics",
    "compute_joint_references",
    "design_hop",
    "design_params",
    "for_robot",
    "format_report",
    "identify_resonance",
    "load_export",
    "plan_hop",
    "preset",
    "read_chirp_log",
    "reduced_model",
    "render_export",
    "resonance_frequencies",
    "robot_presets",
    "simulate_chirp",
    "simulate_chirp_linear",
    "write_chirp_log",
    "write_export",
]
