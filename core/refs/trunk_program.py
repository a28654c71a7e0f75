"""The L_y profile as a linear program: the least trunk deviation that the ZMP, the joints' limits and physics allow.

Along the plan, at the design rate, the linear model of :mod:`core.refs.angular_momentum` says how the trunk
pitch θ [rad] follows a designated L_y: θ̇ = g·(L_y − L_up) (L_up the momentum of the motion with the trunk
held upright, g [1/(kg·m²)] how fast the trunk turns per unit of L_y away from it), and how each joint's speed
moves with it: v = v_up + col·(L_y − L_up). Over the samples' l = L_y/m [m²/s] and θ, :func:`solve_trunk`
minimises ``s + SPEED_WEIGHT·(σ + σ_τ) + LOCAL_WEIGHT·mean(s_j) + SMOOTH_WEIGHT·Σ|Δl|`` subject to

- physics: l = 0 at rest, one constant per flight (and on the samples either side of it, so that the knots
  between them are constant too; without the taper, l ramps from the sample before a lift-off to the
  lift-off instant instead), θ integrated by the trapezoidal rule from 0 at the start to 0 at the end;
- periodicity: the same θ at every touch-down;
- the trunk: |θ + e| ≤ s·TARGET_SHARE·bound (5° in support, 10° in flight; e the correction of the model's
  error);
- the ZMP: |Δl|/Δt ≤ (z̈ + g)·budget on every interval with the feet down, ``budget`` the room [m] the planned
  ZMP leaves to the sole's edges less the margin (the ZMP moves by L̇_y/F), and it crosses that room in no less
  than :data:`ZMP_SLEW_S` (|Δ²l| bounded); with a ``taper_s``, that room shrinks linearly to nothing over the
  last ``taper_s`` before each lift-off, so that the ZMP returns to the planned one as the feet leave (L̇_y
  continuous at the lift-off: no step of the centre of pressure for the sole to follow);
- the joints: |v + dv| ≤ (1 + σ)·SPEED_SHARE·limit for ankle, knee and hip (dv the model's error), and with
  the feet down |τ + dτ| ≤ (1 + σ_τ)·TORQUE_SHARE·limit at every step's middle (at its start where the feet
  leave within it, l ramping to the lift-off), τ = τ_up + c·(l̇ − L̇_up) the legs' torques
  (:mod:`core.refs.leg_torques`: the trunk's turn and the ZMP's shift load the joints), dτ the model's error.
  Between the middles the model does not look: TORQUE_SHARE keeps room for what lies there.

Beside the worst deviation s, every stretch of at most :data:`SEGMENT_S` (cut at lift-offs and touch-downs)
has its own worst deviation s_j ≤ s, and their mean enters the cost with :data:`LOCAL_WEIGHT`: where the
worst spot cannot be held (s > 1), the rest of the motion is still held as well as it can be, not let go up
to s everywhere (which the model, linear in θ, could not follow). Of the profiles that remain equally good,
the one with the least variation of l (the ZMP's least travel) is taken: left to the solver, the choice was
arbitrary, and the elastic robot's simulation of the default design departed from the plan by 3 to 30 mm
depending on it.

HiGHS (``highspy``, the solver behind ``scipy.optimize.linprog``) solves it: some 60 ms for 10 hops at 100 Hz
from nothing, a few milliseconds from the last optimum when only the corrections changed (:class:`TrunkSolver`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from core.refs.warm_lp import WarmProgram

__all__ = [
    "SPEED_SHARE",
    "SPEED_WEIGHT",
    "TARGET_SHARE",
    "TORQUE_SHARE",
    "TrunkProblem",
    "TrunkSolution",
    "TrunkSolver",
    "lift_off_taper",
    "model_torques",
    "program_ramp",
    "solve_trunk",
    "torque_read_at",
    "torque_steps",
]

FloatArray = NDArray[np.float64]
#: Share of each joint's speed limit the design aims at, keeping room for what the linear model misses [-].
SPEED_SHARE = 0.95
#: Share of each joint's torque limit the design aims at in support, keeping room for what the design rate and
#: the linear model miss (the servo units' 1 kHz reads peaks between the program's samples) [-].
TORQUE_SHARE = 0.95
#: Share of the trunk's bounds the design aims at, keeping room for what the correction misses [-].
TARGET_SHARE = 0.96
#: Weight of the joints' speed excess against the trunk's deviation (a limit outranks a bound) [-].
SPEED_WEIGHT = 10.0
#: Shortest time in which the ZMP may cross its whole room in support [s]: L̇_y changes gradually, so that the
#: joint velocities have no kinks between samples (the export check reads them at 200 Hz).
ZMP_SLEW_S = 0.015
#: A sample's joint-speed rows enter the program once a speed comes within this share of its cap [-], and the
#: rounds of adding the rows of samples whose speeds the optimum breaks [-].
WATCH_SHARE = 0.5
WATCH_ROUNDS = 6
#: Longest stretch with a worst deviation of its own [s], and the weight of their mean in the cost [-].
SEGMENT_S = 0.1
LOCAL_WEIGHT = 0.1
#: Weight of l's total variation Σ|Δl| in the cost [1/(m²/s)]: of the profiles that hold the trunk as well,
#: the one whose ZMP moves least (the program leaves many equally good, and the rest were arbitrary).
SMOOTH_WEIGHT = 0.1


@dataclass(frozen=True)
class TrunkProblem:
    """The linear program's data, per sample of the plan at the design rate.

    Attributes:
        dt: Sample step [s].
        L_up: Upright momentum per unit mass [m²/s] (0 at rest).
        g: Trunk rate per unit of l − L_up [1/m²].
        bound: The trunk's bound per sample [rad].
        rest: Samples at rest.
        flight: Samples in flight.
        loaded: Samples with the feet down.
        touchdowns: Index k of the sample after each touch-down (at or after it).
        touchdown_weights: Where each touch-down lies between samples k − 1 (0) and k (1) [-].
        edges: Index k of the sample after each lift-off and touch-down, where the pitch is bounded as in
            support (interpolated between k − 1 and k: the trunk turns fastest there).
        edge_weights: Where each lies between samples k − 1 (0) and k (1) [-].
        zmp_room: (N, 2) (z̈ + g)·budget per sample [m²/s²]: the largest l̇ (column 0) and −l̇ (column 1) the
            ZMP allows (support only). The ZMP moves by −l̇/(z̈ + g): column 0's budget is the room behind the
            planned ZMP, column 1's the room ahead of it.
        ramp: (N − 1,) per step, the share of it before a lift-off inside it (0 elsewhere) [-]: without the
            taper, l ramps over that share to the flight's constant (the lift-off is a knot), its ZMP room
            scaled by it; with the taper, l is held over the whole step, as on every step touching a flight.
        v_up: (N, J) upright joint speeds [rad/s].
        col: (N, J) joint speed per unit of l − L_up [rad/m²].
        limit: (J,) the joints' speed limits [rad/s].
        tau_up: (N − 1, J) each leg's joint torques with the trunk held upright [N·m] (:mod:`core.refs.leg_torques`)
            at each step's middle, or at its start where the feet leave the ground within it; read only on the
            steps of :func:`torque_steps`.
        tau_col: (N − 1, J) their change per unit of l̇ − L̇_up there [N·m·s²/m²].
        effort: (J,) the joints' torque limits [N·m] (inf: none).
    """

    dt: float
    L_up: FloatArray
    g: FloatArray
    bound: FloatArray
    rest: NDArray[np.bool_]
    flight: NDArray[np.bool_]
    loaded: NDArray[np.bool_]
    touchdowns: NDArray[np.intp]
    touchdown_weights: FloatArray
    edges: NDArray[np.intp]
    edge_weights: FloatArray
    zmp_room: FloatArray
    ramp: FloatArray
    v_up: FloatArray
    col: FloatArray
    limit: FloatArray
    tau_up: FloatArray
    tau_col: FloatArray
    effort: FloatArray


@dataclass(frozen=True)
class TrunkSolution:
    """The program's optimum.

    Attributes:
        l_y: L_y/m per sample [m²/s].
        theta: The model's trunk pitch per sample (before the correction e) [rad].
        cost: s, the worst deviation as a share of TARGET_SHARE of its bound [-].
        speed_excess: σ, the joints' speed beyond SPEED_SHARE of their limits, as a share of them [-].
        torque_excess: σ_τ, the joints' torque in support beyond TORQUE_SHARE of their limits, as a share of
            that (|τ|/(TORQUE_SHARE·limit) − 1, 0 within) [-].
    """

    l_y: FloatArray
    theta: FloatArray
    cost: float
    speed_excess: float
    torque_excess: float = 0.0


def _segments(p: TrunkProblem) -> NDArray[np.intp]:
    """Each sample's stretch: cut where the feet leave or meet the ground and every :data:`SEGMENT_S`."""
    n = p.flight.size
    if n == 0:
        return np.zeros(0, dtype=np.intp)
    cut = np.zeros(n, dtype=bool)
    cut[1:] = p.flight[1:] != p.flight[:-1]
    start = np.maximum.accumulate(np.where(cut | (np.arange(n) == 0), np.arange(n), 0))
    per = max(round(SEGMENT_S / p.dt), 1)
    cut |= (np.arange(n) - start) % per == 0
    return np.cumsum(cut) - 1


def _equalities(
    p: TrunkProblem, n: int, periodic: bool, e: FloatArray, width: int, ramp: FloatArray
) -> tuple[sp.csr_matrix, FloatArray]:
    """Rows of the physics and periodicity equalities over x = (l, θ, s, σ, s_j); e corrects the pitch [rad].

    ``ramp``: the share of each step over which l ramps up to a lift-off (:attr:`TrunkProblem.ramp`, or 0 with
    the taper).
    """
    k = np.arange(n - 1)
    h = 0.5 * p.dt
    # θ[k+1] − θ[k] − (a·l[k] + b·l[k+1]) = −h·(g[k]·L_up[k] + g[k+1]·L_up[k+1]): by the trapezoidal rule
    # (a, b = h·g[k], h·g[k+1]); where l ramps over the share r of the step and is then held, g's mean times
    # l's: a = Δt·ḡ·r/2, b = Δt·ḡ·(1 − r/2)
    partial = (ramp > 0.0) & (ramp < 1.0)
    g_mean = 0.5 * (p.g[:-1] + p.g[1:])
    a = np.where(partial, p.dt * g_mean * 0.5 * ramp, h * p.g[:-1])
    b = np.where(partial, p.dt * g_mean * (1.0 - 0.5 * ramp), h * p.g[1:])
    rows = [np.repeat(k, 4)]
    cols = [np.column_stack((n + k + 1, n + k, k, k + 1)).ravel()]
    vals = [np.column_stack((np.ones(n - 1), -np.ones(n - 1), -a, -b)).ravel()]
    rhs = [-h * (p.g[:-1] * p.L_up[:-1] + p.g[1:] * p.L_up[1:])]
    r = n - 1
    rest = np.flatnonzero(p.rest)
    rows.append(r + np.arange(rest.size))
    cols.append(rest)
    vals.append(np.ones(rest.size))
    rhs.append(np.zeros(rest.size))
    r += rest.size
    pairs = np.flatnonzero((p.flight[:-1] | p.flight[1:]) & (ramp == 0.0))  # l held: a step touching a flight
    rows.append(np.repeat(r + np.arange(pairs.size), 2))
    cols.append(np.column_stack((pairs, pairs + 1)).ravel())
    vals.append(np.tile([1.0, -1.0], pairs.size))
    rhs.append(np.zeros(pairs.size))
    r += pairs.size
    ends = [n, 2 * n - 1]
    rows.append(r + np.arange(2))
    cols.append(np.array(ends))
    vals.append(np.ones(2))
    rhs.append(-e[[0, n - 1]])
    r += 2
    if periodic and p.touchdowns.size > 1:  # θ + e at every touch-down instant, interpolated, as at the first
        k, a = p.touchdowns, p.touchdown_weights
        at = (1.0 - a) * e[k - 1] + a * e[k]
        m = k.size - 1
        rows.append(np.repeat(r + np.arange(m), 4))
        cols.append(np.column_stack((n + k[1:] - 1, n + k[1:], np.full(m, n + k[0] - 1), np.full(m, n + k[0]))).ravel())
        vals.append(np.column_stack((1.0 - a[1:], a[1:], np.full(m, a[0] - 1.0), np.full(m, -a[0]))).ravel())
        rhs.append(at[0] - at[1:])
        r += m
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(r, width))
    return A, np.concatenate(rhs)


def lift_off_taper(flight: NDArray[np.bool_], dt: float, taper_s: float) -> FloatArray:
    """Per sample, the share of the ZMP's room left before the next flight: its time to it / ``taper_s``, ≤ 1 [-].

    Args:
        flight: Samples in flight.
        dt: Sample step [s].
        taper_s: Time over which the room shrinks to nothing before each lift-off [s]; 0: no taper.
    """
    n = flight.size
    if taper_s <= 0.0 or not np.any(flight):
        return np.ones(n)
    idx = np.where(flight, np.arange(n), np.iinfo(np.intp).max // 2)
    following = np.minimum.accumulate(idx[::-1])[::-1]  # the next flight sample at or after each sample
    return np.clip((following - np.arange(n)) * dt / taper_s, 0.0, 1.0)


def _width(room: FloatArray) -> FloatArray:
    """The ZMP's whole room per sample, both sides (:attr:`TrunkProblem.zmp_room`) [m²/s²]."""
    return np.sum(np.maximum(room, 0.0), axis=1)


def _inequalities(
    p: TrunkProblem,
    n: int,
    e: FloatArray,
    dv: FloatArray,
    watched: NDArray[np.bool_],
    seg: NDArray[np.intp],
    taper_s: float,
    ramp: FloatArray,
) -> tuple[sp.csr_matrix, FloatArray]:
    """Rows of the trunk, ZMP and joint-speed inequalities over x = (l, θ, s, σ, s_j); speeds at ``watched``."""
    R: list[NDArray[np.intp]] = []
    C: list[NDArray[np.intp]] = []
    V: list[FloatArray] = []
    rhs: list[FloatArray] = []
    r = 0

    def add(rows: NDArray[np.intp], cols: NDArray[np.intp], vals: FloatArray, b: FloatArray) -> None:
        nonlocal r
        R.append(r + rows)
        C.append(cols)
        V.append(vals)
        rhs.append(b)
        r += b.size

    idx = np.arange(n)
    m = int(seg[-1]) + 1 if n else 0
    local = 2 * n + 2 + seg
    add(
        np.repeat(np.arange(m), 2),
        np.column_stack((2 * n + 2 + np.arange(m), np.full(m, 2 * n))).ravel(),
        np.tile([1.0, -1.0], m),
        np.zeros(m),
    )  # s_j ≤ s
    pitch_cols = np.column_stack((n + idx, local)).ravel()
    for sign in (1.0, -1.0):  # ±(θ + e) ≤ s_j·TARGET_SHARE·bound
        add(
            np.repeat(idx, 2),
            pitch_cols,
            np.column_stack((np.full(n, sign), -TARGET_SHARE * p.bound)).ravel(),
            -sign * e,
        )
    k, a = p.edges, p.edge_weights
    at = (1.0 - a) * e[k - 1] + a * e[k]
    support = TARGET_SHARE * float(np.min(p.bound)) if p.bound.size else 0.0
    edge_cols = np.column_stack((n + k - 1, n + k, local[k])).ravel()
    for sign in (1.0, -1.0):  # ±(θ + e) ≤ s_j·TARGET_SHARE·support bound at the lift-off and touch-down instants
        vals = np.column_stack((sign * (1.0 - a), sign * a, np.full(k.size, -support))).ravel()
        add(np.repeat(np.arange(k.size), 3), edge_cols, vals, -sign * at)
    k = np.flatnonzero(p.loaded[:-2] & p.loaded[1:-1] & p.loaded[2:]) + 1
    slew = p.dt**2 * _width(p.zmp_room[k]) / ZMP_SLEW_S
    bend_cols = np.column_stack((k - 1, k, k + 1)).ravel()
    for sign in (1.0, -1.0):  # ±(l[k−1] − 2·l[k] + l[k+1]) ≤ Δt²·2·room/ZMP_SLEW_S: the ZMP does not jump
        add(np.repeat(np.arange(k.size), 3), bend_cols, np.tile([sign, -2.0 * sign, sign], k.size), slew)
    k = np.flatnonzero(ramp > 0.0)  # into a lift-off's ramp, over the share r of its step: the same bound
    k = k[(k >= 1) & p.loaded[np.maximum(k - 1, 0)]]
    r_k = ramp[k]
    slew = p.dt**2 * _width(p.zmp_room[k]) / ZMP_SLEW_S
    for sign in (1.0, -1.0):  # ±(l[k−1] − (1 + 1/r)·l[k] + l[k+1]/r) ≤ Δt²·2·room/ZMP_SLEW_S
        vals = np.column_stack((np.full(k.size, sign), -sign * (1.0 + 1.0 / r_k), sign / r_k)).ravel()
        add(np.repeat(np.arange(k.size), 3), np.column_stack((k - 1, k, k + 1)).ravel(), vals, slew)
    k = np.flatnonzero(p.loaded[:-1] & p.loaded[1:] | (ramp > 0.0))  # the feet down, or l ramping to a lift-off
    share = np.where(ramp[k] > 0.0, ramp[k], 1.0)
    taper = lift_off_taper(p.flight, p.dt, taper_s)[k + 1]
    zmp_cols = np.column_stack((k + 1, k)).ravel()
    for side, sign in enumerate((1.0, -1.0)):  # ±(l[k+1] − l[k]) ≤ Δt·room of that side
        room = p.dt * share * np.maximum(p.zmp_room[k, side], 0.0) * taper
        add(np.repeat(np.arange(k.size), 2), zmp_cols, np.tile([sign, -sign], k.size), room)
    moving = np.flatnonzero(watched & ~p.rest)
    cap = SPEED_SHARE * p.limit
    speed_rows = np.repeat(np.arange(moving.size), 2)
    speed_cols = np.column_stack((moving, np.full(moving.size, 2 * n + 1))).ravel()
    for j in range(p.col.shape[1]):
        base = p.v_up[moving, j] + dv[moving, j] - p.col[moving, j] * p.L_up[moving]
        for sign in (1.0, -1.0):  # ±(base + col·l) ≤ cap·(1 + σ)
            vals = np.column_stack((sign * p.col[moving, j], np.full(moving.size, -cap[j]))).ravel()
            add(speed_rows, speed_cols, vals, cap[j] - sign * base)
    A = sp.csr_matrix((np.concatenate(V), (np.concatenate(R), np.concatenate(C))), shape=(r, 2 * n + 2 + m))
    return A, np.concatenate(rhs)


def _window(p: TrunkProblem) -> slice:
    """The samples from the last before the motion to the first after it (rest elsewhere: l = 0, θ constant)."""
    moving = np.flatnonzero(~p.rest)
    if moving.size == 0:
        return slice(0, p.L_up.size)
    return slice(max(int(moving[0]) - 1, 0), min(int(moving[-1]) + 2, p.L_up.size))


def _sliced(p: TrunkProblem, w: slice) -> TrunkProblem:
    a = w.start
    return TrunkProblem(
        p.dt,
        p.L_up[w],
        p.g[w],
        p.bound[w],
        p.rest[w],
        p.flight[w],
        p.loaded[w],
        p.touchdowns - a,
        p.touchdown_weights,
        p.edges - a,
        p.edge_weights,
        p.zmp_room[w],
        p.ramp[w.start : w.stop - 1],
        p.v_up[w],
        p.col[w],
        p.limit,
        p.tau_up[w.start : w.stop - 1],
        p.tau_col[w.start : w.stop - 1],
        p.effort,
    )


def _variation(n: int, width: int, first: int) -> sp.csr_matrix:
    """Rows ±(l[k+1] − l[k]) − u_k ≤ 0, the u_k the n − 1 columns from ``first`` (their sum: l's variation)."""
    k = np.arange(max(n - 1, 0))
    u = first + k
    rows = np.repeat(np.arange(2 * k.size), 3)
    cols = np.column_stack((k + 1, k, u, k + 1, k, u)).ravel()
    vals = np.tile([1.0, -1.0, -1.0, -1.0, 1.0, -1.0], k.size)
    return sp.csr_matrix((vals, (rows, cols)), shape=(2 * k.size, width))


def _speeds(p: TrunkProblem, dv: FloatArray, l_y: FloatArray) -> FloatArray:
    """The model's joint speeds (N, J) [rad/s] along ``l_y``."""
    return p.v_up + dv + p.col * (l_y - p.L_up)[:, None]


def torque_steps(loaded: NDArray[np.bool_], rest: NDArray[np.bool_], ramp: FloatArray) -> NDArray[np.bool_]:
    """(N − 1,) the steps whose torques the program holds, not at rest at both ends.

    The feet down at the start, and at the end too or l ramping to a lift-off inside the step (``ramp``,
    :attr:`TrunkProblem.ramp`, as the program has it).
    """
    return loaded[:-1] & (loaded[1:] | (ramp > 0.0)) & ~(rest[:-1] & rest[1:])


def torque_read_at(loaded: NDArray[np.bool_]) -> FloatArray:
    """(N − 1,) where in each step its torque is read, as a share of it from its start [-] (:attr:`TrunkProblem.tau_up`).

    Its middle (0.5), or its start (0) where the feet leave within it.
    """
    return np.where(loaded[1:], 0.5, 0.0)


def _ramp_share(ramp: FloatArray) -> FloatArray:
    """(N − 1,) the share of each step over which l changes: the ramp's before a lift-off, else the whole step [-]."""
    return np.where(ramp > 0.0, ramp, 1.0)


def _upright_rates(p: TrunkProblem, ramp: FloatArray) -> FloatArray:
    """(N − 1,) L̇_up per step [m²/s²] where the torques are read.

    Over the step, or over the step before it at the start of a lift-off's (``ramp``): the upright motion's
    momentum turns in the flight that follows.
    """
    rates = np.diff(p.L_up) / p.dt
    k = np.flatnonzero(ramp > 0.0)
    k = k[k >= 1]
    rates[k] = rates[k - 1]
    return np.asarray(rates, dtype=np.float64)


def torque_rates(p: TrunkProblem, l_y: FloatArray, ramp: FloatArray) -> FloatArray:
    """(N − 1,) l̇ − L̇_up per step [m²/s²]: l's change over the share of the step it changes in (``ramp``)."""
    return np.asarray(np.diff(l_y) / (p.dt * _ramp_share(ramp)) - _upright_rates(p, ramp), dtype=np.float64)


def model_torques(p: TrunkProblem, l_y: FloatArray, ramp: FloatArray, dtau: FloatArray | None = None) -> FloatArray:
    """The model's joint torques (N − 1, J) [N·m] along ``l_y`` where the steps' torques are read.

    At :attr:`TrunkProblem.tau_up`'s points, with the correction ``dtau`` (None: none).
    """
    model = p.tau_up + p.tau_col * torque_rates(p, l_y, ramp)[:, None]
    return model if dtau is None else model + dtau


def program_ramp(p: TrunkProblem, taper_s: float) -> FloatArray:
    """The share of each step before a lift-off that l ramps over, as the program has it: none with a taper."""
    return np.zeros_like(p.ramp) if taper_s > 0.0 else p.ramp


def _torque_rows(
    p: TrunkProblem,
    dtau: FloatArray,
    watched: NDArray[np.bool_],
    ramp: FloatArray,
    width: int,
    column: int,
) -> tuple[sp.csr_matrix, FloatArray]:
    """Rows ±(τ_0 + c·(l[k+1] − l[k])) ≤ cap·(1 + σ_τ) of the ``watched`` steps, σ_τ in ``column``.

    c = tau_col/(Δt·r) (r the share of the step l changes in), τ_0 the model's torque at l = 0 there (with
    the correction ``dtau``) [N·m]; the joints without a torque limit have no rows.
    """
    k = np.flatnonzero(watched & torque_steps(p.loaded, p.rest, ramp))
    R: list[NDArray[np.intp]] = []
    C: list[NDArray[np.intp]] = []
    V: list[FloatArray] = []
    rhs: list[FloatArray] = []
    r = 0
    cols = np.column_stack((k + 1, k, np.full(k.size, column))).ravel()
    share, upright = _ramp_share(ramp)[k], _upright_rates(p, ramp)[k]
    for j in np.flatnonzero(np.isfinite(p.effort)):
        cap = TORQUE_SHARE * p.effort[j]
        c = p.tau_col[k, j] / (p.dt * share)
        base = p.tau_up[k, j] + dtau[k, j] - p.tau_col[k, j] * upright
        for sign in (1.0, -1.0):
            R.append(r + np.repeat(np.arange(k.size), 3))
            C.append(cols)
            V.append(np.column_stack((sign * c, -sign * c, np.full(k.size, -cap))).ravel())
            rhs.append(cap - sign * base)
            r += k.size
    if not R:
        return sp.csr_matrix((0, width)), np.zeros(0)
    A = sp.csr_matrix((np.concatenate(V), (np.concatenate(R), np.concatenate(C))), shape=(r, width))
    return A, np.concatenate(rhs)


def _program(
    p: TrunkProblem,
    e: FloatArray,
    dv: FloatArray,
    watched: NDArray[np.bool_],
    taper_s: float,
    dtau: FloatArray,
    torque_watched: NDArray[np.bool_],
) -> _Program:
    """The program's data over x = (l, θ, s, σ, s_j, u, σ_τ): cost, both kinds of rows, and the bounds of x."""
    n = p.L_up.size
    seg = _segments(p)
    first_u = 2 * n + 2 + (int(seg[-1]) + 1 if n else 0)
    local = first_u - 2 * n - 2
    width = first_u + max(n - 1, 0) + 1  # u_k ≥ |l[k+1] − l[k]|, then σ_τ
    ramp = program_ramp(p, taper_s)  # with the taper, no room is left at a lift-off
    A_ub, b_ub = _inequalities(p, n, e, dv, watched, seg, taper_s, ramp)
    A_tau, b_tau = _torque_rows(p, dtau, torque_watched, ramp, width, width - 1)
    A_ub = sp.hstack((A_ub, sp.csr_matrix((A_ub.shape[0], width - first_u))))
    A_ub = sp.vstack((A_ub, _variation(n, width, first_u), A_tau))
    b_ub = np.concatenate((b_ub, np.zeros(2 * max(n - 1, 0)), b_tau))
    c = np.zeros(width)
    c[2 * n], c[2 * n + 1], c[width - 1] = 1.0, SPEED_WEIGHT, SPEED_WEIGHT
    c[2 * n + 2 : first_u] = LOCAL_WEIGHT / max(local, 1)
    c[first_u : width - 1] = SMOOTH_WEIGHT
    lower = np.full(width, -np.inf)
    lower[2 * n :] = 0.0
    equalities = {periodic: _equalities(p, n, periodic, e, width, ramp) for periodic in (True, False)}
    return _Program(c, lower, sp.csr_matrix(A_ub), b_ub, equalities)


@dataclass(frozen=True)
class _Program:
    """One program: min c·x, A_ub·x ≤ b_ub, A_eq·x = b_eq (periodic or not), x ≥ lower."""

    c: FloatArray
    lower: FloatArray
    A_ub: sp.csr_matrix
    b_ub: FloatArray
    equalities: dict[bool, tuple[sp.csr_matrix, FloatArray]]


class _Warm:
    """The two programs kept between solves (:class:`core.refs.warm_lp.WarmProgram`), one periodic and one not."""

    def __init__(self) -> None:
        self.programs = {periodic: WarmProgram() for periodic in (True, False)}

    def solve(self, prog: _Program) -> FloatArray | None:
        """The optimal x, periodic where that has a solution, else without periodicity; None when neither has."""
        for periodic in (True, False):
            A_eq, b_eq = prog.equalities[periodic]
            A = sp.vstack((prog.A_ub, A_eq), format="csr")
            lo = np.concatenate((np.full(prog.b_ub.size, -np.inf), b_eq))
            hi = np.concatenate((prog.b_ub, b_eq))
            x = self.programs[periodic].solve(prog.c, prog.lower, A, lo, hi)
            if x is not None:
                return x
        return None


class TrunkSolver:
    """The program of one problem, solved again as its corrections change (:func:`solve_trunk` solves it once).

    The corrections e and dv and the taper change only the right-hand sides of its rows (the joint-speed rows of a
    sample, once they entered, stay); HiGHS then starts from the last optimal basis instead of from nothing.
    """

    def __init__(self, p: TrunkProblem) -> None:
        self._p = p
        self._w = _window(p)
        self._q = _sliced(p, self._w)
        self._warm = _Warm()
        self._watched = np.zeros(self._q.L_up.size, dtype=bool)  # once watched, always: the rows stay the same
        self._torque_watched = np.zeros(max(self._q.L_up.size - 1, 0), dtype=bool)

    def solve(
        self,
        e: FloatArray | None = None,
        dv: FloatArray | None = None,
        taper_s: float = 0.0,
        dtau: FloatArray | None = None,
    ) -> TrunkSolution | None:
        """Solve the program (module docstring); None when it has no solution (not even without periodicity).

        Only the moving samples enter it (rest keeps l = 0 and the pitch), and the joint-speed rows only where a
        speed comes within :data:`WATCH_SHARE` of its cap (the torque rows likewise per step): rows for more
        samples are added, and the program solved again, until the optimum keeps every speed and torque
        (cutting planes; the optimum is the full program's).

        Args:
            e: Correction of the model's pitch per sample [rad] (what the integrated motion showed), default 0.
            dv: Correction of the model's joint speeds (N, J) [rad/s], default 0.
            taper_s: Time over which the ZMP's room shrinks to nothing before each lift-off [s] (module
                docstring); 0: the full room up to the lift-off.
            dtau: Correction of the model's joint torques per step (N − 1, J) [N·m], default 0.
        """
        p, w, q = self._p, self._w, self._q
        N = p.L_up.size
        e = np.zeros(N) if e is None else e
        dv = np.zeros_like(p.v_up) if dv is None else dv
        dtau = np.zeros_like(p.tau_up) if dtau is None else dtau
        e_w, dv_w, dtau_w = e[w], dv[w], dtau[w.start : w.stop - 1]
        n = q.L_up.size
        cap, effort = SPEED_SHARE * p.limit, TORQUE_SHARE * p.effort
        ramp = program_ramp(q, taper_s)  # as the program has it (_program)
        steps = torque_steps(q.loaded, q.rest, ramp)
        watched, torque_watched = self._watched, self._torque_watched
        watched |= np.any(np.abs(q.v_up + dv_w) >= WATCH_SHARE * cap, axis=1)
        torque_watched |= steps & np.any(np.abs(q.tau_up + dtau_w) >= WATCH_SHARE * effort, axis=1)
        x = self._warm.solve(_program(q, e_w, dv_w, watched, taper_s, dtau_w, torque_watched))
        for _ in range(WATCH_ROUNDS):
            if x is None:
                return None
            over = np.any(np.abs(_speeds(q, dv_w, x[:n])) > cap * (1.0 + x[2 * n + 1]) + 1e-9, axis=1) & ~q.rest
            heavy = (
                np.any(np.abs(model_torques(q, x[:n], ramp, dtau_w)) > effort * (1.0 + x[-1]) + 1e-9, axis=1) & steps
            )
            if not np.any(over & ~watched) and not np.any(heavy & ~torque_watched):
                break
            watched |= _grown(over)
            torque_watched |= _grown(heavy) & steps
            x = self._warm.solve(_program(q, e_w, dv_w, watched, taper_s, dtau_w, torque_watched))
        if x is None:
            return None
        moving = ~q.rest
        excess = float(np.max(np.abs(_speeds(q, dv_w, x[:n]))[moving] / cap - 1.0, initial=0.0))
        torque_excess = float(np.max(np.abs(model_torques(q, x[:n], ramp, dtau_w))[steps] / effort - 1.0, initial=0.0))
        l_y, theta = np.zeros(N), np.empty(N)
        l_y[w] = x[:n]
        theta[w] = x[n : 2 * n]
        theta[: w.start] = theta[w.start]
        theta[w.stop :] = theta[w.stop - 1]
        return TrunkSolution(
            l_y, theta, float(x[2 * n]), max(float(x[2 * n + 1]), excess), max(float(x[-1]), torque_excess)
        )


def _grown(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``mask`` with the neighbours of each True."""
    grown = mask.copy()
    grown[1:] |= mask[:-1]
    grown[:-1] |= mask[1:]
    return grown


def solve_trunk(
    p: TrunkProblem,
    e: FloatArray | None = None,
    dv: FloatArray | None = None,
    taper_s: float = 0.0,
    dtau: FloatArray | None = None,
) -> TrunkSolution | None:
    """Solve the program of ``p`` once (:meth:`TrunkSolver.solve`); None when it has no solution."""
    return TrunkSolver(p).solve(e, dv, taper_s, dtau)
