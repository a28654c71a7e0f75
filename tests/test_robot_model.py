"""The robot models themselves: URDF loaders agree, Table I, masses, symmetry, inertias."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import robot
from robot import _compliant_biped_urdf


def _base_identity(r: robot.Robot, q: np.ndarray) -> np.ndarray:
    q = q.copy()
    q[:7] = (0, 0, 0, 0, 0, 0, 1)
    return q


def test_pinocchio_and_yourdfpy_have_the_same_actuated_joints(any_robot: robot.Robot) -> None:
    plain = yourdfpy.URDF.load(str(any_robot.urdf_path), load_meshes=False, build_scene_graph=False)
    assert set(plain.actuated_joint_names) == set(any_robot.joint_names)
    assert len(plain.actuated_joint_names) == len(any_robot.joint_names)
    assert any_robot.model.nq == 7 + len(any_robot.joint_names)
    assert any_robot.model.nv == 6 + len(any_robot.joint_names)
    assert any_robot.model.joints[1].shortname() == "JointModelFreeFlyer"


def test_default_robot_joint_order_is_the_same_in_both_loaders(biped: robot.Robot) -> None:
    assert tuple(biped.urdf.actuated_joint_names) == biped.joint_names
    assert len(biped.joint_names) == 15


def test_urdf_cfg_maps_model_order_to_yourdfpy_order(any_robot: robot.Robot) -> None:
    q = any_robot.q_nominal
    cfg = any_robot.urdf_cfg(q)
    for name, value in zip(any_robot.urdf.actuated_joint_names, cfg, strict=True):
        joint_id = any_robot.model.getJointId(name)
        assert value == q[any_robot.model.joints[joint_id].idx_q]


def test_total_mass_is_the_sum_of_table_i_parts(biped: robot.Robot) -> None:
    assert biped.total_mass == pytest.approx(2 * 6.816 + 4.41, abs=1e-9)
    urdf = yourdfpy.URDF.load(str(biped.urdf_path), load_meshes=False, build_scene_graph=False)
    leg = sum(link.inertial.mass for name, link in urdf.link_map.items() if name.startswith("l_") and link.inertial)
    assert leg == pytest.approx(6.816, abs=1e-9)


def test_table_i_lengths_by_forward_kinematics(biped: robot.Robot) -> None:
    model, data = biped.model, biped.model.createData()
    for q_sag in ([0.0, 0.0, 0.0], [-0.5, 1.4, -0.8]):
        pin.framesForwardKinematics(model, data, biped.configuration(q_sag))
        for leg in biped.legs:
            hip, knee, ankle = (
                data.oMi[model.getJointId(n)].translation for n in (leg.hip_pitch, leg.knee_pitch, leg.ankle_pitch)
            )
            sole = data.oMf[leg.sole_frame_id].translation
            assert np.linalg.norm(knee - hip) == pytest.approx(0.22663, abs=1e-4)
            assert np.linalg.norm(ankle - knee) == pytest.approx(0.2033, abs=1e-4)
            assert np.linalg.norm(sole - ankle) == pytest.approx(0.0603, abs=1e-4)
            # ankle -> sole is straight down the foot: the sole frame is the ankle point on the sole surface
            ankle_in_sole = data.oMf[leg.sole_frame_id].actInv(ankle)
            np.testing.assert_allclose(ankle_in_sole, [0.0, 0.0, 0.0603], atol=1e-12)


def test_legs_are_mirror_images(biped: robot.Robot) -> None:
    model, data = biped.model, biped.model.createData()
    pin.forwardKinematics(model, data, _base_identity(biped, biped.q_nominal))
    mirror = np.diag([1.0, -1.0, 1.0])
    for name in biped.joint_names:
        if not name.startswith("l_"):
            continue
        left, right = model.getJointId(name), model.getJointId("r_" + name[2:])
        np.testing.assert_allclose(data.oMi[right].translation, mirror @ data.oMi[left].translation, atol=1e-12)
        inertia_l, inertia_r = model.inertias[left], model.inertias[right]
        assert inertia_r.mass == inertia_l.mass
        np.testing.assert_allclose(inertia_r.lever, mirror @ inertia_l.lever, atol=1e-12)
        np.testing.assert_allclose(inertia_r.inertia, mirror @ inertia_l.inertia @ mirror, atol=1e-12)
        i, j = biped.joint_names.index(name), biped.joint_names.index("r_" + name[2:])
        if "pitch" in name:
            assert (biped.lower[j], biped.upper[j]) == (biped.lower[i], biped.upper[i])
        else:  # roll and yaw mirror their range
            assert (biped.lower[j], biped.upper[j]) == (-biped.upper[i], -biped.lower[i])
        assert biped.velocity_limit[j] == biped.velocity_limit[i]
        assert biped.effort_limit[j] == biped.effort_limit[i]


def test_pinocchio_com_is_the_mass_weighted_sum_of_urdf_link_coms(any_robot: robot.Robot) -> None:
    q = any_robot.configuration([-0.4, 0.9, -0.3])
    com = pin.centerOfMass(any_robot.model, any_robot.model.createData(), _base_identity(any_robot, q))
    urdf = yourdfpy.URDF.load(str(any_robot.urdf_path), load_meshes=False, build_collision_scene_graph=False)
    urdf.update_cfg(any_robot.urdf_cfg(q))
    total, moment = 0.0, np.zeros(3)
    for name, link in urdf.link_map.items():
        if link.inertial is None or link.inertial.mass == 0.0:
            continue
        origin = np.eye(4) if link.inertial.origin is None else link.inertial.origin
        T_base_com = urdf.get_transform(name) @ origin
        total += link.inertial.mass
        moment += link.inertial.mass * T_base_com[:3, 3]
    assert total == pytest.approx(any_robot.total_mass, abs=1e-9)
    np.testing.assert_allclose(com, moment / total, atol=1e-10)


def test_inertias_are_physical(biped: robot.Robot) -> None:
    for inertia in biped.model.inertias[1:]:
        eig = np.linalg.eigvalsh(inertia.inertia)
        assert eig.min() > 0.0
        assert eig[0] + eig[1] >= eig[2] - 1e-15  # triangle inequality of a real body


def test_urdf_file_is_what_the_generator_writes() -> None:
    assert _compliant_biped_urdf.main(["--check"]) == 0


def test_compliant_joints_and_limits(biped: robot.Robot) -> None:
    names = {c.name for c in biped.compliant}
    assert names == {"l_ankle_pitch", "l_knee_pitch", "r_ankle_pitch", "r_knee_pitch"}
    assert all(c.max_deflection == pytest.approx(np.deg2rad(11.45), abs=1e-5) for c in biped.compliant)
    assert all(c.stiffness > 0.0 for c in biped.compliant)
    knee = biped.joint_names.index("l_knee_pitch")
    assert (biped.lower[knee], biped.upper[knee]) == (0.0, 2.3)
    assert np.all(biped.lower < biped.upper) and np.all(biped.velocity_limit > 0) and np.all(biped.effort_limit > 0)
    assert biped.sole_x == (-0.085, 0.085) and biped.sole_y == (-0.045, 0.045)
    assert biped.trunk_pitch_joint == "waist_pitch"
    assert [s.role for s in biped.sagittal_joints] == ["ankle", "knee", "hip"]
    assert [s.paper_symbol for s in biped.sagittal_joints] == ["q1", "q2", "q3"]


def test_robot_arrays_are_read_only(biped: robot.Robot) -> None:
    with pytest.raises(ValueError, match="read-only"):
        biped.q_nominal[0] = 1.0
    with pytest.raises(AttributeError):
        biped.name = "other"  # type: ignore[misc]
