"""The legs' reach along a plan: z₀ and z_d within it, and a derived clearance raised until the legs reach in flight.

Reachable CoM heights over the soles (trunk upright) come from :meth:`robot.Robot.reachable_com_z`, cached per
robot model at multiples of :data:`REACH_STEP` and interpolated in between. Above the plan, below the pipeline.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np

from core.plan.params import MIN_FLIGHT, PARAMETER_BOUNDS, HopParams
from core.plan.planner import HopPlan, plan_hop
from core.plan.support import flight_time_for_bottom
from robot.errors import HopDesignerError, UnreachableTarget

if TYPE_CHECKING:
    from robot import Robot

__all__ = [
    "REACH_MARGIN",
    "REACH_RATE_HZ",
    "REACH_STEP",
    "SWING_HEIGHT_MAX",
    "derived_within_reach",
    "heights_within_reach",
    "within_reach_in_flight",
]

#: CoM height over the soles kept below the straight leg's in flight [m], and the rate that checks it [Hz].
REACH_MARGIN = 0.005
REACH_RATE_HZ = 200.0
#: Highest swing height [m] the pipeline raises a derived clearance to: the parameter's own bound (HopParams).
SWING_HEIGHT_MAX = PARAMETER_BOUNDS["swing_height"][1]
#: Spacing of the cached straight-leg heights, interpolated in between [m].
REACH_STEP = 0.01

_REACH: weakref.WeakKeyDictionary[Any, dict[float, tuple[float, float] | None]] = weakref.WeakKeyDictionary()


def _reach(robot: Robot, k: float) -> tuple[float, float] | None:
    """The reachable CoM heights (z_min, z_max) [m] at x = k·:data:`REACH_STEP`, trunk upright.

    Cached per robot model; None when nothing is reached there.
    """
    cache = _REACH.setdefault(robot.model, {})
    if k not in cache:
        try:
            cache[k] = robot.reachable_com_z(k * REACH_STEP, 0.0)
        except HopDesignerError:
            cache[k] = None
    return cache[k]


def _straight_leg(robot: Robot, com_x: float) -> float | None:
    """The highest reachable CoM over the soles [m] at ``com_x`` [m], trunk upright.

    Interpolated linearly between the heights at the two nearest multiples of :data:`REACH_STEP` (:func:`_reach`;
    the curvature of the straight-leg height, about 1/height, keeps the interpolation within 0.1 mm); None when
    either is out of reach.
    """
    lo = float(np.floor(com_x / REACH_STEP))
    a, b = _reach(robot, lo), _reach(robot, lo + 1.0)
    if a is None or b is None:
        return None
    w = com_x / REACH_STEP - lo
    return (1.0 - w) * a[1] + w * b[1]


def within_reach_in_flight(params: HopParams, plan: HopPlan, robot: Robot, given: bool | None = None) -> HopPlan:
    """Raise a derived clearance until the legs reach the soles at the flight's apex (straight leg less REACH_MARGIN).

    The derived clearance is a share of the CoM's rise; when the CoM then rises over the soles higher than the
    straight leg reaches, the soles rise more (beyond the CoM's own rise where the reach needs it: the legs then
    fold in flight), so that the leg never stretches beyond its reach in flight. A given ``swing_height`` is kept
    as given (``given``: whether it is the user's; None: whenever ``params`` holds one; the pipeline's own choice
    of a swing is not).
    """
    if given is None:
        given = params.swing_height is not None
    if given or plan.derived.apex <= 0.0:
        return plan
    for _ in range(3):
        s = plan.sample(REACH_RATE_HZ)
        flight = ~s.in_contact
        if not flight.any():
            return plan
        over = (s.com_z - s.foot_z)[flight]
        k = int(np.argmax(over))
        x = float((s.com_x - s.foot_x)[flight][k])
        z_max = _straight_leg(robot, x)
        if z_max is None:
            return plan
        z_max -= REACH_MARGIN
        excess = float(over[k]) - z_max
        h = plan.derived.swing_height
        if excess <= 0.0:
            return plan
        i = int(np.flatnonzero(flight)[k])
        start = i
        while start > 0 and flight[start - 1]:  # the lift-off of the flight that holds sample i
            start -= 1
        ground = float(s.foot_z[i] - s.foot_z[max(start - 1, 0)])
        share = ground / h if h > 0.0 else 1.0  # the bump's value there per unit swing height
        raised = min(h + excess / max(share, 0.1) + 1e-4, SWING_HEIGHT_MAX)
        if raised <= h:  # at the parameter's bound: the references then say what the reach lacks
            return plan
        higher = plan_hop(params.replace(swing_height=raised))
        if _folds_beyond_reach(higher, robot):  # the raise would trade the stretch for a crouch beyond the legs
            return plan  # (the references then say what the reach lacks, and where)
        plan = higher
    return plan


def _folds_beyond_reach(plan: HopPlan, robot: Robot) -> bool:
    """Whether the CoM over the soles comes below the deepest crouch the legs reach in a flight (trunk upright).

    The crouch's height at the CoM's x over the soles is the nearer multiple of :data:`REACH_STEP`'s (:func:`_reach`).
    """
    s = plan.sample(REACH_RATE_HZ)
    flight = ~s.in_contact
    heights = (s.com_z - s.foot_z)[flight]
    xs = (s.com_x - s.foot_x)[flight]
    for h, x in zip(heights, xs, strict=True):
        reach = _reach(robot, float(np.round(x / REACH_STEP)))
        if reach is None or h < reach[0]:
            return True
    return False


def heights_within_reach(params: HopParams, robot: Robot) -> None:
    """Refuse a z₀ or z_d outside the CoM heights the legs reach over the sole (x = 0, trunk upright).

    Checked before the plan, whose own conditions (the start-up's, the derived clearance's) would otherwise
    speak first about a height that no posture reaches.
    """
    reach = _reach(robot, 0.0)
    if reach is None:  # nothing at x = 0: the rest posture's own check says where the robot stands
        return
    z_min, z_max = reach
    for name, z in (("z0", params.z0), ("z_d", params.z_d)):
        if name == params.derive:
            continue
        if not z_min - 1e-9 <= z <= z_max + 1e-9:
            raise UnreachableTarget(_out_of_reach(name, z, robot, reach))


def derived_within_reach(plan: HopPlan, robot: Robot) -> None:
    """Refuse a derived z_d below the CoM heights the legs reach (x = 0, trunk upright), as a given one is.

    The advice is the flight time whose lift-off speed puts the derived bottom at the lowest reachable height
    (:func:`core.plan.support.flight_time_for_bottom`), or a higher z0 when no flight time does (the bottom rises
    with z0 at a given T_f and δ₁).
    """
    p = plan.params
    reach = _reach(robot, 0.0)
    if p.derive != "z_d" or reach is None or plan.derived.z_d >= reach[0] - 1e-9:
        return
    t_max = flight_time_for_bottom(p.z0, reach[0], p.delta_1, p.g)
    if t_max is not None:
        advice = f"a T_f of at most {t_max:.3f} s (now {p.T_f:.3f} s) raises it there"
    else:
        advice = f"no T_f of at least {MIN_FLIGHT:g} s puts it there; raise z0 (now {p.z0:.4f} m)"
    raise UnreachableTarget(f"{_out_of_reach('the derived z_d', plan.derived.z_d, robot, reach)}; {advice}")


def _out_of_reach(name: str, z: float, robot: Robot, reach: tuple[float, float]) -> str:
    """The refusal of a height out of reach, e.g. "z0 = 0.4600 m is out of reach of compliant_biped: …"."""
    return (
        f"{name} = {z:.4f} m is out of reach of {robot.name}: its CoM reaches [{reach[0]:.4f}, {reach[1]:.4f}] m "
        "over the sole with the trunk upright"
    )
