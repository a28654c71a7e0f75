"""Failures of the joint references: the condition number of M (24), unreachable targets, and the advice.

When the integration fails (M singular, or Newton not converging), :func:`failure` first asks whether
the plan wants a CoM height over the sole outside the robot's reachable range around the failing time
(an :class:`~robot.errors.UnreachableTarget` naming the parameter that causes it); only otherwise is it
a singular posture. Either message quotes the posture of the last sample that still followed the plan,
never one of a diverged integration.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from core.plan.samples import PHASES
from core.plan.support import flight_time_for_bottom, speed_ratio
from core.refs.integration import forward_kinematics
from robot.errors import InfeasibleHop, SingularPosture, UnreachableTarget

if TYPE_CHECKING:
    from core.plan.planner import HopPlan
    from core.plan.samples import PlanSamples
    from core.refs.sagittal import SagittalModel
    from robot import Robot

__all__ = [
    "DIVERGED",
    "SINGULAR_CONDITION",
    "SINGULAR_MARGIN",
    "ReachableHeights",
    "condition_numbers",
    "failure",
    "last_accurate",
    "singular_message",
    "unreachable_message",
]

FloatArray = NDArray[np.float64]
#: Condition number of the unit-consistent M above which the posture counts as singular [-].
SINGULAR_CONDITION = 1.0e3
#: Margin below the CoM height where M turned singular in the advised bound on z0 [m].
SINGULAR_MARGIN = 2e-3
#: How far inside the reach an advised swing height keeps the CoM [m] (the bound itself lands on the range's edge).
REACH_SLACK = 1e-3
#: CoM or sole distance from the plan above which an integrated sample counts as diverged [m].
DIVERGED = 1e-3


def condition_numbers(K: FloatArray, length: float) -> FloatArray:
    """Condition numbers (N,) of the paper's M (24) from the stacked K (N, 6, 6), in consistent units.

    M is the Schur complement of the sole rows of K: the momenta (P_x, P_z, L_y) of a leg motion with
    the sole held fixed. K comes from the unit-mass model (rows P/m, P/m, L_y/m); the last row is also
    divided by ``length`` [m], so that M maps [rad/s] to [m/s] and its condition number does not
    depend on the choice of units. Vectorised entry by entry over the samples: the eigenvalues of MᵀM
    in closed form (trigonometric solution of the symmetric 3×3 case), the smallest from det(M)².
    """
    k = K.reshape(-1, 36).T.copy()  # (36, N): entry (i, j) of every K in row 6i + j

    def e(i: int, j: int) -> FloatArray:
        return k[6 * i + j]

    # With the (PX, PZ, RY) root, J_b = [[1, 0, r_z], [0, 1, −r_x], [0, 0, 1]] (r: base to sole): its
    # inverse only subtracts the ω_y row, scaled, from the two velocity rows.
    solved = [
        [e(3 + r, 3 + c) - e(3 + r, 2) * e(5, 3 + c) if r < 2 else e(5, 3 + c) for c in range(3)] for r in range(3)
    ]
    M = [[e(i, 3 + c) - (e(i, 0) * solved[0][c] + e(i, 1) * solved[1][c] + e(i, 2) * solved[2][c]) for c in range(3)]
         for i in range(3)]  # fmt: skip
    M[2] = [m / length for m in M[2]]
    a = [[M[0][i] * M[0][j] + M[1][i] * M[1][j] + M[2][i] * M[2][j] for j in range(3)] for i in range(3)]  # MᵀM
    q = (a[0][0] + a[1][1] + a[2][2]) / 3.0
    d0, d1, d2 = a[0][0] - q, a[1][1] - q, a[2][2] - q
    a01, a02, a12 = a[0][1], a[0][2], a[1][2]
    p = np.sqrt(np.maximum(d0**2 + d1**2 + d2**2 + 2.0 * (a01**2 + a02**2 + a12**2), 0.0) / 6.0)
    det_shifted = d0 * (d1 * d2 - a12**2) - a01 * (a01 * d2 - a12 * a02) + a02 * (a01 * a12 - d1 * a02)
    det_m = (
        M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
        - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
        + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.clip(det_shifted / (2.0 * p**3), -1.0, 1.0)
        phi = np.where(p > 0.0, np.arccos(r) / 3.0, 0.0)
        largest = q + 2.0 * p * np.cos(phi)
        middle = 3.0 * q - largest - (q + 2.0 * p * np.cos(phi + 2.0 * math.pi / 3.0))
        cond = np.sqrt(largest * largest * middle / det_m**2)  # √(λ_max/λ_min), λ_min = det(M)²/(λ_max·λ_mid)
    return np.where(np.isfinite(cond), cond, np.inf)


def singular_message(
    plan: HopPlan, robot: Robot, sm: SagittalModel, s: PlanSamples, Q: FloatArray, peak: float, k: int, first: int
) -> str:
    """The SingularPosture message: where, the posture, and which parameter to change (with a bound).

    ``first`` is the first singular sample, ``k`` the straightest knee up to it. The CoM height over
    the sole at ``first`` (at most the straight leg's, :meth:`robot.Robot.reachable_com_z`) is where
    M became singular: when only the start-up or landing overshoot reaches it, the advice is a shorter
    t_startup/t_landing; else z0, lowered by how far the hops' highest CoM exceeds it, plus a margin.
    """
    ankle, knee, hip = np.degrees(sm.q_sag(Q[k]))
    phase = PHASES[int(s.phase[first])]
    p = plan.params
    heights = s.com_z - s.foot_z
    posture = "the knee is (nearly) straight" if abs(knee) < 5.0 else "the leg is near a singular posture"
    where = (
        f"the momentum matrix M (24) is singular near t = {s.t[first]:.3f} s ({phase}): condition number up to "
        f"{peak:.3g} (limit {SINGULAR_CONDITION:.0e}), ankle {ankle:.1f}°, knee {knee:.1f}°, hip {hip:.1f}° (CoM z = "
        f"{heights[k]:.4f} m above the sole); {posture}: "
    )
    ramps = (s.phase == PHASES.index("startup")) | (s.phase == PHASES.index("landing"))
    top = max(float(np.max(heights[~ramps], initial=p.z0)), p.z0)  # the hops' highest CoM above the soles
    z_straight = robot.reachable_com_z(float(s.com_x[first] - s.foot_x[first]), 0.0)[1]
    z_singular = min(float(heights[first]), z_straight)
    if phase in ("startup", "landing") and heights[first] > p.z0 and top < z_singular:
        duration = "t_startup" if phase == "startup" else "t_landing"
        return where + (
            f"the CoM overshoots z0 = {p.z0:.4f} m by {1000 * (heights[first] - p.z0):.1f} mm in the {phase} (the hops "
            f"stay below {top:.4f} m): a shorter {duration} (now {getattr(plan.derived, duration):.3f} s) avoids it"
        )
    bound = p.z0 - (top - z_singular) - SINGULAR_MARGIN
    apex = (  # T_f sets the apex where it is given; derived, it follows the lift-off speed of the stroke
        f"a smaller stroke z0 − z_d (z_d above {p.z_d:.4f} m: a slower lift-off)"
        if p.derive == "T_f"
        else f"a shorter T_f (now {p.T_f:.4f} s)"
    )
    return where + (
        f"lower z0 below ≈{bound:.4f} m (now {p.z0:.4f} m: M is singular at a CoM height of {z_singular:.4f} m over the "
        f"sole, the straight leg at {z_straight:.4f} m, the hops rise to {top:.4f} m; margin "
        f"{1000 * SINGULAR_MARGIN:.0f} mm), or lower the flight apex: {apex}"
    )


class ReachableHeights:
    """:meth:`robot.Robot.reachable_com_z` at trunk pitch 0 by the CoM x over the sole, cached per call site.

    One evaluation scans the knee (~15 ms); x is rounded to 1 mm, so a phase needs only a few.
    (inf, −inf) stands for an x where no posture within the joint limits exists.
    """

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._cache: dict[float, tuple[float, float]] = {}

    def __call__(self, com_x: float) -> tuple[float, float]:
        """(z_min, z_max) [m] of the CoM over the sole with the CoM ``com_x`` [m] ahead of it."""
        key = round(com_x, 3)
        if key not in self._cache:
            try:
                self._cache[key] = self._robot.reachable_com_z(key, 0.0)
            except UnreachableTarget:
                self._cache[key] = (math.inf, -math.inf)
        return self._cache[key]


def last_accurate(sm: SagittalModel, Q: FloatArray, X: FloatArray, end: int) -> int:
    """The last sample ≤ ``end`` before the first whose CoM or sole misses the plan by more than DIVERGED."""
    com, soles = np.empty((end + 1, 2)), np.empty((end + 1, 2, 2))
    forward_kinematics(sm, Q[: end + 1], com, soles, slice(None))
    error = np.maximum(np.abs(com - X[: end + 1, 0:2]).max(axis=1), np.abs(soles[:, 0] - X[: end + 1, 3:5]).max(axis=1))
    off = np.flatnonzero(~(error <= DIVERGED))  # NaN counts as diverged
    return max(int(off[0]) - 1, 0) if off.size else end


def posture_of(sm: SagittalModel, Q: FloatArray, k: int) -> str:
    """The posture 'ankle …°, knee …°, hip …°' of sample k."""
    ankle, knee, hip = np.degrees(sm.q_sag(Q[k]))
    return f"ankle {ankle:.1f}°, knee {knee:.1f}°, hip {hip:.1f}°"


def _raise_bottom(plan: HopPlan, rise: float) -> str:
    """Advice that lifts the CoM's bottom z_d by ``rise`` [m]: z_d itself, or where it is derived, a shorter T_f.

    The derived bottom rises as the lift-off speed falls (:func:`core.plan.support.flight_time_for_bottom`).
    """
    p, z_d = plan.params, float(plan.derived.z_d)
    if p.derive != "z_d":
        return f"raise z_d (now {z_d:.4f} m) by at least {1000 * rise:.1f} mm"
    t_max = flight_time_for_bottom(p.z0, z_d + rise, p.delta_1, p.g)
    if t_max is not None:
        return f"the derived z_d (now {z_d:.4f} m) must rise {1000 * rise:.1f} mm: a T_f of at most {t_max:.3f} s (now {p.T_f:.3f} s)"
    return f"the derived z_d (now {z_d:.4f} m) must rise {1000 * rise:.1f} mm, more than any T_f gives: raise z0 (now {p.z0:.4f} m)"


def _advice(plan: HopPlan, s: PlanSamples, run: slice, phase: str, extreme: float, low: float, high: float) -> str:
    """Which parameter to change so that the CoM stays within [low, high] over the sole (``extreme``: the run's worst)."""
    p = plan.params
    if low > high and p.v_m != 0.0:  # no height is reachable at the CoM's distance from the sole
        return _ahead_of_the_sole(plan, phase, extreme, low, high)
    if extreme < low and phase == "flight":
        ground = s.foot_z[max(run.start - 1, 0)]  # the foothold the soles lift off
        rise, room = s.foot_z[run] - ground, s.com_z[run] - ground - low  # the swing bump is ∝ swing_height
        lifted = rise > 0.0
        if plan.derived.swing_height > 0.0 and lifted.any():
            bound = max(float(np.min(room[lifted] / rise[lifted])) * plan.derived.swing_height - REACH_SLACK, 0.0)
            return f"lower swing_height (now {plan.derived.swing_height:.4f} m, the soles' rise in flight) to at most ≈{bound:.4f} m"
        return f"lower swing_height (now {plan.derived.swing_height:.4f} m, the soles' rise in flight)"
    z_d = float(plan.derived.z_d)  # the design's own z_d is not used where z_d is derived
    if extreme < low:
        return _raise_bottom(plan, low - extreme)
    heights = s.com_z - s.foot_z
    ramps = (s.phase == PHASES.index("startup")) | (s.phase == PHASES.index("landing"))
    top = max(float(np.max(heights[~ramps], initial=p.z0)), p.z0)  # the hops' highest CoM above the soles
    if phase in ("startup", "landing") and extreme > p.z0 and top < high - SINGULAR_MARGIN:
        duration = "t_startup" if phase == "startup" else "t_landing"
        return (
            f"the CoM overshoots z0 = {p.z0:.4f} m by {1000 * (extreme - p.z0):.1f} mm in the {phase} (the hops stay "
            f"below {top:.4f} m): a shorter {duration} (now {getattr(plan.derived, duration):.3f} s) avoids it"
        )
    bound = p.z0 - (extreme - high) - SINGULAR_MARGIN
    if bound > z_d + SINGULAR_MARGIN:  # not "raise swing_height": the pipeline raises a derived one itself
        return (
            f"lower z0 below ≈{bound:.4f} m (now {p.z0:.4f} m: the straight leg at {high:.4f} m, margin "
            f"{1000 * SINGULAR_MARGIN:.0f} mm)"
        )
    if phase == "support" and p.v_m != 0.0:
        return _ahead_of_the_sole(plan, phase, extreme, low, high)
    # z0 alone would have to go below z_d: the motion rises too far above its own bottom for these legs.
    return (
        f"the CoM rises {1000 * (extreme - high):.1f} mm beyond the straight leg at {high:.4f} m, more than z0 can "
        f"drop above z_d = {z_d:.4f} m: the hop is too high for this robot; lower its lift-off speed ("
        f"{_slower_lift_off(plan, z_d)})"
    )


def _slower_lift_off(plan: HopPlan, z_d: float) -> str:
    """What lowers the lift-off speed, by what the design derives (z_d: the design's bottom [m]).

    T_f derived: δ₁, down to where g/ω² reaches z_d (below it no bottom; near it the flight rises (z0 − z_d)²/(2·z_d)
    above z0, less than the stroke: δ₁ lowered that far always helps), or the stroke. z_d or δ₁ derived: the
    lift-off speed is g·T_f/2, so a shorter T_f.
    """
    p = plan.params
    if p.derive != "T_f":
        return f"a shorter T_f, now {p.T_f:.4f} s: the lift-off speed is g·T_f/2 with {p.derive} derived"
    floor = math.sqrt(p.g / z_d) / (2.0 * math.pi)
    return f"δ₁, now {p.delta_1:.4f} Hz, not below {floor:.4f} Hz where g/ω² reaches z_d, or the stroke z0 − z_d"


def _ahead_of_the_sole(plan: HopPlan, phase: str, extreme: float, low: float, high: float) -> str:
    """Advice where the CoM, carried along by the forward speed, leaves the legs' reach at its distance from the sole.

    The straight leg reaches lower the further the CoM is from the sole (and at some distance no height is
    reachable); no z0 above z_d brings it back, but a slower hop (v_m) travels less, and at t_mx = 0.5 the forward
    speed no longer grows from hop to hop.
    """
    p, d = plan.params, plan.derived
    ratio = speed_ratio(d.omega, d.T_s, d.t_mx_abs)
    advice = f"lower v_m (now {p.v_m:.4f} m/s)"
    if p.hops > 1 and abs(p.t_mx - 0.5) > 1e-12:
        advice += f" or bring t_mx closer to 0.5 (now {p.t_mx:.3f}: the forward speed changes ×{ratio:.3f} per hop)"
    if low > high:
        return (
            f"the CoM, carried away from the sole in {phase}, gets where no height is within the legs' reach: {advice}"
        )
    return (
        f"the CoM, carried away from the sole in {phase}, rises {1000 * (extreme - high):.1f} mm beyond the straight "
        f"leg there at {high:.4f} m, more than z0 can drop above z_d = {float(d.z_d):.4f} m: {advice}"
    )


def _worst_over_run(h: FloatArray, xs: FloatArray, reach: ReachableHeights, above: bool) -> tuple[float, float, float]:
    """(height, low, high) [m] of the run's sample furthest beyond its own reach (x varies along a run)."""
    bounds = np.array([reach(float(x)) for x in xs])
    excess = h - bounds[:, 1] if above else bounds[:, 0] - h
    i = int(np.argmax(excess))
    return float(h[i]), float(bounds[i, 0]), float(bounds[i, 1])


def unreachable_message(
    plan: HopPlan,
    robot: Robot,
    sm: SagittalModel,
    s: PlanSamples,
    Q: FloatArray,
    fail: int,
    good: int,
    reach: ReachableHeights,
) -> str | None:
    """The UnreachableTarget message when the plan leaves the reachable CoM heights around sample ``fail``.

    The phase run (maximal run of samples of one phase) of ``fail`` and its neighbours are checked, in
    time order, at their highest and lowest CoM over the sole; in the first run that leaves the range,
    the first sample out of it is named. ``good`` is the last sample that followed the plan; the
    posture quoted is that of the last one before the plan left the reach. None when every checked
    height is reachable.
    """
    n = len(s)
    starts = np.concatenate(([0], np.flatnonzero(s.phase[1:] != s.phase[:-1]) + 1))
    ends = np.append(starts[1:], n)
    heights, xs = s.com_z - s.foot_z, s.com_x - s.foot_x
    r = int(np.searchsorted(starts, fail, side="right")) - 1
    for j in range(max(r - 1, 0), min(r + 2, len(starts))):
        run = slice(int(starts[j]), int(ends[j]))
        h = heights[run]
        for extreme in (int(np.argmax(h)), int(np.argmin(h))):
            low, high = reach(float(xs[run][extreme]))
            above = h[extreme] > high
            if not (above or h[extreme] < low):
                continue
            out = np.flatnonzero(h > high if above else h < low)
            for i in out[out <= extreme]:  # the first sample out of its own reach (x varies a little in a run)
                low, high = reach(float(xs[run][i]))
                if h[i] > high or h[i] < low:
                    break
            k = run.start + int(i)
            last = max(min(good, k - 1), 0)
            phase = PHASES[int(s.phase[k])]
            span = f"[{low:.4f}, {high:.4f}] m" if low <= high else "none"
            furthest = "up to" if above else "down to"
            return (
                f"the plan asks for a CoM height over the sole of {heights[k]:.4f} m at t = {s.t[k]:.3f} s ({phase}; "
                f"{furthest} {h[extreme]:.4f} m at t = {s.t[run][extreme]:.3f} s), outside {robot.name}'s reachable "
                f"range {span} within its joint limits; the joint references fail from t = {s.t[fail]:.3f} s (last "
                f"good posture at t = {s.t[last]:.3f} s: {posture_of(sm, Q, last)}): "
                + _advice(plan, s, run, phase, *_worst_over_run(h, xs[run], reach, above))
            )
    return None


def failure(
    plan: HopPlan,
    robot: Robot,
    sm: SagittalModel,
    s: PlanSamples,
    Q: FloatArray,
    X: FloatArray,
    first: int,
    peak: float | None,
    reason: str = "",
) -> UnreachableTarget | SingularPosture | InfeasibleHop:
    """The error of a failed integration at sample ``first``.

    M is singular there (condition number up to ``peak``), or, with ``peak`` None, Newton did not
    converge (InfeasibleHop with ``reason``).
    UnreachableTarget when the plan asks for an unreachable CoM height over the sole around the failure
    (checked first: it is the cause, the singularity or Newton's failure only its symptom); else
    SingularPosture (singular) or InfeasibleHop with ``reason``. The posture quoted is that of the last
    sample that still followed the plan.
    """
    good = last_accurate(sm, Q, X, first)
    fail = min(first, good + 1)
    message = unreachable_message(plan, robot, sm, s, Q, fail, good, ReachableHeights(robot))
    if message is not None:
        return UnreachableTarget(message)
    if peak is None:
        return InfeasibleHop(reason)
    # Past the singularity the posture folds over: report the straightest knee up to there.
    knee = sm.q_sag(Q[: good + 1])[:, 1]
    k = int(np.argmin(np.abs(np.sin(knee))))
    return SingularPosture(singular_message(plan, robot, sm, s, Q, peak, k, fail))
