"""Generator of the default robot's URDF, ``robot/compliant_biped/compliant_biped.urdf``.

Every link is a union of primitives (boxes and cylinders), and its inertial is computed from
those same primitives (each one solid and homogeneous, combined with the parallel-axis theorem),
so that mass, CoM and inertia are consistent with what the viewer draws. Lengths are Table I of
the paper; the masses and the reasons for them are documented in ``compliant_biped/robot.toml``.

Run ``python -m robot._compliant_biped_urdf`` to rewrite the file, ``--check`` to verify that the
committed file is what this generator produces (a test does this).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["URDF_PATH", "urdf_text"]

URDF_PATH = Path(__file__).parent / "compliant_biped" / "compliant_biped.urdf"

UPPER_LEG = 0.22663  # [m] hip pitch axis -> knee axis (Table I)
LOWER_LEG = 0.2033  # [m] knee axis -> ankle pitch axis (Table I)
ANKLE_SOLE = 0.0603  # [m] ankle axis -> sole surface (Table I)
HIP_Y = 0.075  # [m] lateral offset of each hip yaw axis from the pelvis centre
HIP_YAW_Z = -0.035  # [m] hip yaw joint below the pelvis origin
HIP_ROLL_Z = -0.035  # [m] hip roll (and pitch) axis below the hip yaw joint
WAIST_YAW_Z = 0.05  # [m] waist yaw joint above the pelvis origin
WAIST_ROLL_Z = 0.03  # [m] waist roll (and pitch) axis above the waist yaw joint

COLOURS = {
    "pelvis": (0.55, 0.57, 0.60),
    "trunk": (0.30, 0.45, 0.70),
    "waist": (0.80, 0.80, 0.82),
    "hip": (0.95, 0.55, 0.15),
    "thigh": (0.20, 0.35, 0.75),
    "spring": (0.60, 0.90, 0.55),  # light green: the compliant joints, as in the paper's Fig. 1
    "shank": (0.25, 0.60, 0.35),
    "foot": (0.20, 0.20, 0.22),
}


@dataclass(frozen=True)
class Part:
    """One homogeneous solid primitive of a link.

    Attributes:
        kind: "box" or "cylinder".
        size: Box (x, y, z) extents [m], or cylinder (radius, length) [m].
        xyz: Centre in the link frame [m].
        axis: Cylinder axis in the link frame, "x", "y" or "z" (ignored for boxes).
        mass: [kg].
        colour: Key of ``COLOURS``.
    """

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    axis: str
    mass: float
    colour: str

    def inertia_about_centre(self) -> np.ndarray:
        """Return the 3x3 rotational inertia [kg m^2] about the part's centre, link axes."""
        m = self.mass
        if self.kind == "box":
            a, b, c = self.size
            return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0
        r, h = self.size
        radial = m * (3.0 * r * r + h * h) / 12.0
        axial = m * r * r / 2.0
        diag = [radial, radial, radial]
        diag["xyz".index(self.axis)] = axial
        return np.diag(diag)


def box(size: tuple[float, float, float], xyz: tuple[float, float, float], mass: float, colour: str) -> Part:
    """Return a box part of ``size`` [m] centred at ``xyz`` [m]."""
    return Part("box", size, xyz, "z", mass, colour)


def cyl(r: float, h: float, axis: str, xyz: tuple[float, float, float], mass: float, colour: str) -> Part:
    """Return a cylinder part of radius ``r`` [m] and length ``h`` [m] along ``axis``."""
    return Part("cylinder", (r, h), xyz, axis, mass, colour)


def _fmt(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _link_xml(name: str, parts: list[Part]) -> str:
    mass = sum(p.mass for p in parts)
    com = np.sum([p.mass * np.array(p.xyz) for p in parts], axis=0) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = np.array(p.xyz) - com
        inertia += p.inertia_about_centre() + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    rpy_of_axis = {"x": (0.0, math.pi / 2, 0.0), "y": (math.pi / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}
    lines = [f'  <link name="{name}">', "    <inertial>"]
    lines.append(f'      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>')
    lines.append(f'      <mass value="{mass:.9g}"/>')
    ixx, iyy, izz = inertia[0, 0], inertia[1, 1], inertia[2, 2]
    ixy, ixz, iyz = inertia[0, 1], inertia[0, 2], inertia[1, 2]
    lines.append(
        f'      <inertia ixx="{ixx:.9g}" ixy="{ixy:.9g}" ixz="{ixz:.9g}" '
        f'iyy="{iyy:.9g}" iyz="{iyz:.9g}" izz="{izz:.9g}"/>'
    )
    lines.append("    </inertial>")
    for p in parts:
        rpy = rpy_of_axis[p.axis] if p.kind == "cylinder" else (0.0, 0.0, 0.0)
        if p.kind == "box":
            geometry = f'<box size="{_fmt(p.size)}"/>'
        else:
            geometry = f'<cylinder radius="{p.size[0]:.9g}" length="{p.size[1]:.9g}"/>'
        for tag in ("visual", "collision"):
            lines.append(f"    <{tag}>")
            lines.append(f'      <origin xyz="{_fmt(p.xyz)}" rpy="{_fmt(rpy)}"/>')
            lines.append(f"      <geometry>{geometry}</geometry>")
            if tag == "visual":
                lines.append(f'      <material name="{p.colour}"/>')
            lines.append(f"    </{tag}>")
    lines.append("  </link>")
    return "\n".join(lines)


@dataclass(frozen=True)
class Joint:
    """One revolute joint: name, parent, child, origin [m], axis, limits (rad, N m, rad/s)."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: str
    lower: float
    upper: float
    effort: float
    velocity: float

    def xml(self) -> str:
        """Return the URDF ``<joint>`` element."""
        axis = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[self.axis]
        return (
            f'  <joint name="{self.name}" type="revolute">\n'
            f'    <parent link="{self.parent}"/>\n    <child link="{self.child}"/>\n'
            f'    <origin xyz="{_fmt(self.xyz)}" rpy="0 0 0"/>\n    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{self.lower:.9g}" upper="{self.upper:.9g}" '
            f'effort="{self.effort:.9g}" velocity="{self.velocity:.9g}"/>\n'
            f"  </joint>"
        )


def _leg(side: str, y_sign: float) -> tuple[list[str], list[Joint]]:
    p = side[0]
    links = [
        _link_xml(f"{p}_hip_yaw_link", [cyl(0.045, 0.06, "z", (0, 0, -0.005), 0.9, "hip")]),
        _link_xml(f"{p}_hip_roll_link", [cyl(0.05, 0.10, "x", (0, 0, 0), 1.3, "hip")]),
        _link_xml(
            f"{p}_thigh_link",
            [
                cyl(0.05, 0.08, "y", (0, 0, 0), 1.4, "hip"),  # hip pitch actuator
                box((0.06, 0.06, 0.16), (0, 0, -0.12), 1.2, "thigh"),  # beam with the knee drive
            ],
        ),
        _link_xml(
            f"{p}_shank_link",
            [
                cyl(0.045, 0.075, "y", (0, 0, 0), 0.7, "spring"),  # knee series-elastic output
                box((0.05, 0.05, 0.15), (0, 0, -0.10), 0.6, "shank"),  # beam with the ankle drive
            ],
        ),
        _link_xml(f"{p}_ankle_link", [cyl(0.03, 0.065, "y", (0, 0, 0), 0.3, "spring")]),
        _link_xml(
            f"{p}_foot_link",
            [
                box((0.04, 0.05, 0.035), (0, 0, -0.0253), 0.116, "foot"),  # ankle roll bracket
                box((0.17, 0.09, 0.025), (0.0, 0, -ANKLE_SOLE + 0.0125), 0.3, "foot"),  # sole plate, centred
            ],
        ),
    ]
    s = y_sign
    joints = [
        Joint(f"{p}_hip_yaw", "pelvis", f"{p}_hip_yaw_link", (0, s * HIP_Y, HIP_YAW_Z), "z", -0.6, 0.6, 40, 6),
        Joint(f"{p}_hip_roll", f"{p}_hip_yaw_link", f"{p}_hip_roll_link", (0, 0, HIP_ROLL_Z), "x", -0.5, 0.5, 60, 6),
        # Hip pitch 17 and knee 10 rad/s (were 7 and 8, our assumptions: Table I gives no speeds): the paper's
        # experiment, which the robot performed (§IV), needs 16.4 and 9.2 rad/s here; see robot.toml.
        Joint(f"{p}_hip_pitch", f"{p}_hip_roll_link", f"{p}_thigh_link", (0, 0, 0), "y", -2.0, 0.6, 80, 17),
        Joint(f"{p}_knee_pitch", f"{p}_thigh_link", f"{p}_shank_link", (0, 0, -UPPER_LEG), "y", 0.0, 2.3, 80, 10),
        Joint(f"{p}_ankle_pitch", f"{p}_shank_link", f"{p}_ankle_link", (0, 0, -LOWER_LEG), "y", -1.2, 0.75, 60, 8),
        Joint(f"{p}_ankle_roll", f"{p}_ankle_link", f"{p}_foot_link", (0, 0, 0), "x", -0.5, 0.5, 40, 6),
    ]
    return links, joints


def urdf_text() -> str:
    """Return the full URDF text of the default robot."""
    links = [
        _link_xml("pelvis", [box((0.12, 0.24, 0.07), (0, 0, 0), 1.5, "pelvis")]),
        _link_xml("waist_yaw_link", [cyl(0.04, 0.04, "z", (0, 0, -0.01), 0.35, "waist")]),
        _link_xml("waist_roll_link", [cyl(0.04, 0.07, "x", (0, 0, 0), 0.35, "waist")]),
        _link_xml("trunk_link", [box((0.14, 0.22, 0.10), (0, 0, 0.04), 2.21, "trunk")]),
    ]
    waist_joints = [
        Joint("waist_yaw", "pelvis", "waist_yaw_link", (0, 0, WAIST_YAW_Z), "z", -0.8, 0.8, 40, 5),
        Joint("waist_roll", "waist_yaw_link", "waist_roll_link", (0, 0, WAIST_ROLL_Z), "x", -0.4, 0.4, 40, 5),
        Joint("waist_pitch", "waist_roll_link", "trunk_link", (0, 0, 0), "y", -0.5, 0.8, 40, 5),
    ]
    # Legs before the waist so that yourdfpy's actuated order (file order) equals Pinocchio's.
    joints: list[Joint] = []
    for side, y_sign in (("left", 1.0), ("right", -1.0)):
        leg_links, leg_joints = _leg(side, y_sign)
        links += leg_links
        joints += leg_joints
    joints += waist_joints
    materials = [f'  <material name="{name}"><color rgba="{_fmt(rgb)} 1"/></material>' for name, rgb in COLOURS.items()]
    sole_frames = []
    for p in "lr":
        sole_frames.append(
            f'  <link name="{p}_sole"/>\n  <joint name="{p}_sole_fixed" type="fixed">\n'
            f'    <parent link="{p}_foot_link"/>\n    <child link="{p}_sole"/>\n'
            f'    <origin xyz="0 0 {-ANKLE_SOLE:.9g}" rpy="0 0 0"/>\n  </joint>'
        )
    header = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by robot/_compliant_biped_urdf.py: edit the generator, not this file. -->\n"
        "<!-- The compliant biped of Ugurlu et al., Hopping at the resonance frequency (Table I). -->\n"
        '<robot name="compliant_biped">'
    )
    body = "\n".join(materials + links + [j.xml() for j in joints] + sole_frames)
    return f"{header}\n{body}\n</robot>\n"


def main(argv: list[str] | None = None) -> int:
    """Write the URDF, or with ``--check`` return 1 if the committed file differs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--check", action="store_true", help="only compare with the committed file")
    args = parser.parse_args(argv)
    text = urdf_text()
    if args.check:
        same = URDF_PATH.exists() and URDF_PATH.read_text() == text
        print(f"{URDF_PATH}: {'up to date' if same else 'differs from the generator'}")
        return 0 if same else 1
    URDF_PATH.write_text(text)
    print(f"wrote {URDF_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
