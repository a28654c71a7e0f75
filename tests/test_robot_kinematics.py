"""Sagittal kinematics: base placement, support velocity map, CoM Jacobian, Newton IK, reachable range."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robot
from robot.errors import UnreachableTarget


def test_configuration_puts_both_soles_flat_around_the_origin(any_robot: robot.Robot) -> None:
    model, data = any_robot.model, any_robot.model.createData()
    q_sag = np.array([-0.5, 1.1, -0.4])
    q = any_robot.configuration(q_sag)
    pin.framesForwardKinematics(model, data, q)
    left, right = (data.oMf[leg.sole_frame_id] for leg in any_robot.legs)
    np.testing.assert_allclose(left.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(right.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(0.5 * (left.translation + right.translation), 0.0, atol=1e-12)
    assert left.translation[2] == pytest.approx(0.0, abs=1e-12)
    assert right.translation[2] == pytest.approx(0.0, abs=1e-12)
    for leg in any_robot.legs:
        np.testing.assert_array_equal(q[list(leg.q_index)], leg.sign * q_sag)


def test_configuration_with_a_base_pose_is_that_pose(biped: robot.Robot) -> None:
    q = biped.configuration([-0.5, 1.1, -0.4], base=(0.1, 0.5, 0.2))
    T_world_base = pin.XYZQUATToSE3(q[:7])
    np.testing.assert_allclose(T_world_base.translation, [0.1, 0.0, 0.5], atol=1e-15)
    np.testing.assert_allclose(T_world_base.rotation, pin.utils.rotate("y", 0.2), atol=1e-15)


def test_upright_trunk_means_the_pitch_angles_cancel(biped: robot.Robot) -> None:
    assert biped.trunk_pitch([-0.4, 1.0, -0.6]) == pytest.approx(0.0, abs=1e-12)
    assert biped.trunk_pitch([-0.4, 1.0, -0.5]) == pytest.approx(-0.1, abs=1e-12)


def test_support_velocity_map_keeps_both_soles_fixed(any_robot: robot.Robot) -> None:
    q_sag = np.array([-0.45, 1.0, -0.6])
    S = any_robot.support_velocity_map(q_sag)
    q = any_robot.configuration(q_sag)
    model, data = any_robot.model, any_robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for leg in any_robot.legs:
        J = pin.getFrameJacobian(model, data, leg.sole_frame_id, pin.LOCAL)
        np.testing.assert_allclose(J @ S, 0.0, atol=1e-12)
        np.testing.assert_array_equal(S[list(leg.v_index)], leg.sign * np.eye(3))
    others = np.ones(model.nv, dtype=bool)
    others[:6] = False
    for leg in any_robot.legs:
        others[list(leg.v_index)] = False
    assert not S[others].any()


def test_com_velocity_through_the_map_matches_finite_differences(any_robot: robot.Robot) -> None:
    q_sag = np.array([-0.45, 1.0, -0.6])
    S = any_robot.support_velocity_map(q_sag)
    model = any_robot.model
    J_com = pin.jacobianCenterOfMass(model, model.createData(), any_robot.configuration(q_sag))
    analytic = (J_com @ S)[[0, 2]]
    h = 1e-6
    numeric = np.column_stack(
        [(any_robot.com_in_sole(q_sag + h * e) - any_robot.com_in_sole(q_sag - h * e)) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(analytic, numeric, atol=1e-8)


def _grid(r: robot.Robot, xs: tuple[float, ...], pitches: tuple[float, ...]) -> list[tuple[float, float, float]]:
    targets = []
    for x in xs:
        for pitch in pitches:
            z_min, z_max = r.reachable_com_z(x, pitch)
            for z in np.linspace(z_min + 1e-3, z_max - 2e-3, 7):
                targets.append((x, float(z), pitch))
    return targets


def test_ik_round_trips_over_a_grid_of_reachable_targets(any_robot: robot.Robot) -> None:
    targets = _grid(any_robot, (-0.03, 0.0, 0.005, 0.04), (-0.15, 0.0, 0.15))
    for x, z, pitch in targets:
        q = any_robot.inverse_kinematics(x, z, pitch)
        np.testing.assert_allclose(any_robot.com_in_sole(q), [x, z], atol=1e-10, rtol=0)
        assert any_robot.trunk_pitch(q) == pytest.approx(pitch, abs=1e-10)
        i = [
            any_robot.joint_names.index(n)
            for n in (any_robot.legs[0].ankle_pitch, any_robot.legs[0].knee_pitch, any_robot.legs[0].hip_pitch)
        ]
        assert np.all(q >= any_robot.lower[i]) and np.all(q <= any_robot.upper[i])
        assert q[1] > 0.01  # a bent knee, away from the straight-knee singularity


@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-0.04, 0.05),
    pitch=st.floats(-0.2, 0.2),
    fraction=st.floats(0.01, 0.97),
)
def test_ik_round_trips_anywhere_in_reach(x: float, pitch: float, fraction: float) -> None:
    r = _BIPED
    z_min, z_max = r.reachable_com_z(x, pitch)
    z = z_min + fraction * (z_max - z_min)
    q = r.inverse_kinematics(x, z, pitch)
    np.testing.assert_allclose(r.com_in_sole(q), [x, z], atol=1e-9, rtol=0)
    assert r.trunk_pitch(q) == pytest.approx(pitch, abs=1e-9)


_BIPED = robot.load("compliant_biped")


def test_ik_from_another_start_finds_the_same_posture(biped: robot.Robot) -> None:
    a = biped.inverse_kinematics(0.01, 0.33)
    b = biped.inverse_kinematics(0.01, 0.33, q_init=[-0.2, 0.5, -0.3])
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_reachable_range_top_is_the_straight_knee_and_bottom_a_joint_limit(biped: robot.Robot) -> None:
    z_min, z_max = biped.reachable_com_z(0.0, 0.0)
    top = biped.inverse_kinematics(0.0, z_max - 1e-7)
    assert top[1] < 2e-3
    bottom = biped.inverse_kinematics(0.0, z_min + 1e-6)
    i = [biped.joint_names.index(n) for n in ("l_ankle_pitch", "l_knee_pitch", "l_hip_pitch")]
    slack = np.minimum(bottom - biped.lower[i], biped.upper[i] - bottom)
    assert slack.min() < 1e-4  # the deepest crouch stops at a joint limit


def test_unreachable_target_names_it_and_the_reachable_range(biped: robot.Robot) -> None:
    with pytest.raises(UnreachableTarget) as info:
        biped.inverse_kinematics(0.0, 0.5)
    assert str(info.value) == (
        "CoM target (x=0.0000 m, z=0.5000 m, trunk pitch=0.0000 rad) is out of reach of compliant_biped; "
        "reachable CoM z at that x and pitch: [0.2359, 0.4360] m"
    )
    with pytest.raises(UnreachableTarget, match=r"z=0.2000 m.*\[0.2359, 0.4360\] m"):
        biped.inverse_kinematics(0.0, 0.2)


def test_far_forward_target_has_no_posture_at_all(biped: robot.Robot) -> None:
    with pytest.raises(UnreachableTarget) as info:
        biped.reachable_com_z(1.0, 0.0)
    assert str(info.value) == (
        "no posture of compliant_biped within its joint limits keeps the CoM at x=1.0000 m with trunk pitch=0.0000 rad"
    )


def test_q_sag_of_the_wrong_shape_is_refused(biped: robot.Robot) -> None:
    with pytest.raises(ValueError, match=r"Expected q_sag of shape \(3,\) \(ankle, knee, hip\) \[rad\] but got \(2,\)"):
        biped.com_in_sole([0.1, 0.2])


def test_non_finite_target_is_refused_by_name(biped: robot.Robot) -> None:
    with pytest.raises(
        UnreachableTarget, match=r"^CoM target \(x=nan m, z=0.36 m, trunk pitch=0.0 rad\) is not finite$"
    ):
        biped.inverse_kinematics(float("nan"), 0.36)
