"""Feasibility queries on top of the planner: a grid over (z₀, z_d) and the nearest feasible value.

Pure helpers for the GUI's feasibility map and its "nearest feasible value" hint; each cell or probe
is one call of :func:`core.plan.planner.plan_hop` (about 6 ms on this machine's default design, 3 hops).

"Feasible" here is what the planner accepts, optionally also inside a range of reachable CoM heights
(``z_reach``) and under any extra check the caller passes (e.g. the full pipeline); joint limits are
not part of it unless that extra check includes them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from core.plan.params import HopParams
from core.plan.planner import HopPlan, plan_hop
from robot.errors import HopDesignerError

__all__ = ["feasibility_grid", "is_feasible", "nearest_feasible", "plan_cell", "step_decimals", "within_reach"]

Check = Callable[[HopParams], bool]


def within_reach(params: HopParams, z_reach: tuple[float, float] | None) -> bool:
    """Whether the given z₀ and z_d (not a derived one) lie in ``z_reach`` = (z_min, z_max) [m]; True when None."""
    if z_reach is None:
        return True
    lo, hi = z_reach
    return all(lo <= float(getattr(params, key)) <= hi for key in ("z0", "z_d") if key != params.derive)


def is_feasible(params: HopParams, z_reach: tuple[float, float] | None = None) -> bool:
    """Return whether :func:`plan_hop` accepts ``params`` (and its heights lie in ``z_reach`` [m] when given)."""
    return _plan_within(params, z_reach) is not None


def _plan_within(params: HopParams, z_reach: tuple[float, float] | None) -> HopPlan | None:
    """The plan of ``params`` when its heights lie in ``z_reach`` [m] and the planner accepts it, else None."""
    if not within_reach(params, z_reach):
        return None
    try:
        return plan_hop(params, advise=False)  # whether it plans, not why not
    except HopDesignerError:
        return None


def plan_cell(params: HopParams, z0: float, z_d: float, z_reach: tuple[float, float] | None = None) -> HopPlan | None:
    """The plan of one (z₀, z_d) pair [m] of :func:`feasibility_grid`, T_f derived; None where it does not plan.

    A pair with z_d at or above z₀, or outside ``z_reach`` (z_min, z_max) [m] when given, does not plan.
    """
    if z_d >= z0:
        return None
    try:
        candidate = params.replace(z0=float(z0), z_d=float(z_d), derive="T_f")
    except HopDesignerError:
        return None
    return _plan_within(candidate, z_reach)


def feasibility_grid(
    params: HopParams,
    z0_values: Sequence[float],
    z_d_values: Sequence[float],
    z_reach: tuple[float, float] | None = None,
) -> NDArray[np.bool_]:
    """Return which (z₀, z_d) pairs plan, for the other parameters of ``params`` and T_f derived.

    Args:
        params: The design; its z₀, z_d and ``derive`` are replaced per cell (T_f is derived, so the
            map is over the given δ₁).
        z0_values: Touch-down CoM heights [m].
        z_d_values: Lowest CoM heights [m].
        z_reach: Reachable CoM heights (z_min, z_max) [m]: a pair outside is infeasible. None: no limit.

    Returns:
        A boolean array of shape (len(z0_values), len(z_d_values)).
    """
    return np.array(
        [[plan_cell(params, z0, z_d, z_reach) is not None for z_d in z_d_values] for z0 in z0_values], dtype=bool
    ).reshape(len(z0_values), len(z_d_values))


def step_decimals(step: float) -> int:
    """Decimals that show a multiple of ``step`` exactly (0.001 → 3, 0.01 → 2, 0.5 → 1, 0.25 → 2)."""
    return next((d for d in range(16) if abs(round(step, d) - step) <= 1e-9 * step), 16)


def _bisect(full: Callable[[float], bool], inside: float, outside: float, tolerance: float) -> tuple[float, float]:
    """Narrow (feasible ``inside``, infeasible ``outside``) down to ``tolerance`` apart."""
    while abs(outside - inside) > tolerance:
        mid = 0.5 * (inside + outside)
        if full(mid):
            inside = mid
        else:
            outside = mid
    return inside, outside


def _on_lattice(value: float, step: float, digits: int) -> float:
    """The multiple of ``step`` nearest to ``value``, rounded to the step's decimals."""
    return round(round(value / step) * step, digits)


#: Indices of the scan points (nearest first) that :func:`nearest_feasible` confirms first [-].
_FIBONACCI = frozenset((0, 1, 2, 3, 5, 8, 13, 21, 34, 55, 89))


def _furthest(candidates: list[float], current: float) -> set[int]:
    """The indices in ``candidates`` (sorted by distance from ``current``) of the furthest one below it and above it."""
    below = [i for i, v in enumerate(candidates) if v < current]
    above = [i for i, v in enumerate(candidates) if v > current]
    return {side[-1] for side in (below, above) if side}


def nearest_feasible(
    params: HopParams,
    key: str,
    lo: float,
    hi: float,
    samples: int = 61,
    step: float = 1e-4,
    check: Check | None = None,
    confirm: Check | None = None,
    max_confirms: int = 61,
    budget_s: float = 1.0,
) -> float | None:
    """Return a feasible value of ``key`` on the ``step`` lattice in [lo, hi], close to its current one.

    The range is scanned at ``samples`` points; the boundary between the nearest feasible point and the
    current value is found by bisection, and the answer is taken one ``step`` inside the feasible side,
    rounded to the step's decimals, and verified again (so it is never the infeasible boundary itself).

    Args:
        params: The (infeasible) design.
        key: A float field of :class:`HopParams`, e.g. "z_d" or "delta_1".
        lo: Lower end of the search range, in the key's unit (e.g. the slider's range).
        hi: Upper end of the search range.
        samples: Scan points.
        step: The control's step: the margin from the boundary and the precision of the answer.
        check: Extra condition (besides the planner) every probe must meet, e.g. the robot's reach.
        confirm: A costlier condition (e.g. the full pipeline), checked on the planner-feasible scan
            points nearest the current value (``max_confirms`` at most), in the bisection and on the answer.
        max_confirms: Scan points to confirm at most before giving up (the nearest ones, then ever further and
            each side's furthest, in order of distance).
        budget_s: Time for the confirmations of the search [s]; past it, unconfirmed probes count as
            infeasible (failing designs can take ~0.5 s each). The answer itself is always confirmed.

    Returns:
        The value (rounded to the step's decimals), or None when no value in [lo, hi] is feasible.
    """
    current = float(getattr(params, key))
    digits = step_decimals(step)

    def cheap(value: float) -> bool:
        try:
            candidate = params.replace(**{key: float(value)})
        except HopDesignerError:
            return False
        return is_feasible(candidate) and (check is None or check(candidate))

    deadline = time.perf_counter() + budget_s

    def full(value: float, search: bool = True) -> bool:
        if not lo - 1e-12 <= value <= hi + 1e-12 or not cheap(value):
            return False
        if confirm is None:
            return True
        if search and time.perf_counter() > deadline:
            return False  # out of time: treat as infeasible (the answer is still confirmed below)
        return confirm(params.replace(**{key: float(value)}))

    grid = np.linspace(lo, hi, samples)
    candidates = sorted((float(v) for v in grid if cheap(v)), key=lambda v: abs(v - current))
    # Confirm the nearest few, then ever further ones (Fibonacci steps) and each side's furthest, nearest first: a
    # boundary far from the current value costs a few confirmations, not one per scan point, and one at an end of
    # the range (v_m back to 0) is not stepped over (the furthest keep their places within max_confirms); the
    # bisection below then finds it.
    far = _furthest(candidates, current)
    near = sorted(_FIBONACCI.intersection(range(len(candidates))) - far)[: max(1, max_confirms - len(far))]
    probes = sorted(set(near) | far)[:max_confirms]
    best = next((candidates[i] for i in probes if full(candidates[i])), None)
    if best is None:
        return None
    outside = min(max(current, lo), hi)
    first = [round(outside, digits)] if full(outside) else []  # the current value clipped to the range
    inside, outside = (outside, outside) if first else _bisect(full, best, outside, 0.5 * step)
    direction = 1.0 if inside > outside else -1.0  # from the boundary into the feasible side (towards inside)
    start = _on_lattice(inside + direction * step, step, digits)  # at least half a step inside the boundary
    lattice = first + [round(start + direction * k * step, digits) for k in range(6)]
    lattice.append(_on_lattice(best, step, digits))
    for value in lattice:
        if full(value, search=False):
            return value
    return None
