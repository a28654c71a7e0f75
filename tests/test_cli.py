"""The command line's contract: library errors are one line and status 2; a bug is one line and status 3."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

import app.cli as cli
from app.commands import check


def test_library_errors_are_one_line_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["check", "--set", "sole_x=0.1"]) == 2
    assert capsys.readouterr().err == "hop-designer check: sole_x must be (back, front) [m], got 0.1\n"
    assert cli.main(["check", "--params", "/nonexistent/design.json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hop-designer check: ") and err.count("\n") == 1 and "Traceback" not in err


def test_an_unexpected_failure_is_one_line_with_status_3(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken(_args: argparse.Namespace) -> int:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(check, "run", broken)
    monkeypatch.delenv("HOP_DESIGNER_DEBUG", raising=False)
    assert cli.main(["check"]) == 3
    assert capsys.readouterr().err == (
        "hop-designer check: unexpected failure (float division by zero); this is a bug, please report it "
        "(HOP_DESIGNER_DEBUG=1 prints the details)\n"
    )
    monkeypatch.setenv("HOP_DESIGNER_DEBUG", "1")
    assert cli.main(["check"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_help_lists_every_command_and_names_serve_the_default(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # That `hop-designer` alone serves: tests/test_serve.py.
    monkeypatch.setenv("COLUMNS", "200")  # one line per command
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for name in ("serve", "check", "export", "resonance", "identify", "simulate-chirp"):
        assert re.search(rf"^    {name}\s+\S", out, re.MULTILINE), name
    assert "Serve the web hop designer (the default when no command is given)." in out


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("mass=1000", "mass = 1000 kg: the mass is the robot's, 18.042 kg from its URDF; it cannot be set here"),
        (
            "sole_x=[-0.1,0.1]",
            "sole_x = (-0.1, 0.1) m: the sole is the robot's, (-0.085, 0.085) m from its robot.toml; it cannot be set here",
        ),
        (
            "g=9.0",
            "g = 9 m/s²: the robot's dynamics use 9.81 m/s² (its Pinocchio model); a plan for another g is not the "
            "motion they check (its flights would need an outside force); set g = 9.81",
        ),
    ],
)
def test_the_robot_s_own_numbers_are_refused_not_silently_replaced(
    assignment: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """The mass and the sole were replaced by the robot's without a word; a g of the plan's own was planned, and
    the dynamics (at 9.81) then found a flight that needs 14.6 N from outside, and called it feasible."""
    assert cli.main(["check", "--set", assignment]) == 2
    assert capsys.readouterr().err == f"hop-designer check: {message}\n"


@pytest.mark.parametrize(
    ("assignments", "name", "value"),
    [(["z0=0.46"], "z0", "0.4600"), (["z0=5", "z_d=4.9"], "z0", "5.0000"), (["z_d=0.2"], "z_d", "0.2000")],
)
def test_a_height_out_of_the_legs_reach_is_named_before_the_plan_speaks(
    assignments: list[str], name: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """z0 = 0.46 m used to be refused as "swing_height = 1.132 m lies outside [0, 1] m" (a value nobody set),
    z0 = 5 m as feet leaving the ground in the start-up: the reach is checked first."""
    args = ["check"] + [item for a in assignments for item in ("--set", a)]
    assert cli.main(args) == 2
    assert capsys.readouterr().err == (
        f"hop-designer check: {name} = {value} m is out of reach of compliant_biped: its CoM reaches "
        "[0.2359, 0.4360] m over the sole with the trunk upright\n"
    )


def test_a_derived_z_d_out_of_reach_is_refused_as_a_given_one_and_its_t_f_advice_works(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A trial's derived z_d 0.33 m below the reach exported as "exceeds limits" where a given one is refused."""
    design = ["--set", "delta_1=1.2", "--set", "z0=0.38", "--set", "derive=z_d", "--rate", "200"]
    assert cli.main(["check", *design, "--set", "T_f=0.31"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "hop-designer check: the derived z_d = 0.2211 m is out of reach of compliant_biped: its CoM reaches "
        "[0.2359, 0.4360] m over the sole with the trunk upright; a T_f of at most 0.303 s (now 0.310 s) raises it "
        "there\n"
    )
    advised = re.search(r"at most (\d\.\d+) s", err)
    assert advised is not None
    cli.main(["check", *design, "--set", f"T_f={advised.group(1)}"])  # it plans: a verdict, not the refusal
    out, err = capsys.readouterr()
    assert "z_d = 0.2372 m is derived" in out and "out of reach" not in err, err


def test_a_reader_that_leaves_early_ends_the_command_without_a_message() -> None:
    """``hop-designer check | head -1`` printed "hop-designer check: [Errno 32] Broken pipe"."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "check", "--rate", "200", "--drift"],  # the drift: more printed later
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.readline().startswith(b"robot compliant_biped")
    proc.stdout.close()  # the reader leaves before the report
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and err == ""


def test_check_prints_the_parameters_it_checked(capsys: pytest.CaptureFixture[str]) -> None:
    """A robot's derived default or a design file's values are otherwise visible nowhere in the report."""
    assert (
        cli.main(["check", "--rate", "200", "--set", "derive=z_d", "--set", "T_f=0.1", "--set", "L_y_mode=given"]) == 0
    )
    assert capsys.readouterr().out.splitlines()[1] == (
        "parameters: z0 = 0.3800 m, z_d derived, v_m = 0.0500 m/s, t_mx = 0.500 × T_s, T_f = 0.1000 s, "
        "δ₁ = 1.0396 Hz, hops = 3, x0 derived, L_y = 0"
    )


@pytest.mark.parametrize(
    ("assignments", "design_hz", "words"),
    [
        ([], "1.0396", "1.00× it, at resonance"),  # the default: the model's δ₁ at the paper's x₀, 0.06 % lower
        (["delta_1=0.95"], "0.9500", "0.91× it, below resonance"),
        (["delta_1=1.3"], "1.3000", "1.25× it, above resonance"),
        (["derive=delta_1", "T_f=0.1"], "0.9754", "0.94× it, below resonance"),  # the derived δ₁, not the given
    ],
)
def test_check_says_how_the_design_s_delta_1_stands_to_the_model_s(
    capsys: pytest.CaptureFixture[str], assignments: list[str], design_hz: str, words: str
) -> None:
    """The paper hops at resonance: ``check`` reads the model's δ₁ where ``resonance`` does, at the design's z0 and
    stance (a derived x0 puts hop 1's ZMP, and so the CoM, over the sole's centre), and says how far off it is."""
    sets = [arg for a in assignments for arg in ("--set", a)]
    assert cli.main(["check", "--rate", "200", *sets]) == 0
    line = capsys.readouterr().out.splitlines()[2]
    assert cli.main(["resonance", "--z0", "0.38", "--com-x", "0"]) == 0
    model = re.search(r"δ1 = (\d\.\d{4}) Hz", capsys.readouterr().out)
    assert model is not None and model.group(1) == "1.0402"
    assert line == (
        "resonance: the model's δ₁ at z0 = 0.3800 m, CoM x = +0.0000 m in the sole frame is 1.0402 Hz; "
        f"the design's {design_hz} Hz is {words}"
    )


def test_check_says_why_the_model_s_delta_1_is_not_available() -> None:
    import robot
    from core import HopParams

    line = check.resonance_line(robot.load("compliant_biped"), HopParams(z0=0.5, x0=0.0), 1.0)
    assert line == (
        "resonance: the model's δ₁ at z0 = 0.5000 m, CoM x = +0.0000 m in the sole frame is not available (CoM target "
        "(x=0.0000 m, z=0.5000 m, trunk pitch=0.0000 rad) is out of reach of compliant_biped; reachable CoM z at that "
        "x and pitch: [0.2359, 0.4360] m)"
    )


def test_l_y_0_is_the_paper_s_zero_momentum_on_the_command_line_and_in_a_design_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The report says "L_y = 0"; ``--set L_y=0`` says the same (it was refused: "L_y must be a list of [time,
    value] pairs, got 0"), and designs what ``L_y_mode=given`` without knots designs, byte for byte."""
    assert cli.main(["check", "--rate", "200", "--set", "L_y_mode=given"]) == 0
    given = capsys.readouterr().out
    assert ", L_y = 0\n" in given.splitlines(keepends=True)[1]
    for zero in ("L_y=0", "L_y=0.0"):
        assert cli.main(["check", "--rate", "200", "--set", zero]) == 0
        assert capsys.readouterr().out == given
    design = tmp_path / "design.json"
    design.write_text('{"L_y": 0}')
    assert cli.main(["check", "--rate", "200", "--params", str(design)]) == 0
    assert capsys.readouterr().out == given


@pytest.mark.parametrize(
    ("values", "message"),
    [
        (
            {"L_y": 0.5},
            "L_y = 0.5 kg·m²/s: a constant L_y other than 0 is not 0 at rest, where the robot stands still; give "
            "L_y=0 (the paper's) or [time [s], L_y [kg·m²/s]] knots with L_y_mode=given",
        ),
        (
            {"L_y": 0, "L_y_mode": "upright"},
            "L_y = 0 (the paper's) and L_y_mode = 'upright', which designs L_y itself: give one of them",
        ),
        ({"L_y": True}, "L_y must be a list of [time, value] pairs, got True"),
        (
            {"L_y": 0, "L_y_mode": "Given"},
            "L_y_mode = 'Given' is not one of upright, given (for the paper's L_y = 0, give L_y=0)",
        ),
    ],
)
def test_a_number_for_l_y_other_than_the_paper_s_0_is_refused(values: dict[str, object], message: str) -> None:
    import numpy as np

    from core import HopParams
    from robot.errors import InvalidParameter

    for zero in (0, 0.0, -0.0, np.int64(0), np.float32(0.0)):  # numpy's numbers too, as for every other parameter
        assert HopParams.from_dict({"L_y": zero}) == HopParams(L_y_mode="given")
    with pytest.raises(InvalidParameter) as info:
        HopParams.from_dict(values)
    assert str(info.value) == message


def test_resonance_reads_the_model_where_check_does_on_a_robot_whose_sole_is_not_centred(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """TALOS' sole centre lies 15 mm ahead of its sole frame: ``resonance`` read the model at x = 0 (1.2697 Hz),
    ``check`` (and the app's "Use model δ₁") at the design's stance, the sole's centre (1.2655 Hz)."""
    assert cli.main(["resonance", "--robot", "talos"]) == 0
    out = capsys.readouterr().out
    assert "CoM x 0.0150 m, z 0.7686 m" in out
    assert re.search(r"δ1 = (\d\.\d{4}) Hz", out) is not None
    assert cli.main(["check", "--robot", "talos", "--rate", "200"]) == 0
    line = capsys.readouterr().out.splitlines()[2]
    assert line.startswith("resonance: the model's δ₁ at z0 = 0.7686 m, CoM x = +0.0150 m in the sole frame is ")
    assert line.split(" is ")[1] == re.findall(r"δ1 = (\d\.\d{4} Hz)", out)[0] + "; the design's 0.7035 Hz"


def test_a_passed_motion_check_says_why_a_step_may_exceed_the_speed_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """The check passes a step beyond velocity limit × dt where the verdict lists that speed excursion; it said
    "passed (largest step 28.157 of velocity limit × dt" with nothing more."""
    note = "(beyond it where the verdict lists a speed excursion)"
    assert cli.main(["check", "--rate", "200", "--set", "v_m=0.35"]) == 0
    out = capsys.readouterr().out
    assert "\nexceeds limits: l_hip_pitch speed " in out
    step = re.search(r"independent motion check: passed \(largest step (\d+\.\d+) of velocity limit × dt (.*?),", out)
    assert step is not None and float(step.group(1)) > 1.0 and step.group(2) == note
    assert cli.main(["check", "--rate", "200"]) == 0
    assert note not in capsys.readouterr().out


def test_a_parameter_set_twice_is_refused_not_silently_overridden(capsys: pytest.CaptureFixture[str]) -> None:
    """``--set z0=0.3 --set z0=0.4`` checked z0 = 0.4 and said nothing of the 0.3."""
    assert cli.main(["check", "--set", "z0=0.3", "--set", "z0=0.4"]) == 2
    assert capsys.readouterr().err == "hop-designer check: z0 is set twice (0.3, then 0.4): give it once\n"


def test_resonance_notes_a_com_outside_the_sole(capsys: pytest.CaptureFixture[str]) -> None:
    """``--com-x 0.15`` is 65 mm ahead of the sole: the modes are printed, with the note that it would not stand."""
    assert cli.main(["resonance", "--com-x", "0.15"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[2] == (
        "note: CoM x 0.1500 m lies outside the sole [-0.085, 0.085] m: the robot would tip over there; the "
        "clamped-feet model gives its modes all the same"
    )
    assert cli.main(["resonance", "--com-x", "0.085"]) == 0  # on the edge: it stands
    assert "note:" not in capsys.readouterr().out


def test_check_says_the_model_s_first_mode_is_unstable_rather_than_nan(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Springs too soft to hold the posture: δ₁ is NaN, and the line read "nan Hz; … nan× it, above resonance"."""
    import math
    from types import SimpleNamespace

    monkeypatch.setattr(check, "resonance_frequencies", lambda *a, **k: SimpleNamespace(delta1=math.nan))
    assert cli.main(["check", "--rate", "200"]) == 0
    assert capsys.readouterr().out.splitlines()[2] == (
        "resonance: the model's first mode at z0 = 0.3800 m, CoM x = +0.0000 m in the sole frame is unstable (its "
        "springs do not hold the posture)"
    )


def test_a_design_file_that_gives_a_key_twice_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """JSON keeps the last of two equal keys: {"z0": 0.3, "z0": 0.38} was checked at 0.38 without a word."""
    design = tmp_path / "design.json"
    design.write_text('{"z0": 0.3, "z0": 0.38}')
    assert cli.main(["check", "--params", str(design)]) == 2
    assert capsys.readouterr().err == (
        f"hop-designer check: design file {design}: 'z0' is given twice (0.3, then 0.38): give it once\n"
    )


def _fixes(printed: str) -> list[tuple[str, str]]:
    """The ``--set KEY=VALUE`` of each fix that ``check --fixes`` printed."""
    (line,) = [line for line in printed.splitlines() if line.startswith("fixes")]
    assert line.startswith("fixes (searched at 50 Hz, each confirmed as check judges it at 1000 Hz): "), line
    return re.findall(r"\(--set (\w+)=([-.\d]+)\)", line)


def test_check_fixes_gives_the_app_s_confirmed_fixes_of_a_refusal_and_each_plans(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The paper's refusal advises its bounds ("raise z_d above 0.349 m"); z_d = 0.3491, just above, is refused (a
    singular M), and 0.350, the app's fix, fails the export's independent check, which a new user found.
    ``--fixes`` searches past the bounds with the pipeline, as the app does, and confirms each value as check
    judges it: each value it prints, set, passes check (here beyond the limits, as it says)."""
    assert cli.main(["check", "--preset", "paper", "--fixes"]) == 2
    out = capsys.readouterr()
    assert "raise z_d above 0.349 m or δ₁ above 0.911 Hz" in out.err  # the refusal itself, unchanged
    fixes = _fixes(out.out)
    assert [key for key, _ in fixes] == ["z_d", "delta_1"] and "(plans; exceeds limits)" in out.out
    for key, value in fixes:
        assert cli.main(["check", "--preset", "paper", "--set", f"{key}={value}"]) == 0, (key, value)
        assert "exceeds limits" in capsys.readouterr().out


def test_check_fixes_of_a_design_beyond_its_limits_searches_each_parameter_set(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """z_d set last, then z0 set before it, each get a clean fix: raise z_d to 0.357 m (0.356 m: the knee 1.03× its
    speed; the search's furthest scan point reaches it), lower z₀ to 0.386 m (the app, z₀ changed last, offers
    0.385 m: its search keeps every ZMP at the sole's centre, check places it)."""
    assert cli.main(["check", "--set", "z0=0.4", "--set", "z_d=0.32", "--fixes"]) == 0
    out = capsys.readouterr().out
    assert "exceeds limits: l_knee_pitch speed 13.4 of 10.0 rad/s" in out
    assert _fixes(out) == [("z_d", "0.357"), ("z0", "0.386")] and "(plans; exceeds limits)" not in out
    for fixed in (["z0=0.4", "z_d=0.357"], ["z0=0.386", "z_d=0.32"]):
        assert cli.main(["check", "--set", fixed[0], "--set", fixed[1]]) == 0
        assert "\nfeasible\n" in capsys.readouterr().out
    assert cli.main(["check", "--fixes"]) == 0  # a clean design: nothing to fix, nothing searched
    assert "fixes" not in capsys.readouterr().out
    # Warnings that are not limits (the trunk 6.5° in support): a fix keeps the limits, which this one keeps already.
    warned = ["--set", "delta_1=1.0279", "--set", "z0=0.34", "--set", "z_d=0.26", "--set", "v_m=0.08"]
    assert cli.main(["check", *warned, "--fixes"]) == 0
    out = capsys.readouterr().out
    assert "\nfeasible with warnings (2):" in out and "fixes" not in out
