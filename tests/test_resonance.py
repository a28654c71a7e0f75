"""The clamped-robot resonance model against closed forms, finite differences and time-domain dynamics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robot
from core.resonance.clamped import ClampedDynamics
from core.resonance.model import PAPER_Z0, reduced_model, resonance_frequencies, solve_modes
from robot.errors import InvalidParameter

MASS, LINK, SOLE = 4.0, 0.2, 0.05  # pendulum mass [kg], thigh = shank length [m], ankle-sole [m]
I_YY = 0.02  # pendulum (pelvis) pitch inertia about its CoM [kg m²]
TINY = 1e-4  # leg link masses [kg]


def _link(name: str, mass: float, inertia: float, z: float = 0.0) -> str:
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 {z}"/><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def _joint(name: str, parent: str, child: str, z: float, y: float = 0.0) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 {y} {z}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2.3" effort="100" velocity="10"/></joint>'
    )


def pendulum_biped(tmp_path: Path, stiffness: float) -> robot.Robot:
    """Two massless legs under a point-like pelvis; only the ankles are springs: an inverted pendulum."""
    parts = [_link("pelvis", MASS, I_YY)]
    legs = ""
    for side, y in (("l", 0.1), ("r", -0.1)):
        parts += [
            _link(f"{side}_thigh", TINY, 1e-8),
            _link(f"{side}_shank", TINY, 1e-8),
            _link(f"{side}_foot", TINY, 1e-8),
        ]
        parts += [
            _joint(f"{side}_hip", "pelvis", f"{side}_thigh", 0.0, y),
            _joint(f"{side}_knee", f"{side}_thigh", f"{side}_shank", -LINK),
            _joint(f"{side}_ankle", f"{side}_shank", f"{side}_foot", -LINK),
        ]
        legs += (
            f'[legs.{"left" if side == "l" else "right"}]\nankle_pitch = "{side}_ankle"\nknee_pitch = "{side}_knee"\n'
            f'hip_pitch = "{side}_hip"\nsole_frame = "{side}_sole"\nsole_parent = "{side}_foot"\n'
            f"sole_offset = [0.0, 0.0, {-SOLE}]\nsign = 1\n\n"
        )
    (tmp_path / "pendulum.urdf").write_text(f'<robot name="pendulum">{"".join(parts)}</robot>')
    springs = "".join(
        f'[[compliant]]\njoint = "{j}"\nstiffness = {stiffness}\nmax_deflection = 0.2\n\n'
        for j in ("l_ankle", "r_ankle")
    )
    toml = (
        f'name = "pendulum"\nurdf = "pendulum.urdf"\n\n{legs}[sole]\nx = [-0.05, 0.05]\ny = [-0.03, 0.03]\n\n'
        f"{springs}[nominal]\nsagittal = [-0.3, 0.6, -0.3]\n"
    )
    path = tmp_path / "robot.toml"
    path.write_text(toml)
    return robot.load(path)


def test_single_joint_pendulum_matches_the_closed_form(tmp_path: Path) -> None:
    k = 60.0
    r = pendulum_biped(tmp_path, k)
    model = reduced_model(r, [-0.3, 0.6, -0.3])
    height = 2 * LINK * np.cos(0.3)  # ankle axis to pelvis CoM, both legs rigid above the ankle
    assert model.coordinates == ("ankle",)
    assert model.mass[0, 0] == pytest.approx(MASS * height**2 + I_YY, rel=1e-3)
    assert model.gravity_stiffness[0, 0] == pytest.approx(MASS * 9.81 * height, rel=1e-3)
    expected = np.sqrt((2 * k - MASS * 9.81 * height) / (MASS * height**2 + I_YY)) / (2 * np.pi)
    (mode,) = solve_modes(model)
    assert mode.stable
    assert mode.frequency == pytest.approx(expected, rel=1e-3)


def test_too_soft_springs_give_an_unstable_mode(tmp_path: Path) -> None:
    r = pendulum_biped(tmp_path, 5.0)  # 2k = 10 < m g h = 15.0 N m/rad
    (mode,) = solve_modes(reduced_model(r, [-0.3, 0.6, -0.3]))
    assert not mode.stable
    assert mode.eigenvalue < 0.0
    assert np.isnan(mode.frequency)


def test_calibrated_biped_matches_the_paper(biped: robot.Robot) -> None:
    result = resonance_frequencies(biped)
    assert result.com == pytest.approx((0.005, PAPER_Z0), abs=1e-6)
    assert result.delta1 == pytest.approx(1.1205, abs=0.002)
    assert result.delta2 == pytest.approx(10.0, abs=0.05)
    assert all(mode.stable for mode in result.modes)
    assert result.modes[0].shape[0] == 1.0  # the first mode is an ankle mode


def test_gravity_stiffness_equals_the_potential_hessian(biped: robot.Robot) -> None:
    model = resonance_frequencies(biped).model
    h = 1e-4

    def potential(da: float, dk: float) -> float:
        q = model.q_sag + np.array([da, dk, 0.0])
        return biped.total_mass * model.gravity * float(biped.com_in_sole(q)[1])

    hessian = np.empty((2, 2))
    for i, ei in enumerate(np.eye(2)):
        for j, ej in enumerate(np.eye(2)):
            hessian[i, j] = (
                potential(*(h * (ei + ej)))
                - potential(*(h * (ei - ej)))
                - potential(*(h * (ej - ei)))
                + potential(*(-h * (ei + ej)))
            ) / (4 * h * h)
    np.testing.assert_allclose(-model.gravity_stiffness, hessian, rtol=1e-4, atol=1e-3)


def test_free_oscillation_of_the_full_model_has_frequency_delta1(biped: robot.Robot) -> None:
    result = resonance_frequencies(biped)
    dynamics = ClampedDynamics(biped, result.model, np.zeros((2, 2)))
    t = np.linspace(0.0, 5.0, 2001)
    deflection = dynamics.simulate(t, lambda _: 0.0, initial_theta=1e-3 * result.modes[0].shape)
    ankle = deflection[:, 0] - dynamics.rest_deflection[0]
    i = np.flatnonzero(np.sign(ankle[:-1]) != np.sign(ankle[1:]))
    crossings = t[i] - ankle[i] * (t[i + 1] - t[i]) / (ankle[i + 1] - ankle[i])
    frequency = (crossings.size - 1) / (2.0 * (crossings[-1] - crossings[0]))
    assert frequency == pytest.approx(result.delta1, rel=2e-3)
    np.testing.assert_allclose(deflection[:, 0], deflection[:, 1], atol=1e-9)  # the legs stay in sync


def test_bad_posture_is_refused(biped: robot.Robot) -> None:
    with pytest.raises(InvalidParameter, match=r"q_sag must be 3 finite angles"):
        reduced_model(biped, [0.0, 1.0])
    with pytest.raises(InvalidParameter, match="z0 must be finite, got nan"):
        resonance_frequencies(biped, z0=float("nan"))
