"""The true-dynamics warnings a user must not miss: a spring near or beyond its allowed deflection, the true ZMP
outside the sole; listed by ``check`` and refused by ``--strict``.

The same motion is checked on the robot with tighter limits (a smaller allowed deflection, a shorter sole), so
the expected numbers come from the motion itself: the peak deflection, and the true ZMP by eq. (1) in full.
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import robot
from app.cli import main
from core import HopParams, JointLimitExceeded, plan_hop
from core.dynamics.rigid import DEFLECTION_WARNING, DynamicsCheck, _apart, check_dynamics
from core.pipeline import design_hop
from core.plan.planner import HopPlan
from core.plan.robot_presets import for_robot
from core.refs.joint_refs import JointReferences, compute_joint_references

ROOT = Path(__file__).resolve().parents[1]
L_Y_KNOTS = ((1.55, 0.0), (1.65, 0.5), (1.75, 0.0))  # [s], [kg m²/s]: in hop 1's support; the trunk pitches
#: One hop in place at δ₁ = 0.845 Hz with 1 s ramps (fixed here: the presets may change), L_y as designated.
HOP = {"z0": 0.405, "z_d": 0.36, "v_m": 0.0, "T_f": 0.05, "delta_1": 0.845, "hops": 1, "t_startup": 1.0,
       "t_landing": 1.0, "swing_height": 0.005}  # fmt: skip
PITCHING = {**HOP, "L_y": [list(k) for k in L_Y_KNOTS], "L_y_mode": "given"}


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module")
def pitching(biped: robot.Robot) -> tuple[HopPlan, JointReferences, DynamicsCheck]:
    """One hop with a designated L_y: the true ZMP moves ±27 mm about the planned one (the sole centre)."""
    plan = plan_hop(for_robot(HopParams.from_dict(PITCHING), biped))
    refs = compute_joint_references(plan, biped, 200.0)
    return plan, refs, check_dynamics(plan, refs, biped)


def _with_allowed(biped: robot.Robot, joint: str, allowed: float) -> robot.Robot:
    compliant = tuple(dataclasses.replace(c, max_deflection=allowed) if c.name == joint else c for c in biped.compliant)
    return dataclasses.replace(biped, compliant=compliant)


def test_a_spring_beyond_its_allowed_deflection_is_named_with_both_angles(
    pitching: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    plan, refs, dyn = pitching
    i = dyn.compliant_names.index("l_knee_pitch")
    peak = float(dyn.max_abs_deflection[i])
    assert peak == pytest.approx(np.abs(dyn.deflection[:, i]).max()) and peak > 0.01
    for ratio, word in ((1.5, "beyond"), (0.95, "near")):
        allowed = peak / ratio  # the peak 1.5 times the allowed: beyond; 0.95 times: near (DEFLECTION_WARNING 0.9)
        tight = check_dynamics(plan, refs, _with_allowed(biped, "l_knee_pitch", allowed))
        expected = (
            f"l_knee_pitch spring deflects {np.degrees(peak):.2f}°, {word} its allowed {np.degrees(allowed):.2f}°"
        )
        assert [w for w in tight.warnings if "spring" in w] == [expected]
    assert DEFLECTION_WARNING == 0.9
    relaxed = check_dynamics(plan, refs, _with_allowed(biped, "l_knee_pitch", peak / 0.85))
    assert not any("spring" in w for w in relaxed.warnings)
    assert not any("spring" in w for w in dyn.warnings)


def _true_zmp_in_sole(plan: HopPlan, refs: JointReferences, biped: robot.Robot) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and the true ZMP in the sole frame by eq. (1) in full (with L̇_y), in support."""
    s = plan.sample(refs.rate_hz)
    loaded = s.in_contact
    zmp = s.zmp_x[loaded] - s.L_y_dot[loaded] / (biped.total_mass * (s.com_az[loaded] + plan.params.g))
    return s.t[loaded], zmp - s.foot_x[loaded]


def test_a_true_zmp_outside_the_sole_is_a_warning_with_how_far_and_when(
    pitching: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    plan, refs, dyn = pitching
    assert dyn.zmp_inside and not any("ZMP" in w for w in dyn.warnings)
    t, rel = _true_zmp_in_sole(plan, refs, biped)
    k = int(np.argmax(rel))
    assert 0.02 < rel[k] < 0.085  # inside the real sole, beyond a sole cut 2 mm short of it
    short = dataclasses.replace(biped, sole_x=(biped.sole_x[0], float(rel[k]) - 0.002))
    tight = check_dynamics(plan, refs, short)
    assert not tight.zmp_inside and tight.zmp_margin_min == pytest.approx(-0.002, abs=1e-5)
    (warning,) = [w for w in tight.warnings if "ZMP" in w]
    match = re.fullmatch(r"the true ZMP leaves the support polygon by (\d\.\d{4}) m at t = (\d\.\d{3}) s", warning)
    assert match is not None, warning
    assert float(match[1]) == pytest.approx(0.002, abs=1e-4)
    assert float(match[2]) == pytest.approx(t[k], abs=0.5 / refs.rate_hz)


@pytest.fixture
def robot_copy(tmp_path: Path) -> Callable[[str, str], str]:
    """A copy of the bundled robot's description whose robot.toml a test may edit: ``edit(old, new)``."""
    folder = tmp_path / "robot"
    shutil.copytree(ROOT / "robot" / "compliant_biped", folder)
    toml = folder / "robot.toml"

    def edit(old: str, new: str) -> str:
        text = toml.read_text(encoding="utf-8")
        assert old in text
        toml.write_text(text.replace(old, new), encoding="utf-8")
        return str(toml)

    return edit


def test_check_lists_a_spring_beyond_its_limit_and_strict_refuses_it(
    robot_copy: Callable[[str, str], str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    description = robot_copy("max_deflection = 0.19984", "max_deflection = 0.01")  # 0.57°: the knees bend 0.96°
    design = tmp_path / "design.json"
    design.write_text(json.dumps(HOP))
    fast = ["--robot", description, "--params", str(design), "--rate", "200"]
    assert main(["check", *fast]) == 0
    out = capsys.readouterr().out
    # The report's springs line gives each peak; every one beyond 0.57° (all four here) is listed as a warning.
    peaks = dict(re.findall(r"(\w+_pitch) (\d+\.\d\d)° of 0\.57°", out.split("springs: ")[1].split("\n")[0]))
    assert len(peaks) == 4 and all(float(v) > 0.57 for v in peaks.values()), out
    for name, peak in peaks.items():
        assert f"  - {name} spring deflects {peak}°, beyond its allowed 0.57°\n" in out, out
    assert "exceeds limits: l_ankle_pitch deflection " in out
    out_dir = tmp_path / "out"
    assert main(["export", "--out", str(out_dir), *fast, "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hop-designer export: exceeds limits: l_ankle_pitch deflection ")
    assert err.endswith(" (4 limit problem(s) in all; see `hop-designer check`)\n") and err.count("\n") == 1
    assert not out_dir.exists()


def test_check_lists_a_true_zmp_outside_the_sole_and_strict_refuses_it(
    robot_copy: Callable[[str, str], str], tmp_path: Path, capsys: pytest.CaptureFixture[str], biped: robot.Robot
) -> None:
    # A 5 cm sole: the plan's ZMP (the centre) keeps its 10 mm margin, the true one swings 27 mm either way.
    description = robot_copy("x = [-0.085, 0.085]", "x = [-0.025, 0.025]")
    design = tmp_path / "design.json"
    design.write_text(json.dumps(PITCHING))
    fast = ["--robot", description, "--params", str(design), "--rate", "200"]
    assert main(["check", *fast]) == 0
    out = capsys.readouterr().out
    assert "true dynamics: ZMP OUTSIDE the support polygon (margin min -0.0023 m)" in out
    assert "\n  - the true ZMP leaves the support polygon by 0.0023 m at t = " in out
    with pytest.raises(
        JointLimitExceeded, match=r"^exceeds limits: the true ZMP leaves the support polygon by 0\.0023 m at t = "
    ):
        design_hop(
            HopParams.from_dict(PITCHING),
            robot.load(description),
            200.0,
            strict=True,
        )
    assert main(["export", "--out", str(tmp_path / "out"), *fast, "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "hop-designer export: exceeds limits: the true ZMP leaves the support polygon by 0.0023 m at t = "
    )
    assert err.endswith(" s (1 limit problem(s) in all; see `hop-designer check`)\n")
    assert not (tmp_path / "out").exists()
    assert biped.sole_x == (-0.085, 0.085)  # the bundled robot is untouched


def test_a_flight_that_needs_a_force_from_outside_is_a_warning(biped: robot.Robot) -> None:
    """Planned at g = 9.0 m/s² against the model's 9.81, a flight falls too slowly: 0.81·m N must come from outside."""
    plan = plan_hop(for_robot(HopParams.from_dict({**HOP, "g": 9.0}), biped))  # below design_hop, which refuses it
    dyn = check_dynamics(plan, compute_joint_references(plan, biped, 200.0), biped)
    lifted = biped.total_mass * (9.81 - 9.0)
    assert dyn.flight_residual_max == pytest.approx(lifted, rel=0.02)
    (warning,) = [w for w in dyn.warnings if w.startswith("in flight")]
    assert re.fullmatch(
        r"in flight the references need a wrench of 14\.\d N\|N m from outside at t = \d\.\d{3} s \(9\.\d% of the "
        r"robot's weight\): the sagittal model misses this motion of the robot",
        warning,
    ), warning
    plan = plan_hop(for_robot(HopParams.from_dict(HOP), biped))
    assert not [w for w in check_dynamics(plan, compute_joint_references(plan, biped, 200.0), biped).warnings]


def test_a_torque_just_beyond_its_limit_shows_the_digits_that_tell_them_apart(
    biped: robot.Robot, pitching: tuple[HopPlan, JointReferences, DynamicsCheck]
) -> None:
    """A need of 19.103 N m against 19.095 read "needs 19.1 N m, beyond its 19.1 N m" (Romeo's shoulder)."""
    plan, refs, dyn = pitching
    j = biped.joint_names.index("l_knee_pitch")
    peak = float(np.max(np.abs(dyn.joint_torques[:, j])))
    for below in (0.0004, 0.004, 0.04, 2.0):
        effort = np.asarray(biped.effort_limit, dtype=float).copy()
        effort[j] = peak - below
        weak = dataclasses.replace(biped, effort_limit=effort)
        (line,) = [w for w in check_dynamics(plan, refs, weak).warnings if w.startswith("l_knee_pitch needs")]
        shown = re.fullmatch(r"l_knee_pitch needs (\S+) N m, beyond its (\S+) N m, at t = (\S+) s", line)
        assert shown is not None, line
        assert shown[1] != shown[2] and float(shown[1]) > float(shown[2]), line
        at = refs.t[int(np.argmax(np.abs(dyn.joint_torques[:, j])))]  # when the torque peaks, as the speeds say
        assert shown[3] == f"{at:.3f}", line
    # The fewest decimals (from one) that tell them apart.
    assert _apart(19.1031, 19.0952) == ("19.103", "19.095")
    assert _apart(19.13, 19.09) == ("19.13", "19.09")
    assert _apart(17.5, 10.0) == ("17.5", "10.0")
    assert _apart(10.00001, 10.0) == ("10.0000", "10.0000")  # at most 4
