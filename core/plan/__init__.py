"""The plan: parameters and presets in, the CoM, ZMP and foot trajectory of the whole motion out (eqs. 4-18).

The closed forms of support and flight (:mod:`core.plan.support`), the piecewise trajectory they fill
(:mod:`core.plan.trajectory`), the phase builders (:mod:`core.plan.phases`) and the checks (:mod:`core.plan.checks`) that :func:`plan_hop` composes
(:mod:`core.plan.planner`),
uniform sampling (:mod:`core.plan.samples`) and the feasibility searches of the GUI
(:mod:`core.plan.feasibility`).
"""

from core.plan.feasibility import feasibility_grid, is_feasible, nearest_feasible, step_decimals, within_reach
from core.plan.hop_plan import Derived, HopPlan, HopSummary, PhaseInfo
from core.plan.params import DERIVABLE, MAX_HOPS, PARAMETER_KEYS, HopParams
from core.plan.planner import plan_hop
from core.plan.presets import PRESETS, preset
from core.plan.robot_presets import for_robot
from core.plan.samples import MAX_SAMPLES, PHASES, PlanSamples, angular_momentum_profile, sample_plan

__all__ = [
    "DERIVABLE",
    "MAX_HOPS",
    "MAX_SAMPLES",
    "PARAMETER_KEYS",
    "PHASES",
    "PRESETS",
    "Derived",
    "HopParams",
    "HopPlan",
    "HopSummary",
    "PhaseInfo",
    "PlanSamples",
    "angular_momentum_profile",
    "feasibility_grid",
    "for_robot",
    "is_feasible",
    "nearest_feasible",
    "plan_hop",
    "preset",
    "sample_plan",
    "step_decimals",
    "within_reach",
]
