"""A census of ordinary designs on a robot: how many plan, produce references, and come out clean.

The grid (issue 10) on the default robot: δ₁ 0.845-1.12 Hz, z₀ 0.34-0.42 m, z_d 2-8 cm below z₀, v_m
0-0.08 m/s, 3 hops, T_f derived, x0 derived (hop 1's ZMP where the later hops', as the presets have it); on
another robot the heights and strokes scale with its straight-leg CoM height (relative to the default robot's
0.436 m), speeds with its square root and δ₁ with its inverse square root (a pendulum's scaling). The bound for "clean": designs whose legs, with the trunk held upright along the
planned CoM in support, keep the ankle, knee and hip within their speed limits
(:func:`core.refs.angular_momentum.upright_support_speeds`), computed from the robot's own limits. A second,
physical bound: the designs for which the L_y program finds a profile that keeps the trunk within its bounds
with the ZMP in the sole and the joints within their speed limits (the upright-support bound ignores that the
trunk must turn where L_y is continuous at lift-off and constant in flight).

A design counts as planned where the planner plans it and its z₀ and z_d lie within the CoM heights the robot's
legs reach (the pipeline checks that before it plans): the scaled grid's deepest strokes go below the crouch of a
robot whose reach is narrower than the default's (G1: 45 designs).
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from core.pipeline import LIMITS_RATE_HZ, design_hop
from core.plan.params import HopParams
from core.plan.planner import plan_hop
from core.plan.robot_presets import for_robot
from core.reach import heights_within_reach
from core.refs.angular_momentum import sagittal_speed_limits, upright_support_speeds, upright_within_limits
from robot import load
from robot.errors import HopDesignerError

if TYPE_CHECKING:
    from core.plan.hop_plan import HopPlan
    from robot import Robot

__all__ = [
    "BOUND_RATE_HZ",
    "DEFAULT_GRID",
    "REFERENCE_HEIGHT",
    "SCREEN_BAND",
    "SCREEN_RATE_HZ",
    "Census",
    "CensusRow",
    "census",
    "grid_for",
    "upright_bound",
]

#: Rate [Hz] of the upright pass that decides the bound: the export's default, since the knee's speed peaks
#: sharply near a lift-off (at 100 Hz six designs looked 0.2-0.6 rad/s slower than at 1 kHz, and within the limit).
BOUND_RATE_HZ = LIMITS_RATE_HZ
#: The bound's screen: the upright pass at SCREEN_RATE_HZ [Hz] first; a design whose fastest joint there, as a
#: share of its limit [-], lies inside SCREEN_BAND is decided at :data:`BOUND_RATE_HZ`, one below it is within
#: the limits and one above beyond them. Over the three census robots' grids (522 planned designs) the 1 kHz
#: share was 0.991-1.133 × the 200 Hz one: below 0.8 it stays under 0.91, above 1.03 over 1.02.
SCREEN_RATE_HZ = 200.0
SCREEN_BAND = (0.8, 1.03)

#: The default robot's straight-leg CoM height [m], the grid's reference.
REFERENCE_HEIGHT = 0.436
#: The grid on the default robot: δ₁ [Hz], z₀ [m], z₀ − z_d [m], v_m [m/s] (4 × 5 × 4 × 3 = 240 designs).
DEFAULT_GRID: tuple[tuple[float, ...], ...] = (
    (0.845, 0.937, 1.028, 1.12),
    (0.34, 0.36, 0.38, 0.40, 0.42),
    (0.02, 0.04, 0.06, 0.08),
    (0.0, 0.04, 0.08),
)


@dataclass(frozen=True)
class CensusRow:
    """One design of the census: its parameters and what became of it.

    Attributes:
        params: The design (the robot's mass and sole).
        outcome: "unplanned", "refused", "exceeds limits", "feasible with warnings" or "feasible".
        reason: The first line of the refusal or the worst limit (empty when feasible).
        within_bound: Whether the upright-trunk support speeds stay within the limits (None when unplanned).
        physics_bound: Whether the designed L_y's program keeps the trunk within its bounds and the joints within
            their speed limits (:attr:`core.refs.angular_momentum.AngularMomentumDesign.within_bounds`; None
            when the design is refused or unplanned).
        swing: Which of :data:`core.plan.ramps.SWINGS` the design's flights use (:attr:`core.pipeline.Design.swing`;
            None when the design is refused or unplanned).
    """

    params: HopParams
    outcome: str
    reason: str
    within_bound: bool | None
    physics_bound: bool | None = None
    swing: int | None = None


@dataclass(frozen=True)
class Census:
    """The census of one robot.

    Attributes:
        robot: The robot's name.
        rows: One per design.
        reasons: Refusal reasons, by their kind (the exception's name and the message's first words), counted.
    """

    robot: str
    rows: tuple[CensusRow, ...]
    reasons: Counter[str] = field(default_factory=Counter)

    def count(
        self,
        outcome: str | None = None,
        *,
        forward: bool | None = None,
        bound: bool | None = None,
        physics: bool | None = None,
    ) -> int:
        """How many rows have ``outcome`` (None: any planned one), optionally forward only and within the bounds."""
        n = 0
        for r in self.rows:
            if outcome is None and r.outcome == "unplanned":
                continue
            if outcome is not None and r.outcome != outcome:
                continue
            if forward is not None and (r.params.v_m > 0.0) != forward:
                continue
            if bound is not None and r.within_bound is not bound:
                continue
            if physics is not None and r.physics_bound is not physics:
                continue
            n += 1
        return n


def grid_for(robot: Robot, grid: tuple[tuple[float, ...], ...] = DEFAULT_GRID, hops: int = 3) -> list[HopParams]:
    """The grid's designs scaled to ``robot``'s straight-leg CoM height (module docstring)."""
    scale = robot.reachable_com_z(0.0, 0.0)[1] / REFERENCE_HEIGHT
    out = []
    for delta_1, z0, stroke, v_m in itertools.product(*grid):
        params = HopParams(
            z0=round(z0 * scale, 4),
            z_d=round((z0 - stroke) * scale, 4),
            v_m=round(v_m * math.sqrt(scale), 4),
            delta_1=round(delta_1 / math.sqrt(scale), 4),
            hops=hops,
            x0=None,  # derived: hop 1's ZMP where the later hops', as the presets have it
        )
        out.append(for_robot(params, robot))
    return out


def upright_bound(plan: HopPlan, robot: Robot) -> bool:
    """Whether the plan lies within the census's bound (the upright trunk's support speeds within the limits).

    :func:`core.refs.angular_momentum.upright_within_limits` at :data:`BOUND_RATE_HZ`, screened at
    :data:`SCREEN_RATE_HZ` (:data:`SCREEN_BAND`).
    """
    share = float(np.max(upright_support_speeds(plan, robot, SCREEN_RATE_HZ) / sagittal_speed_limits(robot)))
    if share < SCREEN_BAND[0] or share > SCREEN_BAND[1]:
        return share < SCREEN_BAND[0]
    return upright_within_limits(plan, robot, BOUND_RATE_HZ)


def _bound(plan: HopPlan, robot: Robot) -> bool | None:
    try:
        return upright_bound(plan, robot)
    except HopDesignerError:
        return None


def _row(params: HopParams, robot: Robot, rate_hz: float) -> tuple[CensusRow, str | None]:
    """One design through the pipeline: its row, and its refusal's kind (None when it was not refused)."""
    try:
        heights_within_reach(params, robot)  # the pipeline's first condition on this robot, before the plan's
        plan = plan_hop(params)
    except HopDesignerError as error:
        return CensusRow(params, "unplanned", str(error), None), None
    bound = _bound(plan, robot)
    try:
        design = design_hop(params, robot, rate_hz)
    except HopDesignerError as error:
        kind = f"{type(error).__name__}: {' '.join(str(error).split()[:6])}"
        return CensusRow(params, "refused", str(error), bound), kind
    reason = str(design.worst_limit) if design.worst_limit is not None else "; ".join(design.warnings[:1])
    am = design.angular_momentum
    physics = None if am is None else am.within_bounds
    return CensusRow(params, design.verdict, reason, bound, physics, design.swing), None


def _fingerprint(robot: Robot) -> tuple[Any, ...]:
    """What a census reads of a robot: a worker's robot, loaded from the same description, must match it."""
    arrays = (robot.lower, robot.upper, robot.velocity_limit, robot.effort_limit, robot.q_nominal)
    springs = tuple((c.name, float(c.stiffness), float(c.max_deflection)) for c in robot.compliant)
    return (
        robot.name,
        round(float(robot.total_mass), 9),
        tuple(robot.joint_names),
        tuple(tuple(np.round(np.asarray(a, dtype=float), 9)) for a in arrays),
        springs,
        tuple(robot.sole_x),
        tuple(robot.sole_y),
    )


_WORKER: dict[str, Any] = {}


def _start_worker(description: str, fingerprint: tuple[Any, ...]) -> None:
    robot = load(description)
    if _fingerprint(robot) != fingerprint:
        raise ValueError(f"the robot loaded from {description} is not the one given to the census")
    _WORKER["robot"] = robot


def _worker_rows(jobs: list[tuple[HopParams, float]]) -> list[tuple[CensusRow, str | None]]:
    return [_row(params, _WORKER["robot"], rate_hz) for params, rate_hz in jobs]


#: Designs per task shared with the workers [-].
CHUNK = 4


def _shared(robot: Robot, jobs: list[tuple[HopParams, float]], workers: int) -> list[tuple[CensusRow, str | None]]:
    """The rows of ``jobs`` from ``workers`` − 1 other processes and this one.

    This one takes the tasks no worker has begun, from the end of the queue: it has the robot and the imports
    already, where a worker spends about 2 s starting.
    """
    initargs = (str(robot.description_path), _fingerprint(robot))
    chunks = [jobs[i : i + CHUNK] for i in range(0, len(jobs), CHUNK)]
    context = multiprocessing.get_context("forkserver")
    done: dict[int, list[tuple[CensusRow, str | None]]] = {}
    with ProcessPoolExecutor(workers - 1, mp_context=context, initializer=_start_worker, initargs=initargs) as pool:
        futures = [pool.submit(_worker_rows, chunk) for chunk in chunks]
        for i in reversed(range(len(chunks))):
            if futures[i].cancel():  # not begun by a worker: this process does it
                done[i] = [_row(params, robot, rate_hz) for params, rate_hz in chunks[i]]
        return [row for i, future in enumerate(futures) for row in (done[i] if i in done else future.result())]


def census(robot: Robot, designs: list[HopParams], rate_hz: float = 200.0, workers: int = 1) -> Census:
    """Run every design through the pipeline at ``rate_hz`` [Hz] and sort the outcomes.

    Args:
        robot: The robot.
        designs: The designs, in the order of the rows.
        rate_hz: The rate of the references [Hz].
        workers: Processes that share the designs, this one included (each other loads the robot from its
            description; a robot changed in memory is refused); 1: in this process. The other processes start
            by the ``forkserver`` method, so a script that asks for more than one runs its census under
            ``if __name__ == "__main__":``.

    Raises:
        ValueError: With ``workers`` > 1, when ``robot`` is not what its description file loads.
    """
    if workers > 1 and len(designs) > 1:
        if _fingerprint(load(str(robot.description_path))) != _fingerprint(robot):
            raise ValueError(
                f"census with {workers} workers: the robot differs from what {robot.description_path} loads (changed "
                "in memory?); run it with workers=1"
            )
        results = _shared(robot, [(p, rate_hz) for p in designs], workers)
    else:
        results = [_row(params, robot, rate_hz) for params in designs]
    reasons = Counter(kind for _, kind in results if kind is not None)
    return Census(robot.name, tuple(row for row, _ in results), reasons)
