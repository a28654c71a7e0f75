"""Named parameter sets: the paper's experiment (literal and at the model's δ₁), a default, the non-resonant comparison.

The default robot's model δ₁ (``hop-designer resonance``): 1.1205 Hz at the paper's posture (z0 0.36 m, x0 0.005 m),
1.0396 Hz at the default's z0 = 0.38 m with the CoM at the paper's x0 (1.0402 Hz over the sole's centre).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from core.plan.params import HopParams
from robot.errors import InvalidParameter

__all__ = ["PRESETS", "preset"]

_PAPER: dict[str, Any] = {"z0": 0.36, "x0": 0.005, "z_d": 0.30, "v_m": 0.08, "T_f": 0.15, "delta_1": 0.845, "hops": 2}
#: The paper's experiment (§IV: 3 hops) at the default robot's model δ₁ at its posture, T_f derived.
_PAPER_MODEL: dict[str, Any] = {**_PAPER, "delta_1": 1.1205, "hops": 3}

#: Preset name → parameter overrides on top of :class:`HopParams`' defaults.
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # As published (§IV): infeasible under eq. (10), since g/ω² = 0.348 m > z_d at δ₁ = 0.845 Hz.
        "paper": MappingProxyType(_PAPER),
        # A forward hop at the default robot's model δ₁ (1.0396 Hz at z0 = 0.38 m, x 0.005 m) with a visible flight
        # (T_f = 0.122 s derived, 12 mm apex): the app opens with it.
        # x0 derived: hop 1's ZMP where every later hop's is (a robot's [hop_preset] keeps it).
        "default": MappingProxyType({"z0": 0.38, "z_d": 0.349, "v_m": 0.05, "delta_1": 1.0396, "x0": None}),
        # The paper's experiment at the model's δ₁ = 1.1205 Hz (its posture), T_f derived. zmp_x is left to the
        # pipeline: with the later hops' ZMP at the sole's centre the trunk pitches 5.5° in support, and
        # core.pipeline.design_hop places it 20.4 mm ahead (4.5°).
        "paper-model": MappingProxyType(_PAPER_MODEL),
        # The paper's comparison: the same design at 1.25 δ₁ (§IV, Fig. 8), of the model's δ₁.
        "non-resonant": MappingProxyType({**_PAPER_MODEL, "delta_1": 1.25 * 1.1205}),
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
