"""One call from parameters to everything a design needs: plan, joint references, true dynamics, report."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from core.dynamics.rigid import DynamicsCheck, check_dynamics
from core.plan.params import HopParams
from core.plan.planner import HopPlan, plan_hop, with_L_y
from core.plan.ramps import SWINGS
from core.plan.robot_presets import for_robot
from core.reach import derived_within_reach, heights_within_reach, within_reach_in_flight
from core.refs.angular_momentum import (
    DESIGN_RATE_HZ,
    FLIGHT_BOUND,
    SUPPORT_BOUND,
    AngularMomentumDesign,
    design_angular_momentum,
)
from core.refs.joint_refs import JointReferences, Method, compute_joint_references
from core.refs.trunk_program import SPEED_WEIGHT
from core.verdict import (
    VERDICTS,
    FlightClearance,
    TrunkPitch,
    WorstLimit,
    flight_clearances,
    trunk_pitch,
    worst_limit,
)
from robot.errors import (
    HopDesignerError,
    InfeasibleHop,
    InvalidParameter,
    JointLimitExceeded,
    SingularPosture,
)

if TYPE_CHECKING:
    from robot import Robot

__all__ = [
    "LIMITS_RATE_HZ",
    "MIN_CLEARANCE_RATIO",
    "ZMP_NEAR_MISS",
    "ZMP_PLACES",
    "ZMP_RANK_RATE_HZ",
    "Design",
    "design_hop",
    "format_report",
    "verdict_line",
    "verdict_of",
]

#: The servo units' rate [Hz]: the references' default (the command line's, the app's full pass) and the rate at
#: which the command line reads the limits of a design exported coarser (:func:`design_hop`'s
#: ``limits_rate_hz``: a speed peak between 200 Hz samples is found).
LIMITS_RATE_HZ = 1000.0
#: Least clearance of a flight, as a share of the CoM's rise, below which a warning says so [-].
MIN_CLEARANCE_RATIO = 0.5
#: Where else the supports' ZMP is tried, ahead of the sole's centre as shares of the sole's length [-], when the
#: design with the ZMP at the centre is not clean (:func:`_placed_zmp`): the first either side, then the rest on
#: the better side. The footholds move with it: the legs' posture over the stance, and with it the momentum L_y
#: must balance and the joints' speeds, change.
ZMP_PLACES = (0.12, 0.06, 0.18, 0.24)
#: A worst speed or torque within this ratio of its limit sends the design to the other places too [-] (a near
#: miss that the legs' posture moves; beyond it, the places were not seen to help).
ZMP_NEAR_MISS = 1.1
#: The rate at which the places' L_y programs are ranked [Hz] (one correction round; the design's is finer).
ZMP_RANK_RATE_HZ = 50.0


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
        verdict: "feasible", "feasible with warnings" or "exceeds limits" (:data:`core.verdict.VERDICTS`).
        worst_limit: The limit exceeded by the largest ratio (position, speed, torque or spring deflection), or None.
        clearances: The soles' clearance of every flight against the CoM's rise (by forward kinematics).
        trunk: The trunk pitch in support and flight and at every touch-down [deg].
        L_y_mode: "upright" (L_y designed for an upright trunk) or "given" (the parameters' knots; none: 0).
        angular_momentum: The designed L_y profile (``L_y_mode`` "upright"), else None.
        swing: Which of :data:`core.plan.ramps.SWINGS` the flights use (0: the first; the pipeline takes a
            gentler one where the first breaks a torque limit in flight), or -1 when ``swing_height`` or
            ``swing_pickup`` is given.
        finer: The same motion at :func:`design_hop`'s ``limits_rate_hz`` where it was read there too (its
            references, dynamics and findings), else None.
        zmp_chosen: Whether :func:`design_hop` placed the supports' ZMP away from the sole's centre
            (``params.zmp_x``, :data:`ZMP_PLACES`) because only there the design is clean.
    """

    params: HopParams
    plan: HopPlan
    refs: JointReferences
    dynamics: DynamicsCheck
    warnings: tuple[str, ...]
    report: str
    verdict: str
    worst_limit: WorstLimit | None
    clearances: tuple[FlightClearance, ...]
    trunk: TrunkPitch
    L_y_mode: str
    angular_momentum: AngularMomentumDesign | None
    swing: int = 0
    finer: Design | None = None
    zmp_chosen: bool = False

    @property
    def finer_reading(self) -> tuple[JointReferences, DynamicsCheck] | None:
        """The references and dynamics of :attr:`finer` (what an export lists beside its own), or None."""
        return None if self.finer is None else (self.finer.refs, self.finer.dynamics)

    @property
    def within_limits(self) -> bool:
        """Whether no joint position, speed or torque limit is broken and every spring stays within its deflection."""
        return self.worst_limit is None


def format_report(
    plan: HopPlan,
    refs: JointReferences,
    dyn: DynamicsCheck,
    warnings: tuple[str, ...],
    worst: WorstLimit | None = None,
    clearances: tuple[FlightClearance, ...] = (),
    trunk: TrunkPitch | None = None,
    swing: int = -1,
    lift_off_taper_s: float = 0.0,
    read_at_hz: float | None = None,
    zmp_chosen: bool = False,
) -> str:
    """Return the feasibility report: derived values, accuracy, true dynamics, trunk and flights, then the verdict.

    With ``read_at_hz``, the trunk, the clearances, the warnings and the verdict are those of the same motion at
    that rate (:func:`design_hop`'s ``limits_rate_hz``), and a line says so. ``zmp_chosen``: the ZMP's place
    (``zmp_x``) is the pipeline's choice (:attr:`Design.zmp_chosen`), and the report says why.
    """
    d = plan.derived
    if swing < 0:
        given = plan.params.swing_height is not None or plan.params.swing_pickup is not None
        how = "given" if given else "derived"
    else:
        how = f"swing {swing + 1} of {len(SWINGS)}" + (", the first broke a torque limit in flight" if swing else "")
    lines = [
        f"derived: ω = {d.omega:.4f} rad/s, ż₀ = {d.zdot0:.4f} m/s, T_s = {d.T_s:.4f} s, T_f = {d.T_f:.4f} s, "
        f"z_d = {d.z_d:.4f} m, δ₁ = {d.delta_1:.4f} Hz, g/ω² = {d.z_star:.4f} m, apex = {d.apex * 1000:.2f} mm, "
        f"x0 = {d.x0:.4f} m, duration = {d.duration:.3f} s",
        f"  {d.note}",
        f"{d.ramp_text('start-up')}, {d.ramp_text('landing')}, swing height {1000 * d.swing_height:.1f} mm "
        f"picked up over {100 * d.swing_pickup:.0f} % of the flight "
        f"({'given' if plan.params.t_startup is not None else 'derived'} start-up, {how})",
        "X_zmp per hop [m, sole frame]: "
        + ", ".join(f"{h.kind} {h.index}: {h.X_zmp_in_sole:+.4f}" for h in plan.hops)
        + _zmp_place(plan.params, zmp_chosen),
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
    if trunk is not None:
        taper = f", ZMP back to plan over {1000 * lift_off_taper_s:.0f} ms before lift-offs" if lift_off_taper_s else ""
        lines.append(
            f"trunk pitch (L_y {plan.params.L_y_mode}{taper}): support [{trunk.support[0]:+.1f}, {trunk.support[1]:+.1f}]°, "
            f"flight [{trunk.flight[0]:+.1f}, {trunk.flight[1]:+.1f}]°, touch-downs within {trunk.drift:.2f}°"
        )
    if clearances:
        lines.append(
            "clearance per flight [mm, × the CoM's rise]: "
            + ", ".join(f"{c.hop}: {1000 * c.clearance:.1f} ({c.ratio:.2f}×)" for c in clearances)
        )
    if read_at_hz is not None:
        lines.append(
            f"limits also read on the same motion at {read_at_hz:g} Hz, between the {refs.rate_hz:g} Hz samples "
            "(the trunk and clearance above are that reading's)"
        )
    lines.append(verdict_line(warnings, worst))
    lines += [f"  - {w}" for w in warnings]
    return "\n".join(lines)


def _zmp_place(params: HopParams, chosen: bool) -> str:
    """The report's words on where the supports' ZMP is placed, where not at the sole's centre by default."""
    if params.zmp_x is None:
        return ""
    why = ", chosen: with the ZMP at the sole's centre the design was not clean" if chosen else ", given"
    return f" (zmp_x = {params.zmp_x:+.4f} m{why})"


def verdict_of(warnings: tuple[str, ...], worst: WorstLimit | None) -> str:
    """The verdict: "exceeds limits" with a worst limit, else "feasible with warnings" or "feasible"."""
    if worst is not None:
        return VERDICTS[2]
    return VERDICTS[1] if warnings else VERDICTS[0]


def verdict_line(warnings: tuple[str, ...], worst: WorstLimit | None) -> str:
    """The report's verdict line."""
    verdict = verdict_of(warnings, worst)
    if worst is not None:
        return f"{verdict}: {worst} ({len(warnings)} warning(s)):"
    return verdict if not warnings else f"{verdict} ({len(warnings)}):"


def _trunk_warnings(trunk: TrunkPitch) -> tuple[str, ...]:
    out = []
    for where, (lo, hi), bound in (("support", trunk.support, SUPPORT_BOUND), ("flight", trunk.flight, FLIGHT_BOUND)):
        worst = max(abs(lo), abs(hi))
        if worst > np.degrees(bound) + 0.05:
            out.append(
                f"the trunk pitches {worst:.1f}° in {where}, beyond ±{np.degrees(bound):.0f}° of its nominal pitch"
            )
    return tuple(out)


def _same_gravity(params: HopParams, robot: Robot) -> None:
    """Refuse a plan for another g than the robot's dynamics use (its Pinocchio model, the simulator's)."""
    g = float(np.linalg.norm(robot.model.gravity.linear))
    if abs(params.g - g) > 1e-9 * g:
        raise InvalidParameter(
            f"g = {params.g:.4g} m/s²: the robot's dynamics use {g:.4g} m/s² (its Pinocchio model); a plan for "
            f"another g is not the motion they check (its flights would need an outside force); set g = {g:.4g}"
        )


def design_hop(
    params: HopParams,
    robot: Robot,
    rate_hz: float = LIMITS_RATE_HZ,
    method: Method = "feedback",
    strict: bool = False,
    limits_rate_hz: float | None = None,
    place_zmp: bool = True,
) -> Design:
    """Plan, compute the joint references and check them with full dynamics.

    The flights use the first swing of :data:`core.plan.ramps.SWINGS`; where that design's worst limit is a
    joint torque inside a flight (the soles' pick-up accelerates the legs, and the body reacts through the
    joints), the next, gentler swings are tried in order: the first that keeps every limit is taken, else the
    one with the smallest worst ratio (:attr:`Design.swing` says which). A given ``swing_height`` or
    ``swing_pickup`` is used as given.

    Args:
        params: The design; its mass and sole are replaced by the robot's.
        robot: The robot.
        rate_hz: Reference rate [Hz].
        method: Integration method of :func:`core.refs.joint_refs.compute_joint_references`.
        strict: Refuse joint limit violations, springs beyond their allowed deflection and a true ZMP
            outside the support polygon.
        limits_rate_hz: Where above ``rate_hz`` [Hz]: the same motion (plan, L_y, swing) is also integrated at
            this rate and read there too (a speed peak between coarse samples counts): the verdict and the
            warnings are those of both readings (:func:`_read_from`), the trunk and the clearances the finer
            one's; the references and the dynamics stay at ``rate_hz``.
            The command line passes :data:`LIMITS_RATE_HZ`; None: read at ``rate_hz``.
        place_zmp: Whether to try the supports' ZMP elsewhere in the sole where the centre's design is not
            clean (:func:`_placed_zmp`). False: the centre only (the app's hints, which ask only whether a
            design keeps the limits: one that keeps them at the centre keeps them with this too).

    Raises:
        InfeasibleHop: The planner's conditions fail (including a designated L_y that is not 0 at rest
            or that changes in flight, where the angular momentum about the CoM is conserved).
        UnreachableTarget: The rest posture is out of reach.
        SingularPosture: The momentum matrix loses rank (straight knee).
        InfeasibleHop: Also when the designed L_y needs the trunk beyond 45° and the references fail on it
            (the message says so, not the failure's advice).
        JointLimitExceeded: With ``strict``, the first violation and how many there are.

    A refusal of the reading at ``limits_rate_hz`` is raised as its own kind, its message beginning "read at
    1000 Hz along the same motion: ".
    """
    params = for_robot(params, robot)
    _same_gravity(params, robot)
    heights_within_reach(params, robot)
    chosen = params.swing_height is None and params.swing_pickup is None
    plan = plan_hop(params)
    derived_within_reach(plan, robot)
    plan = within_reach_in_flight(params, plan, robot)
    design = _design(params, plan, robot, rate_hz, method, 0 if chosen else -1)
    if chosen:
        design = _gentler_swing(design, params, robot, rate_hz, method)
    if place_zmp:
        design = _placed_zmp(design, params, robot, rate_hz, method)
    readings = [design]
    if limits_rate_hz is not None and limits_rate_hz > rate_hz:
        try:
            fine = _checked(
                design.params,
                design.plan,
                robot,
                limits_rate_hz,
                method,
                design.swing,
                design.angular_momentum,
                design.zmp_chosen,
            )
        except HopDesignerError as error:  # the references at the export's rate were made; say which rate failed
            raise type(error)(f"read at {limits_rate_hz:g} Hz along the same motion: {error}") from error
        readings.append(fine)
        design = _read_from(design, fine)
    # The robot would tip over where the true ZMP leaves the polygon, at either reading.
    outside = [w for r in readings for w in r.dynamics.warnings if w.startswith("the true ZMP leaves")]
    worst = design.worst_limit
    if strict and (worst is not None or outside):
        problems = {
            text
            for r in readings
            for text in [str(v) for v in r.refs.limit_violations]
            + [w for w in r.dynamics.warnings if "beyond its" in w]
        }
        raise JointLimitExceeded(
            f"exceeds limits: {worst if worst is not None else outside[0]} "
            f"({max(len(problems) + len(set(outside)), 1)} limit problem(s) in all; see `hop-designer check`)"
        )
    return design


def _torque_in_flight(design: Design) -> bool:
    """Whether the design's worst limit is a joint torque inside a flight (not at its lift-off or touch-down)."""
    w = design.worst_limit
    if w is None or w.kind != "torque":
        return False
    return any(ph.kind == "flight" and ph.t_start < w.time < ph.t_end for ph in design.plan.phases)


def _gentler_swing(first: Design, params: HopParams, robot: Robot, rate_hz: float, method: Method) -> Design:
    """The first design along :data:`core.plan.ramps.SWINGS` that keeps the limits, from ``first`` (swing 0) on.

    A next swing is tried only while the last one's worst limit is a torque inside a flight; when none keeps
    the limits, the design with the smallest worst ratio.
    """
    best = last = first
    apex = first.plan.derived.apex
    for index in range(1, len(SWINGS)):
        if not _torque_in_flight(last):
            break
        try:
            swung = _swung(params, index, apex)
            last = _design(
                params, within_reach_in_flight(swung, plan_hop(swung), robot, False), robot, rate_hz, method, index
            )
        except HopDesignerError:
            break
        if last.worst_limit is None:
            return last
        if best.worst_limit is not None and last.worst_limit.ratio < best.worst_limit.ratio:
            best = last
    return best


def _swung(params: HopParams, swing: int, apex: float) -> HopParams:
    """``params`` with the soles' swing :data:`core.plan.ramps.SWINGS` [``swing``] for a flight apex [m] (0: derived)."""
    if swing <= 0:
        return params
    share, ratio = SWINGS[swing]
    return params.replace(swing_pickup=share, swing_height=ratio * apex)


def _worth_placing(design: Design) -> bool:
    """Whether another place of the ZMP may make ``design`` clean: the trunk beyond its bounds, or a near miss."""
    w = design.worst_limit
    if w is None:
        return bool(_trunk_warnings(design.trunk))
    return w.kind in ("speed", "torque") and w.ratio <= ZMP_NEAR_MISS


def _ranked_places(first: Design, params: HopParams, robot: Robot, rate_hz: float) -> list[tuple[HopParams, HopPlan]]:
    """Places of the ZMP that plan, best first, by their L_y program's optimum at :data:`ZMP_RANK_RATE_HZ`.

    The score is the program's: the trunk's cost plus the speeds' excess weighted as it weighs them. The first
    share of :data:`ZMP_PLACES` is tried on either side of the centre, the others on the side that scored less.
    """
    length = params.sole_x[1] - params.sole_x[0]
    swung = _swung(params, first.swing, first.plan.derived.apex)
    given = None if first.swing < 0 else False
    scored: list[tuple[float, HopParams, HopPlan]] = []

    def score(share: float) -> float:
        try:
            placed = swung.replace(zmp_x=params.sole_centre + share * length)
            plan = within_reach_in_flight(placed, plan_hop(placed), robot, given)
            am = design_angular_momentum(plan, robot, min(ZMP_RANK_RATE_HZ, rate_hz))
        except HopDesignerError:
            return np.inf
        scored.append((am.pitch_cost + SPEED_WEIGHT * am.speed_excess, placed, plan))
        return scored[-1][0]

    side = -1.0 if score(-ZMP_PLACES[0]) <= score(ZMP_PLACES[0]) else 1.0
    for share in ZMP_PLACES[1:]:
        score(side * share)
    return [(placed, plan) for cost, placed, plan in sorted(scored, key=lambda r: r[0]) if np.isfinite(cost)]


def _placed_zmp(first: Design, params: HopParams, robot: Robot, rate_hz: float, method: Method) -> Design:
    """``first``, or the design with the supports' ZMP elsewhere in the sole where only that one is clean.

    Tried where ``zmp_x`` is not given, the L_y is designed, and ``first`` (the ZMP at the sole's centre) only
    just fails (:func:`_worth_placing`): the places of :data:`ZMP_PLACES` (:func:`_ranked_places`) are ranked by
    their L_y program's optimum; the two best are designed in that order, and the first that keeps the limits
    and the trunk's bounds is taken (:attr:`Design.zmp_chosen`). Else ``first``.
    """
    if params.zmp_x is not None or first.angular_momentum is None or not _worth_placing(first):
        return first
    for placed, plan in _ranked_places(first, params, robot, rate_hz)[:2]:
        try:
            design = _design(placed, plan, robot, rate_hz, method, first.swing, zmp_chosen=True)
        except HopDesignerError:
            continue
        if design.worst_limit is None and not _trunk_warnings(design.trunk):
            return design
    return first


def _design(
    params: HopParams,
    plan: HopPlan,
    robot: Robot,
    rate_hz: float,
    method: Method,
    swing: int,
    zmp_chosen: bool = False,
) -> Design:
    """:func:`design_hop` on one ``plan`` of ``params``: L_y, references, true dynamics, verdict and report."""
    am = None
    if params.L_y_mode == "upright":
        am = design_angular_momentum(plan, robot, min(DESIGN_RATE_HZ, rate_hz))
        plan = with_L_y(plan, am.knots)
    return _checked(params, plan, robot, rate_hz, method, swing, am, zmp_chosen)


def _read_from(design: Design, fine: Design) -> Design:
    """``design`` (references and dynamics at its rate) read along with ``fine``, its motion at a finer rate.

    Both readings count: the warnings are the fine one's, then each of the file's own that the fine one lacks,
    marked "at the file's … Hz: " (the coarse references are a motion of their own, e.g. a trunk that pitches
    more between corrections); the worst limit is the worse of the two. The trunk and the clearances shown are
    the fine reading's.
    """
    rate = design.refs.rate_hz
    warnings = fine.warnings + tuple(
        f"at the file's {rate:g} Hz: {w}" for w in design.warnings if w not in fine.warnings
    )
    worst = max(
        (w for w in (fine.worst_limit, design.worst_limit) if w is not None), key=lambda w: w.ratio, default=None
    )
    taper_s = design.angular_momentum.lift_off_taper_s if design.angular_momentum is not None else 0.0
    report = format_report(
        design.plan,
        design.refs,
        design.dynamics,
        warnings,
        worst,
        fine.clearances,
        fine.trunk,
        design.swing,
        taper_s,
        read_at_hz=fine.refs.rate_hz,
        zmp_chosen=design.zmp_chosen,
    )
    return replace(
        design,
        warnings=warnings,
        report=report,
        verdict=verdict_of(warnings, worst),
        worst_limit=worst,
        clearances=fine.clearances,
        trunk=fine.trunk,
        finer=fine,
    )


def _checked(
    params: HopParams,
    plan: HopPlan,
    robot: Robot,
    rate_hz: float,
    method: Method,
    swing: int,
    am: AngularMomentumDesign | None,
    zmp_chosen: bool = False,
) -> Design:
    """The references of ``plan`` (its L_y designed as ``am`` says, or given) at ``rate_hz``, checked."""
    try:
        refs = compute_joint_references(plan, robot, rate_hz, method)
    except (SingularPosture, InfeasibleHop) as error:
        if am is None or not am.beyond:
            raise
        # The trunk the profile needs is what fails, not the posture or the rate that the message advises.
        raise InfeasibleHop(f"{am.beyond}; the joint references then fail: {str(error).split(';')[0]}") from error
    dyn = check_dynamics(plan, refs, robot)
    warnings = tuple(plan.warnings) + tuple(str(v) for v in refs.limit_violations) + tuple(dyn.warnings)
    clearances = flight_clearances(plan, refs)
    warnings += tuple(
        f"flight {c.hop}: the soles rise {1000 * c.clearance:.1f} mm, {c.ratio:.2f}× the CoM's rise of "
        f"{1000 * c.com_rise:.1f} mm (below {MIN_CLEARANCE_RATIO}×: a shuffle more than a hop)"
        for c in clearances
        if c.ratio < MIN_CLEARANCE_RATIO
    )
    worst, trunk = worst_limit(robot, refs, dyn), trunk_pitch(plan, refs)
    warnings += _trunk_warnings(trunk)
    taper_s = am.lift_off_taper_s if am is not None else 0.0
    report = format_report(plan, refs, dyn, warnings, worst, clearances, trunk, swing, taper_s, zmp_chosen=zmp_chosen)
    verdict = verdict_of(warnings, worst)
    return Design(
        params,
        plan,
        refs,
        dyn,
        warnings,
        report,
        verdict,
        worst,
        clearances,
        trunk,
        params.L_y_mode,
        am,
        swing,
        zmp_chosen=zmp_chosen,
    )
