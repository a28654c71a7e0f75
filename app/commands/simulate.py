"""``hop-designer simulate``: play a design's references on the series-elastic robot in MuJoCo.

The design comes from the same options as ``export`` (preset, parameter file, assignments, robot, rate), or
from an export directory (``--refs DIR``). The motors play the link references (``--motor link``, what
refs.csv holds and the paper did) or the spring-aware ones θ_m = q + τ/K (``--motor spring-aware``).
Prints the summary; with ``--out DIR`` writes sim.csv and sim.json there (all or none). Exits 1 when the
simulated robot falls or a spring goes beyond its allowed deflection.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import robot
from app.commands._design_args import add_design_arguments, design_from_args, load_robot
from core.dynamics.motor_refs import MOTOR_KINDS
from core.dynamics.sim_files import render_simulation
from core.dynamics.sim_inputs import inputs_from_design, inputs_from_export
from core.dynamics.simulator import SimulationResult, simulate
from core.export import load_export, write_export
from core.pipeline import verdict_line
from robot.errors import InvalidParameter

__all__ = ["HELP", "NAME", "add_arguments", "add_simulation_arguments", "run"]

NAME = "simulate"
HELP = (
    "Simulate a design (or an export directory) on the series-elastic robot in MuJoCo and print the summary "
    "(exit status 1 when it falls, a spring goes beyond its allowed deflection, or it flies another number of times "
    "than planned)."
)


def add_simulation_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--motor`` and ``--step``."""
    parser.add_argument(
        "--motor",
        choices=MOTOR_KINDS,
        default="link",
        help="motor references: the link references (default) or spring-aware θ_m = q + τ/K",
    )
    parser.add_argument(
        "--step", type=float, default=0.5, metavar="MS", help="simulation time step [ms] (default 0.5, at most 1)"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--refs``, ``--out``, ``--motor``, ``--step`` and the design options."""
    parser.add_argument("--refs", type=Path, metavar="DIR", help="simulate an export directory instead of a design")
    parser.add_argument("--out", type=Path, metavar="DIR", help="write sim.csv and sim.json into DIR")
    add_simulation_arguments(parser)
    add_design_arguments(parser)


def _simulate(args: argparse.Namespace) -> tuple[robot.Robot, SimulationResult, dict[str, Any]]:
    step = args.step / 1000.0
    if args.refs is not None:
        if args.params is not None or args.assignments or args.preset != "default":
            raise InvalidParameter("--refs simulates an export as it is: leave out --preset, --params and --set")
        exported = load_export(args.refs)
        r = load_robot(args, exported.meta.get("robot"), str(Path(args.refs) / "refs.json"))
        motors, planned = inputs_from_export(exported, r, args.motor)
        source: dict[str, Any] = {"refs": str(args.refs)}
        if "verdict" in exported.meta:  # exports before the verdict was written have none
            n = len(exported.meta.get("warnings", []))
            source["verdict"] = exported.meta["verdict"] + (f" ({n} warning(s))" if n else "")
    else:
        r, design = design_from_args(args)
        motors, planned = inputs_from_design(design, r, args.motor)
        source = {"preset": args.preset, "parameters": design.params.to_dict(), "rate_hz": design.refs.rate_hz}
        source["verdict"] = verdict_line(design.warnings, design.worst_limit).rstrip(":")  # check's own line
    source["motor"] = args.motor
    return r, simulate(r, motors, planned, timestep=step), source


def run(args: argparse.Namespace) -> int:
    """Simulate, print the summary, write the files when asked.

    Returns:
        0 when the simulated robot stands, flies as many times as planned and its springs stay within their
        allowed deflection; 1 otherwise (after the summary and the files, so that the run can be inspected).
    """
    r, result, source = _simulate(args)
    print(f"robot {r.name}: {r.total_mass:.3f} kg, {len(r.compliant)} springs; {_settings_line(r)}")
    if "verdict" in source:  # what `check` says of the design: the simulation does not replace it
        print(f"design: {source['verdict']}")
    print(result.summary.report())
    print(result.summary.line())
    if args.out is not None:
        for path in write_export(args.out, render_simulation(result, r, r.simulation, source)):
            print(path)
    summary = result.summary
    return 1 if summary.fell or summary.springs_beyond or not summary.hops_as_planned else 0


def _settings_line(r: robot.Robot) -> str:
    s = r.simulation
    fields = {f.name: getattr(s, f.name) for f in dataclasses.fields(s) if f.name != "torque_limits"}
    return "simulation " + ", ".join(f"{k} {v:g}" for k, v in fields.items())
