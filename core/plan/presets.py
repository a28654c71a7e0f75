"""Named parameter sets: the paper's experiment, a feasible default, and the non-resonant comparison."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from core.plan.params import HopParams
from robot.errors import InvalidParameter

__all__ = ["PRESETS", "preset"]

_PAPER: dict[str, Any] = {"z0": 0.36, "x0": 0.005, "z_d": 0.30, "v_m": 0.08, "T_f": 0.15, "delta_1": 0.845, "hops": 2}

#: Preset name → parameter overrides on top of :class:`HopParams`' defaults.
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # As published (§IV): infeasible under eq. (10), since g/ω² = 0.348 m > z_d at δ₁ = 0.845 Hz.
        "paper": MappingProxyType(_PAPER),
        # A feasible hop at the identified δ₁ = 0.845 Hz: the app opens with it.
        "default": MappingProxyType({}),
        # The paper's comparison: the same design at 1.25 δ₁ (§IV, Fig. 8).
        "non-resonant": MappingProxyType({**_PAPER, "delta_1": 1.25 * 0.845}),
    }
)


def preset(name: str, extra: Mapping[str, Mapping[str, Any]] | None = None) -> HopParams:
    """Return the parameters of a named preset.

    Args:
        name: A key of :data:`PRESETS` or of ``extra``.
        extra: More presets (e.g. a robot's own), taking precedence.

    Raises:
        InvalidParameter: On an unknown name; the message lists the valid ones.
    """
    table: dict[str, Mapping[str, Any]] = {**PRESETS, **(extra or {})}
    if name not in table:
        raise InvalidParameter(f"unknown preset {name!r}; valid presets: {', '.join(table)}")
    return HopParams.from_dict(table[name])
