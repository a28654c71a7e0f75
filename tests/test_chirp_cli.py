"""The resonance, simulate-chirp and identify commands end to end through app.cli.main."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.cli import main
from core.resonance.chirp_log import read_chirp_log

STATIC = Path(__file__).resolve().parents[1] / "static" / "example_chirp_log.csv"


def test_resonance_prints_delta1_and_delta2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["resonance", "--z0", "0.36", "--com-x", "0.005"]) == 0
    out = capsys.readouterr().out
    assert "δ1 = 1.1205 Hz" in out
    assert "δ2 = 10.0001 Hz" in out
    assert "springs (ankle) [N m/rad]: l_ankle_pitch 82.29, r_ankle_pitch 82.29" in out


def test_simulate_then_identify_with_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log.csv"
    png = tmp_path / "plot.png"
    assert (
        main(
            [
                "simulate-chirp",
                "--out",
                str(log),
                "--simulator",
                "linear",
                "--duration",
                "20",
                "--seed",
                "2",
                "--z0",
                "0.36",
                "--com-x",
                "0.005",
            ]
        )
        == 0
    )
    assert read_chirp_log(log).joint_names == ("l_ankle_pitch", "r_ankle_pitch", "l_knee_pitch", "r_knee_pitch")
    capsys.readouterr()
    assert main(["identify", str(log), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("δ1 = "))
    assert abs(float(line.split()[2]) - 1.1205) < 0.011
    assert "δ2: not in the sweep" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_identify_the_shipped_example_log(capsys: pytest.CaptureFixture[str]) -> None:
    assert STATIC.stat().st_size < 1_000_000
    assert main(["identify", str(STATIC)]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("δ1 = "))
    assert abs(float(line.split()[2]) - 1.1205) < 0.011


def test_a_bad_log_ends_with_status_2_and_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("time,knee_deflection\n0,0\n")
    assert main(["identify", str(bad)]) == 2
    err = capsys.readouterr().err
    assert (
        err == f"hop-designer identify: log '{bad}' lacks column(s) ['frequency']; it has ['time', 'knee_deflection']\n"
    )


def test_resonance_defaults_to_the_designers_posture(capsys: pytest.CaptureFixture[str]) -> None:
    from core import preset

    assert main(["resonance"]) == 0
    out = capsys.readouterr().out
    z0 = preset("default").z0
    assert f"posture (z0 of the 'default' design): CoM x 0.0000 m, z {z0:.4f} m" in out
    assert "δ1 = 1.1205 Hz" not in out  # a different posture, a different δ₁


def test_simulate_chirp_full_model_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "full.csv"
    assert main(["simulate-chirp", "--out", str(log), "--duration", "3", "--sample-rate", "50", "--z0", "0.36"]) == 0
    data = read_chirp_log(log)
    assert data.time.size == 151 and data.deflections.shape == (151, 4)
    assert "wrote" in capsys.readouterr().out


def test_non_finite_posture_is_refused_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:  # refused by the option's own type, before the command runs
        main(["simulate-chirp", "--out", str(tmp_path / "x.csv"), "--z0", "nan"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip() == (
        "hop-designer simulate-chirp: argument --z0: z0 = nan is not a finite number (see hop-designer simulate-chirp --help)"
    )
    assert not (tmp_path / "x.csv").exists()
