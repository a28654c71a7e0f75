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
from robot._toml_values import finite as _finite
from robot._toml_values import short as _short
from robot.errors import RobotDescriptionError

__all__ = [
    "MAX_DESCRIPTION_BYTES",
    "LegDescription",
    "RobotDescription",
    "SoleOffset",
    "check_roles",
    "check_springs",
    "field_error",
    "package_share_dir",
    "parse_description",
]

#: Packages a description may take its URDF from, and where they keep their files.
PACKAGES = {"example-robot-data": "cmeel.prefix/share"}
SIDES = ("left", "right")
SAGITTAL_ROLES = ("ankle_pitch", "knee_pitch", "hip_pitch")
#: Largest robot.toml accepted [bytes].
MAX_DESCRIPTION_BYTES = 1_000_000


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
    package: str | None = None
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


#: The fields and tables of a ``robot.toml`` (anything else is refused, naming these).
DESCRIPTION_TABLES = (
    "name",
    "package",
    "urdf",
    "total_mass",
    "legs",
    "trunk",
    "sole",
    "nominal",
    "compliant",
    "hop_preset",
    "simulation",
)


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
        if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
            if not _finite(value):
                raise self.fail(full, f"expected a finite number, got {_short(value)}")
            value = float(value)
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise self.fail(full, f"expected a {kind.__name__}, got {_short(value)}")
        return value

    def only(self, table: dict[str, Any], prefix: str, valid: tuple[str, ...]) -> None:
        """Refuse a key of ``table`` that is not in ``valid`` (a typo would otherwise go unread)."""
        for key in table:
            if key not in valid:
                raise self.fail(f"{prefix}{key}", f"unknown field; valid: {', '.join(valid)}")

    def pair(self, table: dict[str, Any], key: str, prefix: str) -> tuple[float, float]:
        value = self.floats(table, key, prefix, 2)
        if not value[0] < value[1]:
            raise self.fail(f"{prefix}{key}", f"expected [min, max] with min < max [m], got {list(value)}")
        return value[0], value[1]

    def floats(self, table: dict[str, Any], key: str, prefix: str, n: int) -> tuple[float, ...]:
        value = self.get(table, key, prefix, list)
        if len(value) != n or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and _finite(v) for v in value
        ):
            raise self.fail(f"{prefix}{key}", f"expected {n} finite numbers, got {_short(value)}")
        return tuple(float(v) for v in value)


def _leg(reader: _Reader, doc: dict[str, Any], side: str) -> LegDescription:
    prefix = f"legs.{side}."
    legs = reader.get(doc, "legs", "", dict)
    table = legs.get(side)
    if not isinstance(table, dict):
        raise reader.fail(f"legs.{side}", "missing table")
    reader.only(table, prefix, (*SAGITTAL_ROLES, "sign", "sole_frame", "sole_parent", "sole_offset"))
    names = [reader.get(table, role, prefix, str) for role in SAGITTAL_ROLES]
    sign = reader.get(table, "sign", prefix, float, required=False)
    sign = 1.0 if sign is None else sign
    if sign not in (1.0, -1.0):
        raise reader.fail(f"{prefix}sign", f"expected 1 or -1 (q_{side} = sign * q_sag), got {sign!r}")
    sole_frame = reader.get(table, "sole_frame", prefix, str)
    parent = reader.get(table, "sole_parent", prefix, str, required=False)
    offset = None
    if parent is None and "sole_offset" in table:
        raise reader.fail(f"{prefix}sole_offset", "given without sole_parent (the link it is measured in)")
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
        reader.only(entry, prefix, ("joint", "stiffness", "max_deflection"))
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
        raise reader.fail(f"hop_preset.{key}", f"expected a number or a string, got {_short(value)}")
    if isinstance(value, int | float) and not (_finite(value) and abs(value) <= 1e9):
        raise reader.fail(f"hop_preset.{key}", f"expected a finite number of at most 1e9, got {_short(value)}")
    return value


def _urdf(reader: _Reader, doc: dict[str, Any]) -> tuple[Path, Path | None]:
    urdf = reader.get(doc, "urdf", "", str)
    package = reader.get(doc, "package", "", str, required=False)
    if package is None:
        path = (reader.path.parent / urdf).resolve()
        package_dir = None
    else:
        package_dir = package_share_dir(package, f"{reader.path}: field 'package'")
        path = (package_dir / package / urdf).resolve()
        if not path.is_relative_to((package_dir / package).resolve()):
            raise reader.fail(
                "urdf", f"{urdf!r} resolves to {path}, outside the package's data {package_dir / package}"
            )
    if path.suffix.lower() != ".urdf":
        raise reader.fail("urdf", f"{urdf!r} is not a .urdf file")
    if not path.is_file():
        raise reader.fail("urdf", f"file not found: {path}")
    return path, package_dir


def _read_toml(path: Path) -> dict[str, Any]:
    """The TOML document: at most MAX_DESCRIPTION_BYTES, UTF-8 (a BOM allowed), bounded nesting."""
    size = path.stat().st_size
    if size > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(
            f"{path}: {size} bytes, more than the {MAX_DESCRIPTION_BYTES} a robot.toml may have"
        )
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except UnicodeDecodeError as error:
        raise RobotDescriptionError(f"{path}: not UTF-8 text: {error}") from None
    except tomllib.TOMLDecodeError as error:
        raise RobotDescriptionError(f"{path}: malformed TOML: {error}") from None
    except RecursionError:
        raise RobotDescriptionError(f"{path}: malformed TOML: arrays or tables nested too deeply") from None


def field_error(desc: RobotDescription, key: str, message: str) -> RobotDescriptionError:
    """The error of field ``key`` of the description: "<robot.toml>: field 'key': message"."""
    return RobotDescriptionError(f"{desc.path}: field {key!r}: {message}")


def check_roles(desc: RobotDescription) -> None:
    """Refuse a joint named in two roles (two sagittal roles, the trunk, or a spring listed twice).

    A sagittal joint may also be compliant (the ankle and knee springs); anything else is one role per joint.

    Raises:
        RobotDescriptionError: Naming the field and the joint's other role.
    """
    roles: dict[str, str] = {}
    for leg in desc.legs:
        for role in SAGITTAL_ROLES:
            name, key = getattr(leg, role), f"legs.{leg.side}.{role}"
            if roles.setdefault(name, key) != key:
                raise field_error(desc, key, f"joint {name!r} is already {roles[name]}; each joint has one role")
    trunk = desc.trunk_pitch_joint
    if trunk is not None and trunk in roles:
        raise field_error(
            desc, "trunk.pitch_joint", f"joint {trunk!r} is already {roles[trunk]}; each joint has one role"
        )
    seen: dict[str, int] = {}
    for i, (joint, _, _) in enumerate(desc.compliant):
        if joint in seen:
            raise field_error(desc, f"compliant[{i}].joint", f"joint {joint!r} is already compliant[{seen[joint]}]")
        if joint == trunk:
            raise field_error(
                desc, f"compliant[{i}].joint", f"joint {joint!r} is the trunk pitch joint, which is held rigid"
            )
        seen[joint] = i


def check_springs(desc: RobotDescription) -> None:
    """Refuse a spring off the legs' sagittal chain, or on one leg's joint whose twin on the other leg has none.

    Raises:
        RobotDescriptionError: Naming the field, the joint and its missing twin.
    """
    roles = {getattr(leg, role): f"legs.{leg.side}.{role}" for leg in desc.legs for role in SAGITTAL_ROLES}
    seen = {joint: i for i, (joint, _, _) in enumerate(desc.compliant)}
    for joint, i in seen.items():
        if joint not in roles:
            raise field_error(
                desc,
                f"compliant[{i}].joint",
                f"joint {joint!r} is not a legs' ankle_pitch, knee_pitch or hip_pitch: the hop's model (the sagittal "
                "chain, both legs in sync) has its springs there only, and one elsewhere would go unmodelled",
            )
    for joint, i in seen.items():
        side, role = roles[joint].split(".")[1:]
        for leg in desc.legs:
            twin = getattr(leg, role)
            if leg.side != side and twin not in seen:
                raise field_error(
                    desc,
                    f"compliant[{i}].joint",
                    f"joint {joint!r} (legs.{side}.{role}) is compliant but its twin {twin!r} (legs.{leg.side}."
                    f"{role}) is not: the legs move in sync, so their springs come in pairs; add a [[compliant]] "
                    f"entry for {twin!r}, or remove this one",
                )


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
    doc = _read_toml(path)
    reader.only(doc, "", DESCRIPTION_TABLES)
    name = reader.get(doc, "name", "", str, required=False) or path.parent.name
    urdf_path, package_dir = _urdf(reader, doc)
    reader.only(reader.get(doc, "legs", "", dict), "legs.", ("left", "right"))
    legs = (_leg(reader, doc, "left"), _leg(reader, doc, "right"))
    trunk = reader.get(doc, "trunk", "", dict, required=False) or {}
    reader.only(trunk, "trunk.", ("pitch_joint",))
    trunk_pitch = reader.get(trunk, "pitch_joint", "trunk.", str, required=False) or None
    sole = reader.get(doc, "sole", "", dict)
    reader.only(sole, "sole.", ("x", "y"))
    nominal = reader.get(doc, "nominal", "", dict)
    reader.only(nominal, "nominal.", ("sagittal", "joints"))
    sagittal = reader.floats(nominal, "sagittal", "nominal.", 3)
    joints = reader.get(nominal, "joints", "nominal.", dict, required=False) or {}
    nominal_joints = {k: reader.get(joints, k, "nominal.joints.", float) for k in joints}
    preset = reader.get(doc, "hop_preset", "", dict, required=False) or {}
    hop_preset = {k: _preset_value(reader, preset, k) for k in preset}
    total_mass = reader.get(doc, "total_mass", "", float, required=False)
    if total_mass is not None and not total_mass > 0.0:
        raise reader.fail("total_mass", f"must be > 0 [kg], got {total_mass}")
    compliant = _compliant(reader, doc)
    return RobotDescription(
        path=path,
        name=name,
        urdf_path=urdf_path,
        package_dir=package_dir,
        legs=legs,
        trunk_pitch_joint=trunk_pitch,
        sole_x=reader.pair(sole, "x", "sole."),
        sole_y=reader.pair(sole, "y", "sole."),
        compliant=compliant,
        nominal_sagittal=(sagittal[0], sagittal[1], sagittal[2]),
        nominal_joints=nominal_joints,
        total_mass=total_mass,
        hop_preset=hop_preset,
        package=reader.get(doc, "package", "", str, required=False),
        simulation=parse_simulation(path, doc),
    )
