"""The design options shared by ``check`` and ``export``: preset, parameter file, assignments, robot, rate."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import robot
from core.defaults import design_params
from core.pipeline import LIMITS_RATE_HZ, Design, design_hop
from core.plan.params import (
    MAX_DESIGN_BYTES,
    PARAMETER_KEYS,
    HopParams,
    parse_real,
    parse_whole,
    read_design,
    read_design_json,
)
from core.refs.joint_refs import METHODS
from robot import DEFAULT_ROBOT
from robot.errors import InvalidParameter

__all__ = ["add_design_arguments", "design_from_args", "design_of", "inputs_from_args", "load_robot", "real", "whole"]


def real(name: str) -> Callable[[str], float]:
    """An argparse type: a decimal number as JSON spells it (no ``1_0``, ``nan``, ``inf``), named ``name``."""

    def parse(text: str) -> float:
        try:
            return parse_real(text, name)
        except InvalidParameter as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    return parse


def whole(name: str) -> Callable[[str], int]:
    """An argparse type: a whole number of at most 64 digits (no ``1_0``), named ``name``."""

    def parse(text: str) -> int:
        try:
            return parse_whole(text, name)
        except InvalidParameter as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    return parse


_rate = real("rate")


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
    parser.add_argument(
        "--robot",
        metavar="DESCRIPTION",
        help=f"robot name or robot.toml (default {DEFAULT_ROBOT}; an export's refs.json for another robot needs it)",
    )
    parser.add_argument(
        "--rate",
        type=_rate,
        default=None,
        metavar="HZ",
        help="reference rate [Hz] (default 1000, or the rate of the export whose refs.json --params gives; at least "
        "50; a coarser design is also read at 1000 Hz for its limits and verdict)",
    )
    parser.add_argument("--method", choices=METHODS, default="feedback", help="joint integration (default feedback)")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) joint position, velocity and torque limit violations, springs beyond their allowed "
        "deflection and a true ZMP outside the support polygon",
    )


def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_DESIGN_BYTES:
            raise InvalidParameter(f"parameter file {path} is {size} bytes, more than {MAX_DESIGN_BYTES} bytes")
        return path.read_bytes()
    except OSError as error:
        raise InvalidParameter(f"cannot read the parameter file {path}: {error.strerror}") from None


def _read_params(path: Path) -> dict[str, Any]:
    return read_design_json(_read_bytes(path), str(path))


def load_robot(args: argparse.Namespace, recorded: Any = None, source: str = "") -> robot.Robot:
    """The ``--robot`` given, else the default robot, unless ``recorded`` (an export's ``robot``) is another one.

    An export of the default robot from another checkout (its recorded description no longer there) is the
    default robot's; one recorded from a copy of it elsewhere, or from another robot, is refused.

    Raises:
        InvalidParameter: Without ``--robot``, when the export at ``source`` was made for another robot than the
            default (it would be checked on the wrong one); the message names the robot to give.
    """
    if args.robot is not None:
        return robot.load(args.robot)
    if not isinstance(recorded, dict):
        return robot.load(DEFAULT_ROBOT)
    name, description = recorded.get("name"), recorded.get("description")
    here = Path(description) if isinstance(description, str) and Path(description).is_file() else None
    if here is None and name == DEFAULT_ROBOT:  # the default robot's export from another checkout or machine
        return robot.load(DEFAULT_ROBOT)
    if here is not None and here.resolve() == robot.resolve_description(DEFAULT_ROBOT).resolve():
        return robot.load(DEFAULT_ROBOT)
    if here is not None:
        give = f"--robot {description}"
    elif isinstance(name, str) and name in robot.available_robots():
        give = f"--robot {name}"
    else:
        give = f"--robot with {name!r}'s robot.toml ({description} is not on this machine)"
    raise InvalidParameter(
        f"{source} was made for robot {name!r} ({description}), not the default {DEFAULT_ROBOT}: give {give} "
        f"(or --robot {DEFAULT_ROBOT} to use the default anyway)"
    )


def _exported_rate(export: dict[str, Any], source: str) -> float | None:
    """The ``rate_hz`` an export's refs.json records [Hz] (None where it has none)."""
    rate = export.get("rate_hz")
    if rate is None:
        return None
    if isinstance(rate, bool) or not isinstance(rate, int | float):
        raise InvalidParameter(f"{source}: rate_hz: must be a number [Hz], got {rate!r}")
    return float(rate)


def reference_rate(args: argparse.Namespace, export: dict[str, Any] | None = None) -> float:
    """The references' rate [Hz]: ``--rate``, else the rate the export of ``--params`` was made at, else 1 kHz."""
    if args.rate is not None:
        return float(args.rate)
    exported = None if export is None else _exported_rate(export, str(args.params))
    return LIMITS_RATE_HZ if exported is None else exported


def inputs_from_args(args: argparse.Namespace) -> tuple[robot.Robot, HopParams, float]:
    """Load the robot and build the parameters and the reference rate [Hz] of the design options.

    Raises:
        HopDesignerError: A refusal of the input (the CLI prints it and exits 2).
    """
    values, export = None, None
    if args.params is not None:
        values, export = read_design(_read_bytes(args.params), str(args.params))
    rate = reference_rate(args, export)  # an export checked again: at the rate it was made at
    r = load_robot(args, None if export is None else export.get("robot"), str(args.params))
    params = design_params(r, "default" if args.params is not None else args.preset, values, args.assignments)
    return r, params, rate


def design_of(args: argparse.Namespace, r: robot.Robot, params: HopParams, rate: float) -> Design:
    """Run :func:`core.pipeline.design_hop` on ``params`` as the design options ask (method, strict, 1 kHz limits)."""
    return design_hop(params, r, rate_hz=rate, method=args.method, strict=args.strict, limits_rate_hz=LIMITS_RATE_HZ)


def design_from_args(args: argparse.Namespace) -> tuple[robot.Robot, Design]:
    """Load the robot, build the parameters and run :func:`core.pipeline.design_hop`.

    Raises:
        HopDesignerError: Any refusal of the input or the design (the CLI prints it and exits 2).
    """
    r, params, rate = inputs_from_args(args)
    return r, design_of(args, r, params, rate)
