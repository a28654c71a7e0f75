"""Chirp log CSV: round trip, and every bad log refused with its exact message."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.resonance.chirp_log import ChirpLog, read_chirp_log, write_chirp_log
from robot.errors import LogError


def _log(n: int = 200) -> ChirpLog:
    t = np.arange(n) / 100.0
    return ChirpLog(t, 0.5 + t, np.column_stack([np.sin(t), np.cos(t)]), ("ankle", "knee"), np.sin(2 * t))


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "log.csv"
    path.write_text(text)
    return path


def test_round_trip_keeps_columns_and_values(tmp_path: Path) -> None:
    log = _log()
    back = read_chirp_log(write_chirp_log(tmp_path / "a" / "log.csv", log))
    assert back.joint_names == ("ankle", "knee")
    np.testing.assert_allclose(back.deflections, log.deflections, atol=1e-8)
    np.testing.assert_allclose(back.time, log.time, atol=1e-6)
    assert back.excitation is not None
    assert back.sample_rate == pytest.approx(100.0)
    assert not back.time.flags.writeable


def test_the_log_copies_its_input() -> None:
    t = np.arange(100) / 10.0
    d = np.zeros(100)
    log = ChirpLog(t, t + 1.0, d, ("ankle",))
    d[0] = 5.0
    assert log.deflections[0, 0] == 0.0


def test_missing_columns_list_what_is_there(tmp_path: Path) -> None:
    path = _csv(tmp_path, "time,excitation,knee\n0,0,0\n")
    with pytest.raises(LogError) as error:
        read_chirp_log(path)
    assert str(error.value) == (
        f"log '{path}' lacks column(s) ['frequency', '<joint>_deflection']; it has ['time', 'excitation', 'knee']"
    )


def test_non_monotonic_time() -> None:
    t = np.arange(100) / 10.0
    t[50] = t[48]
    with pytest.raises(LogError) as error:
        ChirpLog(t, t + 1, np.zeros(100), ("ankle",))
    assert str(error.value) == "time is not strictly increasing: row 50 has time 4.8 s after 4.9 s at row 49"


def test_non_uniform_time() -> None:
    t = np.arange(100) / 10.0
    t[60:] += 0.05
    with pytest.raises(LogError) as error:
        ChirpLog(t, t + 1, np.zeros(100), ("ankle",))
    assert str(error.value) == (
        "time is not uniformly sampled: the step from row 59 to 60 is 0.15 s, the median step is 0.1 s (tolerance 1 %)"
    )


def test_nan_values() -> None:
    t = np.arange(100) / 10.0
    d = np.zeros(100)
    d[[7, 9]] = np.nan
    with pytest.raises(LogError) as error:
        ChirpLog(t, t + 1, d, ("knee",))
    assert str(error.value) == "column 'knee_deflection' holds 2 NaN or infinite value(s), the first at sample 7"


def test_too_few_samples(tmp_path: Path) -> None:
    path = _csv(tmp_path, "time,frequency,knee_deflection\n" + "".join(f"{i / 10},1,0\n" for i in range(10)))
    with pytest.raises(LogError) as error:
        read_chirp_log(path)
    assert str(error.value) == "too few samples: the log has 10 samples, at least 64 are needed"


def test_not_a_number_and_missing_file(tmp_path: Path) -> None:
    path = _csv(tmp_path, "time,frequency,knee_deflection\n0,1,abc\n")
    with pytest.raises(LogError, match=r"line 2, column 'knee_deflection': 'abc' is not a decimal number"):
        read_chirp_log(path)
    with pytest.raises(LogError, match=r"cannot read log '.*nope.csv': No such file or directory"):
        read_chirp_log(tmp_path / "nope.csv")
