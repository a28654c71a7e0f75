"""A URDF whose root link does not face forward: the model's base frame is turned to the soles, the robot the same.

The turned copy of the default robot (its pelvis frame rotated 180° about z, the physical robot unchanged) must
design the very hop of the original, show where Pinocchio has it, and start in the simulator where it stands.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import robot
from core import design_hop, design_params
from core.dynamics.elastic_model import build_elastic_model
from core.dynamics.simulator import _initial_state, _to_pinocchio
from core.refs.joint_refs import MIRROR_TOLERANCE
from robot._base_frame import PITCH_TOLERANCE, off_pitch
from robot._load import ROBOTS_DIR

PI = repr(math.pi)


def _turned(tmp_path: Path) -> Path:
    """The default robot with its pelvis frame turned by π about z: its child joints' origins and link origins re-expressed."""
    folder = tmp_path / "turned"
    shutil.copytree(ROBOTS_DIR / "compliant_biped", folder)
    urdf = folder / "compliant_biped.urdf"
    text = urdf.read_text()
    start = text.index('<link name="pelvis">')
    end = text.index("</link>", start)
    text = text[:start] + text[start:end].replace('rpy="0 0 0"', f'rpy="0 0 {PI}"') + text[end:]
    for old, new in (
        ('xyz="0 0.075 -0.035" rpy="0 0 0"', f'xyz="0 -0.075 -0.035" rpy="0 0 {PI}"'),  # left hip, now at −y
        ('xyz="0 -0.075 -0.035" rpy="0 0 0"', f'xyz="0 0.075 -0.035" rpy="0 0 {PI}"'),
        ('xyz="0 0 0.05" rpy="0 0 0"', f'xyz="0 0 0.05" rpy="0 0 {PI}"'),  # the waist
    ):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    urdf.write_text(text)
    return folder / "robot.toml"


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> tuple[robot.Robot, robot.Robot]:
    return robot.load("compliant_biped"), robot.load(_turned(tmp_path_factory.mktemp("base")))


def test_a_base_turned_backwards_designs_the_hop_of_the_original(pair: tuple[robot.Robot, robot.Robot]) -> None:
    original, turned = pair
    assert original.base_offset.isIdentity()
    np.testing.assert_allclose(turned.base_offset.rotation, np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    a = design_hop(design_params(original, "default"), original, 200.0)
    b = design_hop(design_params(turned, "default"), turned, 200.0)
    assert (a.verdict, a.warnings) == (b.verdict, b.warnings)
    np.testing.assert_allclose(b.refs.joint_positions, a.refs.joint_positions, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(b.refs.q[:, :3], a.refs.q[:, :3], rtol=0.0, atol=1e-12)  # the base's position
    np.testing.assert_allclose(b.dynamics.joint_torques, a.dynamics.joint_torques, rtol=0.0, atol=1e-8)


def test_the_viewer_places_the_urdf_where_pinocchio_has_it(pair: tuple[robot.Robot, robot.Robot]) -> None:
    _, turned = pair
    q = design_hop(design_params(turned, "default"), turned, 100.0).refs.q[120]  # in support, pitched
    position, wxyz = turned.urdf_root_pose(q)
    root = pin.SE3(pin.Quaternion(*wxyz).toRotationMatrix(), position).homogeneous  # (w, x, y, z)
    urdf = turned.urdf
    urdf.update_cfg(turned.urdf_cfg(q))
    data = turned.model.createData()
    pin.framesForwardKinematics(turned.model, data, q)
    for link in ("pelvis", "l_foot_link", "r_foot_link", "trunk_link"):
        seen = root @ urdf.get_transform(frame_to=link, frame_from=urdf.base_link)
        np.testing.assert_allclose(seen, data.oMf[turned.model.getFrameId(link)].homogeneous, atol=1e-12)


def test_the_simulator_starts_the_turned_robot_where_it_stands(pair: tuple[robot.Robot, robot.Robot]) -> None:
    _, turned = pair
    em = build_elastic_model(turned)
    q0 = turned.q_nominal.copy()
    q0[2] += 0.01
    data, _ = _initial_state(em, q0)
    com = pin.centerOfMass(turned.model, turned.model.createData(), q0)
    np.testing.assert_allclose(data.subtree_com[0], com, atol=1e-9)  # MuJoCo's root link where Pinocchio's base says
    back = _to_pinocchio(em, data.qpos[None, :].copy(), q0)[0]
    np.testing.assert_allclose(back[:3], q0[:3], atol=1e-12)
    assert abs(abs(float(np.dot(back[3:7], q0[3:7]))) - 1.0) < 1e-12  # the same base orientation
    mujoco.mj_forward(em.model, data)


def test_a_turn_by_half_a_revolution_about_z_is_no_pitch() -> None:
    """Turned 180° about z, a rotation has no off-diagonal y entry: R_yy = −1 tells it from a pitch."""
    assert off_pitch(pin.utils.rotate("z", math.pi)) > 1.0
    assert off_pitch(pin.utils.rotate("y", 0.4)) <= PITCH_TOLERANCE


ICUB = """
name = "icub"
package = "example-robot-data"
urdf = "robots/icub_description/robots/icub.urdf"

[legs.left]
ankle_pitch = "l_ankle_pitch"
knee_pitch = "l_knee"
hip_pitch = "l_hip_pitch"
sole_frame = "l_sole"
sign = 1

[legs.right]
ankle_pitch = "r_ankle_pitch"
knee_pitch = "r_knee"
hip_pitch = "r_hip_pitch"
sole_frame = "r_sole"
sign = 1

[trunk]
pitch_joint = "torso_pitch"

[sole]
x = [-0.05, 0.07]
y = [-0.025, 0.025]

[[compliant]]
joint = "l_ankle_pitch"
stiffness = 300.0
max_deflection = 0.2

[[compliant]]
joint = "r_ankle_pitch"
stiffness = 300.0
max_deflection = 0.2

[[compliant]]
joint = "l_knee"
stiffness = 1500.0
max_deflection = 0.2

[[compliant]]
joint = "r_knee"
stiffness = 1500.0
max_deflection = 0.2

[nominal]
sagittal = [-0.0279, -0.1745, 0.20944]

[nominal.joints]
l_elbow = 0.5
r_elbow = 0.5
"""


def test_icub_whose_root_link_faces_backwards_loads_designs_and_simulates(tmp_path: Path) -> None:
    """iCub (example-robot-data): root link turned 180° about z and leaning 3.6°, legs mirror images to 7 µm."""
    toml = tmp_path / "robot.toml"
    toml.write_text(ICUB)
    icub = robot.load(toml)
    turn = icub.base_offset.rotation
    assert turn[0, 0] < -0.99 and turn[1, 1] < -0.99 and turn[2, 2] > 0.99  # about half a revolution about z
    params = design_params(icub, "default")
    design = design_hop(params, icub, 200.0)
    # At its model's δ₁ (1.41 Hz) every candidate breaks its knees' 30 N m; its default is clean below resonance.
    assert design.verdict == "feasible" and design.warnings == (), design.warnings
    assert (params.z0, params.z_d, params.delta_1) == (0.4237, 0.3969, 1.1021)
    s = design.plan.sample(200.0)
    left = np.abs(design.refs.soles[:, 0] - np.column_stack((s.foot_x, s.foot_z))).max()
    right = np.abs(design.refs.soles[:, 1] - np.column_stack((s.foot_x, s.foot_z))).max()
    assert left < 1e-7 and 1e-7 < right < MIRROR_TOLERANCE  # the right leg, moved as the left, misses by microns
    em = build_elastic_model(icub)  # its point-mass links (zero inertia) become tiny balls MuJoCo accepts
    data, _ = _initial_state(em, icub.q_nominal)
    np.testing.assert_allclose(
        data.subtree_com[0], pin.centerOfMass(icub.model, icub.model.createData(), icub.q_nominal), atol=1e-6
    )
