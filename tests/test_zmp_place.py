"""Where the supports' ZMP sits in the sole (``zmp_x``), and the pipeline's choice of it where the centre fails."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robot
from app.cli import main
from core import HopParams, InfeasibleHop, InvalidParameter, design_hop, plan_hop
from core.census import grid_for
from core.defaults import design_params
from core.pipeline import MIN_CLEARANCE_RATIO, ZMP_PLACES
from core.plan.presets import preset
from core.plan.robot_presets import for_robot
from core.refs.angular_momentum import SUPPORT_BOUND


def _eq18(x0: float, v_m: float, omega: float, T_s: float, t_mx: float) -> float:
    """X_zmp of eq. (18) with x_d of eq. (16), the paper's closed form [m]."""
    x_d = v_m * T_s + x0
    a, b = math.sinh(omega * (T_s - t_mx)), math.sinh(omega * t_mx)
    return (x0 * a + x_d * b) / (a + b)


@settings(max_examples=40, deadline=None)
@given(
    share=st.floats(-0.4, 0.4),
    v_m=st.floats(0.0, 0.08),
    t_mx=st.floats(0.45, 0.55),
    x0=st.one_of(st.none(), st.floats(-0.02, 0.02)),
)
def test_zmp_x_places_every_later_support_and_a_derived_hop_1(
    share: float, v_m: float, t_mx: float, x0: float | None
) -> None:
    """Hops 2..N and the landing put their ZMP at zmp_x; hop 1 too where x0 is derived, else eq. (18) from x0."""
    base = HopParams(z0=0.38, z_d=0.349, delta_1=1.0396, v_m=v_m, t_mx=t_mx, x0=x0)
    zmp_x = share * (base.sole_x[1] - base.sole_x[0])
    try:
        plan = plan_hop(base.replace(zmp_x=zmp_x))
    except InfeasibleHop:
        return  # a start-up or landing that this place refuses says so; the places here are about the hops
    hops, d = plan.hops, plan.derived
    first = hops[0]
    assert first.X_zmp_in_sole == pytest.approx(_eq18(first.x0, first.v_m, d.omega, d.T_s, d.t_mx_abs), abs=1e-9)
    assert first.X_zmp_in_sole == pytest.approx(zmp_x, abs=1e-9) if x0 is None else first.x0 == x0
    for hop in hops[1:-1]:  # each at zmp_x, by the paper's closed form from its own touch-down and speed
        assert hop.X_zmp_in_sole == pytest.approx(zmp_x, abs=1e-9)
        assert _eq18(hop.x0, hop.v_m, d.omega, d.T_s, d.t_mx_abs) == pytest.approx(zmp_x, abs=1e-9)
    landing = hops[-1]
    back, front = base.sole_x
    assert landing.kind == "landing"
    # On a hop's foothold, or (where that ramp's ZMP leaves the margin) moved on for the rest CoM, inside the sole.
    assert landing.X_zmp_in_sole == pytest.approx(zmp_x, abs=1e-9) or (
        back + base.zmp_margin <= landing.X_zmp_in_sole <= front - base.zmp_margin
    )


def test_a_zmp_x_outside_the_sole_less_its_margin_is_refused_with_the_bound() -> None:
    with pytest.raises(InvalidParameter) as info:
        plan_hop(HopParams(zmp_x=0.08))
    assert str(info.value) == (
        "zmp_x = 0.0800 m lies outside the sole less its margin of 0.0100 m: [-0.0750, 0.0750] m on "
        "sole_x = (-0.085, 0.085) m"
    )
    edge = plan_hop(preset("default").replace(zmp_x=0.075))  # the edge less the margin is inside: no warning
    assert not any(w.startswith("ZMP margin of") for w in edge.warnings)
    with pytest.raises(InvalidParameter, match=r"^zmp_margin = 0.1 m leaves the ZMP no room"):
        plan_hop(HopParams(zmp_x=0.0, zmp_margin=0.1))  # the margin is what to change, said first
    assert HopParams().zmp_in_sole == 0.0 and HopParams(sole_x=(-0.05, 0.15)).zmp_in_sole == pytest.approx(0.05)


def test_zmp_x_is_checked_on_the_robot_s_sole_not_on_the_parameters_default() -> None:
    """TALOS' sole is (−0.09, 0.12) m: zmp_x 0.1 was refused against the default sole's [−0.075, 0.075] m."""
    params = HopParams(z0=0.38, z_d=0.349, delta_1=1.0396, x0=None, zmp_x=0.1)  # built before the robot's sole
    plan = plan_hop(params.replace(sole_x=(-0.09, 0.12)))
    assert plan.hops[1].X_zmp_in_sole == pytest.approx(0.1, abs=1e-9)
    with pytest.raises(InvalidParameter, match=r"^zmp_x = 0.1000 m lies outside the sole"):
        plan_hop(params)


@pytest.fixture(scope="module")
def paper_model(biped: robot.Robot) -> tuple[HopParams, object]:
    params = design_params(biped, "paper-model", {})
    return params, design_hop(params, biped, 200.0, limits_rate_hz=1000.0)


def test_the_paper_model_is_clean_with_its_zmp_placed_and_the_report_says_where(paper_model, biped) -> None:  # type: ignore[no-untyped-def]
    """At the sole's centre the paper's experiment pitches the trunk 5.5° in support; the pipeline moves the ZMP."""
    params, design = paper_model
    assert design.verdict == "feasible" and design.zmp_chosen and design.warnings == ()
    z = design.params.zmp_x
    length = params.sole_x[1] - params.sole_x[0]
    assert z is not None and any(math.isclose(z, s * length) or math.isclose(z, -s * length) for s in ZMP_PLACES)
    assert max(abs(a) for a in design.trunk.support) <= math.degrees(SUPPORT_BOUND)
    assert all(c.ratio >= MIN_CLEARANCE_RATIO for c in design.clearances)
    assert design.dynamics.zmp_margin_min >= params.zmp_margin  # the true ZMP, L̇_y included, inside with margin
    line = next(x for x in design.report.splitlines() if x.startswith("X_zmp per hop"))
    assert line.endswith(
        f"support 2: {z:+.4f}, support 3: {z:+.4f}, landing 4: {z:+.4f} (zmp_x = {z:+.4f} m, chosen: with the ZMP "
        "at the sole's centre the design was not clean)"
    )
    centred = design_hop(params.replace(zmp_x=0.0), biped, 200.0)  # given: kept, and why it was moved
    assert not centred.zmp_chosen and centred.params.zmp_x == 0.0
    assert any(w.startswith("the trunk pitches 5.") and "in support" in w for w in centred.warnings)
    assert "(zmp_x = +0.0000 m, given)" in centred.report
    # Of the two best-ranked places, the one whose trunk stays further inside its bounds (the other, 10.2 mm, within
    # 4.9° of 5°: its elastic robot fell in the landing).
    from core.design import trunk_share

    chosen = design_hop(params, biped, 200.0)
    other = design_hop(params.replace(zmp_x=0.0102 if chosen.params.zmp_x != 0.0102 else 0.0204), biped, 200.0)
    assert other.verdict == "feasible" and trunk_share(chosen.trunk) < trunk_share(other.trunk)
    unplaced = design_hop(params, biped, 200.0, place_zmp=False)  # the hints' search: the centre only
    assert not unplaced.zmp_chosen and unplaced.params.zmp_x is None and unplaced.warnings == centred.warnings


def test_a_clean_design_keeps_the_centre(biped: robot.Robot) -> None:
    design = design_hop(design_params(biped, "default", {}), biped, 200.0)
    assert design.verdict == "feasible" and not design.zmp_chosen and design.params.zmp_x is None
    np.testing.assert_allclose([h.X_zmp_in_sole for h in design.plan.hops], 0.0, atol=1e-12)


def test_a_census_near_miss_is_made_clean_by_the_place_and_checked_by_the_true_dynamics(biped: robot.Robot) -> None:
    """δ₁ 0.845, z0 0.42, z_d 0.36, v_m 0.04 of the census: the hip 17.1 of 17 rad/s with the ZMP at the centre."""
    params = next(p for p in grid_for(biped) if (round(p.delta_1, 3), p.z0, p.z_d, p.v_m) == (0.845, 0.42, 0.36, 0.04))
    params = for_robot(params, biped)
    centred = design_hop(params.replace(zmp_x=params.sole_centre), biped, 200.0)
    assert centred.worst_limit is not None and centred.worst_limit.kind == "speed"
    assert 1.0 < centred.worst_limit.ratio <= 1.01
    placed = design_hop(params, biped, 200.0)
    assert placed.zmp_chosen and placed.verdict == "feasible"
    assert placed.dynamics.zmp_margin_min >= params.zmp_margin
    again = design_hop(params.replace(zmp_x=placed.params.zmp_x), biped, 200.0)  # given: the same motion
    assert not again.zmp_chosen and again.verdict == "feasible"
    np.testing.assert_array_equal(again.refs.q, placed.refs.q)


def test_an_export_records_the_chosen_place_and_designs_it_again(tmp_path: Path, biped: robot.Robot) -> None:
    out = tmp_path / "out"
    assert main(["export", "--out", str(out), "--preset", "paper-model", "--rate", "200"]) == 0
    meta = json.loads((out / "refs.json").read_text())
    assert meta["verdict"] == "feasible"
    z = meta["parameters"]["zmp_x"]
    assert isinstance(z, float) and z != 0.0
    from app.commands._design_args import _read_params

    again = design_params(biped, "default", _read_params(out / "refs.json"))
    assert again.zmp_x == z


def test_the_sweep_holds_the_zmp_where_the_design_at_delta_1_has_it(
    biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Fig. 8 compares δ₁ with 1.25 δ₁: the pipeline placed each δ's ZMP anew, so two things changed at once."""
    from types import SimpleNamespace

    import core.dynamics.sweep as sweep_module

    real = sweep_module.design_hop
    seen: list[tuple[float, float | None, bool]] = []

    def recorded(params: HopParams, robot_: robot.Robot, *args: object, **kwargs: bool) -> object:
        seen.append((params.delta_1, params.zmp_x, kwargs.get("place_zmp", True)))
        return real(params, robot_, *args, **kwargs)  # type: ignore[arg-type]

    springs = len(biped.compliant)
    summary = SimpleNamespace(peak_deflection=(0.1,) * springs, peak_energy=1.0)
    monkeypatch.setattr(sweep_module, "design_hop", recorded)
    monkeypatch.setattr(sweep_module, "simulate_design", lambda *_, **__: SimpleNamespace(summary=summary))
    params = design_params(biped, "paper-model", {})
    result = sweep_module.resonance_sweep(params, biped, (1.0, 1.25), rate_hz=200.0)
    placed = design_hop(params, biped, 200.0).params.zmp_x
    assert placed is not None and result.zmp_x == placed
    assert seen == [(1.1205, None, True), (1.1205, placed, False), (pytest.approx(1.25 * 1.1205), placed, False)]
    seen.clear()
    given = sweep_module.resonance_sweep(params.replace(zmp_x=0.0), biped, (1.0,), rate_hz=200.0)
    assert given.zmp_x == 0.0 and seen == [(1.1205, 0.0, False)]  # a given place: no search, held as given


def test_a_zmp_a_rounding_error_behind_the_centre_reads_plus_zero(biped: robot.Robot) -> None:
    """A backward hop's support 2 has its ZMP at −5.7e-19 m: the report reads +0.0000, not −0.0000."""
    design = design_hop(design_params(biped, "default").replace(v_m=-0.05), biped, 200.0)
    assert any(h.X_zmp_in_sole < 0.0 and round(h.X_zmp_in_sole, 4) == 0.0 for h in design.plan.hops)
    line = next(x for x in design.report.splitlines() if x.startswith("X_zmp per hop"))
    assert "-0.0000" not in line and line.count("+0.0000") == len(design.plan.hops)
