"""Hop Designer's core: the hop planner and the physics, pure Python (no GUI).

The stages of the chain, one subpackage each: :mod:`core.plan` (parameters to CoM/ZMP/foot trajectory),
:mod:`core.refs` (joint references from the momentum), :mod:`core.dynamics` (what the references ask of the
robot), :mod:`core.resonance` (δ₁ from the model or a chirp log); :mod:`core.pipeline` runs the chain in one
call, :mod:`core.export` writes the files for the servo units and :mod:`core.export_check` checks the
motion in them on its own before they are written. The error hierarchy lives in
:mod:`robot.errors`, below both, and is re-exported here.
"""

from core.defaults import design_params, robot_presets
from core.dynamics import DynamicsCheck, check_dynamics
from core.export import (
    EXPORT_FILES,
    ExportData,
    ExportError,
    load_export,
    render_checked_export,
    render_export,
    write_export,
)
from core.export_check import MotionCheck, UnsafeMotion, check_motion, verify_export
from core.pipeline import Design, design_hop, format_report
from core.plan import (
    DERIVABLE,
    PARAMETER_KEYS,
    PHASES,
    PRESETS,
    Derived,
    HopParams,
    HopPlan,
    HopSummary,
    PhaseInfo,
    PlanSamples,
    for_robot,
    plan_hop,
    preset,
)
from core.refs import JointReferences, LimitViolation, compute_joint_references
from core.resonance import (
    ChirpExperiment,
    ChirpLog,
    IdentificationResult,
    ModeEstimate,
    ReducedModel,
    ResonanceMode,
    ResonanceResult,
    identify_resonance,
    read_chirp_log,
    reduced_model,
    resonance_frequencies,
    simulate_chirp,
    simulate_chirp_linear,
    write_chirp_log,
)
from robot.errors import (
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
    "MotionCheck",
    "PhaseInfo",
    "PlanSamples",
    "ReducedModel",
    "ResonanceMode",
    "ResonanceResult",
    "RobotDescriptionError",
    "SimulationError",
    "SingularPosture",
    "UnreachableTarget",
    "UnsafeMotion",
    "check_dynamics",
    "check_motion",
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
    "render_checked_export",
    "render_export",
    "resonance_frequencies",
    "robot_presets",
    "simulate_chirp",
    "simulate_chirp_linear",
    "verify_export",
    "write_chirp_log",
    "write_export",
]
