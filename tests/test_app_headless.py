# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of the web app's design view: a real ViserServer on port 0, the GUI driven from Python.

Controls, status, derived values, scene, playback, plots and the feasibility map (the ``app`` fixture is
in conftest.py; the Files tab is tested in test_app_files.py, threads and errors in test_app_lifetime.py).
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest

import app.server as server_module
from app.compute import DesignView, compute_view
from app.controls import SLIDER_KEYS, widened
from app.server import App
from app.status import StatusState, fmt
from core import HopDesignerError
from core.plan.feasibility import feasibility_grid
from core.plan.planner import plan_hop
from core.refs.angular_momentum import MAP_RATE_HZ, upright_support_speeds

# A feasible change of the default design for every slider (T_f is changed with z_d derived).
CHANGES = {"z0": +0.004, "z_d": +0.004, "v_m": +0.02, "t_mx": +0.05, "T_f": -0.005, "delta_1": +0.01}


def _com_path(app: App) -> np.ndarray:
    return np.array(app.scene.com_path.points, copy=True)


def _plot_data(app: App) -> np.ndarray:
    return np.concatenate([np.asarray(series) for series in app.plots.com.handle.data[:3]])


def test_initial_design_is_the_default_preset_and_feasible(app: App) -> None:
    assert app.view is not None and app.view.final
    assert app.view.params == app.controls.preset_params("default")
    assert app.status.state.level in ("feasible", "warnings", "limits")
    assert app.status.text.startswith("Feasible")
    assert "nan" not in app.status.derived.content.lower() if app.status.derived else True
    assert app.view.params.mass == pytest.approx(app.robot.total_mass)
    lo, hi = app.z_range
    assert app.controls.sliders["z0"].min == pytest.approx(lo, abs=1e-3)
    assert app.controls.sliders["z0"].max == pytest.approx(hi, abs=1e-3)


def test_a_value_beyond_a_slider_s_range_widens_it_and_the_next_one_inside_gives_it_back(app: App) -> None:
    """A preset's z₀ beyond TALOS' reach widened its sliders for good: the ranges said heights it cannot reach."""
    spec, slider = app.controls.specs["z0"], app.controls.sliders["z0"]
    params = app.controls.get_params()
    try:
        app.controls.set_params(params.replace(z0=spec.low - 0.0437))
        assert slider.min == widened(spec.low - 0.0437, spec.step, up=False) < spec.low and slider.max == spec.high
        app.controls.set_params(params.replace(z0=spec.high + 0.0437))
        assert slider.min == spec.low and slider.max == widened(spec.high + 0.0437, spec.step, up=True) > spec.high
    finally:
        app.controls.set_params(params)
        assert app.wait_idle()
    assert (slider.min, slider.max) == (spec.low, spec.high) and slider.value == params.z0


@pytest.mark.parametrize("key", SLIDER_KEYS)
def test_each_slider_changes_plan_status_scene_and_plots(app: App, key: str) -> None:
    if key == "T_f":
        app.controls.derive.value = "z_d (lowest CoM)"
        assert app.wait_idle()
    if key == "t_mx":  # t_mx shapes the forward motion only
        app.controls.sliders["v_m"].value = 0.02
        assert app.wait_idle()
    new_value = round(float(app.controls.sliders[key].value) + CHANGES[key], 4)
    before_view = app.view
    assert before_view is not None
    before_path, before_plot = _com_path(app), _plot_data(app)
    before_derived = app.status.derived.content if app.status.derived else ""
    app.controls.sliders[key].value = new_value
    assert app.wait_idle()
    view = app.view
    assert view is not None and view is not before_view and view.final
    assert getattr(view.params, key) == pytest.approx(new_value)
    assert app.status.state.level in ("feasible", "warnings", "limits"), app.status.text
    status = app.status.text
    assert status.startswith(("Feasible", "Exceeds limits")), status
    assert "Infeasible" not in status and "stale" not in status
    assert app.status.derived is not None and app.status.derived.content != before_derived
    d = view.plan.derived
    for label, value, unit in (("T_s", d.T_s, "s"), ("T_f", d.T_f, "s"), ("z_d", d.z_d, "m"), ("δ₁", d.delta_1, "Hz")):
        assert f"| {label} | {fmt(value, unit)} |" in app.status.derived.content, label
    assert f"| x0 (derived) | {fmt(d.x0, 'm')} |" in app.status.derived.content  # the default preset derives x0
    after_path = _com_path(app)
    assert after_path.shape != before_path.shape or not np.allclose(after_path, before_path)
    after_plot = _plot_data(app)
    assert after_plot.shape != before_plot.shape or not np.allclose(after_plot, before_plot)


def test_derived_slider_is_disabled_and_shows_the_computed_value(app: App) -> None:
    assert app.controls.sliders["T_f"].disabled
    assert not app.controls.sliders["z_d"].disabled
    assert app.view is not None
    assert app.controls.sliders["T_f"].value == pytest.approx(app.view.plan.derived.T_f, abs=1e-9)
    app.controls.derive.value = "δ₁ (resonance)"
    assert app.wait_idle()
    assert app.controls.sliders["delta_1"].disabled and not app.controls.sliders["T_f"].disabled
    assert app.controls.sliders["delta_1"].value == pytest.approx(app.view.plan.derived.delta_1, abs=1e-9)
    assert app.status.derived is not None
    assert f"| δ₁ | {fmt(app.view.plan.derived.delta_1, 'Hz')} |" in app.status.derived.content


def test_the_derived_slider_keeps_its_given_value(app: App) -> None:
    """The slider shows the computed T_f; the design keeps the given one (the preset's)."""
    given = app.controls.preset_params("default").T_f
    assert app.view is not None
    computed = app.view.plan.derived.T_f
    assert abs(computed - given) > 1e-3  # the default preset's T_f is not its derived value
    assert app.controls.sliders["T_f"].value == pytest.approx(computed, abs=1e-9)
    assert app.controls.get_params().T_f == given
    assert app.view.params.T_f == given  # so the shown design is the controls' (no recomputation on export)
    # Editing T_f with z_d derived makes it the given value; switching back restores it.
    app.controls.derive.value = "z_d (lowest CoM)"
    assert app.wait_idle()
    assert app.controls.sliders["T_f"].value == pytest.approx(given)  # editable again: its given value
    assert app.controls.get_params().z_d == app.controls.preset_params("default").z_d
    app.controls.sliders["T_f"].value = 0.055
    assert app.wait_idle()
    app.controls.derive.value = "T_f (flight time)"
    assert app.wait_idle()
    assert app.controls.get_params().T_f == pytest.approx(0.055)
    assert app.controls.sliders["z_d"].value == pytest.approx(app.controls.preset_params("default").z_d)


def test_infeasible_value_keeps_the_last_plan_marked_stale_and_shows_the_error(app: App) -> None:
    app.controls.sliders["delta_1"].value = 0.845  # the identified δ₁: g/ω² = 0.348 m
    app.controls.sliders["v_m"].value = 0.0  # in place: the flights there are short
    app.controls.sliders["z_d"].value = 0.362
    assert app.wait_shown()
    last = app.view
    assert last is not None
    app.controls.sliders["z_d"].value = 0.30
    assert app.wait_idle()
    assert app.view is last
    assert app.stale
    content = app.status.text
    assert "Infeasible" in content and "g/ω²" in content and "last feasible motion" in content
    assert "raise z_d to 0.349 m" in app.status.state.first_line  # one slider step inside g/ω² = 0.348 m
    assert app.scene.stale_label.visible
    assert np.all(np.asarray(app.scene.com_path.colors) == 170)
    assert "nan" not in content.lower()
    # Back to feasible: no longer stale.
    app.controls.sliders["z_d"].value = 0.364
    assert app.wait_shown()
    assert not app.stale and not app.scene.stale_label.visible
    assert app.view is not last and app.view.params.z_d == pytest.approx(0.364)


def test_presets_apply_all_values(app: App) -> None:
    assert set(app.controls.preset_names) >= {"default", "paper", "non-resonant"}
    app.controls.preset.value = "non-resonant"
    assert app.wait_idle()
    assert app.controls.sliders["delta_1"].value == pytest.approx(1.25 * 1.1205)
    assert app.view is not None and app.view.params.delta_1 == pytest.approx(1.25 * 1.1205)
    assert int(app.controls.hops.value) == 3
    app.controls.preset.value = "paper"  # infeasible as published
    assert app.wait_shown()  # its fixes are not read
    assert app.status.state.level == "infeasible" and app.stale
    assert app.controls.sliders["z_d"].value == pytest.approx(0.30)


def test_a_drag_never_queues_stale_recomputations(app: App, monkeypatch: pytest.MonkeyPatch) -> None:
    handled_before = len(app.published)
    values = np.round(np.linspace(0.33, 0.36, 60), 4)
    dragged = threading.Event()  # the worker's first computation lasts the whole drag, however fast the machine

    def slow_first(*args: Any, **kwargs: Any) -> DesignView:
        dragged.wait(30.0)
        return compute_view(*args, **kwargs)

    monkeypatch.setattr(server_module, "compute_view", slow_first)
    for value in values:
        app.controls.sliders["z_d"].value = float(value)
    dragged.set()
    assert app.wait_idle()
    handled = len(app.published) - handled_before
    assert handled <= 3  # the one it was computing, the latest preview and the full check (a queue: 61)
    assert app.view is not None and app.view.final
    assert app.view.params.z_d == pytest.approx(values[-1])


def test_a_design_computed_before_the_derived_switch_leaves_the_now_given_slider_alone(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The worker draws T_f's computed value while the user switches the derived quantity to z_d: T_f, given
    now, keeps its given value in its slider (it showed the old design's 0.110 s while the design used 0.05)."""
    controls = app.controls
    assert controls.derive_key == "T_f"
    given = controls.given("T_f")
    computing, switched = threading.Event(), threading.Event()

    def final_held(params: Any, robot: Any, rate: float, final: bool) -> DesignView:
        if final and params.derive == "T_f":
            computing.set()
            switched.wait(30.0)  # the switch lands while this final pass computes
        return compute_view(params, robot, rate, final)

    monkeypatch.setattr(server_module, "compute_view", final_held)
    controls.sliders["z0"].value = round(float(controls.sliders["z0"].value) - 0.005, 3)
    assert computing.wait(30.0)
    controls.derive.value = "z_d (lowest CoM)"
    switched.set()
    assert app.wait_idle()
    assert controls.derive_key == "z_d" and not controls.sliders["T_f"].disabled
    assert controls.get_params().T_f == given and app.view is not None and app.view.params.T_f == given
    assert controls.sliders["T_f"].value == pytest.approx(given, abs=1e-12)  # what the box shows is the design's


def test_a_commit_shows_the_labelled_preview_first_then_the_full_check(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn: list[tuple[bool, str, str]] = []
    draw = app.status.draw

    def recording(state: StatusState) -> None:
        drawn.append((state.final, state.source, state.first_line))
        draw(state)

    monkeypatch.setattr(app.status, "draw", recording)
    assert app.view is not None
    app.controls.sliders["z_d"].value = round(app.view.params.z_d + 0.002, 4)
    assert app.wait_idle()
    assert [final for final, _, _ in drawn] == [False, True]  # the preview, then the full check: nothing else
    assert drawn[0][1] == f"preview at {app.preview_rate_hz:g} Hz, full check follows"
    assert drawn[1][1] == f"full check at {app.full_rate_hz:g} Hz"
    assert app.view.final and app.status.state.final


def test_playback_scrub_and_play_move_the_scene(app: App) -> None:
    view = app.view
    assert view is not None
    app.playback.time.value = 1.0  # scrub, as the browser's time slider does
    com_a = np.array(app.scene.com.position)
    phase_a = app.playback.phase.content
    app.playback.time.value = 1.3
    com_b = np.array(app.scene.com.position)
    assert not np.allclose(com_a, com_b)
    assert "t = 1.30 s" in app.playback.phase.content and phase_a != app.playback.phase.content
    marker = np.asarray(app.plots.com.handle.data[-1])
    t_plot = np.asarray(app.plots.com.handle.data[0])
    assert np.nanmax(np.where(np.isfinite(marker), t_plot, np.nan)) == pytest.approx(1.3, abs=1e-6)
    app.playback.speed.value = 2.0
    app.playback.time.value = 0.0  # from the start: a machine stalled for a second still pauses before the end
    looping = app.playback.loop.value
    app.playback.loop.value = False  # past the end it stops there; the second click would then play again from 0
    try:
        before = time.perf_counter()
        app.playback.play.value = True  # the button's click
        after = time.perf_counter()
        time.sleep(0.2)
        first = time.perf_counter() - after  # the wall time between the two clicks lies in [first, last]
        app.playback.play.value = True
        last = time.perf_counter() - before
    finally:
        app.playback.loop.value = looping
    assert app.playback.duration > 2.0 * last, "the machine stalled past the motion's end: no pause to check"
    assert not app.playback.playing
    assert 2.0 * first - 1e-6 <= app.playback.t <= 2.0 * last + 1e-6  # at 2×: twice the wall time


def test_scene_shows_footprints_of_every_hop_and_the_support_polygon(app: App) -> None:
    view = app.view
    assert view is not None
    footprints = np.asarray(app.scene.footprints.points)
    assert footprints.shape == (4 * 2 * len(view.plan.hops), 2, 3)
    assert app.scene.polygon.points.shape == (8, 2, 3)
    # Flight: the polygon takes the flight colour and the GRF arrow disappears.
    flight = next(p for p in view.plan.phases if p.kind == "flight")
    app.playback.seek(0.5 * (flight.t_start + flight.t_end))
    assert not app.scene.grf.visible and not app.scene.zmp.visible
    assert tuple(np.asarray(app.scene.polygon.colors)[0, 0]) == (245, 130, 20)
    support = next(p for p in view.plan.phases if p.kind == "support")
    app.playback.seek(0.5 * (support.t_start + support.t_end))
    assert app.scene.grf.visible and app.scene.zmp.visible
    assert app.scene.phase_label.text.startswith("support")


def test_feasibility_map_marks_the_current_design(app: App) -> None:
    grid = app.feasibility.feasible
    assert grid.shape == (14, 14) and grid.any() and not grid.all()
    # Cell by cell, the planner's answer at the design's δ₁ with T_f derived, within the reach at x0 (a pair is
    # feasible only with z_d above g/ω² = 0.348 m and below z₀).
    assert app.view is not None
    z = [float(v) for v in app.feasibility.z0]
    reach = app.robot.reachable_com_z(com_x=app.view.params.stance_x)
    expected = feasibility_grid(app.view.params.replace(derive="T_f"), z, z, (float(reach[0]), float(reach[1])))
    np.testing.assert_array_equal(grid, expected)
    z_star = app.view.plan.derived.z_star
    assert not grid[:, np.asarray(z) <= z_star].any() and not np.triu(grid).any()
    data = app.feasibility.handle.data
    current = np.asarray(data[4])
    assert np.count_nonzero(np.isfinite(current)) == 1
    assert app.view is not None
    assert np.nanmax(current) == pytest.approx(app.view.plan.derived.z_d)


def test_the_map_marks_the_cells_whose_joint_speeds_break_their_limits(app: App) -> None:
    assert app.view is not None
    grid, within = app.feasibility.feasible, app.feasibility.within_limits
    assert not (within & ~grid).any()  # only a planned cell can be within the limits
    z = np.asarray(app.feasibility.z0)
    names, leg = list(app.robot.joint_names), app.robot.legs[0]
    limits = np.array(
        [app.robot.velocity_limit[names.index(j)] for j in (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)]
    )
    cells = list(zip(*np.nonzero(grid), strict=True))
    for i, j in cells[:: max(len(cells) // 8, 1)]:  # a spread of cells, each recomputed from the speeds themselves
        params = app.view.params.replace(z0=float(z[i]), z_d=float(z[j]), derive="T_f")
        try:
            speeds = upright_support_speeds(plan_hop(params), app.robot, MAP_RATE_HZ)
        except HopDesignerError:  # e.g. a rest posture at the top of the reach: no motion, no speeds
            assert not within[i, j]
            continue
        assert within[i, j] == bool(np.all(speeds <= limits + 1e-9)), (z[i], z[j], speeds)
    amber = np.asarray(app.feasibility.handle.data[3])
    assert np.count_nonzero(np.isfinite(amber)) == np.count_nonzero(grid & ~within)


def test_robot_follows_the_joint_references_with_its_floating_base(app: App) -> None:
    view = app.view
    assert view is not None and view.final and view.rate_hz == 1000.0
    flight = next(p for p in view.plan.phases if p.kind == "flight")
    support = next(p for p in view.plan.phases if p.kind == "support")
    poses = {}
    for name, t in (("flight", 0.5 * (flight.t_start + flight.t_end)), ("support", support.t_start + 0.05)):
        app.playback.seek(t)
        q = view.refs.q[view.index_at(t)]
        assert np.allclose(app.scene.base.position, q[:3])
        assert np.allclose(app.scene.base.wxyz, (q[6], q[3], q[4], q[5]))
        poses[name] = np.array(app.scene.base.position)
    assert poses["flight"][2] > poses["support"][2]  # the base is higher in flight than early in support
    assert app.status.derived is not None and "touch-down force" in app.status.derived.content
    assert "–" not in app.status.derived.content.split("touch-down force")[1].split("\n")[0]


def test_the_l_y_selector_switches_between_the_upright_design_and_the_paper_s_zero(app: App) -> None:
    assert app.view is not None and app.view.design.L_y_mode == "upright"
    upright = max(map(abs, app.view.design.trunk.support))
    app.controls.L_y_mode.value = "given (none: 0, the paper)"
    assert app.wait_idle()
    assert app.view.params.L_y_mode == "given" and app.view.design.L_y_mode == "given"
    assert max(map(abs, app.view.design.trunk.support)) > upright  # L_y = 0: the trunk counter-rotates the legs
    assert np.all(app.view.design.plan.sample(100.0).L_y == 0.0)
    app.controls.L_y_mode.value = "upright trunk (designed)"
    assert app.wait_idle()
    assert app.view.params.L_y_mode == "upright"


def test_see_through_toggle_and_camera_views(app: App) -> None:
    scene = app.scene
    app.playback.see_through.value = False
    assert scene.active_urdf is scene.urdf and scene.urdf.show_visual and not scene.urdf_glass.show_visual
    app.playback.see_through.value = True
    assert scene.active_urdf is scene.urdf_glass and scene.urdf_glass.show_visual and not scene.urdf.show_visual
    start = app.camera
    assert np.allclose(app.server.initial_camera.position, start[0])
    height = app.scene.height
    distance = float(np.linalg.norm(np.subtract(start[0], start[1])))
    assert distance < 2.0 * height  # close: the robot fills most of the view, a 2 cm flight shows
    app.set_view("Side")
    position, look_at = app.camera
    assert position[1] < -0.5 and abs(position[0] - look_at[0]) < 1e-9  # looking along +y at the sagittal plane
    app.set_view("Front")
    position, look_at = app.camera
    assert position[0] > look_at[0] + 0.5 and abs(position[1]) < 1e-9
    app.set_view("Side-front")
    assert np.allclose(np.ravel(app.camera), np.ravel(start), atol=0.05)  # the in-place hop barely moves in x


def test_the_derived_note_uses_the_gui_s_symbols(app: App) -> None:
    app.controls.derive.value = "δ₁ (resonance)"
    assert app.wait_idle()
    assert app.status.derived is not None
    content = app.status.derived.content
    assert "δ₁ = " in content and "is derived" in content and "delta_1" not in content


def test_the_derived_table_says_where_the_pipeline_placed_the_zmp(app: App) -> None:
    """paper-model: at the sole's centre the trunk pitches 5.5°; the app shows the place the pipeline chose."""
    app.controls.preset.value = "paper-model"
    assert app.wait_idle()
    assert app.view is not None and app.view.final and app.view.design.zmp_chosen
    z = app.view.plan.params.zmp_x
    assert z is not None and app.status.derived is not None
    row = (
        f"| zmp_x | {fmt(z, 'm', 4)}: {fmt(1000.0 * z, 'mm', 1)} ahead of the sole's centre "
        "(chosen: at the sole's centre the design was not clean) |"
    )
    assert row in app.status.derived.content
    assert app.status.state.level == "feasible"
    app.controls.preset.value = "default"  # clean at the centre: no row
    assert app.wait_idle()
    assert "| zmp_x |" not in app.status.derived.content
