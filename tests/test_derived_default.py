"""A robot without ``[hop_preset]``: its default hop comes from its own geometry and model δ₁, and it is clean."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

import robot
from core import design_hop, design_params, resonance_frequencies
from robot._load import ROBOTS_DIR


def _without_preset(tmp_path: Path, knee_speed: float | None = None) -> Path:
    """The default robot's description without its [hop_preset] (and with the knees' speed limit [rad/s])."""
    folder = tmp_path / "bot"
    shutil.copytree(ROBOTS_DIR / "compliant_biped", folder)
    if knee_speed is not None:
        urdf = folder / "compliant_biped.urdf"
        limit = '<limit lower="0" upper="2.3" effort="80" velocity="10"/>'
        assert urdf.read_text().count(limit) == 2  # both knees
        urdf.write_text(urdf.read_text().replace(limit, limit.replace('"10"', f'"{knee_speed}"')))
    toml = folder / "robot.toml"
    text, removed = re.subn(r"\[hop_preset\]\n(?:\w+ = [^\n]*\n)+", "", toml.read_text())
    assert removed == 1
    toml.write_text(text)
    return toml


def test_a_robot_without_a_preset_hops_clean_at_its_own_height_and_model_delta_1(tmp_path: Path) -> None:
    """The format's rule (README): z0 70 % up the reach at x = 0, z_d 15 % of it below, δ₁ the model's there."""
    bot = robot.load(_without_preset(tmp_path))
    assert bot.hop_preset == {}
    params = design_params(bot, "default")
    z_min, z_max = bot.reachable_com_z(0.0, 0.0)
    span = z_max - z_min
    z0 = round(z_min + 0.7 * span, 4)
    assert (params.z0, params.z_d, params.v_m, params.x0, params.hops) == (z0, round(z0 - 0.15 * span, 4), 0.0, None, 3)
    assert (params.z0, params.z_d) == (0.376, 0.346)  # the README's figures
    assert params.delta_1 == round(float(resonance_frequencies(bot, z0=z0, com_x=0.0).delta1), 4)
    assert params.derive == "T_f"
    design = design_hop(params, bot)  # 1 kHz, as `hop-designer check` runs it
    assert design.verdict == "feasible" and design.warnings == (), design.warnings
    assert min(c.ratio for c in design.clearances) >= 0.5


def test_a_robot_without_a_preset_keeps_a_preset_of_its_own_where_it_has_one(tmp_path: Path) -> None:
    bundled = robot.load("compliant_biped")
    assert design_params(bundled, "default").z0 == bundled.hop_preset["z0"] == 0.38
    assert design_params(robot.load(_without_preset(tmp_path)), "default").z0 != 0.38


def test_where_the_first_candidate_breaks_a_limit_the_default_is_the_first_clean_smaller_stroke(tmp_path: Path) -> None:
    """Knees limited to 5 rad/s: the 15 % and 30 % strokes need 6.4-8.6 rad/s; the 5 % stroke at 70 % up needs 3.8."""
    bot = robot.load(_without_preset(tmp_path, knee_speed=5.0))
    z_min, z_max = bot.reachable_com_z(0.0, 0.0)
    span = z_max - z_min
    z0 = round(z_min + 0.7 * span, 4)
    first = design_hop(design_params(bot, "default").replace(z_d=round(z0 - 0.15 * span, 4)), bot)
    assert first.worst_limit is not None and first.worst_limit.kind == "speed"  # the rule's first candidate
    params = design_params(bot, "default")
    assert (params.z0, params.z_d) == (z0, round(z0 - 0.05 * span, 4))
    design = design_hop(params, bot)
    assert design.verdict == "feasible" and design.warnings == (), design.warnings
    assert min(c.ratio for c in design.clearances) >= 0.5


def test_where_no_candidate_is_clean_the_default_is_the_one_that_comes_closest(tmp_path: Path) -> None:
    """Knees limited to 1 rad/s: every candidate exceeds it; the default is the one that exceeds it least.

    Below resonance, the 0.02 stroke is clean only where it barely leaves the ground (a 0.26 mm apex at 10 % of
    the way from the least δ₁ whose support rebounds): a tremor, passed over (it used to be the default).
    """
    from core import HopParams, for_robot
    from core.defaults import MIN_APEX_SHARE, _below_resonance, _candidates

    bot = robot.load(_without_preset(tmp_path, knee_speed=1.0))
    params = design_params(bot, "default")
    ratios = {}
    for values in _candidates(bot):
        design = design_hop(for_robot(HopParams.from_dict(values), bot), bot, 200.0)
        assert design.verdict == "exceeds limits" and design.worst_limit is not None
        ratios[(values["z0"], values["z_d"])] = design.worst_limit.ratio
    assert len(ratios) == 8 and len(set(ratios.values())) == 8
    assert ratios[(params.z0, params.z_d)] == min(ratios.values())
    first = next(iter(ratios))
    assert ratios[first] > 1.5 * min(ratios.values())  # not the rule's first candidate, which exceeds it most
    worst = design_hop(params, bot).worst_limit  # as `check` says what binds
    assert worst is not None and worst.kind == "speed" and worst.joint.endswith("knee_pitch")
    z_min, z_max = bot.reachable_com_z(0.0, 0.0)
    tremor = _below_resonance(_candidates(bot), bot, 0.1)[6]
    assert (tremor["z0"], tremor["z_d"], tremor["delta_1"]) == (0.376, 0.372, 0.8411)
    low = design_hop(for_robot(HopParams.from_dict(tremor), bot), bot, 200.0)
    assert low.verdict == "feasible" and low.warnings == ()
    assert low.plan.derived.apex < MIN_APEX_SHARE * (z_max - z_min) == pytest.approx(0.002, abs=1e-4)


def _stiffer(toml: Path, factor: float) -> Path:
    """The description with its springs ``factor`` times stiffer."""
    text = toml.read_text()
    for stiffness in ("82.29", "533.8"):
        assert text.count(f"stiffness = {stiffness}\n") == 2  # both legs
        text = text.replace(f"stiffness = {stiffness}\n", f"stiffness = {float(stiffness) * factor:.2f}\n")
    toml.write_text(text)
    return toml


def test_springs_too_stiff_to_hop_clean_at_resonance_give_the_first_clean_hop_below_it(tmp_path: Path) -> None:
    """Springs 4× stiffer: at the model's δ₁ (2.51 Hz at 0.376 m, a ground force of m·ω²·z, 9.6 g) no candidate
    is clean (a knee limit, or references that cannot follow); the default is the first clean one half-way from
    the least δ₁ whose support rebounds, √(g/z_d)/2π, to the model's (it used to be the closest at resonance,
    the knee 1.1× its torque)."""
    import math

    from core import HopParams, for_robot
    from core.defaults import MIN_APEX_SHARE, _candidates

    bot = robot.load(_stiffer(_without_preset(tmp_path), 4.0))
    params = design_params(bot, "default")
    at_resonance = next(c for c in _candidates(bot) if (c["z0"], c["z_d"]) == (params.z0, params.z_d))
    model = at_resonance["delta_1"]
    assert model == round(float(resonance_frequencies(bot, z0=params.z0, com_x=0.0).delta1), 4) == 2.5117
    resonant = design_hop(for_robot(HopParams.from_dict(at_resonance), bot), bot, 200.0)
    assert resonant.worst_limit is not None and resonant.worst_limit.joint.endswith("knee_pitch")
    least = math.sqrt(params.g / params.z_d) / (2.0 * math.pi)
    assert params.delta_1 == round(least + 0.5 * (model - least), 4) == 1.6678
    design = design_hop(params, bot)  # 1 kHz, as `check` runs it
    assert design.verdict == "feasible" and design.warnings == (), design.warnings
    z_min, z_max = bot.reachable_com_z(0.0, 0.0)
    assert design.plan.derived.apex >= MIN_APEX_SHARE * (z_max - z_min)
    assert min(c.ratio for c in design.clearances) >= 0.5


def test_a_design_that_gives_every_derived_value_skips_the_search(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search costs seconds at each `check`: a design giving z0, z_d, δ₁, v_m, x0 and hops does not need it."""
    import core.defaults

    bot = robot.load(_without_preset(tmp_path))
    searched = design_params(bot, "default")
    assignments = [f"{k}={getattr(searched, k)}" for k in core.defaults.DERIVED_KEYS]

    def refuse(_: object) -> None:
        raise AssertionError("searched")

    monkeypatch.setattr(core.defaults, "derived_default", refuse)
    assert design_params(bot, "default", assignments=assignments) == searched
    assert design_params(bot, "paper").z0 == 0.36  # another preset never needs it
    values = {k: getattr(searched, k) for k in core.defaults.DERIVED_KEYS}
    assert design_params(bot, "default", values=values) == searched  # a design file's values, too
    with pytest.raises(AssertionError, match="searched"):
        design_params(bot, "default", assignments=assignments[:-1])  # one missing: the default fills it


def test_a_bad_hop_preset_is_refused_naming_the_file(tmp_path: Path) -> None:
    from robot.errors import InvalidParameter

    folder = tmp_path / "bot"
    shutil.copytree(ROBOTS_DIR / "compliant_biped", folder)
    toml = folder / "robot.toml"
    assert toml.read_text().count("\nv_m = 0.05\n") == 1
    toml.write_text(toml.read_text().replace("\nv_m = 0.05\n", "\nvm = 0.05\n"))
    bot = robot.load(toml)
    with pytest.raises(InvalidParameter) as caught:
        design_params(bot, "paper")
    assert str(caught.value).startswith(f"{toml}: [hop_preset]: unknown parameter vm; valid keys: z0, z_d, v_m,")


@pytest.mark.slow
def test_g1_without_a_preset_hops_clean_below_its_model_delta_1() -> None:
    """The bundled G1 (no ``[hop_preset]``): every candidate at its springs' model δ₁ breaks the knee springs'
    0.1 rad or the waist's 35 N m; its default is clean below resonance, at 1 kHz as ``check`` runs it (~15 s)."""
    g1 = robot.load("g1")
    params = design_params(g1, "default")
    model = float(resonance_frequencies(g1, z0=params.z0, com_x=0.0).delta1)
    assert params.delta_1 < model and (params.z0, params.z_d, params.delta_1) == (0.608, 0.5796, 0.6741)
    design = design_hop(params, g1)
    assert design.verdict == "feasible" and design.warnings == (), design.warnings
    assert min(c.ratio for c in design.clearances) >= 0.5
