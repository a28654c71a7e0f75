"""Motor-side references of the series-elastic joints: what the motors must do so that the links follow the plan.

The exported joint references are link angles q. Sent to the motors of the series-elastic joints as they
are (the paper's way), the springs deflect under the load and the links lag behind. The spring-aware motor
references add the deflection that the motion's own joint torques cause: with τ from the inverse dynamics
of the plan (:func:`core.dynamics.rigid.check_dynamics`) and deflection = q − θ_m = −τ/K,

    θ_m = q + τ/K,    θ̇_m = q̇ + τ̇/K

(τ̇ by central differences of τ at the reference rate; the torque jumps where the planned acceleration
jumps, at touch-down and lift-off, so θ̇_m has a short spike there). The servo (non-compliant) joints keep
their link references.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from robot.errors import InvalidParameter

if TYPE_CHECKING:
    from core.dynamics.rigid import DynamicsCheck
    from core.refs.joint_refs import JointReferences
    from robot import Robot

__all__ = ["MOTOR_KINDS", "MotorKind", "MotorReferences", "motor_references", "spring_aware_offsets"]

FloatArray = NDArray[np.float64]
MotorKind = Literal["link", "spring-aware"]
#: "link": the motors play the link references (the paper); "spring-aware": θ_m = q + τ/K.
MOTOR_KINDS: tuple[str, ...] = ("link", "spring-aware")


@dataclass(frozen=True)
class MotorReferences:
    """Motor angle references of every actuated joint.

    Attributes:
        t: (N,) sample times [s].
        kind: "link" or "spring-aware".
        joint_names: Actuated joints, model order.
        positions: (N, n_joints) motor angles [rad] (servo joints: their link references).
        velocities: (N, n_joints) motor velocities [rad/s].
        rest_deflection: (n_compliant,) static spring deflection of the references' first sample (at rest),
            −τ/K [rad]: the link at rest is at motor angle + this.
    """

    t: FloatArray
    kind: str
    joint_names: tuple[str, ...]
    positions: FloatArray
    velocities: FloatArray
    rest_deflection: FloatArray


def spring_aware_offsets(dyn: DynamicsCheck, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return τ/K [rad] and its time derivative [rad/s] per compliant joint, (N, n_compliant) each."""
    offset = -dyn.deflection  # τ/K = −deflection
    rate = np.gradient(offset, t, axis=0) if len(t) > 1 else np.zeros_like(offset)
    return offset, np.asarray(rate, dtype=np.float64)


def motor_references(refs: JointReferences, dyn: DynamicsCheck, robot: Robot, kind: str = "link") -> MotorReferences:
    """Motor references of ``refs`` (link references) on ``robot``, given their rigid check ``dyn``.

    Args:
        refs: The link references.
        dyn: Their true-dynamics check (torques τ, deflection −τ/K).
        robot: The robot.
        kind: One of :data:`MOTOR_KINDS`.

    Raises:
        InvalidParameter: Unknown ``kind``, or ``dyn`` not computed on ``refs``' samples.
    """
    if kind not in MOTOR_KINDS:
        raise InvalidParameter(f"unknown motor references {kind!r}; valid: {', '.join(MOTOR_KINDS)}")
    if len(dyn.t) != len(refs.t):
        raise InvalidParameter(f"the dynamics check has {len(dyn.t)} samples, the references {len(refs.t)}")
    columns = [refs.joint_names.index(c.name) for c in robot.compliant]
    positions = refs.joint_positions.copy()
    velocities = refs.joint_velocities.copy()
    if kind == "spring-aware":
        offset, rate = spring_aware_offsets(dyn, refs.t)
        positions[:, columns] += offset
        velocities[:, columns] += rate
    rest = dyn.deflection[0].copy() if len(dyn.t) else np.zeros(len(columns))
    for array in (positions, velocities, rest):
        array.flags.writeable = False
    return MotorReferences(refs.t, kind, refs.joint_names, positions, velocities, rest)
