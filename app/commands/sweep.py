"""``hop-designer sweep``: the paper's Fig. 8 on the simulated robot (δ₁ against 1.25 δ₁, and 0.6-1.6 δ₁).

One design (the design options as for ``export``: ``--rate``, ``--method`` and ``--strict`` apply to every
point) is designed and simulated with δ₁ replaced by each factor × δ₁; an infeasible point is printed with the
planner's reason and the sweep goes on. Prints a table
and the resonant / non-resonant ratios of the peak ankle deflection and the peak ankle elastic energy (the
paper: about 2.5× and 10×); with ``--plot FILE.png`` draws both against δ/δ₁.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from app.commands._design_args import add_design_arguments, reference_rate
from app.commands.simulate import add_simulation_arguments
from core.defaults import design_params
from core.dynamics.sweep import DEFAULT_FACTORS, SweepResult, resonance_sweep
from core.pipeline import LIMITS_RATE_HZ
from core.verdict import VERDICTS
from robot import DEFAULT_ROBOT, load
from robot.errors import InvalidParameter

__all__ = ["HELP", "NAME", "add_arguments", "plot", "run"]

NAME = "sweep"
HELP = "Fig. 8: design and simulate the design (its hops) at δ₁, 1.25 δ₁ and 0.6-1.6 δ₁; print the deflection and energy ratios."


def _factors(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--factors``, ``--plot``, the simulation and the design options."""
    parser.add_argument(
        "--factors",
        type=_factors,
        default=DEFAULT_FACTORS,
        metavar="F,F,...",
        help="δ/δ₁ of the sweep (default 0.6, 0.7, ..., 1.6 and 1.25; 1 and 1.25 give the ratios)",
    )
    parser.add_argument("--plot", type=Path, metavar="FILE.png", help="draw deflection and energy against δ/δ₁")
    add_simulation_arguments(parser)
    add_design_arguments(parser)


def plot(result: SweepResult, path: Path) -> Path:
    """Write the PNG: peak ankle deflection [°] and peak ankle elastic energy [J] against δ/δ₁."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [p for p in result.points if p.summary is not None]
    bad = [p for p in result.points if p.summary is None]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), dpi=100, sharex=True)
    x = [p.factor for p in ok]
    top.plot(x, [math.degrees(p.ankle_deflection) for p in ok], "o-", color="tab:blue")
    bottom.plot(x, [p.ankle_energy for p in ok], "o-", color="tab:green", label="one ankle spring")
    bottom.plot(x, [p.total_energy for p in ok], "s--", color="tab:gray", ms=4, label="all springs")
    for axes in (top, bottom):
        for p in bad:
            axes.axvline(p.factor, color="tab:red", alpha=0.25, lw=6)
        axes.axvline(1.0, color="k", lw=0.8, ls=":")
        axes.axvline(1.25, color="k", lw=0.8, ls="--")
        axes.grid(True, alpha=0.3)
    top.set_ylabel("peak ankle deflection [°]")
    bottom.set_ylabel("peak elastic energy [J]")
    bottom.set_xlabel(f"δ / δ₁ (δ₁ = {result.delta_1:.3f} Hz; dotted: δ₁, dashed: 1.25 δ₁; red: infeasible)")
    bottom.legend(fontsize=8)
    deflection, energy = result.ratio("ankle_deflection"), result.ratio("ankle_energy")
    ratios = "no ratio" if math.isnan(deflection) else f"{deflection:.2f}× deflection, {energy:.2f}× energy"
    top.set_title(
        f"simulated, {result.motor_kind} motor references: δ₁ / 1.25 δ₁ = {ratios} (paper: 2.5×, 10×)", fontsize=9
    )
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print the table and the ratios; 0 on success."""
    r = load(args.robot or DEFAULT_ROBOT)
    if args.params is not None:
        raise InvalidParameter("sweep takes --preset and --set (a parameter file: use --set for each value)")
    params = design_params(r, args.preset, None, args.assignments)
    result = resonance_sweep(
        params,
        r,
        args.factors,
        motor_kind=args.motor,
        timestep=args.step / 1000.0,
        rate_hz=reference_rate(args),
        method=args.method,
        strict=args.strict,
        limits_rate_hz=LIMITS_RATE_HZ,
    )
    print(f"sweep of δ around δ₁ = {params.delta_1:.4f} Hz ({args.preset}, {args.motor} motor references)")
    if result.zmp_x is not None:  # held at every δ: only δ₁ changes
        print(f"  every point's supports with their ZMP at zmp_x = {result.zmp_x:+.4f} m (the design's at δ₁)")
    print("  δ/δ₁    δ [Hz]  flights  ankle [°]  ankle energy [J]  all springs [J]  touch-down [N]  fall")
    for p in result.points:
        s = p.summary
        if s is None:
            print(f"  {p.factor:5.2f}  {p.delta:7.4f}  infeasible: {p.reason}")
            continue
        fall = "no" if not s.fell else f"at {s.fall_time:.2f} s"
        notes = [p.verdict] if p.verdict and p.verdict != VERDICTS[0] else []  # VERDICTS[0]: "feasible"
        notes += ["a spring BEYOND its allowed deflection"] if s.springs_beyond else []
        touchdown = f"{s.touchdown_force:14.0f}" if s.touchdown_forces else f"{'– (none)':>14}"  # no landing
        print(
            f"  {p.factor:5.2f}  {p.delta:7.4f}  {len(s.flights):2d} of {len(s.planned_flights):<2d}"
            f"  {math.degrees(p.ankle_deflection):9.2f}  {p.ankle_energy:16.4f}  {p.total_energy:15.4f}"
            f"  {touchdown}  {fall}" + "".join(f"; {n}" for n in notes)
        )
    deflection, energy = result.ratio("ankle_deflection"), result.ratio("ankle_energy")
    if math.isnan(deflection):
        missing = [f"{f:g} δ₁" for f in (1.0, 1.25) if (q := result.point(f)) is None or q.summary is None]
        print(f"resonant / non-resonant (δ₁ against 1.25 δ₁): no ratio, no feasible design at {' and '.join(missing)}")
    else:
        print(
            f"resonant / non-resonant (δ₁ against 1.25 δ₁): ankle deflection {deflection:.2f}× (paper: about 2.5×), "
            f"ankle elastic energy {energy:.2f}× (paper: about 10×)"
        )
    if args.plot is not None:
        print(f"plot: {plot(result, args.plot)}")
    return 0
