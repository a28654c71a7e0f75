"""The designated L_y (issue 10): the trunk upright within its bounds, periodic and without drift; L_y = 0 at
rest and constant in flight; the true ZMP inside; and the verdict, the clearance and the paper-literal option."""

from __future__ import annotations

import numpy as np
import pytest

import robot
from core import HopParams, JointLimitExceeded, design_hop, design_params, plan_hop
from core.plan.planner import with_L_y
from core.refs import angular_momentum as am
from core.refs import trunk_program as tp
from core.refs.angular_momentum import FLIGHT_BOUND, SUPPORT_BOUND, design_angular_momentum
from core.refs.sagittal import sagittal_model
from core.verdict import VERDICTS


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module")
def ten_hops(biped: robot.Robot):  # type: ignore[no-untyped-def]
    return design_hop(design_params(biped, "default").replace(hops=10), biped, rate_hz=200.0)


def test_the_default_keeps_the_trunk_upright_periodic_and_without_drift(ten_hops) -> None:  # type: ignore[no-untyped-def]
    trunk = ten_hops.trunk
    assert max(map(abs, trunk.support)) <= np.degrees(SUPPORT_BOUND)
    assert max(map(abs, trunk.flight)) <= np.degrees(FLIGHT_BOUND)
    assert len(trunk.touchdowns) == 10 and trunk.drift < 1.5  # the same pitch at every touch-down [deg]
    later = np.array(trunk.touchdowns[1:-1])
    assert np.ptp(later) < 1.0  # hops 2..9 (200 Hz here; 1 kHz: within 0.8°) ...
    assert abs(later[:4].mean() - later[4:].mean()) < 0.3  # ... without a trend: no drift
    assert abs(np.degrees(ten_hops.refs.base[-1, 2])) < 0.3  # back upright at rest
    assert ten_hops.verdict == "feasible" and ten_hops.worst_limit is None and ten_hops.warnings == ()


def test_the_designed_l_y_is_zero_at_rest_constant_in_flight_and_seen_by_the_true_zmp(ten_hops) -> None:  # type: ignore[no-untyped-def]
    d = ten_hops
    s = d.plan.sample(d.refs.rate_hz)
    rest, flight = s.phase == 0, ~s.in_contact
    assert np.all(s.L_y[rest] == 0.0) and np.all(s.L_y_dot[flight] == 0.0)
    assert np.ptp(s.L_y[~rest]) > 0.1  # it is designed, not zero [kg m²/s]
    assert d.angular_momentum is not None and len(d.angular_momentum.flight_values) == 10
    for ph in (p for p in d.plan.phases if p.kind == "flight"):
        inside = (s.t >= ph.t_start) & (s.t <= ph.t_end)
        assert np.ptp(s.L_y[inside]) == 0.0  # constant in each flight
    assert d.dynamics.zmp_inside and d.dynamics.zmp_margin_min > 0.0
    loaded = s.in_contact
    planned = s.zmp_x[loaded] - s.L_y_dot[loaded] / (d.params.mass * (s.com_az[loaded] + d.params.g))
    np.testing.assert_allclose(d.dynamics.zmp_x_true[loaded], planned, atol=1e-5)  # the L̇_y term, in full


def test_the_paper_literal_l_y_zero_stays_available_and_turns_the_trunk(biped: robot.Robot) -> None:
    params = design_params(biped, "default", assignments=["L_y_mode=given"])
    literal = design_hop(params, biped, rate_hz=200.0)
    assert literal.L_y_mode == "given" and literal.angular_momentum is None
    assert np.all(literal.plan.sample(200.0).L_y == 0.0)
    upright = design_hop(design_params(biped, "default"), biped, rate_hz=200.0)
    assert max(map(abs, literal.trunk.support)) > 2 * max(map(abs, upright.trunk.support))
    assert any("the trunk pitches" in w for w in literal.warnings)


def test_a_designed_profile_is_checked_like_any_designated_l_y(biped: robot.Robot) -> None:
    plan = plan_hop(design_params(biped, "default").replace(hops=2))
    design = design_angular_momentum(plan, biped)
    times = [k[0] for k in design.knots]
    assert times == sorted(set(times)) and design.knots[0] == (0.0, 0.0)
    with_L_y(plan, design.knots)  # 0 at rest, constant in flight: accepted
    flight = next(p for p in plan.phases if p.kind == "flight")
    middle = 0.5 * (flight.t_start + flight.t_end)
    bent = tuple(sorted((*design.knots, (middle, design.flight_values[0] + 0.01))))
    with pytest.raises(Exception, match="in flight 1: nothing applies a moment in flight"):
        with_L_y(plan, bent)


def test_the_verdict_names_the_worst_limit_and_strict_refuses_it(biped: robot.Robot) -> None:
    params = design_params(biped, "non-resonant").replace(hops=1)
    d = design_hop(params, biped, rate_hz=200.0)
    assert d.verdict == VERDICTS[2] and not d.within_limits
    w = d.worst_limit
    assert w is not None and w.kind == "speed" and w.ratio == pytest.approx(abs(w.value) / w.limit)
    j = biped.joint_names.index(w.joint)
    assert abs(w.value) == pytest.approx(np.abs(d.refs.joint_velocities[:, j]).max())
    assert str(w).startswith(f"{w.joint} speed {abs(w.value):.1f} of {w.limit:.1f} rad/s, {w.ratio:.1f}× at t = ")
    assert f"exceeds limits: {w}" in d.report
    with pytest.raises(JointLimitExceeded, match=rf"^exceeds limits: {w.joint} speed "):
        design_hop(params, biped, rate_hz=200.0, strict=True)


def test_a_spring_deflection_beyond_its_allowed_one_reads_to_the_milliradian() -> None:
    from core.verdict import WorstLimit

    w = WorstLimit("left_knee_joint", "deflection", -0.1164, 0.1, "rad", 1.164, 0.795)
    assert str(w) == (  # not 0.1 of 0.1 rad; in degrees, as the report's springs line
        "left_knee_joint deflection 6.67° of 5.73° (0.116 of 0.100 rad), 1.2× at t = 0.795 s"
    )
    speed = WorstLimit("l_hip_pitch", "speed", 32.31, 7.0, "rad/s", 4.616, 0.5)
    assert str(speed) == "l_hip_pitch speed 32.3 of 7.0 rad/s, 4.6× at t = 0.500 s"  # the form


def test_every_flight_clears_half_the_com_rise(ten_hops) -> None:  # type: ignore[no-untyped-def]
    assert len(ten_hops.clearances) == 10
    for c in ten_hops.clearances:
        assert c.ratio >= 0.5 and c.clearance == pytest.approx(c.ratio * c.com_rise)
    s = ten_hops.plan.sample(200.0)
    lift = np.flatnonzero(s.in_contact[:-1] & ~s.in_contact[1:])
    assert np.all(np.abs(s.foot_vz[lift]) < 1e-9) and np.all(np.abs(s.foot_vx[lift]) < 1e-9)  # C¹ at lift-off


def test_unset_ramps_and_swing_from_the_command_line() -> None:
    assert HopParams.parse_assignment("t_startup=none") == ("t_startup", None)
    assert HopParams().replace(t_startup=0.5).replace(t_startup=None).t_startup is None
    assert HopParams.from_dict({"swing_height": None}).swing_height is None


@pytest.mark.parametrize("name", ["default", "paper-model"])
def test_the_ramps_ask_no_joint_for_more_speed_than_the_hops(biped: robot.Robot, name: str) -> None:
    d = design_hop(design_params(biped, name), biped, rate_hz=200.0)
    s = d.plan.sample(200.0)
    ramps = s.phase == 1  # the start-up (the landing's quintic follows its support part, phase 4 both)
    landing = (s.phase == 4) & (
        s.t > max(p.t_end for p in d.plan.phases if p.kind == "flight") + 0.5 * d.plan.derived.T_s
    )
    hops = (s.phase == 2) | (s.phase == 3)
    v = np.abs(d.refs.joint_velocities)
    assert np.all(v[ramps | landing].max(axis=0) <= v[hops].max(axis=0) + 1e-9)


def test_the_zmp_room_tapers_before_lift_offs_where_the_trunk_keeps_its_bounds(biped: robot.Robot) -> None:
    default = design_hop(design_params(biped, "default"), biped, rate_hz=200.0)
    assert default.angular_momentum is not None and default.angular_momentum.lift_off_taper_s == am.LIFT_OFF_TAPER_S
    assert "ZMP back to plan over 40 ms before lift-offs" in default.report
    # Here (x0 0; with hop 1's ZMP centred the taper keeps the bounds) the taper would cost the trunk its 5° in
    # support: the program is solved without it, and it stays clean.
    params = design_params(biped, "default", None, ("delta_1=0.9369", "z0=0.36", "z_d=0.32", "v_m=0.04", "x0=0"))
    p, _ = am._problem(plan_hop(params), biped, sagittal_model(biped), am.DESIGN_RATE_HZ)
    tapered, full = tp.solve_trunk(p, taper_s=am.LIFT_OFF_TAPER_S), tp.solve_trunk(p)
    assert tapered is not None and full is not None and tapered.cost > 1.0 >= full.cost
    d = design_hop(params, biped, rate_hz=200.0)
    assert d.angular_momentum is not None and d.angular_momentum.lift_off_taper_s == 0.0
    assert d.verdict == "feasible" and "before lift-offs" not in d.report


@pytest.mark.parametrize(("ratio", "shown"), [(1.0152, "1.015×"), (1.0949, "1.095×"), (1.095, "1.1×"), (4.61, "4.6×")])
def test_a_ratio_just_over_its_limit_is_not_shown_as_1_0(ratio: float, shown: str) -> None:
    """ "10.2 of 10.0 rad/s, 1.0×" read as within the limit: below 1.095 the ratio has three decimals."""
    from core.verdict import WorstLimit

    w = WorstLimit("l_knee_pitch", "speed", 10.0 * ratio, 10.0, "rad/s", ratio, 0.873)
    assert str(w) == f"l_knee_pitch speed {10.0 * ratio:.1f} of 10.0 rad/s, {shown} at t = 0.873 s"
