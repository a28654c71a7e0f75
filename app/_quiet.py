"""A per-thread "quiet" flag (GUI values set by the app itself do not fire the user callbacks), and assignment."""

from __future__ import annotations

import threading
from typing import Any

__all__ = ["Quiet", "set_value"]


class Quiet:
    """Counts nested ``with quiet:`` blocks per thread; :attr:`active` tells a callback to ignore the change."""

    def __init__(self) -> None:
        self._local = threading.local()

    @property
    def active(self) -> bool:
        """Whether the calling thread is inside a quiet block."""
        return getattr(self._local, "depth", 0) > 0

    def __enter__(self) -> None:
        self._local.depth = getattr(self._local, "depth", 0) + 1

    def __exit__(self, *_: object) -> None:
        self._local.depth -= 1


def set_value(handle: Any, value: Any) -> None:
    """Assign a GUI handle's ``value`` (viser declares the setter apart from the getter, which mypy reads as read-only)."""
    handle.value = value
