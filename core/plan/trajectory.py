"""Piecewise analytic trajectories: polynomials plus cosh/sinh terms, evaluated vectorised.

Every segment of a hop plan is, in its local time τ = t − t_start [s], a sum
``Σ_k c_k τ^k (k ≤ 7) + c_cosh·cosh(ωτ) + c_sinh·sinh(ωτ)`` for each of four signals: the CoM x and z
and the foot x and z [m]. Rest is a constant, the start-up and landing are quintics, the foot swing is
a degree-6 bump, flight is a parabola, support is the closed form of z'' = ω²z − g and
x'' = ω²(x − X_zmp). One basis matrix per derivative and one small matrix product per segment
evaluate all four signals at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "N_COEFFS",
    "PiecewiseTrajectory",
    "Segment",
    "hyperbolic",
    "polynomial",
    "quintic",
    "shifted",
    "swing_bump",
]

#: Coefficients per signal: τ⁰ … τ⁷, cosh(ωτ), sinh(ωτ).
N_COEFFS = 10
_DEGREE = 7

FloatArray = NDArray[np.float64]


def polynomial(*coeffs: float) -> FloatArray:
    """Coefficient row of a polynomial Σ c_k τ^k (at most degree 7)."""
    row = np.zeros(N_COEFFS)
    row[: len(coeffs)] = coeffs
    return row


def hyperbolic(offset: float, p0: float, v0: float, omega: float) -> FloatArray:
    """Coefficient row of p'' = ω²(p − offset) from p(0) = p0, p'(0) = v0."""
    row = np.zeros(N_COEFFS)
    row[0] = offset
    row[8] = p0 - offset
    row[9] = v0 / omega
    return row


def quintic(p0: float, v0: float, a0: float, p1: float, v1: float, a1: float, T: float) -> FloatArray:
    """Coefficient row of the quintic with the given position, velocity, acceleration at τ = 0 and τ = T."""
    d = p1 - p0
    c3 = (20.0 * d - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T**2) / (2.0 * T**3)
    c4 = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T**2) / (2.0 * T**4)
    c5 = (12.0 * d - 6.0 * (v1 + v0) * T + (a1 - a0) * T**2) / (2.0 * T**5)
    return polynomial(p0, v0, 0.5 * a0, c3, c4, c5)


_ORDERS = np.arange(_DEGREE + 1)
_SHIFT = np.clip(_ORDERS[None, :] - _ORDERS[:, None], 0, None)  # k − j (0 where k < j: the binomial is 0 there)
_BINOMIAL = np.array([[math.comb(k, j) if k >= j else 0 for k in _ORDERS] for j in _ORDERS], dtype=np.float64)


def shifted(row: FloatArray, t0: float) -> FloatArray:
    """The polynomial row re-expanded about τ = t0 [s]: p'(τ) = p(τ + t0) (no cosh/sinh terms).

    c'_j = Σ_{k ≥ j} C(k, j)·t0^(k − j)·c_k.
    """
    out = np.zeros(N_COEFFS)
    out[: _DEGREE + 1] = (_BINOMIAL * float(t0) ** _SHIFT) @ row[: _DEGREE + 1]
    return out


def swing_bump(height: float, T: float) -> FloatArray:
    """Coefficient row of h·64·s³(1 − s)³ with s = τ/T: zero value, velocity, acceleration at both ends."""
    scale = 64.0 * height
    return polynomial(0.0, 0.0, 0.0, scale / T**3, -3 * scale / T**4, 3 * scale / T**5, -scale / T**6)


@dataclass(frozen=True)
class Segment:
    """One piece of the plan.

    Attributes:
        phase: Phase code (index into ``core.plan.planner.PHASES``).
        t_start: Start time [s].
        t_end: End time [s].
        coeffs: (4, N_COEFFS) rows for com_x, com_z, foot_x, foot_z [m].
        hop: Hop number (1-based; hops + 1 for the landing) the segment belongs to, or 0.
        in_contact: Whether the feet are on the ground.
    """

    phase: int
    t_start: float
    t_end: float
    coeffs: FloatArray
    hop: int = 0
    in_contact: bool = True


@dataclass(frozen=True)
class PiecewiseTrajectory:
    """A sequence of contiguous segments sharing one ω.

    Attributes:
        segments: The segments in time order, each starting where the previous one ends.
        omega: ω of the cosh/sinh terms [rad/s].
    """

    segments: tuple[Segment, ...]
    omega: float
    _prepared: tuple[_Prepared, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Precompute each segment's evaluation matrices."""
        object.__setattr__(self, "_prepared", tuple(_Prepared(s, self.omega) for s in self.segments))

    @property
    def duration(self) -> float:
        """End time of the last segment [s]."""
        return self.segments[-1].t_end

    def segment_index(self, t: FloatArray) -> NDArray[np.intp]:
        """Index of the segment each time falls in; a boundary belongs to the later segment."""
        starts = np.array([s.t_start for s in self.segments])
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)

    def evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.intp]]:
        """Evaluate position, velocity and acceleration of the four signals at times ``t`` [s].

        Returns:
            (pos, vel, acc, segment index): three (N, 4) arrays with columns com_x, com_z, foot_x,
            foot_z in [m], [m/s], [m/s²], and the (N,) segment index of each sample.
        """
        t = np.asarray(t, dtype=float)
        if t.ndim != 1:
            t = np.atleast_1d(t).ravel()
        if t.shape[0] > 1 and np.any(np.diff(t) < 0.0):
            order = np.argsort(t, kind="stable")
            p, v, a, seg = self.evaluate(t[order])
            inverse = np.empty_like(order)
            inverse[order] = np.arange(order.shape[0])
            return p[inverse], v[inverse], a[inverse], seg[inverse]
        idx = self.segment_index(t)
        out = np.empty((t.shape[0], 12))
        bounds = np.searchsorted(idx, np.arange(len(self.segments) + 1), side="left").tolist()
        for i, prepared in enumerate(self._prepared):
            lo, hi = bounds[i], bounds[i + 1]
            if lo < hi:
                out[lo:hi] = prepared.evaluate(t[lo:hi] - self.segments[i].t_start)
        pos, vel, acc = out[:, 0:4], out[:, 4:8], out[:, 8:12]
        return pos, vel, acc, idx

    def evaluate_segment(self, index: int, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Evaluate one segment at local times ``tau`` [s] (also beyond its end, for continuity checks).

        Returns:
            (pos, vel, acc): (N, 4) arrays with columns com_x, com_z, foot_x, foot_z.
        """
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        out = self._prepared[index].evaluate(tau)
        return out[:, 0:4], out[:, 4:8], out[:, 8:12]


class _Prepared:
    """A segment as one matrix M (degree + 3, 12): [τ⁰ … τ^d, cosh, sinh] @ M = [pos | vel | acc]."""

    __slots__ = ("M", "degree", "hyperbolic", "omega")

    def __init__(self, segment: Segment, omega: float) -> None:
        C = segment.coeffs
        used = np.flatnonzero(C[:, : _DEGREE + 1].any(axis=0))
        self.degree = d = int(used[-1]) if used.size else 0
        k = np.arange(d + 1, dtype=float)
        M = np.zeros((d + 3, 12))
        M[: d + 1, 0:4] = C[:, : d + 1].T
        M[:d, 4:8] = (C[:, 1 : d + 1] * k[1:]).T
        if d >= 2:
            M[: d - 1, 8:12] = (C[:, 2 : d + 1] * (k[2:] * k[1:-1])).T
        a, b = C[:, 8], C[:, 9]
        M[d + 1, 0:4], M[d + 2, 0:4] = a, b
        M[d + 1, 4:8], M[d + 2, 4:8] = omega * b, omega * a
        M[d + 1, 8:12], M[d + 2, 8:12] = omega**2 * a, omega**2 * b
        self.M, self.omega = M, omega
        self.hyperbolic = bool(np.any(a) or np.any(b))

    def evaluate(self, tau: FloatArray) -> FloatArray:
        """Return [pos | vel | acc] (n, 12) at local times ``tau`` [s]."""
        d = self.degree
        B = np.empty((tau.shape[0], d + 3))
        B[:, : d + 1] = np.vander(tau, d + 1, increasing=True)
        if not self.hyperbolic:  # a polynomial segment: exp(ω·τ) of a long one overflows, and inf·0 is NaN
            B[:, d + 1 :] = 0.0
            return B @ self.M
        e = np.exp(self.omega * tau)
        ei = 1.0 / e
        B[:, d + 1] = 0.5 * (e + ei)
        B[:, d + 2] = 0.5 * (e - ei)
        return B @ self.M
