"""The start-up and landing ramps and the flight clearance, derived from the design.

The start-up is a quintic in z from rest at z₀ (z' = z'' = 0) to the bottom of hop 1 (z_d, 0, a_b), with
a_b = ω²z_d − g > 0 the support dynamics' acceleration there (the landing is the same ramp backwards). With
the stroke D = z₀ − z_d, P(s) = 10s³ − 15s⁴ + 6s⁵ and h(s) = s³(1 − s)²/2 (s = τ/T):

    z(s) = z₀ − D·P(s) + a_b·T²·h(s),

so z ≥ z_d always, and z ≤ z₀ exactly when a_b·T²·h(s) ≤ D·P(s) for every s; h/P is largest (1/20) at
s → 0, hence the bound T ≤ √(20·D/a_b). The derived duration is :data:`RAMP_FRACTION` of that bound (so
the CoM never rises above z₀), at most :data:`RAMP_MAX`; when that is too short for the feet to stay loaded
(z'' + g > 0, :func:`shortest_loaded_ramp`), the shortest loaded one, as long as the CoM stays below z₀ + apex. A given duration may be longer as long as the
CoM stays below the hops' highest point z₀ + apex (:func:`longest_ramp`).

The feet rise in every flight by :data:`CLEARANCE_RATIO` of the CoM's rise (the apex) unless
``swing_height`` is given, picked up over :data:`core.plan.phases.PICKUP_SHARE` of the flight unless
``swing_pickup`` is given. :data:`SWINGS` lists the swings the pipeline tries, in order, where the first
breaks a torque limit in flight (:func:`core.pipeline.design_hop`).
"""

from __future__ import annotations

import math

import numpy as np

from core.plan.params import HopParams
from core.plan.phases import PICKUP_SHARE
from core.plan.support import VerticalDesign
from robot.errors import InfeasibleHop

__all__ = [
    "CLEARANCE_RATIO",
    "RAMP_FRACTION",
    "RAMP_MAX",
    "SWINGS",
    "longest_ramp",
    "ramp_durations",
    "swing_height",
    "swing_pickup",
]

#: Share of the no-overshoot bound √(20·D/a_b) that a derived start-up or landing lasts [-].
RAMP_FRACTION = 0.9
#: Longest derived start-up or landing [s].
RAMP_MAX = 1.0
#: Derived foot clearance in flight, as a share of the CoM's rise (the apex) [-]; at least 0.5.
CLEARANCE_RATIO = 1.25
#: The flight swings that the pipeline tries in this order, as (pick-up share [-], clearance ratio κ [-]): the
#: first keeps the legs at about their length (least momentum of their own: the light trunk of the default robot
#: needs it); each next one picks the soles up over half the flight and lifts them less, so that the legs' and
#: the body's accelerations in flight (the torques a heavy torso or waist carries) fall. The soles must gain
#: the CoM's rise speed relative to it by mid-flight whatever the swing (g on average); lifting them κ × the rise
#: concentrates that early, so a lower κ is gentler. The last clears 0.52 × the CoM's rise, above the least
#: clearance 0.5 × (the margin: the clearance is measured on the sampled references).
SWINGS: tuple[tuple[float, float], ...] = ((PICKUP_SHARE, CLEARANCE_RATIO), (0.5, 0.8), (0.5, 0.52))
_S = np.linspace(1e-3, 1.0 - 1e-3, 400)
_P = 10 * _S**3 - 15 * _S**4 + 6 * _S**5
_H = 0.5 * _S**3 * (1 - _S) ** 2
_P2 = 60 * _S - 180 * _S**2 + 120 * _S**3  # P''(s)
_H2 = 3 * _S - 12 * _S**2 + 10 * _S**3  # h''(s)


def _bottom_acceleration(vd: VerticalDesign) -> float:
    return vd.omega**2 * vd.z_d - vd.g


def no_overshoot_bound(vd: VerticalDesign) -> float:
    """Longest ramp [s] whose CoM never rises above z₀: √(20·D/a_b)."""
    return math.sqrt(20.0 * (vd.z0 - vd.z_d) / _bottom_acceleration(vd))


def longest_ramp(vd: VerticalDesign) -> float:
    """Longest ramp [s] whose CoM stays at or below the hops' highest point z₀ + apex."""
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    return float(np.sqrt(np.min((vd.apex + D * _P) / (a_b * _H))))


def shortest_loaded_ramp(vd: VerticalDesign) -> float:
    """Shortest ramp [s] whose feet stay loaded, z'' + g > 0: z'' = −D·P''(s)/T² + a_b·h''(s)."""
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    room = vd.g + a_b * _H2
    need = D * _P2
    if np.any((room <= 0.0) & (need >= 0.0)):
        return math.inf
    ratio = np.where(need > 0.0, need / np.where(room > 0.0, room, np.inf), 0.0)
    return float(np.sqrt(np.max(ratio)))


def _duration(given: float | None, name: str, phase: str, vd: VerticalDesign) -> float:
    derived = min(RAMP_MAX, RAMP_FRACTION * no_overshoot_bound(vd))
    loaded = 1.05 * shortest_loaded_ramp(vd)
    if derived < loaded:  # a gentler ramp, rising above z0 but not above the hops' highest point
        derived = min(loaded, longest_ramp(vd))
    if given is None:
        return derived
    longest = longest_ramp(vd)
    if given > longest:
        T = given
        top = float(np.max(vd.z0 - (vd.z0 - vd.z_d) * _P + _bottom_acceleration(vd) * T**2 * _H))
        allowed = math.floor(longest * 1000.0) / 1000.0
        raise InfeasibleHop(
            f"{name} = {given:.3f} s lifts the CoM to {top:.4f} m in the {phase}, above the hops' highest point "
            f"z0 + apex = {vd.z0 + vd.apex:.4f} m (the bottom's acceleration ω²z_d − g = {_bottom_acceleration(vd):.2f} "
            f"m/s² is large for the stroke); set {name} to at most {allowed:.3f} s, or unset it ({name}=none) to "
            f"derive {derived:.3f} s"
        )
    return given


def ramp_durations(p: HopParams, vd: VerticalDesign) -> tuple[float, float]:
    """Durations [s] of the start-up and the landing: the given ones, or derived.

    Raises:
        InfeasibleHop: A given duration lifts the CoM above the hops' highest point (the bound is stated).
    """
    return _duration(p.t_startup, "t_startup", "start-up", vd), _duration(p.t_landing, "t_landing", "landing", vd)


def swing_height(p: HopParams, vd: VerticalDesign) -> float:
    """Foot clearance at mid-flight [m]: the given one, or CLEARANCE_RATIO of the flight's CoM rise."""
    return CLEARANCE_RATIO * vd.apex if p.swing_height is None else p.swing_height


def swing_pickup(p: HopParams) -> float:
    """Share of the flight over which the soles are picked up and set down [-]: the given one, or PICKUP_SHARE."""
    return PICKUP_SHARE if p.swing_pickup is None else p.swing_pickup
