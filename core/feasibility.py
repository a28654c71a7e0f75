"""Feasibility queries on top of the planner: a grid over (z₀, z_d) and the nearest feasible value.

Pure helpers for the GUI's feasibility map and its "nearest feasible value" hint; each cell or probe
is one call of :func:`core.planner.plan_hop` (about 1 ms), so a 16 x 16 map costs a quarter second.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from core.errors import HopDesignerError
from core.params import HopParams
from core.planner import plan_hop

__all__ = ["feasibility_grid", "is_feasible", "nearest_feasible"]


def is_feasible(params: HopParams) -> bool:
    """Return whether :func:`plan_hop` accepts ``params`` (any :class:`HopDesignerError` means no)."""
    try:
        plan_hop(params)
    except HopDesignerError:
        return False
    return True


def feasibility_grid(params: HopParams, z0_values: Sequence[float], z_d_values: Sequence[float]) -> NDArray[np.bool_]:
    """Return which (z₀, z_d) pairs plan, for the other parameters of ``params`` and T_f derived.

    Args:
        params: The design; its z₀, z_d and ``derive`` are replaced per cell (T_f is derived, so the
            map is over the given δ₁).
        z0_values: Touch-down CoM heights [m].
        z_d_values: Lowest CoM heights [m].

    Returns:
        A boolean array of shape (len(z0_values), len(z_d_values)).
    """
    out = np.zeros((len(z0_values), len(z_d_values)), dtype=bool)
    for i, z0 in enumerate(z0_values):
        for j, z_d in enumerate(z_d_values):
            if z_d >= z0:
                continue
            try:
                candidate = params.replace(z0=float(z0), z_d=float(z_d), derive="T_f")
            except HopDesignerError:
                continue
            out[i, j] = is_feasible(candidate)
    return out


def nearest_feasible(
    params: HopParams, key: str, lo: float, hi: float, samples: int = 61, tolerance: float = 1e-4
) -> float | None:
    """Return the value of ``key`` in [lo, hi] closest to its current one for which the design plans.

    The range is scanned at ``samples`` points, then the boundary next to the best point is refined by
    bisection to ``tolerance``.

    Args:
        params: The (infeasible) design.
        key: A float field of :class:`HopParams`, e.g. "z_d" or "delta_1".
        lo: Lower end of the search range, in the key's unit.
        hi: Upper end of the search range.
        samples: Scan points.
        tolerance: Bisection stop, in the key's unit.

    Returns:
        The value, or None when no scanned value is feasible.
    """
    current = float(getattr(params, key))

    def ok(value: float) -> bool:
        try:
            return is_feasible(params.replace(**{key: float(value)}))
        except HopDesignerError:
            return False

    grid = np.linspace(lo, hi, samples)
    feasible = [v for v in grid if ok(v)]
    if not feasible:
        return None
    best = min(feasible, key=lambda v: abs(v - current))
    if ok(current):
        return current
    # Bisect between the best feasible scan point and the current value's side.
    inside, outside = best, current
    outside = max(lo, min(hi, outside))
    if ok(outside):
        return outside
    while abs(outside - inside) > tolerance:
        mid = 0.5 * (inside + outside)
        if ok(mid):
            inside = mid
        else:
            outside = mid
    return inside if math.isfinite(inside) else None
