"""Play motor references on the series-elastic robot in MuJoCo (:mod:`core.dynamics.elastic_model`).

The robot starts at rest on flat feet, as the references do: the joints at the motor references' first
sample plus the static spring deflection there (−τ/K of the rest posture; with spring-aware references
that is the planned link posture itself), the base placed so that the left sole is where the references put
it, every velocity zero. The motors then follow their references, linearly interpolated to the time step;
:func:`mujoco.rollout.rollout` runs the whole motion in C (no Python per step).

What is recorded at every step (the summary is computed from those, :mod:`core.dynamics.sim_summary`) is
returned at the references' sample times: base pose, CoM, link and motor angles, each spring's deflection
(link − motor, :data:`core.dynamics.rigid.DEFLECTION_CONVENTION`) and elastic energy ½Kθ², the force of the
floor on each foot (world axes), the ZMP of the contact forces (Σ(x f_z − z f_x)/Σf_z, NaN while no foot
carries more than :data:`CONTACT_FORCE`) and the contact flags.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import mujoco.rollout
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from core.dynamics.elastic_model import CONTACT_SLOT, CONTACTS_PER_SOLE, ElasticModel, build_elastic_model
from core.dynamics.sim_summary import FullRate, PlannedMotion, SimulationSummary, summarize
from robot._base_frame import urdf_root_pose
from robot.errors import SimulationError

if TYPE_CHECKING:
    from core.dynamics.motor_refs import MotorReferences
    from robot import Robot, SimulationSettings

__all__ = ["CHUNK_STEPS", "CONTACT_FORCE", "SimulationCancelled", "SimulationResult", "simulate", "start_configuration"]

FloatArray = NDArray[np.float64]
#: Vertical force above which a foot counts as on the ground [N].
CONTACT_FORCE = 1.0
#: Steps per call of the C rollout; a ``cancel`` callback is asked between them (the results do not depend on it).
CHUNK_STEPS = 1000


class SimulationCancelled(SimulationError):
    """The simulation was cancelled through its ``cancel`` callback (a newer request replaced it)."""


@dataclass(frozen=True)
class SimulationResult:
    """The simulated motion at the references' sample times, and its summary.

    Attributes:
        t: (N,) sample times [s].
        motor_kind: "link" or "spring-aware".
        joint_names: Actuated joints, model order.
        compliant_names: The springs, ``robot.compliant`` order.
        q: (N, nq) the simulated configuration in Pinocchio's convention (base position, quaternion x, y, z, w,
            joints), for drawing and for any Pinocchio computation.
        base_position: (N, 3) root link position [m], world frame.
        base_pitch: (N,) root link pitch about world y [rad].
        com: (N, 3) CoM [m], world frame.
        link_positions: (N, n_joints) link angles [rad].
        motor_positions: (N, n_joints) motor angles (references) [rad].
        deflection: (N, n_compliant) spring deflection, link − motor [rad].
        elastic_energy: (N, n_compliant) ½Kθ² [J].
        grf: (N, n_legs, 3) force of the floor on each foot, world axes [N].
        zmp: (N, 2) ZMP (x, y) of the contact forces on the floor [m]; NaN where nothing is loaded.
        contact: (N, n_legs) foot on the ground (vertical force > :data:`CONTACT_FORCE`).
        summary: The figures of the whole run (computed at every time step).
    """

    t: FloatArray
    motor_kind: str
    joint_names: tuple[str, ...]
    compliant_names: tuple[str, ...]
    q: FloatArray
    base_position: FloatArray
    base_pitch: FloatArray
    com: FloatArray
    link_positions: FloatArray
    motor_positions: FloatArray
    deflection: FloatArray
    elastic_energy: FloatArray
    grf: FloatArray
    zmp: FloatArray
    contact: NDArray[np.bool_]
    summary: SimulationSummary

    @property
    def grf_z(self) -> FloatArray:
        """(N,) total vertical ground force [N]."""
        return np.sum(self.grf[:, :, 2], axis=1)

    @property
    def elastic_energy_total(self) -> FloatArray:
        """(N,) energy stored in all springs [J]."""
        return np.sum(self.elastic_energy, axis=1)


def start_configuration(robot: Robot, joint_positions: FloatArray, reference: FloatArray) -> FloatArray:
    """Pinocchio configuration with ``joint_positions`` whose left sole sits where it is in ``reference``.

    Args:
        robot: The robot.
        joint_positions: (n_joints,) joint angles [rad], model order.
        reference: (nq,) a configuration whose left sole pose is kept.
    """
    model, data = robot.model, robot.model.createData()
    fid = robot.legs[0].sole_frame_id
    q = np.array(reference, dtype=float)
    pin.framesForwardKinematics(model, data, q)
    world_sole = data.oMf[fid].copy()
    q[7:] = joint_positions
    pin.framesForwardKinematics(model, data, q)
    base = pin.XYZQUATToSE3(q[:7])
    new_base = world_sole * data.oMf[fid].inverse() * base
    q[:7] = pin.SE3ToXYZQUAT(new_base)
    return q


def _interpolated(t: FloatArray, values: FloatArray, times: FloatArray) -> FloatArray:
    """Every column of ``values`` (len(t), m) linearly interpolated at ``times``, held at the ends (as np.interp)."""
    if len(t) == 1:
        return np.repeat(values, len(times), axis=0)
    k = np.clip(np.searchsorted(t, times, side="right"), 1, len(t) - 1)
    w = np.clip((times - t[k - 1]) / (t[k] - t[k - 1]), 0.0, 1.0)[:, None]
    return values[k - 1] * (1.0 - w) + values[k] * w


def _controls(em: ElasticModel, motors: MotorReferences, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The controls u = θ_m + (c/k)·θ̇_m and the motor angles θ_m at ``times``, (n_steps, n_joints) each."""
    theta = _interpolated(motors.t, motors.positions, times)
    return theta + (em.damping / em.gain) * _interpolated(motors.t, motors.velocities, times), theta


def _contacts(em: ElasticModel, sensors: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World force on each foot (n, n_legs, 3) and the ZMP moments (n, 3): Σf_z, Σ(x f_z − z f_x), Σ(y f_z − z f_y)."""
    n, n_legs = sensors.shape[0], len(em.sensor_contacts)
    grf = np.zeros((n_legs, 3, n))
    moments = np.zeros((3, n))
    for leg, start in enumerate(em.sensor_contacts):
        block = sensors[:, start : start + CONTACTS_PER_SOLE * CONTACT_SLOT].reshape(n, CONTACTS_PER_SOLE, CONTACT_SLOT)
        rows = np.ascontiguousarray(block.transpose(1, 2, 0))  # (slot, field, n): each field a contiguous row
        found = rows[0, 0]
        for slot in range(CONTACTS_PER_SOLE):
            f, pos, normal, tangent = rows[slot, 1:4], rows[slot, 4:7], rows[slot, 7:10], rows[slot, 10:13]
            binormal = np.cross(normal, tangent, axis=0)
            # The sensor's frame points from the sole into the floor: the floor pushes the foot the other way.
            world = -(f[0] * normal + f[1] * tangent + f[2] * binormal) * (slot < found)
            grf[leg] += world
            moments[0] += world[2]
            moments[1] += pos[0] * world[2] - pos[2] * world[0]
            moments[2] += pos[1] * world[2] - pos[2] * world[1]
    return grf.transpose(2, 0, 1).copy(), moments.T.copy()


def _to_pinocchio(em: ElasticModel, qpos: FloatArray, q_start: FloatArray) -> FloatArray:
    """(n, nq) Pinocchio configurations from MuJoCo qpos rows (quaternion w, x, y, z → x, y, z, w)."""
    q = np.empty((qpos.shape[0], len(q_start)))
    if em.free_base and em.base_offset.isIdentity():
        q[:, 0:3] = qpos[:, 0:3]
        q[:, 3:6], q[:, 6] = qpos[:, 4:7], qpos[:, 3]
    elif em.free_base:  # MuJoCo's free joint carries the URDF's root link B; Pinocchio's base is B' = B·offset
        root = Rotation.from_quat(qpos[:, 3:7], scalar_first=True)  # MuJoCo's (w, x, y, z)
        q[:, 0:3] = qpos[:, 0:3] + root.apply(em.base_offset.translation)
        q[:, 3:7] = (root * Rotation.from_matrix(em.base_offset.rotation)).as_quat()  # (x, y, z, w), Pinocchio's
    else:
        q[:, 0:7] = q_start[0:7]
    q[:, 7:] = qpos[:, em.qpos_index]
    return q


def _initial_state(em: ElasticModel, q0: FloatArray) -> tuple[mujoco.MjData, FloatArray]:
    """MjData at rest in ``q0`` (Pinocchio order) and its full physics state."""
    data = mujoco.MjData(em.model)
    if em.free_base:
        T_root = urdf_root_pose(pin.XYZQUATToSE3(q0[:7]), em.base_offset)
        x, y, z, w = pin.Quaternion(T_root.rotation).coeffs()
        data.qpos[0:3] = T_root.translation
        data.qpos[3:7] = [w, x, y, z]
    data.qpos[em.qpos_index] = q0[7:]
    mujoco.mj_forward(em.model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(em.model, spec))
    mujoco.mj_getState(em.model, data, state, spec)
    return data, state


def simulate(
    robot: Robot,
    motors: MotorReferences,
    planned: PlannedMotion,
    *,
    timestep: float = 0.0005,
    stiffness_scale: float | FloatArray = 1.0,
    settings: SimulationSettings | None = None,
    clamp_feet: bool = False,
    fixed_base: bool = False,
    lift: float = 0.0,
    cancel: Callable[[], bool] | None = None,
) -> SimulationResult:
    """Simulate the robot playing ``motors`` from rest, and compare it with ``planned``.

    Args:
        robot: The robot.
        motors: Motor references (:func:`core.dynamics.motor_refs.motor_references`).
        planned: The plan it should realise (CoM, contact, the start configuration).
        timestep: Integration step [s], at most 1 ms.
        stiffness_scale: Factor on the spring stiffness [-], one for all or one per compliant joint.
        settings: Replaces ``robot.simulation``.
        clamp_feet: Weld the feet to the world where they start (validation).
        fixed_base: Hang the robot by its root link (validation).
        lift: Start this much above the floor [m] (validation: a drop).
        cancel: Asked every :data:`CHUNK_STEPS` steps; when it returns True the simulation stops.

    Raises:
        SimulationError: Bad step, unreadable URDF, or a diverging simulation (non-finite state).
        SimulationCancelled: ``cancel`` returned True.
    """
    rest = np.zeros(len(robot.joint_names))
    joints0 = motors.positions[0].copy()
    columns = [robot.joint_names.index(c.name) for c in robot.compliant]
    scale = np.broadcast_to(np.asarray(stiffness_scale, dtype=float), (len(columns),))
    rest[columns] = motors.rest_deflection / scale  # the static deflection −τ/K of the scaled springs
    q0 = start_configuration(robot, joints0 + rest, planned.q_start)
    q0[2] += lift
    em = build_elastic_model(
        robot,
        timestep,
        stiffness_scale=stiffness_scale,
        settings=settings,
        clamp_feet_at=q0 if clamp_feet else None,
        fixed_base=fixed_base,
    )
    n_steps = round(float(motors.t[-1]) / timestep) + 1
    times = np.arange(n_steps, dtype=np.float64) * timestep
    ctrl, _ = _controls(em, motors, times + 0.5 * timestep)  # each step holds its control: the midpoint
    _, theta = _controls(em, motors, times)
    data, state0 = _initial_state(em, q0)
    states, sensordata = _rollout(em, data, state0, ctrl, cancel)
    if not (np.all(np.isfinite(states)) and np.all(np.isfinite(sensordata))):
        raise SimulationError(
            f"the simulation diverged (non-finite state) at a step of {timestep:g} s; use a smaller one"
        )
    nq = em.model.nq
    qpos = np.vstack((state0[None, 1 : 1 + nq], states[:-1, 1 : 1 + nq]))
    return _result(robot, em, motors, planned, times, qpos, sensordata, theta, q0)


def _rollout(
    em: ElasticModel, data: mujoco.MjData, state0: FloatArray, ctrl: FloatArray, cancel: Callable[[], bool] | None
) -> tuple[FloatArray, FloatArray]:
    """States and sensor values of the whole motion, in chunks of :data:`CHUNK_STEPS` (bit-identical to one call).

    rollout records after each step the new state and the sensors of the state the step started from:
    sensors[k] belong to t_k, states[k] to t_(k+1); one step more than needed gives both at t_0 ... t_(n-1).
    The solver's warm start is carried from chunk to chunk, so chunking changes nothing.

    Raises:
        SimulationError: MuJoCo met an unstable acceleration in a chunk (it then resets the state and goes
            on, so the states alone would not show it).
    """
    n = len(ctrl)
    states = np.empty((1, n, state0.size))  # written in place, chunk by chunk
    sensors = np.empty((1, n, em.model.nsensordata))
    state, warmstart = state0, None
    unstable = data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]
    for start in range(0, n, CHUNK_STEPS):
        if cancel is not None and cancel():
            raise SimulationCancelled("the simulation was cancelled")
        unstable.number = 0
        stop = min(start + CHUNK_STEPS, n)
        mujoco.rollout.rollout(
            em.model,
            data,
            state,
            ctrl[start:stop],
            initial_warmstart=warmstart,
            state=states[:, start:stop],
            sensordata=sensors[:, start:stop],
        )
        if unstable.number > 0:  # MuJoCo resets a diverging state and goes on: its states stay finite
            t0, t1 = start * em.timestep, (stop - 1) * em.timestep
            raise SimulationError(
                f"the simulation diverged (MuJoCo met a non-finite or huge acceleration between t = {t0:g} and "
                f"{t1:g} s) at a step of {em.timestep:g} s; use a smaller one"
            )
        state, warmstart = states[0, stop - 1].copy(), data.qacc_warmstart.copy()
    return states[0], sensors[0]


def _result(
    robot: Robot,
    em: ElasticModel,
    motors: MotorReferences,
    planned: PlannedMotion,
    times: FloatArray,
    qpos: FloatArray,
    sensordata: FloatArray,
    theta: FloatArray,
    q0: FloatArray,
) -> SimulationResult:
    """Assemble the full-rate signals, summarise them, and sample them at the references' times."""
    link = qpos[:, em.qpos_index]
    motor = theta
    cols = list(em.compliant_index)
    deflection = link[:, cols] - motor[:, cols]
    energy = 0.5 * em.stiffness * deflection**2
    grf, moments = _contacts(em, sensordata)
    contact = grf[:, :, 2] > CONTACT_FORCE
    loaded = np.any(contact, axis=1)  # the ZMP where a foot is in contact (both below: each barely touching)
    with np.errstate(divide="ignore", invalid="ignore"):
        zmp = np.where(loaded[:, None], moments[:, 1:3] / moments[:, 0:1], np.nan)
    corners = np.stack(
        [sensordata[:, start : start + 12].reshape(-1, 4, 3) for start in em.sensor_corners], axis=1
    )  # (n, n_legs, 4, 3)
    com = sensordata[:, em.sensor_com : em.sensor_com + 3]
    q = _to_pinocchio(em, qpos, q0)
    rotation_zz = 1.0 - 2.0 * (q[:, 3] ** 2 + q[:, 4] ** 2)  # R[2, 2] of the base quaternion
    full = FullRate(
        t=times,
        com=com,
        contact=contact,
        grf_z=np.sum(grf[:, :, 2], axis=1),
        corners=corners,
        deflection=deflection,
        energy=energy,
        base_tilt=np.arccos(np.clip(rotation_zz, -1.0, 1.0)),
    )
    summary = summarize(
        robot, full, planned, motors.kind, em.timestep, tuple(float(k) for k in em.stiffness), em.contact_timeconst
    )
    index = np.clip(np.round(motors.t / em.timestep).astype(np.intp), 0, len(times) - 1)
    x, y, z, w = q[index, 3], q[index, 4], q[index, 5], q[index, 6]
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    result = SimulationResult(
        t=motors.t,
        motor_kind=motors.kind,
        joint_names=em.joint_names,
        compliant_names=tuple(c.name for c in robot.compliant),
        q=q[index],
        base_position=q[index, 0:3],
        base_pitch=pitch,
        com=com[index],
        link_positions=link[index],
        motor_positions=motor[index],
        deflection=deflection[index],
        elastic_energy=energy[index],
        grf=grf[index],
        zmp=zmp[index],
        contact=full.contact[index],
        summary=summary,
    )
    for value in vars(result).values():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return result
