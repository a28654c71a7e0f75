# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of the controls a user reaches for after the sliders: the hops slider, playback
looping and stopping at the end. (A chirp log uploaded through the GUI's button: test_browser_app.py, since viser
takes uploads only from a client.)
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest

from app.server import App


def _until(condition: Callable[[], bool], timeout: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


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
    playback.seek(playback.duration - 0.2)
    playback.play.value = True
    assert _until(lambda: playback.t < 1.0)  # wrapped past the end to the start
    assert playback.playing
    assert _until(lambda: playback.t > 0.3)  # and goes on from there
    playback.play.value = True
    assert not playback.playing and playback.play.label == "Play"


def test_playback_stops_at_the_end_when_loop_is_off_and_play_starts_again_from_zero(app: App) -> None:
    playback = app.playback
    playback.loop.value = False
    playback.speed.value = 2.0
    playback.seek(playback.duration - 0.2)
    playback.play.value = True
    assert playback.playing and playback.play.label == "Pause"
    assert _until(lambda: not playback.playing and playback.play.label == "Play")
    assert playback.t == playback.duration
    assert playback.time.value == pytest.approx(round(playback.duration, 2))
    assert f"of {playback.duration:.2f} s" in playback.phase.content and "rest" in playback.phase.content
    time.sleep(0.2)
    assert playback.t == playback.duration  # stays at the end
    playback.play.value = True  # from the end, play starts over
    assert _until(lambda: 0.0 < playback.t < 1.0)
    playback.play.value = True
    assert not playback.playing
