"""The export for servo units: ``refs.csv``, ``plan.csv`` and ``refs.json``, and their loader.

* ``refs.csv``: header ``time``, then one column per actuated joint named exactly as the joint
  (position [rad]), then the same names with ``_vel`` (velocity [rad/s]); robot model order; uniform
  step 1/rate [s]. Nothing but the header and numbers.
* ``plan.csv``: ``time``, ``phase`` (rest, startup, support, flight, landing), the planned ``com_x,
  com_z, com_vx, com_vz, zmp_x, foot_x, foot_z, grf_x, grf_z``, the true-dynamics ``zmp_x_true,
  grf_z_true`` and ``<joint>_deflection`` [rad] per compliant joint (link − motor angle, = −τ/K;
  :data:`core.dynamics.rigid.DEFLECTION_CONVENTION`), then the spring-aware motor references
  ``<joint>_motor`` [rad] and ``<joint>_motor_vel`` [rad/s] per compliant joint (θ_m = q + τ/K,
  :mod:`core.dynamics.motor_refs`: the motor angles that make the link, not the motor, follow the plan).
  The ZMP is undefined in flight: its fields are empty there (pandas and numpy read them as NaN).
* ``refs.json``: parameters, derived values, phase table, robot, joints, sole frames, rate, units,
  tool version and the accuracy figures.

Numbers are written with Python's shortest round-trip representation (``repr``), so that
:func:`load_export` returns bit-identical arrays. :func:`render_export` is deterministic: the GUI and
the command line offer the same bytes for the same design.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from core.dynamics.motor_refs import spring_aware_offsets
from core.export_write import write_export
from core.plan.samples import PHASES
from robot.errors import ExportError

if TYPE_CHECKING:
    from core.design import Design
    from core.dynamics.rigid import DynamicsCheck
    from core.plan.planner import HopPlan
    from core.refs.joint_refs import JointReferences
    from robot import Robot

__all__ = [
    "EXPORT_FILES",
    "FORMAT_VERSION",
    "ExportData",
    "ExportError",
    "load_export",
    "render_checked_export",
    "render_design",
    "render_export",
    "tool_version",
    "write_export",
]

#: The files of an export, in the order they are written.
EXPORT_FILES: tuple[str, ...] = ("refs.csv", "plan.csv", "refs.json")
FORMAT_VERSION = 1
PLAN_COLUMNS: tuple[str, ...] = (
    "com_x", "com_z", "com_vx", "com_vz", "zmp_x", "foot_x", "foot_z", "grf_x", "grf_z",
)  # fmt: skip
UNITS: dict[str, str] = {
    "time": "s", "joint position": "rad", "joint velocity": "rad/s", "com_x": "m", "com_z": "m",
    "com_vx": "m/s", "com_vz": "m/s", "zmp_x": "m", "foot_x": "m", "foot_z": "m", "grf_x": "N", "grf_z": "N",
    "zmp_x_true": "m", "grf_z_true": "N", "rate": "Hz",
    "deflection": "rad, link angle − motor angle, positive in the joint's positive direction (= −τ/K)",
    "motor": "rad, spring-aware motor reference θ_m = q + τ/K of a compliant joint",
    "motor_vel": "rad/s, its time derivative",
    # refs.json's own numbers, by key, wherever they appear
    "time_step": "s", "duration": "s", "samples": "count", "limits_read_at_hz": "Hz", "rate_hz": "Hz",
    "z0": "m", "z_d": "m", "v_m": "m/s", "t_mx": "share of the support period T_s [-]", "T_f": "s",
    "delta_1": "Hz", "hops": "count", "x0": "m, hop 1's touch-down CoM x in the sole frame", "g": "m/s²",
    "mass": "kg", "sole_x": "m, sole frame", "sole_y": "m, sole frame", "zmp_margin": "m", "t_rest": "s",
    "t_startup": "s", "t_landing": "s", "swing_height": "m", "swing_pickup": "share of the flight [-]",
    "L_y": "[time s, L_y kg m²/s] knots", "omega": "rad/s", "zdot0": "m/s", "T_s": "s", "z_star": "m",
    "apex": "m", "t_mx_abs": "s", "given": "the unit of the derived parameter (derive)", "startup_brake": "s",
    "landing_brake": "s", "t_start": "s", "t_end": "s", "hop": "count", "index": "count",
    "X_zmp_in_sole": "m", "X_zmp": "m", "xdot0": "m/s", "xdot_liftoff": "m/s", "total_mass": "kg",
    "stiffness": "N m/rad", "max_deflection": "rad", "com_error_max": "m", "sole_error_max": "m",
    "swing_error_max": "m", "condition_max": "condition number of M [-]", "refined_samples": "count",
    "zmp_margin_min": "m", "zmp_deviation_max": "m", "grf_deviation_max": "N",
    "flight_residual_max": "N for the force rows, N m for the moment rows", "touchdown_forces": "N",
    "max_abs_deflection": "rad", "max_deflection_allowed": "rad", "elastic_energy_max": "J",
    "value": "the violation's unit (its \"unit\")", "limit": "the violation's unit (its \"unit\")",
    "signs": "[-]", "format_version": "count", "start": "s, the violation's first sample",
    "end": "s, the violation's last sample",
}  # fmt: skip
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ExportData:
    """An export read back.

    Attributes:
        time: (N,) [s].
        joint_names: Actuated joints, the column order of ``refs.csv``.
        joint_positions: (N, n_joints) [rad].
        joint_velocities: (N, n_joints) [rad/s].
        phase: (N,) phase names.
        plan: Every numeric column of ``plan.csv`` by name, (N,) each (NaN where empty).
        meta: The parsed ``refs.json``.
    """

    time: FloatArray
    joint_names: tuple[str, ...]
    joint_positions: FloatArray
    joint_velocities: FloatArray
    phase: tuple[str, ...]
    plan: Mapping[str, FloatArray]
    meta: Mapping[str, Any]


def tool_version() -> str:
    """Return the installed version of hop-designer ("unknown" when not installed)."""
    try:
        return version("hop-designer")
    except PackageNotFoundError:
        return "unknown"


def _csv(header: list[str], columns: list[list[str]]) -> bytes:
    rows = [",".join(header)] + [",".join(fields) for fields in zip(*columns, strict=True)]
    return ("\n".join(rows) + "\n").encode()


def _numbers(values: NDArray[np.float64]) -> list[str]:
    return ["" if math.isnan(x) else repr(x) for x in np.asarray(values, dtype=float).tolist()]


def _plain(value: Any) -> Any:
    """JSON-ready copy: tuples to lists, numpy to Python, non-finite floats to None."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _motor_columns(compliant: tuple[str, ...]) -> list[str]:
    """The spring-aware motor reference columns of plan.csv: ``<joint>_motor``, ``<joint>_motor_vel`` per spring."""
    return [f"{n}_{suffix}" for n in compliant for suffix in ("motor", "motor_vel")]


def _meta(plan: HopPlan, refs: JointReferences, dyn: DynamicsCheck, robot: Robot, tool: str) -> dict[str, Any]:
    names = list(refs.joint_names)
    return {
        "format": "hop-designer export",
        "format_version": FORMAT_VERSION,
        "tool": {"name": "hop-designer", "version": tool},
        "rate_hz": refs.rate_hz,
        "time_step": 1.0 / refs.rate_hz,
        "samples": len(refs),
        "duration": float(refs.t[-1]),
        "method": refs.method,
        "units": UNITS,
        "files": {
            "refs.csv": ["time", *names, *(f"{n}_vel" for n in names)],
            "plan.csv": [
                "time",
                "phase",
                *PLAN_COLUMNS,
                "zmp_x_true",
                "grf_z_true",
                *(f"{n}_deflection" for n in dyn.compliant_names),
                *_motor_columns(dyn.compliant_names),
            ],
            "empty_field": "the ZMP is undefined in flight: zmp_x and zmp_x_true are empty there (NaN)",
        },
        "parameters": plan.params.to_dict(),
        "derived": dataclasses.asdict(plan.derived),
        "phases": [dataclasses.asdict(p) for p in plan.phases],
        "hops": [dataclasses.asdict(h) for h in plan.hops],
        "robot": {
            "name": robot.name,
            "description": str(robot.description_path),
            "urdf": str(robot.urdf_path),
            "total_mass": robot.total_mass,
            "joint_names": names,
            "joint_order": "Pinocchio model order of the URDF (the refs.csv column order)",
            "sagittal_joints": {
                j.role: {"paper": j.paper_symbol, "joints": list(j.joints), "signs": list(j.signs)}
                for j in robot.sagittal_joints
            },
            "sole_frames": [leg.sole_frame for leg in robot.legs],
            "sole_x": list(robot.sole_x),
            "sole_y": list(robot.sole_y),
            "compliant": [dataclasses.asdict(c) for c in robot.compliant],
        },
        "accuracy": {
            "com_error_max": refs.com_error_max,
            "sole_error_max": refs.sole_error_max,
            "swing_error_max": refs.swing_error_max,
            "condition_max": refs.condition_max,
            "refined_samples": refs.refined_samples,
        },
        "dynamics": {
            "zmp_inside": dyn.zmp_inside,
            "zmp_margin_min": dyn.zmp_margin_min,
            "zmp_deviation_max": dyn.zmp_deviation_max,
            "grf_deviation_max": dyn.grf_deviation_max,
            "flight_residual_max": dyn.flight_residual_max,
            "touchdown_forces": list(dyn.touchdown_forces),
            "max_abs_deflection": dict(zip(dyn.compliant_names, dyn.max_abs_deflection.tolist(), strict=True)),
            "max_deflection_allowed": dict(zip(dyn.compliant_names, dyn.max_deflection_allowed.tolist(), strict=True)),
            "elastic_energy_max": float(np.max(dyn.elastic_energy_total, initial=0.0)),
        },
        "limits_read_at_hz": None,
        "limit_violations": _violations(refs, dyn),
        "warnings": list(plan.warnings) + [str(v) for v in refs.limit_violations] + list(dyn.warnings),
    }


def _violations(refs: JointReferences, dyn: DynamicsCheck) -> list[dict[str, Any]]:
    """Every limit violation of ``refs`` and ``dyn``, each with the rate [Hz] at which it was read."""
    found = (*refs.limit_violations, *dyn.torque_violations)
    return [{**dataclasses.asdict(v), "rate_hz": refs.rate_hz} for v in found]


def render_export(
    plan: HopPlan,
    refs: JointReferences,
    dyn: DynamicsCheck,
    robot: Robot,
    version: str | None = None,
    *,
    findings: tuple[str, Sequence[str]] | None = None,
    finer: tuple[JointReferences, DynamicsCheck] | None = None,
) -> dict[str, bytes]:
    """Return the three export files as bytes, keyed by file name (:data:`EXPORT_FILES`).

    Args:
        plan: The plan.
        refs: Its joint references.
        dyn: Their true-dynamics check.
        robot: The robot.
        version: Tool version written into refs.json; the installed version when None.
        findings: The design's verdict and every warning (:attr:`core.pipeline.Design.verdict`, ``.warnings``:
            also the trunk's and the clearance's), written into refs.json as ``verdict`` and ``warnings``;
            None: the warnings of the plan, the limits and the dynamics, and no verdict.
        finer: The same motion read at a finer rate (:attr:`core.pipeline.Design.finer`'s references and
            dynamics): its rate goes into ``limits_read_at_hz`` and its violations into ``limit_violations``
            after the file's own, each entry with its ``rate_hz``.
    """
    names = list(refs.joint_names)
    time = _numbers(refs.t)
    refs_csv = _csv(
        ["time", *names, *(f"{n}_vel" for n in names)],
        [time]
        + [_numbers(refs.joint_positions[:, j]) for j in range(len(names))]
        + [_numbers(refs.joint_velocities[:, j]) for j in range(len(names))],
    )
    s = plan.sample(refs.rate_hz)
    offset, rate = spring_aware_offsets(dyn, refs.t)
    motor: list[list[str]] = []
    for i, name in enumerate(dyn.compliant_names):
        j = names.index(name)
        motor += [
            _numbers(refs.joint_positions[:, j] + offset[:, i]),
            _numbers(refs.joint_velocities[:, j] + rate[:, i]),
        ]
    plan_csv = _csv(
        [
            "time",
            "phase",
            *PLAN_COLUMNS,
            "zmp_x_true",
            "grf_z_true",
            *(f"{n}_deflection" for n in dyn.compliant_names),
            *_motor_columns(dyn.compliant_names),
        ],
        [time, [PHASES[i] for i in s.phase.tolist()]]
        + [_numbers(getattr(s, c)) for c in PLAN_COLUMNS]
        + [_numbers(dyn.zmp_x_true), _numbers(dyn.grf_z_true)]
        + [_numbers(dyn.deflection[:, i]) for i in range(len(dyn.compliant_names))]
        + motor,
    )
    meta = _plain(_meta(plan, refs, dyn, robot, tool_version() if version is None else version))
    if findings is not None:
        meta["verdict"], meta["warnings"] = findings[0], list(findings[1])
    if finer is not None:
        meta["limits_read_at_hz"] = finer[0].rate_hz
        meta["limit_violations"] += _plain(_violations(*finer))
    meta["sha256"] = {
        "refs.csv": hashlib.sha256(refs_csv).hexdigest(),
        "plan.csv": hashlib.sha256(plan_csv).hexdigest(),
    }
    refs_json = (json.dumps(meta, indent=2, ensure_ascii=False, allow_nan=False) + "\n").encode()
    return {"refs.csv": refs_csv, "plan.csv": plan_csv, "refs.json": refs_json}


def render_checked_export(
    plan: HopPlan,
    refs: JointReferences,
    dyn: DynamicsCheck,
    robot: Robot,
    *,
    strict: bool = False,
    findings: tuple[str, Sequence[str]] | None = None,
    finer: tuple[JointReferences, DynamicsCheck] | None = None,
) -> dict[str, bytes]:
    """Render the export and check the motion it holds on its own (:func:`core.export_check.verify_export`).

    ``findings`` and ``finer``: the design's verdict and warnings, and its finer reading, as for
    :func:`render_export`.

    Raises:
        UnsafeMotion: The rendered files fail the independent check (with ``strict``: or exceed a limit).
    """
    from core.export_check import verify_export

    files = render_export(plan, refs, dyn, robot, findings=findings, finer=finer)
    verify_export(refs, dyn, robot, files, strict=strict)
    return files


def render_design(design: Design, robot: Robot, *, checked: bool = True, strict: bool = False) -> dict[str, bytes]:
    """The export of a whole design: with its verdict and warnings, and its finer reading where it has one.

    Args:
        design: The design (:func:`core.pipeline.design_hop`).
        robot: The robot it was designed on.
        checked: Whether the files' motion must pass the independent check (:func:`render_checked_export`).
        strict: As for :func:`render_checked_export`.
    """
    findings = (design.verdict, design.warnings)
    args = (design.plan, design.refs, design.dynamics, robot)
    if not checked:
        return render_export(*args, findings=findings, finer=design.finer_reading)
    return render_checked_export(*args, strict=strict, findings=findings, finer=design.finer_reading)


def _read_csv(path: Path, digest: str | None) -> tuple[list[str], list[list[str]]]:
    try:
        content = path.read_bytes()
    except OSError as error:
        raise ExportError(f"cannot read {path}: {error}") from None
    if digest is not None and hashlib.sha256(content).hexdigest() != digest:
        raise ExportError(
            f"{path} does not match the SHA-256 recorded in refs.json: the files are not one export "
            "(export again into a directory of its own)"
        )
    try:
        lines = content.decode("utf-8").splitlines()
    except UnicodeDecodeError as error:
        raise ExportError(f"{path} is not UTF-8 text: {error}") from None
    if not lines:
        raise ExportError(f"{path} is empty")
    header = lines[0].split(",")
    columns: list[list[str]] = [[] for _ in header]
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != len(header):
            raise ExportError(f"{path} line {number}: {len(fields)} fields, the header has {len(header)}")
        for column, field in zip(columns, fields, strict=True):
            column.append(field)
    return header, columns


def _read_meta(root: Path) -> dict[str, Any]:
    """refs.json, with the SHA-256 of both CSV files."""
    try:
        meta = json.loads((root / "refs.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise ExportError(f"cannot read {root / 'refs.json'}: {error}") from None
    digests = meta.get("sha256") if isinstance(meta, dict) else None
    if not (isinstance(digests, dict) and all(isinstance(digests.get(n), str) for n in ("refs.csv", "plan.csv"))):
        raise ExportError(
            f"{root / 'refs.json'} records no SHA-256 of refs.csv and plan.csv: not an export of this tool"
        )
    return meta


def _floats(path: Path, name: str, fields: list[str]) -> FloatArray:
    try:
        return np.array([float(f) if f else math.nan for f in fields], dtype=float)
    except ValueError as error:
        raise ExportError(f"{path} column {name}: {error}") from None


def load_export(directory: str | os.PathLike[str]) -> ExportData:
    """Read an export directory back into arrays (bit-identical to what was written).

    Raises:
        ExportError: A file is missing or malformed, or the CSV files are not the ones refs.json
            records (SHA-256), or their row counts differ from refs.json's.
    """
    root = Path(directory)
    meta = _read_meta(root)
    header, columns = _read_csv(root / "refs.csv", meta["sha256"]["refs.csv"])
    if header[0] != "time" or (len(header) - 1) % 2:
        raise ExportError(f"{root / 'refs.csv'}: expected time, the joints, then <joint>_vel, got {header[:3]}...")
    n = (len(header) - 1) // 2
    names = tuple(header[1 : 1 + n])
    if tuple(h.removesuffix("_vel") for h in header[1 + n :]) != names:
        raise ExportError(f"{root / 'refs.csv'}: the velocity columns do not repeat the joint names with _vel")
    data = [_floats(root / "refs.csv", h, c) for h, c in zip(header, columns, strict=True)]
    plan_header, plan_columns = _read_csv(root / "plan.csv", meta["sha256"]["plan.csv"])
    if plan_header[:2] != ["time", "phase"]:
        raise ExportError(f"{root / 'plan.csv'}: expected time, phase first, got {plan_header[:2]}")
    plan = {h: _floats(root / "plan.csv", h, c) for h, c in zip(plan_header, plan_columns, strict=True) if h != "phase"}
    if meta.get("samples") != len(data[0]) or len(plan_columns[1]) != len(data[0]):
        raise ExportError(
            f"{root}: refs.csv has {len(data[0])} rows, plan.csv {len(plan_columns[1])}, refs.json says {meta.get('samples')}"
        )
    return ExportData(
        time=data[0],
        joint_names=names,
        joint_positions=np.column_stack(data[1 : 1 + n]) if n else np.zeros((len(data[0]), 0)),
        joint_velocities=np.column_stack(data[1 + n :]) if n else np.zeros((len(data[0]), 0)),
        phase=tuple(plan_columns[1]),
        plan=plan,
        meta=meta,
    )
