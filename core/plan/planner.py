"""The analytic hop planner: six parameters in, a complete CoM/ZMP/foot plan out.

The motion, as in the paper's experiment (Fig. 9):

``rest → start-up → support₁ → flight₁ → support₂ → … → flight_N → landing → rest``

* **Support** (eqs. 4-18): z'' = ω²z − g with ω = 2π·δ₁ and x'' = ω²(x − X_zmp) with a constant ZMP.
  Hop 1 is designed as a full support phase from its (virtual) touch-down at x₀ but is entered at its
  bottom (z = z_d, ż = 0): the robot starts from standing still, so the first thing it does is push
  off, as in Fig. 9 (rest, then lift-off).
* **Flight**: ballistic, x-momentum conserved, z a parabola from z₀ back to z₀ (T_f = 2|ż₀|/g). The
  feet swing from the lift-off foothold to the next with a quintic in x and a degree-6 bump of height
  ``swing_height`` in z (zero velocity and acceleration at both ends).
* **Chaining** (C¹ at every boundary): each touch-down speed equals the previous lift-off speed.
  Eq. (15) shows ẋ₀ does not depend on x₀, so the foot placement is free: from hop 2 on the foot is
  placed so that X_zmp falls at the centre of the support polygon (for t_mx = ½ this is the paper's
  cyclic x₀ = −x_d). With t_mx ≠ ½ each hop's speed is the previous one's times
  cosh(ω(T_s − t_mx))/cosh(ω t_mx), and its v_m follows from (15).
* **Start-up** (C²): a quintic in x and z from rest (CoM still, over the ZMP) to the bottom state of
  hop 1 (position, velocity, and the support dynamics' acceleration, so the ZMP is continuous). The
  rest position is x_b − ẋ_b·t_startup/2 behind the bottom state, the standing height is z₀.
* **Landing**: after the last touch-down the CoM follows the support dynamics down to z_d (the springs
  take the impact as in every hop), then a quintic brings it to rest at z₀ (C² into rest). The landing
  foothold is placed so that the landing ZMP and the final rest CoM sit symmetrically about the
  polygon's centre.

The ZMP of the start-up and the landing quintics, and z'' + g > 0 (the feet stay loaded), are checked
on a dense grid; every condition that fails raises :class:`InfeasibleHop` with its numbers.
"""

from __future__ import annotations

import math

import numpy as np

from core.plan.hop_plan import Derived, HopPlan, HopSummary, PhaseInfo
from core.plan.params import HopParams
from core.plan.samples import PHASES, angular_momentum_profile
from core.plan.support import (
    HorizontalDesign,
    VerticalDesign,
    derive_vertical,
    horizontal_design,
    speed_ratio,
    v_m_for_touchdown_speed,
    x0_for_zmp,
)
from core.plan.trajectory import PiecewiseTrajectory, Segment, hyperbolic, polynomial, quintic, swing_bump
from robot.errors import InfeasibleHop

__all__ = ["Derived", "HopPlan", "HopSummary", "PhaseInfo", "plan_hop"]

REST, STARTUP, SUPPORT, FLIGHT, LANDING = range(len(PHASES))
_CHECK_POINTS = 400
_OVERSHOOT = 1e-3  # [m] start-up/landing CoM height above z0 that draws a warning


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


def _state(row: np.ndarray, tau: float, omega: float) -> tuple[float, float, float]:
    """Position, velocity, acceleration of one coefficient row at local time ``tau`` [s]."""
    c = row.tolist()
    p = v = a = 0.0
    for k in range(7, -1, -1):  # Horner
        p = p * tau + c[k]
        if k >= 1:
            v = v * tau + k * c[k]
        if k >= 2:
            a = a * tau + k * (k - 1) * c[k]
    ch, sh = math.cosh(omega * tau), math.sinh(omega * tau)
    return p + c[8] * ch + c[9] * sh, v + omega * (c[8] * sh + c[9] * ch), a + omega**2 * (c[8] * ch + c[9] * sh)


def _check_zmp_inside(kind: str, X: float, foot: float, p: HopParams, hop: int) -> None:
    back, front = p.sole_x
    if not back <= X - foot <= front:
        edge = back if X - foot < back else front
        raise InfeasibleHop(
            f"X_zmp = {X - foot:.3f} m of {kind} {hop} lies outside the support polygon "
            f"[{back:.3f}, {front:.3f}] m by {abs(X - foot - edge):.3f} m"
        )


def _hop1_zmp_hint(p: HopParams, T_s: float, omega: float, t_mx: float) -> str:
    lo = x0_for_zmp(p.sole_x[0], p.v_m, omega, T_s, t_mx)
    hi = x0_for_zmp(p.sole_x[1], p.v_m, omega, T_s, t_mx)
    return f"; x0 must lie in [{lo:.3f}, {hi:.3f}] m at v_m = {p.v_m:.3f} m/s"


def plan_hop(params: HopParams) -> HopPlan:
    """Plan the whole motion of ``params``.

    Raises:
        InfeasibleHop: When a condition of the method fails (see :mod:`core.plan.support` and the checks of
            the ZMP and of the contact in the start-up and the landing).
    """
    p = params
    vd = derive_vertical(p.z0, p.z_d, p.delta_1, p.T_f, p.g, p.derive)
    omega, T_s, T_f = vd.omega, vd.T_s, vd.T_f
    t_mx = p.t_mx * T_s
    centre = 0.5 * (p.sole_x[0] + p.sole_x[1])
    warnings: list[str] = []

    # Horizontal designs in each sole frame, chained by momentum continuity.
    designs: list[HorizontalDesign] = [horizontal_design(p.x0, p.v_m, omega, T_s, t_mx)]
    try:
        _check_zmp_inside("hop", designs[0].X_zmp, 0.0, p, 1)
    except InfeasibleHop as error:
        raise InfeasibleHop(str(error) + _hop1_zmp_hint(p, T_s, omega, t_mx)) from None
    for _ in range(p.hops):  # hops 2..N, then the landing
        xdot0 = designs[-1].xdot_e
        v_m = v_m_for_touchdown_speed(xdot0, omega, T_s, t_mx)
        designs.append(horizontal_design(x0_for_zmp(centre, v_m, omega, T_s, t_mx), v_m, omega, T_s, t_mx))
    # Landing: place the foot so the landing ZMP and the final rest CoM are symmetric about the centre.
    land = designs[-1]
    half = 0.5 * T_s
    bottom_rel = hyperbolic(land.X_zmp, land.x0, land.xdot0, omega)
    x_b_rel, xdot_b_land, _ = _state(bottom_rel, half, omega)
    beta = x_b_rel - land.X_zmp
    X_land = centre - 0.5 * (beta + 0.5 * xdot_b_land * p.t_landing)
    designs[-1] = horizontal_design(x0_for_zmp(X_land, land.v_m, omega, T_s, t_mx), land.v_m, omega, T_s, t_mx)

    segments: list[Segment] = []
    t = 0.0

    def add(phase: int, duration: float, rows: np.ndarray, hop: int, contact: bool = True) -> None:
        nonlocal t
        if duration > 0.0:
            segments.append(Segment(phase, t, t + duration, rows, hop, contact))
            t += duration

    # Hop 1, entered at its bottom.
    h1 = designs[0]
    x_row = hyperbolic(h1.X_zmp, h1.x0, h1.xdot0, omega)
    z_row = hyperbolic(vd.z_star, p.z0, vd.zdot0, omega)
    xb, vxb, axb = _state(x_row, half, omega)
    zb, vzb, azb = _state(z_row, half, omega)
    x_rest = xb - 0.5 * vxb * p.t_startup
    rest_rows = np.vstack([polynomial(x_rest), polynomial(p.z0), polynomial(0.0), polynomial(0.0)])
    add(REST, p.t_rest, rest_rows, 0)
    startup_rows = np.vstack(
        [
            quintic(x_rest, 0.0, 0.0, xb, vxb, axb, p.t_startup),
            quintic(p.z0, 0.0, 0.0, zb, vzb, azb, p.t_startup),
            polynomial(0.0),
            polynomial(0.0),
        ]
    )
    add(STARTUP, p.t_startup, startup_rows, 0)

    summaries: list[HopSummary] = []
    foot = 0.0
    x_world, xdot, zdot = xb, vxb, vzb
    for k, design in enumerate(designs):
        last = k == len(designs) - 1
        if k == 0:
            duration, z_start = half, zb
        else:
            x_world, xdot, zdot, z_start = foot + design.x0, design.xdot0, vd.zdot0, p.z0
            duration = half if last else T_s
        rows = _support_rows(x_world, xdot, foot + design.X_zmp, z_start, zdot, foot, vd)
        t_start = t
        add(LANDING if last else SUPPORT, duration, rows, k + 1)
        summaries.append(
            HopSummary(
                index=k + 1,
                kind="landing" if last else "support",
                t_start=t_start,
                t_end=t,
                foot_x=foot,
                x0=design.x0,
                X_zmp_in_sole=design.X_zmp,
                X_zmp=foot + design.X_zmp,
                xdot0=design.xdot0,
                xdot_liftoff=design.xdot_e,
                v_m=design.v_m,
            )
        )
        end_x, end_vx, end_ax = _state(rows[0], duration, omega)
        end_z, end_vz, end_az = _state(rows[1], duration, omega)
        if last:
            x_end = foot + 2.0 * centre - design.X_zmp
            landing_rows = np.vstack(
                [
                    quintic(end_x, end_vx, end_ax, x_end, 0.0, 0.0, p.t_landing),
                    quintic(end_z, end_vz, end_az, p.z0, 0.0, 0.0, p.t_landing),
                    polynomial(foot),
                    polynomial(0.0),
                ]
            )
            add(LANDING, p.t_landing, landing_rows, k + 1)
            add(REST, p.t_rest, np.vstack([polynomial(x_end), polynomial(p.z0), polynomial(foot), polynomial(0.0)]), 0)
            break
        # Flight to the next foothold.
        nxt = designs[k + 1]
        x_td = end_x + end_vx * T_f
        next_foot = x_td - nxt.x0
        flight_rows = np.vstack(
            [
                polynomial(end_x, end_vx),
                polynomial(end_z, end_vz, -0.5 * p.g),
                quintic(foot, 0.0, 0.0, next_foot, 0.0, 0.0, T_f),
                swing_bump(p.swing_height, T_f),
            ]
        )
        add(FLIGHT, T_f, flight_rows, k + 1, contact=False)
        foot = next_foot

    trajectory = PiecewiseTrajectory(tuple(segments), omega)
    for s in summaries:
        try:
            _check_zmp_inside("landing" if s.kind == "landing" else "hop", s.X_zmp, s.foot_x, p, s.index)
        except InfeasibleHop as error:
            ratio = speed_ratio(omega, T_s, t_mx)
            raise InfeasibleHop(
                f"{error}: the touch-down speed is {s.xdot0:.3f} m/s (×{ratio:.3f} per hop at t_mx = {p.t_mx:.3f}); "
                f"lengthen t_landing, lower v_m or bring t_mx closer to 0.5"
            ) from None
        margin = min(s.X_zmp_in_sole - p.sole_x[0], p.sole_x[1] - s.X_zmp_in_sole)
        if margin < p.zmp_margin:
            warnings.append(f"ZMP margin of {s.kind} {s.index} is {margin:.3f} m, below {p.zmp_margin:.3f} m")
    _check_quintics(trajectory, summaries, p, warnings)
    _check_angular_momentum(trajectory, p)
    if abs(p.t_mx - 0.5) > 1e-12 and p.hops > 1 and summaries[0].xdot0 != 0.0:
        ratio = speed_ratio(omega, T_s, t_mx)
        warnings.append(f"t_mx = {p.t_mx:.3f} ≠ 0.5: the forward speed changes by ×{ratio:.3f} per hop")

    given = {"T_f": p.T_f, "z_d": p.z_d, "delta_1": p.delta_1}[p.derive]
    derived = Derived(
        omega=omega,
        zdot0=vd.zdot0,
        T_s=T_s,
        T_f=T_f,
        z_d=vd.z_d,
        delta_1=vd.delta_1,
        z_star=vd.z_star,
        apex=vd.apex,
        t_mx_abs=t_mx,
        derive=p.derive,
        given=given,
        duration=trajectory.duration,
    )
    phases = tuple(PhaseInfo(PHASES[s.phase], s.t_start, s.t_end, s.hop) for s in segments)
    return HopPlan(p, derived, tuple(summaries), phases, trajectory, tuple(warnings))


def _check_quintics(
    trajectory: PiecewiseTrajectory, summaries: list[HopSummary], p: HopParams, warnings: list[str]
) -> None:
    """Check the ZMP and the contact force on a dense grid of the start-up and landing quintics."""
    for seg in trajectory.segments:
        if seg.phase not in (STARTUP, LANDING) or seg.coeffs[1, 8] != 0.0:  # the support-dynamics part
            continue
        name = "start-up" if seg.phase == STARTUP else "landing"
        tt = np.linspace(seg.t_start, seg.t_end, _CHECK_POINTS)
        pos, _, acc, _ = trajectory.evaluate(tt)
        load = acc[:, 1] + p.g
        if np.min(load) <= 0.0:
            i = int(np.argmin(load))
            raise InfeasibleHop(
                f"the feet leave the ground in the {name} at t = {tt[i]:.3f} s (z'' = {acc[i, 1]:.2f} m/s² "
                f"≤ −g); lengthen t_{'startup' if seg.phase == STARTUP else 'landing'}"
            )
        zmp_rel = pos[:, 0] - acc[:, 0] * pos[:, 1] / load - pos[:, 2]
        back, front = p.sole_x
        worst = int(np.argmax(np.maximum(back - zmp_rel, zmp_rel - front)))
        if not back <= zmp_rel[worst] <= front:
            raise InfeasibleHop(
                f"the ZMP leaves the support polygon [{back:.3f}, {front:.3f}] m in the {name}: "
                f"{zmp_rel[worst]:.3f} m at t = {tt[worst]:.3f} s; lengthen "
                f"t_{'startup' if seg.phase == STARTUP else 'landing'} or lower v_m"
            )
        margin = float(np.min(np.minimum(zmp_rel - back, front - zmp_rel)))
        if margin < p.zmp_margin:
            warnings.append(f"ZMP margin in the {name} is {margin:.3f} m, below {p.zmp_margin:.3f} m")
        top = float(np.max(pos[:, 1]))
        if top > p.z0 + _OVERSHOOT:
            duration = "t_startup" if seg.phase == STARTUP else "t_landing"
            warnings.append(
                f"the CoM rises to {top:.4f} m in the {name}, {1000 * (top - p.z0):.1f} mm above z0 = {p.z0:.3f} m "
                f"(the bottom's acceleration ω²z_d − g = {acc[-1 if seg.phase == STARTUP else 0, 1]:.2f} m/s² "
                f"is large for the stroke); a shorter {duration} avoids it"
            )


def _check_angular_momentum(trajectory: PiecewiseTrajectory, p: HopParams) -> None:
    """Refuse a designated L_y that is not 0 at rest or that changes in flight (no external moment there)."""
    if not p.L_y:
        return
    for seg in trajectory.segments:
        if seg.phase not in (REST, FLIGHT):
            continue
        tt = np.unique(np.concatenate([np.linspace(seg.t_start, seg.t_end, 50), [k[0] for k in p.L_y]]))
        tt = tt[(tt >= seg.t_start) & (tt <= seg.t_end)]
        L_y, L_y_dot = angular_momentum_profile(p.L_y, tt)
        if seg.phase == REST and np.any(L_y != 0.0):
            i = int(np.argmax(np.abs(L_y)))
            raise InfeasibleHop(
                f"L_y = {L_y[i]:.4g} kg·m²/s at t = {tt[i]:.3f} s, while the robot stands still: the designated "
                "angular momentum must be 0 at rest"
            )
        if seg.phase == FLIGHT and np.any(L_y_dot[:-1] != 0.0):
            i = int(np.argmax(np.abs(L_y_dot[:-1])))
            raise InfeasibleHop(
                f"L_y changes at {L_y_dot[i]:.4g} N·m at t = {tt[i]:.3f} s in flight {seg.hop}: nothing applies a "
                "moment in flight, so the designated L_y must be constant there"
            )
