# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""The status panel (app/status.py), by the exact text a user reads: the verdict line, the binding reason in plain
words, the fixes as buttons, the broken limits as ratios worst first in amber, the details, the derived values.

Fast unit tests (one ViserServer for the module, stand-in views with chosen numbers, one real view): they are the
selection `make mutate` runs against app/status.py.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
import viser

import robot
from app.compute import DesignView, compute_view
from app.fix import Fix
from app.status import AMBER, LimitRatio, Status, StatusState, fmt, limit_ratios, plain_reason, split_warnings
from core import preset
from core.plan.robot_presets import for_robot
from core.plan.support import derive_vertical
from core.refs.joint_limits import LimitViolation
from robot.errors import InfeasibleHop

GREEN, RED = "#2b8a3e", "#c92a2a"
BOX = (
    '<div class="hop-status-line" style="height:4em;overflow:hidden;line-height:1.33em;padding:0 0.6em;'
    'font-size:0.85em" title="{title}">{body}</div>'
)
SOURCE = '<br><span style="opacity:0.6;font-size:0.9em">({source})</span>'
DETAILS = '<div style="font-size:0.85em;padding:0 0.6em">{parts}</div>'


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def clicked() -> list[Fix]:
    return []


@pytest.fixture
def status(server: viser.ViserServer, clicked: list[Fix]) -> Status:
    panel = Status(server.gui, on_fix=clicked.append)
    panel.add_derived_panel(server.gui)
    return panel


def _violation(joint: str, kind: str, value: float, limit: float, time: float = 0.5) -> LimitViolation:
    return LimitViolation(joint, time, value, limit, kind, time - 0.1, time + 0.1)


def _view(
    violations: tuple[LimitViolation, ...] = (),
    springs: tuple[tuple[str, float, float], ...] = (),
    warnings: tuple[str, ...] = (),
) -> DesignView:
    """A stand-in view with chosen limit violations, springs (name, peak, allowed) and warnings."""
    dynamics = SimpleNamespace(
        compliant_names=tuple(s[0] for s in springs),
        max_abs_deflection=np.array([s[1] for s in springs], dtype=float),
        max_deflection_allowed=np.array([s[2] for s in springs], dtype=float),
        torque_violations=(),
    )
    fake = SimpleNamespace(
        refs=SimpleNamespace(limit_violations=violations),
        dynamics=dynamics,
        warnings=warnings,
        design=SimpleNamespace(worst_limit=None),
    )
    return cast(DesignView, fake)


# -- numbers and the pieces of the line -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "unit", "digits", "text"),
    [
        (0.34804, "m", 3, "0.348 m"),
        (205.61, "N", 1, "205.6 N"),
        (-0.0004, "", 3, "0.000"),  # no negative zero
        (-0.0006, "", 3, "-0.001"),
        (-0.0, "m", 3, "0.000 m"),
        (2.0, "rad/s", 0, "2 rad/s"),
        (None, "m", 3, "–"),
        (math.nan, "m", 3, "–"),
        (math.inf, "N", 1, "–"),
        (-math.inf, "N", 1, "–"),
    ],
)
def test_fmt_shows_the_value_with_its_unit_and_never_nan(
    value: float | None, unit: str, digits: int, text: str
) -> None:
    assert fmt(value, unit, digits) == text


def test_fmt_defaults_to_three_decimals_and_no_unit() -> None:
    assert fmt(1.23456) == "1.235"


@pytest.mark.parametrize(
    ("fix", "text"),
    [
        (Fix("z_d", 0.349, 0.3), "raise z_d to 0.349 m"),
        (Fix("delta_1", 0.9, 1.2, digits=2), "lower δ₁ to 0.90 Hz"),
        (Fix("z0", 0.4, 0.4), "lower z₀ to 0.400 m"),  # not above the current value: "lower"
        (Fix("t_mx", 0.25, 0.5, digits=2), "lower t_mx to 0.25 ×T_s"),
        (Fix("hops", 3.0, 5.0, digits=0), "lower hops to 3"),  # no unit: no trailing space
        (Fix("width", 0.1234, 0.0), "raise width to 0.123"),  # unknown control: its key, no unit
    ],
)
def test_a_fix_says_raise_or_lower_the_symbol_to_the_value_with_its_unit(fix: Fix, text: str) -> None:
    assert fix.text == text


@pytest.mark.parametrize(
    ("ratio", "text"),
    [
        (
            LimitRatio("hip_pitch_l velocity", 32.34, 7.0, "rad/s", 4.62, 1.204),
            "hip_pitch_l velocity 4.62× its limit (32.3 of 7 rad/s, t = 1.20 s)",
        ),
        (
            LimitRatio("knee_l spring deflection", 0.2468, 0.2, "rad", 1.234),
            "knee_l spring deflection 1.23× its limit (0.247 of 0.2 rad)",  # no time known: none shown
        ),
        (
            LimitRatio("knee_l spring deflection", 0.2468, 0.2, "rad", 1.234, degrees=True),
            "knee_l spring deflection 1.23× its limit (14.14° of 11.46°, 0.247 of 0.2 rad)",  # as check says it
        ),
        (
            LimitRatio("s spring deflection", 0.01, 0.0, "rad", math.inf, degrees=True),
            "s spring deflection 0.57° (0.01 rad) beyond its limit 0.00° (0 rad)",
        ),
        (
            LimitRatio("knee_l position", -0.05, 0.0, "rad", math.inf, 0.333),
            "knee_l position 0.05 rad beyond its limit 0 rad, t = 0.33 s",
        ),
        (
            LimitRatio("ankle_l position", -0.1, 0.2, "rad", math.inf),
            "ankle_l position 0.3 rad beyond its limit 0.2 rad",
        ),
    ],
)
def test_a_broken_limit_reads_as_a_ratio_or_as_the_distance_beyond_it(ratio: LimitRatio, text: str) -> None:
    assert str(ratio) == text


# -- the broken limits: ratios, worst first -------------------------------------------------------------------------


def test_limit_ratios_are_the_violations_and_the_springs_worst_first() -> None:
    view = _view(
        violations=(
            _violation("hip", "velocity", 10.0, 5.0, time=1.0),  # 2×
            _violation("knee", "position", -1.5, -1.0, time=2.0),  # 1.5× (both negative: same side)
            _violation("ankle", "velocity", -21.0, -7.0, time=3.0),  # 3×
        ),
        springs=(("knee_spring", 0.25, 0.1), ("ankle_spring", 0.1, 0.2), ("hip_spring", 0.2, 0.2)),
    )
    assert limit_ratios(view) == (
        LimitRatio("ankle velocity", -21.0, -7.0, "rad/s", 3.0, 3.0),
        LimitRatio("knee_spring spring deflection", 0.25, 0.1, "rad", 2.5, degrees=True),
        LimitRatio("hip velocity", 10.0, 5.0, "rad/s", 2.0, 1.0),
        LimitRatio("knee position", -1.5, -1.0, "rad", 1.5, 2.0),
    )  # the springs within (0.1 of 0.2) and exactly at (0.2 of 0.2) their allowed deflection are not broken


def test_a_limit_of_zero_or_of_the_other_sign_is_infinitely_broken_and_ties_go_by_the_distance() -> None:
    view = _view(
        violations=(
            _violation("a", "position", 0.1, 0.0),  # limit 0
            _violation("b", "position", -0.3, 0.2),  # the other side of zero: 0.5 rad beyond
            _violation("c", "position", 0.03, -0.05),  # the other side of zero: 0.08 rad beyond
        ),
        springs=(("s", 0.01, 0.0),),  # no deflection allowed at all
    )
    ratios = limit_ratios(view)
    assert all(r.ratio == math.inf for r in ratios)
    assert [r.what for r in ratios] == ["b position", "a position", "c position", "s spring deflection"]
    assert [str(r) for r in ratios] == [
        "b position 0.5 rad beyond its limit 0.2 rad, t = 0.50 s",
        "a position 0.1 rad beyond its limit 0 rad, t = 0.50 s",
        "c position 0.08 rad beyond its limit -0.05 rad, t = 0.50 s",
        "s spring deflection 0.57° (0.01 rad) beyond its limit 0.00° (0 rad)",
    ]


def test_a_small_limit_on_the_same_side_is_a_ratio_and_a_value_of_zero_is_beyond_it() -> None:
    view = _view(
        violations=(
            _violation("small", "position", 0.5, 0.4),  # 1.25× (the product of value and limit is below 1)
            _violation("zero", "position", 0.0, 0.1),  # below a lower limit of 0.1 rad: not a ratio of it
        )
    )
    assert [(r.what, r.ratio) for r in limit_ratios(view)] == [("zero position", math.inf), ("small position", 1.25)]


def test_springs_and_their_deflections_must_pair_up() -> None:
    view = _view(springs=(("a", 0.3, 0.2),))
    dyn = cast(Any, view).dynamics
    dyn.compliant_names = ("a", "b")  # one deflection short
    with pytest.raises(ValueError, match="zip"):
        limit_ratios(view)


def test_equal_ratios_put_the_larger_distance_beyond_the_limit_first() -> None:
    view = _view(violations=(_violation("small", "velocity", 2.0, 1.0), _violation("big", "velocity", 20.0, 10.0)))
    assert [(r.what, r.ratio) for r in limit_ratios(view)] == [("big velocity", 2.0), ("small velocity", 2.0)]


def test_no_broken_limit_gives_no_ratio() -> None:
    assert limit_ratios(_view(springs=(("s", 0.1, 0.2),))) == ()


def test_split_warnings_keeps_the_warnings_that_are_not_limits_in_order() -> None:
    joint = _violation("hip", "velocity", 10.0, 5.0)
    warnings = (
        "ZMP margin in the landing is 0.001 m, below 0.005 m",
        str(joint),  # "... beyond its limit ...": a limit, shown as its ratio instead
        "knee spring deflects 9.00°, beyond its allowed 8.00°",
        "the true ZMP leaves the support polygon by 0.0020 m at t = 0.500 s",
    )
    rest, limits = split_warnings(_view(violations=(joint,), warnings=warnings))
    assert rest == (warnings[0], warnings[3])
    assert limits == (LimitRatio("hip velocity", 10.0, 5.0, "rad/s", 2.0, 0.5),)


# -- the binding reason in plain words ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("message", "reason"),
    [
        (
            "z_d = 0.300 m is below g/ω² = 0.348 m at δ₁ = 0.845 Hz: the CoM has no bottom; raise z_d above 0.348 m",
            "the CoM's lowest point must be above 0.348 m at δ₁ = 0.845 Hz",
        ),
        (
            "z0 = 0.300 m is not above g/ω² = 0.348 m at δ₁ = 0.845 Hz: no z_d gives a bottom; raise z0 above 0.529 m "
            "or δ₁ above 1.105 Hz (for the lift-off speed of T_f = 0.150 s)",
            "z₀ must be above 0.529 m, or δ₁ above 1.105 Hz, for this flight time",
        ),
        (
            "z_d = 0.410 m is not below z0 = 0.400 m: the CoM has no downward stroke; lower z_d below 0.400 m or raise "
            "z0 above 0.410 m",
            "the lowest point z_d must be below z₀ = 0.400 m",
        ),
        (
            "T_f = 0.100 s is too short for z0 = 0.400 m and z_d = 0.300 m: the derived δ₁ = 0.9 Hz puts g/ω² = "
            "0.31 m above z_d (the CoM has no bottom); T_f must exceed 0.250 s",
            "the flight time must exceed 0.250 s",
        ),
        (
            "T_f = 0.900 s needs a lift-off speed 4.414 m/s that z0 = 0.400 m cannot give at δ₁ = 0.845 Hz: derived "
            "z_d has no real solution; T_f must stay below 0.123 s, or raise z0 above 0.810 m or δ₁ above 1.415 Hz",
            "the flight time must stay below 0.123 s",
        ),
        (
            "T_f = 0.006 s needs a lift-off speed 0.029 m/s that z0 = 0.349 m cannot give at δ₁ = 0.845 Hz: derived "
            "z_d has no real solution; raise z0 above 0.354 m or δ₁ above 0.851 Hz",
            "z₀ must be above 0.354 m, or δ₁ above 0.851 Hz, for this flight time",
        ),
        (
            "X_zmp = 0.123 m of hop 2 lies outside the support polygon [-0.050, 0.100] m by 0.023 m",
            "the ZMP of hop 2 falls 0.023 m outside the sole",
        ),
        (
            "the feet leave the ground in the start-up at t = 0.120 s (z'' = -9.90 m/s² ≤ −g) with t_startup = 0.3 s",
            "the feet leave the ground in the start-up",
        ),
        (
            "the ZMP leaves the support polygon [-0.050, 0.100] m in the landing: 0.130 m at t = 1.0 s",
            "the ZMP leaves the sole in the landing",
        ),
        (
            "z₀ = 0.5 m is outside the robot's reachable CoM heights [0.236, 0.436] m at x0 = 0 m",
            "a CoM height is out of the robot's reach [0.236, 0.436] m",
        ),
        ("the Jacobian is singular at t = 0.2 s: the knee is straight", "the Jacobian is singular at t = 0.2 s"),
        ("unknown; with a semicolon", "unknown"),
        ("no clause at all", "no clause at all"),
        ("a:b;c stays whole (no space after the colon)", "a:b;c stays whole (no space after the colon)"),
    ],
)
def test_plain_reason_words_each_refusal_or_keeps_its_first_clause(message: str, reason: str) -> None:
    assert plain_reason(message) == reason


def test_a_long_unknown_message_is_cut_at_140_characters() -> None:
    assert plain_reason("x" * 140) == "x" * 140
    assert plain_reason("x" * 141) == "x" * 137 + "…"
    assert len(plain_reason("y" * 500 + ": rest")) == 138


@pytest.mark.parametrize(
    ("z0", "z_d", "delta_1", "T_f", "derive", "reason"),
    [
        (0.40, 0.30, 0.80, 0.2, "T_f", "the CoM's lowest point must be above 0.388 m at δ₁ = 0.800 Hz"),
        (0.30, 0.20, 0.80, 0.2, "z_d", "z₀ must be above 0.584 m, or δ₁ above 1.207 Hz, for this flight time"),
        (0.40, 0.41, 0.80, 0.2, "T_f", "the lowest point z_d must be below z₀ = 0.400 m"),
        (0.40, 0.30, 0.80, 0.01, "delta_1", "the flight time must exceed 0.117 s"),
        (0.60, 0.30, 0.80, 2.0, "z_d", "the flight time must stay below 0.216 s"),
    ],
)
def test_the_planner_s_own_refusals_are_worded(
    z0: float, z_d: float, delta_1: float, T_f: float, derive: str, reason: str
) -> None:
    # The core's real messages (not copies of them): a change of their wording must not fall back unnoticed.
    with pytest.raises(InfeasibleHop) as error:
        derive_vertical(z0, z_d, delta_1, T_f, 9.81, derive)
    assert plain_reason(str(error.value)) == reason


# -- the verdict line -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("level", "headline"),
    [
        ("feasible", "Feasible"),
        ("warnings", "Feasible with warnings"),
        ("limits", "Exceeds limits"),
        ("infeasible", "Infeasible"),
    ],
)
def test_the_headline_names_the_verdict(level: str, headline: str) -> None:
    assert StatusState(level).headline == headline
    assert StatusState(level).first_line == headline  # nothing else to say without a reason or a fix


def test_the_reason_is_the_worst_limit_or_the_first_warning_with_the_count_of_the_rest() -> None:
    worst = LimitRatio("hip velocity", 10.0, 5.0, "rad/s", 2.0, 1.0)
    other = LimitRatio("knee position", 1.5, 1.0, "rad", 1.5, 2.0)
    assert StatusState("limits", limits=(worst,)).reason == "hip velocity 2.00× its limit (10 of 5 rad/s, t = 1.00 s)"
    assert StatusState("limits", limits=(worst, other, other)).reason == (
        "hip velocity 2.00× its limit (10 of 5 rad/s, t = 1.00 s) (+2 more)"
    )
    assert StatusState("limits").reason == ""
    assert StatusState("warnings", warnings=("w1",)).reason == "w1"
    assert StatusState("warnings", warnings=("w1", "w2")).reason == "w1 (+1 more)"
    # The reason follows the verdict: a feasible design's warnings or limits are not its reason.
    assert StatusState("feasible", warnings=("w1",), limits=(worst,)).reason == ""
    assert StatusState("warnings", warnings=("w1",), limits=(worst,)).reason == "w1"
    assert StatusState("infeasible", message="z_d = 0.410 m is not below z0 = 0.400 m: no", warnings=("w",)).reason == (
        "the lowest point z_d must be below z₀ = 0.400 m"
    )


def test_the_first_line_is_verdict_reason_and_fixes() -> None:
    fixes = (Fix("z_d", 0.349, 0.3), Fix("delta_1", 0.9, 1.2, digits=2))
    state = StatusState("infeasible", message="z_d = 0.410 m is not below z0 = 0.400 m: x", fixes=fixes)
    assert state.first_line == (
        "Infeasible: the lowest point z_d must be below z₀ = 0.400 m; raise z_d to 0.349 m or lower δ₁ to 0.90 Hz"
    )
    assert StatusState("feasible", fixes=fixes[1:]).first_line == "Feasible; lower δ₁ to 0.90 Hz"


@pytest.mark.parametrize(
    ("state", "source"),
    [
        (StatusState("feasible"), "full check"),
        (StatusState("feasible", rate_hz=1000.0), "full check at 1000 Hz"),
        (StatusState("feasible", final=False, rate_hz=50.0), "preview at 50 Hz, full check follows"),
        (StatusState("feasible", final=False, rate_hz=12.5), "preview at 12.5 Hz, full check follows"),
        (StatusState("infeasible", stale=True, rate_hz=50.0), "the scene shows the last feasible motion, in grey"),
    ],
)
def test_the_source_says_which_computation_it_is(state: StatusState, source: str) -> None:
    assert state.source == source


# -- the panel on a real ViserServer --------------------------------------------------------------------------------


def test_a_new_panel_says_computing_and_offers_no_change(status: Status) -> None:
    assert status.line.content == BOX.format(title="Computing…", body="<b>Computing…</b>")
    assert [(b.label, b.disabled) for b in status.fix_buttons] == [("No change needed", True)] * 2
    assert status.state == StatusState("feasible", final=False)
    assert status.details.content == ""
    assert status.derived is not None and status.derived.content == ""


def test_a_feasible_design_is_green_with_nothing_to_report(status: Status) -> None:
    state = StatusState("feasible", rate_hz=1000.0)
    status.draw(state)
    assert status.state is state
    assert status.line.content == BOX.format(
        title="Feasible", body=f'<b style="color:{GREEN}">Feasible</b>' + SOURCE.format(source="full check at 1000 Hz")
    )
    assert status.details.content == DETAILS.format(parts="<p>Nothing to report.</p>")
    assert status.text == "Feasible\nfull check at 1000 Hz\n"


def test_warnings_are_green_and_listed_in_the_details(status: Status) -> None:
    status.draw(StatusState("warnings", warnings=("ZMP margin <small>", "w2"), final=False, rate_hz=50.0))
    assert status.line.content == BOX.format(
        title="Feasible with warnings: ZMP margin &lt;small&gt; (+1 more)",
        body=f'<b style="color:{GREEN}">Feasible with warnings</b>: ZMP margin &lt;small&gt; (+1 more)'
        + SOURCE.format(source="preview at 50 Hz, full check follows"),
    )
    assert status.details.content == DETAILS.format(
        parts="<p><b>Warnings</b> (not limits):</p><ol><li>ZMP margin &lt;small&gt;</li><li>w2</li></ol>"
    )
    assert status.text == (
        "Feasible with warnings: ZMP margin <small> (+1 more)\npreview at 50 Hz, full check follows\n"
        "warning: ZMP margin <small>\nwarning: w2"
    )


def test_broken_limits_are_amber_worst_first_with_the_warnings_and_the_report(status: Status) -> None:
    worst = LimitRatio("hip velocity", 10.0, 5.0, "rad/s", 2.0, 1.0)
    other = LimitRatio("knee position", 1.5, 1.0, "rad", 1.5, 2.0)
    status.draw(StatusState("limits", warnings=("w1",), limits=(worst, other), detail="times <1 ms>"))
    reason = "hip velocity 2.00× its limit (10 of 5 rad/s, t = 1.00 s) (+1 more)"
    assert AMBER == "#b35c00"
    assert status.line.content == BOX.format(
        title=f"Exceeds limits: {reason}",
        body=f'<b style="color:{AMBER}">Exceeds limits</b>: {reason}' + SOURCE.format(source="full check"),
    )
    assert status.details.content == DETAILS.format(
        parts="<p><b>Broken limits</b>, worst first (ratio of the limit):</p><ol>"
        f'<li style="color:{AMBER}">hip velocity 2.00× its limit (10 of 5 rad/s, t = 1.00 s)</li>'
        f'<li style="color:{AMBER}">knee position 1.50× its limit (1.5 of 1 rad, t = 2.00 s)</li></ol>'
        "<p><b>Warnings</b> (not limits):</p><ol><li>w1</li></ol>"
        '<pre style="white-space:pre-wrap;font-size:0.75em">times &lt;1 ms&gt;</pre>'
    )
    assert status.text == (
        f"Exceeds limits: {reason}\nfull check\n"
        "limit: hip velocity 2.00× its limit (10 of 5 rad/s, t = 1.00 s)\n"
        "limit: knee position 1.50× its limit (1.5 of 1 rad, t = 2.00 s)\nwarning: w1\ntimes <1 ms>"
    )


def test_an_infeasible_design_is_red_with_its_message_in_symbols_and_its_fixes_as_buttons(
    status: Status, clicked: list[Fix]
) -> None:
    message = "z_d = 0.410 m is not below z0 = 0.400 m: raise delta_1 or lower z_d"
    fix = Fix("z_d", 0.39, 0.41, digits=2)
    status.draw(StatusState("infeasible", message=message, fixes=(fix,), stale=True))
    reason = "the lowest point z_d must be below z₀ = 0.400 m"
    assert status.line.content == BOX.format(
        title=f"Infeasible: {reason}; lower z_d to 0.39 m",
        body=f'<b style="color:{RED}">Infeasible</b>: {reason}; lower z_d to 0.39 m'
        + SOURCE.format(source="the scene shows the last feasible motion, in grey"),
    )
    assert status.details.content == DETAILS.format(
        parts="<p>z_d = 0.410 m is not below z₀ = 0.400 m: raise δ₁ or lower z_d</p>"
    )
    assert status.text == (
        f"Infeasible: {reason}; lower z_d to 0.39 m\nthe scene shows the last feasible motion, in grey\n"
        "z_d = 0.410 m is not below z₀ = 0.400 m: raise δ₁ or lower z_d"
    )
    assert [(b.label, b.disabled) for b in status.fix_buttons] == [
        ("Apply: lower z_d to 0.39 m", False),
        ("No one-parameter fix found", True),
    ]
    assert not status.fix_buttons[1].visible and status.fix_spacers[0].visible  # no second fix: its place kept
    status.fix_buttons[1].value = True  # the empty slot: nothing happens
    assert clicked == []
    status.fix_buttons[0].value = True  # a click
    assert clicked == [fix]


@pytest.mark.parametrize(
    ("state", "label"),
    [
        (StatusState("feasible"), "No change needed"),
        (StatusState("warnings", warnings=("the trunk pitches 6.4° in support",)), "No one-parameter fix found"),
        (
            StatusState("limits", limits=(LimitRatio("l_knee_pitch velocity", 13.6, 10.0, "rad/s", 1.36, 2.1),)),
            "No one-parameter fix found",
        ),
        (StatusState("infeasible", message="m", final=False, rate_hz=50.0), "Fixes follow the full check"),
        (StatusState("infeasible", message="m", searching=True), "Searching for a one-parameter fix…"),
        (StatusState("infeasible", message="m", searching=False), "No one-parameter fix found"),
    ],
)
def test_an_empty_fix_button_says_why_it_is_empty(status: Status, state: StatusState, label: str) -> None:
    status.draw(state)
    assert [(b.label, b.disabled) for b in status.fix_buttons] == [(label, True)] * 2


def test_the_symbols_replace_whole_words_only_and_quotes_are_escaped_in_the_title(status: Status) -> None:
    status.draw(StatusState("warnings", warnings=('delta_1 and z0 "near" z0x or my_delta_1',)))
    body = "δ₁ and z₀ &quot;near&quot; z0x or my_delta_1"
    title = "delta_1 and z0 &quot;near&quot; z0x or my_delta_1"
    assert status.line.content == BOX.format(
        title=f"Feasible with warnings: {title}",
        body=f'<b style="color:{GREEN}">Feasible with warnings</b>: {body}' + SOURCE.format(source="full check"),
    )


def test_two_fixes_fill_both_buttons_and_each_applies_its_own(status: Status, clicked: list[Fix]) -> None:
    fixes = (Fix("z_d", 0.349, 0.3), Fix("delta_1", 0.9, 1.2, digits=2))
    status.draw(StatusState("infeasible", message="m", fixes=fixes))
    line = "Infeasible: m; raise z_d to 0.349 m or lower δ₁ to 0.90 Hz"
    assert status.line.content == BOX.format(
        title=line,
        body=f'<b style="color:{RED}">Infeasible</b>: m; raise z_d to 0.349 m or lower δ₁ to 0.90 Hz'
        + SOURCE.format(source="full check"),
    )
    assert [(b.label, b.disabled) for b in status.fix_buttons] == [
        ("Apply: raise z_d to 0.349 m", False),
        ("Apply: lower δ₁ to 0.90 Hz", False),
    ]
    assert status.fix_buttons[1].visible and not status.fix_spacers[0].visible  # a second fix: its button shows
    status.fix_buttons[1].value = True
    status.fix_buttons[0].value = True
    assert clicked == [fixes[1], fixes[0]]
    status.draw(StatusState("feasible"))  # the fixes are gone with the state that had them
    assert [(b.label, b.disabled) for b in status.fix_buttons] == [
        ("No change needed", True),
        ("No change needed", True),
    ]
    assert not status.fix_buttons[1].visible and status.fix_spacers[0].visible
    status.fix_buttons[0].value = True
    assert clicked == [fixes[1], fixes[0]]


def _folder(server: viser.ViserServer, handle: Any) -> Any:
    """The props of the folder that holds ``handle`` (viser keeps the GUI tree by container id)."""
    folder: Any = server.gui._container_handle_from_uuid[handle._impl.parent_container_id]
    return folder._impl.props


def test_the_panel_s_folders_and_buttons(server: viser.ViserServer, status: Status) -> None:
    status_folder, details = _folder(server, status.line), _folder(server, status.details)
    assert (status_folder.label, status_folder.expand_by_default) == ("Status", True)
    assert (details.label, details.expand_by_default) == ("Details", False)  # the detail starts collapsed
    assert status.derived is not None and _folder(server, status.derived).label == "Derived values"
    assert [_folder(server, b).label for b in status.fix_buttons] == ["Status", "Status"]
    assert all("icon-tabler-wand" in cast(Any, b)._impl.props._icon_html for b in status.fix_buttons)


def test_a_panel_without_a_fix_handler_ignores_the_click(server: viser.ViserServer) -> None:
    panel = Status(server.gui)
    panel.draw(StatusState("infeasible", message="m", fixes=(Fix("z_d", 0.349, 0.3),)))
    panel.fix_buttons[0].value = True  # no error
    assert panel.state.fixes == (Fix("z_d", 0.349, 0.3),)


# -- the derived values ---------------------------------------------------------------------------------------------


def _derived_view(
    final: bool = True, extra: dict[str, float] | None = None, zmp_x: float | None = None, chosen: bool = False
) -> DesignView:
    derived = SimpleNamespace(
        omega=5.4321, zdot0=-0.61234, T_s=0.4567, T_f=0.2, z_d=0.35049, delta_1=0.86449, z_star=0.33333,
        apex=0.1, t_mx_abs=0.22835, x0=-0.01143, note="delta_1 = 0.8645 Hz is derived; z0 stays",
    )  # fmt: skip
    hops = (
        SimpleNamespace(kind="hop", index=1, X_zmp_in_sole=0.0123),
        SimpleNamespace(kind="hop", index=2, X_zmp_in_sole=-0.00049),
        SimpleNamespace(kind="landing", index=3, X_zmp_in_sole=math.nan),
    )
    if extra is None:
        extra = {
            "touchdown_force": 205.61,
            "max_deflection": 0.1234,
            "max_deflection_allowed": 0.2,
            "elastic_energy": 1.5,
        }
    params = SimpleNamespace(x0=None, zmp_x=zmp_x, sole_centre=0.005)
    plan = SimpleNamespace(derived=derived, hops=hops, params=params)
    fake = SimpleNamespace(plan=plan, extra=extra, final=final, design=SimpleNamespace(zmp_chosen=chosen))
    return cast(DesignView, fake)


TABLE = (
    "| quantity | value |\n|---|---|\n"
    "| ω | 5.432 rad/s |\n| ż₀ | -0.612 m/s |\n| T_s | 0.457 s |\n| T_f | 0.200 s |\n| z_d | 0.350 m |\n"
    "| δ₁ | 0.864 Hz |\n| g/ω² | 0.333 m |\n| apex | 100.0 mm |\n| t_mx | 0.228 s |\n| x0 (derived) | -0.011 m |\n"
    "| X_zmp hop 1 | 0.012 m |\n| X_zmp hop 2 | 0.000 m |\n| X_zmp landing | – |\n"
    "| touch-down force | 205.6 N |\n| max spring deflection | 7.07° of 11.46° allowed (0.123 of 0.200 rad) |\n"
    "| elastic energy | 1.500 J |"
)
NOTE = "\n\nδ₁ = 0.8645 Hz is derived; z₀ stays"


def test_the_derived_values_are_a_table_with_units_and_the_note_in_symbols(status: Status) -> None:
    status.draw_derived(_derived_view())
    assert status.derived is not None and status.derived.content == TABLE + NOTE


@pytest.mark.parametrize(
    ("zmp_x", "chosen", "row"),
    [
        (
            0.0152,
            True,
            "0.0152 m: 10.2 mm ahead of the sole's centre (chosen: at the sole's centre the design was not clean)",
        ),
        (-0.0052, False, "-0.0052 m: 10.2 mm behind the sole's centre (given)"),
    ],
)
def test_a_zmp_away_from_the_sole_s_centre_is_a_row_saying_whose_choice(
    status: Status, zmp_x: float, chosen: bool, row: str
) -> None:
    status.draw_derived(_derived_view(zmp_x=zmp_x, chosen=chosen))
    landing = "| X_zmp landing | – |\n"
    assert status.derived is not None
    assert status.derived.content == TABLE.replace(landing, landing + f"| zmp_x | {row} |\n") + NOTE


def test_a_preview_s_note_says_so(status: Status) -> None:
    status.draw_derived(_derived_view(final=False))
    assert status.derived is not None and status.derived.content == TABLE + NOTE + " (preview)"


def test_missing_figures_show_as_a_dash(status: Status) -> None:
    status.draw_derived(_derived_view(extra={}))
    assert status.derived is not None
    assert status.derived.content.endswith(
        "| touch-down force | – |\n| max spring deflection | – of – allowed |\n| elastic energy | – |" + NOTE
    )


def test_the_table_is_tagged_while_the_scene_shows_the_last_feasible_design(status: Status) -> None:
    status.draw(StatusState("feasible"))
    assert status.derived is not None and status.derived.content == ""  # no table yet: nothing written
    status.draw_derived(_derived_view())
    status.draw(StatusState("infeasible", message="m", stale=True))
    assert status.derived.content == "**(last feasible design)**\n\n" + TABLE + NOTE
    status.draw(StatusState("feasible"))
    assert status.derived.content == TABLE + NOTE


def test_without_a_derived_panel_the_table_is_kept_for_later(server: viser.ViserServer) -> None:
    panel = Status(server.gui)
    panel.draw_derived(_derived_view())  # nothing to write to yet, and no error
    panel.draw(StatusState("feasible"))
    assert panel.derived is None
    panel.add_derived_panel(server.gui)
    assert panel.derived is not None and panel.derived.content == ""
    panel.draw(StatusState("feasible"))
    assert panel.derived.content == TABLE + NOTE


def test_a_real_design_s_derived_values_are_drawn_from_its_plan(status: Status) -> None:
    # The stand-ins above read the attributes a real view has: one real design, drawn the same way.
    biped = robot.load("compliant_biped")
    view = compute_view(for_robot(preset("default").replace(hops=2), biped), biped, 100.0, final=True)
    status.draw_derived(view)
    d = view.plan.derived
    content = status.derived.content if status.derived is not None else ""
    rows: list[tuple[str, Any]] = [
        ("ω", fmt(d.omega, "rad/s")),
        ("T_s", fmt(d.T_s, "s")),
        ("apex", f"{1000 * d.apex:.1f} mm"),
        ("X_zmp hop 1", fmt(view.plan.hops[0].X_zmp_in_sole, "m")),
        ("X_zmp landing", fmt(view.plan.hops[-1].X_zmp_in_sole, "m")),
        ("touch-down force", f"{view.dynamics.touchdown_force:.1f} N"),
    ]
    for label, value in rows:
        assert f"| {label} | {value} |" in content, label
    assert [h.kind for h in view.plan.hops][-1] == "landing" and len(view.plan.hops) == 3
    assert "nan" not in content.lower()


def test_a_broken_torque_limit_is_a_limit_not_a_warning() -> None:
    """TALOS' former preset breaks torso_2_joint's 78 N m: "exceeds limits", the torque the worst ratio."""
    talos = robot.load("talos")
    former = {"z0": 0.85, "z_d": 0.78, "delta_1": 0.62, "v_m": 0.05, "x0": 0.005, "hops": 2, "derive": "T_f"}
    params = for_robot(preset("default").replace(**former), talos)
    view = compute_view(params, talos, 200.0, final=True)
    worst = view.design.worst_limit
    assert worst is not None and worst.kind == "torque"
    warnings, limits = split_warnings(view)
    assert limits and limits[0].what == f"{worst.joint} torque" and limits[0].ratio == pytest.approx(worst.ratio)
    assert limits[0].unit == "N m" and limits[0].limit == pytest.approx(worst.limit)
    assert not [w for w in warnings if "N m, beyond its" in w]  # not also listed as a warning
