"""The exception hierarchy of Hop Designer.

Every error the library raises on bad input or an infeasible design derives from
:class:`HopDesignerError`. Messages carry the offending values with their units and the
bound they broke, so that the command line and the GUI can show them as they are.
"""

from __future__ import annotations

__all__ = [
    "ExportError",
    "HopDesignerError",
    "InfeasibleHop",
    "InvalidParameter",
    "JointLimitExceeded",
    "LogError",
    "RobotDescriptionError",
    "SimulationError",
    "SingularPosture",
    "UnreachableTarget",
]


class HopDesignerError(Exception):
    """Base class of every error raised by Hop Designer."""


class InvalidParameter(HopDesignerError, ValueError):
    """A parameter has the wrong type, is not finite, or lies outside its valid range."""


class InfeasibleHop(HopDesignerError):
    """The parameters are valid one by one, but no hop satisfies the method's conditions."""


class RobotDescriptionError(HopDesignerError):
    """A robot description (robot.toml or its URDF) is missing, malformed or inconsistent."""


class UnreachableTarget(HopDesignerError):
    """A CoM target lies outside the robot's reachable workspace."""


class SingularPosture(HopDesignerError):
    """The momentum matrix is (nearly) singular, e.g. at a straight knee."""


class JointLimitExceeded(HopDesignerError):
    """Joint references leave the robot's position or velocity limits."""


class ExportError(HopDesignerError):
    """An export directory cannot be written or read back."""


class LogError(HopDesignerError):
    """An experiment log cannot be read or does not allow an identification."""


class SimulationError(HopDesignerError):
    """A numerical simulation (e.g. the clamped robot's forward dynamics) did not complete."""
