# mypy: disable-error-code="misc"
"""The simulated robot in the web app (headless, a real ViserServer): status line, second robot, plots, replay."""

from __future__ import annotations

import base64

import numpy as np
import zstandard

from app.server import App
from app.simulated import MOTOR_LABELS
from core.dynamics import simulate_design


def test_each_full_design_is_simulated_and_summarised(app: App) -> None:
    sim = app.simulation
    assert sim.wait_idle(30.0)
    view = app.view
    assert view is not None and sim.view is view and sim.result is not None
    # The same simulation as the library's, for the shown design.
    expected = simulate_design(view.design, app.robot).summary
    assert sim.result.summary == expected
    assert sim.line.content == expected.line() and sim.line.content.startswith("simulated: ")
    assert sim.robot3d is not None and not sim.robot3d.frame.visible  # off until asked for
    plots = sim.plots
    assert plots is not None
    simulated_grf = np.asarray(plots.grf.ys[-1])  # the GRF chart's last series
    assert np.all(np.isfinite(simulated_grf)) and np.max(simulated_grf) > app.robot.total_mass * 9.81
    sim.toggle.value = True  # the checkbox shows and hides the simulated robot
    assert sim.robot3d.frame.visible
    sim.toggle.value = False
    assert not sim.robot3d.frame.visible


def test_the_motor_references_chosen_are_what_the_servos_play_and_the_line_says_so(app: App) -> None:
    sim = app.simulation
    assert sim.wait_idle(30.0) and sim.result is not None and sim.kind == "link"
    link = sim.result
    sim.motor.value = MOTOR_LABELS["spring-aware"]  # the shown design, simulated again
    assert sim.wait_idle(30.0) and sim.result is not None and sim.result is not link
    view = app.view
    assert view is not None and sim.view is view
    expected = simulate_design(view.design, app.robot, "spring-aware").summary
    assert sim.result.summary == expected and expected != link.summary  # the servos played θ_m = q + τ/K
    assert sim.line.content == expected.line() and expected.line().startswith("simulated (spring-aware motors): ")
    app.controls.sliders["z_d"].value = round(float(app.controls.sliders["z_d"].value) + 0.004, 4)
    assert app.wait_idle() and sim.wait_idle(30.0)  # a new design keeps the choice
    assert sim.result is not None and sim.line.content.startswith("simulated (spring-aware motors): ")
    sim.motor.value = MOTOR_LABELS["link"]
    assert sim.wait_idle(30.0) and sim.result is not None
    assert app.view is not None and sim.line.content == simulate_design(app.view.design, app.robot).summary.line()


def test_a_drag_preview_clears_the_simulation_of_the_previous_design(app: App) -> None:
    sim = app.simulation
    assert sim.wait_idle(30.0)
    before = sim.result
    app.controls.sliders["z_d"].value = round(float(app.controls.sliders["z_d"].value) + 0.004, 4)
    assert app.wait_idle() and sim.wait_idle(30.0)
    assert sim.result is not None and sim.result is not before and sim.view is app.view
    assert app.view is not None and sim.result.t.shape == app.view.refs.t.shape


def test_an_infeasible_change_hides_the_simulated_robot(app: App) -> None:
    sim = app.simulation
    assert sim.wait_idle(30.0) and sim.robot3d is not None
    sim.toggle.value = True
    assert sim.robot3d.frame.visible
    app.controls.sliders["delta_1"].value = 0.5  # g/ω² = 0.99 m: above any z_d, infeasible
    assert app.wait_shown()  # the fixes are not read
    assert app.status.state.level == "infeasible"
    assert sim.result is None and not sim.robot3d.frame.visible
    assert sim.line.content == "simulated: – (infeasible design)"
    assert sim.plots is not None and np.all(np.isnan(sim.plots.grf.ys[-1]))  # no simulated series of another design


def _scene_payload(html: bytes) -> bytes:
    """The replay's recorded scene messages: the page's base64 data, after its 8-byte size, zstd-decompressed."""
    start = html.index(b'__VISER_EMBED_DATA__="') + len(b'__VISER_EMBED_DATA__="')
    data = base64.b64decode(html[start : html.index(b'"', start)])
    return zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=int.from_bytes(data[:8], "little"))


def test_the_files_tab_replay_has_the_simulated_robot_when_it_is_shown(app: App) -> None:
    sim = app.simulation
    assert sim.wait_idle(30.0)
    sim.toggle.value = True
    assert app.files.download_replay(None)
    name, content = app.files.downloads[-1]
    assert name == "hop_replay.html" and b"/simulated" in _scene_payload(content)
