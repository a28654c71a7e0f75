"""The CoM's x through a start-up or a landing: a quintic, or the septic that keeps the ZMP nearest the centre.

A ramp joins rest (ẋ = ẍ = 0, the CoM over the ZMP) and a hop's bottom state (x_b, ẋ_b, ẍ_b). Its ZMP,
x − z·ẍ/(z'' + g), is linear in x's coefficients once z is planned. The planner's quintic (its rest
position fixed) is kept where its ZMP stays inside the support polygon by the margin. Otherwise x is the
degree-7 polynomial with the same conditions at the bottom and at rest, its rest position free, whose
largest distance of the ZMP from the polygon's centre is least: a linear program (HiGHS) in the three free
coefficients. Where the z ramp unloads the feet while the CoM must gain speed (a short start-up into a fast
forward hop), this keeps the ZMP on the sole where the quintic leaves it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from core.plan.trajectory import N_COEFFS

__all__ = ["ramp_x", "zmp_of_row"]

FloatArray = NDArray[np.float64]
_K = np.arange(8)
_GRID = 400


def _basis(u: FloatArray, T: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """x, ẋ, ẍ per coefficient d_k of x = Σ d_k·u^k, u = τ/T: rows per point, columns per k."""
    power = u[:, None] ** _K[None, :]
    lower = np.where(_K >= 1, u[:, None] ** np.clip(_K - 1, 0, None), 0.0)
    lowest = np.where(_K >= 2, u[:, None] ** np.clip(_K - 2, 0, None), 0.0)
    return power, _K * lower / T, _K * (_K - 1) * lowest / T**2


_U = np.linspace(0.0, 1.0, _GRID)
_POSITION, _, _UNIT_ACCELERATION = _basis(_U, 1.0)  # on u = τ/T; ẍ scales by 1/T²


def zmp_of_row(row: FloatArray, T: float, z: FloatArray, load: FloatArray) -> FloatArray:
    """The ZMP [m] of the polynomial x ``row`` on the ramp's grid of :data:`_GRID` points over ``T`` [s].

    Args:
        row: The x row (local time τ [s]).
        T: The ramp's duration [s].
        z: z [m] on the grid.
        load: z'' + g [m/s²] on the grid.
    """
    d = row[:8] * T ** _K.astype(float)
    return np.asarray(_POSITION @ d - z * (_UNIT_ACCELERATION @ d) / (load * T**2))


def ramp_x(
    quintic_row: FloatArray,
    z_of: Callable[[FloatArray], tuple[FloatArray, FloatArray]],
    T: float,
    bottom: tuple[float, float, float],
    bottom_at_end: bool,
    polygon: tuple[float, float],
    margin: float,
) -> FloatArray:
    """The x row [m] of a ramp of duration ``T`` [s]: ``quintic_row`` when its ZMP keeps ``margin`` [m], else the septic.

    Args:
        quintic_row: The planner's quintic (rest position fixed).
        z_of: Callable of local times [s] returning (z [m], z'' + g [m/s²]) of the planned z ramp.
        T: The ramp's duration [s].
        bottom: The hop's bottom state (x [m], ẋ [m/s], ẍ [m/s²]).
        bottom_at_end: True for a start-up (the bottom at τ = T), False for a landing (at τ = 0).
        polygon: The support polygon's x range (back, front) in the world [m].
        margin: Distance [m] from an edge below which the septic is tried.
    """
    tau = _U * T
    z, load = z_of(tau)
    back, front = polygon
    zmp = zmp_of_row(quintic_row, T, z, load)
    if np.all((zmp >= back + margin) & (zmp <= front - margin)):
        return quintic_row
    zmp_basis = _POSITION - (z / (load * T**2))[:, None] * _UNIT_ACCELERATION
    ends = _basis(np.array([1.0, 0.0]) if bottom_at_end else np.array([0.0, 1.0]), T)
    equalities = np.vstack([ends[0][0], ends[1][0], ends[2][0], ends[1][1], ends[2][1]])
    targets = np.array([*bottom, 0.0, 0.0])
    centre = 0.5 * (back + front)
    n = _GRID
    A_ub = np.block([[zmp_basis, -np.ones((n, 1))], [-zmp_basis, -np.ones((n, 1))]])
    b_ub = np.concatenate([np.full(n, centre), np.full(n, -centre)])
    result = linprog(
        np.r_[np.zeros(8), 1.0],
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=np.hstack([equalities, np.zeros((5, 1))]),
        b_eq=targets,
        bounds=[(None, None)] * 8 + [(0.0, None)],
        method="highs",
    )
    if result.status != 0:  # cannot happen for a consistent ramp; the planner's check reports the quintic then
        return quintic_row
    row = np.zeros(N_COEFFS)
    row[:8] = result.x[:8] / T ** _K.astype(float)
    if np.max(np.abs(zmp_of_row(row, T, z, load) - centre)) >= np.max(np.abs(zmp - centre)):
        return quintic_row
    return row
