"""One call from parameters to everything a design needs: plan, joint references, true dynamics, report."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from core.design import (
    MIN_CLEARANCE_RATIO,
    Design,
    format_report,
    trunk_share,
    trunk_warnings,
    verdict_line,
    verdict_of,
)
from core.dynamics.rigid import check_dynamics
from core.plan.params import HopParams
from core.plan.planner import HopPlan, plan_hop, with_L_y
from core.plan.ramps import SWINGS
from core.plan.robot_presets import for_robot
from core.reach import derived_within_reach, heights_within_reach, within_reach_in_flight
from core.refs.angular_momentum import (
    DESIGN_RATE_HZ,
    AngularMomentumDesign,
    design_angular_momentum,
)
from core.refs.joint_refs import Method, compute_joint_references
from core.refs.trunk_program import SPEED_WEIGHT
from core.verdict import flight_clearances, trunk_pitch, worst_limit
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
    "ZMP_DESIGNED",
    "ZMP_NEAR_MISS",
    "ZMP_PLACES",
    "ZMP_RANK_RATE_HZ",
    "ZMP_TRUNK_SHARE",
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
#: Where else the supports' ZMP is tried, off the sole's centre as shares of the sole's length [-], when the
#: design with the ZMP at the centre is not clean (:func:`_placed_zmp`): the first either side, then the rest on
#: the better side. The footholds move with it: the legs' posture over the stance, and with it the momentum L_y
#: must balance and the joints' speeds, change.
ZMP_PLACES = (0.12, 0.06, 0.18, 0.24)
#: A worst speed or torque within this ratio of its limit sends the design to the other places too [-] (a near
#: miss that the legs' posture moves; beyond it, the places were not seen to help).
ZMP_NEAR_MISS = 1.1
#: The rate at which the places' L_y programs are ranked [Hz] (one correction round; the design's is finer).
ZMP_RANK_RATE_HZ = 50.0
#: How many of the best-ranked places are designed in full, at most [-].
ZMP_DESIGNED = 2
#: A clean place whose trunk peaks below this share of its bounds is taken without designing the next [-].
ZMP_TRUNK_SHARE = 0.95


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
    design = _checked(params, plan, robot, rate_hz, method, 0 if chosen else -1)
    if chosen:
        design = _gentler_swing(design, params, robot, rate_hz, method)
    if place_zmp:
        design = _placed_zmp(design, params, robot, rate_hz, method)
    readings = [design]
    if limits_rate_hz is not None and limits_rate_hz > rate_hz:
        readings.append(_finer(design, robot, limits_rate_hz, method))
        design = _read_from(design, readings[-1])
    if strict:
        _refuse_beyond_limits(design, readings)
    return design


def _finer(design: Design, robot: Robot, rate_hz: float, method: Method) -> Design:
    """The same motion as ``design`` (plan, L_y, swing, ZMP place) at ``rate_hz`` [Hz], checked."""
    try:
        return _checked(
            design.params,
            design.plan,
            robot,
            rate_hz,
            method,
            design.swing,
            design.angular_momentum,
            design.zmp_chosen,
        )
    except HopDesignerError as error:  # the references at the export's rate were made; say which rate failed
        raise type(error)(f"read at {rate_hz:g} Hz along the same motion: {error}") from error


def _refuse_beyond_limits(design: Design, readings: list[Design]) -> None:
    """``--strict``: raise JointLimitExceeded where a limit is broken or the true ZMP leaves the polygon."""
    # The robot would tip over where the true ZMP leaves the polygon, at either reading.
    outside = [w for r in readings for w in r.dynamics.warnings if w.startswith("the true ZMP leaves")]
    worst = design.worst_limit
    if worst is None and not outside:
        return
    problems = {
        text
        for r in readings
        for text in [str(v) for v in r.refs.limit_violations] + [w for w in r.dynamics.warnings if "beyond its" in w]
    }
    raise JointLimitExceeded(
        f"exceeds limits: {worst if worst is not None else outside[0]} "
        f"({max(len(problems) + len(set(outside)), 1)} limit problem(s) in all; see `hop-designer check`)"
    )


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
            last = _checked(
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
    """``params`` with the soles' swing :data:`core.plan.ramps.SWINGS` [``swing``] for a flight ``apex`` [m].

    ``swing`` 0 (the derived swing) or -1 (a given one): ``params`` as they are.
    """
    if swing <= 0:
        return params
    share, ratio = SWINGS[swing]
    return params.replace(swing_pickup=share, swing_height=ratio * apex)


def _worth_placing(design: Design) -> bool:
    """Whether another place of the ZMP may make ``design`` clean: the trunk beyond its bounds, or a near miss."""
    w = design.worst_limit
    if w is None:
        return bool(trunk_warnings(design.trunk))
    return w.kind in ("speed", "torque") and w.ratio <= ZMP_NEAR_MISS


def _ranked_places(first: Design, params: HopParams, robot: Robot, rate_hz: float) -> list[tuple[float, HopPlan]]:
    """Places of the ZMP (zmp_x [m], its plan) that plan, best first, by their L_y program at the rank rate.

    The score is the program's optimum at :data:`ZMP_RANK_RATE_HZ`: the trunk's cost plus the speeds' excess
    weighted as it weighs them. The first share of :data:`ZMP_PLACES` is tried on either side of the centre,
    the others on the side that scored less. Each plan has ``first``'s swing.
    """
    length = params.sole_x[1] - params.sole_x[0]
    swung = _swung(params, first.swing, first.plan.derived.apex)
    given = None if first.swing < 0 else False  # within_reach_in_flight's: the user's swing, or the pipeline's
    scored: list[tuple[float, float, HopPlan]] = []

    def score(share: float) -> float:
        zmp_x = round(params.sole_centre + share * length, 6)  # to the micrometre: no float noise in the files
        try:
            placed = swung.replace(zmp_x=zmp_x)
            plan = within_reach_in_flight(placed, plan_hop(placed), robot, given)
            am = design_angular_momentum(plan, robot, min(ZMP_RANK_RATE_HZ, rate_hz))
        except HopDesignerError:
            return np.inf
        scored.append((am.pitch_cost + SPEED_WEIGHT * am.speed_excess, zmp_x, plan))
        return scored[-1][0]

    side = -1.0 if score(-ZMP_PLACES[0]) <= score(ZMP_PLACES[0]) else 1.0
    for share in ZMP_PLACES[1:]:
        score(side * share)
    return [(zmp_x, plan) for cost, zmp_x, plan in sorted(scored, key=lambda r: r[0]) if np.isfinite(cost)]


def _placed_zmp(first: Design, params: HopParams, robot: Robot, rate_hz: float, method: Method) -> Design:
    """``first``, or the design with the supports' ZMP elsewhere in the sole where only that one is clean.

    Tried where ``zmp_x`` is not given, the L_y is designed, and ``first`` (the ZMP at the sole's centre) only
    just fails (:func:`_worth_placing`): the places of :data:`ZMP_PLACES` (:func:`_ranked_places`) are ranked by
    their L_y program's optimum; the :data:`ZMP_DESIGNED` best are designed in that order (the next only while
    no clean one keeps its trunk within :data:`ZMP_TRUNK_SHARE` of the bounds), and of those that keep the limits
    and the trunk's bounds the one whose trunk stays furthest inside them is taken (:attr:`Design.zmp_chosen`;
    its ``params`` are ``params`` with that zmp_x, its plan's carry the swing as well, as :func:`_gentler_swing`'s
    do). Else ``first``.
    """
    if params.zmp_x is not None or first.angular_momentum is None or not _worth_placing(first):
        return first
    clean: list[Design] = []
    for zmp_x, plan in _ranked_places(first, params, robot, rate_hz)[:ZMP_DESIGNED]:
        try:
            design = _checked(params.replace(zmp_x=zmp_x), plan, robot, rate_hz, method, first.swing, None, True)
        except HopDesignerError:
            continue
        if design.worst_limit is None and not trunk_warnings(design.trunk):
            clean.append(design)
            if trunk_share(design.trunk) < ZMP_TRUNK_SHARE:
                break
    return min(clean, key=lambda d: trunk_share(d.trunk), default=first)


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
    am: AngularMomentumDesign | None = None,
    zmp_chosen: bool = False,
) -> Design:
    """:func:`design_hop` on one ``plan`` of ``params``: L_y, references, true dynamics, verdict and report.

    ``am``: the L_y that ``plan`` already carries (the same motion read at another rate); None designs it here
    where ``L_y_mode`` is "upright" (at :data:`DESIGN_RATE_HZ`, or ``rate_hz`` below it), else the plan's
    given L_y is used.
    """
    if am is None and params.L_y_mode == "upright":
        am = design_angular_momentum(plan, robot, min(DESIGN_RATE_HZ, rate_hz))
        plan = with_L_y(plan, am.knots)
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
    warnings += trunk_warnings(trunk)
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
