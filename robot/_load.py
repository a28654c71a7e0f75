"""``robot.load``: a description name or path to a checked :class:`robot.Robot`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from robot._base_frame import base_offset, reroot
from robot._description import (
    SAGITTAL_ROLES,
    LegDescription,
    RobotDescription,
    check_roles,
    check_springs,
    field_error,
    parse_description,
)
from robot._robot import CompliantJoint, Leg, Robot, SagittalJoint
from robot._simulation import SimulationSettings
from robot._urdf_check import allowed_roots, build_model_checked, check_urdf
from robot.errors import RobotDescriptionError

__all__ = ["ROBOTS_DIR", "available_robots", "load", "resolve_description"]

#: Folder holding one sub-folder (with a ``robot.toml``) per bundled robot.
ROBOTS_DIR = Path(__file__).parent
AXIS_TOLERANCE = 1e-5  # [-] on the unit joint axis (iCub's ankles are 7e-6 off the pitch axis)
MASS_TOLERANCE = 1e-3  # [kg] between the documented and the URDF's total mass
#: Tilt [rad] and height [m] the two soles may differ by at the nominal posture: a URDF's round-off (iCub's right
#: sole is 2.3e-5 rad and 1.2 µm off the left one), well within the export check's 10 µm on the soles.
SOLE_TILT_TOLERANCE = 1e-4
SOLE_HEIGHT_TOLERANCE = 2e-6


#: The bundled robot every command and the app use without ``--robot`` (the paper's, from its Table I).
DEFAULT_ROBOT = "compliant_biped"


def available_robots() -> tuple[str, ...]:
    """Return the names of the bundled robot descriptions (folders of ``robot/`` with a robot.toml)."""
    return tuple(sorted(p.parent.name for p in ROBOTS_DIR.glob("*/robot.toml")))


def resolve_description(name_or_path: str | Path) -> Path:
    """Return the ``robot.toml`` for a bundled robot name, a description file or its folder.

    Raises:
        RobotDescriptionError: Neither a bundled name nor an existing file; lists the bundled names.
    """
    path = Path(name_or_path)
    if path.is_dir():
        path = path / "robot.toml"
    if path.is_file():
        return path.resolve()
    bundled = ROBOTS_DIR / str(name_or_path) / "robot.toml"
    if bundled.is_file():
        return bundled
    raise RobotDescriptionError(
        f"robot description {str(name_or_path)!r} not found: neither a robot.toml path nor a bundled robot; "
        f"bundled robots: {', '.join(available_robots())}"
    )


def _joint_id(model: pin.Model, desc: RobotDescription, key: str, name: str) -> int:
    if not model.existJointName(name) or model.getJointId(name) <= 1:
        valid = ", ".join(model.names[2:])
        if model.existFrame(name, pin.FrameType.FIXED_JOINT):
            raise field_error(
                desc,
                key,
                f"{name!r} is a fixed joint in {desc.urdf_path.name}, not a moving one; valid joints: {valid}",
            )
        raise field_error(desc, key, f"unknown joint {name!r} in {desc.urdf_path.name}; valid joints: {valid}")
    return int(model.getJointId(name))


def _world_axis(model: pin.Model, data: pin.Data, joint_id: int) -> np.ndarray:
    J = pin.getJointJacobian(model, data, joint_id, pin.WORLD)
    return np.asarray(J[3:6, model.joints[joint_id].idx_v])


def _check_pitch_axis(model: pin.Model, data: pin.Data, desc: RobotDescription, key: str, joint_id: int) -> float:
    """Return the sign of the joint axis along y (base frame, zero posture), or raise if not sagittal."""
    axis = _world_axis(model, data, joint_id)
    if np.linalg.norm(axis[[0, 2]]) > AXIS_TOLERANCE or abs(abs(axis[1]) - 1.0) > AXIS_TOLERANCE:
        vertical = abs(abs(axis[2]) - 1.0) <= AXIS_TOLERANCE
        raise field_error(
            desc,
            key,
            f"joint {model.names[joint_id]!r} turns about {np.round(axis, 6).tolist()} in the base frame at the "
            "zero posture, not about the pitch axis (0, ±1, 0)"
            + (
                "; if it is a pitch joint, the URDF's root link has y up: add a z-up root link in a copy"
                if vertical
                else ""
            ),
        )
    return float(np.sign(axis[1]))


def _sole_frame(model: pin.Model, desc: RobotDescription, leg: LegDescription) -> int:
    key = f"legs.{leg.side}.sole_frame"
    if leg.sole_offset is not None:
        if model.existFrame(leg.sole_frame):
            raise field_error(
                desc,
                key,
                f"frame {leg.sole_frame!r} exists already (in {desc.urdf_path.name} or as the other leg's sole): "
                "sole_parent and sole_offset make a new frame, so give it a new name, or leave both out to use "
                "the existing frame",
            )
        parent = leg.sole_offset.parent
        if not model.existFrame(parent, pin.FrameType.BODY):
            bodies = ", ".join(f.name for f in model.frames if f.type == pin.FrameType.BODY)
            raise field_error(desc, f"legs.{leg.side}.sole_parent", f"unknown link {parent!r}; valid links: {bodies}")
        parent_id = model.getFrameId(parent, pin.FrameType.BODY)
        parent_frame = model.frames[parent_id]
        placement = parent_frame.placement * pin.SE3(np.eye(3), np.array(leg.sole_offset.xyz))
        frame = pin.Frame(leg.sole_frame, parent_frame.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        return int(model.addFrame(frame))
    if not model.existFrame(leg.sole_frame):
        frames = ", ".join(f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME))
        raise field_error(
            desc, key, f"unknown frame {leg.sole_frame!r} (or give sole_parent and sole_offset); valid frames: {frames}"
        )
    return int(model.getFrameId(leg.sole_frame))


def _leg(model: pin.Model, data: pin.Data, desc: RobotDescription, leg: LegDescription) -> Leg:
    names = (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)
    ids = [_joint_id(model, desc, f"legs.{leg.side}.{role}", n) for role, n in zip(SAGITTAL_ROLES, names, strict=True)]
    sole_id = _sole_frame(model, desc, leg)
    support = set(model.supports[model.frames[sole_id].parentJoint])
    for role, name, jid in zip(SAGITTAL_ROLES, names, ids, strict=True):
        if jid not in support:
            raise field_error(
                desc, f"legs.{leg.side}.{role}", f"joint {name!r} does not carry the sole {leg.sole_frame!r}"
            )
    return Leg(
        side=leg.side,
        ankle_pitch=names[0],
        knee_pitch=names[1],
        hip_pitch=names[2],
        sole_frame=leg.sole_frame,
        sign=leg.sign,
        q_index=tuple(int(model.joints[j].idx_q) for j in ids),  # type: ignore[arg-type]
        v_index=tuple(int(model.joints[j].idx_v) for j in ids),  # type: ignore[arg-type]
        sole_frame_id=sole_id,
    )


def _build_model(desc: RobotDescription) -> pin.Model:
    roots = allowed_roots(desc.path, desc.urdf_path, desc.package_dir, desc.package)
    where = f"{desc.path}: field 'urdf'"
    check_urdf(desc.urdf_path, desc.package_dir, roots, where)
    model = build_model_checked(desc.urdf_path, where)
    for jid in range(2, model.njoints):
        if model.joints[jid].nq != 1 or model.joints[jid].nv != 1:
            raise field_error(
                desc, "urdf", f"joint {model.names[jid]!r} is not a 1-DoF revolute or prismatic joint (unsupported)"
            )
    return model


def _nominal(model: pin.Model, desc: RobotDescription, legs: tuple[Leg, Leg]) -> np.ndarray:
    q = pin.neutral(model)
    for name, value in desc.nominal_joints.items():
        q[model.joints[_joint_id(model, desc, f"nominal.joints.{name}", name)].idx_q] = value
    for leg in legs:
        q[list(leg.q_index)] = leg.sign * np.array(desc.nominal_sagittal)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    for jid in range(2, model.njoints):
        i = model.joints[jid].idx_q
        if not lower[i] <= q[i] <= upper[i]:
            raise field_error(
                desc,
                "nominal",
                f"joint {model.names[jid]!r} at {q[i]:.6g} rad is outside its limits [{lower[i]:.6g}, {upper[i]:.6g}] rad",
            )
    return q


def _check_moving_limits(model: pin.Model, desc: RobotDescription, legs: tuple[Leg, Leg]) -> None:
    """Raise unless every joint the hops move (the legs' pitch joints) has positive velocity and effort limits.

    A URDF's 0 means "no limit given"; it is accepted only on joints that hold their nominal position.
    """
    for leg in legs:
        for role in SAGITTAL_ROLES:
            name = getattr(leg, role)
            v = model.joints[model.getJointId(name)].idx_v
            speed, effort = float(model.velocityLimit[v]), float(model.effortLimit[v])
            if speed <= 0.0 or effort <= 0.0:
                raise field_error(
                    desc,
                    f"legs.{leg.side}.{role}",
                    f"joint {name!r} has velocity limit {speed:g} rad/s and effort {effort:g} N m in the URDF: a "
                    "joint the hops move needs positive limits (0 means none given)",
                )


def _check_soles_coplanar(robot: Robot, desc: RobotDescription) -> None:
    """Raise unless both soles lie flat on one plane at the nominal posture."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_nominal)
    left, right = (data.oMf[leg.sole_frame_id] for leg in robot.legs)
    T_left_right = left.actInv(right)
    tilt = float(np.linalg.norm(pin.log3(T_left_right.rotation)))
    height = float(T_left_right.translation[2])
    if tilt > SOLE_TILT_TOLERANCE or abs(height) > SOLE_HEIGHT_TOLERANCE:
        raise field_error(
            desc,
            "nominal",
            f"the soles are not flat on one plane at the nominal posture: the right sole is tilted by {tilt:.3g} rad "
            f"and {height:.3g} m above the left one (tolerances {SOLE_TILT_TOLERANCE:g} rad, "
            f"{SOLE_HEIGHT_TOLERANCE:g} m)",
        )


def _check_soles_face_up(model: pin.Model, desc: RobotDescription, legs: tuple[Leg, Leg], q: np.ndarray) -> None:
    """Raise unless each sole frame's z points up at the body: the CoM within 60° of it at the nominal joints ``q``.

    The robot stands on its soles with their z up (:meth:`robot.Robot.configuration`); a frame whose z points
    down or sideways would stand it on its head or its side.
    """
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    for leg, leg_desc in zip(legs, desc.legs, strict=True):
        d = data.oMf[leg.sole_frame_id].actInv(com)  # the CoM in the sole frame [m]
        if d[2] > 0.5 * float(np.linalg.norm(d)):
            continue
        where = f"the frame {leg_desc.sole_frame!r}" + (
            f" (added on {leg_desc.sole_offset.parent!r}, with that link's axes)"
            if leg_desc.sole_offset
            else " of the URDF"
        )
        raise field_error(
            desc,
            f"legs.{leg_desc.side}.sole_frame",
            f"at the nominal posture the CoM lies at {np.round(d, 4).tolist()} m in {where}: a sole frame's z must "
            "point up, out of the ground, towards the body (the robot stands on its soles with their z up)",
        )


def _simulation_settings(
    model: pin.Model, desc: RobotDescription, compliant: list[CompliantJoint]
) -> SimulationSettings:
    """The ``[simulation]`` settings, their torque limits checked against the servo (non-compliant) joints."""
    settings = desc.simulation
    springs = {c.name for c in compliant}
    for joint in settings.torque_limits:
        _joint_id(model, desc, f"simulation.torque_limits.{joint}", joint)
        if joint in springs:
            raise field_error(
                desc, f"simulation.torque_limits.{joint}", "is a compliant joint (springs are not limited)"
            )
    return settings


def load(name_or_path: str | Path = DEFAULT_ROBOT) -> Robot:
    """Load a biped from its description.

    Args:
        name_or_path: A bundled robot name (a folder of ``robot/``), a ``robot.toml`` path or its folder.

    Returns:
        The checked robot, its nominal posture with both soles flat at the world origin.

    Raises:
        RobotDescriptionError: The description or its URDF is missing, malformed or inconsistent;
            the message names the file, the field and the valid choices.
    """
    desc = parse_description(resolve_description(name_or_path))
    model = _build_model(desc)
    data = model.createData()
    legs = (_leg(model, data, desc, desc.legs[0]), _leg(model, data, desc, desc.legs[1]))
    check_roles(desc)
    _check_moving_limits(model, desc, legs)
    data = model.createData()  # the sole frames may have been added
    q_zero = pin.neutral(model)
    pin.computeJointJacobians(model, data, q_zero)
    for role in SAGITTAL_ROLES:
        signs = [
            _check_pitch_axis(model, data, desc, f"legs.{leg.side}.{role}", model.getJointId(getattr(leg, role)))
            for leg in legs
        ]
        if signs[0] * legs[0].sign != signs[1] * legs[1].sign:
            raise field_error(
                desc,
                "legs.right.sign",
                f"{legs[1].sign:g} moves {getattr(legs[1], role)!r} against {getattr(legs[0], role)!r} (their axes are "
                f"{signs[0]:+g}y and {signs[1]:+g}y); valid: {signs[0] * signs[1] * legs[0].sign:g}",
            )
    trunk = desc.trunk_pitch_joint
    if trunk is not None:
        _check_pitch_axis(model, data, desc, "trunk.pitch_joint", _joint_id(model, desc, "trunk.pitch_joint", trunk))
    compliant = []
    for i, (joint, stiffness, deflection) in enumerate(desc.compliant):
        _joint_id(model, desc, f"compliant[{i}].joint", joint)
        compliant.append(CompliantJoint(joint, stiffness, deflection))
    check_springs(desc)
    total_mass = float(pin.computeTotalMass(model))
    if not (math.isfinite(total_mass) and total_mass > 0.0):
        raise field_error(desc, "urdf", f"{desc.urdf_path.name} weighs {total_mass:g} kg in all (its links need mass)")
    if desc.total_mass is not None and abs(total_mass - desc.total_mass) > MASS_TOLERANCE:
        raise field_error(
            desc, "total_mass", f"{desc.total_mass:.6g} kg documented but the URDF weighs {total_mass:.6g} kg"
        )
    q_nominal = _nominal(model, desc, legs)
    _check_soles_face_up(model, desc, legs, q_nominal)
    offset = base_offset(model, q_nominal, legs[0].sole_frame_id)
    reroot(model, offset)  # the base frame faces forward, as the soles do (a no-op for most URDFs)
    data = model.createData()
    idx = [model.joints[j].idx_q for j in range(2, model.njoints)]
    vidx = [model.joints[j].idx_v for j in range(2, model.njoints)]
    sagittal = tuple(
        SagittalJoint(
            role.split("_")[0],
            f"q{i + 1}",
            (getattr(legs[0], role), getattr(legs[1], role)),
            (legs[0].sign, legs[1].sign),
        )
        for i, role in enumerate(SAGITTAL_ROLES)
    )
    robot = Robot(
        name=desc.name,
        description_path=desc.path,
        urdf_path=desc.urdf_path,
        model=model,
        total_mass=total_mass,
        joint_names=tuple(model.names[2:]),
        legs=legs,
        sagittal_joints=sagittal,  # type: ignore[arg-type]
        trunk_pitch_joint=trunk,
        sole_x=desc.sole_x,
        sole_y=desc.sole_y,
        compliant=tuple(compliant),
        q_nominal=q_nominal,
        q_sag_nominal=np.array(desc.nominal_sagittal),
        lower=model.lowerPositionLimit[idx].copy(),
        upper=model.upperPositionLimit[idx].copy(),
        velocity_limit=model.velocityLimit[vidx].copy(),
        effort_limit=model.effortLimit[vidx].copy(),
        hop_preset=dict(desc.hop_preset),
        package_dir=desc.package_dir,
        resource_roots=allowed_roots(desc.path, desc.urdf_path, desc.package_dir, desc.package),
        simulation=_simulation_settings(model, desc, compliant),
        base_offset=offset,
    )
    q_nominal[:] = robot.configuration(desc.nominal_sagittal)
    _check_soles_coplanar(robot, desc)
    for array in (q_nominal, robot.q_sag_nominal, robot.lower, robot.upper, robot.velocity_limit, robot.effort_limit):
        array.setflags(write=False)
    return robot
