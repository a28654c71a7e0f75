"""The design options shared by ``check`` and ``export``: preset, parameter file, assignments, robot, rate."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import robot
from core.pipeline import Design, design_hop
from core.plan.params import PARAMETER_KEYS
from core.plan.robot_presets import design_params
from core.refs.joint_refs import METHODS
from robot.errors import InvalidParameter

__all__ = ["add_design_arguments", "design_from_args"]


def add_design_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset | --params``, ``--set``, ``--robot``, ``--rate``, ``--method`` and ``--strict``."""
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--preset", default="default", metavar="NAME", help="parameter preset (default: default)")
    source.add_argument(
        "--params", type=Path, metavar="FILE.json", help='parameters as a JSON object (or {"params": {...}})'
    )
    parser.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override one parameter (repeatable); keys: {', '.join(PARAMETER_KEYS)}",
    )
    parser.add_argument("--robot", default="compliant_biped", metavar="DESCRIPTION", help="robot name or robot.toml")
    parser.add_argument(
        "--rate", type=float, default=1000.0, metavar="HZ", help="reference rate [Hz] (default 1000, at least 50)"
    )
    parser.add_argument("--method", choices=METHODS, default="feedback", help="joint integration (default feedback)")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) joint position/velocity limit violations, springs beyond their allowed deflection and a "
        "true ZMP outside the support polygon",
    )


def _read_params(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise InvalidParameter(f"cannot read the parameter file {path}: {error.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InvalidParameter(f"parameter file {path} is not valid JSON: {error}") from None
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]
    if not isinstance(data, dict):
        raise InvalidParameter(f"parameter file {path} must hold a JSON object of parameters")
    return data


def design_from_args(args: argparse.Namespace) -> tuple[robot.Robot, Design]:
    """Load the robot, build the parameters and run :func:`core.pipeline.design_hop`.

    Raises:
        HopDesignerError: Any refusal of the input or the design (the CLI prints it and exits 2).
    """
    r = robot.load(args.robot)
    values = _read_params(args.params) if args.params is not None else None
    params = design_params(r, "default" if args.params is not None else args.preset, values, args.assignments)
    return r, design_hop(params, r, rate_hz=args.rate, method=args.method, strict=args.strict)
