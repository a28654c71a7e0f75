"""Joint references from momenta (§III-D, eqs. 19-29), computed with Pinocchio.

At every sample the reduced velocities v_red = (ẋ_b, ż_b, θ̇_b, q̇ of the synchronized legs) solve
one 6×6 system K(q) v_red = h built from Pinocchio's centroidal momentum map (rows P_x, P_z, L_y
of A_g, at the CoM, world axes) and the sole frame Jacobian (rows v_x, v_z, ω_y, world-aligned):

    h = (m·ẋ_G, m·ż_G, L_y, v_sole,x, v_sole,z, 0).

In support the planned sole velocity is zero (the feet are fixed); in flight it is the planned swing
while the momenta are the ballistic ones of the plan. The paper's 3×3 matrix M (24) is the Schur
complement of the sole rows (the momenta of a joint motion with the sole fixed); its condition
number, in consistent units, detects the straight-knee singularity.

Two integrators, one Pinocchio evaluation per sample:

* ``"trapezoidal"``: the paper's open-loop eq. (29), with M_[k] evaluated at the Euler prediction
  (explicit trapezoidal rule). Its CoM and sole drift are reported, not corrected.
* ``"feedback"`` (default): a second-order predictor q̃_k = q_{k-1} + Δt(3/2 v_{k-1} − 1/2 v_{k-2}),
  then one Newton step on the CoM and sole position errors of q̃_k with the same matrix K
  (the L_y row has no position and keeps the predictor's value). Where the plan says the predictor
  cannot be accurate (in flight, where the soles swing fast, and just after a phase change, where the
  planned accelerations jump), one more Newton step comes first, so that v_k is solved at the
  converged q_k. Samples whose last Newton step was still large, or whose FK error is, are refined to
  convergence after the loop (none on the default preset). Nothing drifts.

The exported references are measured by forward kinematics afterwards (CoM, both soles), vectorised
over the samples (:func:`core.sagittal.planar_kinematics`, independent of the loop's Pinocchio
evaluations; tested against Pinocchio's own FK), or by Pinocchio per sample for a chain that leaves
the sagittal plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv

from core.errors import InfeasibleHop, InvalidParameter, SingularPosture
from core.joint_limits import LimitViolation, find_limit_violations
from core.sagittal import SagittalModel, planar_kinematics, sagittal_model, to_full
from core.samples import PHASES

if TYPE_CHECKING:
    from core.planner import HopPlan
    from core.samples import PlanSamples
    from robot import Robot

__all__ = ["METHODS", "JointReferences", "LimitViolation", "compute_joint_references", "condition_numbers", "evaluate"]

FloatArray = NDArray[np.float64]
Method = Literal["feedback", "trapezoidal"]
METHODS: tuple[str, ...] = ("feedback", "trapezoidal")

#: Condition number of the unit-consistent M above which the posture counts as singular [-].
SINGULAR_CONDITION = 1.0e3
#: FK errors above which a feedback sample is refined by more Newton steps [m].
REFINE_TOLERANCE = 1e-9
#: Newton corrections above which a feedback sample's velocity is solved again at the corrected q [rad, m].
STEP_TOLERANCE = 1e-6
#: CoM or sole error after refinement above which the references are refused [m].
ACCURACY_LIMIT = 1e-7
#: Margin below the CoM height where M turned singular in the advised bound on z0 [m].
SINGULAR_MARGIN = 2e-3
#: Lowest export rate [Hz]: below it a flight (~0.1 s) has a handful of samples, the phase changes and the
#: touch-down fall between samples, and the multistep predictor misses by far more than one Newton step fixes.
MIN_RATE_HZ = 50.0
_REFINE_ITERATIONS = 20
_RESTART_SAMPLES = 3  # samples after a phase change with an extra Newton step (kink in v)
_CONVERGED = 1e-8  # [rad, m] last Newton step of a refined sample (it leaves an error ~1e-16 m)
_MASS_TOLERANCE = 1e-6  # [kg] between the plan's mass and the robot's


@dataclass(frozen=True)
class JointReferences:
    """Joint position and velocity references of a plan on a robot, with their accuracy.

    Attributes:
        t: Sample times [s], uniform step 1/rate_hz.
        rate_hz: Sample rate [Hz].
        method: "feedback" or "trapezoidal".
        q: (N, nq) full configurations of the robot's free-flyer model (base pose, quaternion x, y, z, w).
        v: (N, nv) full velocities (base twist in the base frame, as Pinocchio's free flyer).
        joint_names: Actuated joints, the robot's model order.
        joint_positions: (N, n_joints) [rad], ``joint_names`` order; non-sagittal joints at nominal.
        joint_velocities: (N, n_joints) [rad/s].
        base: (N, 3) base x [m], z [m] and pitch [rad] in the world.
        base_velocity: (N, 3) their time derivatives [m/s, m/s, rad/s].
        q_sag: (N, 3) (ankle, knee, hip) [rad], the paper's q1, q2, q3 (left-leg URDF values).
        v_sag: (N, 3) their velocities [rad/s].
        in_contact: (N,) whether the soles are planned on the ground.
        com: (N, 2) CoM (x, z) [m] of the exported references by forward kinematics.
        com_error_max: Largest CoM distance from the plan over the whole motion [m].
        sole_error_max: Largest distance of either sole from its foothold in support [m].
        swing_error_max: Largest distance of either sole from the planned swing in flight [m].
        condition: (N,) condition number of M (24) in consistent units (rows P/m, P/m, L_y/(m·z₀)) [-].
        condition_max: Its maximum [-].
        limit_violations: Joint position and velocity limit violations (none is clamped).
        refined_samples: How many feedback samples needed more than one Newton step.
        q_red: (N, 6) reduced coordinates of :mod:`core.sagittal` (base x, z, pitch, left-leg joints).
        v_red: (N, 6) their time derivatives.
    """

    t: FloatArray
    rate_hz: float
    method: str
    q: FloatArray
    v: FloatArray
    joint_names: tuple[str, ...]
    joint_positions: FloatArray
    joint_velocities: FloatArray
    base: FloatArray
    base_velocity: FloatArray
    q_sag: FloatArray
    v_sag: FloatArray
    in_contact: NDArray[np.bool_]
    com: FloatArray
    com_error_max: float
    sole_error_max: float
    swing_error_max: float
    condition: FloatArray
    condition_max: float
    limit_violations: tuple[LimitViolation, ...]
    refined_samples: int
    q_red: FloatArray
    v_red: FloatArray

    def __len__(self) -> int:
        return int(self.t.shape[0])


def _integrate(
    sm: SagittalModel, H: FloatArray, X: FloatArray, q0: FloatArray, dt: float, feedback: bool, extra: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """Integrate the momentum equation from q0; return Q, V (N, 6), K (N, 6, 6), |δ| (N,) and the samples done.

    Feedback, per sample: evaluate K and the measured targets at the prediction q̃_k; one solve with
    two right-hand sides gives u_k = K⁻¹(Δt/2·h_k) = Δt/2·v_k and y_k = K⁻¹(e_k + 3/2·Δt·h_k) = δ_k + 3·u_k,
    so that q_k = q̃_k + δ_k (one Newton step on the CoM and sole errors e_k; the L_y row has no
    position, e = 0) and q̃_{k+1} = q_k + Δt·(3/2·v_k − 1/2·v_{k−1}) = q̃_k + y_k − u_{k−1}
    (Adams-Bashforth). Where ``extra[k]`` (the plan's moving soles, and just after a phase change, where
    the predictor's error is far above the Newton step's reach), one more Newton step on the positions
    comes first, so that v_k is solved at the converged q_k. |δ| is the last Newton step of each sample
    (v_k was solved at q_k − δ_k); zero open loop.

    Trapezoidal (open loop): q̃_k = q_{k−1} + Δt·v_{k−1}, v_k at q̃_k, q_k = q_{k−1} + Δt/2·(v_{k−1} + v_k).
    """
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    n = H.shape[0]
    b = 0.5 * dt
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    ccm(model, data, q0)
    jacobian(model, data, fid, lwa)
    # Live views into Pinocchio's data, refreshed by every call above.
    momentum_rows, com_xz, sole_xz = data.Ag[0:5:2], data.com[0][0:3:2], data.oMf[fid].translation[0:3:2]
    Ks = np.empty((n, 6, 6))
    K_top, K_bottom = Ks[:, :3], Ks[:, 3:]
    if feedback:
        T = np.empty((n, 2, 6))  # per sample, the two right-hand sides (rows of the F-ordered (6, 2))
        np.multiply(H, b, out=T[:, 0])
        np.multiply(H, 3.0 * b, out=T[:, 1])
        T[:, 1] += X
        Q = np.empty((n + 1, 6))  # the predictions q̃_k, and one past the end
        Q[0] = q0
        u_prev, K_pre, r_pre, more = np.zeros(6), np.empty((6, 6)), np.zeros(6), extra.tolist()
        rows = zip(
            Ks,
            K_top,
            K_bottom,
            T.transpose(0, 2, 1),
            T[:, 0],
            T[:, 1],
            T[:, 1, 0:2],
            T[:, 1, 3:5],
            Q[:-1],
            Q[1:],
            strict=True,
        )
        for k, (K, top, bottom, rhs, u, y, rhs_com, rhs_sole, q, q_next) in enumerate(rows):
            if more[k]:
                ccm(model, data, q)
                K_pre[:3] = momentum_rows
                K_pre[3:] = jacobian(model, data, fid, lwa)[0:5:2]
                np.subtract(X[k, 0:2], com_xz, out=r_pre[0:2])
                np.subtract(X[k, 3:5], sole_xz, out=r_pre[3:5])
                _, _, step, info = dgesv(K_pre, r_pre)
                if info == 0:
                    q += step
            ccm(model, data, q)
            top[:] = momentum_rows
            bottom[:] = jacobian(model, data, fid, lwa)[0:5:2]
            rhs_com -= com_xz
            rhs_sole -= sole_xz
            info = dgesv(K, rhs, 0, 1)[3]  # overwrite_b: the solution replaces rhs (in place)
            if info != 0:
                return Q[:n], T[:, 0] / b, Ks, np.zeros(n), k
            np.add(q, y, out=q_next)
            q_next -= u_prev
            u_prev = u
        V = T[:, 0] / b
        delta = T[:, 1] - 3.0 * T[:, 0]
        return Q[:n] + delta, V, Ks, np.abs(delta).max(axis=1), n
    U = H * b  # solved in place: u_k = Δt/2·v_k
    P, Q = np.empty((n + 1, 6)), np.empty((n, 6))  # the Euler predictions q̃_k (one past the end), and q_k
    P[0] = Q[0] = q0
    u_prev = U[0]
    for k, (K, top, bottom, u, q, q_done, q_next) in enumerate(
        zip(Ks, K_top, K_bottom, U, P[:-1], Q, P[1:], strict=True)
    ):
        ccm(model, data, q)
        top[:] = momentum_rows
        bottom[:] = jacobian(model, data, fid, lwa)[0:5:2]
        info = dgesv(K, u, 0, 1)[3]  # overwrite_b: in place
        if info != 0:
            return Q, U / b, Ks, np.zeros(n), k
        if k:
            np.add(Q[k - 1], u_prev, out=q_done)  # q_k = q_{k−1} + Δt/2·(v_{k−1} + v_k)
            q_done += u
        np.add(q_done, u, out=q_next)  # q̃_{k+1} = q_k + Δt·v_k
        q_next += u
        u_prev = u
    return Q, U / b, Ks, np.zeros(n), n


def evaluate(sm: SagittalModel, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return K (6, 6) of the unit-mass sagittal model and the measured (com x, com z, 0, sole x, sole z, 0) [m] at q_red."""
    data, fid = sm.data, sm.sole_frames[0]
    pin.computeCentroidalMap(sm.model, data, q)
    K = np.empty((6, 6))
    K[:3] = data.Ag[0:5:2]
    K[3:] = pin.getFrameJacobian(sm.model, data, fid, pin.LOCAL_WORLD_ALIGNED)[0:5:2]
    measured = np.zeros(6)
    measured[0:2] = data.com[0][0:3:2]
    measured[3:5] = data.oMf[fid].translation[0:3:2]
    return K, measured


def _refine(
    sm: SagittalModel, Q: FloatArray, V: FloatArray, H: FloatArray, X: FloatArray, rows: NDArray[np.intp]
) -> None:
    """Newton to convergence on the CoM and sole targets at each sample of ``rows``; update Q and V there."""
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    ccm(model, data, Q[rows[0]])
    jacobian(model, data, fid, lwa)
    momentum_rows, com_xz, sole_xz = data.Ag[0:5:2], data.com[0][0:3:2], data.oMf[fid].translation[0:3:2]
    K, rhs = np.empty((6, 6)), np.zeros((2, 6))  # rhs: rows of the F-ordered (6, 2), solved in place
    for i in rows:
        q, h, x = Q[i].copy(), H[i], X[i]
        for _ in range(_REFINE_ITERATIONS):
            ccm(model, data, q)
            K[:3] = momentum_rows
            K[3:] = jacobian(model, data, fid, lwa)[0:5:2]
            rhs[0] = h
            np.subtract(x[0:2], com_xz, out=rhs[1, 0:2])
            np.subtract(x[3:5], sole_xz, out=rhs[1, 3:5])
            rhs[1, 2] = rhs[1, 5] = 0.0
            if dgesv(K, rhs.T, 0, 1)[3] != 0:
                break
            V[i] = rhs[0]
            q += rhs[1]
            if abs(rhs[1]).max() < _CONVERGED:
                break
        Q[i] = q


def _forward_kinematics(
    sm: SagittalModel, Q: FloatArray, com: FloatArray, soles: FloatArray, rows: slice | NDArray[np.intp]
) -> None:
    """Fill com[k] (2,) and soles[k] (2, 2) (left, right sole) (x, z) [m] of Q[k] for k in ``rows``.

    Vectorised over the samples for a planar pitch chain (:func:`core.sagittal.planar_kinematics`,
    checked against Pinocchio in the tests), else Pinocchio's forward kinematics per sample.
    """
    if sm.chain is not None:
        com[rows], soles[rows] = planar_kinematics(sm.chain, Q[rows])
        return
    model, data = sm.model, sm.model.createData()
    left, right = sm.sole_frames
    for k in np.arange(Q.shape[0])[rows]:
        pin.centerOfMass(model, data, Q[k])
        pin.updateFramePlacement(model, data, left)
        pin.updateFramePlacement(model, data, right)
        com[k] = data.com[0][0:3:2]
        soles[k, 0] = data.oMf[left].translation[0:3:2]
        soles[k, 1] = data.oMf[right].translation[0:3:2]


def _check_converged(
    plan: HopPlan,
    sm: SagittalModel,
    t: FloatArray,
    com: FloatArray,
    soles: FloatArray,
    X: FloatArray,
    V: FloatArray,
    rate_hz: float,
) -> None:
    """Raise InfeasibleHop when a refined sample still misses its CoM or sole target (Newton failed)."""
    error = np.maximum(np.abs(com - X[:, 0:2]).max(axis=1), np.abs(soles - X[:, None, 3:5]).max(axis=(1, 2)))
    k = int(np.argmax(error))
    if error[k] > ACCURACY_LIMIT:
        phase = PHASES[int(plan.at(t[k]).phase[0])]
        speed = float(np.max(np.abs(V[k, 3:])))
        raise InfeasibleHop(
            f"the joint references cannot follow the plan at {rate_hz:g} Hz: CoM/sole error {error[k]:.2e} m "
            f"(limit {ACCURACY_LIMIT:.0e} m) at "
            f"t = {t[k]:.3f} s ({phase}, joint speed {speed:.1f} rad/s); raise the rate, or slow the motion down "
            f"(a longer T_f, a lower v_m, or a lower z0 than {plan.params.z0:.4f} m, further from the straight knee)"
        )


def condition_numbers(K: FloatArray, length: float) -> FloatArray:
    """Condition numbers (N,) of the paper's M (24) from the stacked K (N, 6, 6), in consistent units.

    M is the Schur complement of the sole rows of K: the momenta (P_x, P_z, L_y) of a leg motion with
    the sole held fixed. K comes from the unit-mass model (rows P/m, P/m, L_y/m); the last row is also
    divided by ``length`` [m], so that M maps [rad/s] to [m/s] and its condition number does not
    depend on the choice of units. Vectorised entry by entry over the samples: the eigenvalues of MᵀM
    in closed form (trigonometric solution of the symmetric 3×3 case), the smallest from det(M)².
    """
    k = K.reshape(-1, 36).T.copy()  # (36, N): entry (i, j) of every K in row 6i + j

    def e(i: int, j: int) -> FloatArray:
        return k[6 * i + j]

    # With the (PX, PZ, RY) root, J_b = [[1, 0, r_z], [0, 1, −r_x], [0, 0, 1]] (r: base to sole): its
    # inverse only subtracts the ω_y row, scaled, from the two velocity rows.
    solved = [
        [e(3 + r, 3 + c) - e(3 + r, 2) * e(5, 3 + c) if r < 2 else e(5, 3 + c) for c in range(3)] for r in range(3)
    ]
    M = [[e(i, 3 + c) - (e(i, 0) * solved[0][c] + e(i, 1) * solved[1][c] + e(i, 2) * solved[2][c]) for c in range(3)]
         for i in range(3)]  # fmt: skip
    M[2] = [m / length for m in M[2]]
    a = [[M[0][i] * M[0][j] + M[1][i] * M[1][j] + M[2][i] * M[2][j] for j in range(3)] for i in range(3)]  # MᵀM
    q = (a[0][0] + a[1][1] + a[2][2]) / 3.0
    d0, d1, d2 = a[0][0] - q, a[1][1] - q, a[2][2] - q
    a01, a02, a12 = a[0][1], a[0][2], a[1][2]
    p = np.sqrt(np.maximum(d0**2 + d1**2 + d2**2 + 2.0 * (a01**2 + a02**2 + a12**2), 0.0) / 6.0)
    det_shifted = d0 * (d1 * d2 - a12**2) - a01 * (a01 * d2 - a12 * a02) + a02 * (a01 * a12 - d1 * a02)
    det_m = (
        M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
        - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
        + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.clip(det_shifted / (2.0 * p**3), -1.0, 1.0)
        phi = np.where(p > 0.0, np.arccos(r) / 3.0, 0.0)
        largest = q + 2.0 * p * np.cos(phi)
        middle = 3.0 * q - largest - (q + 2.0 * p * np.cos(phi + 2.0 * math.pi / 3.0))
        cond = np.sqrt(largest * largest * middle / det_m**2)  # √(λ_max/λ_min), λ_min = det(M)²/(λ_max·λ_mid)
    return np.where(np.isfinite(cond), cond, np.inf)


def _singular(
    plan: HopPlan, robot: Robot, sm: SagittalModel, s: PlanSamples, Q: FloatArray, peak: float, k: int, first: int
) -> str:
    """The SingularPosture message: where, the posture, and which parameter to change (with a bound).

    ``first`` is the first singular sample, ``k`` the straightest knee up to it. The CoM height over
    the sole at ``first`` (at most the straight leg's, :meth:`robot.Robot.reachable_com_z`) is where
    M became singular: when only the start-up or landing overshoot reaches it, the advice is a shorter
    t_startup/t_landing; else z0, lowered by how far the hops' highest CoM exceeds it, plus a margin.
    """
    ankle, knee, hip = np.degrees(sm.q_sag(Q[k]))
    phase = PHASES[int(s.phase[first])]
    p = plan.params
    heights = s.com_z - s.foot_z
    posture = "the knee is (nearly) straight" if abs(knee) < 5.0 else "the leg is near a singular posture"
    where = (
        f"the momentum matrix M (24) is singular near t = {s.t[first]:.3f} s ({phase}): condition number up to "
        f"{peak:.3g} (limit {SINGULAR_CONDITION:.0e}), ankle {ankle:.1f}°, knee {knee:.1f}°, hip {hip:.1f}° (CoM z = "
        f"{heights[k]:.4f} m above the sole); {posture}: "
    )
    ramps = (s.phase == PHASES.index("startup")) | (s.phase == PHASES.index("landing"))
    top = max(float(np.max(heights[~ramps], initial=p.z0)), p.z0)  # the hops' highest CoM above the soles
    z_straight = robot.reachable_com_z(float(s.com_x[first] - s.foot_x[first]), 0.0)[1]
    z_singular = min(float(heights[first]), z_straight)
    if phase in ("startup", "landing") and heights[first] > p.z0 and top < z_singular:
        duration = "t_startup" if phase == "startup" else "t_landing"
        return where + (
            f"the CoM overshoots z0 = {p.z0:.4f} m by {1000 * (heights[first] - p.z0):.1f} mm in the {phase} (the hops "
            f"stay below {top:.4f} m): a shorter {duration} (now {getattr(p, duration):.3f} s) avoids it"
        )
    bound = p.z0 - (top - z_singular) - SINGULAR_MARGIN
    return where + (
        f"lower z0 below ≈{bound:.4f} m (now {p.z0:.4f} m: M is singular at a CoM height of {z_singular:.4f} m over the "
        f"sole, the straight leg at {z_straight:.4f} m, the hops rise to {top:.4f} m; margin "
        f"{1000 * SINGULAR_MARGIN:.0f} mm), or lower the flight apex through T_f"
    )


def _initial(plan: HopPlan, robot: Robot, sm: SagittalModel, X0: FloatArray) -> FloatArray:
    """Return q_red at t = 0 from the robot's inverse kinematics at rest (soles flat on the foothold)."""
    q_sag = robot.inverse_kinematics(X0[0] - X0[3], X0[1] - X0[4], trunk_pitch=0.0)
    q = robot.configuration(q_sag)
    pitch = 2.0 * math.atan2(q[4], q[6])
    return sm.q_red((q[0] + X0[3], q[2] + X0[4], pitch), q_sag)


def _predictor_misses(s: PlanSamples) -> NDArray[np.bool_]:
    """Samples where the multistep predictor is known to miss by far more than STEP_TOLERANCE.

    In flight the soles swing (the joints' third derivatives are large), and at a phase change the
    planned accelerations jump (a kink in v): there the feedback loop takes one more Newton step.
    """
    extra = ~s.in_contact
    changes = np.flatnonzero(s.phase[1:] != s.phase[:-1]) + 1
    for lag in range(_RESTART_SAMPLES):
        extra[np.minimum(changes + lag, len(extra) - 1)] = True
    return extra


def compute_joint_references(
    plan: HopPlan, robot: Robot, rate_hz: float = 1000.0, method: Method = "feedback"
) -> JointReferences:
    """Compute joint position and velocity references of ``plan`` on ``robot`` at ``rate_hz``.

    Args:
        plan: A hop plan whose ``params.mass`` is the robot's total mass (see :func:`core.design.for_robot`).
        robot: The robot (``robot.load``).
        rate_hz: Export rate [Hz]; the integration step is 1/rate_hz [s].
        method: "feedback" (default, drift-free) or "trapezoidal" (the paper's open-loop eq. 29).

    Raises:
        InvalidParameter: Unknown method, a rate below MIN_RATE_HZ (50 Hz) or not finite, or a plan mass
            that is not the robot's.
        UnreachableTarget: The rest posture is out of the robot's reach.
        SingularPosture: M loses rank (straight knee) somewhere along the motion; the message gives the
            time, the phase, the posture and the parameter to change: t_startup/t_landing when the
            start-up or landing overshoots z0, else z0 with a bound.
    """
    if method not in METHODS:
        raise InvalidParameter(f"method = {method!r} is not one of {', '.join(METHODS)}")
    if not (math.isfinite(rate_hz) and rate_hz >= MIN_RATE_HZ):
        raise InvalidParameter(
            f"rate = {rate_hz:g} Hz is below the minimum {MIN_RATE_HZ:g} Hz of the joint references "
            "(servo units take 1000 Hz, the default)"
        )
    sm = sagittal_model(robot)
    if abs(plan.params.mass - sm.mass) > _MASS_TOLERANCE:
        raise InvalidParameter(
            f"the plan's mass = {plan.params.mass:.4f} kg is not {robot.name}'s total mass {sm.mass:.4f} kg; "
            "plan with core.design.for_robot(params, robot)"
        )
    s = plan.sample(rate_hz)
    n, m, zeros = len(s), sm.mass, np.zeros(len(s))
    H = np.column_stack((s.com_vx, s.com_vz, s.L_y / m, s.foot_vx, s.foot_vz, zeros))
    X = np.column_stack((s.com_x, s.com_z, zeros, s.foot_x, s.foot_z, zeros))
    q0 = _initial(plan, robot, sm, X[0])
    feedback = method == "feedback"
    Q, V, Kt, delta, done = _integrate(sm, H, X, q0, 1.0 / rate_hz, feedback, _predictor_misses(s))
    cond = condition_numbers(Kt[:done], float(s.com_z[0] - s.foot_z[0]))
    bad = np.flatnonzero(cond > SINGULAR_CONDITION)
    if bad.size or done < n:
        first = int(bad[0]) if bad.size else max(done - 1, 0)
        # Past the singularity the posture folds over: report the straightest knee up to there.
        knee = sm.q_sag(Q[: first + 1])[:, 1]
        k = int(np.argmin(np.abs(np.sin(knee))))
        peak = float(cond[first]) if bad.size else math.inf
        raise SingularPosture(_singular(plan, robot, sm, s, Q, peak, k if bad.size else first, first))
    com, soles = np.empty((n, 2)), np.empty((n, 2, 2))
    _forward_kinematics(sm, Q, com, soles, slice(None))
    refined = np.zeros(0, dtype=np.intp)
    if feedback:
        error = np.maximum(np.abs(com - X[:, 0:2]).max(axis=1), np.abs(soles[:, 0] - X[:, 3:5]).max(axis=1))
        refined = np.flatnonzero((error > REFINE_TOLERANCE) | (delta > STEP_TOLERANCE))
        if refined.size:
            _refine(sm, Q, V, H, X, refined)
        if refined.size:
            _forward_kinematics(sm, Q, com, soles, refined)
        _check_converged(plan, sm, s.t, com, soles, X, V, rate_hz)
    com_error = np.hypot(com[:, 0] - s.com_x, com[:, 1] - s.com_z)
    sole_error = np.hypot(soles[:, :, 0] - s.foot_x[:, None], soles[:, :, 1] - s.foot_z[:, None]).max(axis=1)
    contact = s.in_contact
    q_full, v_full = to_full(robot, sm, Q, V)
    joints = q_full[:, 7:]
    joint_v = v_full[:, 6:]
    for array in (q_full, v_full, joints, joint_v, Q, V, cond, com):
        array.flags.writeable = False
    return JointReferences(
        t=s.t,
        rate_hz=float(rate_hz),
        method=method,
        q=q_full,
        v=v_full,
        joint_names=tuple(robot.joint_names),
        joint_positions=joints,
        joint_velocities=joint_v,
        base=Q[:, :3],
        base_velocity=V[:, :3],
        q_sag=sm.q_sag(Q),
        v_sag=sm.q_sag(V),
        in_contact=contact,
        com=com,
        com_error_max=float(com_error.max()),
        sole_error_max=float(sole_error[contact].max()) if contact.any() else 0.0,
        swing_error_max=float(sole_error[~contact].max()) if (~contact).any() else 0.0,
        condition=cond,
        condition_max=float(cond.max()),
        limit_violations=find_limit_violations(robot, s.t, joints, joint_v),
        refined_samples=int(refined.size),
        q_red=Q,
        v_red=V,
    )
