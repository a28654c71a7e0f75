"""Resonance frequencies δ₁, δ₂ of the clamped compliant biped, from its Pinocchio model (§III-A).

Model: both soles clamped to the ground, both legs in sync, motors locked, the compliant
sagittal joints (ankle and knee pitch on the paper's robot) are torsional springs and every
other joint is rigid. The reduced coordinates θ are the synced link-side angles of the
compliant sagittal joints (their spring deflections up to sign and preload). With
S = ∂v/∂θ̇ the support velocity map restricted to those columns (floating base included,
both soles fixed):

- M = Sᵀ M(q) S, the reduced inertia [kg m²];
- K = the springs of both legs, Σ_legs k [N m/rad];
- G = −∂²V_g/∂θ², the gravity stiffness [N m/rad]: minus the Hessian of the gravity potential
  along the constrained motion. It is the central difference of the reduced gravity torque
  Sᵀ(q(θ)) g(q(θ)), with g from ``pin.computeGeneralizedGravity``; differentiating the reduced
  torque (rather than projecting ∂g/∂q) keeps the curvature of the constraint manifold.

The generalized eigenproblem (K − G) v = λ M v (``scipy.linalg.eigh``) gives δᵢ = √λᵢ / 2π;
a mode with λ ≤ 0 is unstable (the springs do not hold the posture against gravity).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
import scipy.linalg
from numpy.typing import NDArray

from robot.errors import InvalidParameter, RobotDescriptionError

if TYPE_CHECKING:
    from robot._robot import Robot

__all__ = [
    "PAPER_COM_X",
    "PAPER_Z0",
    "ReducedModel",
    "ResonanceMode",
    "ResonanceResult",
    "compliant_coordinates",
    "reduced_model",
    "resonance_frequencies",
    "solve_modes",
]

#: The paper's stance posture (§IV): CoM height z₀ [m] and forward offset x₀ [m] over the soles.
PAPER_Z0 = 0.36
PAPER_COM_X = 0.005

_STEP = 1e-5  # finite-difference step of the gravity stiffness [rad]


@dataclass(frozen=True)
class ReducedModel:
    """Linearised dynamics of the clamped robot in the synced compliant coordinates θ (n,).

    Attributes:
        coordinates: Sagittal role of each coordinate ("ankle", "knee" or "hip").
        joints: The compliant joints each coordinate deflects (both legs), per coordinate.
        signs: Sync sign of each of those joints (joint value = sign * θ) [-].
        stiffnesses: Spring stiffness of each of those joints [N m/rad].
        q_sag: The posture (ankle, knee, hip) [rad] it is linearised about.
        mass: Reduced inertia M (n, n) [kg m²].
        stiffness: Spring stiffness K (n, n) [N m/rad], both legs.
        gravity_stiffness: G = −∂²V_g/∂θ² (n, n) [N m/rad].
        gravity_torque: ∂V_g/∂θ = Sᵀ g(q) at the posture (n,) [N m], what the springs carry.
        gravity: Gravity magnitude g₀ [m/s²] of the model.
    """

    coordinates: tuple[str, ...]
    joints: tuple[tuple[str, ...], ...]
    signs: tuple[tuple[float, ...], ...]
    stiffnesses: tuple[tuple[float, ...], ...]
    q_sag: NDArray[np.float64]
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    gravity_stiffness: NDArray[np.float64]
    gravity_torque: NDArray[np.float64]
    gravity: float


@dataclass(frozen=True)
class ResonanceMode:
    """One mode of (K − G) v = λ M v.

    Attributes:
        eigenvalue: λ [1/s²].
        frequency: δ = √λ / 2π [Hz], NaN when unstable.
        stable: λ > 0.
        shape: Mode shape over the coordinates, largest entry +1 [-].
    """

    eigenvalue: float
    frequency: float
    stable: bool
    shape: NDArray[np.float64]

    def describe(self, coordinates: tuple[str, ...]) -> str:
        """One line on which joints deflect, e.g. ``ankle +1.00, knee -0.31``."""
        return ", ".join(f"{c} {s:+.2f}" for c, s in zip(coordinates, self.shape, strict=True))


@dataclass(frozen=True)
class ResonanceResult:
    """Modes of the clamped robot at one posture, lowest first.

    Attributes:
        model: The reduced model they come from.
        modes: The modes, ascending eigenvalue.
        com: CoM (x, z) [m] in the sole frame at the posture.
    """

    model: ReducedModel
    modes: tuple[ResonanceMode, ...]
    com: tuple[float, float]

    @property
    def delta1(self) -> float:
        """First (base) resonance frequency δ₁ [Hz], NaN when that mode is unstable."""
        return self.modes[0].frequency

    @property
    def delta2(self) -> float | None:
        """Second resonance δ₂ [Hz], None with a single compliant coordinate."""
        return self.modes[1].frequency if len(self.modes) > 1 else None


def compliant_coordinates(robot: Robot) -> list[tuple[int, str, list[tuple[str, float, float]]]]:
    """The sagittal coordinates that carry springs: (index in q_sag, role, [(joint, sign, k)]).

    Raises:
        RobotDescriptionError: The robot has no compliant sagittal joint.
    """
    stiffness = {c.name: c.stiffness for c in robot.compliant}
    found = []
    for i, sag in enumerate(robot.sagittal_joints):
        springs = [(j, s, stiffness[j]) for j, s in zip(sag.joints, sag.signs, strict=True) if j in stiffness]
        if springs:
            found.append((i, sag.role, springs))
    if not found:
        raise RobotDescriptionError(
            f"robot '{robot.name}': no compliant sagittal joint; compliant joints are "
            f"{[c.name for c in robot.compliant]}, sagittal joints "
            f"{[j for s in robot.sagittal_joints for j in s.joints]}"
        )
    return found


def reduced_model(robot: Robot, q_sag: Any) -> ReducedModel:
    """Linearise the clamped robot about the sagittal posture ``q_sag`` (ankle, knee, hip) [rad].

    Args:
        robot: The robot (from :func:`robot.load`).
        q_sag: Posture (3,) [rad], left-leg URDF values.

    Returns:
        The reduced model (M, K, G) in the compliant coordinates.
    """
    q_sag = np.array(q_sag, dtype=float).reshape(-1)
    if q_sag.shape != (3,) or not np.all(np.isfinite(q_sag)):
        raise InvalidParameter(f"q_sag must be 3 finite angles (ankle, knee, hip) [rad], got {q_sag!r}")
    coords = compliant_coordinates(robot)
    index = [i for i, _, _ in coords]
    model = robot.model
    data = model.createData()

    def reduced_gravity(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        posture = q_sag.copy()
        posture[index] += theta
        q = robot.configuration(posture)
        S = robot.support_velocity_map(posture)[:, index]
        return S.T @ pin.computeGeneralizedGravity(model, data, q)

    n = len(index)
    hessian = np.empty((n, n))
    for k in range(n):
        step = np.zeros(n)
        step[k] = _STEP
        hessian[:, k] = (reduced_gravity(step) - reduced_gravity(-step)) / (2.0 * _STEP)
    q = robot.configuration(q_sag)
    S = robot.support_velocity_map(q_sag)[:, index]
    mass = S.T @ pin.crba(model, data, q) @ S
    mass = 0.5 * (mass + mass.T)
    springs = [springs for _, _, springs in coords]
    return ReducedModel(
        coordinates=tuple(role for _, role, _ in coords),
        joints=tuple(tuple(j for j, _, _ in s) for s in springs),
        signs=tuple(tuple(float(sign) for _, sign, _ in s) for s in springs),
        stiffnesses=tuple(tuple(float(k) for _, _, k in s) for s in springs),
        q_sag=q_sag,
        mass=mass,
        stiffness=np.diag([sum(sign**2 * k for _, sign, k in s) for s in springs]),
        gravity_stiffness=-0.5 * (hessian + hessian.T),
        gravity_torque=reduced_gravity(np.zeros(n)),
        gravity=float(np.linalg.norm(model.gravity.linear)),
    )


def solve_modes(model: ReducedModel) -> tuple[ResonanceMode, ...]:
    """Solve (K − G) v = λ M v; modes in ascending λ, shapes scaled to a largest entry of +1."""
    eigenvalues, vectors = scipy.linalg.eigh(model.stiffness - model.gravity_stiffness, model.mass)
    modes = []
    for lam, vector in zip(eigenvalues, vectors.T, strict=True):
        shape = vector / vector[np.argmax(np.abs(vector))]
        stable = bool(lam > 0.0)
        frequency = float(np.sqrt(lam) / (2.0 * np.pi)) if stable else float("nan")
        modes.append(ResonanceMode(float(lam), frequency, stable, shape))
    return tuple(modes)


def resonance_frequencies(
    robot: Robot, z0: float = PAPER_Z0, com_x: float = PAPER_COM_X, trunk_pitch: float = 0.0
) -> ResonanceResult:
    """Resonance frequencies of the clamped robot standing with its CoM at (com_x, z0).

    Args:
        robot: The robot (from :func:`robot.load`).
        z0: CoM height over the soles [m] (the paper's z₀ = 0.36 m by default).
        com_x: CoM x in the sole frame [m] (the paper's x₀ = 0.005 m).
        trunk_pitch: Trunk pitch [rad] of the posture.

    Returns:
        The modes at the posture from :meth:`Robot.inverse_kinematics`.

    Raises:
        InvalidParameter: z0, com_x or trunk_pitch is not finite.
        UnreachableTarget: The CoM target is out of reach.
    """
    for name, value in (("z0", z0), ("com_x", com_x), ("trunk_pitch", trunk_pitch)):
        if not np.isfinite(value):
            raise InvalidParameter(f"{name} must be finite, got {value!r}")
    q_sag = robot.inverse_kinematics(com_x, z0, trunk_pitch)
    model = reduced_model(robot, q_sag)
    com = robot.com_in_sole(q_sag)
    return ResonanceResult(model=model, modes=solve_modes(model), com=(float(com[0]), float(com[1])))
