"""The ``robot.toml`` description format, parsed and checked field by field.

This module reads the file only: types, signs and required fields. Names (joints, frames) are
checked against the URDF by :mod:`robot._robot`, which knows the model. Every problem raises
:class:`robot.errors.RobotDescriptionError` whose message starts with the file and the field.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path
from typing import Any

from robot._simulation import SimulationSettings, parse_simulation
from robot.errors import RobotDescriptionError

__all__ = ["LegDescription", "RobotDescription", "SoleOffset", "package_share_dir", "parse_description"]

#: Packages a description may take its URDF from, and where they keep their files.
PACKAGES = {"example-robot-data": "cmeel.prefix/share"}
SIDES = ("left", "right")
SAGITTAL_ROLES = ("ankle_pitch", "knee_pitch", "hip_pitch")


@dataclass(frozen=True)
class SoleOffset:
    """A sole frame to create: ``xyz`` [m] in the frame of link ``parent``, axes of that link."""

    parent: str
    xyz: tuple[float, float, float]


@dataclass(frozen=True)
class LegDescription:
    """The sagittal joints and the sole of one leg, as written in the description."""

    side: str
    ankle_pitch: str
    knee_pitch: str
    hip_pitch: str
    sole_frame: str
    sole_offset: SoleOffset | None
    sign: float


@dataclass(frozen=True)
class RobotDescription:
    """A parsed ``robot.toml`` (names unchecked against the URDF).

    Attributes:
        path: The description file.
        name: Robot name (the ``name`` field, else the folder name).
        urdf_path: Resolved URDF file.
        package_dir: Directory that ``package://`` URIs resolve against (None: the URDF's folder).
        legs: Left and right leg.
        trunk_pitch_joint: Waist pitch joint held at nominal, or None.
        sole_x: (min, max) [m] of the support rectangle along the sole frame x.
        sole_y: (min, max) [m] along the sole frame y.
        compliant: (joint, stiffness [N m/rad], max_deflection [rad]) per compliant joint.
        nominal_sagittal: (ankle, knee, hip) [rad] of the nominal posture, left leg URDF values.
        nominal_joints: Other joints' nominal values [rad]; unlisted joints are 0.
        total_mass: Documented total mass [kg] checked against the URDF, or None.
        hop_preset: Default hop parameters of this robot (planner keys), possibly empty.
        simulation: The optional ``[simulation]`` table (:mod:`robot._simulation`), defaults when absent.
    """

    path: Path
    name: str
    urdf_path: Path
    package_dir: Path | None
    legs: tuple[LegDescription, LegDescription]
    trunk_pitch_joint: str | None
    sole_x: tuple[float, float]
    sole_y: tuple[float, float]
    compliant: tuple[tuple[str, float, float], ...]
    nominal_sagittal: tuple[float, float, float]
    nominal_joints: dict[str, float] = field(default_factory=dict)
    total_mass: float | None = None
    hop_preset: dict[str, float | int | str] = field(default_factory=dict)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)


def package_share_dir(package: str, where: str) -> Path:
    """Return the directory of an installed data package (``share/``, holding ``<package>/``).

    Args:
        package: Distribution name, one of ``PACKAGES``.
        where: Field name for the error message.

    Raises:
        RobotDescriptionError: Unknown or not installed package.
    """
    if package not in PACKAGES:
        raise RobotDescriptionError(f"{where}: unknown package {package!r}; valid packages: {', '.join(PACKAGES)}")
    try:
        dist = distribution(package)
    except PackageNotFoundError:
        raise RobotDescriptionError(f"{where}: package {package!r} is not installed (pip install {package})") from None
    return Path(str(dist.locate_file(PACKAGES[package])))


class _Reader:
    """Typed access to the TOML tables, with errors that name the file and the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, message: str) -> RobotDescriptionError:
        return RobotDescriptionError(f"{self.path}: field {key!r}: {message}")

    def get(self, table: dict[str, Any], key: str, prefix: str, kind: type, required: bool = True) -> Any:
        full = f"{prefix}{key}"
        if key not in table:
            if required:
                raise self.fail(full, "missing")
            return None
        value = table[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise self.fail(full, f"expected a {kind.__name__}, got {value!r}")
        return value

    def pair(self, table: dict[str, Any], key: str, prefix: str) -> tuple[float, float]:
        value = self.floats(table, key, prefix, 2)
        if not value[0] < value[1]:
            raise self.fail(f"{prefix}{key}", f"expected [min, max] with min < max [m], got {list(value)}")
        return value[0], value[1]

    def floats(self, table: dict[str, Any], key: str, prefix: str, n: int) -> tuple[float, ...]:
        value = self.get(table, key, prefix, list)
        if len(value) != n or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            raise self.fail(f"{prefix}{key}", f"expected {n} numbers, got {value!r}")
        return tuple(float(v) for v in value)


def _leg(reader: _Reader, doc: dict[str, Any], side: str) -> LegDescription:
    prefix = f"legs.{side}."
    legs = reader.get(doc, "legs", "", dict)
    table = legs.get(side)
    if not isinstance(table, dict):
        raise reader.fail(f"legs.{side}", "missing table")
    names = [reader.get(table, role, prefix, str) for role in SAGITTAL_ROLES]
    sign = reader.get(table, "sign", prefix, float, required=False)
    sign = 1.0 if sign is None else sign
    if sign not in (1.0, -1.0):
        raise reader.fail(f"{prefix}sign", f"expected 1 or -1 (q_{side} = sign * q_sag), got {sign!r}")
    sole_frame = reader.get(table, "sole_frame", prefix, str)
    parent = reader.get(table, "sole_parent", prefix, str, required=False)
    offset = None
    if parent is not None:
        xyz = reader.floats(table, "sole_offset", prefix, 3)
        offset = SoleOffset(parent, (xyz[0], xyz[1], xyz[2]))
    return LegDescription(side, names[0], names[1], names[2], sole_frame, offset, sign)


def _compliant(reader: _Reader, doc: dict[str, Any]) -> tuple[tuple[str, float, float], ...]:
    entries = doc.get("compliant", [])
    if not isinstance(entries, list):
        raise reader.fail("compliant", "expected an array of tables [[compliant]]")
    result = []
    for i, entry in enumerate(entries):
        prefix = f"compliant[{i}]."
        if not isinstance(entry, dict):
            raise reader.fail(f"compliant[{i}]", f"expected a table, got {entry!r}")
        joint = reader.get(entry, "joint", prefix, str)
        stiffness = reader.get(entry, "stiffness", prefix, float)
        deflection = reader.get(entry, "max_deflection", prefix, float)
        if not stiffness > 0.0:
            raise reader.fail(f"{prefix}stiffness", f"must be > 0 [N m/rad], got {stiffness} for joint {joint!r}")
        if not deflection > 0.0:
            raise reader.fail(f"{prefix}max_deflection", f"must be > 0 [rad], got {deflection} for joint {joint!r}")
        result.append((joint, stiffness, deflection))
    return tuple(result)


def _preset_value(reader: _Reader, table: dict[str, Any], key: str) -> float | int | str:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise reader.fail(f"hop_preset.{key}", f"expected a number or a string, got {value!r}")
    return value


def _urdf(reader: _Reader, doc: dict[str, Any]) -> tuple[Path, Path | None]:
    urdf = reader.get(doc, "urdf", "", str)
    package = reader.get(doc, "package", "", str, required=False)
    if package is None:
        path = (reader.path.parent / urdf).resolve()
        package_dir = None
    else:
        package_dir = package_share_dir(package, f"{reader.path}: field 'package'")
        path = package_dir / package / urdf
    if not path.is_file():
        raise reader.fail("urdf", f"file not found: {path}")
    return path, package_dir


def parse_description(path: Path) -> RobotDescription:
    """Read and check a ``robot.toml`` file.

    Args:
        path: The description file.

    Returns:
        The description, with the URDF path resolved.

    Raises:
        RobotDescriptionError: Missing or malformed file, missing field, wrong type or sign.
    """
    if not path.is_file():
        raise RobotDescriptionError(f"{path}: robot description not found")
    reader = _Reader(path)
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise RobotDescriptionError(f"{path}: malformed TOML: {error}") from None
    name = reader.get(doc, "name", "", str, required=False) or path.parent.name
    urdf_path, package_dir = _urdf(reader, doc)
    legs = (_leg(reader, doc, "left"), _leg(reader, doc, "right"))
    trunk = reader.get(doc, "trunk", "", dict, required=False) or {}
    trunk_pitch = reader.get(trunk, "pitch_joint", "trunk.", str, required=False) or None
    sole = reader.get(doc, "sole", "", dict)
    nominal = reader.get(doc, "nominal", "", dict)
    sagittal = reader.floats(nominal, "sagittal", "nominal.", 3)
    joints = reader.get(nominal, "joints", "nominal.", dict, required=False) or {}
    nominal_joints = {k: reader.get(joints, k, "nominal.joints.", float) for k in joints}
    preset = reader.get(doc, "hop_preset", "", dict, required=False) or {}
    hop_preset = {k: _preset_value(reader, preset, k) for k in preset}
    total_mass = reader.get(doc, "total_mass", "", float, required=False)
    return RobotDescription(
        path=path,
        name=name,
        urdf_path=urdf_path,
        package_dir=package_dir,
        legs=legs,
        trunk_pitch_joint=trunk_pitch,
        sole_x=reader.pair(sole, "x", "sole."),
        sole_y=reader.pair(sole, "y", "sole."),
        compliant=_compliant(reader, doc),
        nominal_sagittal=(sagittal[0], sagittal[1], sagittal[2]),
        nominal_joints=nominal_joints,
        total_mass=total_mass,
        hop_preset=hop_preset,
        simulation=parse_simulation(path, doc),
    )
