"""Forward dynamics of the clamped robot on its full Pinocchio model (springs, damping, moving floor).

This is the time-domain counterpart of :mod:`core.resonance.model`: nothing here uses the reduced
model's inertia or gravity stiffness. The full floating-base model moves under

- gravity g₀ + a(t) along −z, where a(t) is the vertical acceleration of the platform the
  soles are clamped to (in the platform's frame a vertical platform acceleration is exactly an
  added uniform gravity);
- the springs of the compliant joints, τⱼ = −kⱼ (qⱼ − q₀ⱼ) + pⱼ, with the preload pⱼ that makes
  the posture q₀ an equilibrium (the gravity torque the springs carry, shared in proportion to
  stiffness);
- a viscous damping torque on the compliant joints (a symmetric matrix per leg, chosen so that
  the reduced damping is the one given);
- the constraints: both soles fixed (6D each) and every other joint locked at q₀, enforced on
  the accelerations (Gauss's principle, pseudo-inverse for the redundant closed chain) with
  Baumgarte stabilisation of the drift.

The state is (Δq, v) with q = q₀ ⊕ Δq integrated by :func:`scipy.integrate.solve_ivp`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import scipy.linalg
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from core.resonance.model import ReducedModel
from robot.errors import RobotDescriptionError, SimulationError

if TYPE_CHECKING:
    from robot._robot import Robot

__all__ = ["ClampedDynamics"]

_BAUMGARTE = 20.0  # [1/s]


class ClampedDynamics:
    """The clamped robot's constrained forward dynamics about a reduced model's posture.

    Args:
        robot: The robot (from :func:`robot.load`).
        reduced: The reduced model at the posture (for the posture, springs and preload only).
        damping: Reduced damping matrix C (n, n) [N m s/rad] over the compliant coordinates.
    """

    def __init__(self, robot: Robot, reduced: ReducedModel, damping: NDArray[np.float64]) -> None:
        self.model = pin.Model(robot.model)
        self.data = self.model.createData()
        self.gravity = reduced.gravity
        self._robot = robot
        self.q_sag = np.array(reduced.q_sag, dtype=float)
        roles = [s.role for s in robot.sagittal_joints]
        self.sagittal_index = [roles.index(role) for role in reduced.coordinates]
        self.q0 = robot.configuration(self.q_sag)
        nv = self.model.nv
        self.joint_names: list[str] = [j for joints in reduced.joints for j in joints]
        legs = {len(joints) for joints in reduced.joints}
        if legs != {2}:
            raise RobotDescriptionError(
                f"robot '{robot.name}': the clamped simulation needs each compliant coordinate sprung in "
                f"both legs, got joints {reduced.joints}"
            )
        self.v_index = np.array([self.model.joints[self.model.getJointId(j)].idx_v for j in self.joint_names])
        self.q_index = np.array([self.model.joints[self.model.getJointId(j)].idx_q for j in self.joint_names])
        signs = np.array([s for group in reduced.signs for s in group])
        k = np.array([s for group in reduced.stiffnesses for s in group])
        share = k / np.repeat(np.diag(reduced.stiffness), 2)
        self.stiffness = k
        self.preload = signs * share * np.repeat(reduced.gravity_torque, 2)
        self.rest_deflection = -self.preload / k
        # Per-leg damping: C_full[v_j, v_l] = s_j s_l C[i, m] / 2 for joints j, l of the same leg.
        n = len(reduced.coordinates)
        self.damping = np.zeros((2 * n, 2 * n))
        for leg in range(2):
            rows = np.arange(n) * 2 + leg
            self.damping[np.ix_(rows, rows)] = np.outer(signs[rows], signs[rows]) * np.asarray(damping) / 2.0
        locked = sorted({self.model.joints[j].idx_v for j in range(2, self.model.njoints)} - set(self.v_index.tolist()))
        self.locked_v = np.array(locked, dtype=int)
        self.locked_q = np.array(
            [self.model.joints[j].idx_q for j in range(2, self.model.njoints) if self.model.joints[j].idx_v in locked]
        )
        self.sole_ids = [leg.sole_frame_id for leg in robot.legs]
        pin.framesForwardKinematics(self.model, self.data, self.q0)
        self.sole_ref = [self.data.oMf[f].copy() for f in self.sole_ids]
        self.selection = np.zeros((self.locked_v.size, nv))
        self.selection[np.arange(self.locked_v.size), self.locked_v] = 1.0

    def configuration(self, dq: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return the configuration q = q₀ ⊕ Δq (nq,)."""
        return pin.integrate(self.model, self.q0, dq)

    def deflections(self, dq: NDArray[np.float64]) -> NDArray[np.float64]:
        """Spring deflections (link − motor) [rad] of the compliant joints at q₀ ⊕ Δq.

        The project's convention (:data:`core.dynamics.rigid.DEFLECTION_CONVENTION`): at rest this is the
        same −τ/K as :func:`core.dynamics.rigid.check_dynamics` gives at the same posture.
        """
        return np.asarray(dq)[self.v_index] + self.rest_deflection

    def acceleration(self, q: NDArray[np.float64], v: NDArray[np.float64], platform: float) -> NDArray[np.float64]:
        """v̇ (nv,) under gravity g₀ + ``platform`` [m/s²] with the soles clamped and the motors locked."""
        model, data = self.model, self.data
        model.gravity.linear = np.array([0.0, 0.0, -(self.gravity + platform)])
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        tau = -pin.nonLinearEffects(model, data, q, v)
        tau[self.v_index] += (
            -self.stiffness * (q[self.q_index] - self.q0[self.q_index]) + self.preload - self.damping @ v[self.v_index]
        )
        rows = []
        drift = []
        for frame, ref in zip(self.sole_ids, self.sole_ref, strict=True):
            jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL)
            rows.append(jac)
            error = pin.log6(ref.actInv(data.oMf[frame])).vector
            bias = pin.getFrameAcceleration(model, data, frame, pin.LOCAL).vector
            drift.append(bias + 2.0 * _BAUMGARTE * (jac @ v) + _BAUMGARTE**2 * error)
        rows.append(self.selection)
        lock_error = q[self.locked_q] - self.q0[self.locked_q]
        drift.append(2.0 * _BAUMGARTE * v[self.locked_v] + _BAUMGARTE**2 * lock_error)
        jac = np.vstack(rows)
        factor = scipy.linalg.cho_factor(mass)
        free = scipy.linalg.cho_solve(factor, tau)
        minv_jt = scipy.linalg.cho_solve(factor, jac.T)
        correction = np.linalg.lstsq(jac @ minv_jt, jac @ free + np.concatenate(drift), rcond=1e-10)[0]
        return free - minv_jt @ correction

    def simulate(
        self,
        time: NDArray[np.float64],
        platform: Callable[[float], float],
        initial_theta: NDArray[np.float64] | None = None,
        rtol: float = 1e-7,
    ) -> NDArray[np.float64]:
        """Integrate from rest (or from a deflected posture) and return the deflections (T, 2n) [rad].

        Args:
            time: Output times [s], increasing, starting at the initial time.
            platform: Vertical platform acceleration a(t) [m/s²].
            initial_theta: Initial offset of the compliant coordinates from the posture (n,) [rad]
                (both legs in sync, soles in place, at zero velocity). None: at rest.
            rtol: Relative tolerance of the integrator.
        """
        nv = self.model.nv
        dq0 = np.zeros(nv)
        if initial_theta is not None:
            posture = self.q_sag.copy()
            posture[self.sagittal_index] += np.asarray(initial_theta, dtype=float)
            dq0 = pin.difference(self.model, self.q0, self._robot.configuration(posture))

        def rhs(t: float, state: NDArray[np.float64]) -> NDArray[np.float64]:
            dq, v = state[:nv], state[nv:]
            q = self.configuration(dq)
            jac = pin.dIntegrate(self.model, self.q0, dq, pin.ArgumentPosition.ARG1)
            return np.concatenate([np.linalg.solve(jac, v), self.acceleration(q, v, platform(t))])

        solution = solve_ivp(
            rhs, (float(time[0]), float(time[-1])), np.concatenate([dq0, np.zeros(nv)]),
            method="DOP853", t_eval=time, rtol=rtol, atol=1e-9,
        )  # fmt: skip
        if not solution.success:
            raise SimulationError(
                f"the clamped simulation failed at t = {solution.t[-1]:.4f} s of {time[-1]:.4f} s: {solution.message}"
            )
        return np.array([self.deflections(state[:nv]) for state in solution.y.T])
