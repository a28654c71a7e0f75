# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of what the app tells a user after a change: the nearest feasible value (truly feasible),
refused typed values, stale marking, all warnings, the feasibility map's current marker, reset to preset,
and the plots' styles (a real ViserServer on port 0, the GUI driven from Python)."""

from __future__ import annotations

import json
import re
from collections.abc import Callable

import numpy as np
import pytest

from app.hints import nearest_hint
from app.server import App
from core.plan.feasibility import feasibility_grid

StateOf = Callable[[App], dict[str, tuple[float, float, float, bool]]]
_NEAREST = re.compile(r"Nearest feasible: (?P<sym>z₀|z_d|v_m|t_mx|T_f|δ₁) = (?P<val>[0-9.]+) (?:m|Hz|s|m/s|×T_s)\n")
_KEYS = {"z₀": "z0", "z_d": "z_d", "v_m": "v_m", "t_mx": "t_mx", "T_f": "T_f", "δ₁": "delta_1"}


def _nearest(app: App) -> tuple[str, float]:
    match = _NEAREST.search(app.status.status.content + "\n")
    assert match is not None, app.status.status.content
    return _KEYS[match["sym"]], float(match["val"])


def _set(app: App, key: str, value: float) -> None:
    app.controls.sliders[key].value = value
    assert app.wait_idle()


def _assert_feasible(app: App) -> None:
    assert app.status.state.level in ("feasible", "warnings"), app.status.status.content
    assert not app.stale


def test_nearest_z_d_below_z0_is_feasible_when_set(app: App) -> None:
    _set(app, "z0", 0.4)
    _assert_feasible(app)
    _set(app, "z_d", 0.41)
    assert app.status.state.level == "infeasible" and "not below" in app.status.state.message
    key, value = _nearest(app)
    assert key == "z_d" and value < 0.4  # never the boundary z_d = z0 itself
    assert f"z_d = {value:.3f} m" in app.status.status.content  # the slider's precision (step 0.001)
    _set(app, key, value)
    _assert_feasible(app)


def test_nearest_z0_above_the_reach_is_reachable_and_feasible(app: App) -> None:
    # z₀ = 0.5 m is out of the robot's reach at x0 (the slider refuses it; the hint alone is asked here).
    assert app.view is not None
    params = app.view.params.replace(z0=0.5)
    spec = app.controls.specs["z0"]
    hint = nearest_hint(params, "z0", spec.low, spec.high, spec.step, app.robot, app.preview_rate_hz)
    match = re.fullmatch(r"z₀ = ([0-9.]+) m", hint)
    assert match is not None, hint
    value = float(match[1])
    z_min, z_max = app.robot.reachable_com_z(com_x=params.x0)
    assert z_min <= value <= z_max and value != pytest.approx(0.5)
    _set(app, "z0", value)
    _assert_feasible(app)


def test_nearest_delta_1_far_out_is_confirmed_by_the_pipeline(app: App) -> None:
    # The search confirms ~20 candidates with the whole pipeline, limits included: seconds, more on a busy machine.
    app.controls.sliders["delta_1"].value = 2.5
    assert app.wait_idle(90.0)
    assert app.status.state.level == "infeasible"
    key, value = _nearest(app)
    assert key == "delta_1"
    _set(app, key, value)
    _assert_feasible(app)


def test_no_nearest_value_when_none_is_in_the_range(app: App) -> None:
    assert app.view is not None
    params = app.view.params.replace(v_m=0.3)
    # A range in which nothing plans: say nothing rather than an infeasible value.
    assert nearest_hint(params, "v_m", 0.28, 0.30, 0.001, app.robot, app.preview_rate_hz) == ""


def test_paper_preset_shows_the_planner_s_bounds_as_nearest_feasible(app: App) -> None:
    app.controls.preset.value = "paper"
    assert app.wait_idle()
    content = app.status.status.content
    assert app.status.state.level == "infeasible"
    assert "Nearest feasible: z_d > 0.348 m or δ₁ > 0.910 Hz" in content


def test_typed_value_outside_the_range_is_refused_and_said(app: App, controls_state: StateOf) -> None:
    before = controls_state(app)
    view = app.view
    app.controls.sliders["z0"].value = 0.5
    assert app.wait_idle()
    assert app.view is view
    assert controls_state(app) == before  # reverted, nothing applied
    content = app.status.status.content
    lo, hi = app.controls.sliders["z0"].min, app.controls.sliders["z0"].max
    assert f"z₀ = 0.5 m is outside [{lo:g}, {hi:g}] m and was not applied" in content


def test_typing_into_the_derived_slider_changes_nothing_and_says_so(app: App, controls_state: StateOf) -> None:
    assert app.controls.derive_key == "T_f"
    before = controls_state(app)
    view = app.view
    app.controls.sliders["T_f"].value = 0.1
    assert app.wait_idle()
    assert app.view is view and controls_state(app) == before
    assert "T_f is derived" in app.status.status.content and "not applied" in app.status.status.content
    app.controls.derive.value = "δ₁ (resonance)"
    assert app.wait_idle()
    before = controls_state(app)
    app.controls.sliders["delta_1"].value = 1.5
    assert app.wait_idle()
    assert controls_state(app) == before
    assert "δ₁ is derived" in app.status.status.content


def test_infeasible_design_greys_the_robot_and_tags_the_derived_values(app: App) -> None:
    assert app.scene.urdf.show_visual and not app.scene.urdf_stale.show_visual
    _set(app, "delta_1", 0.845)  # the identified δ₁: z_d = 0.30 m has no bottom there
    _set(app, "z_d", 0.30)
    assert app.stale
    assert not app.scene.urdf.show_visual and app.scene.urdf_stale.show_visual
    assert app.status.derived is not None and "(last feasible design)" in app.status.derived.content
    assert app.controls.t_mx_abs.content.endswith("(last feasible design)")
    assert tuple(app.scene.com.color) == (170, 170, 170)
    _set(app, "z_d", 0.36)
    assert not app.stale and app.scene.urdf.show_visual and not app.scene.urdf_stale.show_visual
    assert "(last feasible design)" not in app.status.derived.content
    assert "last feasible" not in app.controls.t_mx_abs.content


def test_map_marks_an_infeasible_current_design_where_it_is(app: App) -> None:
    _set(app, "delta_1", 0.845)
    _set(app, "z_d", 0.30)
    data = app.feasibility.handle.data
    assert np.all(np.isnan(np.asarray(data[3])))  # no feasible current marker
    bad = np.asarray(data[4])
    assert np.count_nonzero(np.isfinite(bad)) == 1 and np.nanmax(bad) == pytest.approx(0.30)
    x = np.asarray(data[0])[np.isfinite(bad)]
    assert x[0] == pytest.approx(app.controls.sliders["z0"].value)
    assert "infeasible" in app.feasibility.note.content and "Joint limits" in app.feasibility.note.content


def test_map_honours_the_robot_s_reach_at_x0_and_says_when_it_is_from_a_previous_delta_1(app: App) -> None:
    # At x0 = 3 cm the robot reaches CoM heights up to 0.4347 m, below the map's top row (0.436 m, the reach at
    # x = 0), where the planner alone accepts five pairs: the map must show them infeasible.
    assert app.files.load_design("x0.json", json.dumps({"x0": 0.03}).encode())
    assert app.wait_idle()
    assert app.view is not None and app.view.params.x0 == 0.03
    z_min, z_max = app.robot.reachable_com_z(com_x=0.03)
    z = app.feasibility.z0
    heights = [float(v) for v in z]
    planner = feasibility_grid(app.view.params.replace(derive="T_f"), heights, heights)  # no reach
    reachable = (z >= z_min) & (z <= z_max)
    assert (planner & ~(reachable[:, None] & reachable[None, :])).sum() == 5
    np.testing.assert_array_equal(app.feasibility.feasible, planner & reachable[:, None] & reachable[None, :])
    app.feasibility.mark_current((0.4, 0.36), feasible=True, delta_1=0.9)
    assert "previous δ₁" in app.feasibility.note.content


def test_all_warnings_are_listed_and_the_status_shows_the_first_two(app: App) -> None:
    z0 = app.controls.get_params().z0
    _set(app, "z0", 0.40)  # the hips and knees beyond their speed limits: a list of limit violations
    assert app.view is not None
    warnings = app.view.warnings
    assert len(warnings) > 2
    assert app.status.all_warnings.content == "\n".join(f"{k + 1}. {w}" for k, w in enumerate(warnings))
    content = app.status.status.content
    assert content.startswith("**Status: Feasible with warnings**")
    assert f"- {warnings[0]}" in content and f"- {warnings[1]}" in content and warnings[2] not in content
    assert f"… and {len(warnings) - 2} more warning(s): open *All warnings* below" in content
    _set(app, "z0", z0)
    assert app.status.all_warnings.content == (
        "No warnings." if not app.view.warnings else "\n".join(f"{k + 1}. {w}" for k, w in enumerate(app.view.warnings))
    )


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
    assert len(app.plots.springs.handle.series) == 3 and len(app.plots.energy.handle.series) == 3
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
