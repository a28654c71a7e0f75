"""The designed L_y laid down as a C¹ curve: the program's samples joined by lines, each corner rounded.

The L_y program (:mod:`core.refs.trunk_program`) gives L_y at its samples, to be joined by straight lines:
L̇_y is constant between samples and steps at each, and the ZMP, which moves with L̇_y/F, jumps there (by up
to 70 mm from one 1 ms reference sample to the next on the default design). :func:`rounded_profile` replaces
each corner by a parabola that turns from the slope before it to the slope after it over [t_k − τ_k,
t_k + τ_k]: L̇_y then ramps from one step's value to the next (continuous, C¹), always between the two slopes
the program allowed the ZMP on either side. τ_k is half a sample step, or less where a phase boundary (a
lift-off, a touch-down, the end of a rest) is nearer, so that the curve stays constant in every flight and 0
at rest, as the program's samples are. :func:`rounded_through` does the same on samples that include the
boundaries themselves (unequally spaced; the designed L_y where it ramps up to a lift-off instant).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["corner_radii", "rounded_at", "rounded_profile", "rounded_through"]

FloatArray = NDArray[np.float64]


def corner_radii(t: FloatArray, boundaries: FloatArray) -> FloatArray:
    """Half-width τ_k [s] of each sample's rounding: half a step, less where a boundary is nearer.

    Args:
        t: Sample times [s], equally spaced.
        boundaries: Times [s] a rounding must not reach past (lift-offs, touch-downs, ends of rests).
    """
    if t.size < 2:
        return np.zeros_like(t)
    tau = np.full(t.size, 0.5 * float(t[1] - t[0]))
    tau[[0, -1]] = 0.0
    if boundaries.size:  # a few per hop: the distance to each
        tau = np.minimum(tau, np.min(np.abs(t[:, None] - boundaries[None, :]), axis=1))
    return tau


def rounded_profile(t: FloatArray, values: FloatArray, tau: FloatArray, per: int) -> tuple[FloatArray, FloatArray]:
    """The samples joined by lines with rounded corners (:func:`rounded_at`), at ``per`` points a sample step.

    Args:
        t: Sample times [s], equally spaced.
        values: The values at the samples (any unit u).
        tau: Each sample's rounding half-width [s] (:func:`corner_radii`), at most half a step.
        per: Points per sample step (even, so that the roundings' ends are among them).

    Returns:
        The times [s] and the curve's values [u] there.
    """
    if t.size < 2:
        return t.copy(), values.copy()
    dt = float(t[1] - t[0])
    x = np.append((t[:-1, None] + np.arange(per) * (dt / per)).ravel(), t[-1])
    return x, rounded_at(x, t, values, tau)


def rounded_at(x: FloatArray, t: FloatArray, values: FloatArray, tau: FloatArray) -> FloatArray:
    """The curve at times ``x`` [s]: the samples' lines, each corner k rounded over [t_k − τ_k, t_k + τ_k].

    For |d| = |x − t_k| ≤ τ_k the line is raised by Δs_k·(|d| − τ_k)²/(4·τ_k), Δs_k the change of slope at k:
    the curve leaves the line before k with its slope and meets the line after k with its slope.
    """
    curve = np.interp(x, t, values)
    if t.size < 3:
        return curve
    dt = float(t[1] - t[0])
    slopes = np.diff(values) / dt
    turn = np.zeros(t.size)
    turn[1:-1] = slopes[1:] - slopes[:-1]
    _raise_corners(curve, x, t, tau, turn, np.clip(np.rint((x - t[0]) / dt).astype(np.intp), 0, t.size - 1))
    return curve


def _raise_corners(
    curve: FloatArray, x: FloatArray, t: FloatArray, tau: FloatArray, turn: FloatArray, k: NDArray[np.intp]
) -> None:
    """Raise ``curve`` at ``x`` by corner k's parabola where x lies within τ_k of sample k (in place)."""
    d = np.abs(x - t[k])
    near = (tau[k] > 0.0) & (d < tau[k])
    curve[near] += turn[k[near]] * (d[near] - tau[k[near]]) ** 2 / (4.0 * tau[k[near]])


def rounded_through(
    t: FloatArray, values: FloatArray, boundaries: FloatArray, step: float
) -> tuple[FloatArray, FloatArray]:
    """:func:`rounded_profile` on samples ``t`` that include the ``boundaries`` (so unequally spaced).

    A boundary keeps its corner (τ = 0), and its neighbour's rounding may reach it: the curve passes through
    every boundary on its lines. Elsewhere τ_k is half the shorter step beside sample k.

    Args:
        t: Sample times [s], increasing, the boundaries among them.
        values: The values at the samples (any unit u).
        boundaries: Times [s] a rounding must not reach past (lift-offs, touch-downs, ends of rests).
        step: Largest step between the curve's points [s]; every rounding's ends are points too.

    Returns:
        The times [s] and the curve's values [u] there.
    """
    if t.size < 3:
        return t.copy(), values.copy()
    h = np.diff(t)
    on = np.isin(t, boundaries)
    left, right = np.where(on[:-1], h, 0.5 * h), np.where(on[1:], h, 0.5 * h)  # reach of k + 1 back, of k on
    tau = np.zeros(t.size)
    tau[1:-1] = np.minimum(left[:-1], right[1:])
    if boundaries.size:
        tau = np.minimum(tau, np.min(np.abs(t[:, None] - boundaries[None, :]), axis=1))
    per = np.maximum(np.ceil(h / step - 1e-9), 1).astype(np.intp)
    share = np.arange(int(per.sum())) - np.repeat(np.cumsum(per) - per, per)
    inner = (np.repeat(t[:-1], per) + share * np.repeat(h / per, per))[share > 0]
    extra = np.sort(np.concatenate((inner, (t - tau)[tau > 0], (t + tau)[tau > 0])))
    tol = 1e-9 * step
    after = np.clip(np.searchsorted(t, extra), 1, t.size - 1)
    extra = extra[np.minimum(np.abs(extra - t[after - 1]), np.abs(t[after] - extra)) > tol]  # not a sample's time
    extra = extra[np.concatenate(([True], np.diff(extra) > tol))]  # a rounding's end on a point
    x = np.sort(np.concatenate((t, extra)))
    curve = np.interp(x, t, values)
    slopes = np.diff(values) / h
    turn = np.zeros(t.size)
    turn[1:-1] = slopes[1:] - slopes[:-1]
    after = np.clip(np.searchsorted(t, x), 1, t.size - 1)
    for k in (after - 1, after):  # the samples either side: a rounding may reach the boundary beside it
        _raise_corners(curve, x, t, tau, turn, k)
    return x, curve
