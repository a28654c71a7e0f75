"""``hop-designer check`` and ``export`` through app.cli.main."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import robot
from app.cli import main
from core import design_params, preset
from core.export import render_export
from core.pipeline import LIMITS_RATE_HZ, design_hop


def test_export_writes_the_bytes_of_render_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--set", "hops=1", "--rate", "200"]) == 0
    r = robot.load("compliant_biped")
    design = design_hop(preset("default").replace(hops=1), r, rate_hz=200.0, limits_rate_hz=LIMITS_RATE_HZ)
    assert design.finer is not None  # read at 1 kHz too: its findings and violations are in refs.json
    expected = render_export(
        design.plan,
        design.refs,
        design.dynamics,
        r,
        findings=(design.verdict, design.warnings),
        finer=design.finer_reading,
    )
    assert {p.name: p.read_bytes() for p in out.iterdir()} == expected
    assert str(out / "refs.csv") in capsys.readouterr().out


def test_infeasible_paper_preset_exits_2_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--preset", "paper"]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hop-designer export: z_d = 0.300 m is below g/ω²")
    assert main(["check", "--preset", "paper"]) == 2


def test_check_prints_derived_values_and_the_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "--rate", "200", "--drift"]) == 0
    out = capsys.readouterr().out
    assert "derived: ω = 6.5320 rad/s" in out and "T_s = " in out
    assert "\nfeasible\n" in out  # the default preset is clean
    assert "joint references (feedback, 200 Hz" in out and "open-loop trapezoidal (eq. 29) drift" in out
    assert "true dynamics: ZMP inside the support polygon" in out


def test_params_file_and_assignments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "design.json"
    path.write_text(json.dumps({"format": "hop-designer-design/1", "params": {"hops": 1, "z_d": 0.37}}))
    assert main(["check", "--params", str(path), "--set", "v_m=0.01", "--rate", "200"]) == 0
    assert "z_d = 0.3700 m" in capsys.readouterr().out
    assert main(["check", "--set", "bogus=1"]) == 2
    assert "unknown parameter bogus; valid keys: z0" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["check", "export"])
def test_strict_refuses_limit_violations(tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str) -> None:
    # The paper's comparison at 1.25 of the model's δ₁: its knee needs more than its 10 rad/s in support.
    biped = robot.load("compliant_biped")
    worst = design_hop(design_params(biped, "non-resonant").replace(hops=1), biped, 1000.0).worst_limit
    assert worst is not None and (worst.joint, worst.kind, worst.limit) == ("l_knee_pitch", "speed", 10.0)
    assert worst.ratio > 1.2
    fast = ["--preset", "non-resonant", "--set", "hops=1", "--rate", "1000", "--strict"]  # 200 Hz: too coarse
    extra = ["--out", str(tmp_path / "out")] if command == "export" else []
    assert main([command, *extra, *fast]) == 2
    err = capsys.readouterr().err
    assert f"exceeds limits: {worst} (" in err
    assert not (tmp_path / "out").exists()
    extra = ["--out", str(tmp_path / "loose")] if command == "export" else []
    assert main([command, *extra, *fast[:-1]]) == 0  # without --strict: reported, not refused
    assert f"exceeds limits: {worst}" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["check", "export"])
def test_a_rate_below_the_minimum_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str) -> None:
    extra = ["--out", str(tmp_path / "out")] if command == "export" else []
    assert main([command, *extra, "--set", "hops=1", "--rate", "20"]) == 2
    assert "rate = 20 Hz is below the minimum 50 Hz" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_refs_json_carries_the_verdict_and_every_warning_that_check_prints(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The trunk's warnings (made by the pipeline, not by the plan, the limits or the dynamics) reach the file.

    The paper's experiment with its ZMP held at the sole's centre (``zmp_x=0``): the trunk pitches 5.5°.
    """
    out = tmp_path / "out"
    centred = ["--preset", "paper-model", "--set", "zmp_x=0", "--rate", "200"]
    assert main(["export", "--out", str(out), *centred]) == 0
    meta = json.loads((out / "refs.json").read_text())
    capsys.readouterr()
    assert main(["check", *centred]) == 0
    printed = [line[4:] for line in capsys.readouterr().out.splitlines() if line.startswith("  - ")]
    assert meta["verdict"] == "feasible with warnings"
    assert meta["warnings"] == printed and any(w.startswith("the trunk pitches") for w in printed)


def test_an_export_s_refs_json_is_a_design_file_of_its_design(tmp_path: Path) -> None:
    """``--params DIR/refs.json`` designs what was exported (it failed: "unknown parameter accuracy, derived, …")."""
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--set", "v_m=0.03", "--set", "hops=2", "--rate", "200"]) == 0
    from app.commands._design_args import _read_params

    r = robot.load("compliant_biped")
    again = design_params(r, "default", _read_params(out / "refs.json"))
    assert again == design_params(r, "default", None, ("v_m=0.03", "hops=2"))


def test_an_export_for_another_robot_is_not_checked_on_the_default_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``check --params refs.json`` without ``--robot`` used the default robot: the message names the one to give."""
    import shutil

    from robot._load import ROBOTS_DIR

    shutil.copytree(ROBOTS_DIR / "compliant_biped", tmp_path / "bot")
    description = (tmp_path / "bot" / "robot.toml").resolve()
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--robot", str(description), "--set", "hops=1", "--rate", "200"]) == 0
    capsys.readouterr()
    refs = out / "refs.json"
    for command in (["check", "--params", str(refs)], ["simulate", "--refs", str(out), "--out", str(tmp_path / "s")]):
        assert main([*command, "--rate", "200"] if command[0] == "check" else command) == 2
        where = refs if command[0] == "check" else out / "refs.json"
        assert (
            capsys.readouterr()
            .err.strip()
            .endswith(
                f"{where} was made for robot 'compliant_biped' ({description}), not the default compliant_biped: give "
                f"--robot {description} (or --robot compliant_biped to use the default anyway)"
            )
        )
    assert main(["check", "--params", str(refs), "--rate", "200", "--robot", str(description)]) == 0  # the advice


def test_an_export_whose_recorded_robot_is_not_here_is_judged_by_its_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The default robot's export from another checkout is the default robot's; a bundled robot's name is advised."""
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--set", "hops=1", "--rate", "200"]) == 0
    refs = out / "refs.json"
    meta = json.loads(refs.read_text())
    meta["robot"]["description"] = "/home/alice/hop-designer/robot/compliant_biped/robot.toml"
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(meta))
    capsys.readouterr()
    assert main(["check", "--params", str(moved), "--rate", "200"]) == 0  # another checkout's default robot
    meta["robot"]["name"], meta["robot"]["description"] = "talos", "/home/alice/robot/talos/robot.toml"
    other = tmp_path / "other.json"
    other.write_text(json.dumps(meta))
    capsys.readouterr()
    assert main(["check", "--params", str(other), "--rate", "200"]) == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith(
            f"{other} was made for robot 'talos' (/home/alice/robot/talos/robot.toml), not the default compliant_biped: "
            "give --robot talos (or --robot compliant_biped to use the default anyway)"
        )
    )
