"""One change of one parameter that makes a design feasible, as the status panel and ``check --fixes`` offer it."""

from __future__ import annotations

from dataclasses import dataclass

from app.symbols import SYMBOLS, UNITS

__all__ = ["Fix"]


@dataclass(frozen=True)
class Fix:
    """One change that makes the design feasible (confirmed by computing it).

    Attributes:
        key: The control ("z_d", "delta_1", ...).
        value: Its new value, on the slider's step lattice.
        current: Its value now.
        digits: Decimals to show (the slider's step).
        within_limits: Whether the design it gives keeps every joint and spring limit; when False it only
            plans (no candidate of that parameter did both), and the text says so.
    """

    key: str
    value: float
    current: float
    digits: int = 3
    within_limits: bool = True

    @property
    def text(self) -> str:
        """E.g. "raise z_d to 0.349 m", "raise z_d to 0.349 m (plans; exceeds limits)"."""
        verb = "raise" if self.value > self.current else "lower"
        unit = UNITS.get(self.key, "")
        text = f"{verb} {SYMBOLS.get(self.key, self.key)} to {self.value:.{self.digits}f} {unit}".strip()
        return text if self.within_limits else f"{text} (plans; exceeds limits)"
