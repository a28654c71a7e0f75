"""The phase builders of :func:`core.plan.planner.plan_hop`: one function per phase of the motion.

``rest → start-up → support₁ → flight₁ → support₂ → … → flight_N → landing → rest``

Each builder appends its segments to a :class:`Timeline` and returns the state its successor starts
from; :mod:`core.plan.planner` composes them and checks the result.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from core.plan.hop_plan import HopSummary
from core.plan.params import HopParams
from core.plan.ramp_x import ramp_x
from core.plan.samples import PHASES
from core.plan.support import (
    HorizontalDesign,
    VerticalDesign,
    horizontal_design,
    v_m_for_touchdown_speed,
    x0_for_zmp,
)
from core.plan.trajectory import Segment, hyperbolic, polynomial, quintic, shifted, swing_bump

if TYPE_CHECKING:  # core.plan.ramps reads PICKUP_SHARE from here
    from core.plan.ramps import Ramp

__all__ = [
    "FLIGHT",
    "LANDING",
    "PICKUP_MIN",
    "PICKUP_SHARE",
    "REST",
    "STARTUP",
    "SUPPORT",
    "CoMState",
    "Timeline",
    "add_flight",
    "add_landing",
    "add_startup",
    "add_support",
    "chain_designs",
    "state",
]

REST, STARTUP, SUPPORT, FLIGHT, LANDING = range(len(PHASES))
#: Share of a flight over which the soles are picked up, and set down, by a quintic [-], at least PICKUP_MIN [s]
#: (and at most 0.3 of the flight, or the share where that is larger): short enough that the legs keep their
#: length, long enough for the hips' and knees' torques (a gentler swing: ``swing_pickup``, core.plan.ramps.SWINGS).
PICKUP_SHARE = 0.15
PICKUP_MIN = 0.02


@dataclass
class Timeline:
    """The segments built so far and the time [s] at which the next one starts."""

    segments: list[Segment] = field(default_factory=list)
    t: float = 0.0

    def add(self, phase: int, duration: float, rows: np.ndarray, hop: int, contact: bool = True) -> None:
        """Append one segment of ``duration`` [s] (nothing when it is not positive)."""
        if duration > 0.0:
            self.segments.append(Segment(phase, self.t, self.t + duration, rows, hop, contact))
            self.t += duration


@dataclass(frozen=True)
class CoMState:
    """CoM position [m], velocity [m/s] and acceleration [m/s²] in x and z at a phase boundary (world)."""

    x: float
    vx: float
    ax: float
    z: float
    vz: float
    az: float


def state(row: np.ndarray, tau: float, omega: float) -> tuple[float, float, float]:
    """Position, velocity, acceleration of one coefficient row at local time ``tau`` [s]."""
    c = row.tolist()
    p = v = a = 0.0
    for k in range(7, -1, -1):  # Horner
        p = p * tau + c[k]
        if k >= 1:
            v = v * tau + k * c[k]
        if k >= 2:
            a = a * tau + k * (k - 1) * c[k]
    if c[8] == 0.0 and c[9] == 0.0:  # a polynomial row (flight, ramps): no hyperbolic term to evaluate (cosh of
        return p, v, a  # ω·τ overflows for a long flight at a high δ₁, although it is multiplied by 0)
    ch, sh = math.cosh(omega * tau), math.sinh(omega * tau)
    return p + c[8] * ch + c[9] * sh, v + omega * (c[8] * sh + c[9] * ch), a + omega**2 * (c[8] * ch + c[9] * sh)


def _support_rows(
    x_world: float, xdot: float, X_world: float, z: float, zdot: float, foot: float, vd: VerticalDesign
) -> np.ndarray:
    return np.vstack(
        [
            hyperbolic(X_world, x_world, xdot, vd.omega),
            hyperbolic(vd.z_star, z, zdot, vd.omega),
            polynomial(foot),
            polynomial(0.0),
        ]
    )


def chain_designs(
    first: HorizontalDesign, p: HopParams, vd: VerticalDesign, t_mx: float, landing_for_rest: float | None = None
) -> list[HorizontalDesign]:
    """The horizontal designs of hops 2..N and of the landing, chained by momentum continuity.

    From hop 2 on, the landing too, each foothold puts X_zmp at ``p.zmp_in_sole`` (the sole's centre unless
    zmp_x is set): the last flight swings the feet by the stride of every other (a landing foothold placed for
    the rest CoM made it up to a half longer, and its hip the fastest joint of the motion), and the landing
    ramp brings the CoM to rest ahead of the sole's centre, as the start-up starts behind it
    (:func:`add_landing`). With
    ``landing_for_rest`` (the landing's duration [s]) the landing's foothold is moved on so that its ZMP and
    the rest CoM of that quintic sit symmetrically about the centre: twice the room for a CoM that slides on
    through the ramp (where the quintic's ZMP leaves the margin even so, :func:`core.plan.ramp_x.ramp_x` moves
    the rest CoM within the sole).
    """
    omega, T_s = vd.omega, vd.T_s
    designs = [first]
    for _ in range(p.hops):  # hops 2..N, then the landing
        xdot0 = designs[-1].xdot_e
        v_m = v_m_for_touchdown_speed(xdot0, omega, T_s, t_mx)
        designs.append(horizontal_design(x0_for_zmp(p.zmp_in_sole, v_m, omega, T_s, t_mx), v_m, omega, T_s, t_mx))
    if landing_for_rest is None:
        return designs
    land = designs[-1]
    x_b_rel, xdot_b_land, _ = state(hyperbolic(land.X_zmp, land.x0, land.xdot0, omega), 0.5 * T_s, omega)
    X_land = p.sole_centre - 0.5 * (x_b_rel - land.X_zmp + 0.5 * xdot_b_land * landing_for_rest)
    designs[-1] = horizontal_design(x0_for_zmp(X_land, land.v_m, omega, T_s, t_mx), land.v_m, omega, T_s, t_mx)
    return designs


def _z_rows(knots: list[tuple[float, float, float, float]]) -> list[tuple[float, float, np.ndarray]]:
    """(start [s], end [s], z row) of the quintic between each two consecutive ``knots`` (t, z, ż, z'')."""
    return [
        (t0, t1, quintic(z0, v0, a0, z1, v1, a1, t1 - t0))
        for (t0, z0, v0, a0), (t1, z1, v1, a1) in itertools.pairwise(knots)
    ]


def _z_of(
    pieces: list[tuple[float, float, np.ndarray]], g: float
) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Z [m] and z'' + g [m/s²] of the z ramp ``pieces`` at local times [s]."""

    def evaluate(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z, load = np.empty_like(tau), np.empty_like(tau)
        for i, (t0, t1, row) in enumerate(pieces):
            inside = (tau >= t0) & ((tau < t1) | (i == len(pieces) - 1))
            s = tau[inside] - t0
            z[inside] = np.polynomial.polynomial.polyval(s, row[:8])
            load[inside] = np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(row[:8], 2)) + g
        return z, load

    return evaluate


def _ramp_rows(
    tl: Timeline, phase: int, hop: int, x_row: np.ndarray, pieces: list[tuple[float, float, np.ndarray]], foot: float
) -> None:
    """Append one segment per z piece, with ``x_row`` [m] (over the whole ramp) shifted to each."""
    for t0, t1, z_row in pieces:
        tl.add(phase, t1 - t0, np.vstack([shifted(x_row, t0), z_row, polynomial(foot), polynomial(0.0)]), hop)


def add_startup(tl: Timeline, first: HorizontalDesign, p: HopParams, vd: VerticalDesign, ramp: Ramp) -> CoMState:
    """Rest, then the start-up (C², :class:`Ramp` in z) from standing still into the bottom of hop 1; return that bottom.

    x runs from rest to the bottom state (the ZMP is continuous there) by :func:`core.plan.ramp_x.ramp_x`.
    """
    omega, half, t_startup = vd.omega, 0.5 * vd.T_s, ramp.duration
    x_row = hyperbolic(first.X_zmp, first.x0, first.xdot0, omega)
    z_row = hyperbolic(vd.z_star, p.z0, vd.zdot0, omega)
    xb, vxb, axb = state(x_row, half, omega)
    zb, vzb, azb = state(z_row, half, omega)
    knots = list(ramp.knots(vd))
    knots[-1] = (t_startup, zb, vzb, azb)  # the bottom as the support rows give it (equal to round-off)
    pieces = _z_rows(knots)
    x_ramp = quintic(xb - 0.5 * vxb * t_startup, 0.0, 0.0, xb, vxb, axb, t_startup)
    x_ramp = ramp_x(x_ramp, _z_of(pieces, p.g), t_startup, (xb, vxb, axb), True, p.sole_x, p.zmp_margin)
    x_rest = float(x_ramp[0])
    tl.add(REST, p.t_rest, np.vstack([polynomial(x_rest), polynomial(p.z0), polynomial(0.0), polynomial(0.0)]), 0)
    _ramp_rows(tl, STARTUP, 0, x_ramp, pieces, 0.0)
    return CoMState(xb, vxb, axb, zb, vzb, azb)


def add_support(
    tl: Timeline, k: int, design: HorizontalDesign, foot: float, start: CoMState | None, vd: VerticalDesign, z0: float
) -> tuple[HopSummary, np.ndarray, float]:
    """Support phase ``k`` (0-based) on the foothold ``foot`` [m].

    Hop 1 (``start`` given: its bottom) runs half a period from there; every later hop a full period from
    its touch-down. Returns the summary, the coefficient rows and the duration [s].
    """
    if start is not None:
        x_world, xdot, zdot, z_start, duration = start.x, start.vx, start.vz, start.z, 0.5 * vd.T_s
    else:
        x_world, xdot, zdot, z_start, duration = foot + design.x0, design.xdot0, vd.zdot0, z0, vd.T_s
    rows = _support_rows(x_world, xdot, foot + design.X_zmp, z_start, zdot, foot, vd)
    t_start = tl.t
    tl.add(SUPPORT, duration, rows, k + 1)
    return _summary(k, "support", t_start, tl.t, foot, design), rows, duration


def _summary(k: int, kind: str, t_start: float, t_end: float, foot: float, design: HorizontalDesign) -> HopSummary:
    return HopSummary(
        index=k + 1,
        kind=kind,
        t_start=t_start,
        t_end=t_end,
        foot_x=foot,
        x0=design.x0,
        X_zmp_in_sole=design.X_zmp,
        X_zmp=foot + design.X_zmp,
        xdot0=design.xdot0,
        xdot_liftoff=design.xdot_e,
        v_m=design.v_m,
    )


def add_flight(
    tl: Timeline,
    k: int,
    rows: np.ndarray,
    duration: float,
    foot: float,
    nxt: HorizontalDesign,
    vd: VerticalDesign,
    clearance: float,
    pickup: float = PICKUP_SHARE,
) -> float:
    """The ballistic flight after support phase ``k`` (its ``rows``, ``duration``); return the next foothold [m].

    The soles swing forward by a quintic and rise with the body (:func:`_foot_heights`, picked up over the
    share ``pickup`` of the flight): three segments of the one flight phase (two when ``pickup`` is 0.5).
    """
    omega, T_f = vd.omega, vd.T_f
    end_x, end_vx, _ = state(rows[0], duration, omega)
    end_z, end_vz, _ = state(rows[1], duration, omega)
    next_foot = end_x + end_vx * T_f - nxt.x0
    whole = np.vstack(
        [
            polynomial(end_x, end_vx),
            polynomial(end_z, end_vz, -0.5 * vd.g),
            quintic(foot, 0.0, 0.0, next_foot, 0.0, 0.0, T_f),
        ]
    )
    end_z_td, _, _ = state(whole[1], T_f, omega)
    for t0, length, foot_z in _foot_heights(end_vz - (end_z_td - end_z) / T_f, vd.g, T_f, clearance, pickup):
        tl.add(FLIGHT, length, np.vstack([*(shifted(r, t0) for r in whole), foot_z]), k + 1, contact=False)
    return next_foot


def _foot_heights(
    rise_speed: float, g: float, T: float, clearance: float, pickup: float = PICKUP_SHARE
) -> list[tuple[float, float, np.ndarray]]:
    """The soles' height in flight: (start [s], duration [s], row) of the pick-up, the follow and the set-down.

    The soles follow κ·F(τ), F = rise_speed·τ − g·τ²/2 the CoM's rise over the chord from lift-off to
    touch-down [m], κ = ``clearance`` / F(T/2) (the clearance at mid-flight [m]): the legs keep their
    length, so that they carry little momentum of their own. A quintic picks the soles up from rest
    (zero velocity and acceleration) over the first share ``pickup`` of the flight (at least
    :data:`PICKUP_MIN`, at most 0.3 of it or ``pickup`` where that is larger, so at most half) and sets them down
    over the last, meeting κ·F with its position, velocity and acceleration: C² at lift-off and touch-down.
    Without a rise (F(T/2) ≤ 0) the soles follow the bump h·64·s³(1 − s)³.
    """
    mid = rise_speed * T / 2.0 - g * T**2 / 8.0
    if mid <= 0.0:
        return [(0.0, T, swing_bump(clearance, T))]
    kappa = clearance / mid
    tau = min(max(pickup * T, PICKUP_MIN), max(0.3, pickup) * T)

    def follow(t: float) -> tuple[float, float, float]:
        return kappa * (rise_speed * t - 0.5 * g * t**2), kappa * (rise_speed - g * t), -kappa * g

    a, b = follow(tau), follow(T - tau)
    middle = shifted(polynomial(0.0, kappa * rise_speed, -0.5 * kappa * g), tau)
    return [
        (0.0, tau, quintic(0.0, 0.0, 0.0, *a, tau)),
        (tau, T - 2.0 * tau, middle),
        (T - tau, tau, quintic(*b, 0.0, 0.0, 0.0, tau)),
    ]


def add_landing(
    tl: Timeline, k: int, design: HorizontalDesign, foot: float, p: HopParams, vd: VerticalDesign, ramp: Ramp
) -> HopSummary:
    """The landing on ``foot`` [m]: support dynamics from touch-down to the bottom, the ramp to rest, rest.

    x runs from the bottom to rest ẋ_b·t_landing/2 ahead of it (the start-up's quintic, mirrored), or where
    :func:`core.plan.ramp_x.ramp_x` frees it when that quintic's ZMP would leave the sole's margin.
    """
    half = 0.5 * vd.T_s
    rows = _support_rows(foot + design.x0, design.xdot0, foot + design.X_zmp, p.z0, vd.zdot0, foot, vd)
    t_start = tl.t
    tl.add(LANDING, half, rows, k + 1)
    summary = _summary(k, "landing", t_start, tl.t, foot, design)
    end_x, end_vx, end_ax = state(rows[0], half, vd.omega)
    end_z, end_vz, end_az = state(rows[1], half, vd.omega)
    T = ramp.duration
    knots = [(T - t, z, -v, a) for t, z, v, a in reversed(ramp.knots(vd))]  # the start-up's shape, backwards
    knots[0] = (0.0, end_z, end_vz, end_az)  # the bottom as the support rows give it
    pieces = _z_rows(knots)
    x_ramp = quintic(end_x, end_vx, end_ax, end_x + 0.5 * end_vx * T, 0.0, 0.0, T)  # the start-up's, mirrored
    polygon = (foot + p.sole_x[0], foot + p.sole_x[1])
    x_ramp = ramp_x(x_ramp, _z_of(pieces, p.g), T, (end_x, end_vx, end_ax), False, polygon, p.zmp_margin)
    x_end = float(np.polynomial.polynomial.polyval(T, x_ramp[:8]))
    _ramp_rows(tl, LANDING, k + 1, x_ramp, pieces, foot)
    tl.add(REST, p.t_rest, np.vstack([polynomial(x_end), polynomial(p.z0), polynomial(foot), polynomial(0.0)]), 0)
    return summary
