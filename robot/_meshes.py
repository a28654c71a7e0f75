"""The viewer's URDF: yourdfpy with Collada meshes in the file's own axes and units.

A Collada (.dae) file says in its ``<asset>`` which axis is up (``<up_axis>``: X_UP, Y_UP or Z_UP, default Y_UP)
and how long its unit is (``<unit meter="...">``, default 1). trimesh (through pycollada) returns the raw
coordinates and ignores both, while the viewers a URDF is written for (RViz, Gazebo, both through assimp) convert
the mesh to z up, in metres, before the visual's ``<origin>``. iCub's meshes (example-robot-data) are Y_UP: read
raw, each one is turned 90° about its x axis, and the thigh points away from the knee. :class:`ColladaAxesURDF`
applies the conversion to each Collada visual, between the file's own node transforms and the URDF's scale.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yourdfpy

__all__ = ["ColladaAxesURDF", "collada_to_z_up", "load_viewer_urdf"]

#: Rotation from a Collada file's axes to z up (x forward, y left), per ``<up_axis>`` (the COLLADA 1.4 spec's
#: table: X_UP is right -y, up +x, in +z; Y_UP is right +x, up +y, in +z; Z_UP is right +x, up +z, in -y).
_TO_Z_UP: dict[str, np.ndarray] = {
    "X_UP": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]),
    "Y_UP": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    "Z_UP": np.eye(3),
}


def collada_to_z_up(path: str | Path) -> np.ndarray:
    """The transform (4, 4) from a Collada file's coordinates to metres with z up, from its ``<asset>``.

    Identity for a Z_UP file in metres, and for an ``<asset>`` it cannot read (the file as trimesh reads it).
    Only the ``<asset>`` element is read (it comes first).
    """
    up_axis, meter = "Y_UP", 1.0  # the spec's defaults
    try:
        for _, element in ET.iterparse(str(path), events=("end",)):
            tag = element.tag.rpartition("}")[2]
            if tag == "up_axis" and element.text:
                up_axis = element.text.strip().upper()
            elif tag == "unit":
                meter = float(element.get("meter", "1"))
            elif tag == "asset":
                break
    except (ET.ParseError, ValueError):
        return np.eye(4)
    T = np.eye(4)
    T[:3, :3] = meter * _TO_Z_UP.get(up_axis, np.eye(3))
    return T


class ColladaAxesURDF(yourdfpy.URDF):
    """A yourdfpy URDF whose Collada visuals are converted to z up and metres (see the module's docstring)."""

    def _geometry2trimeshscene(self, geometry: Any, load_file: bool, force_mesh: bool, skip_materials: bool) -> Any:
        scene = super()._geometry2trimeshscene(geometry, load_file, force_mesh, skip_materials)
        mesh = geometry.mesh
        if scene is None or mesh is None or not str(mesh.filename).lower().endswith(".dae"):
            return scene
        T = collada_to_z_up(self._filename_handler(fname=mesh.filename))
        if np.allclose(T, np.eye(4)):
            return scene
        # The scene is already scaled by the URDF's scale S (about the visual's frame); the conversion comes
        # before it: S·T·v = (S·T·S⁻¹)·(S·v).
        scale = np.ones(3) if mesh.scale is None else np.broadcast_to(np.asarray(mesh.scale, dtype=float), (3,))
        S = np.diag([*scale, 1.0])
        scene.apply_transform(S @ T @ np.diag([*(1.0 / scale), 1.0]))
        return scene


def load_viewer_urdf(path: str | Path, filename_handler: Callable[[str], str]) -> yourdfpy.URDF:
    """Load the URDF at ``path`` with its visual meshes (no collision meshes), Collada files in their own axes."""
    parsed = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    return ColladaAxesURDF(
        robot=parsed.robot,
        build_scene_graph=True,
        load_meshes=True,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
        filename_handler=filename_handler,
    )
