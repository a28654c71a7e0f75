"""The start-up and landing ramps and the flight clearance, derived from the design.

The start-up takes the CoM from rest at z₀ (z' = z'' = 0) to the bottom of hop 1 (z_d, 0, a_b), with
a_b = ω²z_d − g > 0 the support dynamics' acceleration there (the landing is the same ramp backwards).
It has one of two shapes, both C² (the ground force is continuous), :class:`Ramp`:

* **One quintic.** With the stroke D = z₀ − z_d, P(s) = 10s³ − 15s⁴ + 6s⁵ and h(s) = s³(1 − s)²/2
  (s = τ/T): z(s) = z₀ − D·P(s) + a_b·T²·h(s), so z ≥ z_d always, and z ≤ z₀ exactly when
  a_b·T²·h(s) ≤ D·P(s) for every s; h/P is largest (1/20) at s → 0, hence the bound T ≤ √(20·D/a_b).
  The derived duration is :data:`RAMP_FRACTION` of that bound, at most :data:`RAMP_MAX`. Where h'' < 0
  (s in (0.355, 0.845)) the quintic decelerates the descent for every T, so for a_b above about 39 m/s²
  (h''(½) = −¼, a stiff bottom: a high δ₁) no quintic keeps the feet loaded.
* **Descent and brake.** Where the quintic of the derived duration leaves less than :data:`LOAD_SHARE` of the
  weight on the feet, two quintics: the acceleration falls smoothly (a smoothstep, zero jerk at both ends)
  from 0 to −A over T₁, then rises smoothly from −A to a_b over T₂. Rest and the bottom fix
  T₁ = T₂·(a_b − A)/A and T₂ = √(D·A / (0.05·a_b·(3a_b + A))), so T = √(D·a_b / (0.05·A·(3a_b + A))).
  The CoM only descends (ż ≤ 0): it stays in [z_d, z₀], and the feet carry at least m·(g − A). The derived
  one has A = :data:`DESCENT_SHARE` × min(a_b, g); a given duration sets A (at most :data:`DESCENT_MAX` ×
  min(a_b, g): :func:`shortest_braked_ramp`).

A given duration takes the quintic while that stays below z₀ and loaded, else the descent and brake
(between :func:`shortest_braked_ramp` and :func:`longest_braked_ramp`), else the quintic up to the hops'
highest point z₀ + apex (:func:`longest_ramp`).

The feet rise in every flight by :data:`CLEARANCE_RATIO` of the CoM's rise (the apex) unless
``swing_height`` is given, picked up over :data:`core.plan.phases.PICKUP_SHARE` of the flight unless
``swing_pickup`` is given. :data:`SWINGS` lists the swings the pipeline tries, in order, where the first
breaks a torque limit in flight (:func:`core.pipeline.design_hop`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.plan.params import HopParams
from core.plan.phases import PICKUP_SHARE
from core.plan.support import VerticalDesign
from robot.errors import InfeasibleHop

__all__ = [
    "CLEARANCE_RATIO",
    "DESCENT_MAX",
    "DESCENT_SHARE",
    "LOAD_SHARE",
    "RAMP_FRACTION",
    "RAMP_MAX",
    "SWINGS",
    "Ramp",
    "RampTooLong",
    "longest_braked_ramp",
    "longest_ramp",
    "ramps",
    "shortest_braked_ramp",
    "swing_height",
    "swing_pickup",
]

#: Share of the no-overshoot bound √(20·D/a_b) that a derived start-up or landing lasts [-].
RAMP_FRACTION = 0.9
#: Longest derived start-up or landing [s].
RAMP_MAX = 1.0
#: Shortest quintic of a descent-and-brake ramp [s]: a stroke of micrometres gives shorter ones, then one quintic.
SHORTEST_PIECE = 1e-3
#: Least share of the weight that a derived quintic leaves on the feet [-]; below it, the descent and brake (which
#: leaves 1 − DESCENT_SHARE·min(a_b, g)/g, at least a half). A foot carrying little weight has a ZMP that small
#: model errors move far: at δ₁ 1.8 Hz (z₀ 0.38, z_d 0.35 m) the quintic left 7 %, and the true ZMP left the sole.
LOAD_SHARE = 0.5
#: Share of min(a_b, g) that the derived descent-and-brake ramp accelerates downwards with [-].
DESCENT_SHARE = 0.5
#: Largest share of min(a_b, g) that a given descent-and-brake duration may ask for [-] (the feet keep 10 %).
DESCENT_MAX = 0.9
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


@dataclass(frozen=True)
class Ramp:
    """The vertical shape of a start-up (the landing runs it backwards).

    Attributes:
        duration: The whole ramp [s].
        brake: The braking quintic's share of it, T₂ [s]; 0 for one quintic.
        descent: The downward acceleration A where the descent meets the brake [m/s²]; 0 for one quintic.
    """

    duration: float
    brake: float = 0.0
    descent: float = 0.0

    def knots(self, vd: VerticalDesign) -> tuple[tuple[float, float, float, float], ...]:
        """The start-up's (time [s], z [m], ż [m/s], z'' [m/s²]) from rest at z₀ to the bottom; a quintic joins each two."""
        top, bottom = (0.0, vd.z0, 0.0, 0.0), (self.duration, vd.z_d, 0.0, _bottom_acceleration(vd))
        if self.brake == 0.0:
            return top, bottom
        t1 = self.duration - self.brake
        join = (t1, vd.z0 - 0.15 * self.descent * t1**2, -0.5 * self.descent * t1, -self.descent)
        return top, join, bottom


def _braked(vd: VerticalDesign, descent: float) -> Ramp:
    """The descent-and-brake ramp with downward acceleration ``descent`` (A [m/s²], below a_b)."""
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    brake = math.sqrt(D * descent / (0.05 * a_b * (3.0 * a_b + descent)))
    return Ramp(brake * a_b / descent, brake, descent)


def _braked_lasting(vd: VerticalDesign, T: float) -> Ramp:
    """The descent-and-brake ramp lasting ``T`` [s]: A solves A² + 3a_b·A − 20·D·a_b/T² = 0 (its stable root)."""
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    c = 20.0 * D * a_b / T**2
    descent = 2.0 * c / (3.0 * a_b + math.sqrt(9.0 * a_b**2 + 4.0 * c))
    return Ramp(T, T * descent / a_b, descent)


def shortest_braked_ramp(vd: VerticalDesign) -> float:
    """Shortest descent-and-brake ramp [s]: A at DESCENT_MAX × min(a_b, g)."""
    return _braked(vd, DESCENT_MAX * min(_bottom_acceleration(vd), vd.g)).duration


def _well_posed(ramp: Ramp) -> bool:
    """Whether both quintics of a descent-and-brake ramp last at least :data:`SHORTEST_PIECE`."""
    return min(ramp.brake, ramp.duration - ramp.brake) >= SHORTEST_PIECE * (1.0 - 1e-9)


def _quintic_load(vd: VerticalDesign, T: float) -> float:
    """The least share of the weight [-] that the single quintic of duration ``T`` [s] leaves on the feet."""
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    return float(np.min(vd.g - D * _P2 / T**2 + a_b * _H2)) / vd.g


def _derived_ramp(vd: VerticalDesign, derive: str = "T_f") -> Ramp:
    """The quintic where it leaves LOAD_SHARE of the weight on the feet, else the descent and brake.

    The brake lengthens with A; where even A = DESCENT_MAX × min(a_b, g) gives one under SHORTEST_PIECE, a quintic
    that keeps the feet loaded at all is taken. ``derive``: the design's derived parameter (the refusal advises
    z_d or δ₁ only where both are given).

    Raises:
        InfeasibleHop: No shape keeps the feet loaded (a stroke too short for its bottom's acceleration).
    """
    derived = min(RAMP_MAX, RAMP_FRACTION * no_overshoot_bound(vd))
    load = _quintic_load(vd, derived)
    if load >= LOAD_SHARE:
        return Ramp(derived)
    top = min(_bottom_acceleration(vd), vd.g)
    for share in (DESCENT_SHARE, DESCENT_MAX):
        braked = _braked(vd, share * top)
        if _well_posed(braked):
            return braked
    if load > 0.0:
        return Ramp(derived)
    raise InfeasibleHop(_stroke_too_short(vd, derive))


def _longest_brake(D: float, a_b: float, g: float) -> float:
    """The longest brake T₂ [s] of a descent and brake over stroke ``D`` [m] into acceleration ``a_b`` [m/s²]."""
    A = DESCENT_MAX * min(a_b, g)
    return math.sqrt(D * A / (0.05 * a_b * (3.0 * a_b + A)))


def _stroke_too_short(vd: VerticalDesign, derive: str) -> str:
    """Why no start-up reaches this bottom, and a z_d or a δ₁ whose brake lasts SHORTEST_PIECE (both checked).

    Where z_d or δ₁ is ``derive``d, no bound of either is advised (the other's bound would move the derived one).
    """
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    reason = (
        f"no start-up reaches the bottom of hop 1 with the feet loaded: its acceleration ω²z_d − g = {a_b:.2f} m/s² "
        f"over a stroke z0 − z_d = {1000.0 * D:.3f} mm would need a brake under {1000.0 * SHORTEST_PIECE:.0f} ms "
        "(a single quintic leaves the ground)"
    )
    if derive != "T_f":
        return (
            f"{reason}; {derive} is derived here (derive={derive}), so no bound of z_d or δ₁ is advised: with "
            "derive=T_f this message gives the z_d or the δ₁ that plans"
        )
    advice = []
    needed = (
        SHORTEST_PIECE**2 * 0.05 * a_b * (3.0 * a_b + DESCENT_MAX * min(a_b, vd.g)) / (DESCENT_MAX * min(a_b, vd.g))
    )
    z_d = math.floor((vd.z0 - needed) * 1e4) / 1e4  # a lower z_d also lowers a_b: a longer brake still
    if z_d > vd.z_star and _longest_brake(vd.z0 - z_d, vd.omega**2 * z_d - vd.g, vd.g) >= SHORTEST_PIECE:
        advice.append(f"lower z_d to at most {z_d:.4f} m")
    A = DESCENT_MAX * vd.g  # a_b ≤ (−A + √(A² + 240·D·A/b²))/6 keeps the brake ≥ b where a_b ≥ g
    a_max = (-A + math.sqrt(A**2 + 240.0 * D * A / SHORTEST_PIECE**2)) / 6.0
    delta_1 = math.floor(math.sqrt((a_max + vd.g) / vd.z_d) / (2.0 * math.pi) * 1e3) / 1e3
    omega = 2.0 * math.pi * delta_1
    if omega**2 * vd.z_d > vd.g and _longest_brake(D, omega**2 * vd.z_d - vd.g, vd.g) >= SHORTEST_PIECE:
        advice.append(f"lower δ₁ to at most {delta_1:.3f} Hz")
    return reason + (f"; {' or '.join(advice)}" if advice else "")


def longest_braked_ramp(vd: VerticalDesign) -> float:
    """Longest descent-and-brake ramp [s]: the longer, the shorter its brake, T₂ = T·A/a_b ≥ SHORTEST_PIECE.

    With k = 20·D·a_b, T₂ = 2k / (a_b·(3a_b·T + √(9a_b²T² + 4k))) falls with T; T₂ = b at
    T = (M² − 4k) / (6·M·a_b), M = 2k / (a_b·b).
    """
    D, a_b = vd.z0 - vd.z_d, _bottom_acceleration(vd)
    k = 20.0 * D * a_b
    M = 2.0 * k / (a_b * SHORTEST_PIECE)
    return (M**2 - 4.0 * k) / (6.0 * M * a_b)


class RampTooLong(InfeasibleHop):
    """A given start-up or landing duration is too long for either shape.

    The message states why, without advice: :func:`core.plan.planner.plan_hop` adds a duration that it has
    checked plans (the shapes' bound ``allowed`` keeps z, not yet the ramp's ZMP on the sole).

    Attributes:
        name: "t_startup" or "t_landing".
        allowed: The longest duration either shape allows [s].
        derived: The derived duration [s].
    """

    def __init__(self, message: str, name: str, allowed: float, derived: float) -> None:
        super().__init__(message)
        self.name, self.allowed, self.derived = name, allowed, derived


def _given_ramp(given: float, vd: VerticalDesign, name: str, phase: str) -> Ramp:
    """The ramp of a given duration [s]: see the module's docstring for which shape.

    A quintic that does not keep the feet loaded is returned as such: the plan's check names what fails and
    advises a duration that plans.

    Raises:
        RampTooLong: The duration is too long for either shape (the bound is stated).
    """
    if given <= no_overshoot_bound(vd) and _quintic_load(vd, given) > 0.0:
        return Ramp(given)
    braked = _braked_lasting(vd, given)
    if given >= shortest_braked_ramp(vd) and _well_posed(braked):  # up to longest_braked_ramp: the brake's bound
        return braked
    longest = longest_ramp(vd)
    if given <= longest:
        return Ramp(given)  # a quintic rising above z0, or one the plan's check refuses with advice that works
    T = given
    top = float(np.max(vd.z0 - (vd.z0 - vd.z_d) * _P + _bottom_acceleration(vd) * T**2 * _H))
    allowed = math.floor(max(longest, longest_braked_ramp(vd)) * 1000.0) / 1000.0
    raise RampTooLong(
        f"{name} = {given:.3f} s is too long for the {phase}: as one quintic it lifts the CoM to {top:.4f} m, above "
        f"the hops' highest point z0 + apex = {vd.z0 + vd.apex:.4f} m, and a descent and brake would brake in under "
        f"{1000.0 * SHORTEST_PIECE:.0f} ms (the bottom's acceleration ω²z_d − g = {_bottom_acceleration(vd):.2f} "
        f"m/s²); either shape allows at most {allowed:.3f} s",
        name,
        allowed,
        _derived_ramp(vd).duration,
    )


def ramps(p: HopParams, vd: VerticalDesign) -> tuple[Ramp, Ramp]:
    """The start-up's and the landing's shapes: of the given durations, or derived.

    Raises:
        RampTooLong: A given duration is too long for either shape (the bound is stated).
        InfeasibleHop: No shape reaches the bottom with the feet loaded (:func:`_derived_ramp`).
    """
    derived = _derived_ramp(vd, p.derive)
    start = derived if p.t_startup is None else _given_ramp(p.t_startup, vd, "t_startup", "start-up")
    landing = derived if p.t_landing is None else _given_ramp(p.t_landing, vd, "t_landing", "landing")
    return start, landing


def swing_height(p: HopParams, vd: VerticalDesign) -> float:
    """Foot clearance at mid-flight [m]: the given one, or CLEARANCE_RATIO of the flight's CoM rise."""
    return CLEARANCE_RATIO * vd.apex if p.swing_height is None else p.swing_height


def swing_pickup(p: HopParams) -> float:
    """Share of the flight over which the soles are picked up and set down [-]: the given one, or PICKUP_SHARE."""
    return PICKUP_SHARE if p.swing_pickup is None else p.swing_pickup
