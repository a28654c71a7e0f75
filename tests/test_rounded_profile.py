"""The designed L_y's rounded corners: C¹, between the program's slopes, and untouched at every phase boundary."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import robot
from core import design_hop, design_params
from core.refs.rounded_profile import corner_radii, rounded_at, rounded_profile, rounded_through

DT = 0.01
PER = 10


@st.composite
def profiles(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = draw(st.integers(3, 40))
    values = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
    t = 0.3 + DT * np.arange(n)
    offsets = draw(st.lists(st.floats(0.0, 1.0), max_size=4))
    boundaries = np.array([t[0] + o * (t[-1] - t[0]) for o in offsets])
    return t, values, boundaries


@settings(max_examples=200, deadline=None)
@given(profiles())
def test_the_rounded_curve_is_c1_between_the_slopes_and_linear_at_the_boundaries(
    case: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    t, values, boundaries = case
    tau = corner_radii(t, boundaries)
    x, curve = rounded_profile(t, values, tau, PER)
    assert np.all(np.diff(x) > 0) and x[0] == t[0] and x[-1] == t[-1]
    slopes = np.diff(values) / DT
    # Its rate (of the points PER a step) stays within the two slopes on either side of the nearest sample.
    rate = np.diff(curve) / np.diff(x)
    mid = 0.5 * (x[1:] + x[:-1])
    k = np.clip(np.rint((mid - t[0]) / DT).astype(int), 1, t.size - 2)
    low = np.minimum(slopes[k - 1], slopes[k])
    high = np.maximum(slopes[k - 1], slopes[k])
    assert np.all(rate >= low - 1e-9) and np.all(rate <= high + 1e-9)
    # Continuous rate: where a corner is rounded over a whole half-step, the rate changes by at most its turn
    # spread over the rounding (PER / 2 points each side), not all at once.
    turn = np.zeros(t.size)
    turn[1:-1] = np.abs(np.diff(slopes))
    per_corner = np.where(np.isclose(tau, 0.5 * DT) | (turn == 0.0), turn * (1.5 / PER), np.inf)
    a = np.clip(np.floor((x[1:-1] - t[0]) / DT + 1e-9).astype(int), 0, t.size - 2)  # between samples a, a + 1
    steps = np.abs(np.diff(rate))
    assert np.all(steps <= np.maximum(per_corner[a], per_corner[a + 1]) + 1e-9)
    # The samples' lines are kept outside the roundings, and at every boundary.
    np.testing.assert_allclose(rounded_at(boundaries, t, values, tau), np.interp(boundaries, t, values), atol=1e-12)
    far = np.abs(x - t[np.clip(np.rint((x - t[0]) / DT).astype(int), 0, t.size - 1)]) >= 0.5 * DT - 1e-12
    np.testing.assert_allclose(curve[far], np.interp(x[far], t, values), atol=1e-12)


def test_a_constant_stretch_stays_constant_up_to_its_boundary() -> None:
    t = DT * np.arange(8, dtype=np.float64)
    values = np.array([0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 1.0, 0.0])  # flat from t[2] to t[5], a flight inside
    lift_off, touch_down = t[2] + 0.3 * DT, t[5] - 0.2 * DT
    x, curve = rounded_profile(t, values, corner_radii(t, np.array([lift_off, touch_down])), PER)
    inside = (x >= lift_off) & (x <= touch_down)
    assert np.all(curve[inside] == 2.0)
    assert np.max(curve) == 2.0  # the rounding never overshoots the stretch


def test_the_default_design_s_zmp_moves_without_jumps_in_support() -> None:
    """Inside each support (5 ms clear of its ends) the true ZMP moves by at most 15 mm a 1 ms sample.

    With the program's samples joined by straight lines it jumped by up to 70 mm (main 0677ff1); the
    roundings ramp L̇_y over 10 ms. At a lift-off the last rounding is as short as the time from the last
    sample to the lift-off, and the ZMP still steps there (41 mm on the default design).
    """
    r = robot.load("compliant_biped")
    d = design_hop(design_params(r, "default"), r)
    dyn = d.dynamics
    t = d.refs.t
    ends = np.array([x for ph in d.plan.phases if ph.kind == "flight" for x in (ph.t_start, ph.t_end)])
    clear = np.min(np.abs(t[:, None] - ends[None, :]), axis=1) > 0.005
    both = dyn.in_contact[1:] & dyn.in_contact[:-1] & clear[1:] & clear[:-1]
    steps = np.abs(np.diff(dyn.zmp_x_true))[both]
    assert steps.size > 100 and np.max(steps) < 0.015


@st.composite
def with_a_lift_off(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A uniform grid with a lift-off inserted as a sample, the value held from it to the touch-down."""
    n = draw(st.integers(6, 30))
    t = DT * np.arange(n, dtype=np.float64)
    values = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
    first = draw(st.integers(1, n - 4))
    last = draw(st.integers(first + 1, n - 2))
    lift_off = t[first] + draw(st.floats(0.05, 0.95)) * DT
    touch_down = t[last] + draw(st.floats(0.05, 0.95)) * DT
    held = draw(st.floats(-1.0, 1.0))
    values[(t > lift_off) & (t <= t[last + 1])] = held  # and on the sample after the touch-down, as designed
    grid = np.concatenate((t, [lift_off]))
    order = np.argsort(grid, kind="stable")
    return grid[order], np.concatenate((values, [held]))[order], np.array([lift_off, touch_down])


@settings(max_examples=200, deadline=None)
@given(with_a_lift_off())
def test_through_a_lift_off_the_curve_keeps_its_value_and_the_flight_stays_constant(
    case: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    t, values, (lift_off, touch_down) = case
    x, curve = rounded_through(t, values, np.array([lift_off, touch_down]), DT / PER)
    assert np.all(np.diff(x) > 0) and np.all(np.isin(t, x)) and x[0] == t[0] and x[-1] == t[-1]
    np.testing.assert_allclose(curve[x == lift_off], values[t == lift_off], atol=1e-12)  # not rounded
    inside = (x >= lift_off) & (x <= touch_down)
    np.testing.assert_allclose(curve[inside], values[t == lift_off][0], atol=1e-12)  # constant in flight
    # Between two samples the rate stays within the slopes of the lines either side of them.
    slopes = np.diff(values) / np.diff(t)
    rate = np.diff(curve) / np.diff(x)
    j = np.searchsorted(t, 0.5 * (x[1:] + x[:-1])) - 1  # the line each step of the curve lies on
    near = np.stack([slopes[np.clip(j + d, 0, slopes.size - 1)] for d in (-1, 0, 1)])
    assert np.all(rate >= near.min(axis=0) - 1e-9) and np.all(rate <= near.max(axis=0) + 1e-9)
