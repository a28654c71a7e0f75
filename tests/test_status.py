"""The status panel and the derived values, drawn on a real ViserServer's GUI (no worker, no design thread).

The exact text a user reads: the headline, the first two warnings and the count of the rest, the stale and
refused-value notes, the full warnings list, and the derived-values table with its units (never NaN).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import pytest
import viser

import robot
from app.compute import DesignView, compute_view
from app.status import Status, StatusState, fmt
from core import HopParams
from core.plan.robot_presets import for_robot


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def status(server: viser.ViserServer) -> Status:
    panel = Status(server.gui)
    panel.add_derived_panel(server.gui)
    return panel


@pytest.fixture(scope="module")
def view() -> DesignView:
    biped = robot.load("compliant_biped")
    # A hop in place (X_zmp at the sole centre) at δ₁ = 0.845 Hz: g/ω² = 0.348 m.
    params = HopParams(z0=0.405, z_d=0.36, v_m=0.0, t_mx=0.5, T_f=0.05, delta_1=0.845, hops=2)
    return compute_view(for_robot(params, biped), biped, 100.0, final=True)


class RecordingGui:
    """The server's GUI, recording the folders added (label and options)."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.gui = gui
        self.folders: list[tuple[str, dict[str, Any]]] = []

    def add_folder(self, label: str, **options: Any) -> Any:
        self.folders.append((label, options))
        return self.gui.add_folder(label, **options)

    def add_markdown(self, content: str) -> viser.GuiMarkdownHandle:
        return self.gui.add_markdown(content)


def test_a_new_panel_says_computing_in_its_folders(server: viser.ViserServer) -> None:
    gui = RecordingGui(server.gui)
    panel = Status(gui)  # type: ignore[arg-type]
    assert gui.folders == [("Status", {}), ("All warnings", {"expand_by_default": False})]
    assert panel.status.content == "**Computing…**" and panel.all_warnings.content == "No warnings."
    assert panel.state == StatusState("feasible") and panel.derived is None
    panel.add_derived_panel(gui)  # type: ignore[arg-type]
    assert gui.folders[-1] == ("Derived values", {})
    assert panel.derived is not None and panel.derived.content == ""
    panel.draw(StatusState("feasible"))  # no derived values yet: the panel stays empty
    assert panel.derived.content == ""


@pytest.mark.parametrize(
    ("value", "unit", "digits", "text"),
    [
        (0.34804, "m", 3, "0.348 m"),
        (205.61, "N", 1, "205.6 N"),
        (-0.0004, "", 3, "-0.000"),
        (2.0, "rad/s", 0, "2 rad/s"),
        (None, "m", 3, "–"),
        (math.nan, "m", 3, "–"),
        (math.inf, "N", 1, "–"),
    ],
)
def test_fmt_shows_the_value_with_its_unit_and_never_nan(
    value: float | None, unit: str, digits: int, text: str
) -> None:
    assert fmt(value, unit, digits) == text


def test_defaults_are_three_decimals_and_no_unit() -> None:
    assert fmt(1.23456) == "1.235"


@pytest.mark.parametrize(
    ("level", "headline"),
    [("feasible", "Feasible"), ("warnings", "Feasible with warnings"), ("infeasible", "Infeasible")],
)
def test_headline_names_the_level(level: str, headline: str) -> None:
    assert StatusState(level).headline == headline


def test_a_feasible_design_is_one_line_and_lists_no_warnings(status: Status) -> None:
    status.draw(StatusState("feasible"))
    assert status.status.content == "**Status: Feasible**"
    assert status.all_warnings.content == "No warnings."
    assert status.state == StatusState("feasible")


def test_two_warnings_are_shown_and_the_rest_counted_all_listed_below(status: Status) -> None:
    warnings = ("spring A near its limit", "ZMP margin small", "hip velocity beyond its limit", "knee too")
    status.draw(StatusState("warnings", warnings=warnings))
    assert status.status.content == (
        "**Status: Feasible with warnings**\n\n- spring A near its limit\n\n- ZMP margin small\n\n"
        "… and 2 more warning(s): open *All warnings* below"
    )
    assert status.all_warnings.content == (
        "1. spring A near its limit\n2. ZMP margin small\n3. hip velocity beyond its limit\n4. knee too"
    )
    status.draw(StatusState("warnings", warnings=warnings[:2]))
    assert "more warning" not in status.status.content
    assert status.all_warnings.content == "1. spring A near its limit\n2. ZMP margin small"


def test_an_infeasible_design_says_why_where_to_go_that_it_is_stale_and_keeps_the_warnings(status: Status) -> None:
    status.draw(StatusState("warnings", warnings=("w1",)))
    status.draw(
        StatusState(
            "infeasible",
            message="z_d = 0.300 m is below g/ω² = 0.348 m",
            nearest="z_d = 0.349 m",
            stale=True,
            notice="z₀ = 0.5 m is outside [0.236, 0.436] m",
        )
    )
    assert status.status.content == (
        "**Status: Infeasible**\n\nz_d = 0.300 m is below g/ω² = 0.348 m\n\nNearest feasible: z_d = 0.349 m\n\n"
        "*Showing the last feasible motion (stale, greyed out).*\n\n**Not applied:** z₀ = 0.5 m is outside "
        "[0.236, 0.436] m"
    )
    assert status.all_warnings.content == "1. w1"  # the last feasible design's warnings stay listed


def test_derived_values_are_the_plan_s_with_units_and_tagged_while_stale(status: Status, view: DesignView) -> None:
    status.draw_derived(view)
    assert status.derived is not None
    d = view.plan.derived
    table = status.derived.content
    for label, value in (
        ("ω", fmt(d.omega, "rad/s")),
        ("ż₀", fmt(d.zdot0, "m/s")),
        ("T_s", fmt(d.T_s, "s")),
        ("T_f", fmt(d.T_f, "s")),
        ("z_d", fmt(d.z_d, "m")),
        ("δ₁", fmt(d.delta_1, "Hz")),
        ("g/ω²", "0.348 m"),
        ("apex", f"{1000 * d.apex:.1f} mm"),
        ("t_mx", fmt(0.5 * d.T_s, "s")),
        ("X_zmp hop 1", "0.000 m"),
        ("X_zmp hop 2", "0.000 m"),
        ("X_zmp landing", "0.000 m"),
        ("touch-down force", f"{view.dynamics.touchdown_force:.1f} N"),
        (
            "max spring deflection",
            f"{view.dynamics.max_abs_deflection.max():.3f} rad of {view.dynamics.max_deflection_allowed.min():.3f} "
            "rad allowed",
        ),
        ("elastic energy", fmt(float(view.dynamics.elastic_energy.sum(axis=1).max()), "J")),
    ):
        assert f"| {label} | {value} |" in table, label
    assert table.startswith("| quantity | value |\n|---|---|\n| ω | ")
    rows = table.split("\n\n")[0].splitlines()
    assert len(rows) == 2 + 9 + 3 + 3 and all(r.startswith("| ") and r.endswith(" |") for r in rows[2:])
    assert table.endswith(f"\n\n{d.note}")
    assert "nan" not in table.lower()
    status.draw(StatusState("infeasible", message="m", stale=True))
    assert status.derived.content == "**(last feasible design)**\n\n" + table
    status.draw(StatusState("feasible"))
    assert status.derived.content == table


def test_a_preview_is_marked_as_such(status: Status, view: DesignView) -> None:
    preview = DesignView(view.design, view.samples, view.rate_hz, False, view.extra, view.extra_arrays)
    status.draw_derived(preview)
    assert status.derived is not None and status.derived.content.endswith(f"{view.plan.derived.note} (preview)")


def test_missing_figures_show_as_a_dash(status: Status, view: DesignView) -> None:
    bare = DesignView(view.design, view.samples, view.rate_hz, True)
    status.draw_derived(bare)
    assert status.derived is not None
    content = status.derived.content
    assert "| touch-down force | – |" in content and "| max spring deflection | – of – allowed |" in content
    assert "| elastic energy | – |" in content


def test_without_a_derived_panel_the_table_is_kept_for_later(server: viser.ViserServer, view: DesignView) -> None:
    panel = Status(server.gui)
    panel.draw_derived(view)  # no panel yet: nothing to write to, and no error
    panel.draw(StatusState("feasible"))
    assert panel.derived is None
    panel.add_derived_panel(server.gui)
    panel.draw(StatusState("feasible"))
    assert panel.derived is not None and panel.derived.content.startswith("| quantity | value |")
