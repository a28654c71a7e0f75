"""Playback of the motion: play/pause, a time slider to scrub, speed 0.1×–2×, loop, the current phase; the view.

One thread per app (not per browser tab) advances the time at the wall clock's pace times the speed and calls
``on_frame(t)`` up to ``fps`` times a second (a frame drawn late skips ahead: 1× stays real time on a busy
machine); it is stopped and joined by :meth:`Playback.stop`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import viser

from app._quiet import Quiet, set_value

__all__ = ["Playback"]


class Playback:
    """The playback controls and their thread.

    Args:
        gui: Where to add the controls.
        on_frame: Called with the playback time [s] to draw a frame (from the playback thread, or from
            the thread that scrubs).
        fps: Frames per second of the animation [Hz].
        views: Names of the camera views, one button each.
        on_view: Called with the name of the view a user picks.
        on_see_through: Called with the see-through checkbox's new value.
        see_through: Whether the robot starts translucent.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        on_frame: Callable[[float], None],
        fps: float = 30.0,
        views: tuple[str, ...] = (),
        on_view: Callable[[str], None] | None = None,
        on_see_through: Callable[[bool], None] | None = None,
        see_through: bool = True,
    ) -> None:
        self._on_frame = on_frame
        self._dt = 1.0 / fps
        self._lock = threading.Lock()
        self._quiet = Quiet()
        self._wake = threading.Event()
        self._stopped = False
        self.playing = False
        self.duration = 1.0
        self.t = 0.0
        with gui.add_folder("Playback"):
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.time = gui.add_slider("Time [s]", min=0.0, max=self.duration, step=0.01, initial_value=0.0)
            self.speed = gui.add_slider("Speed [×]", min=0.1, max=2.0, step=0.1, initial_value=1.0)
            self.loop = gui.add_checkbox("Loop", initial_value=True)
            self.phase = gui.add_markdown("Phase: rest")
            self.view = gui.add_button_group("Camera", views) if views else None
            self.see_through = gui.add_checkbox(
                "See-through robot",
                initial_value=see_through,
                hint="Translucent robot: the CoM path, the ZMP and the footprints under it stay visible",
            )
        if self.view is not None and on_view is not None:
            self.view.on_click(lambda event: on_view(str(event.target.value)))
        if on_see_through is not None:
            self.see_through.on_update(lambda _: on_see_through(bool(self.see_through.value)))
        self.play.on_click(self._on_play)
        self.time.on_update(self._on_scrub)
        self._thread = threading.Thread(target=self._run, name="hop-designer-playback", daemon=True)
        self._thread.start()

    # --------------------------------------------------------------------------------- control

    def set_duration(self, duration: float) -> None:
        """Set the motion's length [s]; the time is clipped to it."""
        with self._lock:
            self.duration = max(float(duration), 1e-3)
            self.t = min(self.t, self.duration)
        with self._quietly():
            self.time.max = round(self.duration, 2) if self.duration >= 0.01 else 0.01
            set_value(self.time, min(round(self.t, 2), self.time.max))

    def set_playing(self, playing: bool) -> None:
        """Start or pause the animation."""
        with self._lock:
            if playing and self.t >= self.duration - 1e-9 and not self.loop.value:
                self.t = 0.0
            self.playing = playing
        self.play.label = "Pause" if playing else "Play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY
        self._wake.set()

    def seek(self, t: float) -> None:
        """Jump to time ``t`` [s] and draw it."""
        with self._lock:
            self.t = min(max(float(t), 0.0), self.duration)
            t_now = self.t
        self._show(t_now)

    @property
    def alive(self) -> bool:
        """Whether the playback thread runs."""
        return self._thread.is_alive()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop and join the playback thread [s]."""
        self._stopped = True
        self._wake.set()
        self._thread.join(timeout)

    # --------------------------------------------------------------------------------- internals

    def _quietly(self) -> Quiet:
        return self._quiet

    def _show(self, t: float) -> None:
        with self._quietly():
            set_value(self.time, round(t, 2))
        self._on_frame(t)

    def _on_play(self, _: viser.GuiEvent[Any]) -> None:
        self.set_playing(not self.playing)

    def _on_scrub(self, _: viser.GuiEvent[Any]) -> None:
        if self._quiet.active:
            return
        self.seek(float(self.time.value))

    def _run(self) -> None:
        next_frame = last = time.perf_counter()
        while not self._stopped:
            if not self.playing:
                self._wake.wait(0.5)
                self._wake.clear()
                next_frame = last = time.perf_counter()
                continue
            now = time.perf_counter()
            with self._lock:  # the clock is the wall's: a frame drawn late skips ahead instead of slowing the motion
                self.t += (now - last) * float(self.speed.value)
                last = now
                if self.t >= self.duration:
                    if self.loop.value:
                        self.t = 0.0
                    else:
                        self.t = self.duration
                        self.playing = False
                t_now, ended = self.t, not self.playing
            try:
                self._show(t_now)
            except Exception:  # a frame that fails to draw (server stopping) must not kill the thread
                if self._stopped:
                    return
            if ended:
                self.set_playing(False)
            next_frame += self._dt
            delay = next_frame - time.perf_counter()
            if delay > 0:
                self._wake.wait(delay)
                self._wake.clear()
            else:
                next_frame = time.perf_counter()
