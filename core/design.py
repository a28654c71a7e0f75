"""A checked design and its report: the verdict, the worst limit, the trunk, the flights' clearance."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.dynamics.rigid import DynamicsCheck
from core.plan.params import HopParams
from core.plan.planner import HopPlan
from core.plan.ramps import SWINGS
from core.refs.angular_momentum import FLIGHT_BOUND, SUPPORT_BOUND, AngularMomentumDesign
from core.refs.joint_refs import JointReferences
from core.verdict import VERDICTS, FlightClearance, TrunkPitch, WorstLimit

__all__ = [
    "MIN_CLEARANCE_RATIO",
    "Design",
    "format_report",
    "trunk_share",
    "trunk_warnings",
    "verdict_line",
    "verdict_of",
]

#: Least clearance of a flight, as a share of the CoM's rise, below which a warning says so [-].
MIN_CLEARANCE_RATIO = 0.5


@dataclass(frozen=True)
class Design:
    """A checked design.

    Attributes:
        params: The parameters, with the robot's mass and sole.
        plan: The CoM/ZMP/foot plan.
        refs: The joint references.
        dynamics: The true-dynamics check.
        warnings: Every non-fatal finding: the planner's, each limit violation, the dynamics'.
        report: The feasibility report, as printed by ``hop-designer check``.
        verdict: "feasible", "feasible with warnings" or "exceeds limits" (:data:`core.verdict.VERDICTS`).
        worst_limit: The limit exceeded by the largest ratio (position, speed, torque or spring deflection), or None.
        clearances: The soles' clearance of every flight against the CoM's rise (by forward kinematics).
        trunk: The trunk pitch in support and flight and at every touch-down [deg].
        L_y_mode: "upright" (L_y designed for an upright trunk) or "given" (the parameters' knots; none: 0).
        angular_momentum: The designed L_y profile (``L_y_mode`` "upright"), else None.
        swing: Which of :data:`core.plan.ramps.SWINGS` the flights use (0: the first; the pipeline takes a
            gentler one where the first breaks a torque limit in flight), or -1 when ``swing_height`` or
            ``swing_pickup`` is given.
        finer: The same motion at :func:`core.pipeline.design_hop`'s ``limits_rate_hz`` where it was read there
            too (its references, dynamics and findings), else None.
        zmp_chosen: Whether :func:`core.pipeline.design_hop` placed the supports' ZMP away from the sole's
            centre (``params.zmp_x``, :data:`core.pipeline.ZMP_PLACES`) because only there the design is clean.
    """

    params: HopParams
    plan: HopPlan
    refs: JointReferences
    dynamics: DynamicsCheck
    warnings: tuple[str, ...]
    report: str
    verdict: str
    worst_limit: WorstLimit | None
    clearances: tuple[FlightClearance, ...]
    trunk: TrunkPitch
    L_y_mode: str
    angular_momentum: AngularMomentumDesign | None
    swing: int = 0
    finer: Design | None = None
    zmp_chosen: bool = False

    @property
    def finer_reading(self) -> tuple[JointReferences, DynamicsCheck] | None:
        """The references and dynamics of :attr:`finer` (what an export lists beside its own), or None."""
        return None if self.finer is None else (self.finer.refs, self.finer.dynamics)

    @property
    def within_limits(self) -> bool:
        """Whether no joint position, speed or torque limit is broken and every spring stays within its deflection."""
        return self.worst_limit is None


def format_report(
    plan: HopPlan,
    refs: JointReferences,
    dyn: DynamicsCheck,
    warnings: tuple[str, ...],
    worst: WorstLimit | None = None,
    clearances: tuple[FlightClearance, ...] = (),
    trunk: TrunkPitch | None = None,
    swing: int = -1,
    lift_off_taper_s: float = 0.0,
    read_at_hz: float | None = None,
    zmp_chosen: bool = False,
) -> str:
    """Return the feasibility report: derived values, accuracy, true dynamics, trunk and flights, then the verdict.

    With ``read_at_hz``, the trunk, the clearances, the warnings and the verdict are those of the same motion at
    that rate (:func:`core.pipeline.design_hop`'s ``limits_rate_hz``), and a line says so. ``zmp_chosen``: the
    ZMP's place (``zmp_x``) is the pipeline's choice (:attr:`Design.zmp_chosen`), and the report says why.
    """
    d = plan.derived
    if swing < 0:
        given = plan.params.swing_height is not None or plan.params.swing_pickup is not None
        how = "given" if given else "derived"
    else:
        how = f"swing {swing + 1} of {len(SWINGS)}" + (", the first broke a torque limit in flight" if swing else "")
    lines = [
        f"derived: ω = {d.omega:.4f} rad/s, ż₀ = {d.zdot0:.4f} m/s, T_s = {d.T_s:.4f} s, T_f = {d.T_f:.4f} s, "
        f"z_d = {d.z_d:.4f} m, δ₁ = {d.delta_1:.4f} Hz, g/ω² = {d.z_star:.4f} m, apex = {d.apex * 1000:.2f} mm, "
        f"x0 = {d.x0:.4f} m, duration = {d.duration:.3f} s",
        f"  {d.note}",
        f"{d.ramp_text('start-up')}, {d.ramp_text('landing')}, swing height {1000 * d.swing_height:.1f} mm "
        f"picked up over {100 * d.swing_pickup:.0f} % of the flight "
        f"({'given' if plan.params.t_startup is not None else 'derived'} start-up, {how})",
        "X_zmp per hop [m, sole frame]: "
        + ", ".join(f"{h.kind} {h.index}: {round(h.X_zmp_in_sole, 4) + 0.0:+.4f}" for h in plan.hops)  # no −0.0000
        + _zmp_place(plan.params, zmp_chosen),
        f"joint references ({refs.method}, {refs.rate_hz:g} Hz, {len(refs)} samples): CoM error max "
        f"{refs.com_error_max:.2e} m, support sole error max {refs.sole_error_max:.2e} m, swing error max "
        f"{refs.swing_error_max:.2e} m, condition number of M max {refs.condition_max:.1f}",
        f"true dynamics: ZMP {'inside' if dyn.zmp_inside else 'OUTSIDE'} the support polygon (margin min "
        f"{dyn.zmp_margin_min:.4f} m), ZMP at most {dyn.zmp_deviation_max:.2e} m from eq. (1)'s without L̇_y "
        "(the L_y term), GRF deviation "
        f"{dyn.grf_deviation_max:.2e} N, flight residual wrench {dyn.flight_residual_max:.2e} N|N m, touch-down force "
        f"{dyn.touchdown_force:.1f} N",
        "springs: "
        + ", ".join(
            f"{name} {np.degrees(peak):.2f}° of {np.degrees(limit):.2f}° (energy max {np.max(dyn.elastic_energy[:, i], initial=0.0):.3f} J)"
            for i, (name, peak, limit) in enumerate(
                zip(dyn.compliant_names, dyn.max_abs_deflection, dyn.max_deflection_allowed, strict=True)
            )
        ),
    ]
    if trunk is not None:
        taper = f", ZMP back to plan over {1000 * lift_off_taper_s:.0f} ms before lift-offs" if lift_off_taper_s else ""
        lines.append(
            f"trunk pitch (L_y {plan.params.L_y_mode}{taper}): support [{trunk.support[0]:+.1f}, {trunk.support[1]:+.1f}]°, "
            f"flight [{trunk.flight[0]:+.1f}, {trunk.flight[1]:+.1f}]°, touch-downs within {trunk.drift:.2f}°"
        )
    if clearances:
        lines.append(
            "clearance per flight [mm, × the CoM's rise]: "
            + ", ".join(f"{c.hop}: {1000 * c.clearance:.1f} ({c.ratio:.2f}×)" for c in clearances)
        )
    if read_at_hz is not None:
        lines.append(
            f"limits also read on the same motion at {read_at_hz:g} Hz, between the {refs.rate_hz:g} Hz samples "
            "(the trunk and clearance above are that reading's)"
        )
    lines.append(verdict_line(warnings, worst))
    lines += [f"  - {w}" for w in warnings]
    return "\n".join(lines)


def _zmp_place(params: HopParams, chosen: bool) -> str:
    """The report's words on where the supports' ZMP is placed, where not at the sole's centre by default."""
    if params.zmp_x is None:
        return ""
    why = ", chosen: with the ZMP at the sole's centre the design was not clean" if chosen else ", given"
    return f" (zmp_x = {params.zmp_x:+.4f} m{why})"


def verdict_of(warnings: tuple[str, ...], worst: WorstLimit | None) -> str:
    """The verdict: "exceeds limits" with a worst limit, else "feasible with warnings" or "feasible"."""
    if worst is not None:
        return VERDICTS[2]
    return VERDICTS[1] if warnings else VERDICTS[0]


def verdict_line(warnings: tuple[str, ...], worst: WorstLimit | None) -> str:
    """The report's verdict line."""
    verdict = verdict_of(warnings, worst)
    if worst is not None:
        return f"{verdict}: {worst} ({len(warnings)} warning(s)):"
    return verdict if not warnings else f"{verdict} ({len(warnings)}):"


def _peaks(trunk: TrunkPitch) -> tuple[tuple[str, float, float], ...]:
    """(where, the trunk's largest |pitch| there [deg], its bound there [rad]) in support and in flight."""
    return (
        ("support", max(abs(a) for a in trunk.support), SUPPORT_BOUND),
        ("flight", max(abs(a) for a in trunk.flight), FLIGHT_BOUND),
    )


def trunk_share(trunk: TrunkPitch) -> float:
    """The trunk's largest pitch as a share of its bound, in support or in flight, whichever is larger [-]."""
    return max(peak / np.degrees(bound) for _, peak, bound in _peaks(trunk))


def trunk_warnings(trunk: TrunkPitch) -> tuple[str, ...]:
    """The warnings of a trunk beyond its bounds (5° in support, 10° in flight, 0.05° of rounding allowed)."""
    return tuple(
        f"the trunk pitches {peak:.1f}° in {where}, beyond ±{np.degrees(bound):.0f}° of its nominal pitch"
        for where, peak, bound in _peaks(trunk)
        if peak > np.degrees(bound) + 0.05
    )
