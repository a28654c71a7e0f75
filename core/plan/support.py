"""Closed forms of one support phase (eqs. 4-18) and of the coupling with a ballistic flight.

Vertical: z'' = ω²z − g, so with z* = g/ω² the offset u = z − z* obeys u'' = ω²u. A bottom (ż = 0 at
z = z_d) exists only for z_d > z*, and then (eq. 10, minus sign) ż₀ = −√((z₀ − z_d)(ω²z₀ − 2g + ω²z_d))
and (eq. 8) T_s = (2/ω)·atanh(ż₀ω/(g − ω²z₀)). On level ground the flight is ballistic from z₀ back
to z₀, so T_f = 2|ż₀|/g: z_d, T_f and δ₁ are coupled once z₀ is fixed.

Horizontal: x'' = ω²(x − X_zmp) with a constant ZMP (eqs. 11-18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.plan.params import MIN_FLIGHT
from robot.errors import InfeasibleHop, InvalidParameter

__all__ = [
    "HorizontalDesign",
    "VerticalDesign",
    "derive_vertical",
    "flight_time_for_bottom",
    "horizontal_design",
    "speed_ratio",
    "v_m_for_touchdown_speed",
    "x0_for_zmp",
    "zmp_for_x0",
]


@dataclass(frozen=True)
class VerticalDesign:
    """The vertical support motion and the flight it implies.

    Attributes:
        z0: Touch-down and lift-off CoM height [m].
        z_d: Lowest CoM height [m].
        delta_1: Resonance frequency [Hz].
        omega: ω = 2π·δ₁ [rad/s].
        zdot0: Touch-down vertical CoM speed, negative (eq. 10, minus sign) [m/s].
        T_s: Support period (eq. 8) [s].
        T_f: Flight time 2|ż₀|/g [s].
        g: Gravitational acceleration [m/s²].
    """

    z0: float
    z_d: float
    delta_1: float
    omega: float
    zdot0: float
    T_s: float
    T_f: float
    g: float

    @property
    def z_star(self) -> float:
        """Equilibrium height g/ω² of z'' = ω²z − g [m]."""
        return self.g / self.omega**2

    @property
    def apex(self) -> float:
        """Height of the flight apex above z₀, ż₀²/(2g) [m]."""
        return self.zdot0**2 / (2.0 * self.g)


def _up(x: float) -> str:
    """``x`` to 3 decimals, rounded up: a bound to go above (any value past the printed one is past ``x``)."""
    return f"{math.ceil(round(x * 1000.0, 6)) / 1000.0:.3f}"


def _down(x: float) -> str:
    """``x`` to 3 decimals, rounded down: a bound to stay below."""
    return f"{math.floor(round(x * 1000.0, 6)) / 1000.0:.3f}"


def _hz(omega: float) -> float:
    return omega / (2.0 * math.pi)


def derive_vertical(z0: float, z_d: float, delta_1: float, T_f: float, g: float, derive: str) -> VerticalDesign:
    """Compute the vertical design, deriving one of (T_f, z_d, δ₁) from the other two.

    Args:
        z0: Touch-down CoM height [m].
        z_d: Lowest CoM height [m] (ignored when derived).
        delta_1: Resonance frequency [Hz] (ignored when derived).
        T_f: Flight time [s] (ignored when derived).
        g: Gravitational acceleration [m/s²].
        derive: "T_f", "z_d" or "delta_1".

    Raises:
        InfeasibleHop: When the condition of a bottom (z_d > g/ω²), of z_d < z₀, or of a real
            derived value fails; the message gives the numbers and a feasible direction.
    """
    if derive == "z_d":
        omega = 2.0 * math.pi * delta_1
        z_star = g / omega**2
        speed = g * T_f / 2.0
        # Both refusals below clear where z0 − g/ω² > speed/ω: z0 above that, or ω above the root of
        # z0·ω² − speed·ω − g = 0 (the given T_f's own lift-off speed).
        z0_needed = _up(z_star + speed / omega)
        delta_needed = _up(_hz((speed + math.sqrt(speed**2 + 4.0 * z0 * g)) / (2.0 * z0)))
        if z0 <= z_star:
            raise InfeasibleHop(
                f"z0 = {z0:.3f} m is not above g/ω² = {z_star:.3f} m at δ₁ = {delta_1:.3f} Hz: "
                f"no z_d gives a bottom; raise z0 above {z0_needed} m or δ₁ above {delta_needed} Hz (for the "
                f"lift-off speed of T_f = {T_f:.3f} s)"
            )
        radicand = (z0 - z_star) ** 2 - (speed / omega) ** 2
        if radicand <= 0.0:
            t_max = 2.0 * omega * (z0 - z_star) / g
            shorter = f"T_f must stay below {_down(t_max)} s, or " if t_max > MIN_FLIGHT + 1e-3 else ""
            raise InfeasibleHop(
                f"T_f = {T_f:.3f} s needs a lift-off speed {speed:.3f} m/s that z0 = {z0:.3f} m "
                f"cannot give at δ₁ = {delta_1:.3f} Hz: derived z_d has no real solution; "
                f"{shorter}raise z0 above {z0_needed} m or δ₁ above {delta_needed} Hz"
            )
        z_d = z_star + math.sqrt(radicand)
    elif derive == "delta_1":
        if not z_d < z0:
            raise InfeasibleHop(_no_stroke(z0, z_d))
        speed = g * T_f / 2.0
        omega = math.sqrt((speed**2 / (z0 - z_d) + 2.0 * g) / (z0 + z_d))
        delta_1 = _hz(omega)
    elif derive == "T_f":
        omega = 2.0 * math.pi * delta_1
    else:
        raise InvalidParameter(f"derive = {derive!r} is not one of T_f, z_d, delta_1")

    z_star = g / omega**2
    if derive == "delta_1" and z_d <= z_star:
        t_min = 2.0 * math.sqrt(g / z_d) * (z0 - z_d) / g
        raise InfeasibleHop(
            f"T_f = {T_f:.3f} s is too short for z0 = {z0:.3f} m and z_d = {z_d:.3f} m: the derived "
            f"δ₁ = {delta_1:.3f} Hz puts g/ω² = {z_star:.3f} m above z_d (the CoM has no bottom); "
            f"T_f must exceed {_up(t_min)} s"
        )
    if not z_d < z0:
        raise InfeasibleHop(_no_stroke(z0, z_d))
    if z_d <= z_star:
        higher_z_d = f"z_d above {_up(z_star)} m or " if float(_up(z_star)) < z0 else ""  # z_d stays below z0
        raise InfeasibleHop(
            f"z_d = {z_d:.3f} m is below g/ω² = {z_star:.3f} m at δ₁ = {delta_1:.3f} Hz: the CoM has no bottom; "
            f"raise {higher_z_d}δ₁ above {_up(_hz(math.sqrt(g / z_d)))} Hz"
        )
    zdot0 = -math.sqrt((z0 - z_d) * (omega**2 * z0 - 2.0 * g + omega**2 * z_d))
    # Eq. (8), T_s = (2/ω)·atanh(ż₀ω/(g − ω²z₀)), written as (2/ω)·acosh((z₀ − z*)/(z_d − z*)): the same
    # value, and well-conditioned when z_d approaches z* (where the atanh argument rounds to 1).
    T_s = 2.0 / omega * math.acosh((z0 - z_star) / (z_d - z_star))
    return VerticalDesign(
        z0=z0, z_d=z_d, delta_1=delta_1, omega=omega, zdot0=zdot0, T_s=T_s, T_f=2.0 * abs(zdot0) / g, g=g
    )


@dataclass(frozen=True)
class HorizontalDesign:
    """One support phase's horizontal motion in its sole frame (eqs. 15-18).

    Attributes:
        x0: CoM x at touch-down [m].
        x_d: CoM x at lift-off, x₀ + v_m·T_s (eq. 16) [m].
        X_zmp: The constant ZMP (eq. 18) [m].
        xdot0: Touch-down forward speed (eq. 15) [m/s].
        xdot_e: Lift-off forward speed [m/s].
        v_m: Average forward speed [m/s].
    """

    x0: float
    x_d: float
    X_zmp: float
    xdot0: float
    xdot_e: float
    v_m: float


def _sinh_pair(omega: float, T_s: float, t_mx: float) -> tuple[float, float]:
    return math.sinh(omega * (T_s - t_mx)), math.sinh(omega * t_mx)


def zmp_for_x0(x0: float, v_m: float, omega: float, T_s: float, t_mx: float) -> float:
    """ZMP of eq. (18) for touch-down CoM x₀ [m], with t_mx absolute [s]."""
    s1, s2 = _sinh_pair(omega, T_s, t_mx)
    x_d = x0 + v_m * T_s
    return (x0 * s1 + x_d * s2) / (s1 + s2)


def flight_time_for_bottom(z0: float, z_d: float, delta_1: float, g: float) -> float | None:
    """The longest T_f [s], to the millisecond below, whose derived bottom (``derive="z_d"``) is at least ``z_d``.

    The bottom rises as the lift-off speed g·T_f/2 falls (:func:`derive_vertical`'s closed form); None when no T_f
    of at least :data:`MIN_FLIGHT` puts it that high (``z_d`` at or above z0, or at or below g/ω²).
    """
    try:
        t_f = derive_vertical(z0, z_d, delta_1, MIN_FLIGHT, g, "T_f").T_f
    except InfeasibleHop:
        return None
    t_f = math.floor(round(t_f * 1000.0, 6)) / 1000.0
    return t_f if t_f >= MIN_FLIGHT else None


def x0_for_zmp(X_zmp: float, v_m: float, omega: float, T_s: float, t_mx: float) -> float:
    """Touch-down CoM x₀ [m] that puts the ZMP of eq. (18) at ``X_zmp`` [m]."""
    s1, s2 = _sinh_pair(omega, T_s, t_mx)
    return X_zmp - v_m * T_s * s2 / (s1 + s2)


def horizontal_design(x0: float, v_m: float, omega: float, T_s: float, t_mx: float) -> HorizontalDesign:
    """Design one support phase's horizontal motion (eqs. 15, 16, 18).

    Args:
        x0: CoM x at touch-down in the sole frame [m].
        v_m: Average forward speed [m/s].
        omega: ω [rad/s].
        T_s: Support period [s].
        t_mx: Instant of minimum speed, absolute [s] (0 < t_mx < T_s).
    """
    s1, s2 = _sinh_pair(omega, T_s, t_mx)
    X = zmp_for_x0(x0, v_m, omega, T_s, t_mx)
    xdot0 = omega * v_m * T_s * math.cosh(omega * t_mx) / (s1 + s2)
    return HorizontalDesign(
        x0=x0, x_d=x0 + v_m * T_s, X_zmp=X, xdot0=xdot0, xdot_e=xdot0 * speed_ratio(omega, T_s, t_mx), v_m=v_m
    )


def speed_ratio(omega: float, T_s: float, t_mx: float) -> float:
    """Lift-off over touch-down forward speed, cosh(ω(T_s − t_mx))/cosh(ω t_mx) (1 at t_mx = T_s/2)."""
    return math.cosh(omega * (T_s - t_mx)) / math.cosh(omega * t_mx)


def v_m_for_touchdown_speed(xdot0: float, omega: float, T_s: float, t_mx: float) -> float:
    """Average speed v_m [m/s] of the support phase whose touch-down speed (eq. 15) is ``xdot0`` [m/s]."""
    s1, s2 = _sinh_pair(omega, T_s, t_mx)
    return xdot0 * (s1 + s2) / (omega * T_s * math.cosh(omega * t_mx))


def _no_stroke(z0: float, z_d: float) -> str:
    """The refusal of a z_d [m] not below z0 [m], with the two ways out (bounds rounded in the advice's direction)."""
    return (
        f"z_d = {z_d:.3f} m is not below z0 = {z0:.3f} m: the CoM has no downward stroke; lower z_d below "
        f"{_down(z0)} m or raise z0 above {_up(z_d)} m"
    )
