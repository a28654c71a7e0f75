"""Chirp experiment logs: the CSV format, its validation, reading and writing.

A chirp log is one CSV file with a header line and one row per sample:

- ``time`` [s]: strictly increasing, uniformly sampled (within 1 % of the median step);
- ``frequency`` [Hz]: the instantaneous frequency of the excitation at that sample;
- ``excitation`` (optional, any unit): the excitation signal itself, e.g. the platform's vertical
  acceleration [m/s^2]; with it the identification estimates a frequency response;
- one or more ``<joint>_deflection`` [rad]: the measured spring deflection of each compliant joint.

Every refusal raises :class:`robot.errors.LogError` with the offending value and the bound.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robot.errors import LogError

__all__ = [
    "DEFLECTION_SUFFIX",
    "MAX_LOG_BYTES",
    "MAX_LOG_SAMPLES",
    "MIN_SAMPLES",
    "ChirpLog",
    "read_chirp_log",
    "write_chirp_log",
]

#: Column suffix of a joint's spring deflection [rad].
DEFLECTION_SUFFIX = "_deflection"

#: Fewest samples a log must hold to be identified.
MIN_SAMPLES = 64

#: Largest chirp log accepted [bytes] (a 30 s log at 1 kHz with four joints is about 2 MB; 1 million rows about 75 MB).
MAX_LOG_BYTES = 100_000_000
#: Most rows a chirp log may have (the identification then stays below 2 GB).
MAX_LOG_SAMPLES = 1_000_000
#: Anything but the characters of decimal numbers, commas and white space, in the body of a log.
_NOT_NUMERIC = re.compile(r"[^0-9eE+\-., \t\n]")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")

#: Largest allowed deviation of a time step from the median step, relative to the median.
_TIME_STEP_TOLERANCE = 0.01


@dataclass(frozen=True)
class ChirpLog:
    """A validated chirp experiment log.

    Attributes:
        time: Sample times [s], shape (N,), strictly increasing and uniform.
        frequency: Instantaneous excitation frequency [Hz], shape (N,).
        deflections: Spring deflections [rad], shape (N, J), one column per joint.
        joint_names: Names of the J joints, in the column order of ``deflections``.
        excitation: Excitation signal (any unit), shape (N,), or None when not logged.
    """

    time: NDArray[np.float64]
    frequency: NDArray[np.float64]
    deflections: NDArray[np.float64]
    joint_names: tuple[str, ...]
    excitation: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        """Validate shapes and values; copy the arrays and make them read-only."""
        time = np.array(self.time, dtype=float).ravel()
        frequency = np.array(self.frequency, dtype=float).ravel()
        deflections = np.array(self.deflections, dtype=float)
        if deflections.ndim == 1:
            deflections = deflections[:, None]
        n = time.size
        if n < MIN_SAMPLES:
            raise LogError(f"too few samples: the log has {n} samples, at least {MIN_SAMPLES} are needed")
        if frequency.shape != (n,):
            raise LogError(f"column 'frequency' has shape {frequency.shape}, expected ({n},) like 'time'")
        if deflections.ndim != 2 or deflections.shape[0] != n:
            raise LogError(f"deflections have shape {deflections.shape}, expected ({n}, J)")
        names = tuple(self.joint_names)
        if len(names) != deflections.shape[1] or len(names) == 0:
            raise LogError(
                f"{len(names)} joint names for {deflections.shape[1]} deflection columns; "
                "at least one '<joint>_deflection' column is needed"
            )
        columns: dict[str, NDArray[np.float64]] = {"time": time, "frequency": frequency}
        columns.update({f"{name}{DEFLECTION_SUFFIX}": deflections[:, j] for j, name in enumerate(names)})
        excitation = None
        if self.excitation is not None:
            excitation = np.array(self.excitation, dtype=float).ravel()
            if excitation.shape != (n,):
                raise LogError(f"column 'excitation' has shape {excitation.shape}, expected ({n},)")
            columns["excitation"] = excitation
        for column, values in columns.items():
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                raise LogError(
                    f"column '{column}' holds {bad.size} NaN or infinite value(s), the first at sample {bad[0]}"
                )
        _check_time(time)
        for array in (time, frequency, deflections, *(() if excitation is None else (excitation,))):
            array.flags.writeable = False
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "frequency", frequency)
        object.__setattr__(self, "deflections", deflections)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "excitation", excitation)

    @property
    def sample_rate(self) -> float:
        """Sampling rate [Hz]."""
        return float((self.time.size - 1) / (self.time[-1] - self.time[0]))

    @property
    def duration(self) -> float:
        """Length of the log [s]."""
        return float(self.time[-1] - self.time[0])

    def deflection(self, joint: str) -> NDArray[np.float64]:
        """Deflection [rad] of one joint, shape (N,).

        Raises:
            LogError: The joint has no deflection column.
        """
        if joint not in self.joint_names:
            raise LogError(f"no deflection column for joint '{joint}'; the log has {list(self.joint_names)}")
        return self.deflections[:, self.joint_names.index(joint)]


def _check_time(time: NDArray[np.float64]) -> None:
    steps = np.diff(time)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise LogError(
            f"time is not strictly increasing: row {i + 1} has time {time[i + 1]:.6g} s "
            f"after {time[i]:.6g} s at row {i}"
        )
    median = float(np.median(steps))
    deviation = np.abs(steps - median)
    worst = int(np.argmax(deviation))
    if deviation[worst] > _TIME_STEP_TOLERANCE * median:
        raise LogError(
            f"time is not uniformly sampled: the step from row {worst} to {worst + 1} is "
            f"{steps[worst]:.6g} s, the median step is {median:.6g} s (tolerance "
            f"{100 * _TIME_STEP_TOLERANCE:g} %)"
        )


def _decode(path: Path) -> str:
    """The log's text: at most MAX_LOG_BYTES, UTF-8 with or without a BOM, no NUL byte."""
    try:
        size = path.stat().st_size
        if size > MAX_LOG_BYTES:
            raise LogError(f"log '{path}' is {size} bytes, more than the {MAX_LOG_BYTES} bytes a chirp log may have")
        content = path.read_bytes()
    except OSError as error:
        raise LogError(f"cannot read log '{path}': {error.strerror}") from None
    if b"\x00" in content:
        raise LogError(f"log '{path}' is not text (it holds NUL bytes: binary, or UTF-16); save it as UTF-8 CSV")
    try:
        return content.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise LogError(f"log '{path}' is not UTF-8 text ({error}); save it as UTF-8 CSV") from None


def _first_bad_cell(body: list[str], header: list[str]) -> str:
    """Where the first field that is not a decimal number is, and what it is."""
    for number, line in enumerate(body, start=2):
        for name, cell in zip(header, line.split(","), strict=False):
            text = cell.strip()
            if not _NUMBER.fullmatch(text):
                if text.lower().lstrip("+-") in ("nan", "inf", "infinity"):
                    return f"column '{name}' holds a NaN or infinite value at line {number}"
                shown = text if len(text) <= 40 else text[:40] + f"... ({len(text)} characters)"
                return f"line {number}, column '{name}': {shown!r} is not a decimal number"
    return "a value is not a number"


def _read_table(path: Path) -> tuple[list[str], NDArray[np.float64]]:
    """Header and the (N, C) table of a chirp log; every refusal a LogError."""
    lines = _decode(path).splitlines()
    if not lines:
        raise LogError(f"log '{path}' is empty")
    header = [name.strip() for name in lines[0].split(",")]
    duplicated = sorted({name for name in header if header.count(name) > 1})
    if duplicated:
        raise LogError(f"log '{path}' has the column(s) {duplicated} more than once; each column must be unique")
    joints = [name for name in header if name.endswith(DEFLECTION_SUFFIX)]
    missing = [name for name in ("time", "frequency") if name not in header]
    if not joints:
        missing.append(f"<joint>{DEFLECTION_SUFFIX}")
    if missing:
        shown = header if len(header) <= 20 else [*header[:20], "..."]
        raise LogError(f"log '{path}' lacks column(s) {missing}; it has {shown}")
    body = [line for line in lines[1:] if line.strip()]
    if len(body) > MAX_LOG_SAMPLES:
        raise LogError(f"log '{path}' has {len(body)} rows, more than the {MAX_LOG_SAMPLES} a chirp log may have")
    widths = {line.count(",") + 1 for line in body}
    if widths - {len(header)}:
        raise LogError(f"log '{path}' has rows of {sorted(widths)} values for {len(header)} columns")
    if _NOT_NUMERIC.search("\n".join(body)):
        raise LogError(f"log '{path}': {_first_bad_cell(body, header)}")
    try:
        table = np.array([line.split(",") for line in body], dtype=float).reshape(len(body), len(header))
    except ValueError:
        raise LogError(f"log '{path}': {_first_bad_cell(body, header)}") from None
    return header, table


def read_chirp_log(path: str | Path) -> ChirpLog:
    """Read and validate a chirp log CSV.

    Args:
        path: The CSV file (format in the module docstring).

    Returns:
        The validated log.

    Raises:
        LogError: The file is missing, unreadable, larger than :data:`MAX_LOG_BYTES`, not UTF-8
            text (a BOM is allowed), has a duplicated or missing column, a value that is not a
            decimal number, more than :data:`MAX_LOG_SAMPLES` rows, or fails the checks of :class:`ChirpLog`.
    """
    path = Path(path)
    header, table = _read_table(path)
    joints = [name[: -len(DEFLECTION_SUFFIX)] for name in header if name.endswith(DEFLECTION_SUFFIX)]
    column = {name: table[:, i] for i, name in enumerate(header)}
    return ChirpLog(
        time=column["time"],
        frequency=column["frequency"],
        deflections=np.column_stack([column[f"{joint}{DEFLECTION_SUFFIX}"] for joint in joints]),
        joint_names=tuple(joints),
        excitation=column.get("excitation"),
    )


def write_chirp_log(path: str | Path, log: ChirpLog, digits: Sequence[int] = (6, 6, 6, 8)) -> Path:
    """Write a chirp log as CSV.

    Args:
        path: The file to write (parent directories are created).
        log: The log.
        digits: Decimals for time [s], frequency [Hz], excitation and deflections [rad].

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = ["time", "frequency"]
    columns = [log.time, log.frequency]
    formats = [f"%.{digits[0]}f", f"%.{digits[1]}f"]
    if log.excitation is not None:
        header.append("excitation")
        columns.append(log.excitation)
        formats.append(f"%.{digits[2]}g")
    header += [f"{name}{DEFLECTION_SUFFIX}" for name in log.joint_names]
    columns += [log.deflections[:, j] for j in range(log.deflections.shape[1])]
    formats += [f"%.{digits[3]}f"] * log.deflections.shape[1]
    np.savetxt(path, np.column_stack(columns), fmt=formats, delimiter=",", header=",".join(header), comments="")
    return path
