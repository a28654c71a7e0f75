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

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robot.errors import LogError

__all__ = [
    "DEFLECTION_SUFFIX",
    "MIN_SAMPLES",
    "ChirpLog",
    "read_chirp_log",
    "write_chirp_log",
]

#: Column suffix of a joint's spring deflection [rad].
DEFLECTION_SUFFIX = "_deflection"

#: Fewest samples a log must hold to be identified.
MIN_SAMPLES = 64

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


def read_chirp_log(path: str | Path) -> ChirpLog:
    """Read and validate a chirp log CSV.

    Args:
        path: The CSV file (format in the module docstring).

    Returns:
        The validated log.

    Raises:
        LogError: The file is missing or unreadable, columns are missing, a value is not a number,
            or the content fails the checks of :class:`ChirpLog`.
    """
    path = Path(path)
    try:
        with path.open(newline="") as stream:
            rows = list(csv.reader(stream))
    except OSError as error:
        raise LogError(f"cannot read log '{path}': {error.strerror}") from error
    if not rows:
        raise LogError(f"log '{path}' is empty")
    header = [name.strip() for name in rows[0]]
    joints = [name[: -len(DEFLECTION_SUFFIX)] for name in header if name.endswith(DEFLECTION_SUFFIX)]
    missing = [name for name in ("time", "frequency") if name not in header]
    if not joints:
        missing.append(f"<joint>{DEFLECTION_SUFFIX}")
    if missing:
        raise LogError(f"log '{path}' lacks column(s) {missing}; it has {header}")
    body = [row for row in rows[1:] if row]
    try:
        table = np.array([[float(cell) for cell in row] for row in body], dtype=float)
    except ValueError as error:
        raise LogError(f"log '{path}' holds a value that is not a number: {error}") from error
    if table.size == 0:
        table = np.zeros((0, len(header)))
    if table.ndim != 2 or table.shape[1] != len(header):
        widths = sorted({len(row) for row in body})
        raise LogError(f"log '{path}' has rows of {widths} values for {len(header)} columns")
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
