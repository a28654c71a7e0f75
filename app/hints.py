"""What the app tells a user about where to move: the nearest feasible value and the feasibility map's grid.

"Feasible" in both is what the app itself accepts: the planner, and z₀ / z_d within the robot's reachable
CoM heights at x0 (``robot.reachable_com_z``). The nearest value is also confirmed with the full pipeline at
the preview rate, joint limits included (no "exceeds limits"); the map's cells are not (joint limits are not
part of the map).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.symbols import SYMBOLS, UNITS
from core import HopDesignerError, HopParams, plan_hop
from core.pipeline import design_hop
from core.plan.feasibility import feasibility_grid, nearest_feasible, step_decimals, within_reach

__all__ = ["HINT_CONFIRMS", "feasibility_map", "nearest_hint", "planner_hint", "reach_of"]

#: Scan points confirmed with the pipeline at most in one nearest-value search: with the joint limits part of
#: feasibility the values nearest an infeasible one often fail the pipeline (each ~0.2 s at the preview rate);
#: a count, not a time budget, so that the answer does not depend on the machine's load.
HINT_CONFIRMS = 12


def reach_of(robot: Any, params: HopParams) -> tuple[float, float] | None:
    """The robot's reachable CoM heights (z_min, z_max) [m] at the design's x0; None when there are none."""
    try:
        lo, hi = (float(z) for z in robot.reachable_com_z(com_x=params.x0))
    except HopDesignerError:
        return None
    return lo, hi


def nearest_hint(params: HopParams, key: str, low: float, high: float, step: float, robot: Any, rate_hz: float) -> str:
    """The nearest feasible value of ``key`` in the slider's [low, high] with the others kept, as a status line.

    The value is on the slider's ``step`` lattice, inside the feasible side, within the robot's reach, and
    confirmed with :func:`core.pipeline.design_hop` at ``rate_hz``; empty when there is none in the range.
    """
    reach = reach_of(robot, params)

    def check(candidate: HopParams) -> bool:
        if reach is None or not within_reach(candidate, reach):
            return False
        try:  # the CoM over the soles (flight apex included) within the straight leg: cheap, before the pipeline
            s = plan_hop(candidate).sample(100.0)
        except HopDesignerError:
            return False
        return float(np.max(s.com_z - s.foot_z)) <= reach[1]

    def confirm(candidate: HopParams) -> bool:
        try:
            return design_hop(candidate, robot, rate_hz).worst_limit is None  # joint limits included
        except HopDesignerError:
            return False

    value = nearest_feasible(
        params, key, low, high, step=step, check=check, confirm=confirm, max_confirms=HINT_CONFIRMS, budget_s=math.inf
    )
    if value is None:
        return ""
    return f"{SYMBOLS[key]} = {value:.{step_decimals(step)}f} {UNITS[key]}".strip()


#: Bounds the planner's messages state, e.g. "δ₁ must be at most 0.910 Hz" or "z_d above 0.348 m".
_BOUND = re.compile(
    r"(?P<sym>δ₁|delta_1|z_d|z0|z₀|T_f|v_m|t_mx)\s*(?:=\s*[-0-9.e]+\s*\w*\s*)?[^.;:]*?"
    r"(?P<rel>at most|at least|below|above|≤|≥|<|>)\s*(?P<val>-?[0-9]+\.?[0-9]*)\s*(?P<unit>Hz|m/s|m|s)?"
)


def planner_hint(message: str) -> str:
    """The bound the planner's error ``message`` states, as a "Nearest feasible" line; empty when none."""
    hints = []
    for match in _BOUND.finditer(message):
        sym = SYMBOLS.get(match["sym"], match["sym"])
        rel = {"at most": "≤", "below": "<", "at least": "≥", "above": ">"}.get(match["rel"], match["rel"])
        hints.append(f"{sym} {rel} {match['val']} {match['unit'] or ''}".strip())
    return " or ".join(hints)


def feasibility_map(
    params: HopParams,
    z_range: tuple[float, float],
    size: int,
    cancelled: Callable[[], bool],
    reach: tuple[float, float] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """The (z₀, z_d) grid over ``z_range`` [m] (size × size) and which pairs plan within ``reach`` [m].

    Returns None once ``cancelled()``.
    """
    z = np.linspace(z_range[0], z_range[1], size)
    rows = []
    for value in z:
        if cancelled():
            return None  # a newer change is waiting: the map would be stale at once
        rows.append(feasibility_grid(params, [float(value)], [float(v) for v in z], reach))
    return z, np.concatenate(rows, axis=0)
