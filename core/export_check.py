"""An independent check of an exported motion, on the bytes that are about to be written.

The joint references are made by integrating the momentum equations (:mod:`core.refs`); this
module does not trust that. It reads ``refs.csv`` and ``plan.csv`` back from the rendered bytes and
checks, with its own arithmetic and Pinocchio's forward kinematics of the full model:

* every number is finite (the ZMP fields of ``plan.csv`` may be empty in flight, nothing else);
* the time column starts at 0 with the uniform step 1/rate [s];
* each joint's position step between two samples is within its velocity limit × dt (tolerance
  :data:`STEP_TOLERANCE`), unless a velocity limit violation of that joint is listed;
* the velocity column agrees with the positions: away from phase changes the step equals a
  4-point quadrature of the velocity column, dt·(v₀+v₁)/2 − dt·(v₋₁ − v₀ − v₁ + v₂)/24 (exact for
  cubics), within :data:`VELOCITY_TOLERANCE` of the joint's velocity limit; across a phase change
  (touch-down, lift-off, where the velocity has a kink) the mean velocity of the step lies between
  the two sampled velocities within :data:`IMPACT_TOLERANCE` of the limit;
* positions within [lower, upper], velocities within ±limit, torques within ±effort, springs within
  their allowed deflection, each excursion listed among the export's violations and warnings;
* the CoM and both soles, by forward kinematics of the written joint positions on the base pose,
  are where ``plan.csv`` plans them (x, z within :data:`POSITION_TOLERANCE`).

:func:`verify_export` raises :class:`UnsafeMotion` on any failed check, and with ``strict`` also on
any listed limit excursion; :func:`core.export.write_export` is only called after it passed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robot.errors import HopDesignerError

if TYPE_CHECKING:
    from core.dynamics.rigid import DynamicsCheck
    from core.refs.joint_refs import JointReferences
    from robot import Robot

__all__ = [
    "IMPACT_TOLERANCE",
    "POSITION_TOLERANCE",
    "STEP_TOLERANCE",
    "VELOCITY_TOLERANCE",
    "MotionCheck",
    "UnsafeMotion",
    "check_motion",
    "verify_export",
]

#: Relative excess of a position step over velocity limit × dt that still counts as within it [-].
STEP_TOLERANCE = 0.02
#: Largest mismatch of a step's mean velocity and the velocity column away from phase changes,
#: as a fraction of the joint's velocity limit [-] (measured: ≤ 5 % at 50-100 Hz, 0.3 % at 1 kHz).
VELOCITY_TOLERANCE = 0.1
#: The same across a phase change (measured: ≤ 25 % at 50 Hz, 0.3 % at 1 kHz) [-].
IMPACT_TOLERANCE = 0.5
#: Largest CoM or sole distance from the plan (x, z) [m].
POSITION_TOLERANCE = 1e-5
#: Relative tolerance of the time step [-].
_TIME_TOLERANCE = 1e-9
#: Samples on each side of a phase change checked with :data:`IMPACT_TOLERANCE`.
_NEAR_CHANGE = 2

FloatArray = NDArray[np.float64]


class UnsafeMotion(HopDesignerError):
    """The exported motion fails the independent check (or, with ``strict``, exceeds a limit)."""


@dataclass(frozen=True)
class MotionCheck:
    """What the independent check found.

    Attributes:
        failures: Broken checks; any one refuses the export.
        excursions: Limit excursions found (each listed by the export; ``strict`` refuses them).
        step_ratio_max: Largest position step over velocity limit × dt [-].
        velocity_mismatch_max: Largest velocity-column mismatch away from phase changes over the limit [-].
        com_error_max: Largest FK CoM distance from plan.csv (x, z) [m].
        sole_error_max: Largest FK sole distance from plan.csv (x, z) [m].
    """

    failures: tuple[str, ...]
    excursions: tuple[str, ...]
    step_ratio_max: float
    velocity_mismatch_max: float
    com_error_max: float
    sole_error_max: float


def _parse_csv(data: bytes, name: str) -> tuple[list[str], list[tuple[str, ...]]]:
    """A rendered CSV's header and its columns of fields."""
    lines = data.decode().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    if any(len(row) != len(header) for row in rows):
        raise ValueError(f"{name}: a row's field count differs from the header's")
    return header, list(zip(*rows, strict=True)) if rows else [() for _ in header]


def _numbers(fields: tuple[str, ...]) -> FloatArray:
    return np.array([float(x) if x else math.nan for x in fields], dtype=float)


def _parse_refs(data: bytes, names: tuple[str, ...]) -> tuple[FloatArray, list[str]]:
    """refs.csv as an (N, 1 + 2n) array (empty fields NaN), and the header problems."""
    header, columns = _parse_csv(data, "refs.csv")
    expected = ["time", *names, *(f"{n}_vel" for n in names)]
    problems = [] if header == expected else [f"refs.csv header {header[:3]}... is not time, the joints, <joint>_vel"]
    table = np.column_stack([_numbers(c) for c in columns]) if columns and columns[0] else np.zeros((0, len(header)))
    return table, problems


def _parse_plan(data: bytes) -> tuple[list[str], dict[str, FloatArray]]:
    """plan.csv's phase column and its numeric columns (empty fields NaN)."""
    header, columns = _parse_csv(data, "plan.csv")
    phase = list(columns[header.index("phase")])
    return phase, {h: _numbers(c) for h, c in zip(header, columns, strict=True) if h != "phase"}


def _velocity_consistency(
    positions: FloatArray, velocities: FloatArray, dt: float, changes: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray]:
    """Per step (N-1, n): mismatch [rad/s] away from phase changes (NaN near them) and the interval excess near them."""
    steps = np.diff(positions, axis=0)
    mismatch = np.full(steps.shape, np.nan)
    v = velocities
    if len(v) >= 4:
        quadrature = 0.5 * dt * (v[1:-2] + v[2:-1]) - dt / 24.0 * (v[3:] - v[2:-1] - v[1:-2] + v[:-3])
        mismatch[1:-1] = np.abs(steps[1:-1] - quadrature) / dt
    near = np.zeros(len(steps), dtype=bool)
    near[[0, -1]] = True
    for k in np.flatnonzero(changes):
        near[max(k - _NEAR_CHANGE, 0) : k + _NEAR_CHANGE + 1] = True
    mismatch[near] = np.nan
    mean = steps / dt
    low, high = np.minimum(v[1:], v[:-1]), np.maximum(v[1:], v[:-1])
    excess = np.maximum(low - mean, mean - high).clip(min=0.0)
    excess[~near] = 0.0
    return mismatch, excess


def _fk_errors(
    robot: Robot, base_q: FloatArray, positions: FloatArray, plan: Mapping[str, FloatArray]
) -> tuple[float, float]:
    """Largest CoM and sole (x, z) distances [m] of FK from plan.csv's com_x/z and foot_x/z."""
    model, data = robot.model, robot.model.createData()
    q = np.concatenate([base_q, positions], axis=1)
    frames = [leg.sole_frame_id for leg in robot.legs]
    com = np.empty((len(q), 2))
    soles = np.empty((len(q), len(frames), 2))
    for k in range(len(q)):
        pin.centerOfMass(model, data, q[k], False)
        com[k] = data.com[0][0:3:2]
        for i, frame in enumerate(frames):
            soles[k, i] = pin.updateFramePlacement(model, data, frame).translation[0:3:2]
    planned_com = np.column_stack([plan["com_x"], plan["com_z"]])
    planned_foot = np.column_stack([plan["foot_x"], plan["foot_z"]])[:, None, :]
    com_error = np.max(np.linalg.norm(com - planned_com, axis=1), initial=0.0)
    sole_error = np.max(np.linalg.norm(soles - planned_foot, axis=2), initial=0.0)
    return float(com_error), float(sole_error)


def _listed_excursions(
    robot: Robot, refs: JointReferences, dyn: DynamicsCheck, positions: FloatArray, velocities: FloatArray
) -> tuple[list[str], list[str]]:
    """(failures, excursions): each limit excursion of the written motion, and whether the export lists it."""
    names = refs.joint_names
    listed = {(v.joint, v.kind) for v in refs.limit_violations}
    failures, excursions = [], []
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    vlim, effort = robot.velocity_cap, robot.effort_cap
    checks = (
        ("position", np.any((positions < lower) | (positions > upper), axis=0), "rad"),
        ("velocity", np.any(np.abs(velocities) > vlim, axis=0), "rad/s"),
    )
    for kind, broken, _ in checks:
        for j in np.flatnonzero(broken):
            excursions.append(f"{names[j]} {kind} beyond its limit")
            if (names[j], kind) not in listed:
                failures.append(f"{names[j]} {kind} leaves its limit but no {kind} violation is listed")
    torques = np.asarray(dyn.joint_torques)
    if not np.all(np.isfinite(torques)):
        failures.append("the joint torques of the true-dynamics check are not finite")
    for j in np.flatnonzero(np.max(np.abs(torques), axis=0, initial=0.0) > effort):
        excursions.append(f"{names[j]} torque beyond its effort limit {effort[j]:g} N m")
        if not any(w.startswith(f"{names[j]} needs") for w in dyn.warnings):
            failures.append(f"{names[j]} needs more torque than its {effort[j]:g} N m but no warning says so")
    for name, peak, allowed in zip(
        dyn.compliant_names, dyn.max_abs_deflection, dyn.max_deflection_allowed, strict=True
    ):
        if not (math.isfinite(float(peak)) and peak <= allowed):
            excursions.append(f"{name} deflection {peak:.4g} rad beyond its allowed {allowed:.4g} rad")
    return failures, excursions


def check_motion(refs: JointReferences, dyn: DynamicsCheck, robot: Robot, files: Mapping[str, bytes]) -> MotionCheck:
    """Check the rendered ``refs.csv`` and ``plan.csv`` on their own (see the module docstring).

    Args:
        refs: The references the files were rendered from (for the base pose, the rate and the listed violations).
        dyn: Their true-dynamics check (torques, deflections and warnings).
        robot: The robot.
        files: The rendered export (:func:`core.export.render_export`).
    """
    names = tuple(robot.joint_names)
    table, failures = _parse_refs(files["refs.csv"], names)
    phase, plan = _parse_plan(files["plan.csv"])
    n = len(names)
    time, positions, velocities = table[:, 0], table[:, 1 : 1 + n], table[:, 1 + n :]
    if not np.all(np.isfinite(table)):
        failures.append(f"refs.csv holds {int(np.sum(~np.isfinite(table)))} non-finite number(s)")
    for key, column in plan.items():
        # The ZMP is undefined in flight (empty fields); every other field is a finite number.
        if np.any(np.isinf(column)) or (not key.startswith("zmp_x") and np.any(np.isnan(column))):
            failures.append(f"plan.csv column {key} holds non-finite numbers")
    dt = 1.0 / refs.rate_hz
    steps = np.diff(time)
    if len(time) < 2 or time[0] != 0.0 or np.any(np.abs(steps - dt) > _TIME_TOLERANCE * max(1.0, time[-1])):
        failures.append(f"the time column is not uniform from 0 with step {dt:g} s")
    if len(time) != len(phase) or len(time) != len(refs):
        failures.append(f"refs.csv has {len(time)} rows, plan.csv {len(phase)}, the references {len(refs)}")
        return MotionCheck(tuple(failures), (), math.inf, math.inf, math.inf, math.inf)
    vlim = robot.velocity_cap
    step_ratio = np.abs(np.diff(positions, axis=0)) / (vlim * dt)
    fast = {v.joint for v in refs.limit_violations if v.kind == "velocity"}
    for j in np.flatnonzero(np.max(step_ratio, axis=0, initial=0.0) > 1.0 + STEP_TOLERANCE):
        k = int(np.argmax(step_ratio[:, j]))
        text = (
            f"{names[j]} moves {abs(positions[k + 1, j] - positions[k, j]):.4g} rad in one {dt:g} s step at "
            f"t = {time[k]:.4g} s, {step_ratio[k, j]:.3g} times its velocity limit {vlim[j]:g} rad/s × dt"
        )
        # A listed velocity violation of the joint covers its steps (the velocity check below still applies).
        if names[j] not in fast:
            failures.append(text)
    labels = np.array(phase)
    changes = labels[1:] != labels[:-1]
    mismatch, excess = _velocity_consistency(positions, velocities, dt, changes)
    with np.errstate(invalid="ignore"):
        relative = mismatch / vlim
        bad = (relative > VELOCITY_TOLERANCE) | (excess / vlim > IMPACT_TOLERANCE)
    for j in np.flatnonzero(np.any(bad, axis=0)):
        k = int(np.flatnonzero(bad[:, j])[0])
        failures.append(
            f"{names[j]}'s velocity column does not match its positions at t = {time[k]:.4g} s: the step's mean "
            f"velocity is {(positions[k + 1, j] - positions[k, j]) / dt:.4g} rad/s, the column reads "
            f"{velocities[k, j]:.4g} and {velocities[k + 1, j]:.4g} rad/s (at {refs.rate_hz:g} Hz the samples are too "
            "coarse for this motion: raise --rate)"
        )
    com_error, sole_error = _fk_errors(robot, np.asarray(refs.q)[:, :7], positions, plan)
    if not com_error <= POSITION_TOLERANCE:
        failures.append(
            f"the CoM by forward kinematics is {com_error:.3g} m from the plan (at most {POSITION_TOLERANCE:g} m)"
        )
    if not sole_error <= POSITION_TOLERANCE:
        failures.append(
            f"a sole by forward kinematics is {sole_error:.3g} m from the plan (at most {POSITION_TOLERANCE:g} m)"
        )
    limit_failures, excursions = _listed_excursions(robot, refs, dyn, positions, velocities)
    return MotionCheck(
        failures=tuple(failures + limit_failures),
        excursions=tuple(excursions),
        step_ratio_max=float(np.max(step_ratio, initial=0.0)),
        velocity_mismatch_max=float(np.nanmax(relative, initial=0.0)) if relative.size else 0.0,
        com_error_max=com_error,
        sole_error_max=sole_error,
    )


def verify_export(
    refs: JointReferences, dyn: DynamicsCheck, robot: Robot, files: Mapping[str, bytes], *, strict: bool = False
) -> MotionCheck:
    """Run :func:`check_motion` and refuse the export on a failure (with ``strict`` also on an excursion).

    Raises:
        UnsafeMotion: The first failure (or excursion) and how many there are.
    """
    try:
        result = check_motion(refs, dyn, robot, files)
    except (ValueError, IndexError, UnicodeDecodeError) as error:
        raise UnsafeMotion(f"the export cannot be read back for its check: {error}") from None
    if result.failures:
        raise UnsafeMotion(
            f"the exported motion fails its independent check: {result.failures[0]} "
            f"({len(result.failures)} problem(s) in all)"
        )
    if strict and result.excursions:
        raise UnsafeMotion(
            f"--strict: {result.excursions[0]} ({len(result.excursions)} limit excursion(s) in all; see "
            "`hop-designer check`)"
        )
    return result
