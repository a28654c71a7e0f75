"""The resonance, simulate-chirp and identify commands end to end through app.cli.main."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.cli import main
from core.chirp_log import read_chirp_log

STATIC = Path(__file__).resolve().parents[1] / "static" / "example_chirp_log.csv"


def test_resonance_prints_delta1_and_delta2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["resonance", "--z0", "0.36"]) == 0
    out = capsys.readouterr().out
    assert "δ1 = 1.1205 Hz" in out
    assert "δ2 = 10.0001 Hz" in out
    assert "springs (ankle) [N m/rad]: l_ankle_pitch 82.29, r_ankle_pitch 82.29" in out


def test_simulate_then_identify_with_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log.csv"
    png = tmp_path / "plot.png"
    assert main(["simulate-chirp", "--out", str(log), "--simulator", "linear", "--duration", "20", "--seed", "2"]) == 0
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
