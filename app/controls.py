"""The design controls: six sliders with number boxes, derived parameter, hops and presets; typed values as drafts.

A component class behind :meth:`Controls.get_params`, as in pyroki's weight tuner.
"""

from __future__ import annotations

import html
import math
import threading
from collections.abc import Callable, Mapping
from typing import Any

import viser

from app._quiet import Quiet, set_value
from app.drafts import COMMIT_AFTER_S, Debouncer, Draft, judge, pause_s
from app.specs import slider_specs
from app.symbols import SYMBOLS, UNITS
from core import DERIVABLE, Derived, HopParams

__all__ = ["SLIDER_KEYS", "Controls", "input_html", "input_text"]

#: The paper's six parameters, in the order the sliders appear.
SLIDER_KEYS: tuple[str, ...] = ("z0", "z_d", "v_m", "t_mx", "T_f", "delta_1")


_DERIVE_LABELS: dict[str, str] = {"T_f": "T_f (flight time)", "z_d": "z_d (lowest CoM)", "delta_1": "δ₁ (resonance)"}
_L_Y_LABELS: dict[str, str] = {"upright": "upright trunk (designed)", "given": "given (none: 0, the paper)"}


def widened(value: float, step: float, up: bool) -> float:
    """A slider bound just beyond ``value`` that reads short: a multiple of ten steps (0.43, not 0.420143)."""
    unit = 10.0 * step
    n = math.ceil(value / unit - 1e-9) if up else math.floor(value / unit + 1e-9)
    return round(n * unit, max(0, 1 - math.floor(math.log10(unit))))


class Controls:
    """The folder of design controls.

    What the user types is a draft (:mod:`app.drafts`): it is applied on Enter or after a pause in typing
    when it is valid, and an invalid one (out of range, derived) is shown as typed, marked in the input
    line under the sliders with its range, and never applied nor overwritten. A value set from Python
    (``handle.value = x``, as scripts and the headless tests do) is applied at once, with the same checks.
    Programmatic changes (presets, loading a file, showing a derived value) do not fire the change
    callbacks and drop every pending draft; an applied change fires them once with the key that changed.

    :meth:`get_params` returns the applied values only. For the derived parameter that is its *given*
    value (the preset's, the loaded file's, or the user's last applied one while it was not derived);
    its slider shows the computed value. So the design read back equals the one that was set (byte for
    byte the command line's export), and switching the derived parameter restores the given value of
    the slider that becomes editable.

    Args:
        gui: Where to add the controls (``server.gui``).
        base: The robot's parameters (mass, sole) every preset is applied on.
        presets: Preset name → parameter overrides, in dropdown order.
        initial: Name of the preset to start with.
        z_range: Reachable CoM heights (z_min, z_max) [m] for the z₀ and z_d sliders.
        commit_after_s: Pause in typing after which a valid draft is applied [s]; three times that after a
            whole number (:func:`app.drafts.pause_s`).
        on_error: Called with an unexpected exception of a commit (from the commit thread).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        base: HopParams,
        presets: Mapping[str, Mapping[str, Any]],
        initial: str,
        z_range: tuple[float, float],
        commit_after_s: float = COMMIT_AFTER_S,
        on_error: Callable[[BaseException], None] | None = None,
    ) -> None:
        self._base = base
        self._presets: dict[str, Mapping[str, Any]] = dict(presets)
        self._callbacks: list[Callable[[str], None]] = []
        self._draft_callbacks: list[Callable[[], None]] = []
        self._quiet = Quiet()
        self._lock = threading.RLock()
        self._drafts: dict[str, Draft] = {}
        self._draft_serial = 0
        self._shown: dict[str, float] = {}  # what each slider shows (the computed value for the derived one)
        self._notice = ""  # why the last committed text was not applied, until the next text
        self._params = HopParams.from_dict(self._presets[initial], base=base)
        self._given: dict[str, float] = {key: float(getattr(self._params, key)) for key in SLIDER_KEYS}
        self._hops = int(self._params.hops)
        self.specs = {spec.key: spec for spec in slider_specs(z_range)}
        self.commit_after_s = commit_after_s
        p = self._params
        with gui.add_folder("Design"):
            self.preset = gui.add_dropdown("Preset", tuple(self._presets), initial_value=initial)
            self.reset = gui.add_button("Reset to preset", hint="Apply the selected preset's values again")
            self.derive = gui.add_dropdown(
                "Derived", tuple(_DERIVE_LABELS[k] for k in DERIVABLE), initial_value=_DERIVE_LABELS[p.derive]
            )
            # A form without a header: Enter in any of its boxes submits it (commits what was typed).
            self.form = gui.add_form(None)
            with self.form:
                self.sliders: dict[str, viser.GuiSliderHandle[float]] = {}
                for spec in self.specs.values():
                    value = float(getattr(p, spec.key))
                    self.sliders[spec.key] = gui.add_slider(
                        spec.label,
                        min=spec.low if value >= spec.low else widened(value, spec.step, up=False),
                        max=spec.high if value <= spec.high else widened(value, spec.step, up=True),
                        step=spec.step,
                        initial_value=value,
                        hint=spec.hint,
                    )
                self.hops = gui.add_slider("Hops", min=1, max=10, step=1, initial_value=p.hops)
            self.input_line = gui.add_html(input_html(()))
            self._t_mx_text, self._t_mx_stale = "t_mx = – s after touch-down", False
            self.t_mx_abs = gui.add_html(_two_lines(self._t_mx_text))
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
        self.form.on_submit(self._on_submit)
        self.derive.on_update(self._on_derive)
        self.L_y_mode.on_update(lambda _: None if self._is_quiet() else self._fire("L_y_mode"))
        self.preset.on_update(self._on_preset)
        self.reset.on_click(self._on_preset)
        self._debouncer = Debouncer(self._commit_after_pause, on_error or _raise, commit_after_s)

    # ----------------------------------------------------------------------------------- reading

    def get_params(self) -> HopParams:
        """Return the applied design (drafts not yet applied are not part of it).

        Raises:
            InvalidParameter: When a value is out of the planner's range (e.g. t_mx = 1).
        """
        with self._lock:
            values: dict[str, Any] = dict(self._given)
            values["hops"] = self._hops
            values["derive"] = self.derive_key
            values["L_y_mode"] = {label: key for key, label in _L_Y_LABELS.items()}[self.L_y_mode.value]
            return self._params.replace(**values)

    def given(self, key: str) -> float:
        """The applied value of slider ``key`` (for the derived parameter, the given one, not the computed one)."""
        return self._given[key]

    @property
    def drafts(self) -> tuple[Draft, ...]:
        """The values typed and not applied (yet), in the sliders' order."""
        with self._lock:
            return tuple(self._drafts[key] for key in (*SLIDER_KEYS, "hops") if key in self._drafts)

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
        """Call ``callback(key)`` after each applied user change of a control ("preset" for a preset)."""
        self._callbacks.append(callback)

    def on_drafts(self, callback: Callable[[], None]) -> None:
        """Call ``callback()`` whenever the pending drafts change (see :attr:`drafts`)."""
        self._draft_callbacks.append(callback)

    def set_params(self, params: HopParams) -> None:
        """Show ``params`` in every control and drop every pending draft, without firing the change callbacks."""
        with self._lock, self.quiet():
            self._debouncer.cancel()
            self._drafts.clear()
            self._notice = ""
            self._params = params
            self._given = {key: float(getattr(params, key)) for key in SLIDER_KEYS}
            self._hops = int(params.hops)
            set_value(self.derive, _DERIVE_LABELS[params.derive])
            set_value(self.L_y_mode, _L_Y_LABELS[params.L_y_mode])
            self._apply_disabled()
            for key, handle in self.sliders.items():
                self._set_slider(handle, float(getattr(params, key)))
            set_value(self.hops, params.hops)
        self._drafts_changed()

    def commit(self, enter: bool = True) -> None:
        """Apply every valid pending draft now (as Enter does); invalid ones stay as typed."""
        self._commit_keys([d.key for d in self.drafts], enter=enter)

    def commit_typed(self) -> None:
        """Enter in the form: judge what every box holds now, then apply the valid drafts (:meth:`commit`).

        viser sets a control's value as its message arrives but runs the value callbacks in a thread pool,
        so the value typed right before Enter may not be a draft yet when Enter is handled; it is judged here.
        """
        with self._lock:
            for key in (*SLIDER_KEYS, "hops"):
                value = float(self._handle(key).value)
                pending = self._drafts.get(key)
                if (pending.value if pending is not None else self._applied(key)) != value:
                    self._drafts[key] = self._judge(key, value)
        self.commit(enter=True)

    def show_derived(self, derived: Derived) -> None:
        """Put the computed value into the disabled slider and show t_mx in seconds.

        A design computed before the derived quantity was switched leaves the sliders alone: its value would
        land in the slider that is given now (the worker draws while a callback switches).
        """
        with self._lock, self.quiet():
            if derived.derive != self.derive_key:
                return
            self._set_slider(self.sliders[derived.derive], float(getattr(derived, derived.derive)))
            self._t_mx_text = f"t_mx = {derived.t_mx_abs:.3f} s after touch-down (T_s = {derived.T_s:.3f} s)"
            self._t_mx_stale = False  # the design just computed
            self.t_mx_abs.content = _two_lines(self.t_mx_text)

    def mark_stale(self, stale: bool) -> None:
        """Tag the t_mx / T_s line as the last feasible design's (or drop the tag)."""
        self._t_mx_stale = stale
        self.t_mx_abs.content = _two_lines(self.t_mx_text)

    @property
    def t_mx_text(self) -> str:
        """The t_mx / T_s line's text, tagged "(last feasible design)" while the design is infeasible."""
        return self._t_mx_text + (" (last feasible design)" if self._t_mx_stale else "")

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

    @property
    def alive(self) -> bool:
        """Whether the commit thread runs."""
        return self._debouncer.alive

    def stop(self) -> None:
        """Stop and join the commit thread."""
        self._debouncer.stop()

    # ----------------------------------------------------------------------------------- internals

    def quiet(self) -> Quiet:
        """Context in which control changes made by this thread do not fire the callbacks."""
        return self._quiet

    def _is_quiet(self) -> bool:
        return self._quiet.active

    def _handle(self, key: str) -> viser.GuiSliderHandle[Any]:
        return self.hops if key == "hops" else self.sliders[key]

    def _range(self, key: str) -> tuple[float, float]:
        if key == "hops":
            return float(self.hops.min), float(self.hops.max)
        spec = self.specs[key]
        return spec.low, spec.high

    def _set_slider(self, handle: viser.GuiSliderHandle[float], value: float) -> None:
        """Show ``value`` on the slider: its range is the control's, widened just enough to hold the value.

        A value outside the range (a derived one, a preset's beyond the robot's reach) widens it; the next value
        inside gives the control its own range back.
        """
        key = next(k for k, other in self.sliders.items() if other is handle)
        self._shown[key] = value
        spec = self.specs[key]
        high = spec.high if value <= spec.high else widened(value, handle.step, up=True)
        low = spec.low if value >= spec.low else widened(value, handle.step, up=False)
        if (handle.min, handle.max) != (low, high):
            handle.min, handle.max = low, high
        set_value(handle, value)

    def _apply_disabled(self) -> None:
        derived = self.derive_key
        self._derive_shown = derived
        for key, handle in self.sliders.items():
            handle.disabled = key == derived

    def _fire(self, key: str) -> None:
        for callback in self._callbacks:
            callback(key)

    def _drafts_changed(self) -> None:
        drafts = self.drafts
        if drafts:
            self._notice = ""
        self.input_line.content = input_html(drafts, self._given, self._hops, self._notice)
        for callback in self._draft_callbacks:
            callback()

    def _applied(self, key: str) -> float:
        """What control ``key`` holds applied: its given value, the computed one for the derived parameter."""
        if key == "hops":
            return float(self._hops)
        if key == self.derive_key:
            return float(self._shown.get(key, self._given[key]))
        return self._given[key]

    def _judge(self, key: str, value: float) -> Draft:
        """The draft of ``value`` typed into control ``key`` (call with the lock held)."""
        low, high = self._range(key)
        self._draft_serial += 1
        derived = key == self.derive_key
        return judge(key, value, low, high, self._draft_serial, derived=derived, previous=self._drafts.get(key))

    def _make_listener(self, key: str) -> Callable[[viser.GuiEvent[Any]], None]:
        def listener(event: viser.GuiEvent[Any]) -> None:
            if self._is_quiet():
                return
            with self._lock:
                value = float(self._handle(key).value)
                if event.client is not None and key not in self._drafts and value == self._applied(key):
                    return  # the box holds the applied value (Enter applied it before this callback ran)
                draft = self._judge(key, value)
                self._drafts[key] = draft
                if draft.reset_box:  # the box left, clamped by the browser: it shows the applied value again
                    self._echo(key, self._applied(key))
                if (draft.valid or draft.derived) and event.client is not None:
                    self._debouncer.poke(key, pause_s(value, key != "hops", self._debouncer.delay_s))
                else:
                    self._debouncer.cancel(key)
            if event.client is None:  # set from Python: applied at once when valid
                self._commit_keys([key], enter=True)
            else:
                self._drafts_changed()

        return listener

    def _on_submit(self, _: viser.GuiEvent[Any]) -> None:
        self.commit(enter=True)

    def _commit_after_pause(self, key: str) -> None:
        self._commit_keys([key], enter=False)

    def _commit_keys(self, keys: list[str], enter: bool) -> None:
        """Apply the valid drafts of ``keys`` (those that wait for Enter only when ``enter``)."""
        changed: list[str] = []
        with self._lock:
            for key in keys:
                draft = self._drafts.get(key)
                if draft is not None and draft.derived:
                    # The derived slider's box shows a computed value, it is not an input: once the text
                    # is committed, the box shows that value again and the line says why.
                    del self._drafts[key]
                    self._echo(key, float(self._shown.get(key, self._given[key])))
                    self._notice = input_text(draft, self._given, self._hops)
                    continue
                if draft is None or not draft.valid:
                    continue
                del self._drafts[key]
                self._debouncer.cancel(key)
                if key == "hops":
                    before, self._hops = float(self._hops), round(draft.value)
                else:
                    before, self._given[key] = self._given[key], draft.value
                if enter:  # after a pause the page may hold keys not sent yet: nothing is written to the box
                    self._echo(key, draft.value)
                if draft.value != before:
                    changed.append(key)
        self._drafts_changed()
        if changed:
            self._fire(changed[-1])

    def _echo(self, key: str, value: float) -> None:
        """Send the applied value to the browser again, so that its box shows what was applied.

        viser's browser side sends at most one message per 50 ms and keeps only the newest: a value typed
        right before Enter or a click can be replaced by that message and never arrive. Setting the handle
        to another value and back makes the server send the applied value, whatever the box holds.
        """
        handle = self._handle(key)
        high = self._range(key)[1]
        nudge = 1.0 if key == "hops" else 1e-9
        other = value + nudge if value + nudge <= max(high, float(handle.max)) else value - nudge
        with self.quiet():
            set_value(handle, int(other) if key == "hops" else other)
            set_value(handle, int(value) if key == "hops" else value)

    def _on_derive(self, _: viser.GuiEvent[Any]) -> None:
        if self._is_quiet():
            return
        with self._lock:
            editable = self._derive_shown  # derived until now: show its given value again
            self._notice = ""
            self._apply_disabled()
            for key in (editable, self.derive_key):  # the slider that is set anew, the one now derived
                self._drafts.pop(key, None)
                self._debouncer.cancel(key)
            with self.quiet():
                self._set_slider(self.sliders[editable], self._given[editable])
        self._drafts_changed()
        self._fire("derive")

    def _on_preset(self, _: viser.GuiEvent[Any]) -> None:
        if self._is_quiet():
            return
        self._fire("preset")


def _raise(error: BaseException) -> None:
    raise error


def input_text(draft: Draft, given: Mapping[str, float] | None = None, hops: int | None = None) -> str:
    """What the input line says of ``draft``: "✗ …" for a value that is not applied, "✎ …" for one pending."""
    label, unit = SYMBOLS.get(draft.key, draft.key), UNITS.get(draft.key, "")
    typed = f"{label} = {draft.value:g} {unit}".strip()
    now = str(hops) if draft.key == "hops" else (f"{given[draft.key]:g} {unit}".strip() if given else "")
    again = "; its box shows it again" if draft.reset_box else ""
    stays = f" ({label} stays {now}{again})" if now and not draft.derived else ""
    if not draft.valid:
        problem = draft.problem + (f" {unit}" if "outside" in draft.problem and unit else "")
        return f"✗ {typed} {problem}: not applied{stays}"
    return f"✎ {typed}: applies on Enter or after a pause"


def _two_lines(text: str) -> str:
    """``text`` in a box two lines high: the controls below it do not move when it wraps or shortens."""
    return (
        '<div style="height:2.6em;overflow:hidden;font-size:0.85em;line-height:1.3em;padding:0 0.6em">'
        f"{html.escape(text)}</div>"
    )


def input_html(
    drafts: tuple[Draft, ...], given: Mapping[str, float] | None = None, hops: int | None = None, notice: str = ""
) -> str:
    """The line under the sliders: the values typed and not applied, the invalid ones in red with their range.

    Always two lines high, so that the panel below does not move when it changes.
    """
    lines = [(input_text(d, given, hops), not d.valid) for d in drafts]
    if not lines and notice:
        lines.append((notice, True))
    if not lines:
        lines.append(("A typed value applies on Enter or after a pause in typing.", False))
    body = "<br>".join(
        f'<span style="color:{"#c92a2a" if bad else "inherit"};opacity:{1.0 if bad or drafts else 0.6}">'
        f"{html.escape(text)}</span>"
        for text, bad in lines
    )
    title = html.escape(" | ".join(text for text, _ in lines), quote=True)
    return (
        '<div class="hop-input-line" style="height:2.6em;overflow:hidden;font-size:0.8em;line-height:1.3em;'
        f'padding:0 0.6em" title="{title}">{body}</div>'
    )
