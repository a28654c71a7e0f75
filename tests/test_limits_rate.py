"""A design exported coarser than 1 kHz is read at 1 kHz for its limits (core.pipeline's ``limits_rate_hz``).

`--set z0=0.408 --set z_d=0.378` needs 10.15 rad/s at the knee (limit 10) for 1 ms around t = 0.873 s: its 200 Hz
samples miss the peak, and the file was "feasible" while the motion it holds exceeds the limit.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import robot
from app.cli import main
from core import design_params
from core.dynamics.rigid import check_dynamics
from core.pipeline import LIMITS_RATE_HZ, design_hop
from core.plan.params import HopParams
from core.refs.joint_refs import compute_joint_references
from core.verdict import trunk_pitch, worst_limit
from robot.errors import JointLimitExceeded

#: The default preset at z0 0.408, z_d 0.378, with x0 = 0 as it was found (a derived x0 moves its knee peak to 10.0 rad/s).
BETWEEN = ["--set", "z0=0.408", "--set", "z_d=0.378", "--set", "x0=0"]


@pytest.fixture(scope="module")
def between(biped: robot.Robot) -> HopParams:
    return design_params(biped, "default", None, ["z0=0.408", "z_d=0.378", "x0=0"])


def test_a_speed_peak_between_200_hz_samples_decides_the_verdict(biped: robot.Robot, between: HopParams) -> None:
    coarse = design_hop(between, biped, rate_hz=200.0)
    read = design_hop(between, biped, rate_hz=200.0, limits_rate_hz=LIMITS_RATE_HZ)
    fine = design_hop(between, biped, rate_hz=1000.0)
    assert coarse.worst_limit is None  # what the 200 Hz samples alone say
    assert read.verdict == fine.verdict == "exceeds limits"
    assert read.worst_limit == fine.worst_limit  # the same motion: L_y designed at 200 Hz for both
    assert read.worst_limit is not None and (read.worst_limit.joint, read.worst_limit.kind) == ("l_knee_pitch", "speed")
    assert read.trunk == fine.trunk and read.clearances == fine.clearances
    # Both readings: the fine one's warnings, then the file's own that it lacks, marked with the file's rate.
    assert read.warnings[: len(fine.warnings)] == fine.warnings
    own = [w for w in coarse.warnings if w not in fine.warnings]
    assert read.warnings[len(fine.warnings) :] == tuple(f"at the file's 200 Hz: {w}" for w in own)
    np.testing.assert_array_equal(read.refs.joint_positions, coarse.refs.joint_positions)  # the file stays 200 Hz
    np.testing.assert_array_equal(read.dynamics.joint_torques, coarse.dynamics.joint_torques)  # and the dynamics
    assert (
        "limits also read on the same motion at 1000 Hz, between the 200 Hz samples (the trunk and clearance above "
        "are that reading's)" in read.report
    )
    assert read.report.endswith("\n".join(f"  - {w}" for w in read.warnings))
    assert f"exceeds limits: {fine.worst_limit} ({len(read.warnings)} warning(s)):" in read.report
    with pytest.raises(JointLimitExceeded, match=r"^exceeds limits: l_knee_pitch speed 10\.2 of 10\.0 rad/s, 1\.015×"):
        design_hop(between, biped, rate_hz=200.0, strict=True, limits_rate_hz=LIMITS_RATE_HZ)


def test_a_50_hz_design_is_read_on_its_own_motion_at_1_khz(biped: robot.Robot) -> None:
    """Below the L_y design's 200 Hz the profile is designed at the export's rate: the reading at 1 kHz is of that
    profile (the file's motion), not of the 1 kHz design's; cross-checked by integrating its plan at 1 kHz."""
    params = design_params(biped, "default")
    read = design_hop(params, biped, rate_hz=50.0, limits_rate_hz=LIMITS_RATE_HZ)
    refs = compute_joint_references(read.plan, biped, 1000.0)
    assert read.trunk == trunk_pitch(read.plan, refs)
    assert read.worst_limit == worst_limit(biped, refs, check_dynamics(read.plan, refs, biped))
    assert len(read.refs) == len(design_hop(params, biped, rate_hz=50.0).refs)


def test_what_the_file_itself_shows_is_kept_beside_the_finer_reading(biped: robot.Robot) -> None:
    """`default` at 100 Hz: its references pitch the trunk 5.5° in support (the L_y designed at 100 Hz, one round
    of the correction), its 1 kHz reading 4.9°: the file's own warning stays, and so does its verdict."""
    params = design_params(biped, "default")
    coarse = design_hop(params, biped, rate_hz=100.0)
    read = design_hop(params, biped, rate_hz=100.0, limits_rate_hz=LIMITS_RATE_HZ)
    trunk = [w for w in coarse.warnings if w.startswith("the trunk pitches")]
    assert trunk, coarse.warnings  # the case this test is about
    assert all(f"at the file's 100 Hz: {w}" in read.warnings or w in read.warnings for w in coarse.warnings)
    assert read.verdict == "feasible with warnings" and read.worst_limit == coarse.worst_limit


def test_the_worse_limit_of_the_two_readings_is_the_verdict(biped: robot.Robot, between: HopParams) -> None:
    """The ratio shown is the largest of either reading: the file's where its samples break more."""
    from core.pipeline import _read_from

    coarse = design_hop(between, biped, rate_hz=200.0)
    fine = design_hop(between, biped, rate_hz=1000.0)
    assert fine.worst_limit is not None
    worse = replace(fine.worst_limit, ratio=2.0 * fine.worst_limit.ratio)
    read = _read_from(replace(coarse, worst_limit=worse), fine)
    assert read.worst_limit == worse and read.verdict == "exceeds limits"
    read = _read_from(coarse, fine)
    assert read.worst_limit == fine.worst_limit


def test_no_finer_reading_at_or_above_the_rate(biped: robot.Robot, between: HopParams) -> None:
    at = design_hop(between, biped, rate_hz=1000.0)
    again = design_hop(between, biped, rate_hz=1000.0, limits_rate_hz=200.0)
    assert (again.report, again.warnings, again.worst_limit) == (at.report, at.warnings, at.worst_limit)
    assert "read on the same motion" not in at.report


def test_the_command_line_reads_a_coarse_export_at_1_khz(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--rate", "200", *BETWEEN]) == 0
    printed = capsys.readouterr().out
    assert "exceeds limits: l_knee_pitch speed 10.2 of 10.0 rad/s, 1.015× at t = 0.873 s" in printed
    meta = json.loads((out / "refs.json").read_text())
    assert meta["rate_hz"] == 200.0 and meta["verdict"] == "exceeds limits"
    # What the 1 kHz reading found is in the file too, each violation with the rate it was read at: a script that
    # gates on limit_violations does not pass it (its 200 Hz samples alone break nothing).
    assert meta["limits_read_at_hz"] == 1000.0
    assert {(v["joint"], v["kind"], v["rate_hz"]) for v in meta["limit_violations"]} == {
        ("l_knee_pitch", "velocity", 1000.0),
        ("r_knee_pitch", "velocity", 1000.0),
    }
    assert main(["export", "--out", str(tmp_path / "fine"), *BETWEEN]) == 0
    fine = json.loads((tmp_path / "fine" / "refs.json").read_text())
    assert fine["limits_read_at_hz"] is None and {v["rate_hz"] for v in fine["limit_violations"]} == {1000.0}
    assert main(["check", "--strict", "--rate", "200", *BETWEEN]) == 2
    assert "1.015×" in capsys.readouterr().err


def test_a_refusal_of_the_finer_reading_says_which_rate(
    biped: robot.Robot, between: HopParams, monkeypatch: pytest.MonkeyPatch
) -> None:
    import core.pipeline as pipeline
    from robot.errors import SingularPosture

    real = pipeline.compute_joint_references

    def singular_at_1_khz(plan, robot, rate_hz, method="feedback"):  # type: ignore[no-untyped-def]
        if rate_hz == LIMITS_RATE_HZ:
            raise SingularPosture("the momentum matrix M is singular at t = 1.000 s")
        return real(plan, robot, rate_hz, method)

    monkeypatch.setattr(pipeline, "compute_joint_references", singular_at_1_khz)
    with pytest.raises(SingularPosture) as caught:
        design_hop(between, biped, rate_hz=200.0, limits_rate_hz=LIMITS_RATE_HZ)
    assert (
        str(caught.value) == "read at 1000 Hz along the same motion: the momentum matrix M is singular at t = 1.000 s"
    )
    assert design_hop(between, biped, rate_hz=200.0).worst_limit is None  # without the reading: made at 200 Hz


def test_an_export_checked_again_is_checked_at_its_own_rate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`check --params out/refs.json` used 1 kHz whatever the export's rate: `default` exported at 100 Hz with a
    warning came back "feasible". Without --rate it is now checked at the rate refs.json records."""
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--rate", "100"]) == 0
    recorded = json.loads((out / "refs.json").read_text())
    capsys.readouterr()
    assert main(["check", "--params", str(out / "refs.json")]) == 0
    again = capsys.readouterr().out
    assert "joint references (feedback, 100 Hz, " in again
    assert f"\n{recorded['verdict']} ({len(recorded['warnings'])}):\n" in again
    assert all(f"  - {w}\n" in again for w in recorded["warnings"])
    assert main(["check", "--params", str(out / "refs.json"), "--rate", "1000"]) == 0
    assert "joint references (feedback, 1000 Hz, " in capsys.readouterr().out  # a given --rate wins
    recorded["rate_hz"] = "fast"
    (out / "refs.json").write_text(json.dumps(recorded))
    assert main(["check", "--params", str(out / "refs.json")]) == 2
    assert capsys.readouterr().err.startswith(f"hop-designer check: {out / 'refs.json'}: rate_hz: ")
