"""The soles in flight (issue 10): they leave and meet the ground at rest (C²), rise with the body by the
clearance ratio at mid-flight, stay above the ground, and the flight is one phase of three smooth segments."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core import HopParams, plan_hop
from core.plan.ramps import CLEARANCE_RATIO
from robot.errors import HopDesignerError


def _flights(plan):  # type: ignore[no-untyped-def]
    return [p for p in plan.phases if p.kind == "flight"]


@settings(max_examples=25, deadline=None)
@given(
    delta_1=st.floats(0.9, 1.3),
    z0=st.floats(0.36, 0.40),
    stroke=st.floats(0.02, 0.07),
    v_m=st.floats(0.0, 0.08),
    hops=st.integers(1, 4),
)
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
