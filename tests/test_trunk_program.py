"""The L_y program (issue 10): its optimum keeps every constraint it states, the cutting planes give the full
program's optimum, and its prediction is what the joint references then do."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import robot
from core import design_hop, design_params
from core.plan.planner import plan_hop, with_L_y
from core.refs import angular_momentum as am
from core.refs import trunk_program as tp
from core.refs.joint_refs import compute_joint_references
from core.refs.sagittal import sagittal_model


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module", params=["default", "paper-model"])
def problem(request: pytest.FixtureRequest, biped: robot.Robot):  # type: ignore[no-untyped-def]
    plan = plan_hop(design_params(biped, request.param))
    sm = sagittal_model(biped)
    prob, inputs = am._problem(plan, biped, sm, am.DESIGN_RATE_HZ)
    return plan, sm, prob, inputs


@pytest.mark.parametrize("taper_s", [0.0, am.LIFT_OFF_TAPER_S])
def test_the_optimum_keeps_every_constraint_it_states(problem, taper_s: float) -> None:  # type: ignore[no-untyped-def]
    _, _, p, _ = problem
    sol = tp.solve_trunk(p, taper_s=taper_s)
    assert sol is not None and np.isfinite(sol.cost)
    assert np.all(sol.l_y[p.rest] == 0.0)  # nothing moves at rest
    # Without the taper l ramps over the share of a lift-off's step before the lift-off; with it, l is held on it.
    lift_steps = np.flatnonzero(~p.flight[:-1] & p.flight[1:])
    assert lift_steps.size == 3 and np.all((p.ramp[lift_steps] > 0.0) & (p.ramp[lift_steps] <= 1.0))
    assert np.all(np.delete(p.ramp, lift_steps) == 0.0)
    ramp = np.zeros_like(p.ramp) if taper_s else p.ramp
    flight_pairs = np.flatnonzero((p.flight[:-1] | p.flight[1:]) & (ramp == 0.0))
    np.testing.assert_allclose(sol.l_y[flight_pairs], sol.l_y[flight_pairs + 1], atol=1e-9)  # constant in flight
    loaded = np.flatnonzero(p.loaded[:-1] & p.loaded[1:] | (ramp > 0.0))
    l_dot = np.diff(sol.l_y)[loaded] / p.dt
    lift_offs = lift_steps + 1  # the first flight sample of each flight
    nxt = np.searchsorted(lift_offs, loaded + 1)
    ahead = np.where(nxt < lift_offs.size, lift_offs[np.minimum(nxt, lift_offs.size - 1)] - (loaded + 1), 10**6)
    share = np.clip(ahead * p.dt / taper_s, 0.0, 1.0) if taper_s else 1.0  # the room tapers before each lift-off
    room = (share * np.where(ramp[loaded] > 0.0, ramp[loaded], 1.0))[:, None] * np.maximum(p.zmp_room[loaded], 0.0)
    assert np.all(l_dot <= room[:, 0] + 1e-7) and np.all(-l_dot <= room[:, 1] + 1e-7)  # the ZMP stays in its room
    assert np.any(l_dot > 0.5 * room[:, 0]) and np.any(-l_dot > 0.5 * room[:, 1])  # and the program uses both sides
    k = np.flatnonzero(p.loaded[:-2] & p.loaded[1:-1] & p.loaded[2:]) + 1
    bend = np.abs(sol.l_y[k - 1] - 2.0 * sol.l_y[k] + sol.l_y[k + 1])
    width = np.sum(np.maximum(p.zmp_room[k], 0.0), axis=1)  # behind the planned ZMP and ahead of it
    assert np.all(bend <= p.dt**2 * width / tp.ZMP_SLEW_S + 1e-7)  # and moves gradually
    # θ integrates g·(l − L_up) by the trapezoidal rule from 0, back to 0, the same at every touch-down; on a
    # step where l ramps over its share r and is then held, g's mean times l's mean (the flight's sample 1 − r/2).
    rate = p.g * (sol.l_y - p.L_up)
    step = 0.5 * p.dt * (rate[1:] + rate[:-1])
    g_mean = 0.5 * (p.g[1:] + p.g[:-1])
    l_mean = 0.5 * ramp * sol.l_y[:-1] + (1.0 - 0.5 * ramp) * sol.l_y[1:]
    partial = (ramp > 0.0) & (ramp < 1.0)
    step[partial] = (p.dt * g_mean * l_mean - 0.5 * p.dt * (p.g[1:] * p.L_up[1:] + p.g[:-1] * p.L_up[:-1]))[partial]
    assert np.count_nonzero(partial) == (0 if taper_s else 3)
    theta = np.concatenate(([0.0], np.cumsum(step)))
    np.testing.assert_allclose(sol.theta, theta, atol=1e-7)
    k, a = p.touchdowns, p.touchdown_weights
    at = (1.0 - a) * sol.theta[k - 1] + a * sol.theta[k]
    np.testing.assert_allclose(at, at[0], atol=1e-7)
    assert np.all(np.abs(sol.theta) <= sol.cost * tp.TARGET_SHARE * p.bound + 1e-7)
    speeds = np.abs(p.v_up + p.col * (sol.l_y - p.L_up)[:, None])[~p.rest]
    assert np.all(speeds <= tp.SPEED_SHARE * p.limit * (1.0 + sol.speed_excess) + 1e-6)


def test_the_lift_off_taper_shrinks_the_room_linearly_to_each_flight() -> None:
    flight = np.array([0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0], dtype=bool)
    np.testing.assert_allclose(
        tp.lift_off_taper(flight, 0.01, 0.03),
        [1.0, 1.0, 1.0, 2 / 3, 1 / 3, 0.0, 0.0, 1.0, 1.0, 2 / 3, 1 / 3, 0.0, 1.0],
    )
    np.testing.assert_array_equal(tp.lift_off_taper(flight, 0.01, 0.0), np.ones(flight.size))
    np.testing.assert_array_equal(tp.lift_off_taper(np.zeros(4, dtype=bool), 0.01, 0.03), np.ones(4))


def test_the_cutting_planes_give_the_full_program_s_optimum(problem, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    _, _, p, _ = problem
    slow = dataclasses.replace(p, limit=p.limit * 0.45)  # limits that bind: speed rows must enter
    cut = tp.solve_trunk(slow)
    monkeypatch.setattr(tp, "WATCH_SHARE", 0.0)  # every sample's speed rows from the start
    full = tp.solve_trunk(slow)
    assert cut is not None and full is not None and full.speed_excess > 0.0
    assert cut.cost + tp.SPEED_WEIGHT * cut.speed_excess == pytest.approx(
        full.cost + tp.SPEED_WEIGHT * full.speed_excess, abs=1e-6
    )


def test_the_worst_deviation_is_the_minimax_one_and_the_rest_is_held_and_smooth(  # type: ignore[no-untyped-def]
    problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The stretch-wise and variation terms keep the minimax optimum; each stretch is held better, l varies less.

    Which of the equally good minimax profiles the solver returns is arbitrary (it depends on where the simplex
    starts), so the variation is held against the optimum without its own term, which keeps the stretch-wise one.
    """
    _, _, p, _ = problem
    seg = tp._segments(p)

    def figures(sol: tp.TrunkSolution | None) -> tuple[float, float, float]:
        assert sol is not None
        share = np.abs(sol.theta) / (tp.TARGET_SHARE * p.bound)
        stretches = np.array([share[seg == j].max() for j in range(int(seg.max()) + 1)])
        return sol.cost, float(np.abs(np.diff(sol.l_y)).sum()), float(stretches.mean())

    cost, variation, held = figures(tp.solve_trunk(p))
    monkeypatch.setattr(tp, "SMOOTH_WEIGHT", 0.0)
    _, variation_1, _ = figures(tp.solve_trunk(p))
    monkeypatch.setattr(tp, "LOCAL_WEIGHT", 0.0)
    cost_0, _, held_0 = figures(tp.solve_trunk(p))
    assert cost == pytest.approx(cost_0, rel=1e-3)  # the worst deviation as good as the minimax program's
    assert held <= held_0  # the stretches away from the worst one are held at least as well (measured 0.5-0.7×)
    assert variation <= 0.95 * variation_1  # and the ZMP travels less for it (measured 0.83-0.87×)


def test_the_corrected_prediction_is_what_the_joint_references_do(problem, biped: robot.Robot) -> None:  # type: ignore[no-untyped-def]
    plan, sm, p, inputs = problem
    sol = tp.solve_trunk(p)
    assert sol is not None
    sol = am._corrected(sm, plan, p, inputs, sol)
    e, _, dtau = am._model_errors(sm, plan, p, inputs, sol, 0.0)
    predicted = sol.theta + e
    knots = am._designed_knots(plan, inputs.t, sol, p.rest, sm.mass, 0.0)  # the corners rounded, as designed
    designed = with_L_y(plan, knots)
    refs = compute_joint_references(designed, biped, am.CHECK_FACTOR * am.DESIGN_RATE_HZ)
    actual = np.interp(inputs.t, refs.t, refs.base[:, 2])
    assert np.max(np.abs(actual - predicted)) < np.radians(0.1)  # an independent integration of the same knots
    # The torques the program holds, corrected, are the true-dynamics check's (the full model's RNEA) where it
    # reads them (a step's middle, or its start where the feet leave within it) and they pass the correction's
    # floor; uncorrected elsewhere, within 5 % of a limit.
    from core.dynamics.rigid import check_dynamics

    true = check_dynamics(designed, refs, biped).joint_torques
    names, leg = list(biped.joint_names), biped.legs[0]
    joints = [names.index(j) for j in (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)]
    at = np.where(p.loaded[1:], inputs.t[:-1] + 0.5 * p.dt, inputs.t[:-1])
    steps = tp.torque_steps(p.loaded, p.rest, p.ramp) & (at <= refs.t[-1])
    assert np.any(steps & ~p.loaded[1:])  # the lift-offs' steps, l ramping to the flight's constant, are held too
    predicted_tau = tp.model_torques(p, sol.l_y, p.ramp, dtau)[steps]
    model = tp.model_torques(p, sol.l_y, p.ramp)[steps]
    near = np.abs(model) >= am.TORQUE_ERROR_FLOOR * p.effort
    assert steps.sum() > 100 and near.sum() > 5
    for j, column in enumerate(joints):
        actual_tau = sm.left_sign * np.interp(at[steps], refs.t, true[:, column])
        error = np.abs(actual_tau - predicted_tau[:, j]) / p.effort[j]
        assert np.max(error[near[:, j]], initial=0.0) < 0.002 and np.max(error) < 0.05, (j, error.max())


def _support_torques(p: tp.TrunkProblem, l_y: np.ndarray) -> np.ndarray:
    """The program's model of the torques, written out: τ_up + c·(l̇ − L̇_up) on the steps it holds (untapered)."""
    steps = p.loaded[:-1] & (p.loaded[1:] | (p.ramp > 0.0)) & ~(p.rest[:-1] & p.rest[1:])
    share = np.where(p.ramp > 0.0, p.ramp, 1.0)  # l ramps over that share of a lift-off's step
    upright = np.diff(p.L_up) / p.dt
    lift = np.flatnonzero(p.ramp > 0.0)
    upright[lift] = upright[lift - 1]  # read at the step's start: the upright rate of the step before
    rate = np.diff(l_y) / (p.dt * share) - upright
    return np.abs(p.tau_up + p.tau_col * rate[:, None])[steps]


def _binding(p: tp.TrunkProblem, joints: list[int]) -> np.ndarray:
    """Torque limits just above what the upright motion needs, at ``joints`` (inf at the others) [N m]."""
    limit = np.full(3, np.inf)
    limit[joints] = 1.01 * np.max(np.abs(p.tau_up[p.loaded[:-1] & p.loaded[1:]]), axis=0)[joints] / tp.TORQUE_SHARE
    return limit


@pytest.mark.parametrize("joints", [[1], [0, 1, 2]])
def test_the_torque_rows_hold_the_legs_where_a_limit_binds(problem, joints: list[int]) -> None:  # type: ignore[no-untyped-def]
    """With the limits set just above what the upright motion needs, the optimum's torques (the model written out
    in the test) keep TORQUE_SHARE of them, up to the reported excess, on every step with the feet down, where the
    same program without limits goes beyond them: the trunk's turn loads the joints."""
    _, _, p, _ = problem
    limit = _binding(p, joints)
    cap = tp.TORQUE_SHARE * limit
    free = tp.solve_trunk(dataclasses.replace(p, effort=np.full(3, np.inf)))
    assert free is not None and free.torque_excess == 0.0
    free_excess = float(np.max(_support_torques(p, free.l_y) / cap)) - 1.0
    assert free_excess > 0.01  # unheld, the optimum loads a joint beyond what the upright motion needs
    held = tp.solve_trunk(dataclasses.replace(p, effort=limit))
    assert held is not None
    assert np.all(_support_torques(p, held.l_y) <= cap * (1.0 + held.torque_excess) + 1e-6)
    assert held.torque_excess < 0.25 * free_excess
    if joints == [1]:
        assert held.torque_excess == pytest.approx(0.0, abs=1e-9)  # the knee alone is held without excess


def test_the_torque_rows_cutting_planes_give_the_full_program_s_optimum(  # type: ignore[no-untyped-def]
    problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, _, p, _ = problem
    weak = dataclasses.replace(p, effort=_binding(p, [0, 1, 2]))  # limits that bind: torque rows must enter
    cut = tp.solve_trunk(weak)
    monkeypatch.setattr(tp, "WATCH_SHARE", 0.0)  # every step's torque rows from the start
    full = tp.solve_trunk(weak)
    assert cut is not None and full is not None
    assert cut.cost + tp.SPEED_WEIGHT * (cut.speed_excess + cut.torque_excess) == pytest.approx(
        full.cost + tp.SPEED_WEIGHT * (full.speed_excess + full.torque_excess), abs=1e-6
    )


def test_a_design_s_zmp_shift_stays_inside_the_sole_with_the_stated_margin(biped: robot.Robot) -> None:
    d = design_hop(design_params(biped, "default"), biped, rate_hz=200.0)
    assert d.angular_momentum is not None and d.angular_momentum.within_bounds
    assert d.dynamics.zmp_inside
    # The margin the program keeps, less what 200 Hz samples hide.
    assert d.dynamics.zmp_margin_min >= d.params.zmp_margin - 1e-3


def test_a_warm_solve_reaches_the_optimum_of_a_cold_one(problem) -> None:  # type: ignore[no-untyped-def]
    """The solver kept between corrections (HiGHS starting from the last basis) finds the same optimal value as a
    new one, for corrections of the pitch and the joint speeds and with and without the taper (which changes the
    rows of the lift-offs' steps); its periodic model is built once, then edited (rows added, bounds changed).
    """
    _, _, p, _ = problem
    rng = np.random.default_rng(7)
    e = np.radians(0.5) * np.sin(np.linspace(0.0, 9.0, p.L_up.size))
    dv = 0.3 * rng.standard_normal(p.v_up.shape)
    kept = tp.TrunkSolver(p)
    assert kept.solve(taper_s=am.LIFT_OFF_TAPER_S) is not None
    for args in ((e, None, am.LIFT_OFF_TAPER_S), (None, None, 0.0), (e, None, 0.0), (e, dv, am.LIFT_OFF_TAPER_S)):
        warm, cold = kept.solve(*args), tp.TrunkSolver(p).solve(*args)
        assert warm is not None and cold is not None
        assert warm.cost + tp.SPEED_WEIGHT * warm.speed_excess == pytest.approx(
            cold.cost + tp.SPEED_WEIGHT * cold.speed_excess, abs=1e-6
        )
        np.testing.assert_allclose(warm.l_y[p.flight], cold.l_y[p.flight], atol=0.02)  # the flights' constants
    assert kept._warm.programs[True].rebuilds == 1
