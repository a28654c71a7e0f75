"""Numbers read from a ``robot.toml``: whether one is a finite float, and a short form of any value for a message."""

from __future__ import annotations

import math

__all__ = ["finite", "short"]


def finite(value: float) -> bool:
    """Whether a TOML number is a finite float (an integer too large for a float is not)."""
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def short(value: object) -> str:
    """``repr(value)``, cut to its first 60 characters (and its length) beyond 80."""
    text = repr(value)
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"
