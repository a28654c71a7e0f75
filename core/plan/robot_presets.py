"""Hop parameters for a given robot: its mass and sole, its preset defaults, and the user's values."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from core.plan.params import HopParams
from core.plan.presets import PRESETS, preset

if TYPE_CHECKING:
    from robot import Robot

__all__ = ["design_params", "for_robot", "robot_presets"]


def for_robot(params: HopParams, robot: Robot, *, robot_defaults: bool = False) -> HopParams:
    """Return ``params`` with the robot's total mass [kg] and sole x-range [m].

    Args:
        params: The design.
        robot: The robot (``robot.load``).
        robot_defaults: Also apply the robot's own hop preset (``robot.hop_preset``) on top of
            ``params``; use it when ``params`` are the generic defaults.
    """
    changes: dict[str, Any] = {"mass": float(robot.total_mass), "sole_x": tuple(float(x) for x in robot.sole_x)}
    if robot_defaults:
        changes = {**robot.hop_preset, **changes}
    return HopParams.from_dict(changes, base=params)


def robot_presets(robot: Robot) -> dict[str, Mapping[str, Any]]:
    """Return the presets as seen on ``robot``: its hop preset, if any, becomes its ``default``."""
    if not robot.hop_preset:
        return dict(PRESETS)
    return {**PRESETS, "default": {**PRESETS["default"], **robot.hop_preset}}


def design_params(
    robot: Robot,
    preset_name: str = "default",
    values: Mapping[str, Any] | None = None,
    assignments: Sequence[str] = (),
) -> HopParams:
    """Build the parameters of a design on ``robot``: preset, then file values, then ``KEY=VALUE`` assignments.

    The robot's mass and sole always come last (they are the robot's, not the user's).

    Args:
        robot: The robot.
        preset_name: A preset of :func:`robot_presets`.
        values: Parameter values (e.g. a JSON file's), on top of the preset.
        assignments: Command-line ``KEY=VALUE`` strings, on top of everything else.

    Raises:
        InvalidParameter: Unknown preset or key, or a bad value (the message names it).
    """
    params = preset(preset_name, extra=robot_presets(robot))
    if values:
        params = HopParams.from_dict(values, base=params)
    if assignments:
        params = HopParams.from_dict(dict(HopParams.parse_assignment(a) for a in assignments), base=params)
    return for_robot(params, robot)
