"""What the simulator plays and compares against, from a computed design or from an export directory."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from core.dynamics.motor_refs import MOTOR_KINDS, MotorReferences, motor_references
from core.dynamics.sim_summary import PlannedMotion
from core.dynamics.simulator import SimulationResult, simulate, start_configuration
from robot.errors import InvalidParameter

if TYPE_CHECKING:
    from core.export import ExportData
    from core.pipeline import Design
    from robot import Robot, SimulationSettings

__all__ = ["inputs_from_design", "inputs_from_export", "simulate_design"]


def inputs_from_design(design: Design, robot: Robot, kind: str = "link") -> tuple[MotorReferences, PlannedMotion]:
    """Motor references of ``kind`` and the planned motion of a design."""
    refs = design.refs
    motors = motor_references(refs, design.dynamics, robot, kind)
    # The start as an export gives it (the first row's joints, both soles flat around the world origin), so that
    # simulating a design and simulating its export are the same computation (refs.q[0] agrees to 1e-15 m).
    q_start = start_configuration(robot, refs.joint_positions[0], robot.configuration(robot.q_sag_nominal))
    s = design.plan.sample(refs.rate_hz)  # the planned CoM, as plan.csv holds it
    com = np.column_stack((s.com_x, s.com_z))
    return motors, PlannedMotion(t=refs.t, com=com, in_contact=refs.in_contact, q_start=q_start)


def inputs_from_export(data: ExportData, robot: Robot, kind: str = "link") -> tuple[MotorReferences, PlannedMotion]:
    """Motor references of ``kind`` and the planned motion read back from an export (:func:`core.load_export`).

    The spring-aware references are the ``<joint>_motor`` / ``<joint>_motor_vel`` columns of plan.csv; the
    rest deflection is the first row of its ``<joint>_deflection`` columns. The start configuration puts both
    soles flat around the world origin with the first row's joint angles.

    Raises:
        InvalidParameter: Unknown ``kind``; joints or columns that do not match ``robot``.
    """
    if kind not in MOTOR_KINDS:
        raise InvalidParameter(f"unknown motor references {kind!r}; valid: {', '.join(MOTOR_KINDS)}")
    if tuple(data.joint_names) != tuple(robot.joint_names):
        raise InvalidParameter(
            f"the export's joints ({', '.join(data.joint_names[:3])}, ...) are not those of robot {robot.name} "
            f"({', '.join(robot.joint_names[:3])}, ...); pass the export's robot with --robot"
        )
    names = [c.name for c in robot.compliant]
    needed = [f"{n}_deflection" for n in names] + (
        [f"{n}_motor{s}" for n in names for s in ("", "_vel")] if kind == "spring-aware" else []
    )
    missing = [c for c in (*needed, "com_x", "com_z") if c not in data.plan]
    if missing:
        raise InvalidParameter(f"plan.csv of the export lacks the columns {', '.join(missing)}")
    positions, velocities = data.joint_positions.copy(), data.joint_velocities.copy()
    columns = [robot.joint_names.index(n) for n in names]
    if kind == "spring-aware":
        positions[:, columns] = np.column_stack([data.plan[f"{n}_motor"] for n in names])
        velocities[:, columns] = np.column_stack([data.plan[f"{n}_motor_vel"] for n in names])
    rest = np.array([data.plan[f"{n}_deflection"][0] for n in names])
    for array in (positions, velocities, rest):
        array.flags.writeable = False
    motors = MotorReferences(data.time, kind, tuple(data.joint_names), positions, velocities, rest)
    q_start = start_configuration(robot, data.joint_positions[0], robot.configuration(robot.q_sag_nominal))
    in_contact = np.array([p != "flight" for p in data.phase])
    com = np.column_stack((data.plan["com_x"], data.plan["com_z"]))
    return motors, PlannedMotion(t=data.time, com=com, in_contact=in_contact, q_start=q_start)


def simulate_design(
    design: Design,
    robot: Robot,
    kind: str = "link",
    *,
    timestep: float = 0.0005,
    settings: SimulationSettings | None = None,
    cancel: Callable[[], bool] | None = None,
) -> SimulationResult:
    """Simulate a design's references on the elastic robot (:func:`core.dynamics.simulator.simulate`)."""
    motors, planned = inputs_from_design(design, robot, kind)
    return simulate(robot, motors, planned, timestep=timestep, settings=settings, cancel=cancel)
