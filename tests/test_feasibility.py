"""The feasibility map and the nearest feasible value: what the planner accepts, within the robot's reach.

Each cell is checked against the planner called directly and the reach compared by hand; the nearest value
against the boundary the closed form states (z_d > g/ω²).
"""

from __future__ import annotations

import math
from functools import partial
from types import SimpleNamespace

import numpy as np
import pytest

import core.plan.feasibility
from core import HopDesignerError, HopParams, plan_hop
from core.plan.feasibility import feasibility_grid, is_feasible, nearest_feasible, step_decimals, within_reach

# The former default design, fixed here (the presets may change): z0 0.405 m, z_d 0.36 m, δ₁ 0.845 Hz, T_f derived.
DEFAULT = HopParams(z0=0.405, z_d=0.36, v_m=0.0, t_mx=0.5, T_f=0.05, delta_1=0.845, hops=3)
Z_STAR = DEFAULT.g / (2.0 * math.pi * DEFAULT.delta_1) ** 2  # 0.348 m: z_d must lie above it
REACH = (0.33, 0.42)  # [m], narrower than the grid below on both sides


def _plans(params: HopParams) -> bool:
    try:
        plan_hop(params)
    except HopDesignerError:
        return False
    return True


@pytest.mark.parametrize(
    ("z0", "z_d", "derive", "inside"),
    [
        (0.40, 0.36, "T_f", True),
        (0.42, 0.33, "T_f", True),  # both bounds are inclusive
        (0.4201, 0.36, "T_f", False),  # z₀ above the reach
        (0.40, 0.3299, "T_f", False),  # z_d below it
        (0.40, 0.4201, "T_f", False),  # z_d above it
        (0.3299, 0.30, "T_f", False),  # z₀ below it
        (0.40, 0.50, "z_d", True),  # a derived z_d is not the given one: not checked
    ],
)
def test_within_reach_checks_the_given_heights_against_both_bounds(
    z0: float, z_d: float, derive: str, inside: bool
) -> None:
    params = DEFAULT.replace(z0=z0, z_d=z_d, derive=derive)
    assert within_reach(params, REACH) is inside
    assert within_reach(params, None)


def test_is_feasible_is_the_planner_and_the_reach() -> None:
    assert is_feasible(DEFAULT) and is_feasible(DEFAULT, REACH)
    assert not is_feasible(DEFAULT.replace(z_d=0.34))  # below g/ω²: the planner refuses
    assert not is_feasible(DEFAULT, (0.20, 0.40))  # plans, but z₀ = 0.405 m is above the reach
    assert not is_feasible(DEFAULT, (0.37, 0.44))  # plans, but z_d = 0.36 m is below it


def test_grid_cells_are_the_planner_s_answer_within_the_reach() -> None:
    z = np.linspace(0.30, 0.44, 8)
    heights = [float(v) for v in z]
    grid = feasibility_grid(DEFAULT.replace(derive="delta_1"), heights, heights, REACH)
    assert grid.shape == (8, 8) and grid.dtype == bool
    unlimited = feasibility_grid(DEFAULT, heights, heights)
    for i, z0 in enumerate(z):
        for j, z_d in enumerate(z):
            plans = z_d < z0 and _plans(DEFAULT.replace(z0=z0, z_d=z_d, derive="T_f"))
            reachable = REACH[0] <= z0 <= REACH[1] and REACH[0] <= z_d <= REACH[1]
            assert unlimited[i, j] == plans, (z0, z_d)
            assert grid[i, j] == (plans and reachable), (z0, z_d)
    # Not vacuous: the planner alone accepts pairs above the reach's top and below its bottom.
    above, below = z > REACH[1], z < REACH[0]
    assert unlimited[above, :].any() and not grid[above, :].any()
    assert unlimited[:, below].any() or unlimited[below, :].any() or Z_STAR > REACH[0]
    assert grid.any()


def test_grid_cells_do_not_depend_on_the_order_of_the_heights_or_on_an_invalid_one() -> None:
    z = [0.44, 0.40, -0.1, 0.38, 0.36]  # descending, with a height HopParams refuses (z_d < 0)
    grid = feasibility_grid(DEFAULT, [0.40, -0.1, 0.42], z)
    expected = [[0.0 < z_d < z0 and _plans(DEFAULT.replace(z0=z0, z_d=z_d)) for z_d in z] for z0 in (0.40, -0.1, 0.42)]
    assert grid.tolist() == expected
    assert grid[0].any() and grid[2].any()


@pytest.mark.parametrize(
    ("step", "digits"),
    [(0.001, 3), (0.01, 2), (0.5, 1), (0.25, 2), (1e-4, 4), (1e-6, 6), (1.0, 0), (5.0, 0), (1e-20, 16)],
)
def test_step_decimals_show_a_multiple_of_the_step_exactly(step: float, digits: int) -> None:
    assert step_decimals(step) == digits


def test_nearest_z_d_is_one_step_above_g_over_omega_squared() -> None:
    value = nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.236, 0.436, step=0.001)
    assert value == 0.349  # g/ω² = 0.348 m: the first value of the 0.001 lattice that plans, one step inside
    assert Z_STAR < value - 0.5 * 0.001 and not is_feasible(DEFAULT.replace(z_d=value - 0.002))
    assert is_feasible(DEFAULT.replace(z_d=value))


def test_nearest_of_a_feasible_value_is_itself_and_of_a_value_beyond_the_range_its_end() -> None:
    assert nearest_feasible(DEFAULT, "z_d", 0.30, 0.40, step=0.001) == 0.36
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.35, 0.40, step=0.001) == 0.35  # clipped to lo


def test_nearest_is_none_when_nothing_in_the_range_plans() -> None:
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.30, 0.345, step=0.001) is None


def test_nearest_honours_the_extra_check_and_the_confirmation() -> None:
    # No time budget: the answers must not depend on the machine's speed (the budget has its own tests).
    nearest = partial(nearest_feasible, DEFAULT.replace(z_d=0.30), "z_d", 0.236, 0.436, step=0.001, budget_s=math.inf)
    assert nearest(check=lambda p: p.z_d >= 0.36) == 0.361
    assert nearest(confirm=lambda p: p.z_d >= 0.355) == 0.356
    assert nearest(confirm=lambda p: False) is None
    confirmed: list[float] = []

    def confirm(p: HopParams) -> bool:
        confirmed.append(p.z_d)
        return True

    value = nearest(confirm=confirm)
    assert value == 0.349 and confirmed[-1] == value  # the answer itself is confirmed
    assert all(is_feasible(DEFAULT.replace(z_d=z)) for z in confirmed)  # only planner-feasible values are confirmed


def test_nearest_reaches_a_fix_at_the_far_end_of_the_range_with_few_confirmations() -> None:
    """Where only the range's end keeps the limits (G1 at 4 hops: v_m 0.01-0.03 m/s break the waist's torque at the
    landing, v_m = 0 keeps it), the few confirmations the app allows reach it: each side's furthest scan point is
    confirmed too, after the nearest ones."""
    confirmed: list[float] = []

    def only_at_rest(p: HopParams) -> bool:
        confirmed.append(p.v_m)
        return p.v_m == 0.0

    start = DEFAULT.replace(v_m=0.03)
    for allowed in (12, 6, 3):  # the app's 12, and fewer: the furthest keep their places
        confirmed.clear()
        assert nearest_feasible(start, "v_m", 0.0, 0.30, step=0.001, confirm=only_at_rest, max_confirms=allowed) == 0.0
        assert confirmed[0] == pytest.approx(
            0.03
        )  # the nearest first: the current value, then (with room) its neighbour
        assert allowed < 6 or confirmed[1] == pytest.approx(0.025)
        assert confirmed.index(0.0) < allowed  # the end reached within the scan's confirmations


def test_nearest_delta_1_is_on_the_lattice_and_plans() -> None:
    start = DEFAULT.replace(delta_1=0.70)  # g/ω² = 0.507 m: above z_d
    value = nearest_feasible(start, "delta_1", 0.3, 3.0, step=0.005)
    assert value is not None and round(value / 0.005) * 0.005 == pytest.approx(value, abs=1e-12)
    assert is_feasible(start.replace(delta_1=value)) and not is_feasible(start.replace(delta_1=value - 0.01))


def test_nearest_stays_inside_the_range_even_when_the_lattice_value_beyond_it_plans() -> None:
    # Feasible z_d lie in (0.34804, 0.405) m: the ranges below hold feasible values but no feasible 0.001 step.
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.30, 0.3488, step=0.001) is None
    assert nearest_feasible(DEFAULT.replace(z_d=0.43), "z_d", 0.4042, 0.436, step=0.001) is None
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.30, 0.3495, step=0.001) == 0.349


def test_nearest_from_above_goes_down_to_the_nearest_side_past_a_gap() -> None:
    # z_d = 0.42 m is above z0 = 0.405 m; feasible below z0 except in (0.37, 0.39) m: the nearest is 0.404 m.
    start = DEFAULT.replace(z_d=0.42)
    gap = lambda p: not 0.37 < p.z_d < 0.39  # noqa: E731
    assert nearest_feasible(start, "z_d", 0.236, 0.436, step=0.001, check=gap) == 0.404
    assert nearest_feasible(start, "z_d", 0.236, 0.436, step=0.001) == 0.404


def test_nearest_from_a_scan_point_just_inside_the_boundary_goes_to_the_feasible_side() -> None:
    # 16 scan points over [0.4, 0.436] m: the one nearest z_d = 0.43 m that plans, 0.4048 m, lies within half a
    # step of the boundary (z_d < z0 = 0.405 m), so the bisection never moves off it; the answer is still below.
    assert nearest_feasible(DEFAULT.replace(z_d=0.43), "z_d", 0.4, 0.436, samples=16, step=0.001) == 0.404


def test_nearest_with_only_invalid_values_besides_the_refused_ones_is_none() -> None:
    below = lambda p: p.z_d < 0.30  # noqa: E731  (HopParams refuses z_d < 0, the planner anything below 0.348 m)
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", -0.2, 0.436, step=0.001, check=below) is None


def test_nearest_skips_a_refused_lattice_value_and_keeps_the_default_step() -> None:
    start = DEFAULT.replace(z_d=0.30)
    not_0_349 = lambda p: abs(p.z_d - 0.349) > 1e-9  # noqa: E731
    assert nearest_feasible(start, "z_d", 0.236, 0.436, step=0.001, check=not_0_349) == 0.35
    assert nearest_feasible(start, "z_d", 0.236, 0.436) == 0.3481  # the default step, 1e-4


def test_nearest_of_a_range_holding_invalid_values_never_raises() -> None:
    # z_d < 0 is refused by HopParams itself: such probes are infeasible, not errors.
    assert nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", -0.2, 0.436, step=0.001, confirm=lambda p: True) == 0.349


def test_past_the_budget_the_search_stops_and_the_answer_is_still_confirmed(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = [0.0]
    monkeypatch.setattr(core.plan.feasibility, "time", SimpleNamespace(perf_counter=lambda: clock[0]))

    confirmed: list[float] = []

    def slow_confirm(p: HopParams) -> bool:  # every confirmation takes a second
        confirmed.append(p.z_d)
        clock[0] += 1.0
        return True

    # 0.5 s: the nearest planner-feasible scan point (0.3493 m) is confirmed, then the time is up: every bisection
    # probe counts as infeasible, so the boundary found is the scan point itself. One step above it, 0.350 m, is
    # still confirmed (after the deadline) and returned; with time to spare the answer is 0.349 m.
    value = nearest_feasible(
        DEFAULT.replace(z_d=0.30), "z_d", 0.236, 0.436, step=0.001, confirm=slow_confirm, budget_s=0.5
    )
    assert value == 0.35 and confirmed == [pytest.approx(0.236 + 34 * 0.2 / 60), 0.35]


def test_the_default_budget_is_one_second(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = [0.0]
    monkeypatch.setattr(core.plan.feasibility, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    confirmed: list[float] = []

    def slow_confirm(p: HopParams) -> bool:  # every confirmation takes a second
        confirmed.append(p.z_d)
        clock[0] += 1.0
        return True

    # At 0 s the scan point, at 1 s (not past the 1 s budget) one bisection probe, then only the answer.
    assert (
        nearest_feasible(DEFAULT.replace(z_d=0.30), "z_d", 0.236, 0.436, step=0.001, confirm=slow_confirm) is not None
    )
    assert len(confirmed) == 3
