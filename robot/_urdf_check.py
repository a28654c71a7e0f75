"""The URDF of a description checked as physics and as a set of files, before Pinocchio reads it.

* Files: the URDF is the ``.urdf`` file the ``robot.toml`` names (inside the package's data for
  ``package = "..."``), and must be URDF XML; every mesh it names resolves inside the robot's folder
  (the folder of its ``robot.toml`` or of its URDF) or, for ``package = "..."``, inside that
  package's data folder; nothing else is ever opened (:func:`resolve_resource` is also the
  viewer's file handler).
* Physics: every ``<inertial>`` has a finite mass ≥ 0 and a finite inertia tensor (symmetric by the
  URDF's six values, and checked so in the built model) that is positive definite, or zero for a
  point mass (TALOS' sensor frames are point masses of 0.01-0.1 kg; zero up to round-off, 1e-15 kg m²), whose principal moments obey
  the triangle inequality (I₃ ≤ I₁ + I₂); origins finite; the robot's total mass positive.
* Pinocchio's URDF parser (urdfdom) reports problems on stderr and goes on with zero inertia; its
  output is captured (:func:`build_model_checked`) and turned into :class:`RobotDescriptionError`.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from robot.errors import RobotDescriptionError

__all__ = [
    "MAX_URDF_BYTES",
    "POINT_MASS_INERTIA",
    "allowed_roots",
    "build_model_checked",
    "check_inertials",
    "check_urdf",
    "resolve_resource",
]

#: Largest URDF accepted [bytes] (TALOS' is 0.1 MB).
MAX_URDF_BYTES = 20_000_000
#: Relative tolerance of the inertia tensor's symmetry and triangle inequality [-].
_INERTIA_TOLERANCE = 1e-9
#: Largest principal moment [kg m²] of a tensor read as zero (a point mass): iCub's head writes its zero inertia
#: with round-off (principal moments −2.4e-35, 0, 2.4e-35); a 1 g bead of 1 mm has 4e-10.
POINT_MASS_INERTIA = 1e-15


def allowed_roots(
    description_path: Path, urdf_path: Path, package_dir: Path | None, package: str | None
) -> tuple[Path, ...]:
    """Folders a description's meshes may lie in: its folder and its URDF's, or the named package's data folder."""
    if package_dir is not None and package is not None:
        return ((package_dir / package).resolve(),)
    return tuple(dict.fromkeys((description_path.parent.resolve(), urdf_path.parent.resolve())))


def _named_inside(path: Path, roots: tuple[Path, ...]) -> bool:
    """Whether ``path``, its links not followed, names a place inside ``roots``."""
    named = Path(os.path.abspath(path))
    return any(named == root or named.is_relative_to(root) for root in roots)


def _inside(path: Path, roots: tuple[Path, ...]) -> bool:
    real = path.resolve()
    return any(real == root or real.is_relative_to(root) for root in roots)


def resolve_resource(filename: str, urdf_dir: Path, package_dir: Path | None, roots: tuple[Path, ...]) -> Path:
    """Resolve a file named by the URDF (``package://``, ``file://`` or relative) inside ``roots``.

    Raises:
        RobotDescriptionError: The name resolves outside the robot's folder or the package's data.
    """
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        if package_dir is not None:
            candidates = [package_dir / rest]
        else:
            package, _, inner = rest.partition("/")
            candidates = [urdf_dir / package / inner, urdf_dir / inner]
    elif filename.startswith("file://"):
        candidates = [Path(filename[len("file://") :])]
    else:
        candidates = [urdf_dir / filename]
    for candidate in candidates:
        if _inside(candidate, roots) and candidate.is_file():
            return candidate.resolve()
    linked = [c for c in candidates if c.is_file() and not _inside(c, roots) and _named_inside(c, roots)]
    if linked:  # a symbolic link inside the folder into another one: the file exists, where a description may not reach
        raise RobotDescriptionError(
            f"{filename!r}: {linked[0]} is {linked[0].resolve()}, outside the robot's files "
            f"({', '.join(str(r) for r in roots)}); copy the file there instead of linking it"
        )
    if not any(_inside(c, roots) for c in candidates):
        raise RobotDescriptionError(
            f"{filename!r} resolves outside the robot's files ({', '.join(str(r) for r in roots)}); a description "
            "may only name files inside its own folder or its package's data"
        )
    raise RobotDescriptionError(f"{filename!r}: file not found ({', '.join(str(c) for c in candidates)})")


def _numbers(element: ET.Element, attribute: str, count: int, where: str) -> list[float]:
    text = element.get(attribute, "0 0 0" if count == 3 else "0")
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise RobotDescriptionError(f"{where}: {attribute}={text!r} is not {count} number(s)") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise RobotDescriptionError(f"{where}: {attribute}={text!r} must be {count} finite number(s)")
    return values


def check_inertials(root: ET.Element, where: str) -> None:
    """Check every link's ``<inertial>``: mass finite > 0, inertia finite, symmetric, positive definite, triangle.

    Raises:
        RobotDescriptionError: Naming the URDF, the link and the values.
    """
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        at = f"{where}: link {link.get('name')!r}"
        mass_element, inertia = inertial.find("mass"), inertial.find("inertia")
        mass = _numbers(mass_element, "value", 1, f"{at} <mass>")[0] if mass_element is not None else 0.0
        if not mass >= 0.0:
            raise RobotDescriptionError(f"{at}: mass {mass:g} kg must not be negative")
        origin = inertial.find("origin")
        if origin is not None:
            _numbers(origin, "xyz", 3, f"{at} <inertial><origin>")
            _numbers(origin, "rpy", 3, f"{at} <inertial><origin>")
        if inertia is None:
            raise RobotDescriptionError(f"{at}: <inertial> has no <inertia>")
        ixx, ixy, ixz, iyy, iyz, izz = (
            _numbers(inertia, key, 1, f"{at} <inertia>")[0] for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        moments = np.linalg.eigvalsh(tensor)
        scale = float(np.max(np.abs(moments)))
        point_mass = scale <= POINT_MASS_INERTIA
        if not point_mass and not moments[0] > _INERTIA_TOLERANCE * scale:
            raise RobotDescriptionError(
                f"{at}: inertia tensor is not positive definite (principal moments {moments.tolist()} kg m²; "
                "only a point mass may have all zero)"
            )
        if mass == 0.0 and not point_mass:
            raise RobotDescriptionError(
                f"{at}: mass 0 kg with a non-zero inertia tensor (principal moments {moments.tolist()} kg m²): no "
                "body has inertia without mass; in a copy of the URDF give the link its mass (and robot.toml's "
                "total_mass the new sum), or zero its inertia if it is a massless frame"
            )
        if not point_mass and moments[2] > (moments[0] + moments[1]) * (1.0 + _INERTIA_TOLERANCE):
            raise RobotDescriptionError(
                f"{at}: principal moments {moments.tolist()} kg m² break the triangle inequality "
                f"(I₃ = {moments[2]:.6g} > I₁ + I₂ = {moments[0] + moments[1]:.6g}): no body has this inertia"
            )


def check_urdf(urdf_path: Path, package_dir: Path | None, roots: tuple[Path, ...], where: str) -> None:
    """Check the URDF file: at most :data:`MAX_URDF_BYTES`, URDF XML, inertials, meshes inside ``roots``.

    Raises:
        RobotDescriptionError: Naming ``where`` (the description's field) and the problem.
    """
    size = urdf_path.stat().st_size
    if size > MAX_URDF_BYTES:
        raise RobotDescriptionError(f"{where}: {urdf_path} is {size} bytes, more than {MAX_URDF_BYTES} bytes")
    try:
        root = ET.parse(urdf_path).getroot()
    except (ET.ParseError, RecursionError) as error:
        raise RobotDescriptionError(f"{where}: {urdf_path} is not valid XML: {error}") from None
    if root.tag != "robot":
        raise RobotDescriptionError(
            f"{where}: {urdf_path} is not a URDF (its root element is <{root.tag}>, not <robot>)"
        )
    check_inertials(root, str(urdf_path))
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        try:
            resolve_resource(filename, urdf_path.parent, package_dir, roots)
        except RobotDescriptionError as error:
            raise RobotDescriptionError(f"{urdf_path}: mesh {error}") from None


def build_model_checked(urdf_path: Path, where: str) -> pin.Model:
    """Build the free-flyer Pinocchio model; anything urdfdom reports on stderr refuses the URDF.

    Raises:
        RobotDescriptionError: Pinocchio cannot read the file, or urdfdom reported a problem.
    """
    with tempfile.TemporaryFile() as captured:
        saved = os.dup(2)
        try:
            os.dup2(captured.fileno(), 2)
            try:
                model: pin.Model | None = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
                failure = ""
            except (RuntimeError, ValueError) as error:
                model, failure = None, str(error)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        captured.seek(0)
        report = " / ".join(line.strip() for line in captured.read(4000).decode("utf-8", "replace").splitlines()[:3])
    if model is None:
        detail = f" ({report})" if report else ""
        raise RobotDescriptionError(f"{where}: Pinocchio cannot read {urdf_path}: {failure}{detail}")
    for jid in range(1, model.njoints):
        inertia = model.inertias[jid]
        tensor = np.asarray(inertia.inertia)
        finite = math.isfinite(inertia.mass) and np.all(np.isfinite(inertia.lever)) and np.all(np.isfinite(tensor))
        if not (finite and inertia.mass >= 0.0 and np.allclose(tensor, tensor.T, rtol=0.0, atol=1e-12)):
            raise RobotDescriptionError(
                f"{where}: body of joint {model.names[jid]!r} in {urdf_path} has mass {inertia.mass} kg and inertia "
                f"{tensor.tolist()} kg m² (finite, symmetric, mass ≥ 0 needed)"
            )
    for jid in range(2, model.njoints):
        iq, iv = model.joints[jid].idx_q, model.joints[jid].idx_v
        low, high = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        speed, effort = float(model.velocityLimit[iv]), float(model.effortLimit[iv])
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise RobotDescriptionError(f"{where}: joint {model.names[jid]!r}: position limits [{low}, {high}] rad")
        if not (math.isfinite(speed) and speed >= 0.0 and math.isfinite(effort) and effort >= 0.0):
            raise RobotDescriptionError(
                f"{where}: joint {model.names[jid]!r}: velocity limit {speed} rad/s and effort {effort} N m "
                "must be finite and not negative (0: no limit given, for a joint that holds still)"
            )
    if report:
        raise RobotDescriptionError(f"{where}: the URDF parser reports a problem in {urdf_path}: {report}")
    return model
