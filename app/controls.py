"""The design controls: six sliders with number boxes, derived parameter, hops and presets.

A component class behind :meth:`Controls.get_params`, as in pyroki's weight tuner.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import viser

from app._quiet import Quiet, set_value
from app.symbols import SYMBOLS, UNITS
from core import DERIVABLE, Derived, HopParams

__all__ = ["SLIDER_KEYS", "Controls", "SliderSpec", "slider_specs"]

#: The paper's six parameters, in the order the sliders appear.
SLIDER_KEYS: tuple[str, ...] = ("z0", "z_d", "v_m", "t_mx", "T_f", "delta_1")


_DERIVE_LABELS: dict[str, str] = {"T_f": "T_f (flight time)", "z_d": "z_d (lowest CoM)", "delta_1": "δ₁ (resonance)"}
_L_Y_LABELS: dict[str, str] = {"upright": "upright trunk (designed)", "given": "given (none: 0, the paper)"}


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


class Controls:
    """The folder of design controls.

    Programmatic changes (presets, loading a file, showing a derived value) do not fire the change
    callbacks; a user's change fires them once with the key that changed.

    The derived parameter's slider shows the computed value, but :meth:`get_params` returns that
    parameter's *given* value: the preset's or loaded file's, or the user's last setting of the slider
    while it was not derived. So the design read back equals the one that was set (byte for byte the
    command line's export), and switching the derived parameter restores the given value of the
    slider that becomes editable.

    Args:
        gui: Where to add the controls (``server.gui``).
        base: The robot's parameters (mass, sole) every preset is applied on.
        presets: Preset name → parameter overrides, in dropdown order.
        initial: Name of the preset to start with.
        z_range: Reachable CoM heights (z_min, z_max) [m] for the z₀ and z_d sliders.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        base: HopParams,
        presets: Mapping[str, Mapping[str, Any]],
        initial: str,
        z_range: tuple[float, float],
    ) -> None:
        self._base = base
        self._presets: dict[str, Mapping[str, Any]] = dict(presets)
        self._callbacks: list[Callable[[str], None]] = []
        self._reject_callbacks: list[Callable[[str], None]] = []
        self._shown: dict[str, float] = {}
        self._quiet = Quiet()
        self._params = HopParams.from_dict(self._presets[initial], base=base)
        self._given: dict[str, float] = {key: float(getattr(self._params, key)) for key in SLIDER_KEYS}
        self.specs = {spec.key: spec for spec in slider_specs(z_range)}
        p = self._params
        with gui.add_folder("Design"):
            self.preset = gui.add_dropdown("Preset", tuple(self._presets), initial_value=initial)
            self.reset = gui.add_button("Reset to preset", hint="Apply the selected preset's values again")
            self.derive = gui.add_dropdown(
                "Derived", tuple(_DERIVE_LABELS[k] for k in DERIVABLE), initial_value=_DERIVE_LABELS[p.derive]
            )
            self.sliders: dict[str, viser.GuiSliderHandle[float]] = {}
            for spec in self.specs.values():
                value = float(getattr(p, spec.key))
                self.sliders[spec.key] = gui.add_slider(
                    spec.label,
                    min=min(spec.low, value),
                    max=max(spec.high, value),
                    step=spec.step,
                    initial_value=value,
                    hint=spec.hint,
                )
                self._shown[spec.key] = value
            self.t_mx_abs = gui.add_markdown("t_mx = – s after touch-down")
            self.hops = gui.add_slider("Hops", min=1, max=10, step=1, initial_value=p.hops)
            self._shown["hops"] = float(p.hops)
            self.L_y_mode = gui.add_dropdown(
                "L_y", tuple(_L_Y_LABELS.values()), initial_value=_L_Y_LABELS[p.L_y_mode],
                hint="upright: L_y designed to hold the trunk (default); given: the design's L_y knots, none = 0 "
                "(the paper's literal choice)",
            )  # fmt: skip
        self._derive_shown: str = p.derive
        self._apply_disabled()
        for key, handle in self.sliders.items():
            handle.on_update(self._make_listener(key))
        self.hops.on_update(self._make_listener("hops"))
        self.derive.on_update(self._on_derive)
        self.L_y_mode.on_update(lambda _: None if self._is_quiet() else self._fire("L_y_mode"))
        self.preset.on_update(self._on_preset)
        self.reset.on_click(self._on_preset)

    # ----------------------------------------------------------------------------------- reading

    def get_params(self) -> HopParams:
        """Return the design the controls show.

        Raises:
            InvalidParameter: When a value is out of the planner's range (e.g. t_mx = 1).
        """
        derive = self.derive_key
        values: dict[str, Any] = {key: float(handle.value) for key, handle in self.sliders.items()}
        values[derive] = self._given[derive]  # the slider shows the computed value, not the given one
        values["hops"] = int(self.hops.value)
        values["derive"] = derive
        values["L_y_mode"] = {label: key for key, label in _L_Y_LABELS.items()}[self.L_y_mode.value]
        return self._params.replace(**values)

    def given(self, key: str) -> float:
        """The given value of slider ``key`` (for the derived parameter, not the computed value it shows)."""
        return self._given[key]

    @property
    def derive_key(self) -> str:
        """The derived parameter's key ("T_f", "z_d" or "delta_1")."""
        return {label: key for key, label in _DERIVE_LABELS.items()}[self.derive.value]

    @property
    def preset_names(self) -> tuple[str, ...]:
        """The dropdown's presets."""
        return tuple(self._presets)

    # ----------------------------------------------------------------------------------- writing

    def on_change(self, callback: Callable[[str], None]) -> None:
        """Call ``callback(key)`` after each user change of a control ("preset" for a preset)."""
        self._callbacks.append(callback)

    def on_reject(self, callback: Callable[[str], None]) -> None:
        """Call ``callback(message)`` when a typed value is refused (derived slider, out of range) and reverted."""
        self._reject_callbacks.append(callback)

    def set_params(self, params: HopParams) -> None:
        """Show ``params`` in every control, without firing the change callbacks."""
        with self.quiet():
            self._params = params
            self._given = {key: float(getattr(params, key)) for key in SLIDER_KEYS}
            for key, handle in self.sliders.items():
                self._set_slider(handle, float(getattr(params, key)))
            set_value(self.hops, params.hops)
            self._shown["hops"] = float(params.hops)
            set_value(self.derive, _DERIVE_LABELS[params.derive])
            set_value(self.L_y_mode, _L_Y_LABELS[params.L_y_mode])
            self._apply_disabled()

    def show_derived(self, derived: Derived) -> None:
        """Put the computed value into the disabled slider and show t_mx in seconds."""
        with self.quiet():
            self._set_slider(self.sliders[derived.derive], float(getattr(derived, derived.derive)))
            self.t_mx_abs.content = f"t_mx = {derived.t_mx_abs:.3f} s after touch-down (T_s = {derived.T_s:.3f} s)"

    def mark_stale(self, stale: bool) -> None:
        """Tag the t_mx / T_s line as the last feasible design's (or drop the tag)."""
        tag = " (last feasible design)"
        text = self.t_mx_abs.content.removesuffix(tag)
        self.t_mx_abs.content = text + tag if stale else text

    def add_preset(self, name: str, values: Mapping[str, Any]) -> None:
        """Add (or replace) a user preset in the dropdown."""
        self._presets[name] = dict(values)
        with self.quiet():
            self.preset.options = tuple(self._presets)

    def select_preset(self, name: str) -> None:
        """Show preset ``name`` in the dropdown without applying it."""
        with self.quiet():
            set_value(self.preset, name)

    def preset_params(self, name: str) -> HopParams:
        """Return the parameters of preset ``name`` on the robot's base.

        Raises:
            InvalidParameter: For a preset with bad values.
        """
        return HopParams.from_dict(self._presets[name], base=self._base)

    # ----------------------------------------------------------------------------------- internals

    def quiet(self) -> Quiet:
        """Context in which control changes made by this thread do not fire the callbacks."""
        return self._quiet

    def _is_quiet(self) -> bool:
        return self._quiet.active

    def _set_slider(self, handle: viser.GuiSliderHandle[float], value: float) -> None:
        if value > handle.max:
            handle.max = value
        if value < handle.min:
            handle.min = value
        set_value(handle, value)
        for key, other in self.sliders.items():
            if other is handle:
                self._shown[key] = value

    def _apply_disabled(self) -> None:
        derived = self.derive_key
        self._derive_shown = derived
        for key, handle in self.sliders.items():
            handle.disabled = key == derived

    def _fire(self, key: str) -> None:
        for callback in self._callbacks:
            callback(key)

    def _revert(self, key: str, message: str) -> None:
        """Show the last accepted value of control ``key`` again and say why the typed one was not applied."""
        handle = self.hops if key == "hops" else self.sliders[key]
        with self.quiet():
            set_value(handle, int(self._shown[key]) if key == "hops" else self._shown[key])
        for callback in self._reject_callbacks:
            callback(message)

    def _make_listener(self, key: str) -> Callable[[viser.GuiEvent[Any]], None]:
        def listener(_: viser.GuiEvent[Any]) -> None:
            if self._is_quiet():
                return
            handle = self.hops if key == "hops" else self.sliders[key]
            value = float(handle.value)
            label = SYMBOLS.get(key, key)
            if key == self.derive_key:
                self._revert(
                    key,
                    f"{label} is derived (computed from the others): the typed {value:g} was not applied; "
                    "choose another parameter under Derived to set it",
                )
                return
            low, high = float(handle.min), float(handle.max)
            if not low <= value <= high:
                unit = UNITS.get(key, "")
                self._revert(
                    key, f"{label} = {value:g} {unit} is outside [{low:g}, {high:g}] {unit} and was not applied"
                )
                return
            self._shown[key] = value
            if key in self._given and key != self.derive_key:
                self._given[key] = float(self.sliders[key].value)
            self._fire(key)

        return listener

    def _on_derive(self, _: viser.GuiEvent[Any]) -> None:
        if self._is_quiet():
            return
        editable = self._derive_shown  # derived until now: show its given value again
        self._apply_disabled()
        with self.quiet():
            self._set_slider(self.sliders[editable], self._given[editable])
        self._fire("derive")

    def _on_preset(self, _: viser.GuiEvent[Any]) -> None:
        if self._is_quiet():
            return
        self._fire("preset")
