"""The planner's checks of a built motion: the ZMP on the sole, the ramps' ground force, a designated L_y's physics.

Every support's constant ZMP lies on the sole; the start-up's and the landing's ZMP and ground force are checked on
a dense grid; a designated L_y is 0 at rest and constant in flight.

:func:`check_plan` returns the warnings (a ZMP within the margin of an edge, a t_mx that changes the speed per
hop) and raises :class:`robot.errors.InfeasibleHop` with the numbers of the first condition that fails; a ramp's
failure is a :class:`RampFailure`, which names the duration whose advice :func:`core.plan.planner.plan_hop` tries.
"""

from __future__ import annotations

import numpy as np

from core.plan.hop_plan import HopSummary
from core.plan.params import HopParams
from core.plan.phases import FLIGHT, LANDING, REST, STARTUP
from core.plan.ramps import LOAD_SHARE
from core.plan.samples import angular_momentum_profile
from core.plan.support import VerticalDesign, speed_ratio
from core.plan.trajectory import PiecewiseTrajectory
from robot.errors import InfeasibleHop

__all__ = ["RampFailure", "check_angular_momentum", "check_plan", "check_zmp_inside"]

#: Points of the dense grid on which each ramp segment is checked [-].
_CHECK_POINTS = 400


def check_zmp_inside(kind: str, X: float, foot: float, p: HopParams, hop: int) -> None:
    """Refuse a support's constant ZMP ``X`` [m, world] outside the sole on ``foot`` [m]; ``kind`` "hop" or "landing"."""
    back, front = p.sole_x
    if not back <= X - foot <= front:
        edge = back if X - foot < back else front
        raise InfeasibleHop(
            f"X_zmp = {X - foot:.3f} m of {kind} {hop} lies outside the support polygon "
            f"[{back:.3f}, {front:.3f}] m by {abs(X - foot - edge):.3f} m"
        )


def check_plan(
    trajectory: PiecewiseTrajectory, summaries: list[HopSummary], p: HopParams, vd: VerticalDesign, t_mx: float
) -> tuple[str, ...]:
    """Check every support ZMP, the start-up and landing quintics and L_y; return the warnings."""
    warnings: list[str] = []
    for s in summaries:
        try:
            check_zmp_inside("landing" if s.kind == "landing" else "hop", s.X_zmp, s.foot_x, p, s.index)
        except InfeasibleHop as error:
            ratio = speed_ratio(vd.omega, vd.T_s, t_mx)
            why = f"{error}: the touch-down speed is {s.xdot0:.3f} m/s (×{ratio:.3f} per hop at t_mx = {p.t_mx:.3f})"
            raise InfeasibleHop(f"{why}; lower v_m or bring t_mx closer to 0.5") from None
        margin = min(s.X_zmp_in_sole - p.sole_x[0], p.sole_x[1] - s.X_zmp_in_sole)
        if margin < p.zmp_margin - 1e-12:  # a zmp_x at the margin's edge is inside, whatever the rounding
            warnings.append(f"ZMP margin of {s.kind} {s.index} is {margin:.3f} m, below {p.zmp_margin:.3f} m")
    _check_quintics(trajectory, summaries, p, warnings)
    check_angular_momentum(trajectory, p.L_y)
    if abs(p.t_mx - 0.5) > 1e-12 and p.hops > 1 and summaries[0].xdot0 != 0.0:
        ratio = speed_ratio(vd.omega, vd.T_s, t_mx)
        warnings.append(f"t_mx = {p.t_mx:.3f} ≠ 0.5: the forward speed changes by ×{ratio:.3f} per hop")
    return tuple(warnings)


class RampFailure(InfeasibleHop):
    """A start-up or landing check failed; :func:`core.plan.planner.plan_hop` adds the advice that it has verified.

    Attributes:
        duration: "t_startup" or "t_landing".
        zmp: Whether the ZMP left the sole (else the feet left the ground).
    """

    def __init__(self, message: str, duration: str, zmp: bool = False) -> None:
        super().__init__(message)
        self.duration = duration
        self.zmp = zmp


def _check_quintics(
    trajectory: PiecewiseTrajectory, summaries: list[HopSummary], p: HopParams, warnings: list[str]
) -> None:
    """Check the ZMP and the contact force on a dense grid of every start-up and landing quintic."""
    ramp_segments = [s for s in trajectory.segments if s.phase in (STARTUP, LANDING) and s.coeffs[1, 8] == 0.0]
    margins: dict[str, float] = {}
    loads: dict[str, tuple[float, float]] = {}
    for seg in ramp_segments:  # the landing's support-dynamics part is a hop's
        name = "start-up" if seg.phase == STARTUP else "landing"
        duration = "t_startup" if seg.phase == STARTUP else "t_landing"
        length = sum(s.t_end - s.t_start for s in ramp_segments if s.phase == seg.phase)
        tt = np.linspace(seg.t_start, seg.t_end, _CHECK_POINTS)
        pos, _, acc, _ = trajectory.evaluate(tt)
        load = acc[:, 1] + p.g
        if np.min(load) <= 0.0:
            i = int(np.argmin(load))
            raise RampFailure(
                f"the feet leave the ground in the {name} at t = {tt[i]:.3f} s (z'' = {acc[i, 1]:.2f} m/s² "
                f"≤ −g) with {duration} = {length:.3f} s",
                duration,
            )
        i = int(np.argmin(load))
        if name not in loads or load[i] < loads[name][0]:
            loads[name] = (float(load[i]), float(tt[i]))
        zmp_rel = pos[:, 0] - acc[:, 0] * pos[:, 1] / load - pos[:, 2]
        back, front = p.sole_x
        worst = int(np.argmax(np.maximum(back - zmp_rel, zmp_rel - front)))
        if not back <= zmp_rel[worst] <= front:
            raise RampFailure(
                f"the ZMP leaves the support polygon [{back:.3f}, {front:.3f}] m in the {name}: "
                f"{zmp_rel[worst]:.3f} m at t = {tt[worst]:.3f} s with {duration} = {length:.3f} s",
                duration,
                zmp=True,
            )
        margin = float(np.min(np.minimum(zmp_rel - back, front - zmp_rel)))
        margins[name] = min(margin, margins.get(name, margin))
    for name, margin in margins.items():
        if margin < p.zmp_margin:
            warnings.append(f"ZMP margin in the {name} is {margin:.3f} m, below {p.zmp_margin:.3f} m")
    for name, (least, t) in loads.items():  # only a given duration's quintic can leave less (core.plan.ramps)
        if least < LOAD_SHARE * p.g:
            duration = "t_startup" if name == "start-up" else "t_landing"
            warnings.append(
                f"the feet carry {100.0 * least / p.g:.0f} % of the weight at t = {t:.3f} s in the {name}, below "
                f"{100.0 * LOAD_SHARE:.0f} %: a small error moves the ZMP far; unset {duration} to derive a "
                "ramp that keeps half"
            )


def check_angular_momentum(trajectory: PiecewiseTrajectory, knots: tuple[tuple[float, float], ...]) -> None:
    """Refuse a designated L_y that is not 0 at rest or that changes in flight (no external moment there)."""
    if not knots:
        return
    times = np.array([k[0] for k in knots])
    checked = [seg for seg in trajectory.segments if seg.phase in (REST, FLIGHT)]
    grids = []
    for seg in checked:
        inside = times[(times >= seg.t_start) & (times <= seg.t_end)]
        grids.append(np.unique(np.concatenate([np.linspace(seg.t_start, seg.t_end, 50), inside])))
    if not grids:
        return
    L_all, dot_all = angular_momentum_profile(knots, np.concatenate(grids))  # one evaluation for all segments
    ends = np.cumsum([g.size for g in grids])
    for seg, tt, L_y, L_y_dot in zip(
        checked, grids, np.split(L_all, ends[:-1]), np.split(dot_all, ends[:-1]), strict=True
    ):
        if seg.phase == REST and np.any(L_y != 0.0):
            i = int(np.argmax(np.abs(L_y)))
            raise InfeasibleHop(
                f"L_y = {L_y[i]:.4g} kg·m²/s at t = {tt[i]:.3f} s, while the robot stands still: the designated "
                "angular momentum must be 0 at rest"
            )
        if seg.phase == FLIGHT and np.any(L_y_dot[:-1] != 0.0):
            i = int(np.argmax(np.abs(L_y_dot[:-1])))
            raise InfeasibleHop(
                f"L_y changes at {L_y_dot[i]:.4g} N·m at t = {tt[i]:.3f} s in flight {seg.hop}: nothing applies a "
                "moment in flight, so the designated L_y must be constant there"
            )
