"""The viewer's meshes where the URDF puts them: Collada files in their own up axis and unit, as RViz and Gazebo read them.

trimesh reads a .dae file's raw coordinates; iCub's meshes are Y_UP, so read raw each one was turned 90° about its
x axis (the thigh pointing away from the knee, the shank beside the leg).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh
from test_base_frame import ICUB

import robot
from robot._meshes import collada_to_z_up, load_viewer_urdf


def _link_vertices_world(r: robot.Robot, link: str, q: np.ndarray) -> np.ndarray:
    """The vertices (N, 3) [m] of ``link``'s visual meshes in the world, as the viewer places them at ``q``."""
    urdf = r.urdf
    urdf.update_cfg(r.urdf_cfg(q))
    position, wxyz = r.urdf_root_pose(q)
    T_world_root = pin.XYZQUATToSE3(np.r_[position, wxyz[1:], wxyz[0]]).homogeneous
    graph = urdf.scene.graph
    parts = []
    for node in graph.nodes_geometry:
        if graph.transforms.parents[node] == link:
            T_root_node, name = graph.get(node)
            parts.append(trimesh.transform_points(urdf.scene.geometry[name].vertices, T_world_root @ T_root_node))
    assert parts, f"no visual mesh on {link}"
    return np.vstack(parts)


def _distance(points: np.ndarray, p: np.ndarray) -> float:
    return float(np.min(np.linalg.norm(points - p, axis=1)))


def test_icub_thigh_and_shank_meshes_reach_the_knee_and_the_ankle(tmp_path: Path) -> None:
    """iCub's Y_UP thigh mesh spans hip to knee, its shank knee to ankle, where Pinocchio has the joints."""
    toml = tmp_path / "robot.toml"
    toml.write_text(ICUB)
    icub = robot.load(toml)
    q = icub.q_nominal
    data = icub.model.createData()
    pin.forwardKinematics(icub.model, data, q)
    for side in ("l", "r"):
        knee = data.oMi[icub.model.getJointId(f"{side}_knee")].translation
        ankle = data.oMi[icub.model.getJointId(f"{side}_ankle_pitch")].translation
        thigh = _link_vertices_world(icub, f"{side}_upper_leg", q)
        shank = _link_vertices_world(icub, f"{side}_lower_leg", q)
        # Read raw (Y_UP ignored) the nearest vertex was 16-18 cm away; now within a millimetre.
        assert _distance(thigh, knee) < 0.002
        assert _distance(shank, knee) < 0.002
        assert _distance(shank, ankle) < 0.002
        # The thigh lies above the knee, the shank between knee and ankle (not beside them).
        assert thigh[:, 2].min() > knee[2] - 0.05
        assert ankle[2] - 0.05 < shank[:, 2].min() and shank[:, 2].max() < knee[2] + 0.05


_DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>{unit}<up_axis>{up}</up_axis></asset>
  <library_geometries>
    <geometry id="rod-mesh" name="rod">
      <mesh>
        <source id="rod-pos">
          <float_array id="rod-pos-array" count="12">{points}</float_array>
          <technique_common>
            <accessor source="#rod-pos-array" count="4" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="rod-vtx"><input semantic="POSITION" source="#rod-pos"/></vertices>
        <triangles count="4">
          <input semantic="VERTEX" source="#rod-vtx" offset="0"/>
          <p>0 1 2 0 1 3 0 2 3 1 2 3</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene"><node id="rod" name="rod"><instance_geometry url="#rod-mesh"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"""

_URDF = """<?xml version="1.0"?>
<robot name="rod">
  <link name="base">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="rod.dae"{scale}/></geometry></visual>
  </link>
</robot>
"""


@pytest.mark.parametrize(
    ("up", "meter", "scale", "expected_tip"),
    [
        ("Y_UP", None, None, (0.0, 0.0, 0.3)),  # the file's up (+y) becomes +z, its "in" (+z) becomes -y
        ("X_UP", None, None, (0.0, 0.0, 0.3)),
        ("Z_UP", None, None, (0.0, 0.0, 0.3)),
        ("Z_UP", 0.001, None, (0.0, 0.0, 0.3)),  # in millimetres
        ("Y_UP", None, "1 1 2", (0.0, 0.0, 0.6)),  # the URDF's scale acts in the converted (z up) axes
    ],
)
def test_a_collada_rod_along_its_up_axis_stands_along_z(
    tmp_path: Path, up: str, meter: float | None, scale: str | None, expected_tip: tuple[float, float, float]
) -> None:
    """A rod 0.3 m along the file's up axis (a tetrahedron with a 1 cm base) stands on the link's z axis."""
    length = 0.3 / (meter or 1.0)
    tip = {"X_UP": (length, 0, 0), "Y_UP": (0, length, 0), "Z_UP": (0, 0, length)}[up]
    base = 0.01 / (meter or 1.0)
    points = np.array([(0, 0, 0), (base, 0, 0), (0, base, 0) if up != "Y_UP" else (0, 0, base), tip], dtype=float)
    unit = "" if meter is None else f'<unit meter="{meter}" name="millimeter"/>'
    dae = tmp_path / "rod.dae"
    dae.write_text(_DAE.format(unit=unit, up=up, points=" ".join(f"{v:g}" for v in points.ravel())))
    urdf_path = tmp_path / "rod.urdf"
    urdf_path.write_text(_URDF.format(scale="" if scale is None else f' scale="{scale}"'))
    urdf = load_viewer_urdf(urdf_path, lambda fname: str(tmp_path / fname))
    (node,) = urdf.scene.graph.nodes_geometry
    T, name = urdf.scene.graph.get(node)
    vertices = trimesh.transform_points(urdf.scene.geometry[name].vertices, T)
    far = vertices[np.argmax(np.linalg.norm(vertices, axis=1))]
    np.testing.assert_allclose(far, expected_tip, atol=1e-9)
    assert np.abs(vertices[:, :2]).max() <= 0.0101  # the base stays within 1 cm of the axis
    np.testing.assert_allclose(np.linalg.det(collada_to_z_up(dae)[:3, :3]), (meter or 1.0) ** 3)  # no mirror
