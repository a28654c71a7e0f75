"""What the user has typed but not yet committed: one draft per control, and the pause that commits it.

viser 1.1 sends a slider's value to the server on every keystroke in its number box (the text parsed as a
number: "0", "0.9", "0.95" for "0.95"; an empty or partial text such as "-" or "1e" is not sent), and the
browser clamps an out-of-range text to the slider's range when the box loses focus (sending the bound).
So a value that arrives is a *draft*: it is applied (committed) on Enter (the form's submit), after a pause
in typing (:func:`pause_s`), never in between; an out-of-range or otherwise invalid draft is never
applied and never overwritten by the server while the box has focus. The browser's clamp is not a value
anybody typed: it is never applied, and the box is given the applied value back (:attr:`Draft.reset_box`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["COMMIT_AFTER_S", "GRACE_S", "LATE_S", "WHOLE_FACTOR", "Debouncer", "Draft", "judge", "pause_s"]

#: Pause in typing after which a valid draft is applied [s]. People type a key every 0.1-0.3 s, but the browser
#: sends only keys that change the parsed number ("0.30" of "0.305" is one 0.3), so a few keys can pass unseen.
COMMIT_AFTER_S = 1.0
#: How many times COMMIT_AFTER_S a whole number in a box that takes fractions waits [-] (:func:`pause_s`).
WHOLE_FACTOR = 3.0

#: A wake-up this long past a pause's end means the process stalled (CPU or GIL) [s]: messages that arrived
#: meanwhile may still wait in the event loop, so the pause is extended by :data:`GRACE_S` once.
LATE_S = 0.1

#: Extension of a pause that ended during a stall [s].
GRACE_S = 0.3


def pause_s(value: float, fractional: bool, base_s: float = COMMIT_AFTER_S) -> float:
    """Return the pause [s] after which draft ``value`` is applied.

    A whole number in a box that takes fractions waits :data:`WHOLE_FACTOR` × ``base_s``: its next keys, "."
    and the zeros after it ("0", "0.", "0.0", "0.00" of "0.002"), do not change the parsed number, so the
    browser sends none of them, and a person at 0.3 s a key spends 1.2 s between the "0" and the "2" (a busy
    page delivers the "2" later still: at twice, 2 s, a loaded machine applied the 0 first).

    Args:
        value: The draft's number.
        fractional: Whether the box takes fractions (False for the number of hops).
        base_s: The pause after any other number [s].
    """
    return WHOLE_FACTOR * base_s if fractional and float(value).is_integer() else base_s


@dataclass(frozen=True)
class Draft:
    """One value received for one control and not applied yet.

    Attributes:
        key: The control ("z0", ..., "hops").
        value: The number the browser sent (its box's text).
        serial: Increasing number of the draft (a newer draft of the same control replaces it).
        problem: Why it cannot be applied ("" when valid): out of range, derived.
        low: The control's smallest value.
        high: The control's largest value.
        reset_box: The browser clamped the out-of-range ``value`` to a bound as the box lost focus: that bound
            is not applied either, and the box is to show the applied value again.
    """

    key: str
    value: float
    serial: int
    problem: str = ""
    low: float = float("-inf")
    high: float = float("inf")
    reset_box: bool = False

    @property
    def derived(self) -> bool:
        """Whether the draft was typed into the derived parameter's box (a shown value, not an input)."""
        return self.problem.startswith("is derived")

    @property
    def valid(self) -> bool:
        """Whether the draft may be applied."""
        return not self.problem


def judge(key: str, value: float, low: float, high: float, serial: int, derived: bool, previous: Draft | None) -> Draft:
    """Return the draft of ``value`` for control ``key`` of range [``low``, ``high``].

    Args:
        key: The control.
        value: What the browser sent.
        low: Smallest value of the control.
        high: Largest value.
        serial: Serial number of this draft.
        derived: Whether ``key`` is the derived parameter (shown, not set).
        previous: The control's pending draft, if any: a bound arriving right after an out-of-range
            draft beyond that bound is the browser's clamp when the box lost focus, not a typed value (the
            draft stays the typed one, with :attr:`Draft.reset_box`).
    """
    if derived:
        why = "is derived (computed from the others): choose another parameter under Derived to set it"
        return Draft(key, value, serial, why, low, high)
    outside = f"is outside [{low:g}, {high:g}]"
    if not low <= value <= high:
        return Draft(key, value, serial, outside, low, high)
    if previous is not None and ((value == high and previous.value > high) or (value == low and previous.value < low)):
        # the browser's clamp: what the person typed stays the draft, out of range, never applied
        return Draft(key, previous.value, serial, outside, low, high, reset_box=True)
    return Draft(key, value, serial, "", low, high)


class Debouncer:
    """One thread that calls ``fire(key)`` once ``delay_s`` has passed since the last :meth:`poke` of ``key``.

    Args:
        fire: Called from the thread with the key whose pause is over.
        on_error: Called with an exception ``fire`` raised (the thread carries on).
        delay_s: The pause [s].
        name: Thread name.
    """

    def __init__(
        self,
        fire: Callable[[str], None],
        on_error: Callable[[BaseException], None],
        delay_s: float = COMMIT_AFTER_S,
        name: str = "hop-designer-commit",
    ) -> None:
        self._fire = fire
        self._on_error = on_error
        self.delay_s = delay_s
        self._cond = threading.Condition()
        self._deadlines: dict[str, float] = {}
        self._graced: set[str] = set()  # keys whose pause was extended after a stall
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def poke(self, key: str, delay_s: float | None = None) -> None:
        """(Re)start the pause of ``key``, of ``delay_s`` [s] (the debouncer's ``delay_s`` by default)."""
        with self._cond:
            self._deadlines[key] = time.monotonic() + (self.delay_s if delay_s is None else delay_s)
            self._graced.discard(key)
            self._cond.notify_all()

    def cancel(self, key: str | None = None) -> None:
        """Forget the pause of ``key`` (of every key when None)."""
        with self._cond:
            if key is None:
                self._deadlines.clear()
                self._graced.clear()
            else:
                self._deadlines.pop(key, None)
                self._graced.discard(key)

    @property
    def waiting(self) -> bool:
        """Whether a pause is running."""
        with self._cond:
            return bool(self._deadlines)

    @property
    def alive(self) -> bool:
        """Whether the thread runs."""
        return self._thread.is_alive()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop and join the thread [s]."""
        with self._cond:
            self._stopped = True
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _due(self) -> tuple[list[str], float | None]:
        now = time.monotonic()
        due = []
        for key, deadline in list(self._deadlines.items()):
            if deadline > now:
                continue
            if now - deadline > LATE_S and key not in self._graced:  # woke late: let queued messages in first
                self._deadlines[key] = now + GRACE_S
                self._graced.add(key)
                continue
            del self._deadlines[key]
            self._graced.discard(key)
            due.append(key)
        rest = [deadline - now for deadline in self._deadlines.values()]
        return due, (min(rest) if rest else None)

    def _run(self) -> None:
        while True:
            with self._cond:
                if self._stopped:
                    return
                due, wait = self._due()
                if not due:
                    self._cond.wait(wait)
                    continue
            for key in due:
                try:
                    self._fire(key)
                except Exception as error:  # a failing commit must not end the thread: the app reports it
                    self._on_error(error)
