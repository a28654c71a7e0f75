# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of what the app tells a user after a change: the nearest feasible value (truly feasible),
refused typed values, stale marking, all warnings, the feasibility map's current marker, reset to preset,
and the plots' styles (a real ViserServer on port 0, the GUI driven from Python)."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from app import hints
from app.compute import export_files
from app.hints import find_fixes
from app.server import App, _changed_after
from core import HopDesignerError, HopParams, design_params

StateOf = Callable[[App], dict[str, tuple[float, float, float, bool]]]


def _nearest(app: App, key: str | None = None) -> tuple[str, float]:
    """The status's fix of ``key`` (its first fix when None): the button a user would click."""
    fixes = [f for f in app.status.state.fixes if key is None or f.key == key]
    assert fixes, app.status.text
    assert fixes[0].text in app.status.state.first_line  # the first line names it
    return fixes[0].key, fixes[0].value


def _set(app: App, key: str, value: float) -> None:
    """Set ``key`` to ``value`` and wait for everything it draws, its fixes included."""
    app.controls.sliders[key].value = value
    assert app.wait_idle()


def _show(app: App, key: str, value: float) -> None:
    """Set ``key`` to ``value`` and wait for everything it draws but its fixes (the next change cancels their search)."""
    app.controls.sliders[key].value = value
    assert app.wait_shown()


def _assert_feasible(app: App) -> None:
    assert app.status.state.level in ("feasible", "warnings", "limits"), app.status.text
    assert not app.stale


def test_nearest_z_d_below_z0_is_feasible_when_set(app: App) -> None:
    _show(app, "z0", 0.4)
    _assert_feasible(app)
    _set(app, "z_d", 0.41)
    assert app.status.state.level == "infeasible" and "not below" in app.status.state.message
    key, value = _nearest(app, "z_d")
    assert value < 0.4  # never the boundary z_d = z0 itself
    assert f"lower z_d to {value:.3f} m" in app.status.state.first_line  # the slider's precision (step 0.001)
    _show(app, key, value)
    _assert_feasible(app)


def test_nearest_z0_above_the_reach_is_reachable_and_feasible(app: App) -> None:
    # z₀ = 0.5 m is out of the robot's reach at x0 (the slider refuses it; the fix search alone is asked here).
    assert app.view is not None
    params = app.view.params.replace(z0=0.5)
    rates = (app.preview_rate_hz, app.full_rate_hz)
    fixes = find_fixes(params, "z0", "", app.controls.specs, app.robot, rates)
    assert [fix.key for fix in fixes] == ["z0"] and fixes[0].text.startswith("lower z₀ to "), fixes
    z_min, z_max = app.robot.reachable_com_z(com_x=params.stance_x)
    assert z_min <= fixes[0].value <= z_max and fixes[0].value != pytest.approx(0.5)
    _set(app, "z0", fixes[0].value)
    _assert_feasible(app)


def test_nearest_delta_1_far_out_is_confirmed_by_the_pipeline(app: App) -> None:
    # The search confirms ~20 candidates with the whole pipeline, limits included: seconds, more on a busy machine.
    app.controls.sliders["delta_1"].value = 0.6  # far below the default's 1.04 Hz: z_d has no bottom there
    assert app.wait_idle(90.0)
    assert app.status.state.level == "infeasible" and "the CoM has no bottom" in app.status.state.message
    key, value = _nearest(app, "delta_1")
    _set(app, key, value)
    _assert_feasible(app)


def test_no_nearest_value_when_none_is_in_the_range(app: App) -> None:
    assert app.view is not None
    params = app.view.params.replace(v_m=0.3)
    specs = {**app.controls.specs, "v_m": dataclasses.replace(app.controls.specs["v_m"], low=0.28, high=0.30)}
    # A range in which nothing plans: no fix rather than an infeasible value.
    assert find_fixes(params, "v_m", "", specs, app.robot, (app.preview_rate_hz, app.full_rate_hz)) == ()


def test_a_fix_of_the_parameters_the_message_names_whichever_control_changed_last(app: App) -> None:
    """z₀ 0.34 below z_d: "raise z₀ to 0.350 m"; then v_m changed, the same message keeps a fix (it said "No
    one-parameter fix found": only v_m, the control changed last, was searched), and the fix, applied, plans."""
    _set(app, "z0", 0.34)
    assert app.status.state.level == "infeasible" and _nearest(app)[0] == "z0"
    _set(app, "v_m", 0.04)
    assert app.status.state.level == "infeasible" and "below z₀ = 0.340 m" in app.status.state.first_line
    key, value = _nearest(app)
    assert key in ("z0", "z_d")
    app.apply_fix(next(f for f in app.status.state.fixes if f.key == key))
    assert app.wait_idle()
    _assert_feasible(app)
    assert app.controls.get_params().v_m == 0.04 and getattr(app.controls.get_params(), key) == value


@pytest.mark.parametrize(("key", "value"), [("z0", 0.34), ("z_d", 0.39)])
def test_of_the_bounds_a_message_states_the_changed_control_s_is_offered_first(
    app: App, key: str, value: float
) -> None:
    """The message says "lower z_d below 0.380 m or raise z0 above 0.390 m": whichever of the two the user moved
    past the other gets its fix first (in the message's order, z_d first, the z0 just typed got a z_d)."""
    _set(app, key, value)
    assert app.status.state.level == "infeasible" and "no downward stroke" in app.status.text
    assert _nearest(app)[0] == key


@pytest.mark.parametrize("held_at", ["drawn", "search"])
def test_fixes_found_for_a_design_go_only_to_the_status_that_design_drew(
    app: App, monkeypatch: pytest.MonkeyPatch, held_at: str
) -> None:
    """Once the paper's status is drawn, or while its fixes are searched, a value refused at once (by a callback)
    draws its own status: the fixes found for the paper's design are not added to that message."""
    import threading

    import app.server as server_module
    from core import InvalidParameter

    holding, refused = threading.Event(), threading.Event()

    def hold() -> None:
        holding.set()
        refused.wait(30.0)

    if held_at == "search":
        search = server_module.fixes_of_changes

        def searched(*args: Any, **kwargs: Any) -> Any:
            hold()
            return search(*args, **kwargs)

        monkeypatch.setattr(server_module, "fixes_of_changes", searched)
    else:
        record = app._record

        def recorded(request: Any, feasible: bool, log: Any = None) -> None:
            record(request, feasible, log)
            if log is None and request.final and not feasible:
                hold()  # the status is drawn, its fixes not yet searched

        monkeypatch.setattr(app, "_record", recorded)
    app.controls.preset.value = "paper"
    assert holding.wait(30.0)

    def refuse() -> HopParams:
        raise InvalidParameter("refused at once, for the test")

    monkeypatch.setattr(app.controls, "get_params", refuse)
    assert app.submit("z0") is None
    refused.set()
    assert app.wait_idle()
    assert app.status.state.message == "refused at once, for the test" and app.status.state.fixes == ()


def test_the_map_is_drawn_and_the_fix_button_says_searching_while_the_fixes_are_searched(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The map (a fraction of a second) is not held back by the fix search (seconds): it is drawn first, and while
    the search runs the empty fix button says so; once it ends without a fix, the button says that."""
    judging, release, armed = threading.Event(), threading.Event(), threading.Event()

    def held(candidate: HopParams, rate_hz: float) -> bool:
        if armed.is_set():
            judging.set()
            release.wait(60.0)
        raise HopDesignerError("held")  # no candidate plans: the search ends without a fix

    monkeypatch.setattr(app, "_judge", held)
    _set(app, "z0", 0.40)
    maps: list[float] = []
    draw = app.feasibility.draw

    def drawn(*args: Any, **kwargs: Any) -> None:
        maps.append(float(app.feasibility.current[1]))
        draw(*args, **kwargs)

    monkeypatch.setattr(app.feasibility, "draw", drawn)
    armed.set()
    app.controls.sliders["z_d"].value = 0.41  # not below z₀: infeasible
    try:
        assert app.wait_shown() and judging.wait(60.0)
        assert not app.wait_idle(0.2)  # the search is held
        state = app.status.state
        assert state.level == "infeasible" and state.final and state.searching, app.status.text
        assert app.status.fix_buttons[0].label == "Searching for a one-parameter fix…"
        assert maps and maps[-1] == pytest.approx(0.41)  # the map of this design, drawn before the search
    finally:
        release.set()
    assert app.wait_idle()
    assert not app.status.state.searching and app.status.state.fixes == ()
    assert app.status.fix_buttons[0].label == "No one-parameter fix found"


def test_paper_preset_shows_the_planner_s_bounds_as_nearest_feasible(app: App) -> None:
    app.controls.preset.value = "paper"
    assert app.wait_idle()
    content = app.status.text
    assert app.status.state.level == "infeasible"
    assert content.startswith(
        "Infeasible: the CoM's lowest point must be above 0.348 m at δ₁ = 0.845 Hz; raise z_d to 0.3"
    )
    fixes = {fix.key: fix.value for fix in app.status.state.fixes}
    # δ₁ just past 0.910 Hz gives a CoM bottom barely above g/ω²: the trunk would need 62° (refused), so the fix
    # lies a few slider steps further. z_d = 0.350 m plans, but the motion in its files fails the export's own
    # check (a hip's velocity column off its positions): a fix offered also exports, so z_d lies further too.
    assert set(fixes) == {"z_d", "delta_1"} and 0.350 < fixes["z_d"] <= 0.356 and 0.910 <= fixes["delta_1"] <= 0.935
    for fix in app.status.state.fixes:  # each exports as the Files tab does: the files' motion passes its own check
        export_files(app.controls.get_params().replace(**{fix.key: fix.value}), app.robot, app.full_rate_hz, None)
    # No value of z_d or δ₁ past its bound keeps the limits here (the hip 1.8-35× its torque or speed): each fix
    # plans, and says that it exceeds limits.
    assert [f.within_limits for f in app.status.state.fixes] == [False, False]
    assert all(f.text.endswith(" (plans; exceeds limits)") for f in app.status.state.fixes)
    for slot, fix in enumerate(app.status.state.fixes):  # each fix, clicked, gives a design that plans
        if slot:  # back to the paper's design (the first fix was applied), its fixes searched again
            app.controls.preset.value = "default"
            app.controls.preset.value = "paper"
            assert app.wait_idle() and app.status.state.fixes[slot] == fix
        app.status.fix_buttons[slot].value = True
        assert app.wait_shown()  # the fixes of the design it gives are not read
        assert app.status.state.level == "limits", app.status.text
        assert getattr(app.controls.get_params(), fix.key) == fix.value


def test_a_fix_past_a_stated_bound_prefers_a_value_that_keeps_the_limits(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Of the values past the bound, the first that keeps every limit; one that only plans where none does."""
    params = design_params(app.robot, "paper")
    message = "z_d = 0.300 m is below g/ω² = 0.348 m at δ₁ = 0.845 Hz: the CoM has no bottom; raise z_d above 0.349 m"
    designed: list[float] = []

    def fake(keeps_from: float) -> Callable[..., Any]:
        def design(candidate: HopParams, robot: object, rate_hz: float, place_zmp: bool = True) -> Any:
            assert not place_zmp  # the hints keep every ZMP at the sole's centre: many candidates, each quick
            designed.append(candidate.z_d)
            return SimpleNamespace(within_limits=candidate.z_d >= keeps_from)

        return design

    specs = app.controls.specs
    rates = (app.preview_rate_hz, app.full_rate_hz)
    monkeypatch.setattr(hints, "design_hop", fake(0.352))
    (fix,) = hints.find_fixes(params, "preset", message, specs, app.robot, rates, limit=1)
    assert (fix.key, fix.value, fix.within_limits, fix.text) == ("z_d", 0.352, True, "raise z_d to 0.352 m")
    assert sorted(set(designed)) == [0.349, 0.35, 0.351, 0.352]  # from the first slider value past the bound
    monkeypatch.setattr(hints, "design_hop", fake(1.0))  # none keeps them
    (fix,) = hints.find_fixes(params, "preset", message, specs, app.robot, rates, limit=1)
    assert (fix.value, fix.within_limits, fix.text) == (0.349, False, "raise z_d to 0.349 m (plans; exceeds limits)")
    # A design that exceeds limits is offered only fixes that keep them.
    assert hints.find_fixes(params, "preset", message, specs, app.robot, rates, within_limits=True, limit=1) == ()


def test_typed_value_outside_the_range_is_kept_as_typed_marked_and_not_applied(app: App) -> None:
    before, view, serial = app.controls.get_params(), app.view, app.last_serial
    app.controls.sliders["z0"].value = 0.5
    assert app.wait_idle()
    assert app.view is view and app.last_serial == serial  # nothing computed
    assert app.controls.get_params() == before  # nothing applied
    assert app.controls.sliders["z0"].value == 0.5  # nothing reverted: the box keeps what was typed
    spec = app.controls.specs["z0"]
    line = app.controls.input_line.content
    assert f"z₀ = 0.5 m is outside [{spec.low:g}, {spec.high:g}] m: not applied (z₀ stays {before.z0:g} m)" in line
    app.controls.sliders["z0"].value = before.z0 + 0.001  # a valid value replaces the invalid one
    assert app.wait_idle() and app.controls.get_params().z0 == pytest.approx(before.z0 + 0.001)
    assert "not applied" not in app.controls.input_line.content


def test_typing_into_the_derived_slider_changes_nothing_and_says_so(app: App) -> None:
    assert app.controls.derive_key == "T_f"
    before, view, serial = app.controls.get_params(), app.view, app.last_serial
    app.controls.sliders["T_f"].value = 0.1
    assert app.wait_idle()
    assert app.view is view and app.controls.get_params() == before and app.last_serial == serial
    line = app.controls.input_line.content
    assert "T_f = 0.1 s is derived" in line and "not applied" in line
    app.controls.derive.value = "δ₁ (resonance)"
    assert app.wait_idle()
    assert "T_f = 0.1" not in app.controls.input_line.content  # the derived selector drops the stale draft
    before = app.controls.get_params()
    app.controls.sliders["delta_1"].value = 1.5
    assert app.wait_idle()
    assert app.controls.get_params() == before
    assert "δ₁ = 1.5 Hz is derived" in app.controls.input_line.content


def test_infeasible_design_greys_the_robot_and_tags_the_derived_values(app: App) -> None:
    scene = app.scene
    assert scene.active_urdf.show_visual and not scene.urdf_stale.show_visual
    _show(app, "delta_1", 0.845)  # the identified δ₁: z_d = 0.30 m has no bottom there
    _show(app, "z_d", 0.30)
    assert app.stale
    assert scene.urdf_stale.show_visual and not scene.urdf.show_visual and not scene.urdf_glass.show_visual
    assert app.status.derived is not None and "(last feasible design)" in app.status.derived.content
    assert app.controls.t_mx_text.endswith("(last feasible design)")
    assert "(last feasible design)</div>" in app.controls.t_mx_abs.content
    assert tuple(app.scene.com.color) == (170, 170, 170)
    _show(app, "z_d", 0.36)
    assert not app.stale and scene.active_urdf.show_visual and not scene.urdf_stale.show_visual
    assert "(last feasible design)" not in app.status.derived.content
    assert "last feasible" not in app.controls.t_mx_text and "last feasible" not in app.controls.t_mx_abs.content


def test_map_marks_an_infeasible_current_design_where_it_is(app: App) -> None:
    _show(app, "delta_1", 0.845)
    _show(app, "z_d", 0.30)
    data = app.feasibility.handle.data
    assert np.all(np.isnan(np.asarray(data[4])))  # no feasible current marker
    bad = np.asarray(data[5])
    assert np.count_nonzero(np.isfinite(bad)) == 1 and np.nanmax(bad) == pytest.approx(0.30)
    x = np.asarray(data[0])[np.isfinite(bad)]
    assert x[0] == pytest.approx(app.controls.sliders["z0"].value)
    assert "infeasible" in app.feasibility.note.content and "speed limits" in app.feasibility.note.content


def test_a_change_of_z0_redraws_the_kept_map_and_one_of_v_m_maps_anew(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    mapped: list[HopParams] = []
    compute = hints.feasibility_map

    def counting(params: HopParams, *args: Any, **kwargs: Any) -> Any:
        mapped.append(params)
        return compute(params, *args, **kwargs)

    monkeypatch.setattr(hints, "feasibility_map", counting)
    shown = app.feasibility.feasible
    _set(app, "z0", round(float(app.controls.sliders["z0"].value) - 0.005, 3))
    _assert_feasible(app)
    assert mapped == [] and app.feasibility.feasible is shown  # the map's own axes: the same map, not planned again
    current = np.asarray(app.feasibility.handle.data[4])
    assert np.nanmax(np.asarray(app.feasibility.handle.data[0])[np.isfinite(current)]) == pytest.approx(
        app.controls.sliders["z0"].value
    )  # the marker moved with the design
    _set(app, "v_m", 0.02)
    assert [p.v_m for p in mapped] == [0.02] and app.feasibility.feasible is not shown


def test_map_honours_the_robot_s_reach_and_says_when_it_is_from_a_previous_delta_1(app: App) -> None:
    assert app.view is not None
    z_min, z_max = app.robot.reachable_com_z(com_x=app.view.params.stance_x)
    z = app.feasibility.z0
    grid = app.feasibility.feasible
    outside = (z < z_min) | (z > z_max)
    assert not grid[outside, :].any() and not grid[:, outside].any()
    assert grid.any()
    app.feasibility.mark_current((0.4, 0.36), feasible=True, delta_1=0.9)
    assert "previous δ₁" in app.feasibility.note.content


def test_all_warnings_are_listed(app: App) -> None:
    assert app.view is not None
    warnings = app.view.warnings
    content = app.status.text
    limits = [w for w in warnings if " beyond its limit " in w or "beyond its allowed" in w]
    assert len(app.status.state.limits) == len(limits)  # every limit, as a ratio
    assert all(w in content for w in warnings if w not in limits)


def test_reset_to_preset_restores_the_preset(app: App) -> None:
    default = app.controls.preset_params("default")
    _set(app, "v_m", 0.05)
    assert app.view is not None and app.view.params.v_m == pytest.approx(0.05)
    app.controls.reset.value = True
    assert app.wait_idle()
    assert app.view is not None and app.view.params == default


def test_plots_planned_dashed_true_on_top_springs_apart_trunk_pitch(app: App) -> None:
    grf = app.plots.grf.handle.series
    assert grf[1].get("dash") and grf[1]["width"] > grf[2]["width"]
    zmp = app.plots.zmp.handle.series
    assert zmp[1]["points"]["size"] > zmp[2]["points"]["size"]
    # time, the rigid check's series, the simulated one (app/simulated.py), the playback marker
    assert len(app.plots.springs.handle.series) == 4 and len(app.plots.energy.handle.series) == 4
    assert app.plots.springs.handle.series[2]["label"] == "simulated [rad]"
    view = app.view
    assert view is not None
    pitch = np.asarray(app.plots.trunk.ys[0])
    assert np.allclose(pitch[0], np.degrees(view.refs.base[0, 2]))
    assert np.allclose(np.nanmax(np.abs(pitch)), np.degrees(np.max(np.abs(view.refs.base[:, 2]))), atol=0.5)


def test_phase_label_is_above_the_head(app: App) -> None:
    view = app.view
    assert view is not None
    top = float(view.refs.q[app.scene.frame_index][2]) + 0.1
    assert app.scene.phase_label.position[2] > top


def test_a_last_change_without_a_fix_does_not_hide_the_fix_of_one_before_it(app: App) -> None:
    """z₀ 0.40 and z_d 0.32 break the knee's speed (1.3×): "raise z_d to 0.357 m". Then the hops changed (no slider, no
    fix of its own): the status still offers z_d's fix, as ``check --fixes`` searches every control set; applied,
    the design keeps every limit. A preset starts the changed controls afresh."""
    _show(app, "z0", 0.40)  # its own fixes are not read
    _set(app, "z_d", 0.32)
    assert app.status.state.level == "limits" and [f.key for f in app.status.state.fixes] == ["z_d"]
    fix = app.status.state.fixes[0]
    app.controls.hops.value = 4
    assert app.wait_idle()
    assert app.status.state.level == "limits" and app.status.state.fixes == (fix,), app.status.text
    app.apply_fix(fix)
    assert app.wait_idle()
    assert app.status.state.level == "feasible", app.status.text
    assert (app.controls.get_params().z_d, int(app.controls.hops.value)) == (fix.value, 4)
    assert _changed_after(("z_d", "z0"), "z0") == ("z0", "z_d")  # the last first
    assert _changed_after(("z_d", "z0"), "hops") == ("z_d", "z0")  # not a slider: nothing to search
    assert _changed_after(("z_d", "z0"), "preset") == () == _changed_after(("z_d",), "load")
