"""The pause that applies a typed value: how long it is, and that a stalled process does not cut it short; the
sliders' bounds widened for a value beyond their range."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

import app.drafts
from app.controls import widened
from app.drafts import COMMIT_AFTER_S, GRACE_S, LATE_S, Debouncer, pause_s


class Fired:
    """The keys a debouncer fired, with the time [s, monotonic] of each."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, float]] = []
        self.event = threading.Event()

    def __call__(self, key: str) -> None:
        self.calls.append((key, time.monotonic()))
        self.event.set()


def _raise(error: BaseException) -> None:
    raise error


@pytest.mark.parametrize(
    ("value", "fractional", "expected"),
    [(0.0, True, 3 * COMMIT_AFTER_S), (1.0, True, 3 * COMMIT_AFTER_S), (0.002, True, COMMIT_AFTER_S),
     (0.3, True, COMMIT_AFTER_S), (2.0, False, COMMIT_AFTER_S)],
)  # fmt: skip
def test_a_whole_number_waits_three_times_as_long_in_a_box_that_takes_fractions(
    value: float, fractional: bool, expected: float
) -> None:
    assert pause_s(value, fractional) == expected


@contextmanager
def _debouncer(delay_s: float) -> Iterator[tuple[Debouncer, Fired]]:
    """A running debouncer of pause ``delay_s`` [s] and what it fired; stopped after."""
    fired = Fired()
    debouncer = Debouncer(fired, _raise, delay_s=delay_s)
    try:
        yield debouncer, fired
    finally:
        debouncer.stop()


def _stall(debouncer: Debouncer, seconds: float) -> None:
    """The process stalls: the debouncer's thread cannot wake for ``seconds`` [s]."""
    with debouncer._cond:
        time.sleep(seconds)


def test_a_pause_fires_once_after_its_delay() -> None:
    with _debouncer(0.5) as (debouncer, fired):
        debouncer.poke("v_m")
        time.sleep(0.05)
        second = time.monotonic()
        debouncer.poke("v_m")  # a newer key restarts the pause (the first one's end would be 0.45 s from here)
        assert fired.event.wait(3.0)
        time.sleep(0.3)
        assert [key for key, _ in fired.calls] == ["v_m"]
        assert fired.calls[0][1] - second >= 0.5 - 0.01


def test_a_pause_that_ends_during_a_stall_lets_the_queued_key_in_first(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(app.drafts, "GRACE_S", 1.0)  # a busy machine's test thread has a second to look
    with _debouncer(0.2) as (debouncer, fired):
        debouncer.poke("v_m")
        _stall(debouncer, 0.2 + LATE_S + 0.3)  # past the pause's end
        time.sleep(0.05)  # the key that arrived meanwhile is handled a moment after the thread woke
        assert not fired.calls, "fired at a stall's end, before the queued key"
        second = time.monotonic()
        debouncer.poke("v_m")
        assert fired.event.wait(2.0)
        assert len(fired.calls) == 1 and fired.calls[0][1] - second >= 0.2 - 0.01


def test_a_stalled_pause_is_extended_once_and_then_fires() -> None:
    with _debouncer(0.1) as (debouncer, fired):
        debouncer.poke("z_d")
        _stall(debouncer, 0.1 + LATE_S + 0.2)
        woke = time.monotonic()
        assert fired.event.wait(2.0)
        assert [key for key, _ in fired.calls] == ["z_d"]
        assert GRACE_S - 0.05 <= fired.calls[0][1] - woke <= GRACE_S + 0.5


@pytest.mark.parametrize(
    ("value", "step", "up", "bound"),
    [
        (0.420143, 0.001, True, 0.43),
        (0.40001, 0.001, True, 0.41),
        (0.43, 0.001, True, 0.43),
        (0.0041, 0.001, False, 0.0),
        (-0.0213, 0.001, False, -0.03),
        (0.96, 0.01, True, 1.0),
    ],
)
def test_a_slider_widened_for_a_value_beyond_its_range_ends_on_a_short_round_bound(
    value: float, step: float, up: bool, bound: float
) -> None:
    """A derived T_f of 0.420143 s once set the slider's max to itself, and the label printed all six digits."""
    widened_to = widened(value, step, up)
    assert widened_to == bound and (widened_to >= value if up else widened_to <= value)
