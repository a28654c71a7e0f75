"""The robot report and the design targets of the default robot (CoM workspace at the paper's posture)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import robot


def test_straight_leg_com_height_and_reachable_range(biped: robot.Robot) -> None:
    z_min, z_max = biped.reachable_com_z(0.0, 0.0)
    assert z_max == pytest.approx(0.4360, abs=5e-5)
    assert z_min == pytest.approx(0.2359, abs=5e-5)
    assert biped.com_in_sole(np.zeros(3))[1] == pytest.approx(z_max, abs=1e-6)  # straight legs, all joints 0
    paper = biped.reachable_com_z(0.005, 0.0)
    assert paper == pytest.approx((0.2358, 0.4360), abs=5e-5)


def test_paper_postures_are_bent_knees_over_the_sole_centre(biped: robot.Robot) -> None:
    g_over_omega2 = 9.81 / (2 * math.pi * 0.845) ** 2
    assert g_over_omega2 == pytest.approx(0.348, abs=5e-4)
    z_min, z_max = biped.reachable_com_z(0.005, 0.0)
    assert z_min < 0.30 and 0.41 < z_max  # z_d = 0.30 m (deep crouch) up to 0.41 m
    assert 0.42 <= z_max <= 0.44
    z0 = biped.inverse_kinematics(0.005, 0.36)
    assert z0[1] > 1.2  # the paper's z0 is a clearly bent knee
    crouch = biped.inverse_kinematics(0.005, 0.30)
    assert crouch[1] > z0[1]
    np.testing.assert_allclose(biped.q_sag_nominal, biped.inverse_kinematics(0.0, 0.36), atol=1e-3)


def test_report_states_the_numbers(biped: robot.Robot) -> None:
    text = robot.report(biped)
    assert "total mass: 18.042 kg, 15 actuated joints" in text
    assert "reachable CoM z at x=0.0000 m, trunk upright: [0.2359, 0.4360] m (straight-leg CoM height 0.4360 m)" in text
    assert "reachable CoM z at x=0.0050 m, trunk upright: [0.2358, 0.4360] m" in text
    z0 = float(biped.hop_preset["z0"])  # the robot's own default hop (robot.toml's [hop_preset]): 0.38 m
    q = biped.inverse_kinematics(0.005, z0)
    assert (
        f"posture at CoM (x=0.0050 m, z={z0:.4f} m), trunk upright: ankle={q[0]:.4f}, knee={q[1]:.4f}, hip={q[2]:.4f} rad"
        in text
    )
    assert "sole rectangle: x in [-0.085, 0.085] m, y in [-0.045, 0.045] m" in text


def test_report_of_the_second_biped() -> None:
    talos = robot.load("talos")
    text = robot.report(talos)
    assert "total mass: 90.272 kg, 32 actuated joints" in text
    z_min, z_max = talos.reachable_com_z(0.0, 0.0)
    assert f"[{z_min:.4f}, {z_max:.4f}] m (straight-leg CoM height {z_max:.4f} m)" in text
    assert z_min < float(talos.hop_preset["z_d"]) < float(talos.hop_preset["z0"]) < z_max
    assert "posture at CoM (x=0.0050 m, z=0.7686 m)" in text  # its preset's z0


def test_a_robot_without_a_preset_reports_a_posture_within_its_own_reach() -> None:
    """G1 has no [hop_preset]: its posture is reported 70 % up its own reach, not at the paper robot's 0.36 m."""
    from robot._report import report

    g1 = robot.load(Path(__file__).resolve().parents[1] / "robot" / "g1" / "robot.toml")
    z_min, z_max = g1.reachable_com_z(0.005, 0.0)
    text = report(g1)
    assert "unreachable" not in text
    assert f"posture at CoM (x=0.0050 m, z={round(z_min + 0.7 * (z_max - z_min), 4):.4f} m)" in text
