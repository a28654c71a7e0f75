"""The six sliders' specifications (range, step, label with its unit, tooltip), without the GUI library.

Read by the controls that draw them, and by what searches the sliders' values without drawing anything: the
fixes of ``hop-designer check --fixes`` (:mod:`app.hints`) and the design's validation.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SliderSpec", "slider_specs"]


@dataclass(frozen=True)
class SliderSpec:
    """One parameter slider.

    Attributes:
        key: The :class:`HopParams` field.
        label: Label with its unit, as the browser shows it.
        low: Smallest value, in the unit of the label.
        high: Largest value.
        step: Slider step.
        hint: Tooltip.
    """

    key: str
    label: str
    low: float
    high: float
    step: float
    hint: str


def slider_specs(z_range: tuple[float, float]) -> tuple[SliderSpec, ...]:
    """Return the six slider specifications, the heights limited to ``z_range`` = (z_min, z_max) [m]."""
    z_lo, z_hi = round(z_range[0], 3), round(z_range[1], 3)
    return (
        SliderSpec(
            "z0", "z₀ [m]", z_lo, z_hi, 0.001, "CoM height at touch-down and lift-off (robot's reachable range)"
        ),
        SliderSpec("z_d", "z_d [m]", z_lo, z_hi, 0.001, "Lowest CoM height in support"),
        SliderSpec("v_m", "v_m [m/s]", 0.0, 0.30, 0.001, "Average forward CoM speed over a support phase"),
        SliderSpec("t_mx", "t_mx [×T_s]", 0.05, 0.95, 0.01, "Instant of minimum forward speed, fraction of T_s"),
        SliderSpec("T_f", "T_f [s]", 0.005, 0.40, 0.001, "Flight time"),
        SliderSpec("delta_1", "δ₁ [Hz]", 0.30, 3.00, 0.001, "Base resonance frequency"),
    )
