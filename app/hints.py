"""What the app tells a user about where to move: the fixes (one parameter each) and the feasibility map's grid.

"Feasible" in both is what the app itself accepts: the planner, and z₀ / z_d within the robot's reachable
CoM heights at x0 (``robot.reachable_com_z``). A fix is also confirmed with the full pipeline at the preview and
the full rate, joint limits included (:func:`find_fixes`); the map's cells are not (joint limits are not part of
the map). Both keep what they computed (:class:`MapCache`, ``find_fixes``'s ``known``): a user who goes back and
forth, or moves z₀ and z_d across the map, waits for nothing twice.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from collections import OrderedDict
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.fix import Fix
from app.specs import SliderSpec
from core import HopDesignerError, HopParams
from core.export import render_design
from core.pipeline import Design, design_hop
from core.plan.feasibility import nearest_feasible, plan_cell, step_decimals, within_reach
from core.plan.planner import HopPlan

__all__ = [
    "HINT_CONFIRMS",
    "MAPS_KEPT",
    "OUTCOMES_KEPT",
    "MapCache",
    "exportable_judge",
    "feasibility_map",
    "find_fixes",
    "fixes_of_changes",
    "reach_of",
]

#: Scan points confirmed with the pipeline at most in one nearest-value search: with the joint limits part of
#: feasibility the values nearest an infeasible one often fail the pipeline (each ~0.2 s at the preview rate);
#: a count, not a time budget, so that the answer does not depend on the machine's load.
HINT_CONFIRMS = 12


def reach_of(robot: Any, params: HopParams) -> tuple[float, float] | None:
    """The robot's reachable CoM heights (z_min, z_max) [m] at the design's x0; None when there are none."""
    try:
        lo, hi = (float(z) for z in robot.reachable_com_z(com_x=params.stance_x))
    except HopDesignerError:
        return None
    return lo, hi


#: Bounds the planner's messages state, e.g. "δ₁ must be at most 0.910 Hz" or "z_d above 0.348 m".
_BOUND = re.compile(
    r"(?P<sym>δ₁|delta_1|z_d|z0|z₀|T_f|v_m|t_mx)\s*(?:=\s*[-0-9.e]+\s*\w*\s*)?[^.;:]*?"
    r"(?P<rel>at most|at least|below|above|≤|≥|<|>)\s*(?P<val>-?[0-9]+\.?[0-9]*)\s*(?P<unit>Hz|m/s|m|s)?"
)


def feasibility_map(
    params: HopParams,
    z_range: tuple[float, float],
    size: int,
    cancelled: Callable[[], bool],
    reach: tuple[float, float] | None = None,
    within_limits: Callable[[HopPlan], bool] | None = None,
) -> MapGrid | None:
    """The (z₀, z_d) grid over ``z_range`` [m] (size × size), which pairs plan, which pass ``within_limits`` too.

    A pair plans when the planner accepts it within ``reach`` [m] (:func:`core.plan.feasibility.plan_cell`, as
    :func:`core.plan.feasibility.feasibility_grid`); ``within_limits`` (None: no check) is then asked of each
    planned pair's plan. Returns None once ``cancelled()``.
    """
    z = np.linspace(z_range[0], z_range[1], size)
    grid = np.zeros((size, size), dtype=bool)
    within = np.zeros((size, size), dtype=bool)
    for i, z0 in enumerate(z):
        if cancelled():
            return None  # a newer change is waiting: the map would be stale at once
        for j, z_d in enumerate(z):
            plan = plan_cell(params, float(z0), float(z_d), reach)
            grid[i, j] = plan is not None
            within[i, j] = plan is not None and (within_limits is None or within_limits(plan))
    return z, grid, within


MapGrid = tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]
#: Maps a :class:`MapCache` keeps [-]: a few designs to go back and forth between.
MAPS_KEPT = 8
#: Candidates' outcomes :func:`find_fixes` keeps in its ``known`` [-] (a search designs some tens).
OUTCOMES_KEPT = 1024


class MapCache:
    """The last :data:`MAPS_KEPT` feasibility maps of one robot and one limit check, by what they depend on.

    A map is over (z₀, z_d): a change of z₀ or z_d alone, the moves a map is read for, draws the same map
    again, and going back to an earlier design redraws its map, without the planner's 196 calls.
    """

    def __init__(self, within_limits: Callable[[HopPlan], bool] | None = None) -> None:
        self._within_limits = within_limits
        self._maps: OrderedDict[tuple[Any, ...], MapGrid] = OrderedDict()

    def __len__(self) -> int:
        return len(self._maps)

    def get(
        self,
        params: HopParams,
        z_range: tuple[float, float],
        size: int,
        cancelled: Callable[[], bool],
        reach: tuple[float, float] | None = None,
    ) -> MapGrid | None:
        """:func:`feasibility_map` of these arguments, from the cache when it holds it (arrays read-only)."""
        axes = {"z0", "z_d"}  # every cell sets its own
        key = (
            tuple(getattr(params, f.name) for f in dataclasses.fields(params) if f.name not in axes),
            tuple(z_range),
            size,
            reach,
        )
        if key in self._maps:
            self._maps.move_to_end(key)
            return self._maps[key]
        grid = feasibility_map(params, z_range, size, cancelled, reach, self._within_limits)
        if grid is None:
            return None
        for array in grid:
            array.setflags(write=False)
        self._maps[key] = grid
        while len(self._maps) > MAPS_KEPT:
            self._maps.popitem(last=False)
        return grid


_KEY_OF_SYMBOL = {"δ₁": "delta_1", "delta_1": "delta_1", "z_d": "z_d", "z0": "z0", "z₀": "z0", "T_f": "T_f"}
_KEY_OF_SYMBOL.update({"v_m": "v_m", "t_mx": "t_mx"})


def _bounds(message: str) -> list[tuple[str, float, bool]]:
    """(key, bound, the value must be above it) for each bound the planner's ``message`` states."""
    found = []
    for match in _BOUND.finditer(message):
        key = _KEY_OF_SYMBOL.get(match["sym"])
        if key is not None:
            found.append((key, float(match["val"]), match["rel"] in ("at least", "above", "≥", ">")))
    return found


#: Steps past a stated bound that a fix tries, in order [-].
_FURTHER = (0, 1, 2, 3, 5, 8, 13, 21)


def find_fixes(
    params: HopParams,
    key: str,
    message: str,
    specs: Mapping[str, SliderSpec],
    robot: Any,
    rates_hz: tuple[float, float],
    within_limits: bool = False,
    limit: int = 2,
    cancelled: Callable[[], bool] = lambda: False,
    known: MutableMapping[tuple[HopParams, float], tuple[bool, bool]] | None = None,
    judge: Callable[[HopParams, float], bool] | None = None,
) -> tuple[Fix, ...]:
    """Changes of one parameter each that make ``params`` feasible, confirmed with the full pipeline.

    Candidates are the bounds the error ``message`` states (the first slider value past each, or a few steps
    further; the control that changed last first, then in the message's order), then the nearest feasible value of
    the control that changed last and, where none of these gives a fix, of each parameter the message names
    (whichever control was changed last, a message about z₀ and z_d gets its fix). Each is searched with the
    pipeline at the preview rate and confirmed at the full rate (a singular posture can show at the full rate only),
    by default every ZMP at the sole's centre (``place_zmp=False``: within the limits there, within them as
    designed); the app's and ``check``'s ``judge`` confirm on the design they export (the ZMP placed). A fix
    that keeps every limit is preferred; without ``within_limits``, one that only plans is taken where no candidate
    of its parameter keeps them (:attr:`Fix.within_limits` False: its text says so).

    Args:
        params: The design that fails.
        key: The control that changed last ("preset", "load", ... when not a slider).
        message: The error's message (its stated bounds are candidates), empty for a limit problem.
        specs: The sliders (ranges and steps).
        robot: The robot.
        rates_hz: (preview, full) rates of the confirming computations [Hz].
        within_limits: Whether a fix must keep every joint and spring limit (the design exceeds limits).
        limit: How many fixes at most.
        cancelled: Whether to give up (a newer change waits); then the fixes found so far.
        known: What the pipeline said of each candidate on ``robot`` at each rate, (plans, keeps the limits):
            read and added to, so that a search again (back to an earlier design) designs nothing twice; emptied
            first once it holds :data:`OUTCOMES_KEPT`. None: this search's own.
        judge: Designs a candidate at a rate [Hz] and says whether it keeps every limit (raising
            :class:`core.HopDesignerError` where it does not plan); default :func:`core.pipeline.design_hop` with
            every ZMP at the sole's centre (:func:`exportable_judge`: the design exported, checked as exported).
    """
    reach = reach_of(robot, params)
    known = {} if known is None else known
    if len(known) >= OUTCOMES_KEPT:  # a long session: start again rather than grow
        known.clear()

    def outcome(candidate: HopParams, rate_hz: float) -> tuple[bool, bool]:
        if cancelled() or reach is None or not within_reach(candidate, reach):
            return False, False
        if (candidate, rate_hz) not in known:
            try:
                keeps = _centred(candidate, robot, rate_hz) if judge is None else judge(candidate, rate_hz)
                known[candidate, rate_hz] = True, keeps
            except HopDesignerError:
                known[candidate, rate_hz] = False, False
        return known[candidate, rate_hz]

    def works(candidate: HopParams, clean: bool) -> bool:
        return all(outcome(candidate, rate)[1 if clean else 0] for rate in rates_hz)

    fixes: list[Fix] = []

    def add(fix_key: str, value: float, clean: bool) -> None:
        spec = specs[fix_key]
        fixes.append(Fix(fix_key, value, float(getattr(params, fix_key)), step_decimals(spec.step), clean))

    for bound_key, bound, above in sorted(_bounds(message), key=lambda b: b[0] != key):  # the changed control first
        if len(fixes) >= limit or bound_key not in specs or bound_key == params.derive:
            continue
        if any(f.key == bound_key for f in fixes):
            continue
        found = _past_bound(params, bound_key, bound, above, specs[bound_key], works, within_limits, cancelled)
        if found is not None:
            add(bound_key, *found)
    # The control changed last, then (only while nothing else was found: each costs a scan and some designs)
    # each parameter the message names.
    for near_key in dict.fromkeys((key, *_named(message))):
        if len(fixes) >= limit or cancelled() or (fixes and near_key != key):
            break
        if near_key not in specs or near_key == params.derive or any(f.key == near_key for f in fixes):
            continue
        for clean in (True,) if within_limits else (True, False):
            if cancelled():
                break
            nearest = _nearest(params, near_key, specs[near_key], reach, functools.partial(works, clean=clean))
            if nearest is not None and nearest != float(getattr(params, near_key)):
                add(near_key, nearest, clean)
                break
    return tuple(fixes)


def fixes_of_changes(
    params: HopParams,
    changed: Sequence[str],
    message: str,
    specs: Mapping[str, SliderSpec],
    robot: Any,
    rates_hz: tuple[float, float],
    within_limits: bool = False,
    enough: int = 2,
    limit: int = 2,
    cancelled: Callable[[], bool] = lambda: False,
    known: MutableMapping[tuple[HopParams, float], tuple[bool, bool]] | None = None,
    judge: Callable[[HopParams, float], bool] | None = None,
) -> tuple[Fix, ...]:
    """:func:`find_fixes` with each control in ``changed`` (the last changed first) in turn, until ``enough`` fixes.

    Each control is in its turn the one "changed last" (its nearest value searched), so that a last change without
    a fix of its own (the hops, or a slider whose every value breaks the limit) does not hide the fix of one
    changed before it. At most ``limit`` fixes, one per parameter, in the order found; ``changed`` empty: one
    search of the message's bounds and the parameters it names. The other arguments are :func:`find_fixes`'s
    (``known`` shared by the searches: nothing is designed twice).
    """
    known = {} if known is None else known
    fixes: list[Fix] = []
    for key in dict.fromkeys(changed or ("",)):
        for fix in find_fixes(
            params, key, message, specs, robot, rates_hz, within_limits, limit, cancelled, known, judge
        ):
            if len(fixes) < limit and all(fix.key != other.key for other in fixes):
                fixes.append(fix)
        if len(fixes) >= enough or cancelled():
            break
    return tuple(fixes)


def _centred(candidate: HopParams, robot: Any, rate_hz: float) -> bool:
    """Whether ``candidate`` keeps every limit with every ZMP at the sole's centre (raises where it does not plan)."""
    return design_hop(candidate, robot, rate_hz, place_zmp=False).within_limits


def exportable_judge(
    robot: Any,
    full_rate_hz: float,
    full: Callable[[HopParams], Design] | None = None,
    strict: bool = False,
) -> Callable[[HopParams, float], bool]:
    """A judge for :func:`find_fixes` whose fixes also export.

    Below ``full_rate_hz`` [Hz] a candidate is the pipeline's, every ZMP at the sole's centre. At it, the design
    ``full`` makes of it (the design exported: the app's Files tab passes its own, the ZMP placed, ``check`` its;
    default the centred one at ``full_rate_hz``) must keep the limits and give files whose motion passes the
    independent check (:func:`core.export.render_design`, ``strict`` as for the export), as the Files tab's
    export and ``check`` ask. Just past a bound the planner states, a design can plan and still fail that check
    (``paper``'s z_d = 0.350 m: a hip's velocity column off its positions), so that the fix offered would not export.
    """

    def judge(candidate: HopParams, rate_hz: float) -> bool:
        if rate_hz < full_rate_hz:
            return _centred(candidate, robot, rate_hz)
        design = design_hop(candidate, robot, rate_hz, place_zmp=False) if full is None else full(candidate)
        render_design(design, robot, strict=strict)
        return design.within_limits

    return judge


_SYMBOL = re.compile(r"(?<![A-Za-z_])(" + "|".join(map(re.escape, _KEY_OF_SYMBOL)) + r")(?![A-Za-z0-9_])")


def _named(message: str) -> list[str]:
    """The parameters the error ``message`` names, in order (e.g. "z_d = 0.349 m is not below z0": z_d, z0)."""
    return [_KEY_OF_SYMBOL[m[1]] for m in _SYMBOL.finditer(message)]


def _past_bound(
    params: HopParams,
    key: str,
    bound: float,
    above: bool,
    spec: SliderSpec,
    works: Callable[[HopParams, bool], bool],
    within_limits: bool,
    cancelled: Callable[[], bool],
) -> tuple[float, bool] | None:
    """The first slider value past ``bound`` (or a few steps further) that keeps the limits, else that plans.

    Just past the bound the motion can be too violent for the references (a CoM bottom barely above g/ω²), or
    break limits that a value further on keeps. Returns the value and whether it keeps the limits.
    """
    steps = bound / spec.step
    planned: float | None = None
    for extra in _FURTHER:
        n = (math.floor(steps) + 1 + extra) if above else (math.ceil(steps) - 1 - extra)
        value = round(n * spec.step, step_decimals(spec.step))
        if cancelled() or not spec.low <= value <= spec.high:
            break
        candidate = params.replace(**{key: value})
        if works(candidate, True):
            return value, True
        if planned is None and not within_limits and works(candidate, False):
            planned = value
    return None if planned is None else (planned, False)


def _nearest(
    params: HopParams,
    key: str,
    spec: SliderSpec,
    reach: tuple[float, float] | None,
    confirm: Callable[[HopParams], bool],
) -> float | None:
    """The nearest value of ``key`` on its slider that ``confirm`` accepts (both rates), within the reach."""

    def check(candidate: HopParams) -> bool:
        return reach is not None and within_reach(candidate, reach)

    nearest = nearest_feasible(
        params,
        key,
        spec.low,
        spec.high,
        step=spec.step,
        check=check,
        # both rates in the search itself: near the boundary a value that passes at the preview rate is often
        # singular at the full rate, and the answer must hold at both
        confirm=confirm,
        max_confirms=HINT_CONFIRMS,
        budget_s=math.inf,  # a count, not a time budget: the answer does not depend on the machine's load
    )
    return nearest if nearest is not None and confirm(params.replace(**{key: nearest})) else None
