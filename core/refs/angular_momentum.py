"""The designated pitch angular momentum L_y (the paper's step "Designate the L_y profile", §III-D).

With L_y = 0 the trunk counter-rotates whatever the legs do. Here L_y is designed so that the trunk stays
upright:

1. **Upright pass.** Along the plan, at :data:`DESIGN_RATE_HZ`, the sagittal model follows the CoM and the
   soles with the trunk (base) pitch held at its nominal value: the 6×6 system of the joint references
   with the L_y row replaced by θ̇ = 0. The momentum of that motion is L_up(t), and g(t) = (K⁻¹)₂₂/m
   is how fast the trunk turns per unit of L_y away from it (θ̇ ≈ g·(L_y − L_up)) [1/(kg·m²)].
2. **Flights.** Nothing applies a moment in flight, so L_y is a constant c_k there. Around flight k it
   blends from L_up to c_k and back: L_y = L_up + w·(c_k − L_up), w a quintic smoothstep from 0 to 1
   over the last :data:`BLEND_S` of the support before lift-off, 1 in flight, back to 0 over the first
   :data:`BLEND_S` after touch-down. c_k = ∫g·w·L_up / ∫g·w makes the trunk's turn over the window
   vanish, so it comes back upright: the same pitch at every touch-down, no drift.
3. **Rest** is L_y = 0 (L_up is 0 there: nothing moves).

The profile is returned as knots (time [s], L_y [kg·m²/s]) at the design rate, with exact knots at every
phase boundary (constant over each flight, 0 over each rest); the joint references then integrate it
like any designated L_y and the true-dynamics check sees its L̇_y in the ZMP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv

from core.plan.samples import PHASES
from core.refs.integration import integrate
from core.refs.joint_refs import initial_configuration
from core.refs.sagittal import SagittalModel, sagittal_model

if TYPE_CHECKING:
    from core.plan.planner import HopPlan
    from robot import Robot

__all__ = [
    "DESIGN_RATE_HZ",
    "FLIGHT_BOUND",
    "SUPPORT_BOUND",
    "AngularMomentumDesign",
    "design_angular_momentum",
    "upright_support_speeds",
]

FloatArray = NDArray[np.float64]
#: Rate of the upright pass and of the knots [Hz].
DESIGN_RATE_HZ = 100.0
#: Largest trunk deviation from its nominal pitch in support and in flight [rad] (5° and 10°).
SUPPORT_BOUND = np.radians(5.0)
FLIGHT_BOUND = np.radians(10.0)
#: Room kept for the true ZMP beyond the design's zmp_margin [m]: what the linear model and the knots miss.
ZMP_RESERVE = 0.005
#: Trunk pitch rate at lift-off and touch-down [rad/s] that weighs as much as a deviation at its bound: L_y is
#: continuous there, so the trunk turns at (c − L_up)/I whatever the blend, and the hips carry that rate.
RATE_SCALE = 8.0
_FLIGHT, _REST = PHASES.index("flight"), PHASES.index("rest")


@dataclass(frozen=True)
class AngularMomentumDesign:
    """A designed L_y profile.

    Attributes:
        knots: (time [s], L_y [kg·m²/s]) knots, linear in between.
        flight_values: The constant L_y of each flight [kg·m²/s].
        upright: (N, 2) time [s] and L_up [kg·m²/s] of the upright pass.
        blend: The blend time before lift-off and after touch-down [s].
        pitch_cost: The linear model's worst trunk deviation as a share of its bound (≤ 1: within) [-].
    """

    knots: tuple[tuple[float, float], ...]
    flight_values: tuple[float, ...]
    upright: FloatArray
    blend: float
    pitch_cost: float


def _upright_pass(
    sm: SagittalModel, H: FloatArray, X: FloatArray, q0: FloatArray, dt: float, speeds: list[FloatArray] | None = None
) -> tuple[FloatArray, FloatArray]:
    """Follow the CoM and soles with the base pitch held; return L_up/m (N,) [m²/s] and g·m = (K⁻¹)₂₂ (N,).

    ``speeds``, when given, receives the reduced velocities (N, 6) of that upright motion.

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
    for k, (K, L_row, rhs, u, y, q, q_next) in enumerate(rows):
        ccm(model, data, q)
        K[:3] = momentum_rows
        L_row[:] = K[2]
        K[2] = pitch_row
        K[3:] = jacobian(model, data, fid, lwa)[0:5:2]
        y[0:2] -= com_xz
        y[3:5] -= sole_xz
        if dgesv(K, rhs, 0, 1)[3] != 0:  # overwrite_b: the solution replaces rhs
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
    L = np.einsum("ij,ij->i", Kl, V)
    Ks[:, 2] = Kl
    g = np.asarray(np.linalg.inv(Ks)[:, 2, 2], dtype=np.float64)
    return L, g


def _smoothstep(s: FloatArray) -> FloatArray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def _smoothstep_rate(t: FloatArray, t_a: float, t_b: float) -> FloatArray:
    """d/dt of the quintic smoothstep from t_a to t_b [1/s] (integrates to 1 over [t_a, t_b])."""
    if t_b <= t_a:
        return np.zeros_like(t)
    u = np.clip((t - t_a) / (t_b - t_a), 0.0, 1.0)
    return 30.0 * u**2 * (1.0 - u) ** 2 / (t_b - t_a)


@dataclass(frozen=True)
class _Window:
    """One flight's window: samples, blend weights, and θ(t) − θ_s = A + c·B of the linear model [rad]."""

    sel: NDArray[np.intp]
    w: FloatArray
    A: FloatArray
    B: FloatArray
    in_flight: NDArray[np.bool_]
    ends: FloatArray  # (2, 2): (L_up [kg·m²/s], θ̇ per unit L_y [1/(kg·m²)]) at lift-off and touch-down


def _window(t: FloatArray, L_up: FloatArray, rate: FloatArray, lo: float, td: float, tau: float, dt: float) -> _Window:
    sel = np.flatnonzero((t >= lo - tau) & (t <= td + tau))
    tt = t[sel]
    w = np.ones(sel.size)
    before, after = tt < lo, tt > td
    w[before] = _smoothstep((tt[before] - (lo - tau)) / tau)
    w[after] = _smoothstep((td + tau - tt[after]) / tau)
    r = rate[sel] * w  # θ̇ per unit of (c − L_up) [1/(kg·m²)]
    A = np.concatenate(([0.0], np.cumsum(0.5 * ((-r * L_up[sel])[1:] + (-r * L_up[sel])[:-1]) * dt)))
    B = np.concatenate(([0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)))
    flight = np.flatnonzero(~(before | after))
    ends = (
        np.array([[L_up[sel][i], rate[sel][i]] for i in (flight[0], flight[-1])]) if flight.size else np.zeros((2, 2))
    )
    return _Window(sel, w, A, B, ~(before | after), ends)


def _best_offsets(win: _Window, L_up: FloatArray) -> tuple[float, float, float]:
    """Return (c, θ_s, cost): the flight's L_y and the window's starting pitch that balance the trunk's deviation.

    The cost is the largest deviation's share of its bound (SUPPORT_BOUND in support, FLIGHT_BOUND in
    flight), or the trunk's rate at lift-off or touch-down over RATE_SCALE when larger. For each c on a grid the best θ_s is where a rising and a falling
    piece of the (convex, piecewise linear) cost cross.
    """
    r = win.B[-1]
    centre = float(-win.A[-1] / r) if r > 0.0 else 0.0
    span = 2.0 * float(np.max(np.abs(L_up[win.sel]), initial=1e-9))
    c = centre + np.linspace(-span, span, 161)
    rel = win.A[None, :] + c[:, None] * win.B[None, :]
    sup, fl = rel[:, ~win.in_flight], rel[:, win.in_flight]
    S, F = SUPPORT_BOUND, FLIGHT_BOUND
    hi = np.stack([sup.max(axis=1), fl.max(axis=1, initial=-np.inf)], axis=1)  # rising: (θ + hi)/bound
    lo = np.stack([sup.min(axis=1), fl.min(axis=1, initial=np.inf)], axis=1)  # falling: −(θ + lo)/bound
    bound = np.array([S, F])
    # (θ + h)/b1 = −(θ + l)/b2  →  θ = −(h·b2 + l·b1)/(b1 + b2), for every rising/falling pair.
    with np.errstate(invalid="ignore"):  # a window without flight samples: ±inf pairs, dropped below
        thetas = -(hi[:, :, None] * bound[None, None, :] + lo[:, None, :] * bound[None, :, None]) / (
            bound[None, :, None] + bound[None, None, :]
        )
    thetas = np.where(np.isfinite(thetas), thetas, 0.0).reshape(len(c), 4)
    cost = np.max(
        np.maximum((thetas[:, :, None] + hi[:, None, :]) / bound, -(thetas[:, :, None] + lo[:, None, :]) / bound),
        axis=2,
    )
    turning = np.max(np.abs(c[:, None] - win.ends[None, :, 0]) * win.ends[None, :, 1], axis=1) / RATE_SCALE
    cost = np.maximum(cost, turning[:, None])
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return float(c[i]), float(thetas[i, j]), float(cost[i, j])


def _excess(
    t: FloatArray,
    L_up: FloatArray,
    rate: FloatArray,
    flights: list[tuple[float, float]],
    tau: float,
    dt: float,
    span: tuple[float, float],
) -> tuple[FloatArray, list[float], float, list[tuple[float, float, float]]]:
    """E = L_y − L_up over the motion (N,), the flights' L_y, the worst pitch cost and the slow turns.

    A slow turn (t_a, t_b, θ_b) brings the trunk to the pitch θ_b [rad] between two windows (and from rest
    to the first, from the last back to upright at rest).
    """
    E = np.zeros_like(t)
    values, worst, turns = [], 0.0, []
    theta_prev, t_prev = 0.0, span[0]
    previous: tuple[FloatArray, float, float, float] | None = None
    scale = 1e-3 * float(np.max(np.abs(L_up), initial=1e-9))
    for lo, td in flights:
        win = _window(t, L_up, rate, lo, td, tau, dt)
        here = L_up[win.sel]
        if previous is not None and previous[0].shape == here.shape and np.max(np.abs(previous[0] - here)) < scale:
            c, theta_s, cost = previous[1:]  # the same window as the last (periodic hops): the same design
        else:
            c, theta_s, cost = _best_offsets(win, L_up)
        previous = (here, c, theta_s, cost)
        # The slow turn from the previous window's end (or from rest) to this window's start pitch.
        E += (theta_s - theta_prev) * _smoothstep_rate(t, t_prev, lo - tau) / np.where(rate > 0.0, rate, np.inf)
        E[win.sel] += win.w * (c - L_up[win.sel])
        turns.append((t_prev, lo - tau, theta_s))
        values.append(c)
        worst = max(worst, cost)
        theta_prev, t_prev = theta_s + float(win.A[-1] + c * win.B[-1]), td + tau
    E += (0.0 - theta_prev) * _smoothstep_rate(t, t_prev, span[1]) / np.where(rate > 0.0, rate, np.inf)
    turns.append((t_prev, span[1], 0.0))
    return E, values, worst, turns


def _correct_drift(
    sm: SagittalModel,
    H: FloatArray,
    X: FloatArray,
    q0: FloatArray,
    dt: float,
    t: FloatArray,
    L: FloatArray,
    rate: FloatArray,
    turns: list[tuple[float, float, float]],
) -> FloatArray:
    """Correct each slow turn by what the linear model missed; return the correction of L_y (N,) [kg·m²/s].

    The designed L_y is integrated as the joint references will (the feedback integrator); a slow turn
    that ends δ away from its pitch is given δ more, less what earlier corrections already shift.
    """
    Hl = H.copy()
    Hl[:, 2] = L / sm.mass
    extra = np.zeros(len(t), dtype=bool)
    Q, _, _, _, done = integrate(sm, Hl, X, q0, dt, True, extra)
    pitch = Q[:done, 2]
    correction, shifted = np.zeros_like(t), 0.0
    safe = np.where(rate > 0.0, rate, np.inf)
    for t_a, t_b, target in turns:
        k = min(int(np.searchsorted(t, t_b)), done - 1)
        delta = target - (float(pitch[k]) + shifted)
        correction += delta * _smoothstep_rate(t, t_a, t_b) / safe
        shifted += delta
    return correction


def _blend(
    t: FloatArray,
    L_up: FloatArray,
    rate: FloatArray,
    flight: tuple[float, float],
    dt: float,
    T_s: float,
    force: FloatArray,
    budget: FloatArray,
) -> float:
    """The blend time [s]: the least pitch cost on the first flight's window whose L̇_y keeps the ZMP in its budget.

    The ZMP moves by L̇_y/F (F the vertical ground force); ``budget`` is the room [m] each sample's planned
    ZMP leaves to the sole's edges (less the margin). Without a blend in the budget, the least excess.
    """
    best: tuple[float, float, float] | None = None
    for tau in np.arange(0.03, min(0.45 * T_s, 0.2) + 1e-9, 0.01):
        win = _window(t, L_up, rate, flight[0], flight[1], float(tau), dt)
        c, _, cost = _best_offsets(win, L_up)
        support = ~win.in_flight
        L = L_up[win.sel] + win.w * (c - L_up[win.sel])
        L_dot = np.gradient(L, dt)[support]
        over = float(np.max(np.abs(L_dot) / force[win.sel][support] - budget[win.sel][support], initial=0.0))
        key = (max(over, 0.0), cost, float(tau))
        if best is None or key < best:
            best = key
    return best[2] if best is not None else 0.05


def upright_support_speeds(plan: HopPlan, robot: Robot, rate_hz: float = DESIGN_RATE_HZ) -> FloatArray:
    """Largest |speed| (3,) [rad/s] of (ankle, knee, hip) in support with the trunk held upright along the plan.

    What the limits allow at best: the census's bound (``bench/bench_census.py``) counts the designs for which
    these stay within the URDF's speed limits.
    """
    sm = sagittal_model(robot)
    s = plan.sample(rate_hz)
    zeros = np.zeros(len(s))
    H = np.column_stack((s.com_vx, s.com_vz, zeros, s.foot_vx, s.foot_vz, zeros))
    X = np.column_stack((s.com_x, s.com_z, zeros, s.foot_x, s.foot_z, zeros))
    out: list[FloatArray] = []
    _upright_pass(sm, H, X, initial_configuration(robot, sm, X[0]), 1.0 / rate_hz, out)
    support = s.in_contact
    return np.asarray(np.max(np.abs(sm.q_sag(out[0][support])), axis=0), dtype=np.float64)


def design_angular_momentum(plan: HopPlan, robot: Robot, rate_hz: float = DESIGN_RATE_HZ) -> AngularMomentumDesign:
    """Design the L_y profile that keeps the trunk upright along ``plan`` on ``robot`` (module docstring)."""
    sm = sagittal_model(robot)
    s = plan.sample(rate_hz)
    dt = 1.0 / rate_hz
    zeros = np.zeros(len(s))
    H = np.column_stack((s.com_vx, s.com_vz, zeros, s.foot_vx, s.foot_vz, zeros))
    X = np.column_stack((s.com_x, s.com_z, zeros, s.foot_x, s.foot_z, zeros))
    q0 = initial_configuration(robot, sm, X[0])
    L_m, g_m = _upright_pass(sm, H, X, q0, dt)
    rest = s.phase == _REST
    L_up = np.where(rest, 0.0, sm.mass * L_m)
    rate = g_m / sm.mass  # θ̇ per unit of L_y − L_up [1/(kg·m²)]
    t = s.t
    flights = [(ph.t_start, ph.t_end) for ph in plan.phases if ph.kind == "flight"]
    moving = [ph for ph in plan.phases if ph.kind != "rest"]
    span = (moving[0].t_start, moving[-1].t_end)
    force = sm.mass * (s.com_az + plan.params.g)
    back, front = plan.params.sole_x
    with np.errstate(invalid="ignore"):
        zmp = s.zmp_x - s.foot_x
        budget = np.minimum(zmp - back, front - zmp) - plan.params.zmp_margin - ZMP_RESERVE
    tau = _blend(t, L_up, rate, flights[0], dt, plan.derived.T_s, force, budget) if flights else 0.05
    E, values, cost, turns = _excess(t, L_up, rate, flights, tau, dt, span)
    E += _correct_drift(sm, H, X, q0, dt, t, np.where(rest, 0.0, L_up + E), rate, turns)
    design = np.where(rest, 0.0, L_up + E)
    boundary = [(lo, c) for (lo, _), c in zip(flights, values, strict=True)]
    boundary += [(td, c) for (_, td), c in zip(flights, values, strict=True)]
    boundary += [(ph.t_start, 0.0) for ph in plan.phases if ph.kind == "rest"]
    boundary += [(ph.t_end, 0.0) for ph in plan.phases if ph.kind == "rest"]
    in_flight = np.zeros(len(s), dtype=bool)
    for lo, td in flights:
        in_flight |= (t >= lo) & (t <= td)
    merged = dict(zip(t[~in_flight].tolist(), design[~in_flight].tolist(), strict=True))
    merged.update(dict(boundary))
    return AngularMomentumDesign(
        knots=tuple(sorted(merged.items())),
        flight_values=tuple(values),
        upright=np.column_stack((t, L_up)),
        blend=tau,
        pitch_cost=cost,
    )
