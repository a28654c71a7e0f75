"""The paper's Fig. 8 on the simulated robot: one design at δ₁ and at other multiples of δ₁, each simulated.

Each point replaces the design's δ₁ by factor × δ₁ (everything else as given; the derived parameter, T_f by
default, follows), designs it with :func:`core.pipeline.design_hop` and simulates it. An infeasible point
keeps the planner's reason and the sweep goes on. The figures of Fig. 8 are the peak ankle spring
deflection and the peak elastic energy of the ankle spring (the paper's "stored elastic potential energy"
of the ankle, ½Kθ²), plus the energy of all springs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core.dynamics.sim_inputs import simulate_design
from core.pipeline import LIMITS_RATE_HZ, design_hop
from core.plan.params import HopParams
from core.refs.joint_refs import Method
from robot.errors import HopDesignerError, InvalidParameter

if TYPE_CHECKING:
    from core.dynamics.sim_summary import SimulationSummary
    from robot import Robot

__all__ = ["DEFAULT_FACTORS", "SweepPoint", "SweepResult", "resonance_sweep"]

#: δ/δ₁ of the sweep: 0.6 to 1.6 in steps of 0.1, and the paper's 1.25.
DEFAULT_FACTORS: tuple[float, ...] = (*(round(0.6 + 0.1 * i, 2) for i in range(11)), 1.25)


@dataclass(frozen=True)
class SweepPoint:
    """One design of the sweep.

    Attributes:
        factor: δ/δ₁ [-].
        delta: The design's δ [Hz].
        summary: The simulation's summary, or None when the design is infeasible.
        reason: Why the design is infeasible ("" when it is not).
        ankle_deflection: Peak |deflection| of the ankle springs [rad] (NaN when infeasible).
        ankle_energy: Peak elastic energy of one ankle spring [J] (NaN when infeasible).
        total_energy: Peak elastic energy of all springs [J] (NaN when infeasible).
        verdict: The design's verdict with its worst limit where it breaks one, e.g. "exceeds limits:
            l_hip_pitch speed 17.7 of 17.0 rad/s, 1.044× at t = 1.250 s" ("" when infeasible).
    """

    factor: float
    delta: float
    summary: SimulationSummary | None
    reason: str
    ankle_deflection: float
    ankle_energy: float
    total_energy: float
    verdict: str = ""


@dataclass(frozen=True)
class SweepResult:
    """All points, and the resonant / non-resonant ratios of Fig. 8 (NaN when either design is infeasible).

    ``zmp_x``: where every point's supports put their ZMP in the sole frame [m] (None: the sole's centre).
    """

    delta_1: float
    motor_kind: str
    points: tuple[SweepPoint, ...]
    zmp_x: float | None = None

    def point(self, factor: float) -> SweepPoint | None:
        """The point at ``factor`` (None if it is not in the sweep)."""
        return next((p for p in self.points if math.isclose(p.factor, factor, abs_tol=1e-9)), None)

    def ratio(self, attribute: str, factor: float = 1.25) -> float:
        """``attribute`` at δ₁ divided by ``attribute`` at ``factor`` × δ₁ (NaN when either is missing)."""
        at, off = self.point(1.0), self.point(factor)
        if at is None or off is None:
            return math.nan
        return float(getattr(at, attribute) / getattr(off, attribute))


def _ankles(robot: Robot) -> list[int]:
    names = [c.name for c in robot.compliant]
    return [names.index(leg.ankle_pitch) for leg in robot.legs if leg.ankle_pitch in names]


def resonance_sweep(
    params: HopParams,
    robot: Robot,
    factors: tuple[float, ...] = DEFAULT_FACTORS,
    motor_kind: str = "link",
    timestep: float = 0.0005,
    rate_hz: float = LIMITS_RATE_HZ,
    method: Method = "feedback",
    strict: bool = False,
    limits_rate_hz: float | None = None,
) -> SweepResult:
    """Design and simulate ``params`` with δ₁ replaced by each factor × δ₁.

    ``rate_hz``, ``method``, ``strict`` and ``limits_rate_hz`` are :func:`core.pipeline.design_hop`'s, for every
    point (with ``strict``, a point that exceeds a limit is infeasible, with the limit as its reason). Only δ₁
    changes: every point's ZMP sits where ``design_hop`` places it at the given δ₁ (:func:`_held_place`).

    Raises:
        InvalidParameter: δ₁ is derived (the sweep sets it), a factor is not positive, or the robot has no
            ankle spring.
    """
    if params.derive == "delta_1":
        raise InvalidParameter("the sweep sets δ₁: derive T_f or z_d instead (--set derive=T_f)")
    if any(not f > 0.0 for f in factors):
        raise InvalidParameter(f"every factor of δ₁ must be > 0, got {list(factors)}")
    ankles = _ankles(robot)
    if not ankles:
        raise InvalidParameter(f"robot {robot.name} has no ankle spring: no Fig. 8 to draw")
    stiffness = np.array([c.stiffness for c in robot.compliant])
    held = params.replace(zmp_x=_held_place(params, robot, rate_hz, method))
    points = []
    for factor in sorted(set(factors)):
        delta = factor * params.delta_1
        try:
            design = design_hop(
                held.replace(delta_1=delta), robot, rate_hz, method, strict, limits_rate_hz, place_zmp=False
            )
        except HopDesignerError as error:
            points.append(SweepPoint(factor, delta, None, str(error), math.nan, math.nan, math.nan))
            continue
        summary = simulate_design(design, robot, motor_kind, timestep=timestep).summary
        peak = np.array(summary.peak_deflection)
        points.append(
            SweepPoint(
                factor,
                delta,
                summary,
                "",
                float(np.max(peak[ankles])),
                float(np.max(0.5 * stiffness[ankles] * peak[ankles] ** 2)),
                summary.peak_energy,
                design.verdict if design.worst_limit is None else f"{design.verdict}: {design.worst_limit}",
            )
        )
    return SweepResult(params.delta_1, motor_kind, tuple(points), held.zmp_x)


def _held_place(params: HopParams, robot: Robot, rate_hz: float, method: Method) -> float | None:
    """The zmp_x of every point [m]: the given one, else where ``design_hop`` puts it at the given δ₁ (None: centre).

    The pipeline may place each δ₁'s ZMP elsewhere (:func:`core.pipeline.design_hop`); held, the comparison of
    Fig. 8 changes δ₁ alone.
    """
    if params.zmp_x is not None:
        return params.zmp_x
    try:
        design = design_hop(params, robot, rate_hz, method)
    except HopDesignerError:
        return None
    return design.params.zmp_x if design.zmp_chosen else None
