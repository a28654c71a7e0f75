"""One call from parameters to everything a design needs: plan, joint references, true dynamics, report."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core.dynamics.rigid import DynamicsCheck, check_dynamics
from core.plan.params import HopParams
from core.plan.planner import HopPlan, plan_hop
from core.plan.robot_presets import for_robot
from core.refs.joint_refs import JointReferences, Method, compute_joint_references
from robot.errors import JointLimitExceeded

if TYPE_CHECKING:
    from robot import Robot

__all__ = ["Design", "design_hop", "format_report"]


@dataclass(frozen=True)
class Design:
    """A checked design.

    Attributes:
        params: The parameters, with the robot's mass and sole.
        plan: The CoM/ZMP/foot plan.
        refs: The joint references.
        dynamics: The true-dynamics check.
        warnings: Every non-fatal finding: the planner's, each limit violation, the dynamics'.
        report: The feasibility report, as printed by ``hop-designer check``.
    """

    params: HopParams
    plan: HopPlan
    refs: JointReferences
    dynamics: DynamicsCheck
    warnings: tuple[str, ...]
    report: str

    @property
    def within_limits(self) -> bool:
        """Whether the motion stays within the robot's limits.

        No joint limit broken, every spring within its allowed deflection, the true ZMP in the support polygon.
        """
        d = self.dynamics
        return (
            not self.refs.limit_violations
            and bool(np.all(d.max_abs_deflection <= d.max_deflection_allowed))
            and d.zmp_inside
        )


def format_report(plan: HopPlan, refs: JointReferences, dyn: DynamicsCheck, warnings: tuple[str, ...]) -> str:
    """Return the feasibility report: derived values, accuracy, true dynamics, then the warnings."""
    d = plan.derived
    lines = [
        f"derived: ω = {d.omega:.4f} rad/s, ż₀ = {d.zdot0:.4f} m/s, T_s = {d.T_s:.4f} s, T_f = {d.T_f:.4f} s, "
        f"z_d = {d.z_d:.4f} m, δ₁ = {d.delta_1:.4f} Hz, g/ω² = {d.z_star:.4f} m, apex = {d.apex * 1000:.2f} mm, "
        f"duration = {d.duration:.3f} s",
        f"  {d.note}",
        "X_zmp per hop [m, sole frame]: " + ", ".join(f"{h.kind} {h.index}: {h.X_zmp_in_sole:+.4f}" for h in plan.hops),
        f"joint references ({refs.method}, {refs.rate_hz:g} Hz, {len(refs)} samples): CoM error max "
        f"{refs.com_error_max:.2e} m, support sole error max {refs.sole_error_max:.2e} m, swing error max "
        f"{refs.swing_error_max:.2e} m, condition number of M max {refs.condition_max:.1f}",
        f"true dynamics: ZMP {'inside' if dyn.zmp_inside else 'OUTSIDE'} the support polygon (margin min "
        f"{dyn.zmp_margin_min:.4f} m), deviation from plan {dyn.zmp_deviation_max:.2e} m, GRF deviation "
        f"{dyn.grf_deviation_max:.2e} N, flight residual wrench {dyn.flight_residual_max:.2e} N|N m, touch-down force "
        f"{dyn.touchdown_force:.1f} N",
        "springs: "
        + ", ".join(
            f"{name} {np.degrees(peak):.2f}° of {np.degrees(limit):.2f}° (energy max {np.max(dyn.elastic_energy[:, i], initial=0.0):.3f} J)"
            for i, (name, peak, limit) in enumerate(
                zip(dyn.compliant_names, dyn.max_abs_deflection, dyn.max_deflection_allowed, strict=True)
            )
        ),
    ]
    lines.append("feasible" if not warnings else f"feasible with {len(warnings)} warning(s):")
    lines += [f"  - {w}" for w in warnings]
    return "\n".join(lines)


def design_hop(
    params: HopParams, robot: Robot, rate_hz: float = 1000.0, method: Method = "feedback", strict: bool = False
) -> Design:
    """Plan, compute the joint references and check them with full dynamics.

    Args:
        params: The design; its mass and sole are replaced by the robot's.
        robot: The robot.
        rate_hz: Reference rate [Hz].
        method: Integration method of :func:`core.refs.joint_refs.compute_joint_references`.
        strict: Refuse joint limit violations, springs beyond their allowed deflection and a true ZMP
            outside the support polygon.

    Raises:
        InfeasibleHop: The planner's conditions fail (including a designated L_y that is not 0 at rest
            or that changes in flight, where the angular momentum about the CoM is conserved).
        UnreachableTarget: The rest posture is out of reach.
        SingularPosture: The momentum matrix loses rank (straight knee).
        JointLimitExceeded: With ``strict``, the first violation and how many there are.
    """
    params = for_robot(params, robot)
    plan = plan_hop(params)
    refs = compute_joint_references(plan, robot, rate_hz, method)
    dyn = check_dynamics(plan, refs, robot)
    warnings = tuple(plan.warnings) + tuple(str(v) for v in refs.limit_violations) + tuple(dyn.warnings)
    design = Design(params, plan, refs, dyn, warnings, format_report(plan, refs, dyn, warnings))
    if strict and not design.within_limits:
        problems = [str(v) for v in refs.limit_violations] + [
            w for w in dyn.warnings if "beyond its allowed" in w or w.startswith("the true ZMP leaves")
        ]
        raise JointLimitExceeded(f"{problems[0]} ({len(problems)} limit problem(s) in all; see `hop-designer check`)")
    return design
