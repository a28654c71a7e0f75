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
        self._last = time.perf_counter()  # when the time was last moved on [s, perf_counter]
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
        """Start or pause the animation (paused, the time is where the wall clock had it: a frame may be late)."""
        with self._lock:
            now = time.perf_counter()
            if self.playing and not playing:
                self._advance(now)
            if playing and self.t >= self.duration - 1e-9 and not self.loop.value:
                self.t = 0.0
            if playing and not self.playing:
                self._last = now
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

    def _draw(self, t: float) -> bool:
        """Draw a frame from the thread; False when the server is stopping (a frame that fails otherwise is skipped)."""
        try:
            self._show(t)
        except Exception:  # a frame that fails to draw (server stopping) must not kill the thread
            return not self._stopped
        return True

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

    def _advance(self, now: float) -> None:
        """Move the time on to the wall clock's ``now`` [s, perf_counter] (call with the lock held)."""
        self.t += (now - self._last) * float(self.speed.value)
        self._last = now
        if self.t >= self.duration:
            if self.loop.value:
                self.t = 0.0
            else:
                self.t = self.duration
                self.playing = False

    def _run(self) -> None:
        next_frame = time.perf_counter()
        drawn: float | None = None
        while not self._stopped:
            if not self.playing:
                with self._lock:
                    t_now = self.t
                if drawn is not None and t_now != drawn and not self._draw(t_now):  # paused between two frames
                    return
                drawn = None
                self._wake.wait(0.5)
                self._wake.clear()
                next_frame = time.perf_counter()
                continue
            with self._lock:  # the clock is the wall's: a frame drawn late skips ahead instead of slowing the motion
                self._advance(time.perf_counter())
                t_now, ended = self.t, not self.playing
            if not self._draw(t_now):
                return
            drawn = t_now
            if ended:
                self.set_playing(False)
            next_frame += self._dt
            delay = next_frame - time.perf_counter()
            if delay > 0:
                self._wake.wait(delay)
                self._wake.clear()
            else:
                next_frame = time.perf_counter()
