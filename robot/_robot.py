"""The :class:`Robot` value and its sagittal helpers (the kinematics live in :mod:`robot._kinematics`)."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robot import _kinematics
from robot._base_frame import urdf_root_pose
from robot._scratch import thread_data
from robot._simulation import SimulationSettings
from robot._urdf_check import resolve_resource

if TYPE_CHECKING:
    import yourdfpy

__all__ = ["CompliantJoint", "Leg", "Robot", "SagittalJoint"]


@dataclass(frozen=True)
class CompliantJoint:
    """A series-elastic joint.

    Attributes:
        name: Joint name in the URDF.
        stiffness: Spring stiffness [N m/rad].
        max_deflection: Largest allowed spring deflection, either sign [rad].
    """

    name: str
    stiffness: float
    max_deflection: float


@dataclass(frozen=True)
class Leg:
    """The sagittal joints and the sole of one leg.

    Attributes:
        side: "left" or "right".
        ankle_pitch: Joint name, the paper's q1.
        knee_pitch: Joint name, q2.
        hip_pitch: Joint name, q3.
        sole_frame: Pinocchio frame at the sole centre (z = 0 on the sole, x forward).
        sign: Sync mapping, this leg's joint values = sign * q_sag [-].
        q_index: Indices of (ankle, knee, hip) in the configuration vector q (nq,).
        v_index: Indices of (ankle, knee, hip) in the velocity vector v (nv,).
        sole_frame_id: Pinocchio frame id of ``sole_frame``.
    """

    side: str
    ankle_pitch: str
    knee_pitch: str
    hip_pitch: str
    sole_frame: str
    sign: float
    q_index: tuple[int, int, int]
    v_index: tuple[int, int, int]
    sole_frame_id: int


@dataclass(frozen=True)
class SagittalJoint:
    """One of the paper's sagittal coordinates and the joints that realise it in sync.

    Attributes:
        role: "ankle", "knee" or "hip".
        paper_symbol: "q1", "q2" or "q3".
        joints: (left, right) joint names.
        signs: (left, right) joint value = sign * q_sag [-].
    """

    role: str
    paper_symbol: str
    joints: tuple[str, str]
    signs: tuple[float, float]


@dataclass(frozen=True)
class Robot:
    """A biped loaded from its description, with the helpers the planner and the app need.

    Build it with :func:`robot.load`. Sagittal postures ``q_sag`` are (ankle, knee, hip) [rad] in
    the URDF joint values of the left leg; the right leg follows through its sync sign. The
    "sole frame" of the sagittal helpers has its origin at the midpoint of the two sole frames
    (both flat on the ground), the axes of the left sole (x forward, z up).

    Attributes:
        name: Robot name.
        description_path: The ``robot.toml`` it was loaded from.
        urdf_path: The URDF file.
        model: Pinocchio model with a free-flyer root (nq = 7 + n, nv = 6 + n).
        total_mass: [kg], ``pin.computeTotalMass``.
        joint_names: Actuated joints in Pinocchio model order.
        legs: (left, right).
        sagittal_joints: The paper's q1, q2, q3 (ankle, knee, hip) with the per-leg sync signs.
        trunk_pitch_joint: Waist pitch joint, held at nominal by the planner, or None.
        sole_x: (min, max) [m] of the support rectangle along x of the sole frame.
        sole_y: (min, max) [m] along y of the sole frame (of each foot).
        compliant: The series-elastic joints.
        q_nominal: (nq,) nominal standing configuration, soles flat at the world origin.
        q_sag_nominal: (3,) nominal (ankle, knee, hip) [rad].
        lower: (n,) lower position limits [rad], model order.
        upper: (n,) upper position limits [rad].
        velocity_limit: (n,) [rad/s]; 0 where the URDF gives none (only on joints that hold still).
        effort_limit: (n,) [N m]; 0 where the URDF gives none (only on joints that hold still).
        hop_preset: The robot's default hop parameters (planner keys), possibly empty.
        package_dir: Where ``package://`` URIs of the URDF resolve, or None.
        resource_roots: The folders the URDF's files may come from (the robot's folder or its package's data).
        simulation: Parameters of the elastic-robot simulator (``[simulation]`` of robot.toml, or the defaults).
        base_offset: The model's base frame in the URDF's root link frame, a rotation (identity unless the root
            link does not face forward with the soles flat: :mod:`robot._base_frame`).
    """

    name: str
    description_path: Path
    urdf_path: Path
    model: pin.Model = field(repr=False)
    total_mass: float
    joint_names: tuple[str, ...]
    legs: tuple[Leg, Leg]
    sagittal_joints: tuple[SagittalJoint, SagittalJoint, SagittalJoint]
    trunk_pitch_joint: str | None
    sole_x: tuple[float, float]
    sole_y: tuple[float, float]
    compliant: tuple[CompliantJoint, ...]
    q_nominal: np.ndarray = field(repr=False)
    q_sag_nominal: np.ndarray = field(repr=False)
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    velocity_limit: np.ndarray = field(repr=False)
    effort_limit: np.ndarray = field(repr=False)
    hop_preset: dict[str, float | int | str] = field(repr=False)
    package_dir: Path | None = field(repr=False)
    resource_roots: tuple[Path, ...] = field(default=(), repr=False, compare=False)
    simulation: SimulationSettings = field(default_factory=SimulationSettings, repr=False)
    base_offset: pin.SE3 = field(default_factory=pin.SE3.Identity, repr=False, compare=False)
    _scratch: threading.local = field(default_factory=threading.local, init=False, repr=False, compare=False)

    @property
    def data(self) -> pin.Data:
        """A Pinocchio data of ``model``, one per thread (:func:`robot._scratch.thread_data`): the kinematics'."""
        return thread_data(self._scratch, self.model)

    def urdf_root_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and quaternion (w, x, y, z) of the URDF's root link for the configuration ``q`` (nq,)."""
        T = urdf_root_pose(pin.XYZQUATToSE3(np.asarray(q[:7], dtype=float)), self.base_offset)
        x, y, z, w = pin.Quaternion(T.rotation).coeffs()
        return np.array(T.translation), np.array([w, x, y, z])

    @property
    def effort_cap(self) -> np.ndarray:
        """(n,) the effort limits [N m], inf where the URDF gives none (0): what the torques are held to."""
        return np.where(self.effort_limit > 0.0, self.effort_limit, np.inf)

    @property
    def velocity_cap(self) -> np.ndarray:
        """(n,) the velocity limits [rad/s], inf where the URDF gives none (0): what the speeds are held to."""
        return np.where(self.velocity_limit > 0.0, self.velocity_limit, np.inf)

    @property
    def unlimited_joints(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The joints without a velocity limit, and those without an effort limit, in the URDF (0 there).

        They hold their nominal positions (the legs' pitch joints need both limits).
        """
        names = self.joint_names
        return (
            tuple(n for n, v in zip(names, self.velocity_limit, strict=True) if v <= 0.0),
            tuple(n for n, e in zip(names, self.effort_limit, strict=True) if e <= 0.0),
        )

    @cached_property
    def urdf(self) -> yourdfpy.URDF:
        """The yourdfpy URDF for the viewer, meshes loaded (on first access; Collada files in their own axes and units)."""
        from robot._meshes import load_viewer_urdf  # yourdfpy and trimesh: about 1 s to import, the viewer's only

        share = self.package_dir
        roots = self.resource_roots or (self.description_path.parent.resolve(),)

        def resolve(fname: str) -> str:
            # Only files inside the robot's folder or its package's data (checked at load, and again here).
            return str(resolve_resource(fname, self.urdf_path.parent, share, roots))

        return load_viewer_urdf(self.urdf_path, resolve)

    def urdf_cfg(self, q: np.ndarray) -> np.ndarray:
        """Return the actuated joint values of ``q`` (nq,) in yourdfpy's order, for ``update_cfg``."""
        values = dict(zip(self.joint_names, np.asarray(q)[7:], strict=True))
        return np.array([values[name] for name in self.urdf.actuated_joint_names])

    def configuration(self, q_sag: Any, base: Any = None) -> np.ndarray:
        """Return the full configuration (nq,) for a synchronized sagittal posture.

        Args:
            q_sag: (ankle, knee, hip) [rad], left leg URDF values.
            base: None to place the base so that both soles lie flat with their midpoint at the
                world origin; or (x [m], z [m], pitch [rad]) of the base in the world (flight).
        """
        return _kinematics.configuration(self, q_sag, base)

    def com_in_sole(self, q_sag: Any) -> np.ndarray:
        """Return the CoM (x, z) [m] in the sole frame, soles flat and fixed."""
        return _kinematics.com_in_sole(self, q_sag)

    def trunk_pitch(self, q_sag: Any) -> float:
        """Return the base (pelvis) pitch [rad] in the sole frame, positive leaning forward."""
        return _kinematics.trunk_pitch(self, q_sag)

    def support_velocity_map(self, q_sag: Any) -> np.ndarray:
        """Return S (nv, 3) such that v = S @ qdot_sag keeps both soles fixed."""
        return _kinematics.support_velocity_map(self, q_sag)

    def inverse_kinematics(
        self, com_x: float, com_z: float, trunk_pitch: float = 0.0, q_init: Any = None, explain: bool = True
    ) -> np.ndarray:
        """Return (ankle, knee, hip) [rad] that put the CoM at (com_x, com_z) [m] in the sole frame.

        Args:
            com_x: CoM x in the sole frame [m].
            com_z: CoM height above the sole [m].
            trunk_pitch: Base pitch [rad] in the sole frame.
            q_init: Newton start (3,) [rad]; the nominal posture when None.
            explain: Whether a refusal's message computes the reachable range (a scan of the knee: slow).

        Raises:
            UnreachableTarget: No posture within the joint limits; the message gives the
                reachable z range at that x and pitch (when ``explain``).
        """
        return _kinematics.inverse_kinematics(self, com_x, com_z, trunk_pitch, q_init, explain)

    def reachable_com_z(self, com_x: float = 0.0, trunk_pitch: float = 0.0) -> tuple[float, float]:
        """Return (z_min, z_max) [m] of the CoM height within the joint limits at that x and pitch.

        z_max is the straight knee; z_min the deepest crouch the joint limits allow.

        Raises:
            UnreachableTarget: No posture at all keeps the CoM at com_x with that pitch.
        """
        return _kinematics.reachable_com_z(self, com_x, trunk_pitch)
