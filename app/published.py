"""The record of what the app has drawn: one :class:`Published` per computation, and waiting for one."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

__all__ = ["Published", "PublishedLog"]


@dataclass(frozen=True)
class Published:
    """A computation the app has drawn.

    Attributes:
        serial: The worker request's number.
        final: Full rate (True) or drag preview.
        feasible: Whether the design planned (else the last feasible one stays, stale).
        submitted: ``time.perf_counter()`` when the change was submitted [s].
        done: ``time.perf_counter()`` when the scene, plots and status were sent [s].
    """

    serial: int
    final: bool
    feasible: bool
    submitted: float
    done: float

    @property
    def latency(self) -> float:
        """Submission to sent [s]."""
        return self.done - self.submitted


class PublishedLog:
    """The last ``keep`` records, appended by the worker and awaited by tests and the benchmark.

    Args:
        keep: How many records to keep.
    """

    def __init__(self, keep: int = 1000) -> None:
        self._keep = keep
        self._cond = threading.Condition()
        self._records: list[Published] = []

    def __len__(self) -> int:
        with self._cond:
            return len(self._records)

    def add(self, record: Published) -> None:
        """Append ``record`` and wake the waiters."""
        with self._cond:
            self._records.append(record)
            del self._records[: -self._keep]
            self._cond.notify_all()

    def wait(self, serial: int, final: bool = False, timeout: float = 10.0) -> Published | None:
        """Block until request ``serial`` or a newer one (final if asked) is drawn; None on timeout [s]."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for record in reversed(self._records):
                    if record.serial >= serial and (record.final or not final):
                        return record
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return None
                self._cond.wait(remaining)
