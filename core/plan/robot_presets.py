"""Hop parameters on a given robot: its mass and sole (its presets and the user's values: :mod:`core.defaults`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from core.plan.params import HopParams

if TYPE_CHECKING:
    from robot import Robot

__all__ = ["for_robot"]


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
