"""The designer's stance posture, shared by ``resonance`` and ``simulate-chirp``."""

from __future__ import annotations

import argparse
import math

import robot
from app.commands._design_args import real
from core import InvalidParameter, for_robot, preset
from core.defaults import robot_presets

__all__ = ["add_posture_arguments", "designer_posture"]


def add_posture_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset``, ``--z0`` and ``--com-x`` (the posture of the linearisation or the experiment)."""
    parser.add_argument(
        "--preset", default="default", help="design whose z0 and x0 give the posture (default: the default design)"
    )
    parser.add_argument(
        "--z0", type=real("z0"), default=None, help="CoM height over the soles [m] (default: the design's z0)"
    )
    parser.add_argument(
        "--com-x",
        type=real("com-x"),
        default=None,
        help="CoM x in the sole frame [m] (default: the design's stance, as check reads it: its x0, or where a "
        "derived x0 puts hop 1's ZMP, by default the sole's centre)",
    )


def designer_posture(r: robot.Robot, args: argparse.Namespace) -> tuple[float, float, str]:
    """Return (com_x, z0) [m] and a phrase saying where they come from.

    Raises:
        InvalidParameter: On an unknown preset or a non-finite value.
    """
    params = for_robot(preset(args.preset, robot_presets(r)), r)  # the robot's sole: its centre is the stance
    com_x = params.stance_x if args.com_x is None else float(args.com_x)
    z0 = params.z0 if args.z0 is None else float(args.z0)
    for name, value in (("z0", z0), ("com-x", com_x)):
        if not math.isfinite(value):
            raise InvalidParameter(f"--{name} = {value} is not finite")
    source = "given" if args.z0 is not None else f"z0 of the {args.preset!r} design"
    return com_x, z0, source
