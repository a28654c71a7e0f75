"""The designated pitch angular momentum L_y (the paper's step "Designate the L_y profile", §III-D).

With L_y = 0 the trunk counter-rotates whatever the legs do. Here L_y is designed so that the trunk stays
upright:

1. **Upright pass.** Along the plan, at :data:`DESIGN_RATE_HZ`, the sagittal model follows the CoM and the
   soles with the trunk (base) pitch held at its nominal value: the 6×6 system of the joint references
   with the L_y row replaced by θ̇ = 0. The momentum of that motion is L_up(t); g(t) = (K⁻¹)₂₂/m is how fast
   the trunk turns per unit of L_y away from it (θ̇ ≈ g·(L_y − L_up)) [1/(kg·m²)], and the column (K⁻¹)ⱼ₂
   how each joint's speed moves with it.
2. **The program.** :func:`core.refs.trunk_program.solve_trunk` finds the L_y that keeps the trunk's
   worst deviation least (as a share of 5° in support, 10° in flight), with L_y = 0 at rest, constant in
   every flight, the same pitch at every touch-down and upright at both ends, its L̇_y within what the ZMP's
   room in the sole allows, and the ankle, knee and hip within their speed limits. It is solved first with
   that room tapering to nothing over the last :data:`LIFT_OFF_TAPER_S` before each lift-off (the ZMP back at
   the planned one as the feet leave, so the sole does not rock onto its toe); where that holds the trunk
   less well than its bounds, or brings a joint nearer its limit, the taper is dropped.
3. **Correction.** The designed L_y is integrated as the joint references will (the feedback integrator);
   what the linear model missed (pitch and joint speeds) enters the program again, :data:`CORRECTIONS` times.

The profile is returned as knots (time [s], L_y [kg·m²/s]) :data:`KNOT_STEP_S` apart: the program's samples
with their corners rounded (C¹, :mod:`core.refs.rounded_profile`, so that L̇_y and the ZMP do not jump), with
exact knots at every flight's and rest's ends; the joint references then integrate it like any designated
L_y and the true-dynamics check sees its L̇_y in the ZMP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv

from core.plan.samples import PHASES, angular_momentum_profile
from core.refs.integration import integrate, standing_still
from core.refs.joint_refs import initial_configuration
from core.refs.leg_torques import support_torques
from core.refs.rounded_profile import corner_radii, rounded_profile, rounded_through
from core.refs.sagittal import SagittalModel, sagittal_model
from core.refs.trunk_program import (
    SPEED_SHARE,
    TARGET_SHARE,
    TrunkProblem,
    TrunkSolution,
    TrunkSolver,
    model_torques,
    program_ramp,
    torque_read_at,
    torque_steps,
)

if TYPE_CHECKING:
    from core.plan.planner import HopPlan
    from robot import Robot

__all__ = [
    "CORRECTIONS",
    "DESIGN_RATE_HZ",
    "FLIGHT_BOUND",
    "MAP_RATE_HZ",
    "SUPPORT_BOUND",
    "TRUNK_LIMIT",
    "AngularMomentumDesign",
    "design_angular_momentum",
    "sagittal_speed_limits",
    "upright_support_speeds",
    "upright_within_limits",
]

FloatArray = NDArray[np.float64]
#: Rate of the upright pass and of the program [Hz], and of the feasibility map's limit check [Hz].
DESIGN_RATE_HZ = 100.0
MAP_RATE_HZ = 25.0
#: Longest step between the designed profile's knots [s]: the program's samples, their corners rounded
#: (:mod:`core.refs.rounded_profile`), are laid down as knots this close, so that L̇_y, hence the ZMP, steps by
#: little from one knot to the next.
KNOT_STEP_S = 0.001
#: Grid of the rest CoM over the sole [m] whose postures the speed bound shares between designs.
REST_GRID = 0.002
#: Largest trunk deviation from its nominal pitch in support and in flight [rad] (5° and 10°).
SUPPORT_BOUND = np.radians(5.0)
FLIGHT_BOUND = np.radians(10.0)
#: Room kept for the true ZMP beyond the design's zmp_margin [m]: what the linear model and the knots miss.
ZMP_RESERVE = 0.005
#: Time over which the ZMP's room tapers to nothing before each lift-off [s] (:func:`solve_trunk`'s taper_s):
#: without it the designed ZMP stepped 41 mm at the lift-offs of the default design, 15 mm from the toe, and
#: the nearly rigid robot lifted its heel and landed 9-11 ms late (tests/test_simulation.py).
LIFT_OFF_TAPER_S = 0.04
#: Rounds of the correction by the integrated motion [-], and its integration rate over the design rate [-]. A
#: third round (an integration more per design) changed no outcome of the default robot's census nor the presets'
#: trunk figures: the references' own integration is what the verdict reads.
CORRECTIONS = 2
CHECK_FACTOR = 2
#: Change of the model's errors between rounds below which the correction stops [rad], [rad/s].
CONVERGED_PITCH = np.radians(0.05)
CONVERGED_SPEED = 0.1
#: The same for the joints' torques, as a share of their limits [-].
CONVERGED_TORQUE = 0.005
#: Share of a joint's torque limit that the model's torque must pass for the correction to read the integrated
#: motion's torque there [-].
TORQUE_ERROR_FLOOR = 0.3
#: Largest trunk pitch the program's model describes [rad] (45°): linear in the pitch about the upright posture,
#: it stops describing the motion beyond; a profile that needs more says why (``AngularMomentumDesign.beyond``).
TRUNK_LIMIT = np.radians(45.0)
_REST = PHASES.index("rest")
_JOINTS = ("ankle", "knee", "hip")


@dataclass(frozen=True)
class AngularMomentumDesign:
    """A designed L_y profile.

    Attributes:
        knots: (time [s], L_y [kg·m²/s]) knots, linear in between.
        flight_values: The constant L_y of each flight [kg·m²/s].
        upright: (N, 2) time [s] and L_up [kg·m²/s] of the upright pass.
        pitch_cost: The model's worst trunk deviation as a share of its bound (≤ 1: within; inf: no
            profile the ZMP allows, L_y = 0 instead) [-].
        speed_excess: The joints' model speed beyond 95 % of their limits, as a share of them (0: within) [-].
        torque_excess: The joints' model torque in support beyond 95 % of their limits, as a share of that
            (|τ|/(0.95·limit) − 1; 0: within; inf: no profile) [-]; not part of :attr:`within_bounds` (the
            torques the hops need with the trunk upright can exceed the limits whatever L_y does, and the
            verdict reads the true torques).
        beyond: Why the profile needs the trunk beyond :data:`TRUNK_LIMIT` (the pitch, and the legs' fastest
            joint with the trunk upright against its limit), or "" when it does not.
        lift_off_taper_s: Time over which the ZMP's room tapered to nothing before each lift-off [s]:
            :data:`LIFT_OFF_TAPER_S`, or 0 where the taper would have cost the trunk its bounds or a joint
            its speed margin.
    """

    knots: tuple[tuple[float, float], ...]
    flight_values: tuple[float, ...]
    upright: FloatArray
    pitch_cost: float
    speed_excess: float
    beyond: str = ""
    lift_off_taper_s: float = 0.0
    torque_excess: float = 0.0

    @property
    def within_bounds(self) -> bool:
        """Whether the program found a profile with the trunk within its bounds and the joints within their limits.

        What physics allows this plan's motion (the linear model, corrected by the integrated motion): when
        False, no L_y profile keeps the trunk within 5° in support and 10° in flight with the ZMP in the sole
        and the joint speeds within their limits.
        """
        return self.pitch_cost * TARGET_SHARE <= 1.0 and (1.0 + self.speed_excess) * SPEED_SHARE <= 1.0


def _upright_pass(
    sm: SagittalModel,
    H: FloatArray,
    X: FloatArray,
    q0: FloatArray,
    dt: float,
    speeds: list[FloatArray] | None = None,
    columns: list[FloatArray] | None = None,
    positions: list[FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Follow the CoM and soles with the base pitch held; return L_up/m (N,) [m²/s] and g·m = (K⁻¹)₂₂ (N,).

    ``speeds``, when given, receives the reduced velocities (N, 6) of that upright motion; ``columns`` the
    reduced velocities per unit of L_y/m, (K⁻¹)[:, 2] (N, 6) [rad/m² or 1/m]; ``positions`` the reduced
    positions (N, 6) at which each sample's velocity was solved.

    The feedback integrator of :mod:`core.refs.integration` with θ̇ = 0 in place of the L_y row: per sample a
    second-order prediction, one Newton step on the CoM and sole errors, the velocity solved at the prediction.
    """
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    n = H.shape[0]
    ccm(model, data, q0)
    jacobian(model, data, fid, lwa)
    momentum_rows, com_xz, sole_xz = data.Ag[0:5:2], data.com[0][0:3:2], data.oMf[fid].translation[0:3:2]
    Ks, Kl = np.empty((n, 6, 6)), np.empty((n, 6))
    pitch_row = np.zeros(6)
    pitch_row[2] = 1.0
    T = np.empty((n, 2, 6))  # per sample: (h, e + 3/2·Δt·h) as rows of the F-ordered (6, 2)
    b = 0.5 * dt
    np.multiply(H, b, out=T[:, 0])
    np.multiply(H, 3.0 * b, out=T[:, 1])
    T[:, 1] += X
    Q = np.empty((n + 1, 6))
    Q[0] = q0
    u_prev = np.zeros(6)
    rows = zip(Ks, Kl, T.transpose(0, 2, 1), T[:, 0], T[:, 1], Q[:-1], Q[1:], strict=True)
    still = standing_still(H, X).tolist()
    for k, (K, L_row, rhs, u, y, q, q_next) in enumerate(rows):
        if still[k]:  # the posture holds (:func:`core.refs.integration.standing_still`)
            K[:], L_row[:], u[:], y[:], q_next[:] = Ks[k - 1], Kl[k - 1], 0.0, 0.0, q
            u_prev = u
            continue
        ccm(model, data, q)
        K[:3] = momentum_rows
        L_row[:] = K[2]
        K[2] = pitch_row
        K[3:] = jacobian(model, data, fid, lwa)[0:5:2]
        y[0:2] -= com_xz
        y[3:5] -= sole_xz
        if dgesv(K, rhs, 0, 1)[3] != 0:  # overwrite_b: the solution replaces rhs
            Q[k + 1 :] = q  # the posture held from here (the velocities below are the last sample's)
            T[k:, 0] = T[k - 1, 0] if k else 0.0
            Kl[k:] = Kl[k - 1] if k else 0.0
            Ks[k:] = Ks[k - 1] if k else np.eye(6)
            break
        np.add(q, y, out=q_next)
        q_next -= u_prev
        u_prev = u
    V = T[:, 0] / b
    if speeds is not None:
        speeds.append(V)
    if positions is not None:
        positions.append(Q[:n])
    L = np.einsum("ij,ij->i", Kl, V)
    Ks[:, 2] = Kl
    inverse = np.linalg.inv(Ks)
    if columns is not None:
        columns.append(np.asarray(inverse[:, :, 2], dtype=np.float64))
    return L, np.asarray(inverse[:, 2, 2], dtype=np.float64)


@dataclass(frozen=True)
class _Inputs:
    """The correction's inputs.

    The program's sample times [s]; the integrator's along the plan at :data:`CHECK_FACTOR` × the design
    rate (times, targets H and X, their rates Hdot with 0 for L̇_y, the start q0, the feet down); the joints'
    columns of the reduced coordinates.
    """

    t: FloatArray
    t_check: FloatArray
    H: FloatArray
    X: FloatArray
    Hdot: FloatArray
    q0: FloatArray
    loaded: NDArray[np.bool_]
    sag: list[int]


def _targets(plan: HopPlan, rate_hz: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Sample times [s] and the integrator's targets of the plan at ``rate_hz``.

    H (velocities), X (positions) and Hdot (accelerations [m/s²], L̇_y 0) (N, 6), rows ordered as the
    momentum equation's: CoM x, z, L_y/m, sole x, z, pitch.
    """
    s = plan.sample(rate_hz)
    zeros = np.zeros(len(s))
    H = np.column_stack((s.com_vx, s.com_vz, zeros, s.foot_vx, s.foot_vz, zeros))
    X = np.column_stack((s.com_x, s.com_z, zeros, s.foot_x, s.foot_z, zeros))
    Hdot = np.column_stack((s.com_ax, s.com_az, zeros, s.foot_ax, s.foot_az, zeros))
    return s.t, H, X, Hdot


def _masks(
    plan: HopPlan, t: FloatArray, phase: NDArray[np.integer], in_contact: NDArray[np.bool_]
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Rest and flight masks for the program: each widened by the samples either side of its exact knots."""
    rest = phase == _REST
    near = rest.copy()
    near[:-1] |= rest[1:]
    near[1:] |= rest[:-1]
    flight = ~in_contact
    for ph in plan.phases:  # a flight shorter than a sample: the sample before it carries its constant
        if ph.kind == "flight" and not np.any((t >= ph.t_start) & (t <= ph.t_end)):
            flight[max(int(np.searchsorted(t, ph.t_start)) - 1, 0)] = True
    return near, flight


def _ramps(plan: HopPlan, t: FloatArray, flight: NDArray[np.bool_]) -> FloatArray:
    """Per step of ``t``: the share of it before the lift-off inside it [-], 0 where none is (the program's ramp).

    A flight shorter than a step, whose constant the sample before it holds, leaves 0 too.
    """
    ramp = np.zeros(max(t.size - 1, 0))
    starts = np.array([ph.t_start for ph in plan.phases if ph.kind == "flight"])
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    for k in np.flatnonzero(~flight[:-1] & flight[1:]):
        at = starts[(starts > t[k]) & (starts <= t[k + 1] + 1e-12)]
        if at.size == 1:
            ramp[k] = float(np.clip((at[0] - t[k]) / dt, 0.0, 1.0))
    return ramp


def _between(t: FloatArray, times: FloatArray, dt: float) -> tuple[NDArray[np.intp], FloatArray]:
    """For each of ``times`` [s]: the sample k after it and where it lies between k − 1 (0) and k (1) [-]."""
    k = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    return k, np.clip((times - t[k - 1]) / dt, 0.0, 1.0) if times.size else np.zeros(0)


def _problem(plan: HopPlan, robot: Robot, sm: SagittalModel, rate_hz: float) -> tuple[TrunkProblem, _Inputs]:
    """The linear program's data along ``plan`` (:mod:`core.refs.trunk_program`) and the correction's inputs."""
    s = plan.sample(rate_hz)
    dt = 1.0 / rate_hz
    t, H, X, Hdot = _targets(plan, rate_hz)
    q0 = initial_configuration(robot, sm, X[0])
    speeds: list[FloatArray] = []
    cols: list[FloatArray] = []
    positions: list[FloatArray] = []
    L_m, g_m = _upright_pass(sm, H, X, q0, dt, speeds, cols, positions)
    tau_up, tau_col, regular = _upright_torques(sm, positions[0], speeds[0], Hdot, s.in_contact)
    effort = sagittal_torque_limits(robot) if regular else np.full(3, np.inf)  # singular: no torque rows
    rest, flight = _masks(plan, t, s.phase, s.in_contact)
    back, front = plan.params.sole_x
    with np.errstate(invalid="ignore"):
        zmp = s.zmp_x - s.foot_x
        budget = np.column_stack((zmp - back, front - zmp)) - plan.params.zmp_margin - ZMP_RESERVE
    limit = sagittal_speed_limits(robot)
    sag = list(sm.sag_columns)
    touch = np.array([ph.t_end for ph in plan.phases if ph.kind == "flight"])
    k, weights = _between(t, touch, dt)
    edges = np.array([x for ph in plan.phases if ph.kind == "flight" for x in (ph.t_start, ph.t_end)])
    edge_k, edge_weights = _between(t, edges, dt)
    problem = TrunkProblem(
        dt=dt,
        L_up=np.where(rest, 0.0, L_m),
        g=g_m,
        bound=np.where(flight, float(FLIGHT_BOUND), float(SUPPORT_BOUND)),
        rest=rest,
        flight=flight,
        loaded=s.in_contact,
        touchdowns=k,
        touchdown_weights=weights,
        edges=edge_k,
        edge_weights=edge_weights,
        zmp_room=np.where(s.in_contact[:, None], (s.com_az + plan.params.g)[:, None] * np.nan_to_num(budget), 0.0),
        ramp=_ramps(plan, t, flight),
        v_up=speeds[0][:, sag],
        col=cols[0][:, sag],
        limit=limit,
        tau_up=tau_up,
        tau_col=tau_col,
        effort=effort,
    )
    t_check, H_check, X_check, Hdot_check = _targets(plan, CHECK_FACTOR * rate_hz)
    loaded = plan.sample(CHECK_FACTOR * rate_hz).in_contact
    return problem, _Inputs(t, t_check, H_check, X_check, Hdot_check, q0, loaded, sag)


def _upright_torques(
    sm: SagittalModel, Q: FloatArray, V: FloatArray, Hdot: FloatArray, loaded: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray, bool]:
    """The upright pass's support torques [N·m] and their column per step (N − 1, 3), and whether they exist.

    At each step's middle, or at its start where the feet leave within it (:attr:`TrunkProblem.tau_up`); zeros
    and False where a posture is singular (the program then has no torque rows).
    """
    try:
        tau, column = support_torques(sm, Q, V, Hdot, pitch_held=True)
    except np.linalg.LinAlgError:
        zeros = np.zeros((max(Q.shape[0] - 1, 0), 3))
        return zeros, zeros, False
    assert column is not None  # asked for (column=True)
    w = torque_read_at(loaded)[:, None]
    return (1.0 - w) * tau[:-1] + w * tau[1:], (1.0 - w) * column[:-1] + w * column[1:], True


def _model_errors(
    sm: SagittalModel, plan: HopPlan, p: TrunkProblem, inputs: _Inputs, sol: TrunkSolution, taper_s: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Integrate the solution as the joint references will; return the model's pitch, joint-speed and torque errors.

    The integration runs at :data:`CHECK_FACTOR` × the design rate (its own step error then stays well below
    the design's); its pitch [rad] and joint speeds [rad/s] are read at the program's samples, its support
    torques [N·m] (:func:`core.refs.leg_torques.support_torques`) at the middles of the program's steps.
    """
    knots = _designed_knots(plan, inputs.t, sol, p.rest, 1.0, taper_s)
    H, Hdot = inputs.H.copy(), inputs.Hdot.copy()
    H[:, 2], Hdot[:, 2] = angular_momentum_profile(knots, inputs.t_check)
    extra = np.zeros(len(inputs.t_check), dtype=bool)
    Q, V, _, _, done = integrate(sm, H, inputs.X, inputs.q0, p.dt / CHECK_FACTOR, True, extra)
    t_done = inputs.t_check[:done]
    reached = inputs.t <= t_done[-1]
    e = np.zeros_like(sol.theta)
    dv = np.zeros_like(p.v_up)
    e[reached] = np.interp(inputs.t[reached], t_done, Q[:done, 2]) - sol.theta[reached]
    model_v = p.v_up + p.col * (sol.l_y - p.L_up)[:, None]
    for j, column in enumerate(inputs.sag):
        dv[reached, j] = np.interp(inputs.t[reached], t_done, V[:done, column]) - model_v[reached, j]
    ramp = program_ramp(p, taper_s)
    return e, dv, _torque_errors(sm, p, inputs, sol, ramp, Q[:done], V[:done], Hdot[:done])


def _torque_errors(
    sm: SagittalModel, p: TrunkProblem, inputs: _Inputs, sol: TrunkSolution, ramp: FloatArray, Q: FloatArray,
    V: FloatArray, Hdot: FloatArray,
) -> FloatArray:  # fmt: skip
    """The integrated motion's support torques less the model's (N − 1, J) [N·m] where the program reads them.

    At the steps' middles, or their starts where the feet leave within them (:attr:`TrunkProblem.tau_up`;
    ``ramp`` as the program has it). ``Q``, ``V``, ``Hdot``: the integrated motion and its targets' rates at the
    check rate, as far as it got. Read only on the steps whose model torque passes :data:`TORQUE_ERROR_FLOOR`
    of a limit (0 elsewhere: the model misses by a few % of a limit, and a torque row enters at half of it).
    """
    dtau = np.zeros_like(p.tau_up)
    model = model_torques(p, sol.l_y, ramp)
    done = Q.shape[0]
    t_check = inputs.t_check[:done]
    at = inputs.t[:-1] + torque_read_at(p.loaded) * p.dt
    steps = torque_steps(p.loaded, p.rest, ramp) & (at <= t_check[-1])
    steps &= np.any(np.abs(model) >= TORQUE_ERROR_FLOOR * p.effort, axis=1)
    k = np.flatnonzero(steps)
    if k.size == 0:
        return dtau
    after = np.clip(np.searchsorted(t_check, at[k]), 1, done - 1)  # the check samples either side
    near = np.unique(np.concatenate((after - 1, after)))
    near = near[inputs.loaded[near]]
    tau = np.zeros((done, dtau.shape[1]))
    try:
        tau[near] = support_torques(sm, Q[near], V[near], Hdot[near], column=False)[0]
    except np.linalg.LinAlgError:  # a singular posture: the model's torques stand uncorrected
        return dtau
    w = np.clip((at[k] - t_check[after - 1]) / (t_check[after] - t_check[after - 1]), 0.0, 1.0)
    w = np.where(inputs.loaded[after - 1], np.where(inputs.loaded[after], w, 0.0), 1.0)[:, None]  # feet down only
    dtau[k] = (1.0 - w) * tau[after - 1] + w * tau[after] - model[k]
    return dtau


def _designed_knots(
    plan: HopPlan, t: FloatArray, sol: TrunkSolution, rest: NDArray[np.bool_], mass: float, taper_s: float
) -> tuple[tuple[float, float], ...]:
    """The knots of the program's samples ``t`` [s] times ``mass`` [kg], corners rounded (C¹), :data:`KNOT_STEP_S` apart.

    Without the taper (``taper_s`` 0), every lift-off is a sample too, with its flight's constant: l ramps from
    the sample before it to the lift-off instant, as the program has it (:func:`rounded_through`).
    """
    values = np.where(rest, 0.0, sol.l_y)
    ends = np.array([x for ph in plan.phases if ph.kind in ("flight", "rest") for x in (ph.t_start, ph.t_end)])
    if taper_s > 0.0:
        per = 2 * max(int(np.ceil((t[1] - t[0]) / (2.0 * KNOT_STEP_S) - 1e-9)), 1) if t.size > 1 else 2
        times, curve = rounded_profile(t, values, corner_radii(t, ends), per)
        return _knots(plan, times, mass * curve)
    flights = [(ph.t_start, ph.t_end) for ph in plan.phases if ph.kind == "flight"]
    lift_offs = np.array([lo for lo, _ in flights])
    held = np.array([values[_held(t, lo, td)] for lo, td in flights])
    keep = ~np.isin(t, lift_offs)
    grid = np.concatenate((t[keep], lift_offs))
    order = np.argsort(grid, kind="stable")
    times, curve = rounded_through(grid[order], np.concatenate((values[keep], held))[order], ends, KNOT_STEP_S)
    return _knots(plan, times, mass * curve)


def _held(t: FloatArray, lift_off: float, touch_down: float) -> int:
    """The sample that carries a flight's constant: its first, or the one before it if none lies inside it."""
    inside = np.flatnonzero((t >= lift_off) & (t <= touch_down))
    return int(inside[0]) if inside.size else max(int(np.searchsorted(t, lift_off)) - 1, 0)


def _knots(plan: HopPlan, t: FloatArray, L: FloatArray) -> tuple[tuple[float, float], ...]:
    """Knots (t [s], L_y [kg·m²/s]): the samples, and exact knots at every flight's and rest's ends."""
    boundary: dict[float, float] = {}
    keep = np.ones(t.size, dtype=bool)
    for ph in plan.phases:
        if ph.kind == "flight":
            inside = (t >= ph.t_start) & (t <= ph.t_end)
            first = np.flatnonzero(inside)
            k = int(first[0]) if first.size else int(np.searchsorted(t, ph.t_start))
            value = float(L[min(k, len(L) - 1)])
            boundary[ph.t_start] = boundary[ph.t_end] = value
            keep &= ~((t > ph.t_start) & (t < ph.t_end))  # no sample strictly inside: its two knots say it all
        elif ph.kind == "rest":
            boundary[ph.t_start] = boundary[ph.t_end] = 0.0
    ends = np.array(list(boundary), dtype=np.float64)
    keep &= ~np.isin(t, ends)  # an exact knot replaces a sample at its time
    times = np.concatenate((t[keep], ends))
    values = np.concatenate((L[keep], np.array(list(boundary.values()), dtype=np.float64)))
    order = np.argsort(times, kind="stable")
    return tuple(zip(times[order].tolist(), values[order].tolist(), strict=True))


def upright_support_speeds(plan: HopPlan, robot: Robot, rate_hz: float = DESIGN_RATE_HZ) -> FloatArray:
    """Largest |speed| (3,) [rad/s] of (ankle, knee, hip) in support with the trunk held upright along the plan.

    What the limits allow at best: the census's bound (``bench/bench_census.py``) counts the designs for which
    these stay within the URDF's speed limits.
    """
    sm = sagittal_model(robot)
    _, H, X, _ = _targets(plan, rate_hz)
    out: list[FloatArray] = []
    start = X[0].copy()  # the rest posture of the CoM to REST_GRID over the sole: shared by nearby designs (the
    start[0] = start[3] + round((start[0] - start[3]) / REST_GRID) * REST_GRID  # integrator's Newton step
    _upright_pass(sm, H, X, initial_configuration(robot, sm, start, explain=False), 1.0 / rate_hz, out)  # at once)
    support = plan.sample(rate_hz).in_contact
    return np.asarray(np.max(np.abs(sm.q_sag(out[0][support])), axis=0), dtype=np.float64)


def _corrected(
    sm: SagittalModel,
    plan: HopPlan,
    problem: TrunkProblem,
    inputs: _Inputs,
    sol: TrunkSolution,
    rounds: int = CORRECTIONS,
    taper_s: float = 0.0,
    solver: TrunkSolver | None = None,
) -> TrunkSolution:
    """Solve again with what the integrated motion showed the model missed, until that stops changing.

    ``solver``: the one that found ``sol`` (it starts from that optimum), else a new one for ``problem``.
    """
    solver = TrunkSolver(problem) if solver is None else solver
    e_prev, dv_prev, dtau_prev = np.zeros_like(problem.L_up), np.zeros_like(problem.v_up), np.zeros_like(problem.tau_up)
    for _ in range(rounds):
        e, dv, dtau = _model_errors(sm, plan, problem, inputs, sol, taper_s)
        if (
            np.max(np.abs(e - e_prev)) < CONVERGED_PITCH
            and np.max(np.abs(dv - dv_prev)) < CONVERGED_SPEED
            and np.max(np.abs(dtau - dtau_prev) / problem.effort, initial=0.0) < CONVERGED_TORQUE
        ):
            break  # the last solution was solved with these errors already
        better = solver.solve(e, dv, taper_s, dtau)
        if better is None or np.max(np.abs(better.theta + e)) > TRUNK_LIMIT:
            break  # the model's errors grow with the pitch: keep the solution they came from
        sol, e_prev, dv_prev, dtau_prev = better, e, dv, dtau
    return sol


def upright_within_limits(plan: HopPlan, robot: Robot, rate_hz: float = MAP_RATE_HZ) -> bool:
    """Whether the ankle, knee and hip stay within their speed limits in support with the trunk held upright.

    The census's bound and the feasibility map's limit check: a design outside it breaks a limit whatever
    L_y does in support (the trunk's turn at lift-off and in flight can only add to it).
    """
    return bool(np.all(upright_support_speeds(plan, robot, rate_hz) <= sagittal_speed_limits(robot) + 1e-9))


def sagittal_torque_limits(robot: Robot) -> FloatArray:
    """The (ankle, knee, hip) torque limits (3,) [N·m] of the robot's first leg, inf where the URDF gives none."""
    names = list(robot.joint_names)
    leg = robot.legs[0]
    joints = (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)
    return np.array([robot.effort_cap[names.index(j)] for j in joints], dtype=np.float64)


def sagittal_speed_limits(robot: Robot) -> FloatArray:
    """The (ankle, knee, hip) speed limits (3,) [rad/s] of the robot's first leg (robot.toml / URDF)."""
    names = list(robot.joint_names)
    leg = robot.legs[0]
    joints = (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)
    return np.array([robot.velocity_limit[names.index(j)] for j in joints], dtype=np.float64)


def _beyond_the_trunk(plan: HopPlan, p: TrunkProblem, t: FloatArray, sol: TrunkSolution) -> str:
    """Why no profile holds the trunk within :data:`TRUNK_LIMIT`: the pitch it needs and the legs' fastest joint."""
    k = int(np.argmax(np.abs(sol.theta)))
    ratio = np.abs(p.v_up) / p.limit
    i, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    at = [ph for ph in plan.phases if ph.t_start <= t[i] <= ph.t_end]
    where = f" ({at[0].kind} {at[0].hop})" if at and at[0].hop else ""
    return (
        f"no L_y profile holds the trunk within {np.degrees(TRUNK_LIMIT):.0f}° of upright: the best needs "
        f"{np.degrees(sol.theta[k]):+.1f}° at t = {t[k]:.3f} s, while with the trunk upright the legs' "
        f"{_JOINTS[j]} turns at {p.v_up[i, j]:+.1f} rad/s at t = {t[i]:.3f} s{where}, {ratio[i, j]:.1f}× its "
        f"{p.limit[j]:.1f} rad/s limit"
    )


def design_angular_momentum(plan: HopPlan, robot: Robot, rate_hz: float = DESIGN_RATE_HZ) -> AngularMomentumDesign:
    """Design the L_y profile that keeps the trunk upright along ``plan`` on ``robot`` (module docstring)."""
    sm = sagittal_model(robot)
    problem, inputs = _problem(plan, robot, sm, rate_hz)
    solver = TrunkSolver(problem)
    taper_s = LIFT_OFF_TAPER_S
    sol = solver.solve(taper_s=taper_s)
    if sol is None or sol.cost > 1.0 or sol.speed_excess > 0.0:
        taper_s, sol = 0.0, solver.solve()
    beyond = ""
    if sol is not None and np.max(np.abs(sol.theta)) > TRUNK_LIMIT:
        beyond = _beyond_the_trunk(plan, problem, inputs.t, sol)
    if sol is not None:  # a preview below the design rate: one round of the correction
        rounds = CORRECTIONS if rate_hz >= DESIGN_RATE_HZ else 1
        sol = _corrected(sm, plan, problem, inputs, sol, rounds, taper_s, solver)
    if sol is None:  # no profile the ZMP allows: the paper's L_y = 0, and the pitch cost says so
        sol = TrunkSolution(np.zeros_like(problem.L_up), np.zeros_like(problem.L_up), np.inf, np.inf, np.inf)
    knots = _designed_knots(plan, inputs.t, sol, problem.rest, sm.mass, taper_s)
    flights = [ph for ph in plan.phases if ph.kind == "flight"]
    values = tuple(dict(knots)[ph.t_start] for ph in flights)
    return AngularMomentumDesign(
        knots=knots,
        flight_values=values,
        upright=np.column_stack((inputs.t, sm.mass * problem.L_up)),
        pitch_cost=sol.cost,
        speed_excess=sol.speed_excess,
        beyond=beyond,
        lift_off_taper_s=taper_s,
        torque_excess=sol.torque_excess,
    )
