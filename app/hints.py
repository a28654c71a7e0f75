"""What the app tells a user about where to move: the nearest feasible value and the feasibility map's grid."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from app.status import fmt
from core import HopParams
from core.feasibility import feasibility_grid, nearest_feasible

__all__ = ["UNITS", "feasibility_map", "nearest_hint"]

#: Unit of each control, as the status shows it.
UNITS = {"z0": "m", "z_d": "m", "v_m": "m/s", "t_mx": "×T_s", "T_f": "s", "delta_1": "Hz", "hops": ""}


def nearest_hint(params: HopParams, key: str, low: float, high: float) -> str:
    """The nearest feasible value of ``key`` in [low, high] with the other values kept, as a status line."""
    value = nearest_feasible(params, key, low, high)
    if value is None:
        return f"no {key} in [{low:g}, {high:g}] {UNITS[key]} plans with the other values"
    return f"{key} = {fmt(value, UNITS[key], 4)}"


def feasibility_map(
    params: HopParams, z_range: tuple[float, float], size: int, cancelled: Callable[[], bool]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """The (z₀, z_d) grid over ``z_range`` [m] (size × size) and which pairs plan; None once ``cancelled()``."""
    z = np.linspace(z_range[0], z_range[1], size)
    rows = []
    for value in z:
        if cancelled():
            return None  # a newer change is waiting: the map would be stale at once
        rows.append(feasibility_grid(params, [float(value)], [float(v) for v in z]))
    return z, np.concatenate(rows, axis=0)
