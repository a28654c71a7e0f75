"""A worker thread with a single "latest request" slot: a drag never queues stale recomputations.

Each :meth:`LatestWorker.submit` replaces the pending request, so however fast the slider events
arrive the worker computes only the newest one when it is free. After a *preview* request the
worker waits ``settle_s`` (or the request's own settle time) for a newer one; if none comes (the slider was
released, or the value was committed) it runs the same request again as *final* (full rate).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

__all__ = ["LatestWorker", "Request"]

T = TypeVar("T")


@dataclass(frozen=True)
class Request(Generic[T]):
    """One unit of work.

    Attributes:
        payload: What to compute.
        serial: Increasing number of the request (0-based).
        final: Whether to compute at full rate now (else a preview followed by a final after settling).
        submitted: ``time.perf_counter()`` at submission [s].
        settle_s: Quiet time after this preview before its final pass [s]; None: the worker's.
    """

    payload: T
    serial: int
    final: bool
    submitted: float
    settle_s: float | None = None


class LatestWorker(Generic[T]):
    """Run ``handle(request)`` in a background thread for the latest submitted request only.

    Args:
        handle: Called in the worker thread with each request to compute; exceptions are passed to
            ``on_error`` and the worker carries on.
        on_error: Called with an unexpected exception from ``handle``.
        settle_s: Quiet time after a preview before the final computation [s].
        name: Thread name.
    """

    def __init__(
        self,
        handle: Callable[[Request[T]], None],
        on_error: Callable[[BaseException], None],
        settle_s: float = 0.25,
        name: str = "hop-designer-worker",
    ) -> None:
        self._handle = handle
        self._on_error = on_error
        self._settle_s = settle_s
        self._cond = threading.Condition()
        self._pending: Request[T] | None = None
        self._serial = 0
        self._done_serial = -1
        self._busy = False
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, payload: T, final: bool = False, settle_s: float | None = None) -> int:
        """Replace the pending request with ``payload``; return its serial number.

        Args:
            payload: What to compute.
            final: Compute at full rate at once (no preview).
            settle_s: Quiet time after the preview before the final pass [s]; None: the worker's.
        """
        with self._cond:
            serial = self._serial
            self._serial += 1
            self._pending = Request(payload, serial, final, time.perf_counter(), settle_s)
            self._cond.notify_all()
            return serial

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every submitted request (and its final pass) is done; return False on timeout [s]."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._pending is not None or self._busy:
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return False
                self._cond.wait(remaining)
            return True

    def wait_serial(self, serial: int, timeout: float = 10.0) -> bool:
        """Block until the request ``serial`` (or a newer one) has been handled; False on timeout [s]."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._done_serial < serial:
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return False
                self._cond.wait(remaining)
            return True

    @property
    def pending(self) -> bool:
        """Whether a request waits (a newer change than the one being computed)."""
        with self._cond:
            return self._pending is not None

    @property
    def cancelled(self) -> bool:
        """Whether the computation running should give up: a newer change waits, or the worker is stopping."""
        with self._cond:
            return self._pending is not None or self._stopped

    @property
    def alive(self) -> bool:
        """Whether the thread still runs."""
        return self._thread.is_alive()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the thread and join it (waits for a running computation) [s]."""
        with self._cond:
            self._stopped = True
            self._pending = None
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _take(self, timeout: float | None) -> Request[T] | None:
        with self._cond:
            if self._pending is None and not self._stopped:
                self._cond.wait(timeout)
            request, self._pending = self._pending, None
            self._busy = request is not None
            return None if self._stopped else request

    def _finish(self, serial: int) -> None:
        with self._cond:
            self._done_serial = max(self._done_serial, serial)
            self._busy = False
            self._cond.notify_all()

    def _run_one(self, request: Request[T]) -> None:
        try:
            self._handle(request)
        except Exception as error:  # an unexpected bug must not kill the worker
            self._on_error(error)

    def _run(self) -> None:
        while True:
            request = self._take(None)
            if request is None:
                if self._stopped:
                    return
                continue
            self._run_one(request)
            if not request.final:
                # Keep "busy" while settling so that wait_idle waits for the final pass too.
                settle = self._settle_s if request.settle_s is None else request.settle_s
                with self._cond:
                    self._busy = True
                    if self._pending is None and not self._stopped and settle > 0.0:
                        self._cond.wait(settle)
                    newer = self._pending is not None or self._stopped
                if not newer:
                    final = Request(request.payload, request.serial, True, time.perf_counter())
                    self._run_one(final)
            self._finish(request.serial)
            if self._stopped:
                return
