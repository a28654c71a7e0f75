"""The status panel: one line first (verdict, the binding reason, the fix as buttons), the detail collapsed.

The verdict is one of three: *feasible* (perhaps with warnings that are not limits), *exceeds limits*
(the motion plans, but a joint or spring limit breaks; the violations as ratios of their limits, worst
first, in amber) and *infeasible* (the planner or the references refuse it). The panel keeps its height
whatever it says: the first line is a box of fixed height, the first fix button is always there (disabled
when there is nothing to fix), the second shows only for a second fix, an empty box of its height in its
place otherwise, and the detail is a collapsed folder below.
"""

from __future__ import annotations

import html
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import viser

from app.compute import DesignView
from app.fix import Fix
from app.symbols import SYMBOLS

__all__ = [
    "AMBER",
    "LimitRatio",
    "Status",
    "StatusState",
    "fmt",
    "limit_ratios",
    "plain_reason",
    "split_warnings",
]

#: The colour of a broken limit (and of the verdict "exceeds limits").
AMBER = "#b35c00"
_COLORS = {"feasible": "#2b8a3e", "warnings": "#2b8a3e", "limits": AMBER, "infeasible": "#c92a2a"}
_FIX_SLOTS = 2
#: An empty box as high as a viser button (its box: 0.5em below a 2em button of the "sm" font size).
_BUTTON_SPACE = (
    '<div class="hop-fix-space" style="padding-bottom:0.5em"><div style="height:2em;'
    'font-size:var(--mantine-font-size-sm)"></div></div>'
)


def fmt(value: float | None, unit: str = "", digits: int = 3) -> str:
    """Format a number with its unit; a missing or non-finite value shows as "–" (never NaN)."""
    if value is None or not math.isfinite(value):
        return "–"
    text = f"{value:.{digits}f}"
    if text.startswith("-") and float(text) == 0.0:  # -0.0004 rounds to "-0.000": no negative zero shown
        text = text[1:]
    return f"{text} {unit}".strip()


@dataclass(frozen=True)
class LimitRatio:
    """One broken limit, as a ratio of the limit.

    Attributes:
        what: E.g. "hip_pitch_l velocity" or "knee_l spring deflection".
        value: The peak reached (same unit as the limit).
        limit: The limit.
        unit: "rad", "rad/s", "N m".
        ratio: |value| / |limit| (> 1); infinite when the limit is 0 or of the other sign.
        time: When [s] (NaN when not known).
        degrees: Angles [rad] shown in degrees first, then in rad (a spring's deflection, as ``check`` gives it).
    """

    what: str
    value: float
    limit: float
    unit: str
    ratio: float
    time: float = float("nan")
    degrees: bool = False

    def __str__(self) -> str:
        """E.g. "hip_pitch_l velocity 4.6× its limit (32.3 of 7.0 rad/s, t = 1.20 s)"."""
        times = f", t = {self.time:.2f} s" if math.isfinite(self.time) else ""
        in_degrees = self.degrees and self.unit == "rad"
        if math.isfinite(self.ratio):
            values = f"{self.value:.3g} of {self.limit:.3g} {self.unit}"
            if in_degrees:
                values = f"{math.degrees(self.value):.2f}° of {math.degrees(self.limit):.2f}°, {values}"
            return f"{self.what} {self.ratio:.2f}× its limit ({values}{times})"
        beyond, limit = f"{abs(self.value - self.limit):.3g} {self.unit}", f"{self.limit:.3g} {self.unit}"
        if in_degrees:
            beyond = f"{math.degrees(abs(self.value - self.limit)):.2f}° ({beyond})"
            limit = f"{math.degrees(self.limit):.2f}° ({limit})"
        return f"{self.what} {beyond} beyond its limit {limit}{times}"


def limit_ratios(view: DesignView) -> tuple[LimitRatio, ...]:
    """Every broken joint and spring limit of ``view`` as a ratio of the limit, worst first.

    From the joint references' :class:`core.refs.LimitViolation` list (positions, velocities), the true
    dynamics' one (torques), and the springs' peak deflection against the allowed one.
    """
    ratios = []
    for v in (*view.refs.limit_violations, *view.dynamics.torque_violations):
        same_side = v.limit != 0.0 and v.value * v.limit > 0.0
        ratio = abs(v.value) / abs(v.limit) if same_side else math.inf
        ratios.append(LimitRatio(f"{v.joint} {v.kind}", float(v.value), float(v.limit), v.unit, ratio, float(v.time)))
    dyn = view.dynamics
    for name, peak, allowed in zip(
        dyn.compliant_names, dyn.max_abs_deflection, dyn.max_deflection_allowed, strict=True
    ):
        if float(peak) > float(allowed):
            ratio = float(peak) / float(allowed) if allowed > 0 else math.inf
            spring = LimitRatio(f"{name} spring deflection", float(peak), float(allowed), "rad", ratio, degrees=True)
            ratios.append(spring)
    return tuple(sorted(ratios, key=lambda r: (-r.ratio, -abs(r.value - r.limit))))


def _deflection(peak: float | None, allowed: float | None) -> str:
    """The springs' peak deflection against the allowed one, in degrees as the report has it, then in rad."""

    def degrees(value: float | None) -> str:
        return "–" if value is None or not math.isfinite(value) else f"{fmt(math.degrees(value), '', 2)}°"

    text = f"{degrees(peak)} of {degrees(allowed)} allowed"
    if "–" in text:
        return text
    return f"{text} ({fmt(peak)} of {fmt(allowed, 'rad')})"


def _is_limit_warning(warning: str) -> bool:
    """Whether a core warning reports a broken limit (joint position or speed, spring, joint torque)."""
    return any(mark in warning for mark in (" beyond its limit ", "beyond its allowed", " N m, beyond its "))


#: The planner's refusals in plain words: (pattern of its message, the first line's wording).
_PLAIN: tuple[tuple[re.Pattern[str], str], ...] = (
    (
        re.compile(r"z_d = \S+ m is below g/ω² = (?P<z>\S+) m at δ₁ = (?P<f>\S+) Hz"),
        "the CoM's lowest point must be above {z} m at δ₁ = {f} Hz",
    ),
    (
        re.compile(r"z0 = \S+ m is not above g/ω² .* raise z0 above (?P<z>\S+) m or δ₁ above (?P<f>\S+) Hz"),
        "z₀ must be above {z} m, or δ₁ above {f} Hz, for this flight time",
    ),
    (re.compile(r"z_d = \S+ m is not below z0 = (?P<z>\S+) m"), "the lowest point z_d must be below z₀ = {z} m"),
    (re.compile(r"T_f = \S+ s is too short.*T_f must exceed (?P<t>\S+) s"), "the flight time must exceed {t} s"),
    (
        re.compile(r"T_f = \S+ s needs a lift-off speed.*T_f must stay below (?P<t>\S+) s"),
        "the flight time must stay below {t} s",
    ),
    (
        re.compile(r"T_f = \S+ s needs a lift-off speed.* raise z0 above (?P<z>\S+) m or δ₁ above (?P<f>\S+) Hz"),
        "z₀ must be above {z} m, or δ₁ above {f} Hz, for this flight time",
    ),
    (
        re.compile(r"X_zmp = \S+ m of (?P<k>\w+) (?P<n>\d+) lies outside the support polygon .* by (?P<d>\S+) m"),
        "the ZMP of {k} {n} falls {d} m outside the sole",
    ),
    (re.compile(r"the feet leave the ground in the (?P<p>[\w-]+)"), "the feet leave the ground in the {p}"),
    (re.compile(r"the ZMP leaves the support polygon .* in the (?P<p>[\w-]+)"), "the ZMP leaves the sole in the {p}"),
    (
        re.compile(r"is outside the robot's reachable CoM heights (?P<r>\[[^\]]+\] m)"),
        "a CoM height is out of the robot's reach {r}",
    ),
)


def plain_reason(message: str) -> str:
    """The binding reason of an error ``message`` in plain words (its first clause when it is not known)."""
    for pattern, wording in _PLAIN:
        match = pattern.search(message)
        if match is not None:
            return wording.format(**{k: v.rstrip(":;,") for k, v in match.groupdict().items()})
    first = re.split(r"[:;]\s", message, maxsplit=1)[0]
    return first if len(first) <= 140 else first[:137] + "…"


@dataclass(frozen=True)
class StatusState:
    """What the status panel says.

    Attributes:
        level: "feasible", "warnings" (not limits), "limits" (exceeds limits) or "infeasible".
        message: The error's full message (infeasible) or empty.
        warnings: The warnings that are not limits.
        limits: The broken limits, worst first.
        fixes: Changes that make the design feasible (confirmed), each a button.
        stale: Whether the shown motion is the last feasible one, not the current controls.
        final: Whether this is the full-rate result (else the preview's).
        rate_hz: The rate of that result [Hz] (0 when unknown).
        detail: The technical report (times, postures, condition numbers), for the collapsed section.
        searching: Whether the search for fixes still runs (its fixes, or that it found none, follow).
    """

    level: str
    message: str = ""
    warnings: tuple[str, ...] = ()
    limits: tuple[LimitRatio, ...] = ()
    fixes: tuple[Fix, ...] = ()
    stale: bool = False
    final: bool = True
    rate_hz: float = 0.0
    detail: str = ""
    searching: bool = False

    @property
    def headline(self) -> str:
        """The verdict: "Feasible", "Feasible with warnings", "Exceeds limits" or "Infeasible"."""
        return {
            "feasible": "Feasible",
            "warnings": "Feasible with warnings",
            "limits": "Exceeds limits",
            "infeasible": "Infeasible",
        }[self.level]

    @property
    def reason(self) -> str:
        """The binding reason in plain words (empty when feasible without warnings)."""
        if self.level == "infeasible":
            return plain_reason(self.message)
        if self.level == "limits" and self.limits:
            more = f" (+{len(self.limits) - 1} more)" if len(self.limits) > 1 else ""
            return str(self.limits[0]) + more
        if self.level == "warnings" and self.warnings:
            more = f" (+{len(self.warnings) - 1} more)" if len(self.warnings) > 1 else ""
            return self.warnings[0] + more
        return ""

    @property
    def first_line(self) -> str:
        """The whole first line as text: verdict, reason, fixes, and which computation it is."""
        line = self.headline + (f": {self.reason}" if self.reason else "")
        if self.fixes:
            line += "; " + " or ".join(fix.text for fix in self.fixes)
        return line

    @property
    def source(self) -> str:
        """Which computation the line reports (the preview's is said as such)."""
        rate = f" at {self.rate_hz:g} Hz" if self.rate_hz else ""
        if self.stale:
            return "the scene shows the last feasible motion, in grey"
        return "full check" + rate if self.final else "preview" + rate + ", full check follows"


def _no_fix_label(state: StatusState) -> str:
    """What an empty fix button says: nothing to change, fixes still to come, or none found."""
    if state.level == "feasible":
        return "No change needed"
    if not state.final:
        return "Fixes follow the full check"
    if state.searching:
        return "Searching for a one-parameter fix…"
    return "No one-parameter fix found"


class Status:
    """The status and derived-values panels.

    Args:
        gui: Where to add them (``server.gui``).
        on_fix: Called with the fix a user clicks (to apply it).
    """

    def __init__(self, gui: viser.GuiApi, on_fix: Callable[[Fix], object] | None = None) -> None:
        self._on_fix = on_fix
        with gui.add_folder("Status"):
            self.line = gui.add_html(_line_html(None))
            self.fix_buttons = [
                gui.add_button("No change needed", disabled=True, icon=viser.Icon.WAND, visible=slot == 0)
                for slot in range(_FIX_SLOTS)
            ]
            # Where a fix button is hidden (no second fix), an empty box of a button's height keeps its place.
            self.fix_spacers = [gui.add_html(_BUTTON_SPACE, visible=slot > 0) for slot in range(1, _FIX_SLOTS)]
            with gui.add_folder("Details", expand_by_default=False):
                self.details = gui.add_html("")
        self.state = StatusState("feasible", final=False)
        self.derived: viser.GuiMarkdownHandle | None = None
        self._derived_table = ""
        for slot, button in enumerate(self.fix_buttons):
            button.on_click(self._make_click(slot))

    def add_derived_panel(self, gui: viser.GuiApi) -> None:
        """Add the derived-values panel (placed apart from the status, below the controls)."""
        with gui.add_folder("Derived values"):
            self.derived = gui.add_markdown("")

    @property
    def text(self) -> str:
        """The status as plain text: first line, source, then the detail (what tests and logs read)."""
        return "\n".join((self.state.first_line, self.state.source, _details_text(self.state)))

    def draw(self, state: StatusState) -> None:
        """Show ``state``."""
        self.state = state
        self.line.content = _line_html(state)
        for slot, button in enumerate(self.fix_buttons):
            fix = state.fixes[slot] if slot < len(state.fixes) else None
            button.label = f"Apply: {fix.text}" if fix is not None else _no_fix_label(state)
            button.disabled = fix is None
            if slot:  # a second button only for a second fix; its place is kept either way
                button.visible = fix is not None
                self.fix_spacers[slot - 1].visible = fix is None
        self.details.content = _details_html(state)
        if self.derived is not None and self._derived_table:
            tag = "**(last feasible design)**\n\n" if state.stale else ""
            self.derived.content = tag + self._derived_table

    def _make_click(self, slot: int) -> Callable[[viser.GuiEvent[Any]], None]:
        def clicked(_: viser.GuiEvent[Any]) -> None:
            self._clicked(slot)

        return clicked

    def _clicked(self, slot: int) -> None:
        fixes = self.state.fixes
        if slot < len(fixes) and self._on_fix is not None:
            self._on_fix(fixes[slot])

    def draw_derived(self, view: DesignView) -> None:
        """Show the derived values of ``view``: ω, ż₀, T_s, T_f, z_d, δ₁, x0, X_zmp per hop, forces, springs.

        Where the supports' ZMP is not at the sole's centre, a row says where (zmp_x) and whose choice it is.
        """
        d = view.plan.derived
        rows = [
            ("ω", fmt(d.omega, "rad/s")),
            ("ż₀", fmt(d.zdot0, "m/s")),
            ("T_s", fmt(d.T_s, "s")),
            ("T_f", fmt(d.T_f, "s")),
            ("z_d", fmt(d.z_d, "m")),
            ("δ₁", fmt(d.delta_1, "Hz")),
            ("g/ω²", fmt(d.z_star, "m")),
            ("apex", fmt(1000.0 * d.apex, "mm", 1)),
            ("t_mx", fmt(d.t_mx_abs, "s")),
            ("x0" + ("" if view.plan.params.x0 is not None else " (derived)"), fmt(d.x0, "m")),
        ]
        for hop in view.plan.hops:
            name = "landing" if hop.kind == "landing" else f"hop {hop.index}"
            rows.append((f"X_zmp {name}", fmt(hop.X_zmp_in_sole, "m")))
        zmp_x = view.plan.params.zmp_x
        if zmp_x is not None:  # not the sole's centre: say whose choice it is
            why = "chosen: at the sole's centre the design was not clean" if view.design.zmp_chosen else "given"
            off = 1000.0 * (zmp_x - view.plan.params.sole_centre)
            side = f"{fmt(abs(off), 'mm', 1)} {'ahead of' if off >= 0.0 else 'behind'} the sole's centre"
            rows.append(("zmp_x", f"{fmt(zmp_x, 'm', 4)}: {side} ({why})"))
        rows.append(("touch-down force", fmt(view.extra.get("touchdown_force"), "N", 1)))
        rows.append(
            (
                "max spring deflection",
                _deflection(view.extra.get("max_deflection"), view.extra.get("max_deflection_allowed")),
            )
        )
        rows.append(("elastic energy", fmt(view.extra.get("elastic_energy"), "J")))
        table = "| quantity | value |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)
        note = f"\n\n{_symbols(d.note)}" + ("" if view.final else " (preview)")
        self._derived_table = table + note
        if self.derived is not None:
            self.derived.content = table + note


def split_warnings(view: DesignView) -> tuple[tuple[str, ...], tuple[LimitRatio, ...]]:
    """The warnings of ``view`` that are not limits, and its broken limits (worst first)."""
    return tuple(w for w in view.warnings if not _is_limit_warning(w)), limit_ratios(view)


def _symbols(text: str) -> str:
    """The GUI's symbols in a core message ("delta_1 = 0.8330 Hz is derived" → "δ₁ = 0.8330 Hz is derived")."""
    for key in ("delta_1", "z0"):
        text = re.sub(rf"\b{key}\b", SYMBOLS[key], text)
    return text


def _line_html(state: StatusState | None) -> str:
    """The first line's box: fixed height (three text lines), so nothing below moves when it changes."""
    if state is None:
        body = "<b>Computing…</b>"
        title = "Computing…"
    else:
        color = _COLORS[state.level]
        reason = html.escape(_symbols(state.reason))
        body = f'<b style="color:{color}">{html.escape(state.headline)}</b>' + (f": {reason}" if reason else "")
        if state.fixes:
            body += "; " + " or ".join(html.escape(f.text) for f in state.fixes)
        body += f'<br><span style="opacity:0.6;font-size:0.9em">({html.escape(state.source)})</span>'
        title = html.escape(state.first_line, quote=True)
    return (
        '<div class="hop-status-line" style="height:4em;overflow:hidden;line-height:1.33em;padding:0 0.6em;'
        f'font-size:0.85em" title="{title}">{body}</div>'
    )


def _details_text(state: StatusState) -> str:
    lines = []
    if state.message:
        lines.append(_symbols(state.message))
    lines += [f"limit: {r}" for r in state.limits]
    lines += [f"warning: {w}" for w in state.warnings]
    if state.detail:
        lines.append(state.detail)
    return "\n".join(lines)


def _details_html(state: StatusState) -> str:
    parts = []
    if state.message:
        parts.append(f"<p>{html.escape(_symbols(state.message))}</p>")
    if state.limits:
        items = "".join(f'<li style="color:{AMBER}">{html.escape(str(r))}</li>' for r in state.limits)
        parts.append(f"<p><b>Broken limits</b>, worst first (ratio of the limit):</p><ol>{items}</ol>")
    if state.warnings:
        items = "".join(f"<li>{html.escape(w)}</li>" for w in state.warnings)
        parts.append(f"<p><b>Warnings</b> (not limits):</p><ol>{items}</ol>")
    if state.detail:
        parts.append(f'<pre style="white-space:pre-wrap;font-size:0.75em">{html.escape(state.detail)}</pre>')
    if not parts:
        parts.append("<p>Nothing to report.</p>")
    return '<div style="font-size:0.85em;padding:0 0.6em">' + "".join(parts) + "</div>"
