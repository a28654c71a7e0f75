"""A plain-text report of a robot: mass, joints, springs and the sagittal CoM workspace."""

from __future__ import annotations

import numpy as np

from robot._robot import Robot
from robot.errors import HopDesignerError, UnreachableTarget

__all__ = ["PAPER_X0", "PAPER_Z0", "report"]

PAPER_X0 = 0.005  # [m] the paper's initial CoM x in the sole frame (§IV)
PAPER_Z0 = 0.36  # [m] the paper's initial CoM height (§IV)


def report(robot: Robot, com_x: float = PAPER_X0, z0: float | None = None) -> str:
    """Return a multi-line report of ``robot``.

    Args:
        robot: The loaded robot.
        com_x: CoM x in the sole frame [m] of the reported posture (the paper's x0 by default).
        z0: CoM height [m] whose posture is reported; the robot's preset z0, else 70 % up its reachable CoM
            range at ``com_x`` (the paper's 0.36 m where nothing is reached there).

    Returns:
        The report, one fact per line, lengths in [m], angles in [rad].
    """
    if z0 is None:
        z0 = float(robot.hop_preset["z0"]) if "z0" in robot.hop_preset else _within_reach(robot, com_x)
    straight = robot.com_in_sole(np.zeros(3))
    lines = [
        f"robot: {robot.name} ({robot.urdf_path.name}, described by {robot.description_path})",
        f"total mass: {robot.total_mass:.3f} kg, {len(robot.joint_names)} actuated joints",
        "sagittal joints (left leg, sync signs left/right): "
        + ", ".join(f"{s.paper_symbol}={s.joints[0]} ({s.signs[0]:+g}/{s.signs[1]:+g})" for s in robot.sagittal_joints),
        f"trunk pitch joint: {robot.trunk_pitch_joint or 'none'}",
        f"sole rectangle: x in [{robot.sole_x[0]:.3f}, {robot.sole_x[1]:.3f}] m, "
        f"y in [{robot.sole_y[0]:.3f}, {robot.sole_y[1]:.3f}] m",
        "compliant joints: "
        + (
            ", ".join(f"{c.name} K={c.stiffness:g} N m/rad max {c.max_deflection:.5f} rad" for c in robot.compliant)
            or "none"
        ),
        f"CoM at the zero posture (straight legs): x={straight[0]:.4f} m, z={straight[1]:.4f} m",
    ]
    no_speed, no_effort = robot.unlimited_joints
    for names, what in ((no_speed, "a velocity limit"), (no_effort, "an effort limit (their torques go unchecked)")):
        if names:
            lines.append(
                f"joints without {what} in the URDF (0; they hold their nominal positions): {len(names)} "
                f"({', '.join(names)})"
            )
    for x in dict.fromkeys((0.0, com_x)):
        try:
            z_min, z_max = robot.reachable_com_z(x, 0.0)
            lines.append(
                f"reachable CoM z at x={x:.4f} m, trunk upright: [{z_min:.4f}, {z_max:.4f}] m "
                f"(straight-leg CoM height {z_max:.4f} m)"
            )
        except UnreachableTarget as error:
            lines.append(f"reachable CoM z at x={x:.4f} m, trunk upright: none ({error})")
    try:
        q = robot.inverse_kinematics(com_x, z0)
        lines.append(
            f"posture at CoM (x={com_x:.4f} m, z={z0:.4f} m), trunk upright: "
            f"ankle={q[0]:.4f}, knee={q[1]:.4f}, hip={q[2]:.4f} rad"
        )
    except UnreachableTarget as error:
        lines.append(f"posture at z0={z0:.4f} m: unreachable ({error})")
    return "\n".join(lines)


def _within_reach(robot: Robot, com_x: float) -> float:
    """A height 70 % up the reachable CoM range at ``com_x`` [m], the paper's 0.36 m when none is reached."""
    try:
        z_min, z_max = robot.reachable_com_z(com_x, 0.0)
    except HopDesignerError:
        return PAPER_Z0
    return round(z_min + 0.7 * (z_max - z_min), 4)
