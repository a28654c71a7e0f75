"""The soles in flight (issue 10): they leave and meet the ground at rest (C²), rise with the body by the
clearance ratio at mid-flight, stay above the ground, and the flight is one phase of three smooth segments;
the pipeline takes the first swing of the list that keeps the robot's limits (a gentler one where the first
breaks a torque limit in flight)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robot
from core import HopParams, plan_hop
from core.defaults import design_params
from core.pipeline import MIN_CLEARANCE_RATIO, Design, design_hop
from core.plan.phases import PICKUP_MIN, PICKUP_SHARE
from core.plan.ramps import CLEARANCE_RATIO, SWINGS
from robot.errors import HopDesignerError, InvalidParameter


def _designs(max_hops: int) -> dict[str, st.SearchStrategy[Any]]:
    """Ordinary hops of the default robot: δ₁ [Hz], z₀ [m], the stroke z₀ − z_d [m], v_m [m/s], hops."""
    return {
        "delta_1": st.floats(0.9, 1.3),
        "z0": st.floats(0.36, 0.40),
        "stroke": st.floats(0.02, 0.07),
        "v_m": st.floats(0.0, 0.08),
        "hops": st.integers(1, max_hops),
    }


def _flights(plan):  # type: ignore[no-untyped-def]
    return [p for p in plan.phases if p.kind == "flight"]


@settings(max_examples=25, deadline=None)
@given(**_designs(max_hops=4))
def test_the_soles_leave_and_meet_the_ground_at_rest_and_rise_with_the_body(
    delta_1: float, z0: float, stroke: float, v_m: float, hops: int
) -> None:
    try:
        plan = plan_hop(HopParams(delta_1=delta_1, z0=z0, z_d=z0 - stroke, v_m=v_m, hops=hops))
    except HopDesignerError:
        return  # a design the planner refuses (with its reason) has no flight to check
    flights = _flights(plan)
    assert len(flights) == hops  # one phase per flight, whatever its segments
    for ph in flights:
        T = ph.t_end - ph.t_start
        ends = np.array([ph.t_start, ph.t_end])
        _, vel, acc, _ = plan.trajectory.evaluate(np.array([ph.t_start + 1e-9, ph.t_end - 1e-9]))
        np.testing.assert_allclose(vel[:, 2:], 0.0, atol=1e-5)  # soles at rest at lift-off and touch-down [m/s]
        np.testing.assert_allclose(acc[:, 3], 0.0, atol=1e-2)  # and without a jerk of the sole's height [m/s²]
        tt = np.linspace(ends[0], ends[1], 201)
        p, v, _, _ = plan.trajectory.evaluate(tt)
        assert np.all(p[:, 3] >= -1e-12)  # never below the ground
        # The CoM's rise over the chord from lift-off to touch-down at mid-flight, times the clearance ratio.
        z_lo, z_td = p[0, 1], p[-1, 1]
        mid = 100
        rise = p[mid, 1] - 0.5 * (z_lo + z_td)
        assert p[mid, 3] == pytest.approx(CLEARANCE_RATIO * rise, rel=1e-6, abs=1e-9)
        assert np.max(np.abs(np.diff(v[:, 3]))) < 0.2 * max(np.max(np.abs(v[:, 3])), 1e-3) + 1e-6  # no jump
        assert T > 0.0


def test_a_given_swing_height_is_the_clearance_at_mid_flight() -> None:
    plan = plan_hop(HopParams(delta_1=1.0396, z0=0.38, z_d=0.349, v_m=0.05, swing_height=0.03))
    for ph in _flights(plan):
        pos, _, _, _ = plan.trajectory.evaluate(np.array([0.5 * (ph.t_start + ph.t_end)]))
        assert pos[0, 3] == pytest.approx(0.03, abs=1e-9)
    assert plan.derived.swing_height == pytest.approx(0.03)


def _swing_strategy() -> st.SearchStrategy[tuple[float, float]]:
    """The pipeline's swings, and any (pick-up share, clearance ratio) a user may give within the least clearance."""
    return st.sampled_from(SWINGS) | st.tuples(st.floats(0.01, 0.5), st.floats(MIN_CLEARANCE_RATIO, 1.5))


@settings(max_examples=40, deadline=None)
@given(**_designs(max_hops=3), swing=_swing_strategy())
def test_every_swing_leaves_and_meets_the_ground_at_rest_and_clears_half_the_rise(
    delta_1: float, z0: float, stroke: float, v_m: float, hops: int, swing: tuple[float, float]
) -> None:
    share, kappa = swing
    params = HopParams(delta_1=delta_1, z0=z0, z_d=z0 - stroke, v_m=v_m, hops=hops)
    try:
        apex = plan_hop(params).derived.apex
        plan = plan_hop(params.replace(swing_pickup=share, swing_height=kappa * apex))
    except HopDesignerError:
        return  # refused by the planner, with its reason: no flight to check
    assert plan.derived.swing_pickup == share
    for ph in _flights(plan):
        T = ph.t_end - ph.t_start
        _, vel, acc, _ = plan.trajectory.evaluate(np.array([ph.t_start + 1e-9, ph.t_end - 1e-9]))
        np.testing.assert_allclose(vel[:, 2:], 0.0, atol=1e-5)  # C¹: the soles at rest at lift-off and touch-down
        np.testing.assert_allclose(acc[:, 3], 0.0, atol=1e-2)  # (and C² in height)
        tt = np.linspace(ph.t_start, ph.t_end, 401)
        p, v, _, _ = plan.trajectory.evaluate(tt)
        rise = float(np.max(p[:, 1]) - p[0, 1])
        assert np.all(p[:, 3] >= -1e-12)  # never below the ground
        assert np.max(p[:, 3]) >= MIN_CLEARANCE_RATIO * rise - 1e-9  # clearance ≥ 0.5 × the CoM's rise
        assert p[200, 3] == pytest.approx(kappa * rise, rel=1e-6, abs=1e-9)  # κ × the rise at mid-flight
        # The pick-up lasts the share of the flight (at least PICKUP_MIN, never more than half of it) ...
        pickup = next(seg for seg in plan.trajectory.segments if seg.t_start == ph.t_start)
        length = pickup.t_end - pickup.t_start
        assert length == pytest.approx(min(max(share * T, PICKUP_MIN), max(0.3, share) * T), abs=1e-12)
        assert length <= 0.5 * T + 1e-12
        # ... and the soles' velocity is continuous across the segments (no jump between two samples).
        assert np.max(np.abs(np.diff(v[:, 3]))) < 0.2 * max(np.max(np.abs(v[:, 3])), 1e-3) + 1e-6


def test_swing_pickup_is_a_share_of_the_flight_up_to_half() -> None:
    with pytest.raises(InvalidParameter, match=r"^swing_pickup = 0\.600 must lie in \(0, 0\.5\]"):
        HopParams(swing_pickup=0.6)
    with pytest.raises(InvalidParameter, match=r"^swing_pickup = 0\.000 must lie in \(0, 0\.5\]"):
        HopParams(swing_pickup=0.0)
    assert HopParams.from_dict({"swing_pickup": None}).swing_pickup is None
    assert SWINGS[0] == (PICKUP_SHARE, CLEARANCE_RATIO)  # the first swing is the derived one
    assert all(kappa > MIN_CLEARANCE_RATIO and 0.0 < share <= 0.5 for share, kappa in SWINGS)
    pickups = [share for share, _ in SWINGS]
    ratios = [kappa for _, kappa in SWINGS]
    assert pickups == sorted(pickups) and ratios == sorted(ratios, reverse=True)  # each one gentler


@pytest.fixture(scope="module")
def talos() -> robot.Robot:
    return robot.load("talos")


def _torque_inside_a_flight(design: Design) -> bool:
    w = design.worst_limit
    flights = [ph for ph in design.plan.phases if ph.kind == "flight"]
    return w is not None and w.kind == "torque" and any(ph.t_start < w.time < ph.t_end for ph in flights)


def _with_swing(design: Design, index: int, robot_: robot.Robot) -> Design:
    share, kappa = SWINGS[index]
    params = design.params.replace(swing_pickup=share, swing_height=kappa * design.plan.derived.apex)
    return design_hop(params, robot_, RATE)


RATE = 200.0  # the census's rate
#: TALOS' former preset, a forward hop (robot/talos/robot.toml: no swing of the list keeps its torso's 78 N m).
FORMER_PRESET = {"z0": 0.85, "z_d": 0.78, "delta_1": 0.62, "v_m": 0.05, "x0": 0.005, "hops": 2, "derive": "T_f"}


@pytest.mark.parametrize(("delta_1", "z0", "z_d"), [(0.7035, 0.7259, 0.6832), (0.6413, 0.854, 0.7259)])
def test_the_pipeline_takes_the_first_swing_that_keeps_the_limits(
    talos: robot.Robot, delta_1: float, z0: float, z_d: float
) -> None:
    # TALOS hopping in place: the first swing's pick-up makes torso_2_joint carry several times its 78 N m.
    design = design_hop(HopParams(delta_1=delta_1, z0=z0, z_d=z_d, v_m=0.0, hops=3), talos, RATE)
    assert design.swing >= 1 and design.worst_limit is None and design.verdict == "feasible", design.report
    share, kappa = SWINGS[design.swing]
    assert design.plan.params.swing_pickup == share
    assert design.plan.params.swing_height == pytest.approx(kappa * design.plan.derived.apex)
    assert f"swing {design.swing + 1} of {len(SWINGS)}, the first broke a torque limit in flight" in design.report
    assert all(c.ratio >= MIN_CLEARANCE_RATIO for c in design.clearances)  # still clear of the ground
    for j in range(design.swing):  # every earlier swing of the list breaks a torque limit inside a flight
        earlier = _with_swing(design, j, talos)
        assert earlier.swing == -1  # given: used as given, no other tried
        assert _torque_inside_a_flight(earlier), earlier.worst_limit


def test_without_a_swing_that_keeps_the_limits_the_least_exceeding_one(talos: robot.Robot) -> None:
    design = design_hop(design_params(talos, values=FORMER_PRESET), talos, RATE)  # none of the swings suffices
    assert design.worst_limit is not None
    tried = [_with_swing(design, j, talos) for j in range(len(SWINGS))]
    assert all(t.worst_limit is not None for t in tried)
    ratios = [t.worst_limit.ratio for t in tried if t.worst_limit is not None]
    assert design.worst_limit.ratio == pytest.approx(min(ratios), rel=1e-9)
    assert design.swing == int(np.argmin(ratios))
    assert ratios[design.swing] < ratios[0] / 2.0  # the gentler swing halves the torso's torque at least


def test_a_robot_that_carries_the_first_swing_keeps_it_and_a_given_swing_is_kept(talos: robot.Robot) -> None:
    biped = robot.load("compliant_biped")
    assert design_hop(design_params(biped, "default"), biped, RATE).swing == 0  # clean with the first swing
    given = design_params(talos, values=FORMER_PRESET).replace(swing_pickup=PICKUP_SHARE)
    design = design_hop(given, talos, RATE)
    assert design.swing == -1 and _torque_inside_a_flight(design)  # no other swing tried
    assert design.plan.params.swing_pickup == PICKUP_SHARE and "(derived start-up, given)" in design.report
