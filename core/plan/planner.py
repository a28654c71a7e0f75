"""The analytic hop planner: six parameters in, a complete CoM/ZMP/foot plan out.

The motion, as in the paper's experiment (Fig. 9):

``rest → start-up → support₁ → flight₁ → support₂ → … → flight_N → landing → rest``

* **Support** (eqs. 4-18): z'' = ω²z − g with ω = 2π·δ₁ and x'' = ω²(x − X_zmp) with a constant ZMP.
  Hop 1 is designed as a full support phase from its (virtual) touch-down at x₀ but is entered at its
  bottom (z = z_d, ż = 0): the robot starts from standing still, so the first thing it does is push
  off, as in Fig. 9 (rest, then lift-off).
* **Flight**: ballistic, x-momentum conserved, z a parabola from z₀ back to z₀ (T_f = 2|ż₀|/g). The
  feet swing from the lift-off foothold to the next with a quintic in x and a degree-6 bump of height
  ``swing_height`` in z (zero velocity and acceleration at both ends).
* **Chaining** (C¹ at every boundary): each touch-down speed equals the previous lift-off speed.
  Eq. (15) shows ẋ₀ does not depend on x₀, so the foot placement is free: from hop 2 on the foot is
  placed so that X_zmp falls at ``zmp_x``, by default the centre of the support polygon (for t_mx = ½ this is
  the paper's cyclic x₀ = −x_d); hop 1's x₀, unless given, is the one that puts its X_zmp there too
  (:func:`first_x0`).
  With t_mx ≠ ½ each hop's speed is the previous one's times cosh(ω(T_s − t_mx))/cosh(ω t_mx), and its v_m
  follows from (15).
* **Start-up** (C²): from rest (CoM still, over the ZMP) to the bottom state of hop 1 (position,
  velocity, and the support dynamics' acceleration, so the ZMP is continuous): a quintic in x, and in z
  one quintic, or a descent and a brake where the quintic leaves less than half the weight on the feet
  (:class:`core.plan.ramps.Ramp`). The rest position is x_b − ẋ_b·t_startup/2 behind the bottom state
  (:func:`core.plan.ramp_x.ramp_x` frees it where that x quintic's ZMP would leave the sole's margin), the
  standing height is z₀.
* **Landing**: after the last touch-down the CoM follows the support dynamics down to z_d (the springs
  take the impact as in every hop), then a ramp (a :class:`core.plan.ramps.Ramp` run backwards) brings
  it to rest at z₀ (C² into rest). The landing foothold puts its ZMP at ``zmp_x``, as every hop's from hop 2
  on (the last flight's stride is theirs), and the CoM comes to rest ẋ_b·t_landing/2 ahead of its bottom
  (the start-up mirrored; ``ramp_x`` may move it within the sole). Where that ramp's ZMP leaves the sole or comes
  within the margin of its edge, the foothold is moved on so that the landing's ZMP and the quintic's rest CoM sit
  symmetrically about the centre, if that plans (and keeps the margin).

The ZMP of the start-up and the landing quintics, and z'' + g > 0 (the feet stay loaded), are checked
on a dense grid; every condition that fails raises :class:`InfeasibleHop` with its numbers.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from core.plan.checks import RampFailure, check_angular_momentum, check_plan, check_zmp_inside
from core.plan.hop_plan import Derived, HopPlan, HopSummary, PhaseInfo
from core.plan.params import MIN_TRANSITION, PARAMETER_BOUNDS, HopParams
from core.plan.phases import (
    FLIGHT,
    LANDING,
    STARTUP,
    Timeline,
    add_flight,
    add_landing,
    add_startup,
    add_support,
    chain_designs,
)
from core.plan.ramps import (
    RAMP_MAX,
    Ramp,
    RampTooLong,
    longest_ramp,
    ramps,
    swing_height,
    swing_pickup,
)
from core.plan.samples import PHASES
from core.plan.support import (
    HorizontalDesign,
    VerticalDesign,
    derive_vertical,
    horizontal_design,
    x0_for_zmp,
)
from core.plan.trajectory import PiecewiseTrajectory, Segment
from robot.errors import HopDesignerError, InfeasibleHop, InvalidParameter

__all__ = ["Derived", "HopPlan", "HopSummary", "PhaseInfo", "plan_hop", "with_L_y"]

#: Longest start-up or landing a user can give [s] (the parameter's bound in ``HopParams``).
_LONGEST_GIVEN = PARAMETER_BOUNDS["t_startup"][1]


def _hop1_x0_range(p: HopParams, T_s: float, omega: float, t_mx: float) -> tuple[float, float]:
    """The x0 [m] that keep hop 1's ZMP in the sole, rounded inwards to the mm (ends that clear that refusal)."""
    lo = x0_for_zmp(p.sole_x[0], p.v_m, omega, T_s, t_mx)
    hi = x0_for_zmp(p.sole_x[1], p.v_m, omega, T_s, t_mx)
    return math.ceil(lo * 1000.0 - 1e-9) / 1000.0, math.floor(hi * 1000.0 + 1e-9) / 1000.0


def _x0_hint(p: HopParams, hop1: tuple[float, float], whole: tuple[float, float] | None = None) -> str:
    """The advised x0 range: hop 1's [m], or the whole plan's ``whole`` [m] where an end of hop 1's does not plan."""
    if whole is None or whole == hop1:
        return f"; x0 must lie in [{hop1[0]:.3f}, {hop1[1]:.3f}] m at v_m = {p.v_m:.3f} m/s"
    lo, hi = (f"{x:.3f}" if abs(x * 1000.0 - round(x * 1000.0)) < 1e-6 else f"{x:.4f}" for x in whole)
    return (
        f"; x0 must lie in [{lo}, {hi}] m at v_m = {p.v_m:.3f} m/s for the whole plan (hop 1's ZMP alone allows "
        f"[{hop1[0]:.3f}, {hop1[1]:.3f}] m)"
    )


def _plannable_end(p: HopParams, end: float, centred: float, side: int) -> float:
    """The x0 [m] nearest ``end`` on the ``centred`` side that plans: ``end`` itself, else a whole mm, else ``centred``.

    Bisection to 0.1 mm between ``centred`` (plans) and ``end`` (does not) finds the edge; from the whole mm just
    outside it, each mm towards ``centred`` is tried (the plannable set need not end on the bisected point). No whole
    mm plans between them: ``centred``.
    """
    if _plans(p.replace(x0=end)):
        return end
    inner, outer = centred, end
    while abs(outer - inner) > 1e-4:
        middle = 0.5 * (inner + outer)
        inner, outer = (middle, outer) if _plans(p.replace(x0=middle)) else (inner, middle)
    k = math.ceil(inner * 1000.0 - 1e-9) if side > 0 else math.floor(inner * 1000.0 + 1e-9)  # outwards first
    while (k / 1000.0 - centred) * side > 0.0:
        if _plans(p.replace(x0=k / 1000.0)):
            return k / 1000.0
        k -= side
    return centred


def first_x0(p: HopParams, omega: float, T_s: float, t_mx: float) -> float:
    """Hop 1's touch-down CoM x in the sole frame [m]: the given x0, else the one that puts its ZMP at zmp_x."""
    if p.x0 is not None:
        return p.x0
    return x0_for_zmp(p.zmp_in_sole, p.v_m, omega, T_s, t_mx)


def plan_hop(params: HopParams, advise: bool = True) -> HopPlan:
    """Plan the whole motion of ``params``: the phases in time order, then the checks.

    Args:
        params: The design.
        advise: Whether a refusal's message carries its advice, found by planning other values (tens of plans
            for some refusals); False where only whether it plans matters (the feasibility map's cells).

    Raises:
        InfeasibleHop: When a condition of the method fails (see :mod:`core.plan.support` and the checks of
            the ZMP and of the contact in the start-up and the landing).
    """
    return _plan(params, advise=advise)


def _room_in_the_sole(p: HopParams) -> None:
    """Refuse a zmp_margin that leaves the ZMP no room in the sole, and a zmp_x outside the sole less it.

    Checked on the robot's sole, here: the parameters are built before the robot's sole replaces theirs.
    """
    back, front = p.sole_x
    if p.zmp_margin >= 0.5 * (front - back):
        raise InvalidParameter(
            f"zmp_margin = {p.zmp_margin:.4g} m leaves the ZMP no room in the sole: sole_x = ({back:.4g}, "
            f"{front:.4g}) m is {front - back:.4g} m long, and a margin must stay below half of it, "
            f"{0.5 * (front - back):.4g} m"
        )
    if p.zmp_x is not None and not back + p.zmp_margin <= p.zmp_x <= front - p.zmp_margin:
        raise InvalidParameter(
            f"zmp_x = {p.zmp_x:.4f} m lies outside the sole less its margin of {p.zmp_margin:.4f} m: "
            f"[{back + p.zmp_margin:.4f}, {front - p.zmp_margin:.4f}] m on sole_x = ({back:.4g}, {front:.4g}) m"
        )


def _plan(params: HopParams, advise: bool) -> HopPlan:
    """:func:`plan_hop`; ``advise``: add the advice of a failed start-up or landing (tried on other values)."""
    p = params
    _room_in_the_sole(p)
    vd = derive_vertical(p.z0, p.z_d, p.delta_1, p.T_f, p.g, p.derive)
    t_mx = p.t_mx * vd.T_s
    first = horizontal_design(first_x0(p, vd.omega, vd.T_s, t_mx), p.v_m, vd.omega, vd.T_s, t_mx)
    try:
        check_zmp_inside("hop", first.X_zmp, 0.0, p, 1)
    except InfeasibleHop as error:
        hop1 = _hop1_x0_range(p, vd.T_s, vd.omega, t_mx)
        hint = _x0_hint(p, hop1)
        unset = p.replace(x0=None)
        if advise and _plans(unset):  # the derived x0 centres hop 1's ZMP: tried here
            centred = first_x0(unset, vd.omega, vd.T_s, t_mx)
            # The rest of the plan (e.g. the start-up's ZMP) may refuse an end of hop 1's range: the whole plan's.
            whole = (_plannable_end(p, hop1[0], centred, -1), _plannable_end(p, hop1[1], centred, +1))
            hint = _x0_hint(p, hop1, whole)
            where = "the sole's centre" if p.zmp_x is None else f"zmp_x = {p.zmp_x:.4f} m"
            hint += f", or unset it (x0=none) to derive {centred:.4f} m (hop 1's ZMP at {where})"
        raise InfeasibleHop(str(error) + hint) from None
    try:
        startup, landing = ramps(p, vd)
    except RampTooLong as error:
        if not advise:
            raise
        raise InfeasibleHop(str(error) + _too_long_advice(p, error)) from None
    t_startup, t_landing = startup.duration, landing.duration
    clearance, pickup = swing_height(p, vd), swing_pickup(p)
    try:
        motion = _landed(
            functools.partial(_built, p, vd, first, t_mx, (startup, landing), clearance, pickup), t_landing
        )
    except RampFailure as error:
        if not advise:
            raise
        current = t_startup if error.duration == "t_startup" else t_landing
        raise InfeasibleHop(str(error) + _ramp_advice(p, error.duration, current, longest_ramp(vd))) from None
    phases = _phases(motion.segments)
    derived = _derived(p, vd, t_mx, first.x0, motion.trajectory.duration, (startup, landing), (clearance, pickup))
    return HopPlan(p, derived, tuple(motion.summaries), phases, motion.trajectory, motion.warnings, p.L_y)


class _Motion(NamedTuple):
    """A built motion: its segments, the hops' summaries, the trajectory and its checks' warnings."""

    segments: list[Segment]
    summaries: list[HopSummary]
    trajectory: PiecewiseTrajectory
    warnings: tuple[str, ...]


def _short_of_margin_landing(warnings: tuple[str, ...]) -> bool:
    """Whether a warning says the landing's ZMP (its support part's or its ramp's) comes within the margin."""
    return any(w.startswith(("ZMP margin in the landing", "ZMP margin of landing")) for w in warnings)


def _landed(build: Callable[[float | None], _Motion], t_landing: float) -> _Motion:
    """The motion of ``build`` with the landing on a hop's foothold, or moved on for the rest CoM where that fails.

    ``build`` is :func:`_built` but for its last argument: ``build(None)`` lands on a hop's foothold,
    ``build(t_landing)`` on the one placed for the rest CoM. The landing's ZMP at the sole's centre keeps the last flight's stride; where its ramp then carries the ZMP
    off the sole, or within the margin of its edge, the foothold placed for the rest CoM is tried and taken if it
    plans (without that warning). Where neither plans, the hop's foothold's failure is raised: the advice is
    tried on it (:func:`_ramp_advice` plans again, this way).
    """
    try:
        built = build(None)
    except RampFailure as error:
        if error.duration != "t_landing" or not error.zmp:  # the feet leaving the ground: z's, either foothold
            raise
        try:
            return build(t_landing)
        except InfeasibleHop:
            raise error from None
    if not _short_of_margin_landing(built.warnings):
        return built
    try:
        moved = build(t_landing)
    except InfeasibleHop:
        return built
    return built if _short_of_margin_landing(moved.warnings) else moved


def _built(
    p: HopParams,
    vd: VerticalDesign,
    first: HorizontalDesign,
    t_mx: float,
    shapes: tuple[Ramp, Ramp],
    clearance: float,
    pickup: float,
    landing_for_rest: float | None = None,
) -> _Motion:
    """The motion's segments, summaries and trajectory, and its checks' warnings.

    ``landing_for_rest``: where given (t_landing [s]), the landing's foothold is placed for the rest CoM
    (:func:`core.plan.phases.chain_designs`), else it is a hop's.
    """
    startup, landing = shapes
    designs = chain_designs(first, p, vd, t_mx, landing_for_rest)
    tl = Timeline()
    bottom = add_startup(tl, first, p, vd, startup)
    summaries: list[HopSummary] = []
    foot = 0.0
    for k in range(p.hops):
        summary, rows, duration = add_support(tl, k, designs[k], foot, bottom if k == 0 else None, vd, p.z0)
        summaries.append(summary)
        foot = add_flight(tl, k, rows, duration, foot, designs[k + 1], vd, clearance, pickup)
    summaries.append(add_landing(tl, p.hops, designs[-1], foot, p, vd, landing))
    trajectory = PiecewiseTrajectory(tuple(tl.segments), vd.omega)
    return _Motion(tl.segments, summaries, trajectory, check_plan(trajectory, summaries, p, vd, t_mx))


def _phases(segments: list[Segment]) -> tuple[PhaseInfo, ...]:
    """The phase table: one row per segment, the pieces of one flight, start-up or landing ramp as one row."""
    out: list[PhaseInfo] = []
    previous: Segment | None = None
    for seg in segments:
        last = out[-1] if out else None
        pieces = previous is not None and previous.phase == seg.phase and previous.hop == seg.hop
        polynomial = seg.coeffs[1, 8] == 0.0 and previous is not None and previous.coeffs[1, 8] == 0.0
        if last is not None and pieces and polynomial and seg.phase in (FLIGHT, STARTUP, LANDING):
            out[-1] = PhaseInfo(last.kind, last.t_start, seg.t_end, last.hop)
        else:
            out.append(PhaseInfo(PHASES[seg.phase], seg.t_start, seg.t_end, seg.hop))
        previous = seg
    return tuple(out)


def with_L_y(plan: HopPlan, knots: tuple[tuple[float, float], ...]) -> HopPlan:
    """Return ``plan`` with a designated L_y profile (knots (time [s], L_y [kg·m²/s]), times increasing).

    Raises:
        InfeasibleHop: L_y is not 0 at rest or changes in flight.
    """
    check_angular_momentum(plan.trajectory, knots)
    return dataclasses.replace(plan, L_y_knots=tuple(knots))


def _derived(
    p: HopParams,
    vd: VerticalDesign,
    t_mx: float,
    x0: float,
    duration: float,
    ramp_shapes: tuple[Ramp, Ramp],
    swing: tuple[float, float],
) -> Derived:
    given = {"T_f": p.T_f, "z_d": p.z_d, "delta_1": p.delta_1}[p.derive]
    return Derived(
        omega=vd.omega,
        zdot0=vd.zdot0,
        T_s=vd.T_s,
        T_f=vd.T_f,
        z_d=vd.z_d,
        delta_1=vd.delta_1,
        z_star=vd.z_star,
        apex=vd.apex,
        t_mx_abs=t_mx,
        x0=x0,
        derive=p.derive,
        given=given,
        duration=duration,
        t_startup=ramp_shapes[0].duration,
        t_landing=ramp_shapes[1].duration,
        swing_height=swing[0],
        swing_pickup=swing[1],
        startup_brake=ramp_shapes[0].brake,
        landing_brake=ramp_shapes[1].brake,
    )


def _enterable(T: float) -> bool:
    """Whether a duration [s] is one a user can give: from MIN_TRANSITION up to the parameter's bound."""
    return MIN_TRANSITION <= T <= _LONGEST_GIVEN


def _ramp_advice(p: HopParams, duration: str, current: float, longest: float) -> str:
    """A change of the ramp's duration or of v_m that plans (tried here), or why there is none.

    Only durations a user can enter are advised (:func:`_enterable`).
    """
    if getattr(p, duration) is not None and _plans(p.replace(**{duration: None})):
        return f"; unset {duration} ({duration}=none, derived from the design) avoids it"
    upper = min(max(longest, 2.0 * current, RAMP_MAX), _LONGEST_GIVEN)  # beyond the quintic's reach: the brake
    lower = max(0.2 * current, MIN_TRANSITION)
    for T in np.linspace(upper, lower, 16) if upper > lower else ():
        T = math.floor(float(T) * 1000.0) / 1000.0
        if _enterable(T) and abs(T - current) > 1e-3 and _plans(p.replace(**{duration: T})):
            return f"; {duration} = {T:.3f} s avoids it"
    if p.v_m != 0.0:
        for factor in np.linspace(0.9, 0.0, 10):
            v_m = round(float(factor) * p.v_m, 3)
            if _plans(p.replace(v_m=v_m)):
                return f"; v_m = {v_m:.3f} m/s (now {p.v_m:.3f} m/s) avoids it"
    return f"; no {duration} from {lower:.3f} to {upper:.3f} s avoids it"


def _too_long_advice(p: HopParams, error: RampTooLong) -> str:
    """The longest duration up to the shapes' bound that plans and the derived one if it plans (tried here)."""
    name, options = error.name, []
    lowest = max(min(error.derived, error.allowed), MIN_TRANSITION)
    for T in np.geomspace(min(error.allowed, _LONGEST_GIVEN), lowest, 16) if error.allowed >= lowest else ():
        T = math.floor(float(T) * 1000.0) / 1000.0
        if _enterable(T) and _plans(p.replace(**{name: T})):
            options.append(f"set {name} to {T:.3f} s")
            break
    unset = p.replace(**{name: None})
    if _plans(unset):
        options.append(f"unset it ({name}=none) to derive {error.derived:.3f} s")
    if options:
        return "; " + ", or ".join(options)
    try:
        _plan(unset, advise=True)
    except InfeasibleHop as derived:
        return f"; no shorter {name} plans: with {name} derived ({name}=none), {derived}"
    raise AssertionError("unreachable: the derived duration plans")  # _plans said it does not


def _plans(p: HopParams) -> bool:
    try:
        _plan(p, advise=False)
    except HopDesignerError:  # also a duration beyond its parameter's bound (InvalidParameter)
        return False
    return True
