"""The synchronized sagittal model of a biped: six coordinates, one Pinocchio model.

The joint computation of §III-D moves the base in the sagittal plane and the pitch ankle, knee and
hip of both legs in sync; every other joint holds its nominal value. This module builds that
reduced system as a Pinocchio model of its own, so that the inner loop evaluates six coordinates
and not the full floating base:

* the root is a composite joint (PX, PZ, RY): base x [m], z [m] and pitch [rad] in the world;
* every actuated joint except the six sagittal leg joints is locked at its nominal value
  (``pin.buildReducedModel``);
* the right leg's sagittal joints mimic the left's (``pin.transformJointIntoMimic``, scaling the
  legs' sync sign), so that nq = nv = 6;
* the inertias are divided by the total mass, so that momenta come out per unit mass.

Reduced coordinates ``q_red`` = (base x, base z, base pitch, then the left leg's sagittal joints in
model order), and ``v_red`` their time derivatives. :func:`to_full` maps them to the configurations
and velocities of the robot's own free-flyer model, vectorised.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.errors import RobotDescriptionError

if TYPE_CHECKING:
    from robot import Robot

__all__ = ["SagittalModel", "sagittal_model", "to_full", "to_full_acceleration"]

FloatArray = NDArray[np.float64]
_PITCH_TOLERANCE = 1e-9  # [rad] off-pitch rotation allowed in the base's rest orientation
_CACHE: weakref.WeakKeyDictionary[pin.Model, SagittalModel] = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class SagittalModel:
    """The six-coordinate sagittal model of a robot.

    Attributes:
        model: Pinocchio model with the (PX, PZ, RY) root and mimic right leg; nq = nv = 6. Its inertias
            are divided by the total mass (unit total mass), so that its centroidal map gives the CoM
            velocity [m/s] and L_y/m [m²/s]: the same scale as the CoM position it corrects.
        data: Its data (scratch space of the inner loop).
        sole_frames: Frame ids of the (left, right) sole in ``model``.
        roles: Role of each leg coordinate q_red[3:] ("ankle", "knee" or "hip"), model order.
        sag_columns: Columns of q_red holding (ankle, knee, hip), the paper's (q1, q2, q3).
        left_sign: Left leg's sync sign: left joint value = left_sign · q_sag [-].
        mass: Total mass of the robot [kg] (the model's inertias are divided by it).
        base_y: Base y [m] of the rest configuration (held constant).
        full_q_columns: Indices into the robot's q (nq,) of (left ankle, knee, hip, right ankle, knee, hip).
        full_v_columns: The same into v (nv,).
        full_signs: Sync sign of each of those six joints [-].
    """

    model: pin.Model = field(repr=False)
    data: pin.Data = field(repr=False)
    sole_frames: tuple[int, int]
    roles: tuple[str, str, str]
    sag_columns: tuple[int, int, int]
    left_sign: float
    mass: float
    base_y: float
    full_q_columns: tuple[int, ...]
    full_v_columns: tuple[int, ...]
    full_signs: tuple[float, ...]

    def q_red(self, base: tuple[float, float, float], q_sag: FloatArray) -> FloatArray:
        """Return q_red (6,) from the base (x [m], z [m], pitch [rad]) and (ankle, knee, hip) [rad]."""
        q = np.empty(6)
        q[:3] = base
        q[list(self.sag_columns)] = self.left_sign * np.asarray(q_sag, dtype=float)
        return q

    def q_sag(self, q_red: FloatArray) -> FloatArray:
        """Return (..., 3) (ankle, knee, hip) [rad] in left-leg URDF values from q_red (..., 6)."""
        return self.left_sign * np.asarray(q_red)[..., list(self.sag_columns)]


def _root_joint() -> pin.JointModelComposite:
    root = pin.JointModelComposite()
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPZ())
    root.addJoint(pin.JointModelRY())
    return root


def _copy_frame(robot: Robot, model: pin.Model, frame_id: int) -> int:
    """Return the id in ``model`` of the robot's frame ``frame_id``, adding it when the loader created it."""
    frame = robot.model.frames[frame_id]
    if model.existFrame(frame.name):
        return int(model.getFrameId(frame.name))
    joint = model.getJointId(robot.model.names[frame.parentJoint])
    parent = model.getFrameId(robot.model.frames[frame.parentFrame].name)
    return int(model.addFrame(pin.Frame(frame.name, joint, parent, frame.placement, pin.FrameType.OP_FRAME)))


def _build(robot: Robot) -> SagittalModel:
    left, right = robot.legs
    roles = ("ankle", "knee", "hip")
    try:
        full = pin.buildModelFromUrdf(str(robot.urdf_path), _root_joint())
    except (RuntimeError, ValueError) as error:
        raise RobotDescriptionError(f"Pinocchio cannot read {robot.urdf_path}: {error}") from None
    sole_ids = [_copy_frame(robot, full, leg.sole_frame_id) for leg in robot.legs]
    names = [f.name for f in full.frames]
    kept = {getattr(leg, f"{role}_pitch") for leg in robot.legs for role in roles}
    reference = pin.neutral(full)
    for name in robot.joint_names:
        joint = robot.model.joints[robot.model.getJointId(name)]
        reference[full.joints[full.getJointId(name)].idx_q] = robot.q_nominal[joint.idx_q]
    locked = [full.getJointId(name) for name in robot.joint_names if name not in kept]
    model = pin.buildReducedModel(full, locked, reference)
    for role in roles:
        primary = model.getJointId(getattr(left, f"{role}_pitch"))
        secondary = model.getJointId(getattr(right, f"{role}_pitch"))
        model = pin.transformJointIntoMimic(model, primary, secondary, right.sign * left.sign, 0.0)
    mass = float(pin.computeTotalMass(model))
    for i, inertia in enumerate(model.inertias):
        model.inertias[i] = pin.Inertia(inertia.mass / mass, inertia.lever, inertia.inertia / mass)
    sole_frames = tuple(int(model.getFrameId(names[i])) for i in sole_ids)
    columns = tuple(int(model.joints[model.getJointId(getattr(left, f"{role}_pitch"))].idx_q) for role in roles)
    if model.nq != 6 or model.nv != 6 or sorted(columns) != [3, 4, 5]:
        raise RobotDescriptionError(f"{robot.name}: the sagittal model has nq = {model.nq}, nv = {model.nv}, not 6")
    order = tuple(roles[columns.index(c)] for c in (3, 4, 5))
    q_cols = tuple(int(robot.model.joints[robot.model.getJointId(getattr(leg, f"{r}_pitch"))].idx_q)
                   for leg in robot.legs for r in roles)  # fmt: skip
    v_cols = tuple(int(robot.model.joints[robot.model.getJointId(getattr(leg, f"{r}_pitch"))].idx_v)
                   for leg in robot.legs for r in roles)  # fmt: skip
    rest = robot.q_nominal
    rotation = pin.Quaternion(rest[6], rest[3], rest[4], rest[5]).toRotationMatrix()
    if abs(rotation[0, 1]) + abs(rotation[1, 0]) + abs(rotation[1, 2]) + abs(rotation[2, 1]) > _PITCH_TOLERANCE:
        raise RobotDescriptionError(
            f"{robot.name}: the base is not upright about a pure pitch axis with both soles flat "
            f"(rotation {np.round(rotation, 6).tolist()}); the sagittal joint computation needs a pure pitch"
        )
    return SagittalModel(
        model=model,
        data=model.createData(),
        sole_frames=(sole_frames[0], sole_frames[1]),
        roles=(order[0], order[1], order[2]),
        sag_columns=(columns[0], columns[1], columns[2]),
        left_sign=float(left.sign),
        mass=mass,
        base_y=float(rest[1]),
        full_q_columns=q_cols,
        full_v_columns=v_cols,
        full_signs=tuple(float(leg.sign) for leg in robot.legs for _ in roles),
    )


def sagittal_model(robot: Robot) -> SagittalModel:
    """Return the sagittal model of ``robot`` (built once per robot model, then cached).

    Raises:
        RobotDescriptionError: The URDF cannot be rebuilt with a sagittal root, or the base does not
            stand upright about a pure pitch axis.
    """
    cached = _CACHE.get(robot.model)
    if cached is None:
        cached = _build(robot)
        _CACHE[robot.model] = cached
    return cached


def to_full(robot: Robot, sm: SagittalModel, q_red: FloatArray, v_red: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Map reduced coordinates to the robot's free-flyer configurations and velocities.

    Args:
        robot: The robot.
        sm: Its sagittal model.
        q_red: (N, 6) reduced configurations.
        v_red: (N, 6) reduced velocities (base velocity in the world: ẋ, ż [m/s], pitch rate [rad/s]).

    Returns:
        q (N, nq) and v (N, nv); the base velocity of v is in the base frame, as Pinocchio's free flyer has it.
    """
    n = q_red.shape[0]
    pitch = q_red[:, 2]
    half = 0.5 * pitch
    q = np.tile(robot.q_nominal, (n, 1))
    q[:, 0] = q_red[:, 0]
    q[:, 1] = sm.base_y
    q[:, 2] = q_red[:, 1]
    q[:, 3] = 0.0
    q[:, 4] = np.sin(half)
    q[:, 5] = 0.0
    q[:, 6] = np.cos(half)
    legs = sm.q_sag(q_red)  # (N, 3) ankle, knee, hip
    signs = np.asarray(sm.full_signs)
    q[:, list(sm.full_q_columns)] = np.hstack((legs, legs)) * signs
    v = np.zeros((n, robot.model.nv))
    c, s = np.cos(pitch), np.sin(pitch)
    xd, zd = v_red[:, 0], v_red[:, 1]
    v[:, 0] = c * xd - s * zd  # R_y(pitch)ᵀ (ẋ, 0, ż)
    v[:, 2] = s * xd + c * zd
    v[:, 4] = v_red[:, 2]
    legs_v = sm.q_sag(v_red)
    v[:, list(sm.full_v_columns)] = np.hstack((legs_v, legs_v)) * signs
    return q, v


def to_full_acceleration(
    q_red: FloatArray, v_red: FloatArray, a_red: FloatArray, robot: Robot, sm: SagittalModel
) -> FloatArray:
    """Map reduced accelerations (N, 6) to the robot's free-flyer accelerations (N, nv).

    The free flyer's linear velocity is Rᵀṗ in the base frame (R = R_y(pitch)), so its derivative is
    Rᵀp̈ − ω × Rᵀṗ with ω = (0, θ̇, 0); the angular part is θ̈ about y.
    """
    n = q_red.shape[0]
    pitch, rate = q_red[:, 2], v_red[:, 2]
    c, s = np.cos(pitch), np.sin(pitch)
    u_x, u_z = c * v_red[:, 0] - s * v_red[:, 1], s * v_red[:, 0] + c * v_red[:, 1]  # Rᵀṗ
    a = np.zeros((n, robot.model.nv))
    a[:, 0] = c * a_red[:, 0] - s * a_red[:, 1] - rate * u_z  # −(ω × u)_x = −θ̇·u_z
    a[:, 2] = s * a_red[:, 0] + c * a_red[:, 1] + rate * u_x  # −(ω × u)_z = +θ̇·u_x
    a[:, 4] = a_red[:, 2]
    legs = sm.q_sag(a_red)
    a[:, list(sm.full_v_columns)] = np.hstack((legs, legs)) * np.asarray(sm.full_signs)
    return a
