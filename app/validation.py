"""Checks of a design against what the GUI can show and the robot can do, before anything changes."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from app.controls import SliderSpec
from app.symbols import SYMBOLS, UNITS
from core import HopDesignerError, HopParams, InvalidParameter

__all__ = ["check_design"]

#: The GUI's symbols of the fields (its own messages use z₀, δ₁).


def check_design(params: HopParams, robot: Any, specs: Mapping[str, SliderSpec], hops_range: tuple[int, int]) -> None:
    """Refuse a design the GUI cannot show or the robot cannot reach.

    Args:
        params: The design (already validated by :class:`HopParams`).
        robot: The robot (``robot.load``): z₀ and z_d must be reachable CoM heights at the design's x0.
        specs: The sliders' specifications (key → range); every slider value must lie in its range.
        hops_range: The hops slider's range (lowest, highest).

    Raises:
        InvalidParameter: Naming the field, its value and the bound it breaks.
    """
    for key, spec in specs.items():
        value = float(getattr(params, key))
        if not spec.low <= value <= spec.high:
            unit = UNITS.get(key, "")
            raise InvalidParameter(
                f"{SYMBOLS.get(key, key)} = {value:g} {unit} is outside the slider's range [{spec.low:g}, {spec.high:g}] {unit}"
            )
    low, high = hops_range
    if not low <= params.hops <= high:
        raise InvalidParameter(f"hops = {params.hops} is outside the slider's range [{low}, {high}]")
    try:
        z_min, z_max = (float(z) for z in robot.reachable_com_z(com_x=params.x0))
    except HopDesignerError as error:
        raise InvalidParameter(f"x0 = {params.x0:g} m: no reachable CoM height there ({error})") from None
    for key in ("z0", "z_d"):
        if key == params.derive:
            continue
        value = float(getattr(params, key))
        if not z_min <= value <= z_max:
            raise InvalidParameter(
                f"{SYMBOLS.get(key, key)} = {value:g} m is outside the robot's reachable CoM heights "
                f"[{z_min:.3f}, {z_max:.3f}] m at x0 = {params.x0:g} m"
            )
