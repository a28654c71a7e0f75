"""The true-dynamics check of joint references (what the paper measured on the robot, Figs. 7-8).

Pinocchio's inverse dynamics (RNEA) of the robot's full floating-base model runs along the
references: q and v as exported, the accelerations from the time derivative of the momentum equation
the references solve, K·a = ḣ − K̇·v (ḣ from the plan), so that they are consistent with v and exact
across the phase boundaries where the planned accelerations jump. The base rows of
the generalized force are the total wrench that the ground must apply: in support it gives the true
ground reaction force and the true ZMP (−n_y/f_z about the ground point under the world origin);
in flight it must vanish (the residual is a consistency check). The contact wrench is split between
the two synchronized soles, each carrying half the force at its own sole with half the moment about
the soles' midpoint (:func:`sole_wrenches`), to get the joint torques τ; a compliant joint deflects
by θ = −τ/K and stores ½Kθ².

Deflection convention (the whole project's, as :mod:`core.resonance.clamped` and the chirp logs):
deflection = link angle − motor angle [rad], positive in the joint's positive direction. The spring
between motor and link applies −K·θ to the link; that is the torque τ the motion needs at the joint,
so θ = −τ/K (at rest the knee, carrying the trunk, deflects by +0.0118 rad on the compliant biped).

Nothing here uses the planner's ZMP formula: where the designated L_y is constant (L̇_y = 0) the true
ZMP agrees with the plan's eq. (1) up to the numerical error; elsewhere the difference is the
L̇_y/(m(z̈ + g)) term the planner left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.refs.integration import forward_kinematics
from core.refs.joint_limits import LimitViolation, find_torque_violations
from core.refs.leg_torques import inverse_dynamics, reduced_accelerations
from core.refs.sagittal import SagittalModel, sagittal_model, to_full_acceleration
from robot.errors import InvalidParameter

if TYPE_CHECKING:
    from core.plan.planner import HopPlan
    from core.refs.joint_refs import JointReferences
    from robot import Robot

__all__ = ["DEFLECTION_CONVENTION", "DynamicsCheck", "check_dynamics", "sole_wrenches"]

FloatArray = NDArray[np.float64]
#: Share of the allowed spring deflection above which a warning says it is near its limit [-].
DEFLECTION_WARNING = 0.9
#: Share of the robot's weight above which the wrench the references need from outside in flight draws a warning
#: [-] (1e-12 N on the default robot, 1.1 N or 0.1 % on TALOS).
FLIGHT_RESIDUAL_SHARE = 0.01
#: The sign convention of a spring deflection, everywhere in the project (export, resonance, chirp logs).
DEFLECTION_CONVENTION = (
    "deflection = link angle − motor angle [rad], positive in the joint's positive direction; the spring applies "
    "−K·deflection to the link, so deflection = −τ/K of the joint torque τ the motion needs"
)
_MIN_LOAD = 1e-6  # [N] vertical force below which the ZMP is undefined


@dataclass(frozen=True)
class DynamicsCheck:
    """Ground reaction, ZMP and spring loads of joint references by full inverse dynamics.

    Attributes:
        t: Sample times [s].
        in_contact: (N,) planned contact.
        grf_x_true, grf_z_true: (N,) force the ground applies [N]; in flight the residual (≈ 0).
        moment_y_true: (N,) its pitch moment about the world origin [N m].
        zmp_x_true: (N,) true ZMP x [m]; NaN in flight.
        joint_torques: (N, n_joints) [N m], ``joint_names`` order (each sole its own share, :func:`sole_wrenches`).
        joint_names: Actuated joints, model order.
        compliant_names: The compliant joints, in the robot's order.
        deflection: (N, n_compliant) spring deflection, link − motor angle, −τ/K [rad] (:data:`DEFLECTION_CONVENTION`).
        elastic_energy: (N, n_compliant) stored energy ½Kθ² [J].
        max_abs_deflection: Largest |deflection| per compliant joint [rad].
        max_deflection_allowed: The robot's allowed deflection per compliant joint [rad].
        zmp_inside: Whether the true ZMP stays in the support polygon over every support sample.
        zmp_margin_min: Smallest distance of the true ZMP to a sole edge (negative: outside) [m].
        zmp_deviation_max: Largest |true − planned ZMP| in support [m].
        grf_deviation_max: Largest |true − planned GRF| (x or z) in support [N].
        flight_residual_max: Largest norm of the full 6D residual wrench about the CoM in flight, force [N]
            and moment [N m] together (≈ 0: in flight nothing acts but gravity; a designated L_y that
            varies in flight shows here as a moment).
        touchdown_forces: True vertical GRF at each touch-down [N].
        touchdown_force: Their maximum, 0 without a flight [N].
        warnings: Findings: springs near or beyond their allowed deflection, ZMP outside, efforts.
        torque_violations: Every stretch where a joint needs more than its effort limit, sorted by time.
    """

    t: FloatArray
    in_contact: NDArray[np.bool_]
    grf_x_true: FloatArray
    grf_z_true: FloatArray
    moment_y_true: FloatArray
    zmp_x_true: FloatArray
    joint_torques: FloatArray
    joint_names: tuple[str, ...]
    compliant_names: tuple[str, ...]
    deflection: FloatArray
    elastic_energy: FloatArray
    max_abs_deflection: FloatArray
    max_deflection_allowed: FloatArray
    zmp_inside: bool
    zmp_margin_min: float
    zmp_deviation_max: float
    grf_deviation_max: float
    flight_residual_max: float
    touchdown_forces: tuple[float, ...]
    touchdown_force: float
    warnings: tuple[str, ...]
    torque_violations: tuple[LimitViolation, ...] = ()

    @property
    def elastic_energy_total(self) -> FloatArray:
        """(N,) energy stored in all springs [J]."""
        return np.sum(self.elastic_energy, axis=1)


def _support_masks(robot: Robot) -> FloatArray:
    """(n_legs, nv) 1 where a velocity coordinate moves that leg's sole (its WORLD frame Jacobian's columns)."""
    model = robot.model
    masks = np.zeros((len(robot.legs), model.nv))
    for mask, leg in zip(masks, robot.legs, strict=True):
        for j in model.supports[model.frames[leg.sole_frame_id].parentJoint][1:]:
            joint = model.joints[j]
            mask[joint.idx_v : joint.idx_v + joint.nv] = 1.0
    return masks


def _support_weights(robot: Robot) -> FloatArray:
    """(nv,) how many soles each velocity coordinate moves (the columns of their WORLD frame Jacobians)."""
    return np.sum(_support_masks(robot), axis=0)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise a × b of (N, 3) arrays (faster than np.cross on small rows)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def sole_wrenches(wrench: FloatArray, soles: FloatArray) -> FloatArray:
    """Split the contact wrench between the synchronized soles; return each sole's (N, n_soles, 6) at the world origin.

    Each sole carries the same share of the force, f/n, and of the moment about the soles' midpoint
    (so about its own sole frame): with the moment n_c about the midpoint c, sole i applies f/n at
    its own frame origin p_i with moment n_c/n, that is n_c/n + p_i × f/n about the world origin. The
    shares add up to the total wrench. At rest the force of each sole acts under the CoM within that
    sole (its own ZMP), not between the feet.

    Args:
        wrench: (N, 6) total contact wrench (force, moment) about the world origin, world axes.
        soles: (N, n_soles, 3) sole frame origins in the world [m].
    """
    force, moment = wrench[:, 0:3], wrench[:, 3:6]
    n_soles = soles.shape[1]
    share = force / n_soles
    about_mid = (moment - _cross(np.mean(soles, axis=1), force)) / n_soles
    out = np.empty((wrench.shape[0], n_soles, 6))
    out[:, :, 0:3] = share[:, None]
    for i in range(n_soles):
        out[:, i, 3:6] = about_mid + _cross(soles[:, i], share)
    return out


def _sole_positions(robot: Robot, sm: SagittalModel, refs: JointReferences) -> FloatArray:
    """(N, n_legs, 3) sole frame origins of the references in the world [m], ``robot.legs`` order.

    x, z by the sagittal model's forward kinematics (vectorised for a planar chain); y is constant,
    since only pitch joints and the base's x, z and pitch move.
    """
    n = len(refs)
    com, xz = np.empty((n, 2)), np.empty((n, 2, 2))
    forward_kinematics(sm, refs.q_red, com, xz, slice(None))
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, refs.q[0])
    soles = np.empty((n, len(robot.legs), 3))
    soles[:, :, 0], soles[:, :, 2] = xz[:, :, 0], xz[:, :, 1]
    soles[:, :, 1] = [data.oMf[leg.sole_frame_id].translation[1] for leg in robot.legs]
    return soles


def _wrenches(
    robot: Robot, q: FloatArray, v: FloatArray, a: FloatArray, soles: FloatArray, contact: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray]:
    """Return the base wrench (N, 6) at the world origin, world axes, and the joint torques (N, n_joints).

    The contact wrench is split between the soles by :func:`sole_wrenches`; a sole's WORLD frame
    Jacobian is the joint Jacobian's columns of the joints that support it (:func:`_support_masks`),
    so each joint takes the share of the sole it supports: τ_joint = τ_rnea − J_jointᵀ·w_sole, on the
    samples in ``contact`` (in flight no sole carries anything: the base wrench there is the residual).
    ``soles`` (N, n_legs, 3) are the sole frame origins in the world, ``robot.legs`` order.
    """
    model, data = robot.model, robot.model.createData()
    n = q.shape[0]
    tau, J = inverse_dynamics(model, q, v, a), np.zeros((n, 6, model.nv))
    jacobians = pin.computeJointJacobians
    for k in np.flatnonzero(contact):
        J[k] = jacobians(model, data, q[k])
    # The free flyer's rows are the wrench in the base frame about its origin: rotate it to the world
    # axes (quaternion x, y, z, w of q[3:7]) and move it to the world origin.
    x, y, z, w = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    R = np.empty((n, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    wrench = np.empty((n, 6))
    force, moment = wrench[:, 0:3], wrench[:, 3:6]
    np.matmul(R, tau[:, 0:3, None], out=force[..., None])
    np.matmul(R, tau[:, 3:6, None], out=moment[..., None])
    moment += _cross(q[:, 0:3], force)  # + p × f
    torques = tau[:, 6:].copy()
    shares = sole_wrenches(wrench, soles)
    for i, mask in enumerate(_support_masks(robot)):
        torques -= np.matmul(shares[:, i, None, :], J[:, :, 6:])[:, 0] * mask[6:]
    return wrench, torques


def _warnings(
    robot: Robot,
    peak: FloatArray,
    allowed: FloatArray,
    margin: float,
    t_loaded: FloatArray,
    rel: FloatArray,
    torques: FloatArray,
    t: FloatArray,
) -> list[str]:
    """Findings of the check: springs near or beyond their allowed deflection, ZMP outside, efforts.

    Args:
        robot: The robot.
        peak: Largest |deflection| per compliant joint [rad].
        allowed: Allowed deflection per compliant joint [rad].
        margin: Smallest ZMP distance to a sole edge [m].
        t_loaded: Times of the loaded support samples [s].
        rel: ZMP x relative to the sole centre at those samples [m].
        torques: (N, n_joints) joint torques [N m].
        t: (N,) their sample times [s].
    """
    warnings = []
    for c, worst, limit in zip(robot.compliant, peak, allowed, strict=True):
        if worst > limit:
            warnings.append(
                f"{c.name} spring deflects {np.degrees(worst):.2f}°, beyond its allowed {np.degrees(limit):.2f}°"
            )
        elif worst > DEFLECTION_WARNING * limit:
            warnings.append(
                f"{c.name} spring deflects {np.degrees(worst):.2f}°, near its allowed {np.degrees(limit):.2f}°"
            )
    back, front = robot.sole_x
    if margin < 0.0:
        k = int(np.argmin(np.minimum(rel - back, front - rel)))
        warnings.append(f"the true ZMP leaves the support polygon by {-margin:.4f} m at t = {t_loaded[k]:.3f} s")
    names = robot.joint_names
    effort = np.max(np.abs(torques), axis=0, initial=0.0) - robot.effort_cap
    for j in np.flatnonzero(effort > 0.0):
        need, limit = _apart(effort[j] + robot.effort_limit[j], robot.effort_limit[j])
        when = float(t[int(np.argmax(np.abs(torques[:, j])))])
        warnings.append(f"{names[j]} needs {need} N m, beyond its {limit} N m, at t = {when:.3f} s")
    return warnings


def _apart(value: float, limit: float) -> tuple[str, str]:
    """``value`` and ``limit`` to one decimal, or as many more (up to 4) as it takes to tell them apart."""
    for digits in range(1, 5):
        a, b = f"{value:.{digits}f}", f"{limit:.{digits}f}"
        if a != b:
            break
    return a, b


def _flight_residual(robot: Robot, refs: JointReferences, wrench: FloatArray, flight: NDArray[np.bool_]) -> FloatArray:
    """(n_flight, 6) the base wrench in flight, moved to the CoM (≈ 0: only gravity acts in flight)."""
    residual = wrench[flight].copy()
    if flight.any():
        # The CoM: x, z by the references' FK; y is constant (only pitch joints and the base's x, z, pitch move).
        com = np.empty((int(np.count_nonzero(flight)), 3))
        com[:, 0], com[:, 2] = refs.com[flight, 0], refs.com[flight, 1]
        com[:, 1] = pin.centerOfMass(robot.model, robot.model.createData(), refs.q[0])[1]
        residual[:, 3:6] -= _cross(com, residual[:, 0:3])
    return residual


def check_dynamics(plan: HopPlan, refs: JointReferences, robot: Robot) -> DynamicsCheck:
    """Run the true-dynamics check of ``refs`` (computed from ``plan`` on ``robot``).

    Raises:
        InvalidParameter: When ``refs`` was not sampled from ``plan`` (different sample times).
    """
    s = plan.sample(refs.rate_hz)
    if len(s) != len(refs) or not np.array_equal(s.t, refs.t):
        raise InvalidParameter(f"the references have {len(refs)} samples, the plan at {refs.rate_hz:g} Hz {len(s)}")
    sm = sagittal_model(robot)
    zeros = np.zeros(len(s))
    Hdot = np.column_stack((s.com_ax, s.com_az, s.L_y_dot / sm.mass, s.foot_ax, s.foot_az, zeros))
    a = to_full_acceleration(refs.q_red, refs.v_red, reduced_accelerations(sm, refs.q_red, refs.v_red, Hdot), robot, sm)
    contact = s.in_contact
    wrench, torques = _wrenches(robot, refs.q, refs.v, a, _sole_positions(robot, sm, refs), contact)
    f_x, f_z = wrench[:, 0], wrench[:, 2]
    moment_y = wrench[:, 4] - s.foot_z * f_x  # about the ground point under the origin
    loaded = contact & (f_z > _MIN_LOAD)
    with np.errstate(divide="ignore", invalid="ignore"):
        zmp = np.where(loaded, -moment_y / f_z, np.nan)
    back, front = robot.sole_x
    rel = zmp[loaded] - s.foot_x[loaded]
    margin = float(np.min(np.minimum(rel - back, front - rel))) if rel.size else float("inf")
    names = tuple(robot.joint_names)
    compliant = robot.compliant
    columns = [names.index(c.name) for c in compliant]
    stiffness = np.array([c.stiffness for c in compliant])
    allowed = np.array([c.max_deflection for c in compliant])
    deflection = -torques[:, columns] / stiffness  # link − motor: the spring's −Kθ supplies τ
    energy = 0.5 * stiffness * deflection**2
    peak = np.max(np.abs(deflection), axis=0) if len(deflection) else np.zeros(len(compliant))
    touchdowns = np.flatnonzero(contact[1:] & ~contact[:-1]) + 1
    forces = tuple(float(f_z[k]) for k in touchdowns)
    warnings = _warnings(robot, peak, allowed, margin, s.t[loaded], rel, torques, s.t)
    flight = ~contact
    residual = _flight_residual(robot, refs, wrench, flight)
    norms = np.linalg.norm(residual, axis=1)
    weight = robot.total_mass * plan.params.g
    if norms.size and np.max(norms) > FLIGHT_RESIDUAL_SHARE * weight:  # only gravity may act in flight
        k = int(np.argmax(norms))
        warnings.append(
            f"in flight the references need a wrench of {norms[k]:.3g} N|N m from outside at t = {s.t[flight][k]:.3f} s "
            f"({norms[k] / weight:.1%} of the robot's weight): the sagittal model misses this motion of the robot"
        )
    result = DynamicsCheck(
        t=s.t,
        in_contact=contact,
        grf_x_true=f_x,
        grf_z_true=f_z,
        moment_y_true=moment_y,
        zmp_x_true=zmp,
        joint_torques=torques,
        joint_names=names,
        compliant_names=tuple(c.name for c in compliant),
        deflection=deflection,
        elastic_energy=energy,
        max_abs_deflection=peak,
        max_deflection_allowed=allowed,
        zmp_inside=margin >= 0.0,
        zmp_margin_min=margin,
        zmp_deviation_max=float(np.max(np.abs(zmp[loaded] - s.zmp_x[loaded]))) if loaded.any() else 0.0,
        grf_deviation_max=float(
            max(np.max(np.abs(f_x[contact] - s.grf_x[contact])), np.max(np.abs(f_z[contact] - s.grf_z[contact])))
        )
        if contact.any()
        else 0.0,
        flight_residual_max=float(np.max(norms)) if norms.size else 0.0,
        touchdown_forces=forces,
        touchdown_force=max(forces, default=0.0),
        warnings=tuple(warnings),
        torque_violations=find_torque_violations(robot, s.t, torques),
    )
    for value in vars(result).values():  # every result array read-only
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return result
