"""Answers kept so that asking again computes nothing, and gives the same answer: the app's feasibility maps, by
what they depend on (app.hints.MapCache), the fixes' outcomes per candidate (app.hints.find_fixes), and the
refused rest postures beside the solved ones (core.refs.joint_refs.initial_configuration)."""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import robot
from app import hints
from app.hints import MAPS_KEPT, OUTCOMES_KEPT, MapCache, feasibility_map, find_fixes, reach_of
from app.specs import slider_specs
from core import HopDesignerError, HopParams, design_params
from core.plan.planner import HopPlan
from core.refs.angular_momentum import upright_within_limits
from core.refs.joint_refs import initial_configuration
from core.refs.sagittal import sagittal_model
from robot.errors import UnreachableTarget

SIZE = 6


def _within(biped: robot.Robot) -> Callable[[HopPlan], bool]:
    def within(plan: HopPlan) -> bool:  # as the app's own check: a refusal is "not within"
        try:
            return upright_within_limits(plan, biped)
        except HopDesignerError:
            return False

    return within


@pytest.fixture
def counted(monkeypatch: pytest.MonkeyPatch) -> list[HopParams]:
    """The designs whose map :func:`feasibility_map` computed, in order."""
    calls: list[HopParams] = []

    def counting(params: HopParams, *args: Any, **kwargs: Any) -> Any:
        calls.append(params)
        return feasibility_map(params, *args, **kwargs)

    monkeypatch.setattr(hints, "feasibility_map", counting)
    return calls


def _map(cache: MapCache, biped: robot.Robot, params: HopParams) -> Any:
    z_range = tuple(float(z) for z in biped.reachable_com_z())
    return cache.get(params, (z_range[0], z_range[1]), SIZE, lambda: False, reach_of(biped, params))


def test_designs_apart_in_z0_and_z_d_only_share_one_map_which_is_each_one_s_own(
    biped: robot.Robot, counted: list[HopParams]
) -> None:
    cache = MapCache(_within(biped))
    first = design_params(biped, "default").replace(derive="T_f")
    moved = first.replace(z0=first.z0 - 0.02, z_d=first.z_d - 0.03)
    grid = _map(cache, biped, first)
    again = _map(cache, biped, moved)
    assert again is grid and len(counted) == 1 and len(cache) == 1
    z_range = tuple(float(z) for z in biped.reachable_com_z())
    fresh = feasibility_map(
        moved, (z_range[0], z_range[1]), SIZE, lambda: False, reach_of(biped, moved), _within(biped)
    )
    assert fresh is not None
    for kept, computed in zip(grid, fresh, strict=True):  # what the moved design's own map would have been
        np.testing.assert_array_equal(kept, computed)
    assert grid[1].any() and grid[2].any()  # a map with planned cells within the limits: the check means something
    for array in grid:  # shared between redraws: nobody may change it
        with pytest.raises(ValueError, match="read-only"):
            array[0] = array[0]


@pytest.mark.parametrize("change", [{"v_m": 0.04}, {"delta_1": 0.95}, {"hops": 5}, {"x0": 0.01}, {"t_mx": 0.4}])
def test_any_other_change_computes_its_own_map(
    biped: robot.Robot, counted: list[HopParams], change: dict[str, Any]
) -> None:
    cache = MapCache(_within(biped))
    first = design_params(biped, "default").replace(derive="T_f")
    _map(cache, biped, first)
    other = first.replace(**change)
    _map(cache, biped, other)
    assert counted == [first, other] and len(cache) == 2


def test_a_cancelled_map_is_not_kept_and_only_the_last_maps_are(biped: robot.Robot, counted: list[HopParams]) -> None:
    cache = MapCache(None)  # the planner only: quick
    first = design_params(biped, "default").replace(derive="T_f")
    z_range = tuple(float(z) for z in biped.reachable_com_z())
    assert cache.get(first, (z_range[0], z_range[1]), SIZE, lambda: True) is None
    assert len(cache) == 0
    designs = [first.replace(v_m=0.005 * k) for k in range(MAPS_KEPT + 1)]
    for params in designs:
        _map(cache, biped, params)
    assert len(cache) == MAPS_KEPT and len(counted) == 2 + MAPS_KEPT  # the cancelled one asked too
    _map(cache, biped, designs[-1])  # the newest is kept ...
    assert len(counted) == 2 + MAPS_KEPT
    _map(cache, biped, designs[0])  # ... the oldest was dropped
    assert counted[-1] == designs[0] and len(cache) == MAPS_KEPT


def test_a_refused_rest_posture_is_refused_again_with_the_same_words_without_solving_again(
    biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    sm = sagittal_model(biped)
    solves: list[tuple[float, ...]] = []
    solve = type(biped).inverse_kinematics

    def counting(self: robot.Robot, *args: Any, **kwargs: Any) -> Any:
        solves.append(args)
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(type(biped), "inverse_kinematics", counting)
    far = np.array([0.0123457, 3.21, 0.0, 0.0, 0.0, 0.0])  # the CoM 3.21 m above the sole, x odd: a key of its own
    messages = []
    for explain in (False, True, False, True):
        with pytest.raises(UnreachableTarget) as refused:
            initial_configuration(biped, sm, far, explain=explain)
        messages.append(str(refused.value))
    assert len(solves) == 2  # once per explain, then from the cache
    assert messages[0] == messages[2] and messages[1] == messages[3] and messages[0] != messages[1]
    assert "reachable CoM z" in messages[1] and "reachable CoM z" not in messages[0]
    near = np.array([0.0123457, 0.38, 0.0, 0.0, 0.0, 0.0])  # reachable: solved, and the posture kept
    q = initial_configuration(biped, sm, near)
    assert np.all(np.isfinite(q)) and len(solves) == 3
    np.testing.assert_array_equal(initial_configuration(biped, sm, near), q)
    assert len(solves) == 3


def test_a_search_for_fixes_again_with_the_outcomes_kept_designs_nothing_and_finds_the_same(
    biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    params = design_params(biped, "paper")
    message = "z_d = 0.300 m is below g/ω² = 0.348 m at δ₁ = 0.845 Hz: the CoM has no bottom; raise z_d above 0.349 m"
    designed: list[tuple[float, float]] = []

    def design(candidate: HopParams, robot: object, rate_hz: float, place_zmp: bool = True) -> Any:  # kept ≥ 0.351 m
        designed.append((candidate.z_d, rate_hz))
        return SimpleNamespace(within_limits=candidate.z_d >= 0.351)

    monkeypatch.setattr(hints, "design_hop", design)
    lo, hi = biped.reachable_com_z()
    specs = {spec.key: spec for spec in slider_specs((float(lo), float(hi)))}
    known: dict[tuple[HopParams, float], tuple[bool, bool]] = {}
    first = find_fixes(params, "preset", message, specs, biped, (50.0, 1000.0), limit=1, known=known)
    assert [(f.key, f.value, f.within_limits) for f in first] == [("z_d", 0.351, True)]
    searched = len(designed)
    assert searched > 0 and len(known) == searched  # every candidate at each rate it was designed at
    assert known[params.replace(z_d=0.351), 1000.0] == (True, True)
    again = find_fixes(params, "preset", message, specs, biped, (50.0, 1000.0), limit=1, known=known)
    assert again == first and len(designed) == searched
    alone = find_fixes(params, "preset", message, specs, biped, (50.0, 1000.0), limit=1)  # its own: designs again
    assert alone == first and len(designed) == 2 * searched
    full = {(params.replace(v_m=k * 1e-5), 50.0): (True, True) for k in range(OUTCOMES_KEPT)}  # a long session's
    assert find_fixes(params, "preset", message, specs, biped, (50.0, 1000.0), limit=1, known=full) == first
    assert len(full) == searched and len(designed) == 3 * searched  # emptied first, then this search's own
