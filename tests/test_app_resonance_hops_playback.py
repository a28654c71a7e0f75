# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of the controls a user reaches for after the sliders: "Use model δ₁", the hops slider, playback
looping and stopping at the end. (A chirp log uploaded through the GUI's button: test_browser_app.py, since viser
takes uploads only from a client.)
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest
from shared import wait_until

from app.server import App
from core.resonance.model import resonance_frequencies


def test_use_model_delta_1_puts_the_model_s_value_at_the_current_z0_into_the_slider(app: App) -> None:
    app.controls.sliders["delta_1"].value = 0.9  # away from the model's value
    assert app.wait_idle()
    params = app.controls.get_params()
    assert params.delta_1 == 0.9 and params.derive != "delta_1"
    model = resonance_frequencies(app.robot, z0=params.z0, com_x=params.stance_x)  # independent of the app
    assert app.files.model.content == (
        f"Model δ₁ = {model.delta1:.3f} Hz, δ₂ = {model.delta2:.3f} Hz (feet clamped, z₀ = {params.z0:.3f} m)"
    )
    assert abs(model.delta1 - params.delta_1) > 0.05  # the click must change something to be seen
    app.files.use_model.value = True  # the button's click
    assert app.wait_idle()
    expected = params.replace(delta_1=round(model.delta1, 4))
    assert app.controls.sliders["delta_1"].value == pytest.approx(expected.delta_1, abs=1e-12)
    assert app.controls.get_params() == expected  # only δ₁ changed
    assert app.view is not None and app.view.params.delta_1 == pytest.approx(expected.delta_1, abs=1e-12)


def test_use_model_delta_1_right_after_a_typed_z0_is_the_model_s_at_that_z0(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Clicked before the new z₀'s design is computed (its model not yet shown): the δ₁ put in is the new z₀'s."""
    import app.server as server_module
    from app.compute import compute_view

    held = threading.Event()

    def waiting(*args: Any, **kwargs: Any) -> Any:
        held.wait(30.0)
        return compute_view(*args, **kwargs)

    shown = app.files.model_delta1
    monkeypatch.setattr(server_module, "compute_view", waiting)
    app.controls.sliders["z0"].value = 0.36  # from 0.38: applied, its design waits
    try:
        app.files.use_model.value = True  # the button's click, the model beside it still z₀ = 0.38 m's
    finally:
        held.set()
    assert app.wait_idle()
    params = app.controls.get_params()
    model = resonance_frequencies(app.robot, z0=0.36, com_x=params.stance_x)
    assert shown is not None and abs(model.delta1 - shown) > 1e-3  # the click must tell the two apart
    assert params.z0 == 0.36 and params.delta_1 == pytest.approx(round(model.delta1, 4), abs=1e-12)


def test_use_model_delta_1_while_delta_1_is_derived_makes_t_f_derived(app: App) -> None:
    app.controls.derive.value = "δ₁ (resonance)"
    assert app.wait_idle() and app.controls.derive_key == "delta_1"
    before = app.controls.get_params()
    model = resonance_frequencies(app.robot, z0=before.z0, com_x=before.stance_x)
    app.files.use_model.value = True
    assert app.wait_idle()
    params = app.controls.get_params()
    assert params.derive == "T_f" and app.controls.derive_key == "T_f"
    assert app.controls.derive.value == "T_f (flight time)"
    assert params.delta_1 == pytest.approx(round(model.delta1, 4), abs=1e-12)
    assert app.files.model_delta1 == pytest.approx(model.delta1, rel=1e-12)
    assert (params.z0, params.z_d) == (before.z0, before.z_d)  # the heights stay; T_f now follows from them


@pytest.mark.parametrize("hops", [1, 5])
def test_the_hops_slider_changes_the_number_of_flights(app: App, hops: int) -> None:
    before = app.view
    assert before is not None and before.params.hops == 3
    app.controls.hops.value = hops
    assert app.wait_idle()
    view = app.view
    assert view is not None and view is not before and view.params.hops == hops
    assert sum(p.kind == "flight" for p in view.plan.phases) == hops
    assert np.asarray(app.scene.footprints.points).shape == (4 * 2 * (hops + 1), 2, 3)
    assert app.status.derived is not None
    assert f"| X_zmp hop {hops} |" in app.status.derived.content
    assert f"| X_zmp hop {hops + 1} |" not in app.status.derived.content
    assert app.playback.duration == pytest.approx(view.duration)
    assert (view.duration > before.duration) == (hops > 3)


def test_playback_loops_back_to_the_start_when_loop_is_on(app: App) -> None:
    playback = app.playback
    assert playback.loop.value  # on by default
    playback.speed.value = 2.0
    playback.seek(playback.duration - 1.0)  # 0.5 s of wall time to the end: a busy machine still sees it play
    playback.play.value = True
    assert wait_until(lambda: playback.t < 1.0)  # wrapped past the end to the start
    assert playback.playing
    assert wait_until(lambda: playback.t > 0.3)  # and goes on from there
    playback.play.value = True
    assert not playback.playing and playback.play.label == "Play"


def test_playback_stops_at_the_end_when_loop_is_off_and_play_starts_again_from_zero(app: App) -> None:
    playback = app.playback
    playback.loop.value = False
    playback.speed.value = 2.0
    playback.seek(playback.duration - 1.0)  # 0.5 s of wall time to the end: a busy machine still sees it play
    playback.play.value = True
    assert playback.playing and playback.play.label == "Pause"
    assert wait_until(lambda: not playback.playing and playback.play.label == "Play")
    assert playback.t == playback.duration
    assert playback.time.value == pytest.approx(round(playback.duration, 2))
    assert f"of {playback.duration:.2f} s" in playback.phase.content and "rest" in playback.phase.content
    time.sleep(0.2)
    assert playback.t == playback.duration  # stays at the end
    playback.speed.value = 0.1  # slowly: the pause below comes long before the end
    playback.play.value = True  # from the end, play starts over
    assert wait_until(lambda: 0.0 < playback.t < playback.duration)  # from 0, before the end (its t stays there)
    playback.play.value = True
    assert not playback.playing
