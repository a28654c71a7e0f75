"""Joint references from momenta (§III-D, eqs. 19-29), computed with Pinocchio.

At every sample the reduced velocities v_red = (ẋ_b, ż_b, θ̇_b, q̇ of the synchronized legs) solve
one 6×6 system K(q) v_red = h built from Pinocchio's centroidal momentum map (rows P_x, P_z, L_y
of A_g, at the CoM, world axes) and the sole frame Jacobian (rows v_x, v_z, ω_y, world-aligned):

    h = (m·ẋ_G, m·ż_G, L_y, v_sole,x, v_sole,z, 0).

In support the planned sole velocity is zero (the feet are fixed); in flight it is the planned swing
while the momenta are the ballistic ones of the plan. The paper's 3×3 matrix M (24) is the Schur
complement of the sole rows (the momenta of a joint motion with the sole fixed); its condition
number, in consistent units, detects the straight-knee singularity.

The integration loops are in :mod:`core.refs.integration`, the condition number of M and the
singular-posture advice in :mod:`core.refs.singularity`.

The exported references are measured by forward kinematics afterwards (CoM, both soles), vectorised
over the samples (:func:`core.refs.sagittal.planar_kinematics`, independent of the loop's Pinocchio
evaluations; tested against Pinocchio's own FK), or by Pinocchio per sample for a chain that leaves
the sagittal plane.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from core.plan.samples import PHASES
from core.refs.integration import evaluate, forward_kinematics, integrate, refine
from core.refs.joint_limits import LimitViolation, find_limit_violations
from core.refs.sagittal import SagittalModel, sagittal_model, to_full
from core.refs.singularity import SINGULAR_CONDITION, SINGULAR_MARGIN, condition_numbers, failure
from robot.errors import InfeasibleHop, InvalidParameter, UnreachableTarget

if TYPE_CHECKING:
    from core.plan.planner import HopPlan
    from core.plan.samples import PlanSamples
    from robot import Robot

__all__ = [
    "MAX_RATE_HZ",
    "MAX_REFERENCE_SAMPLES",
    "METHODS",
    "MIN_RATE_HZ",
    "SINGULAR_CONDITION",
    "SINGULAR_MARGIN",
    "JointReferences",
    "LimitViolation",
    "check_rate",
    "compute_joint_references",
    "condition_numbers",
    "evaluate",
]

#: Rest postures (sagittal joint angles [rad]) per robot model and CoM over the sole (x, z) [m] ...
_REST_POSTURES: weakref.WeakKeyDictionary[Any, dict[tuple[float, float], NDArray[np.float64]]] = (
    weakref.WeakKeyDictionary()
)
#: ... and the refusals of those out of reach: their messages, per (x, z, explain).
_REST_REFUSALS: weakref.WeakKeyDictionary[Any, dict[tuple[float, float, bool], str]] = weakref.WeakKeyDictionary()
_REST_CACHE_SIZE = 256

FloatArray = NDArray[np.float64]
Method = Literal["feedback", "trapezoidal"]
METHODS: tuple[str, ...] = ("feedback", "trapezoidal")

#: FK errors above which a feedback sample is refined by more Newton steps [m].
REFINE_TOLERANCE = 1e-9
#: Newton corrections above which a feedback sample's velocity is solved again at the corrected q [rad, m].
STEP_TOLERANCE = 1e-6
#: CoM or sole error after refinement above which the references are refused [m].
ACCURACY_LIMIT = 1e-7
#: Largest miss of the right sole, which moves as the left one (mimic joints), where the legs are not exact mirror
#: images [m] (iCub's URDF: 7 µm): the export check's tolerance on the soles (core.export_check.POSITION_TOLERANCE).
MIRROR_TOLERANCE = 1e-5
#: Lowest export rate [Hz]: below it a flight (~0.1 s) has a handful of samples, the phase changes and the
#: touch-down fall between samples, and the multistep predictor misses by far more than one Newton step fixes.
MIN_RATE_HZ = 50.0
#: Highest export rate [Hz] (servo units take 1 kHz; 10 kHz resolves any hop's phases finely).
MAX_RATE_HZ = 10_000.0
#: Most samples of one set of joint references: about 5 kB each (references, true dynamics, export
#: text), so that no command needs more than 2 GB.
MAX_REFERENCE_SAMPLES = 200_000
_RESTART_SAMPLES = 3  # samples after a phase change with an extra Newton step (kink in v)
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
        soles: (N, 2, 2) (left, right) sole frame (x, z) [m] of the references by forward kinematics.
        com_error_max: Largest CoM distance from the plan over the whole motion [m].
        sole_error_max: Largest distance of either sole from its foothold in support [m].
        swing_error_max: Largest distance of either sole from the planned swing in flight [m].
        condition: (N,) condition number of M (24) in consistent units (rows P/m, P/m, L_y/(m·z₀)) [-].
        condition_max: Its maximum [-].
        limit_violations: Joint position and velocity limit violations (none is clamped).
        refined_samples: How many feedback samples needed more than one Newton step.
        q_red: (N, 6) reduced coordinates of :mod:`core.refs.sagittal` (base x, z, pitch, left-leg joints).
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
    soles: FloatArray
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


def _check_converged(
    plan: HopPlan,
    robot: Robot,
    sm: SagittalModel,
    s: PlanSamples,
    com: FloatArray,
    soles: FloatArray,
    Q: FloatArray,
    X: FloatArray,
    V: FloatArray,
    rate_hz: float,
) -> None:
    """Raise when a refined sample still misses its CoM or sole target (Newton failed).

    UnreachableTarget when the plan leaves the robot's reach there, else InfeasibleHop.
    """
    error = np.maximum(np.abs(com - X[:, 0:2]).max(axis=1), np.abs(soles[:, 0] - X[:, 3:5]).max(axis=1))
    k = int(np.argmax(error))
    if error[k] > ACCURACY_LIMIT:
        phase = PHASES[int(s.phase[k])]
        speed = float(np.max(np.abs(V[k, 3:])))
        p = plan.params
        slower = [f"a longer T_f than {p.T_f:.3f} s"] if p.derive != "T_f" else []  # a derived T_f cannot be set
        slower += [f"a lower v_m than {p.v_m:.4f} m/s"] if p.v_m > 0.0 else []
        slower.append(f"a lower z0 than {p.z0:.4f} m, further from the straight knee")
        reason = (
            f"the joint references cannot follow the plan at {rate_hz:g} Hz: CoM/sole error {error[k]:.2e} m "
            f"(limit {ACCURACY_LIMIT:.0e} m) at "
            f"t = {s.t[k]:.3f} s ({phase}, joint speed {speed:.1f} rad/s); raise the rate, or slow the motion down "
            f"({', or '.join(slower)})"
        )
        raise failure(plan, robot, sm, s, Q, X, k, None, reason)
    mirrored = np.abs(soles[:, 1:] - X[:, None, 3:5]).max(axis=(1, 2))
    if np.max(mirrored, initial=0.0) > MIRROR_TOLERANCE:  # the right leg moves as the left: its sole follows
        k = int(np.argmax(mirrored))
        raise InfeasibleHop(
            f"the right sole misses the plan by {mirrored[k]:.2e} m at t = {s.t[k]:.3f} s (limit "
            f"{MIRROR_TOLERANCE:.0e} m): {robot.name}'s legs are not mirror images of each other, and the right leg "
            "moves as the left one"
        )


def initial_configuration(robot: Robot, sm: SagittalModel, X0: FloatArray, explain: bool = True) -> FloatArray:
    """Return q_red at t = 0 from the robot's inverse kinematics at rest (soles flat on the foothold).

    The rest posture of a CoM over the sole is cached per robot model (the designs of a map row, a census
    and the L_y design share it), and so is a refusal (the map asks again for the same unreachable rest at
    every redraw; Newton takes its 60 iterations to give up). ``explain``: whether a refusal states the
    reachable range (slow).

    Raises:
        UnreachableTarget: The rest posture is out of the robot's reach.
    """
    key = (float(X0[0] - X0[3]), float(X0[1] - X0[4]))
    cache = _REST_POSTURES.setdefault(robot.model, {})
    refusals = _REST_REFUSALS.setdefault(robot.model, {})
    refused = (*key, explain)  # the message depends on explain: the same call gives the same words always
    if refused in refusals:
        raise UnreachableTarget(refusals[refused])
    if key not in cache:
        for kept in (cache, refusals):
            if len(kept) >= _REST_CACHE_SIZE:
                kept.clear()
        # Newton from the nominal posture, as always: the same design gives the same bytes whatever came before.
        try:
            solved = robot.inverse_kinematics(*key, trunk_pitch=0.0, explain=explain)
        except UnreachableTarget as error:
            refusals[refused] = str(error)
            raise
        cache[key] = np.asarray(solved, dtype=np.float64)
    q_sag = cache[key].copy()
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


def check_rate(rate_hz: float, duration: float) -> None:
    """Refuse a rate that is not finite, outside [MIN_RATE_HZ, MAX_RATE_HZ], or too many samples for the motion.

    Args:
        rate_hz: Reference rate [Hz].
        duration: The motion's duration [s].

    Raises:
        InvalidParameter: Naming the rate and the bound it breaks.
    """
    if not math.isfinite(rate_hz):
        raise InvalidParameter(f"rate = {rate_hz} Hz is not a finite number (give e.g. 1000, servo units take 1000 Hz)")
    if not MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ:
        side = "below the minimum" if rate_hz < MIN_RATE_HZ else "above the maximum"
        bound = MIN_RATE_HZ if rate_hz < MIN_RATE_HZ else MAX_RATE_HZ
        raise InvalidParameter(
            f"rate = {rate_hz:g} Hz is {side} {bound:g} Hz of the joint references (servo units take 1000 Hz, the default)"
        )
    samples = math.floor(duration * rate_hz) + 1
    if samples > MAX_REFERENCE_SAMPLES:
        raise InvalidParameter(
            f"{duration:.3f} s at {rate_hz:g} Hz is {samples} samples, more than the {MAX_REFERENCE_SAMPLES} the "
            f"joint references allow (about 5 kB each, 2 GB in all); lower the rate to at most "
            f"{math.floor((MAX_REFERENCE_SAMPLES - 1) / duration):g} Hz or plan fewer hops"
        )


def compute_joint_references(
    plan: HopPlan, robot: Robot, rate_hz: float = 1000.0, method: Method = "feedback"
) -> JointReferences:
    """Compute joint position and velocity references of ``plan`` on ``robot`` at ``rate_hz``.

    Args:
        plan: A hop plan whose ``params.mass`` is the robot's total mass (see :func:`core.plan.robot_presets.for_robot`).
        robot: The robot (``robot.load``).
        rate_hz: Export rate [Hz]; the integration step is 1/rate_hz [s].
        method: "feedback" (default, drift-free) or "trapezoidal" (the paper's open-loop eq. 29).

    Raises:
        InvalidParameter: Unknown method, a rate below MIN_RATE_HZ (50 Hz) or not finite, or a plan mass
            that is not the robot's.
        UnreachableTarget: The rest posture is out of the robot's reach, or the integration fails (M
            singular, Newton not converging) where the plan asks for a CoM height over the sole outside
            the robot's reachable range; the message gives the time, the phase, the height, the range
            and the parameter to change (swing_height in flight, z0/z_d otherwise).
        SingularPosture: M loses rank (straight knee) somewhere along the motion within reach; the
            message gives the time, the phase, the last good posture and the parameter to change:
            t_startup/t_landing when the start-up or landing overshoots z0, else z0 with a bound.
        InfeasibleHop: Newton does not converge on a sample within reach (raise the rate).
    """
    sm = _validated_model(plan, robot, rate_hz, method)
    s = plan.sample(rate_hz)
    n, m, zeros = len(s), sm.mass, np.zeros(len(s))
    H = np.column_stack((s.com_vx, s.com_vz, s.L_y / m, s.foot_vx, s.foot_vz, zeros))
    X = np.column_stack((s.com_x, s.com_z, zeros, s.foot_x, s.foot_z, zeros))
    q0 = initial_configuration(robot, sm, X[0])
    feedback = method == "feedback"
    Q, V, Kt, delta, done = integrate(sm, H, X, q0, 1.0 / rate_hz, feedback, _predictor_misses(s))
    cond = condition_numbers(Kt[:done], float(s.com_z[0] - s.foot_z[0]))
    bad = np.flatnonzero(cond > SINGULAR_CONDITION)
    if bad.size or done < n:
        first = int(bad[0]) if bad.size else max(done - 1, 0)
        raise failure(plan, robot, sm, s, Q, X, first, float(cond[first]) if bad.size else math.inf)
    com, soles = np.empty((n, 2)), np.empty((n, 2, 2))
    forward_kinematics(sm, Q, com, soles, slice(None))
    refined = np.zeros(0, dtype=np.intp)
    if feedback:
        error = np.maximum(np.abs(com - X[:, 0:2]).max(axis=1), np.abs(soles[:, 0] - X[:, 3:5]).max(axis=1))
        refined = np.flatnonzero((error > REFINE_TOLERANCE) | (delta > STEP_TOLERANCE))
        if refined.size:
            refine(sm, Q, V, H, X, refined)
        if refined.size:
            forward_kinematics(sm, Q, com, soles, refined)
        _check_converged(plan, robot, sm, s, com, soles, Q, X, V, rate_hz)
    return _assemble(robot, sm, s, method, rate_hz, Q, V, com, soles, cond, int(refined.size))


def _validated_model(plan: HopPlan, robot: Robot, rate_hz: float, method: str) -> SagittalModel:
    """Refuse an unknown method, a rate :func:`check_rate` refuses or a plan mass not the robot's; return the model."""
    if method not in METHODS:
        raise InvalidParameter(f"method = {method!r} is not one of {', '.join(METHODS)}")
    check_rate(rate_hz, plan.derived.duration)
    sm = sagittal_model(robot)
    if abs(plan.params.mass - sm.mass) > _MASS_TOLERANCE:
        raise InvalidParameter(
            f"the plan's mass = {plan.params.mass:.4f} kg is not {robot.name}'s total mass {sm.mass:.4f} kg; "
            "plan with core.plan.robot_presets.for_robot(params, robot)"
        )
    return sm


def _assemble(
    robot: Robot,
    sm: SagittalModel,
    s: PlanSamples,
    method: str,
    rate_hz: float,
    Q: FloatArray,
    V: FloatArray,
    com: FloatArray,
    soles: FloatArray,
    cond: FloatArray,
    refined: int,
) -> JointReferences:
    """The read-only result: full configurations, accuracy figures and limit violations."""
    com_error = np.hypot(com[:, 0] - s.com_x, com[:, 1] - s.com_z)
    sole_error = np.hypot(soles[:, :, 0] - s.foot_x[:, None], soles[:, :, 1] - s.foot_z[:, None]).max(axis=1)
    contact = s.in_contact
    q_full, v_full = to_full(robot, sm, Q, V)
    joints = q_full[:, 7:]
    joint_v = v_full[:, 6:]
    refs = JointReferences(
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
        soles=soles,
        com_error_max=float(com_error.max()),
        sole_error_max=float(sole_error[contact].max()) if contact.any() else 0.0,
        swing_error_max=float(sole_error[~contact].max()) if (~contact).any() else 0.0,
        condition=cond,
        condition_max=float(cond.max()),
        limit_violations=find_limit_violations(robot, s.t, joints, joint_v),
        refined_samples=refined,
        q_red=Q,
        v_red=V,
    )
    for value in vars(refs).values():  # every result array read-only (views of read-only arrays are too)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return refs
