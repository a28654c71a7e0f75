"""The series-elastic robot as a MuJoCo model, built from its robot.toml and URDF through ``mujoco.MjSpec``.

* The URDF's links and inertias (visual geometry discarded); a free joint at the root link, so the robot
  stands, hops and falls on its own.
* Each compliant joint is motor → spring K (+ damping c) → link: an affine actuator on the link whose
  force is K·(θ_m − q) + c·(θ̇_m − q̇), its control u = θ_m + (c/K)·θ̇_m carrying the motor angle and
  velocity (:attr:`ElasticModel.damping`). With the motor as an ideal position source this is exactly the series
  spring and damper of the robot (:data:`core.dynamics.rigid.DEFLECTION_CONVENTION`: deflection = q − θ_m).
* Every other joint is a stiff position servo (gains, torque limits and rotor inertia from
  :class:`robot.SimulationSettings`, the robot.toml ``[simulation]`` table), built the same way; the torque
  limit bounds the servo's position term.
* A box sole under each sole frame (the support rectangle of robot.toml, 10 mm thick, its bottom face on the
  sole plane) on a floor plane at z = 0; no other geometry collides. Friction and contact softness from the
  settings.
* Sensors, read by :func:`mujoco.rollout.rollout` at every step: per sole a contact sensor of up to
  :data:`CONTACTS_PER_SOLE` contacts (force, position, frame), the four sole corners, and the robot's CoM.

A link that the URDF gives as a point mass (its inertia zero up to round-off, as Pinocchio takes it:
:mod:`robot._urdf_check`; iCub's thighs, shanks and ankles) gets the inertia of a ball of :data:`POINT_MASS_RADIUS`:
MuJoCo needs positive principal moments (2·10⁻⁷ kg·m² for iCub's 0.27 kg ankle, against 3·10⁻⁵ of its foot).

The ``clamp_feet`` and ``fixed_base`` variants are for the validation tests (feet welded to the world at
their initial pose; the root link fixed, the robot hanging).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robot._urdf_check import POINT_MASS_INERTIA
from robot.errors import SimulationError

if TYPE_CHECKING:
    from robot import Robot, SimulationSettings

__all__ = ["CONTACTS_PER_SOLE", "SOLE_THICKNESS", "ElasticModel", "build_elastic_model"]

FloatArray = NDArray[np.float64]
#: Contacts reported per sole (a box on a plane touches with at most its four bottom corners).
CONTACTS_PER_SOLE = 4
#: Thickness of the box soles [m].
SOLE_THICKNESS = 0.01
_CONTACT_FIELDS = ("found", "force", "pos", "normal", "tangent")
CONTACT_SLOT = 13  # found 1, force 3 (contact frame), pos 3, normal 3, first tangent 3


#: The mass [kg] the simulator gives a link that moves on a joint of its own and has no mass in the URDF (a frame
#: between two joints, e.g. a hip's roll and pitch): MuJoCo refuses a massless moving body; 10 mg, with the
#: inertia of a ball of POINT_MASS_RADIUS, add nothing measurable to a robot of kilograms.
MIN_BODY_MASS = 1e-5
#: The radius of the ball whose inertia the simulator gives a link that the URDF gives as a point mass [m] (its
#: inertia at most robot._urdf_check.POINT_MASS_INERTIA, as the loader reads it).
POINT_MASS_RADIUS = 0.001


@dataclass(frozen=True)
class ElasticModel:
    """A compiled MuJoCo model of the elastic robot and where things are in it.

    Attributes:
        model: The compiled model.
        joint_names: The robot's actuated joints (Pinocchio model order); actuator j is joint j's servo or spring.
        compliant_index: Indices into ``joint_names`` of the compliant joints, ``robot.compliant`` order.
        stiffness: (n_compliant,) spring stiffness used [N m/rad].
        gain: (n_joints,) position gain k of each joint's actuator (K or the servo gain) [N m/rad].
        damping: (n_joints,) its velocity gain c [N m s/rad]; the control is u = θ_m + (c/k)·θ̇_m.
        qpos_index: (n_joints,) qpos address of each joint.
        dof_index: (n_joints,) qvel address of each joint.
        free_base: Whether the root link has a free joint (qpos[0:7], qvel[0:6]).
        sensor_contacts: (n_soles,) first sensordata index of each sole's contact block.
        sensor_corners: (n_soles,) first sensordata index of each sole's 4 corner positions (x, y, z each).
        sensor_com: Sensordata index of the CoM (x, y, z).
        timestep: Integration step [s].
        contact_timeconst: Time constant of the soft contact [s] (the settings').
        base_offset: The robot's base frame in its URDF's root link frame (``Robot.base_offset``): MuJoCo's free
            joint carries the root link.
    """

    model: mujoco.MjModel = field(repr=False)
    joint_names: tuple[str, ...]
    compliant_index: tuple[int, ...]
    stiffness: FloatArray
    gain: FloatArray
    damping: FloatArray
    qpos_index: NDArray[np.intp]
    dof_index: NDArray[np.intp]
    free_base: bool
    sensor_contacts: tuple[int, ...]
    sensor_corners: tuple[int, ...]
    sensor_com: int
    timestep: float
    contact_timeconst: float
    base_offset: pin.SE3 = field(default_factory=pin.SE3.Identity, repr=False)

    @property
    def n_ctrl(self) -> int:
        """Number of controls: one per joint."""
        return len(self.joint_names)


def _point_masses_as_balls(spec: mujoco.MjSpec) -> None:
    """Give each link with mass and no inertia (zero up to round-off) the inertia of a ball of POINT_MASS_RADIUS."""
    for body in spec.bodies:
        full, diagonal = np.asarray(body.fullinertia), np.asarray(body.inertia)
        given = np.where(np.isfinite(full), full, 0.0)  # fullinertia is NaN where the URDF gave none off-diagonal
        if (
            body.mass > 0.0
            and np.all(np.abs(given) <= POINT_MASS_INERTIA)
            and np.all(np.abs(diagonal) <= POINT_MASS_INERTIA)
        ):
            _as_ball(body, body.mass)


def _massless_links_weighed(spec: mujoco.MjSpec) -> None:
    """Give each link with a joint of its own and no mass :data:`MIN_BODY_MASS` as a ball of POINT_MASS_RADIUS."""
    for body in spec.bodies:
        if body.joints and body.mass <= 0.0:
            _as_ball(body, MIN_BODY_MASS)


def _as_ball(body: mujoco.MjsBody, mass: float) -> None:
    """Make ``body`` a solid ball of ``mass`` [kg] and radius :data:`POINT_MASS_RADIUS` about its own CoM."""
    moment = 0.4 * mass * POINT_MASS_RADIUS**2
    body.mass, body.fullinertia = mass, [moment, moment, moment, 0.0, 0.0, 0.0]


def _body_of_joint(spec: mujoco.MjSpec, joint: str) -> mujoco.MjsBody:
    for body in spec.bodies:
        if any(j.name == joint for j in body.joints):
            return body
    raise SimulationError(f"joint {joint!r} is not in the MuJoCo model read from the URDF")


def _sole_geometry(robot: Robot, spec: mujoco.MjSpec, settings: SimulationSettings) -> list[mujoco.MjsBody]:
    """Add a box sole and four corner sites under each sole frame; return the bodies that carry them."""
    (x0, x1), (y0, y1) = robot.sole_x, robot.sole_y
    half = SOLE_THICKNESS / 2
    bodies = []
    for leg in robot.legs:
        frame = robot.model.frames[leg.sole_frame_id]
        body = _body_of_joint(spec, robot.model.names[frame.parentJoint])
        R, p = frame.placement.rotation, frame.placement.translation
        quat = pin.Quaternion(R)
        geom = body.add_geom()
        geom.name = f"{leg.side}_sole"
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [(x1 - x0) / 2, (y1 - y0) / 2, half]
        geom.pos = p + R @ np.array([(x0 + x1) / 2, (y0 + y1) / 2, half])
        geom.quat = [quat.w, quat.x, quat.y, quat.z]
        geom.contype, geom.conaffinity = 1, 1
        geom.mass = 0.0
        geom.friction = [settings.foot_friction, 0.005, 0.0001]
        geom.solref = [settings.contact_timeconst, settings.contact_dampratio]
        for i, (cx, cy) in enumerate(((x0, y0), (x1, y0), (x1, y1), (x0, y1))):
            site = body.add_site()
            site.name = f"{leg.side}_sole_corner{i}"
            site.pos = p + R @ np.array([cx, cy, 0.0])
        bodies.append(body)
    return bodies


def _actuators(robot: Robot, spec: mujoco.MjSpec, settings: SimulationSettings, stiffness: FloatArray) -> None:
    """One actuator per joint: k·(θ_m − q) + c·(θ̇_m − q̇) with the single control u = θ_m + (c/k)·θ̇_m.

    k, c are the spring's K and damping for a compliant joint, the servo gains otherwise. MuJoCo's affine
    actuator (force = k·u − k·q − c·q̇) is exactly that, so a servo's torque limit bounds its whole PD torque.
    The URDF's effort limit, which MuJoCo's URDF reader turns into a joint force limit, is replaced by the
    servo limit of the settings; a spring is passive and not limited.
    """
    compliant = {c.name: i for i, c in enumerate(robot.compliant)}
    for j, name in enumerate(robot.joint_names):
        actuator = spec.add_actuator()
        actuator.name, actuator.target = name, name
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.gaintype, actuator.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_AFFINE
        joint = spec.joint(name)
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if name in compliant:
            k, c = float(stiffness[compliant[name]]), settings.spring_damping
        else:
            k, c = settings.servo_kp, settings.servo_kd
            limit = settings.torque_limits.get(name, float(robot.effort_cap[j]))
            if math.isfinite(limit):  # a joint without an effort limit in the URDF (0) holds still unlimited
                actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
                actuator.forcerange = [-limit, limit]
            joint.armature = settings.rotor_inertia
        actuator.gainprm[0], actuator.biasprm[1], actuator.biasprm[2] = k, -k, -c


def _sensors(robot: Robot, spec: mujoco.MjSpec, root: str) -> None:
    mask = 0
    for name in _CONTACT_FIELDS:
        mask |= 1 << int(getattr(mujoco.mjtConDataField, f"mjCONDATA_{name.upper()}"))
    for leg in robot.legs:
        sensor = spec.add_sensor()
        sensor.name = f"{leg.side}_sole_contacts"
        sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
        sensor.objtype, sensor.objname = mujoco.mjtObj.mjOBJ_GEOM, f"{leg.side}_sole"
        sensor.intprm[0], sensor.intprm[1], sensor.intprm[2] = mask, 0, CONTACTS_PER_SOLE
    for leg in robot.legs:
        for i in range(4):
            sensor = spec.add_sensor()
            sensor.type = mujoco.mjtSensor.mjSENS_FRAMEPOS
            sensor.objtype, sensor.objname = mujoco.mjtObj.mjOBJ_SITE, f"{leg.side}_sole_corner{i}"
    com = spec.add_sensor()
    com.type = mujoco.mjtSensor.mjSENS_SUBTREECOM
    com.objtype, com.objname = mujoco.mjtObj.mjOBJ_BODY, root


def _clamp(robot: Robot, spec: mujoco.MjSpec, feet: list[mujoco.MjsBody], q0: FloatArray, timestep: float) -> None:
    """Weld each foot body to the world at its pose in the Pinocchio configuration ``q0``."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q0)
    for leg, body in zip(robot.legs, feet, strict=True):
        placement = data.oMi[robot.model.frames[leg.sole_frame_id].parentJoint]
        quat = pin.Quaternion(placement.rotation)
        weld = spec.add_equality()
        weld.type = mujoco.mjtEq.mjEQ_WELD
        weld.objtype = mujoco.mjtObj.mjOBJ_BODY
        weld.name1, weld.name2 = "world", body.name
        data_eq = np.zeros(12)  # anchor, relative position, relative quaternion, torque scale, (unused)
        data_eq[3:6] = placement.translation
        data_eq[6:10] = [quat.w, quat.x, quat.y, quat.z]
        data_eq[10] = 1.0
        weld.data = data_eq
        weld.solref = [2 * timestep, 1.0]


def build_elastic_model(
    robot: Robot,
    timestep: float = 0.0005,
    *,
    stiffness_scale: float | FloatArray = 1.0,
    settings: SimulationSettings | None = None,
    clamp_feet_at: FloatArray | None = None,
    fixed_base: bool = False,
) -> ElasticModel:
    """Build the MuJoCo model of ``robot`` with series-elastic joints.

    Args:
        robot: The robot (its URDF, compliant joints, soles and ``simulation`` settings).
        timestep: Integration step [s], at most 1 ms.
        stiffness_scale: Factor on the spring stiffness [-], one for all or one per compliant joint
            (validation: 1000 makes the springs rigid).
        settings: Replaces ``robot.simulation``.
        clamp_feet_at: A Pinocchio configuration (nq,): weld the feet to the world where they are in it.
        fixed_base: Fix the root link at the world origin (no free joint, no floor): the robot hangs.

    Raises:
        SimulationError: A step outside (0, 1 ms], or a URDF MuJoCo cannot read.
    """
    if not 0.0 < timestep <= 0.001:
        raise SimulationError(f"the simulation time step must be in (0, 0.001] s, got {timestep:g} s")
    scale = np.broadcast_to(np.asarray(stiffness_scale, dtype=float), (len(robot.compliant),))
    if not np.all(scale > 0.0):
        raise SimulationError(f"the stiffness scale must be > 0, got {scale.tolist()}")
    settings = robot.simulation if settings is None else settings
    try:
        spec = mujoco.MjSpec.from_file(str(robot.urdf_path))
    except (ValueError, RuntimeError) as error:  # mujoco reports unreadable files as ValueError
        raise SimulationError(f"MuJoCo cannot read {robot.urdf_path}: {error}") from None
    spec.compiler.discardvisual = True
    _point_masses_as_balls(spec)
    _massless_links_weighed(spec)
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    root = spec.worldbody.first_body()
    if not fixed_base:
        root.add_freejoint()
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 0, 0
    if not fixed_base:  # hanging by its root link (at the world origin), the robot is far from any floor
        floor = spec.worldbody.add_geom()
        floor.name, floor.type = "floor", mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0.0, 0.0, 0.05]
        floor.contype, floor.conaffinity = 1, 1
        floor.friction = [settings.foot_friction, 0.005, 0.0001]
        floor.solref = [settings.contact_timeconst, settings.contact_dampratio]
    feet = _sole_geometry(robot, spec, settings)
    stiffness = np.array([c.stiffness for c in robot.compliant]) * scale
    _actuators(robot, spec, settings, stiffness)
    _sensors(robot, spec, root.name)
    if clamp_feet_at is not None:
        _clamp(robot, spec, feet, np.asarray(clamp_feet_at, dtype=float), timestep)
    try:
        model = spec.compile()
    except ValueError as error:
        raise SimulationError(f"MuJoCo cannot compile the model of {robot.name}: {error}") from None
    names = tuple(robot.joint_names)
    adr = model.sensor_adr
    n_legs = len(robot.legs)
    return ElasticModel(
        model=model,
        joint_names=names,
        compliant_index=tuple(names.index(c.name) for c in robot.compliant),
        stiffness=stiffness,
        gain=model.actuator_gainprm[:, 0].copy(),
        damping=-model.actuator_biasprm[:, 2].copy(),
        qpos_index=np.array([model.joint(n).qposadr[0] for n in names], dtype=np.intp),
        dof_index=np.array([model.joint(n).dofadr[0] for n in names], dtype=np.intp),
        free_base=not fixed_base,
        sensor_contacts=tuple(int(adr[i]) for i in range(n_legs)),
        sensor_corners=tuple(int(adr[n_legs + 4 * i]) for i in range(n_legs)),
        sensor_com=int(adr[n_legs * 5]),
        timestep=timestep,
        contact_timeconst=settings.contact_timeconst,
        base_offset=robot.base_offset,
    )
