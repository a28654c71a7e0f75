"""The status panel (feasible / with warnings / infeasible, stale) and the derived values at a glance."""

from __future__ import annotations

import math
from dataclasses import dataclass

import viser

from app.compute import DesignView

__all__ = ["Status", "StatusState", "fmt"]

_MAX_WARNINGS = 2


def fmt(value: float | None, unit: str = "", digits: int = 3) -> str:
    """Format a number with its unit; a missing or non-finite value shows as "–" (never NaN)."""
    if value is None or not math.isfinite(value):
        return "–"
    text = f"{value:.{digits}f}"
    return f"{text} {unit}".strip()


@dataclass(frozen=True)
class StatusState:
    """What the status panel says.

    Attributes:
        level: "feasible", "warnings" or "infeasible".
        message: The error's message (infeasible) or empty.
        warnings: The warnings (level "warnings").
        nearest: Hint with the nearest feasible value, or empty.
        stale: Whether the shown motion is the last feasible one, not the current controls.
        notice: A typed value that was refused and reverted (why), or empty.
    """

    level: str
    message: str = ""
    warnings: tuple[str, ...] = ()
    nearest: str = ""
    stale: bool = False
    notice: str = ""

    @property
    def headline(self) -> str:
        """One word line: "Feasible", "Feasible with warnings" or "Infeasible"."""
        return {"feasible": "Feasible", "warnings": "Feasible with warnings", "infeasible": "Infeasible"}[self.level]


class Status:
    """The status and derived-values panels.

    Args:
        gui: Where to add them (``server.gui``).
    """

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Status"):
            self.status = gui.add_markdown("**Computing…**")
            with gui.add_folder("All warnings", expand_by_default=False):
                self.all_warnings = gui.add_markdown("No warnings.")
        self.state = StatusState("feasible")
        self.derived: viser.GuiMarkdownHandle | None = None
        self._derived_table = ""

    def add_derived_panel(self, gui: viser.GuiApi) -> None:
        """Add the derived-values panel (placed apart from the status, below the controls)."""
        with gui.add_folder("Derived values"):
            self.derived = gui.add_markdown("")

    def draw(self, state: StatusState) -> None:
        """Show ``state`` in the status panel."""
        self.state = state
        lines = [f"**Status: {state.headline}**"]
        if state.message:
            lines.append(state.message)
        if state.nearest:
            lines.append(f"Nearest feasible: {state.nearest}")
        shown = state.warnings[:_MAX_WARNINGS]
        lines.extend(f"- {w}" for w in shown)
        if len(state.warnings) > len(shown):
            lines.append(f"… and {len(state.warnings) - len(shown)} more warning(s): open *All warnings* below")
        if state.stale:
            lines.append("*Showing the last feasible motion (stale, greyed out).*")
        if state.notice:
            lines.append(f"**Not applied:** {state.notice}")
        self.status.content = "\n\n".join(lines)
        if state.level != "infeasible":
            self.all_warnings.content = (
                "\n".join(f"{k + 1}. {w}" for k, w in enumerate(state.warnings)) if state.warnings else "No warnings."
            )
        if self.derived is not None and self._derived_table:
            tag = "**(last feasible design)**\n\n" if state.stale else ""
            self.derived.content = tag + self._derived_table

    def draw_derived(self, view: DesignView) -> None:
        """Show the derived values of ``view``: ω, ż₀, T_s, T_f, z_d, δ₁, X_zmp per hop, forces, springs."""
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
        ]
        for hop in view.plan.hops:
            name = "landing" if hop.kind == "landing" else f"hop {hop.index}"
            rows.append((f"X_zmp {name}", fmt(hop.X_zmp_in_sole, "m")))
        rows.append(("touch-down force", fmt(view.extra.get("touchdown_force"), "N", 1)))
        allowed = view.extra.get("max_deflection_allowed")
        rows.append(
            (
                "max spring deflection",
                f"{fmt(view.extra.get('max_deflection'), 'rad')} of {fmt(allowed, 'rad')} allowed",
            )
        )
        rows.append(("elastic energy", fmt(view.extra.get("elastic_energy"), "J")))
        table = "| quantity | value |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)
        note = f"\n\n{d.note}" + ("" if view.final else " (preview)")
        self._derived_table = table + note
        if self.derived is not None:
            self.derived.content = table + note
