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

import math
import threading
import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robot._base_frame import PITCH_TOLERANCE, off_pitch, reroot
from robot._scratch import thread_data
from robot.errors import RobotDescriptionError

if TYPE_CHECKING:
    from robot import Robot

__all__ = [
    "PlanarChain",
    "SagittalModel",
    "planar_kinematics",
    "planar_rates",
    "sagittal_model",
    "to_full",
    "to_full_acceleration",
]

FloatArray = NDArray[np.float64]
_CACHE: weakref.WeakKeyDictionary[pin.Model, SagittalModel] = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class SagittalModel:
    """The six-coordinate sagittal model of a robot.

    Attributes:
        model: Pinocchio model with the (PX, PZ, RY) root and mimic right leg; nq = nv = 6. Its inertias
            are divided by the total mass (unit total mass), so that its centroidal map gives the CoM
            velocity [m/s] and L_y/m [m²/s]: the same scale as the CoM position it corrects.
        sole_frames: Frame ids of the (left, right) sole in ``model``.
        roles: Role of each leg coordinate q_red[3:] ("ankle", "knee" or "hip"), model order.
        sag_columns: Columns of q_red holding (ankle, knee, hip), the paper's (q1, q2, q3).
        left_sign: Left leg's sync sign: left joint value = left_sign · q_sag [-].
        mass: Total mass of the robot [kg] (the model's inertias are divided by it).
        base_y: Base y [m] of the rest configuration (held constant).
        full_q_columns: Indices into the robot's q (nq,) of (left ankle, knee, hip, right ankle, knee, hip).
        full_v_columns: The same into v (nv,).
        full_signs: Sync sign of each of those six joints [-].
        chain: The model as a planar pitch chain for the vectorised forward kinematics of
            :func:`planar_kinematics`, or None when a joint or placement leaves the x-z plane.
    """

    model: pin.Model = field(repr=False)
    sole_frames: tuple[int, int]
    roles: tuple[str, str, str]
    sag_columns: tuple[int, int, int]
    left_sign: float
    mass: float
    base_y: float
    full_q_columns: tuple[int, ...]
    full_v_columns: tuple[int, ...]
    full_signs: tuple[float, ...]
    chain: PlanarChain | None = field(default=None, repr=False)
    _scratch: threading.local = field(default_factory=threading.local, init=False, repr=False, compare=False)

    @property
    def data(self) -> pin.Data:
        """A data of ``model``, one per thread (:func:`robot._scratch.thread_data`; the model is cached per robot)."""
        return thread_data(self._scratch, self.model)

    def q_red(self, base: tuple[float, float, float], q_sag: FloatArray) -> FloatArray:
        """Return q_red (6,) from the base (x [m], z [m], pitch [rad]) and (ankle, knee, hip) [rad]."""
        q = np.empty(6)
        q[:3] = base
        q[list(self.sag_columns)] = self.left_sign * np.asarray(q_sag, dtype=float)
        return q

    def q_sag(self, q_red: FloatArray) -> FloatArray:
        """Return (..., 3) (ankle, knee, hip) [rad] in left-leg URDF values from q_red (..., 6)."""
        return self.left_sign * np.asarray(q_red)[..., list(self.sag_columns)]


@dataclass(frozen=True)
class PlanarChain:
    """A Pinocchio model whose joints all rotate about y and whose placements are pure pitch.

    Per joint j ≥ 1 (model order, parents first): ``parent[j]``, its placement in the parent
    (``x[j]``, ``z[j]`` [m], pitch ``angle[j]`` [rad]), and its motion: the (PX, PZ, RY) root takes
    q[0:3]; every other joint rotates by ``scaling[j]·q[q_index[j]] + offset[j]`` about y (a revolute
    y joint has scaling 1 and offset 0; a mimic joint its own). Per body: mass, CoM (x, z) in its
    joint frame and rotational inertia about the y axis through its CoM. Per frame of ``frames``: its
    parent joint and placement (x, z, pitch).
    """

    parent: tuple[int, ...]
    x: tuple[float, ...]
    z: tuple[float, ...]
    angle: tuple[float, ...]
    q_index: tuple[int, ...]
    scaling: tuple[float, ...]
    offset: tuple[float, ...]
    mass: tuple[float, ...]
    com_x: tuple[float, ...]
    com_z: tuple[float, ...]
    frames: tuple[tuple[int, float, float, float], ...]
    inertia_yy: tuple[float, ...] = ()


def _pitch_of(rotation: FloatArray) -> float | None:
    """Pitch angle [rad] of a rotation about y, or None when it is not exactly one."""
    r = np.asarray(rotation)
    if r[0, 1] != 0.0 or r[1, 0] != 0.0 or r[1, 2] != 0.0 or r[2, 1] != 0.0 or r[1, 1] != 1.0:
        return None
    return float(np.arctan2(r[0, 2], r[0, 0]))


def _planar_chain(model: pin.Model, frame_ids: tuple[int, ...], revolute_y: set[int]) -> PlanarChain | None:
    """Describe ``model`` as a planar pitch chain, or return None when it is not one.

    ``revolute_y``: the joints (ids) known to rotate about their own y axis; a mimic joint must be one
    of them (it was a revolute y joint before it mimicked).
    """
    parent, xs, zs, angles, q_index, scaling, offset = [0], [0.0], [0.0], [0.0], [0], [1.0], [0.0]
    for j in range(1, model.njoints):
        joint, placement = model.joints[j], model.jointPlacements[j]
        pitch = _pitch_of(placement.rotation)
        if pitch is None:
            return None
        kind = joint.shortname()
        if j == 1:
            if kind != "JointModelComposite" or model.parents[j] != 0:
                return None
            s, o = 1.0, 0.0
        elif kind == "JointModelRY":
            s, o = 1.0, 0.0
        elif kind == "JointModelMimic" and j in revolute_y:
            mimic = joint.extract()
            s, o = float(mimic.scaling), float(mimic.offset)
        else:
            return None
        parent.append(int(model.parents[j]))
        xs.append(float(placement.translation[0]))
        zs.append(float(placement.translation[2]))
        angles.append(pitch)
        q_index.append(int(joint.idx_q))
        scaling.append(s)
        offset.append(o)
    frames = []
    for f in frame_ids:
        frame = model.frames[f]
        pitch = _pitch_of(frame.placement.rotation)
        if pitch is None:
            return None
        t = frame.placement.translation
        frames.append((int(frame.parentJoint), float(t[0]), float(t[2]), pitch))
    inertias = model.inertias
    return PlanarChain(
        parent=tuple(parent),
        x=tuple(xs),
        z=tuple(zs),
        angle=tuple(angles),
        q_index=tuple(q_index),
        scaling=tuple(scaling),
        offset=tuple(offset),
        mass=tuple(float(inertias[j].mass) for j in range(model.njoints)),
        com_x=tuple(float(inertias[j].lever[0]) for j in range(model.njoints)),
        com_z=tuple(float(inertias[j].lever[2]) for j in range(model.njoints)),
        frames=tuple(frames),
        inertia_yy=tuple(float(inertias[j].inertia[1, 1]) for j in range(model.njoints)),
    )


def planar_kinematics(chain: PlanarChain, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Forward kinematics of a planar pitch chain, vectorised over samples.

    Args:
        chain: The chain (``SagittalModel.chain``).
        q: (N, nq) configurations.

    Returns:
        The CoM (N, 2) (x, z) [m] and the frames' positions (N, n_frames, 2) (x, z) [m], in the world,
        as Pinocchio's ``centerOfMass`` and ``oMf`` give them. Under a pitch θ a point (x, z) maps to
        (cos θ·x + sin θ·z, −sin θ·x + cos θ·z), and pitches add along the chain.
    """
    q = np.asarray(q, dtype=float)
    n, nj = q.shape[0], len(chain.parent)
    px, pz, th = [np.zeros(n)], [np.zeros(n)], [np.zeros(n)]
    com_x, com_z = np.zeros(n), np.zeros(n)
    for j in range(1, nj):
        p = chain.parent[j]
        c, s = np.cos(th[p]), np.sin(th[p])
        x = px[p] + c * chain.x[j] + s * chain.z[j]
        z = pz[p] - s * chain.x[j] + c * chain.z[j]
        i = chain.q_index[j]
        if j == 1:  # (PX, PZ, RY): translate along x then z, then pitch
            c, s = np.cos(th[p] + chain.angle[j]), np.sin(th[p] + chain.angle[j])
            x = x + c * q[:, i] + s * q[:, i + 1]
            z = z - s * q[:, i] + c * q[:, i + 1]
            theta = th[p] + chain.angle[j] + q[:, i + 2]
        else:
            theta = th[p] + chain.angle[j] + (chain.scaling[j] * q[:, i] + chain.offset[j])
        px.append(x)
        pz.append(z)
        th.append(theta)
    total = 0.0
    for j in range(nj):
        m = chain.mass[j]
        if m == 0.0:
            continue
        c, s = np.cos(th[j]), np.sin(th[j])
        com_x += m * (px[j] + c * chain.com_x[j] + s * chain.com_z[j])
        com_z += m * (pz[j] - s * chain.com_x[j] + c * chain.com_z[j])
        total += m
    frames = np.empty((n, len(chain.frames), 2))
    for k, (j, fx, fz, _) in enumerate(chain.frames):
        c, s = np.cos(th[j]), np.sin(th[j])
        frames[:, k, 0] = px[j] + c * fx + s * fz
        frames[:, k, 1] = pz[j] - s * fx + c * fz
    return np.column_stack((com_x / total, com_z / total)), frames


def _turned(theta: FloatArray, x: float | FloatArray, z: float | FloatArray) -> FloatArray:
    """(N, 2) the vector (x, z) of a frame pitched by ``theta`` (N,) [rad], in world axes."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack((c * x + s * z, -s * x + c * z), axis=-1)


def _moving_point(
    p: FloatArray, jv: FloatArray, w: FloatArray, jw: FloatArray, a: FloatArray, d: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Position, velocity Jacobian and drift acceleration of the point at ``d`` (N, 2) from a frame.

    The frame is at ``p`` (N, 2) with velocity Jacobian ``jv`` (N, 2, nv), pitch rate ``w`` (N,) of
    Jacobian ``jw`` (nv,), and acceleration at zero joint acceleration ``a`` (N, 2). A vector (x, z)
    fixed in a frame turning at θ̇ moves at θ̇·(z, −x), and accelerates by θ̇²·(−x, −z) at θ̈ = 0.
    """
    v_turn = np.stack((d[:, 1], -d[:, 0]), axis=1)[:, :, None] * jw[None, None, :]
    return p + d, jv + v_turn, a - (w * w)[:, None] * d


def planar_rates(chain: PlanarChain, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The momentum equation's matrix and its velocity-product term of a planar pitch chain, vectorised.

    What :func:`core.dynamics.rigid` reads from Pinocchio per sample (``computeCentroidalMap``,
    ``getFrameJacobian``, ``computeCentroidalMomentumTimeVariation`` and ``getFrameClassicalAcceleration``
    at zero acceleration), computed for every sample at once (checked against Pinocchio in the tests).

    Args:
        chain: The chain (``SagittalModel.chain``); momenta are per unit of the chain's mass.
        q: (N, nq) configurations.
        v: (N, nv) velocities.

    Returns:
        K (N, 6, nv): the rows (p_x, p_z, L_y) of the momentum at the CoM (world axes) and the first
        frame's velocity rows (x, z, pitch rate) in world axes; and the drift K̇·v (N, 6): the same
        rows' time derivatives at zero joint acceleration.
    """
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    n, nv = v.shape
    zeros = np.zeros((n, 2))
    P, TH, JV, JW, W, A = [zeros], [np.zeros(n)], [np.zeros((n, 2, nv))], [np.zeros(nv)], [np.zeros(n)], [zeros]
    for j in range(1, len(chain.parent)):
        p, i = chain.parent[j], chain.q_index[j]
        pos, jv, acc = _moving_point(P[p], JV[p], W[p], JW[p], A[p], _turned(TH[p], chain.x[j], chain.z[j]))
        jw = JW[p].copy()
        theta = TH[p] + chain.angle[j]
        if j == 1:  # (PX, PZ, RY) on the universe: translate along the (fixed) axes, then pitch
            c, s = math.cos(chain.angle[j]), math.sin(chain.angle[j])
            pos = pos + _turned(np.full(n, chain.angle[j]), q[:, i], q[:, i + 1])
            jv = jv.copy()
            jv[:, 0, i] += c
            jv[:, 0, i + 1] += s
            jv[:, 1, i] -= s
            jv[:, 1, i + 1] += c
            theta = theta + q[:, i + 2]
            jw[i + 2] += 1.0
        else:
            theta = theta + chain.scaling[j] * q[:, i] + chain.offset[j]
            jw[i] += chain.scaling[j]
        P.append(pos)
        TH.append(theta)
        JV.append(jv)
        JW.append(jw)
        W.append(v @ jw)
        A.append(acc)
    bodies = [j for j in range(len(chain.parent)) if chain.mass[j] != 0.0]
    points = {j: _moving_point(P[j], JV[j], W[j], JW[j], A[j], _turned(TH[j], chain.com_x[j], chain.com_z[j]))
              for j in bodies}  # fmt: skip
    total = sum(chain.mass[j] for j in bodies)
    com = sum(chain.mass[j] * points[j][0] for j in bodies) / total
    K, drift = np.zeros((n, 6, nv)), np.zeros((n, 6))
    for j in bodies:
        m, (r, jr, ar) = chain.mass[j], points[j]
        K[:, 0:2] += m * jr
        drift[:, 0:2] += m * ar
        arm = r - com  # (r − c) × m·ṙ about y: arm_z·ṙ_x − arm_x·ṙ_z
        K[:, 2] += m * (arm[:, 1, None] * jr[:, 0] - arm[:, 0, None] * jr[:, 1]) + chain.inertia_yy[j] * JW[j]
        drift[:, 2] += m * (arm[:, 1] * ar[:, 0] - arm[:, 0] * ar[:, 1])
    j, fx, fz, _ = chain.frames[0]
    r, jr, ar = _moving_point(P[j], JV[j], W[j], JW[j], A[j], _turned(TH[j], fx, fz))
    K[:, 3:5], K[:, 5] = jr, JW[j]
    drift[:, 3:5] = ar
    return K, drift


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
    reroot(full, robot.base_offset)  # the robot's base frame (robot._base_frame)
    sole_ids = [_copy_frame(robot, full, leg.sole_frame_id) for leg in robot.legs]
    names = [f.name for f in full.frames]
    kept = {getattr(leg, f"{role}_pitch") for leg in robot.legs for role in roles}
    reference = pin.neutral(full)
    for name in robot.joint_names:
        joint = robot.model.joints[robot.model.getJointId(name)]
        reference[full.joints[full.getJointId(name)].idx_q] = robot.q_nominal[joint.idx_q]
    locked = [full.getJointId(name) for name in robot.joint_names if name not in kept]
    model = pin.buildReducedModel(full, locked, reference)
    revolute_y = {j for j in range(2, model.njoints) if model.joints[j].shortname() == "JointModelRY"}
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
    if off_pitch(rotation) > PITCH_TOLERANCE:
        raise RobotDescriptionError(
            f"{robot.name}: the base is not upright about a pure pitch axis with both soles flat "
            f"(rotation {np.round(rotation, 6).tolist()}); the sagittal joint computation needs a pure pitch"
        )
    return SagittalModel(
        model=model,
        sole_frames=(sole_frames[0], sole_frames[1]),
        roles=(order[0], order[1], order[2]),
        sag_columns=(columns[0], columns[1], columns[2]),
        left_sign=float(left.sign),
        mass=mass,
        base_y=float(rest[1]),
        full_q_columns=q_cols,
        full_v_columns=v_cols,
        full_signs=tuple(float(leg.sign) for leg in robot.legs for _ in roles),
        chain=_planar_chain(model, (sole_frames[0], sole_frames[1]), revolute_y),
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
