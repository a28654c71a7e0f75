"""Sagittal kinematics of a synchronized biped through Pinocchio: FK, support map, Newton IK.

All functions take a :class:`robot.Robot` and a sagittal posture ``q_sag`` = (ankle, knee, hip)
[rad] in the left leg's URDF values. The sole frame has its origin at the midpoint of both sole
frames, both flat on the ground, axes of the left sole.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from robot.errors import UnreachableTarget


class LegFrames(Protocol):
    """What the kinematics read of one leg (a :class:`robot.Leg` is one)."""

    @property
    def sign(self) -> float:
        """Sync mapping, this leg's joint values = sign * q_sag [-]."""
        ...

    @property
    def q_index(self) -> tuple[int, int, int]:
        """Indices of (ankle, knee, hip) in q (nq,)."""
        ...

    @property
    def v_index(self) -> tuple[int, int, int]:
        """Indices of (ankle, knee, hip) in v (nv,)."""
        ...

    @property
    def sole_frame_id(self) -> int:
        """Pinocchio frame id of the sole."""
        ...


class Robot(Protocol):
    """What the kinematics read of a robot (a :class:`robot.Robot` is one)."""

    @property
    def name(self) -> str:
        """Robot name."""
        ...

    @property
    def model(self) -> pin.Model:
        """Pinocchio model with a free-flyer root."""
        ...

    @property
    def data(self) -> pin.Data:
        """Pinocchio data of ``model``."""
        ...

    @property
    def legs(self) -> Sequence[LegFrames]:
        """(left, right)."""
        ...

    @property
    def q_nominal(self) -> np.ndarray:
        """(nq,) nominal standing configuration."""
        ...

    @property
    def q_sag_nominal(self) -> np.ndarray:
        """(3,) nominal (ankle, knee, hip) [rad]."""
        ...


__all__ = [
    "com_in_sole",
    "configuration",
    "inverse_kinematics",
    "reachable_com_z",
    "support_velocity_map",
    "trunk_pitch",
]

IK_TOLERANCE = 1e-12  # [m] and [rad] on the residual
IK_MAX_ITERATIONS = 60
KNEE_SAMPLES = 48  # knee samples of the reachable-range scan


def _sag(q_sag: Any) -> np.ndarray:
    q = np.asarray(q_sag, dtype=float).reshape(-1)
    if q.shape != (3,):
        raise ValueError(f"Expected q_sag of shape (3,) (ankle, knee, hip) [rad] but got {np.shape(q_sag)}")
    return q


def _pitch_of(R: np.ndarray) -> float:
    return float(np.arctan2(R[0, 2], R[2, 2]))


def configuration(robot: Robot, q_sag: Any, base: Any = None) -> np.ndarray:
    """Return (nq,) with both legs at ``q_sag`` and the other joints nominal (see Robot.configuration)."""
    qs = _sag(q_sag)
    q = robot.q_nominal.copy()
    for leg in robot.legs:
        q[list(leg.q_index)] = leg.sign * qs
    if base is not None:
        x, z, pitch = (float(b) for b in base)
        q[:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.utils.rotate("y", pitch), np.array([x, 0.0, z])))
        return q
    q[:7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    model, data = robot.model, robot.data
    pin.framesForwardKinematics(model, data, q)
    left, right = (data.oMf[leg.sole_frame_id] for leg in robot.legs)
    T_base_sole = pin.SE3(left.rotation, 0.5 * (left.translation + right.translation))
    q[:7] = pin.SE3ToXYZQUAT(T_base_sole.inverse())
    return q


def com_in_sole(robot: Robot, q_sag: Any) -> np.ndarray:
    """Return the CoM (x, z) [m] in the sole frame."""
    com = pin.centerOfMass(robot.model, robot.data, configuration(robot, q_sag))
    return np.array([com[0], com[2]])


def trunk_pitch(robot: Robot, q_sag: Any) -> float:
    """Return the base pitch [rad] in the sole frame."""
    q = configuration(robot, q_sag)
    return _pitch_of(pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix())


def _selection(robot: Robot) -> np.ndarray:
    E = np.zeros((robot.model.nv, 3))
    for leg in robot.legs:
        E[list(leg.v_index), [0, 1, 2]] = leg.sign
    return E


def _support_map_at(robot: Robot, q: np.ndarray) -> np.ndarray:
    """S (nv, 3) at the full configuration q; needs computeJointJacobians + frame placements done."""
    E = _selection(robot)
    J = np.vstack([pin.getFrameJacobian(robot.model, robot.data, leg.sole_frame_id, pin.LOCAL) for leg in robot.legs])
    v_base = -np.linalg.lstsq(J[:, :6], J @ E, rcond=None)[0]
    E[:6] = v_base
    return E


def support_velocity_map(robot: Robot, q_sag: Any) -> np.ndarray:
    """Return S (nv, 3): v = S @ qdot_sag keeps both soles fixed (base velocity in pin's local frame)."""
    q = configuration(robot, q_sag)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    return _support_map_at(robot, q)


def _task(robot: Robot, q_sag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (com_x, com_z, pitch) and its Jacobian (3, 3) with respect to q_sag."""
    model, data = robot.model, robot.data
    q = configuration(robot, q_sag)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    S = _support_map_at(robot, q)
    J_com = pin.jacobianCenterOfMass(model, data, q, False)
    R = data.oMi[1].rotation
    value = np.array([data.com[0][0], data.com[0][2], _pitch_of(R)])
    jac = np.vstack([(J_com @ S)[[0, 2]], (R @ S[3:6])[1]])
    return value, jac


def _newton(robot: Robot, target: np.ndarray, q0: np.ndarray, free: list[int]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Newton with backtracking on the task rows matching ``free`` coordinates of q_sag."""
    rows = [0, 2] if len(free) == 2 else [0, 1, 2]
    q = q0.copy()
    value, jac = _task(robot, q)
    err = value[rows] - target[rows]
    for _ in range(IK_MAX_ITERATIONS):
        if np.max(np.abs(err)) <= IK_TOLERANCE:
            return q, value, True
        step = np.linalg.lstsq(jac[np.ix_(rows, free)], -err, rcond=None)[0]
        step *= min(1.0, 0.3 / max(float(np.max(np.abs(step))), 1e-300))
        alpha = 1.0
        while True:
            trial = q.copy()
            trial[free] += alpha * step
            t_value, t_jac = _task(robot, trial)
            t_err = t_value[rows] - target[rows]
            if np.linalg.norm(t_err) < np.linalg.norm(err) or alpha < 1e-4:
                break
            alpha *= 0.5
        if alpha < 1e-4 and np.linalg.norm(t_err) >= np.linalg.norm(err):
            break  # the line search found no decrease: the target is out of reach from here
        q, value, jac, err = trial, t_value, t_jac, t_err
    return q, value, bool(np.max(np.abs(err)) <= 1e-10)


def _limits(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Return the (ankle, knee, hip) lower and upper bounds [rad] of q_sag, both legs' limits."""
    lower, upper = np.full(3, -np.inf), np.full(3, np.inf)
    for leg in robot.legs:
        lo = robot.model.lowerPositionLimit[list(leg.q_index)] * leg.sign
        hi = robot.model.upperPositionLimit[list(leg.q_index)] * leg.sign
        lower = np.maximum(lower, np.minimum(lo, hi))
        upper = np.minimum(upper, np.maximum(lo, hi))
    return lower, upper


def _within(robot: Robot, q_sag: np.ndarray, slack: float = 1e-12) -> bool:
    lower, upper = _limits(robot)
    return bool(np.all(q_sag >= lower - slack) and np.all(q_sag <= upper + slack))


def inverse_kinematics(
    robot: Robot, com_x: float, com_z: float, trunk_pitch: float = 0.0, q_init: Any = None, explain: bool = True
) -> np.ndarray:
    """Return q_sag (3,) [rad] with the CoM at (com_x, com_z) [m] and the base at ``trunk_pitch`` [rad]."""
    target = np.array([com_x, com_z, trunk_pitch], dtype=float)
    if not np.all(np.isfinite(target)):
        raise UnreachableTarget(f"CoM target (x={com_x} m, z={com_z} m, trunk pitch={trunk_pitch} rad) is not finite")
    q0 = robot.q_sag_nominal if q_init is None else _sag(q_init)
    q, _value, ok = _newton(robot, target, q0, [0, 1, 2])
    if ok and _within(robot, q):
        return q
    if not explain:
        raise UnreachableTarget(
            f"CoM target (x={com_x:.4f} m, z={com_z:.4f} m, trunk pitch={trunk_pitch:.4f} rad) is out of reach "
            f"of {robot.name}"
        )
    try:
        z_min, z_max = reachable_com_z(robot, com_x, trunk_pitch)
        reach = f"reachable CoM z at that x and pitch: [{z_min:.4f}, {z_max:.4f}] m"
    except UnreachableTarget as error:
        reach = str(error)
    raise UnreachableTarget(
        f"CoM target (x={com_x:.4f} m, z={com_z:.4f} m, trunk pitch={trunk_pitch:.4f} rad) is out of reach "
        f"of {robot.name}; {reach}"
    )


def _solve_at_knee(robot: Robot, knee: float, target: np.ndarray, guess: np.ndarray) -> tuple[np.ndarray, float, bool]:
    q0 = guess.copy()
    q0[1] = knee
    q, value, ok = _newton(robot, target, q0, [0, 2])
    return q, float(value[1]), ok


def reachable_com_z(robot: Robot, com_x: float = 0.0, trunk_pitch: float = 0.0) -> tuple[float, float]:
    """Return (z_min, z_max) [m]: the CoM heights reachable within joint limits at that x and pitch.

    The knee is scanned from its lower to its upper limit; at each knee value the ankle and hip
    put the CoM at ``com_x`` and the base at ``trunk_pitch``. Where the ankle or hip limit is crossed
    the boundary is refined by bisection on the knee angle.
    """
    lower, upper = _limits(robot)
    target = np.array([com_x, 0.0, trunk_pitch])
    guess = np.array([0.0, lower[1], 0.0])
    knees = np.linspace(lower[1], upper[1], KNEE_SAMPLES)
    samples: list[tuple[float, np.ndarray, float, bool]] = []
    for knee in knees:
        q, z, ok = _solve_at_knee(robot, float(knee), target, guess)
        if ok:
            guess = q
        samples.append((float(knee), q, z, ok and _within(robot, q)))
    heights = [z for _, _, z, feasible in samples if feasible]
    for (k0, q0, _, f0), (k1, q1, _, f1) in itertools.pairwise(samples):
        if f0 == f1:
            continue
        inside, outside, q_in = (k0, k1, q0) if f0 else (k1, k0, q1)
        for _ in range(40):
            mid = 0.5 * (inside + outside)
            q, z, ok = _solve_at_knee(robot, mid, target, q_in)
            if ok and _within(robot, q):
                inside, q_in = mid, q
                heights.append(z)
            else:
                outside = mid
    if not heights:
        raise UnreachableTarget(
            f"no posture of {robot.name} within its joint limits keeps the CoM at x={com_x:.4f} m "
            f"with trunk pitch={trunk_pitch:.4f} rad"
        )
    return min(heights), max(heights)
