"""``hop-designer check``: the derived values and the feasibility report of a design.

Exit status 0 when the design is feasible (warnings are printed, limit violations included), 2 when
it is refused: an infeasible plan, an unreachable or singular posture, or with ``--strict`` a joint
limit violation, a spring beyond its allowed deflection or a true ZMP outside the sole (one line on stderr).
"""

from __future__ import annotations

import argparse
import math

from app.commands._design_args import add_design_arguments, design_of, inputs_from_args
from core.export import render_design
from core.export_check import verify_export
from core.plan.params import HopParams
from core.resonance.model import resonance_frequencies
from robot import Robot
from robot.errors import HopDesignerError

__all__ = ["HELP", "NAME", "add_arguments", "fixes_line", "parameters_line", "resonance_line", "run"]

NAME = "check"
HELP = "Print the derived values and the feasibility report of a design (exit 2 when infeasible)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the design options."""
    add_design_arguments(parser)
    parser.add_argument(
        "--drift", action="store_true", help="also integrate open loop (the paper's eq. 29) and print its drift"
    )
    parser.add_argument(
        "--fixes",
        action="store_true",
        help="where the design is refused or breaks a limit, search the one-parameter changes that fix it, as the "
        "app's status does (each confirmed by the pipeline at 50 Hz and 1 kHz: seconds)",
    )


def run(args: argparse.Namespace) -> int:
    """Check the design and print the report; 0 when feasible."""
    r, params, rate = inputs_from_args(args)
    try:
        design = design_of(args, r, params, rate)
    except HopDesignerError as error:
        if args.fixes:
            print(fixes_line(args, r, params, rate, str(error), within_limits=False))
        raise
    print(f"robot {r.name}: {r.total_mass:.3f} kg, soles x [{r.sole_x[0]:.3f}, {r.sole_x[1]:.3f}] m")
    print(parameters_line(design.params))
    print(resonance_line(r, design.params, design.plan.derived.delta_1))
    print(design.report)
    files = render_design(design, r, checked=False)
    motion = verify_export(design.refs, design.dynamics, r, files, strict=args.strict)
    listed = " (beyond it where the verdict lists a speed excursion)" if motion.step_ratio_max > 1.0 else ""
    print(
        f"independent motion check: passed (largest step {motion.step_ratio_max:.3f} of velocity limit × dt{listed}, "
        f"velocity column within {100 * motion.velocity_mismatch_max:.2g} % of the limit, FK CoM "
        f"{motion.com_error_max:.1e} m and soles {motion.sole_error_max:.1e} m from the plan)"
    )
    if args.fixes and design.verdict == "exceeds limits":  # a fix keeps every limit (warnings are not limits)
        print(fixes_line(args, r, design.params, rate, "", within_limits=True))
    if args.drift:
        from core.refs.joint_refs import compute_joint_references

        open_loop = compute_joint_references(design.plan, r, design.refs.rate_hz, "trapezoidal")
        print(
            f"open-loop trapezoidal (eq. 29) drift: CoM {open_loop.com_error_max:.2e} m, support sole "
            f"{open_loop.sole_error_max:.2e} m, swing {open_loop.swing_error_max:.2e} m"
        )
    return 0


def resonance_line(robot: Robot, p: HopParams, delta_1: float) -> str:
    """How the design's δ₁ [Hz] stands to the model's at its z0 and stance (the paper hops at resonance)."""
    where = f"z0 = {p.z0:.4f} m, CoM x = {p.stance_x:+.4f} m in the sole frame"
    try:
        model = float(resonance_frequencies(robot, z0=p.z0, com_x=p.stance_x).delta1)
    except HopDesignerError as error:
        return f"resonance: the model's δ₁ at {where} is not available ({error})"
    if not math.isfinite(model):
        return f"resonance: the model's first mode at {where} is unstable (its springs do not hold the posture)"
    ratio = delta_1 / model
    side = "at resonance" if round(ratio, 2) == 1.0 else "below resonance" if ratio < 1.0 else "above resonance"
    return f"resonance: the model's δ₁ at {where} is {model:.4f} Hz; the design's {delta_1:.4f} Hz is {ratio:.2f}× it, {side}"


def parameters_line(p: HopParams) -> str:
    """The design's parameters as checked (the derived one named, its value in the derived line below)."""

    def given(key: str, text: str) -> str:
        return f"{key} derived" if key == p.derive else text

    x0 = "x0 derived" if p.x0 is None else f"x0 = {p.x0:.4f} m"
    x0 += "" if p.zmp_x is None else f", zmp_x = {p.zmp_x:.4f} m"
    ly = "L_y upright" if p.L_y_mode == "upright" else f"L_y given: {len(p.L_y)} knots" if p.L_y else "L_y = 0"
    return (
        f"parameters: z0 = {p.z0:.4f} m, {given('z_d', f'z_d = {p.z_d:.4f} m')}, v_m = {p.v_m:.4f} m/s, "
        f"t_mx = {p.t_mx:.3f} × T_s, {given('T_f', f'T_f = {p.T_f:.4f} s')}, "
        f"{given('delta_1', f'δ₁ = {p.delta_1:.4f} Hz')}, hops = {p.hops}, {x0}, {ly}"
    )


def _changed(args: argparse.Namespace) -> tuple[str, ...]:
    """The parameters set with ``--set``, the last first (each, in turn, the app's "control changed last")."""
    keys = [text.split("=", 1)[0].strip() for text in args.assignments]
    return tuple(dict.fromkeys(reversed(keys)))


def fixes_line(
    args: argparse.Namespace, robot: Robot, params: HopParams, rate: float, message: str, within_limits: bool
) -> str:
    """The one-parameter changes that fix ``params`` (:func:`app.hints.fixes_of_changes`, as the app's status offers them).

    The parameters set with ``--set``, the last first, are each searched in turn for their nearest value that
    works (as the app searches the control changed last), until two fixes are found. At the full rate a candidate
    is judged as ``check`` judges it (the design at the command's rate, read at 1 kHz, and the export's independent
    check): every fix printed, set, passes ``check``.

    Args:
        args: The command's arguments (the ``--set`` keys, the rate, method and ``--strict``).
        robot: The robot.
        params: The design that is refused (``message`` its refusal) or breaks a limit (``message`` empty).
        rate: The command's reference rate [Hz].
        message: The refusal's message: the bounds it states are candidates.
        within_limits: Whether a fix must keep every limit.
    """
    from app.compute import FULL_RATE_HZ, PREVIEW_RATE_HZ
    from app.hints import exportable_judge, fixes_of_changes
    from app.specs import slider_specs

    z_min, z_max = (float(z) for z in robot.reachable_com_z())
    specs = {spec.key: spec for spec in slider_specs((z_min, z_max))}
    rates = (PREVIEW_RATE_HZ, FULL_RATE_HZ)

    judge = exportable_judge(
        robot, FULL_RATE_HZ, lambda candidate: design_of(args, robot, candidate, rate), args.strict
    )
    fixes = fixes_of_changes(params, _changed(args), message, specs, robot, rates, within_limits, judge=judge)
    confirmed = f"searched at {rates[0]:g} Hz, each confirmed as check judges it at {rate:g} Hz"
    if not fixes:
        return f"fixes: no one-parameter change found ({confirmed})"
    return f"fixes ({confirmed}): " + " or ".join(
        f"{fix.text} (--set {fix.key}={fix.value:.{fix.digits}f})" for fix in fixes
    )
