"""Joint position and velocity limit violations of sampled references, reported and never clamped."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from robot import Robot

__all__ = ["UNITS", "LimitViolation", "fastest_velocities", "find_limit_violations", "find_torque_violations"]

FloatArray = NDArray[np.float64]
_SLACK = 1e-9  # [rad], [rad/s], [N m]: rounding allowed at a limit
#: The unit of each kind of limit.
UNITS = {"position": "rad", "velocity": "rad/s", "torque": "N m"}


@dataclass(frozen=True)
class LimitViolation:
    """One stretch of time during which one joint leaves one of its limits.

    Attributes:
        joint: Joint name.
        time: Time of the worst sample of the stretch [s].
        value: The reference there ([rad] for a position, [rad/s] for a velocity, [N m] for a torque).
        limit: The limit it breaks (same unit).
        kind: "position", "velocity" or "torque".
        start: First sample of the stretch [s].
        end: Last sample of the stretch [s].
    """

    joint: str
    time: float
    value: float
    limit: float
    kind: str
    start: float
    end: float

    @property
    def unit(self) -> str:
        """The unit of ``value`` and ``limit``: "rad", "rad/s" or "N m"."""
        return UNITS[self.kind]

    def __str__(self) -> str:
        unit = self.unit
        return (
            f"{self.joint} {self.kind} {self.value:.4f} {unit} beyond its limit {self.limit:.4f} {unit} at "
            f"t = {self.time:.3f} s (from {self.start:.3f} s to {self.end:.3f} s)"
        )


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Return (first, last) sample index of each run of True in ``mask`` (1-D)."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _collect(
    names: tuple[str, ...],
    t: FloatArray,
    values: FloatArray,
    excess: FloatArray,
    limit_of: Callable[[int, int], float],
    kind: str,
) -> list[LimitViolation]:
    out = []
    over = excess > _SLACK
    for j in np.flatnonzero(over.any(axis=0)):
        for first, last in _runs(over[:, j]):
            worst = first + int(np.argmax(excess[first : last + 1, j]))
            out.append(
                LimitViolation(
                    joint=names[j],
                    time=float(t[worst]),
                    value=float(values[worst, j]),
                    limit=limit_of(worst, int(j)),
                    kind=kind,
                    start=float(t[first]),
                    end=float(t[last]),
                )
            )
    return out


def fastest_velocities(t: FloatArray, positions: FloatArray, velocities: FloatArray) -> FloatArray:
    """Per sample, the sampled velocity or the mean velocity of a step beside it, whichever is faster [rad/s].

    A velocity peak between two samples shows in the step: |Δq|/Δt above the limit means the joint
    exceeded it in between, even when both sampled velocities are within it.
    """
    if len(t) < 2:
        return velocities
    mean = np.diff(positions, axis=0) / np.diff(t)[:, None]
    candidates = np.stack([velocities, np.vstack([mean[:1], mean]), np.vstack([mean, mean[-1:]])])
    pick = np.argmax(np.abs(candidates), axis=0)
    return np.take_along_axis(candidates, pick[None], axis=0)[0]


def find_limit_violations(
    robot: Robot, t: FloatArray, positions: FloatArray, velocities: FloatArray
) -> tuple[LimitViolation, ...]:
    """Return every stretch where a joint leaves its position or velocity limits, sorted by time.

    Args:
        robot: The robot, whose ``lower``, ``upper`` [rad] and ``velocity_cap`` [rad/s] apply.
        t: (N,) sample times [s].
        positions: (N, n_joints) joint positions [rad], ``robot.joint_names`` order.
        velocities: (N, n_joints) joint velocities [rad/s]; a step whose mean velocity |Δq|/Δt
            exceeds the limit counts too (the joint exceeded it between the samples).
    """
    names = tuple(robot.joint_names)
    lower, upper = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    speed = robot.velocity_cap
    below, above = lower - positions, positions - upper

    def position_limit(k: int, j: int) -> float:
        return float(lower[j] if below[k, j] > above[k, j] else upper[j])

    fastest = fastest_velocities(t, positions, velocities)

    def velocity_limit(k: int, j: int) -> float:
        return float(np.sign(fastest[k, j]) * speed[j])

    found = _collect(names, t, positions, np.maximum(below, above), position_limit, "position")
    found += _collect(names, t, fastest, np.abs(fastest) - speed, velocity_limit, "velocity")
    return tuple(sorted(found, key=lambda v: (v.time, v.joint, v.kind)))


def find_torque_violations(robot: Robot, t: FloatArray, torques: FloatArray) -> tuple[LimitViolation, ...]:
    """Return every stretch where a joint needs more torque than its effort limit, sorted by time.

    Args:
        robot: The robot, whose ``effort_cap`` [N m] applies (none where the URDF gives 0).
        t: (N,) sample times [s].
        torques: (N, n_joints) joint torques the motion needs [N m], ``robot.joint_names`` order.
    """
    effort = robot.effort_cap
    excess = np.abs(torques) - effort

    def torque_limit(k: int, j: int) -> float:
        return float(np.sign(torques[k, j]) * effort[j])

    found = _collect(tuple(robot.joint_names), t, torques, excess, torque_limit, "torque")
    return tuple(sorted(found, key=lambda v: (v.time, v.joint)))
