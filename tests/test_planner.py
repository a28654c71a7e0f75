"""The analytic planner against numerical integration, continuity, the ZMP of eq. (18) and its errors."""

from __future__ import annotations

import dataclasses
import itertools
import math
import pickle
from copy import copy as shallow
from copy import deepcopy

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from core import PHASES, HopParams, InfeasibleHop, InvalidParameter, plan_hop, preset
from core.plan.params import MIN_FLIGHT
from core.plan.planner import HopPlan
from core.plan.support import derive_vertical, flight_time_for_bottom, speed_ratio, zmp_for_x0

#: A forward-hopping design (the default preset hops in place): the numbers in the messages below refer to it.
BASE = HopParams(z0=0.40, z_d=0.365, v_m=0.05, x0=0.005, swing_height=0.02)

SUPPORT, FLIGHT, LANDING, STARTUP, REST = (PHASES.index(n) for n in ("support", "flight", "landing", "startup", "rest"))


def _is_dynamics_segment(plan: HopPlan, i: int) -> bool:
    seg = plan.trajectory.segments[i]
    return seg.phase in (SUPPORT, FLIGHT) or (seg.phase == LANDING and seg.coeffs[1, 8] != 0.0)


def _integrate_segment(plan: HopPlan, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Integrate (3)/(4) (support) or the ballistic flight with scipy from the segment's start state."""
    traj = plan.trajectory
    seg = traj.segments[i]
    omega, g = traj.omega, plan.params.g
    pos0, vel0, _ = traj.evaluate_segment(i, np.array([0.0]))
    duration = seg.t_end - seg.t_start
    if seg.phase == FLIGHT:

        def rhs(_t: float, y: np.ndarray) -> np.ndarray:
            return np.array([y[2], y[3], 0.0, -g])
    else:
        X = plan.hops[seg.hop - 1].X_zmp

        def rhs(_t: float, y: np.ndarray) -> np.ndarray:
            return np.array([y[2], y[3], omega**2 * (y[0] - X), omega**2 * y[1] - g])

    taus = np.linspace(0.0, duration, 25)
    y0 = np.array([pos0[0, 0], pos0[0, 1], vel0[0, 0], vel0[0, 1]])
    sol = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", t_eval=taus, rtol=1e-13, atol=1e-15)
    assert sol.success
    pos, vel, _ = traj.evaluate_segment(i, taus)
    analytic = np.column_stack([pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1]])
    return sol.y.T, analytic


@pytest.mark.parametrize("params", [BASE, preset("default"), preset("non-resonant")])
def test_every_dynamic_segment_matches_scipy_integration(params: HopParams) -> None:
    plan = plan_hop(params.replace(hops=4, t_mx=0.45))
    checked = 0
    for i in range(len(plan.trajectory.segments)):
        if not _is_dynamics_segment(plan, i):
            continue
        numeric, analytic = _integrate_segment(plan, i)
        scale = np.maximum(np.max(np.abs(numeric), axis=0), 1e-3)  # [m], [m/s]: x is 0 when hopping in place
        rel = np.max(np.abs(numeric - analytic), axis=0) / scale
        assert np.all(rel <= 1e-9), (i, rel)
        checked += 1
    assert checked == 4 + 3 * 4 + 1  # 4 supports, 4 flights of 3 segments (pick-up, follow, set-down), the landing


def _boundary_jumps(plan: HopPlan) -> list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]:
    traj = plan.trajectory
    jumps = []
    for i in range(len(traj.segments) - 1):
        a, b = traj.segments[i], traj.segments[i + 1]
        pa, va, aa = traj.evaluate_segment(i, np.array([a.t_end - a.t_start]))
        pb, vb, ab = traj.evaluate_segment(i + 1, np.array([0.0]))
        jumps.append((a.phase, b.phase, np.abs(pa - pb)[0], np.abs(va - vb)[0], np.abs(aa - ab)[0]))
    return jumps


@pytest.mark.parametrize("t_mx", [0.5, 0.4, 0.62])
def test_com_and_feet_are_c1_at_every_boundary_and_c2_where_no_impact(t_mx: float) -> None:
    plan = plan_hop(BASE.replace(hops=3, t_mx=t_mx, zmp_margin=0.0))
    for before, after, dp, dv, da in _boundary_jumps(plan):
        assert np.all(dp < 1e-12), (before, after, dp)
        assert np.all(dv < 1e-10), (before, after, dv)
        impact = FLIGHT in (before, after)
        if not impact:  # rest ↔ start-up ↔ support and landing ↔ rest are C²
            assert np.all(da < 1e-8), (before, after, da)


def test_zmp_is_constant_in_each_support_phase_and_equals_eq_18() -> None:
    params = BASE.replace(hops=4, t_mx=0.45)
    plan = plan_hop(params)
    s = plan.sample(1000.0)
    d = plan.derived
    for h in plan.hops:
        inside = (s.t > h.t_start + 1e-6) & (s.t < h.t_end - 1e-6)
        zmp = s.zmp_x[inside]
        assert zmp.size > 50
        np.testing.assert_allclose(zmp, h.X_zmp, atol=1e-12)
        eq18 = zmp_for_x0(h.x0, h.v_m, d.omega, d.T_s, params.t_mx * d.T_s)
        assert h.X_zmp_in_sole == pytest.approx(eq18, abs=1e-15)
    assert np.all(np.isnan(s.zmp_x[s.phase == FLIGHT]))
    assert not np.any(np.isnan(s.zmp_x[s.phase != FLIGHT]))


@settings(max_examples=40, deadline=None)
@given(
    v_m=st.floats(-0.1, 0.1),
    t_mx=st.floats(0.35, 0.65),
    delta_1=st.floats(0.9, 1.3),
    back=st.floats(-0.1, -0.04),
    front=st.floats(0.04, 0.12),
)
@example(v_m=0.08, t_mx=0.5, delta_1=1.1205, back=-0.085, front=0.085)  # the paper's, x0 unset
@example(v_m=0.09375, t_mx=0.625, delta_1=0.90234375, back=-0.0625, front=0.046875)  # x0 = 0 left the sole
def test_a_derived_x0_puts_hop_1_s_zmp_at_the_sole_centre_as_every_later_hop_s(
    v_m: float, t_mx: float, delta_1: float, back: float, front: float
) -> None:
    """x0 unset: hop 1 is planned like the hops after it (its ZMP, eq. 18, at the sole's centre); set, as given."""
    params = HopParams(z0=0.36, z_d=0.32, v_m=v_m, t_mx=t_mx, delta_1=delta_1, hops=2, sole_x=(back, front), x0=None)
    try:
        plan = plan_hop(params)
    except InfeasibleHop:
        return
    centre = 0.5 * (back + front)
    d = plan.derived
    assert [h.X_zmp_in_sole for h in plan.hops[:2]] == pytest.approx([centre, centre], abs=1e-12)
    assert zmp_for_x0(d.x0, v_m, d.omega, d.T_s, t_mx * d.T_s) == pytest.approx(centre, abs=1e-12)  # eq. (18)
    if t_mx == 0.5:
        assert d.x0 == pytest.approx(centre - 0.5 * v_m * d.T_s, abs=1e-12)  # the paper's cyclic x0 = −x_d
    x0 = round(d.x0, 3)  # given, near the derived one (hop 1's ZMP within 1 mm of the centre: on the sole)
    given = plan_hop(params.replace(x0=x0))
    assert given.derived.x0 == x0
    assert given.hops[0].X_zmp_in_sole == pytest.approx(zmp_for_x0(x0, v_m, d.omega, d.T_s, t_mx * d.T_s), abs=1e-12)


def test_hop1_uses_the_papers_eqs_15_16_18() -> None:
    params = preset("non-resonant")
    plan = plan_hop(params)
    d = plan.derived
    assert d.x0 == params.x0 == 0.005  # given (the paper's)
    tm = params.t_mx * d.T_s
    X = (d.x0 * math.sinh(d.omega * (d.T_s - tm)) + (params.v_m * d.T_s + d.x0) * math.sinh(d.omega * tm)) / (
        math.sinh(d.omega * (d.T_s - tm)) + math.sinh(d.omega * tm)
    )
    xdot0 = d.omega * (X - d.x0) / math.tanh(d.omega * tm)  # eq. (15)
    assert plan.hops[0].X_zmp_in_sole == pytest.approx(X, rel=1e-14)
    assert plan.hops[0].xdot0 == pytest.approx(xdot0, rel=1e-12)
    # eq. (10), minus sign, and eq. (8)
    zdot0 = -math.sqrt((params.z0 - params.z_d) * (d.omega**2 * params.z0 - 2 * params.g + d.omega**2 * params.z_d))
    assert d.zdot0 == pytest.approx(zdot0, rel=1e-14)
    assert d.T_s == pytest.approx(2 / d.omega * math.atanh(zdot0 * d.omega / (params.g - d.omega**2 * params.z0)))
    assert d.omega == pytest.approx(2 * math.pi * params.delta_1)


def test_cyclic_hops_reproduce_the_papers_x0_equals_minus_x_d() -> None:
    params = BASE.replace(hops=4, sole_x=(-0.08, 0.08))
    plan = plan_hop(params)
    for h in plan.hops[1:-1]:
        x_d = h.x0 + h.v_m * plan.derived.T_s
        assert h.x0 == pytest.approx(-x_d, abs=1e-14)
        assert h.v_m == pytest.approx(params.v_m, rel=1e-12)


def test_speed_changes_by_the_closed_form_ratio_when_t_mx_is_not_half() -> None:
    params = BASE.replace(hops=3, t_mx=0.45)
    plan = plan_hop(params)
    d = plan.derived
    tm = params.t_mx * d.T_s
    ratio = math.cosh(d.omega * (d.T_s - tm)) / math.cosh(d.omega * tm)
    for a, b in zip(plan.hops, plan.hops[1:], strict=False):
        assert b.xdot0 == pytest.approx(a.xdot_liftoff, rel=1e-13)
        assert b.xdot0 == pytest.approx(a.xdot0 * ratio, rel=1e-12)
    assert any("forward speed changes" in w for w in plan.warnings)


def test_flight_is_ballistic_with_zero_force_and_returns_to_z0() -> None:
    params = BASE
    plan = plan_hop(params)
    s = plan.sample(2000.0)
    flight = s.phase == FLIGHT
    assert flight.any()
    np.testing.assert_allclose(s.grf_z[flight], 0.0, atol=1e-9)
    np.testing.assert_allclose(s.grf_x[flight], 0.0, atol=1e-9)
    assert plan.derived.T_f == pytest.approx(2 * abs(plan.derived.zdot0) / params.g, rel=1e-14)
    for ph in plan.phases:
        if ph.kind == "flight":
            z_end = plan.at(np.array([ph.t_end - 1e-12])).com_z[0]
            assert z_end == pytest.approx(params.z0, abs=1e-9)


def test_feet_are_fixed_in_contact_and_swing_with_clearance_and_zero_end_velocity() -> None:
    params = BASE.replace(swing_height=0.03)
    plan = plan_hop(params)
    s = plan.sample(1000.0)
    contact = s.in_contact
    np.testing.assert_allclose(s.foot_z[contact], 0.0, atol=1e-15)
    np.testing.assert_allclose(s.foot_vx[contact], 0.0, atol=1e-15)
    for ph in plan.phases:
        if ph.kind != "flight":
            continue
        at = plan.at(np.array([ph.t_start, 0.5 * (ph.t_start + ph.t_end), ph.t_end - 1e-12]))
        assert at.foot_z[1] == pytest.approx(0.03, rel=1e-12)
        np.testing.assert_allclose(at.foot_vx[[0, 2]], 0.0, atol=1e-8)
        np.testing.assert_allclose(at.foot_vz[[0, 2]], 0.0, atol=1e-8)
    # the foothold moves forward hop by hop, and the motion ends and starts at rest
    feet = [h.foot_x for h in plan.hops]
    assert all(b > a for a, b in itertools.pairwise(feet))
    for i in (0, -1):
        assert s.com_vx[i] == 0.0 and s.com_vz[i] == 0.0


def test_grf_is_mass_times_acceleration_plus_gravity() -> None:
    params = BASE.replace(mass=17.0)
    s = plan_hop(params).sample(500.0)
    np.testing.assert_allclose(s.grf_z, 17.0 * (s.com_az + params.g), rtol=1e-14)
    np.testing.assert_allclose(s.grf_x, 17.0 * s.com_ax, rtol=1e-14)


def test_sample_grid_is_uniform_and_arrays_are_read_only() -> None:
    plan = plan_hop(BASE)
    s = plan.sample(250.0)
    np.testing.assert_allclose(np.diff(s.t), 1 / 250.0, rtol=1e-9)
    assert s.t[0] == 0.0 and s.t[-1] <= plan.duration + 1e-12 and plan.duration - s.t[-1] < 1 / 250.0
    with pytest.raises(ValueError):
        s.com_x[0] = 1.0
    with pytest.raises(InvalidParameter, match=r"rate = -5 Hz must be a positive number"):
        plan.sample(-5)


def test_a_plan_samples_each_rate_once_and_a_changed_plan_afresh() -> None:
    plan = plan_hop(BASE)
    assert plan.sample(200.0) is plan.sample(200.0)  # the pipeline's stages share one sampling
    plan.sample(1.0)
    with pytest.raises(InvalidParameter, match=r"rate = True Hz must be a positive number"):
        plan.sample(True)  # not the 1.0 Hz samples, though True == 1.0
    copy = dataclasses.replace(plan)  # a new plan (with_L_y makes them so) samples afresh
    assert copy == plan and copy.sample(200.0) is not plan.sample(200.0)
    np.testing.assert_array_equal(copy.sample(200.0).com_z, plan.sample(200.0).com_z)
    for other in (pickle.loads(pickle.dumps(plan)), deepcopy(plan), shallow(plan)):  # no kept samples travel along
        assert other.sample(200.0) is not plan.sample(200.0)
        assert not other.sample(200.0).com_z.flags.writeable
        np.testing.assert_array_equal(other.sample(200.0).com_z, plan.sample(200.0).com_z)


# --- the three coupled parameters -----------------------------------------------------------


@pytest.mark.parametrize(
    ("z0", "z_d", "delta_1"), [(0.40, 0.365, 0.845), (0.36, 0.30, 1.056), (0.42, 0.33, 1.1205), (0.5, 0.45, 0.9)]
)
def test_each_derived_parameter_round_trips(z0: float, z_d: float, delta_1: float) -> None:
    g = 9.81
    base = derive_vertical(z0, z_d, delta_1, 0.0, g, "T_f")
    from_zd = derive_vertical(z0, 0.0, delta_1, base.T_f, g, "z_d")
    from_delta = derive_vertical(z0, z_d, 0.0, base.T_f, g, "delta_1")
    assert from_zd.z_d == pytest.approx(z_d, rel=1e-12)
    assert from_delta.delta_1 == pytest.approx(delta_1, rel=1e-12)
    for other in (from_zd, from_delta):
        assert other.T_s == pytest.approx(base.T_s, rel=1e-10)
        assert other.zdot0 == pytest.approx(base.zdot0, rel=1e-12)


def test_the_derived_value_is_reported_and_the_given_one_ignored() -> None:
    params = BASE.replace(derive="z_d", T_f=0.05, z_d=0.0)
    plan = plan_hop(params)
    assert plan.derived.T_f == pytest.approx(0.05, rel=1e-12)
    assert plan.derived.note == f"z_d = {plan.derived.z_d:.4f} m is derived; the design's z_d = 0.0000 m is not used"


# --- errors -----------------------------------------------------------------------------------


def test_the_default_preset_is_a_forward_hop_with_a_visible_flight() -> None:
    plan = plan_hop(preset("default"))
    assert plan.params.delta_1 == 1.0396 and plan.params.v_m >= 0.05 and plan.warnings == ()
    assert plan.derived.T_f >= 0.12 and plan.derived.T_f == pytest.approx(0.1216, abs=1e-4)
    s = plan.sample(500.0)
    assert s.com_x[-1] > 0.05  # it moves forward
    assert sum(ph.kind == "flight" for ph in plan.phases) == 3


def test_paper_preset_is_refused_with_the_exact_reason_and_the_feasible_values() -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(preset("paper"))
    assert str(info.value) == (
        "z_d = 0.300 m is below g/ω² = 0.348 m at δ₁ = 0.845 Hz: the CoM has no bottom; "
        "raise z_d above 0.349 m or δ₁ above 0.911 Hz"  # bounds rounded up: any value past them works
    )


def test_the_suggested_feasible_values_are_feasible() -> None:
    plan_hop(preset("paper").replace(delta_1=0.911))
    plan_hop(preset("paper").replace(z_d=0.349))


def test_a_bottom_just_above_g_over_omega2_plans_without_a_math_error() -> None:
    z_star = 9.81 / (2 * math.pi * 0.845) ** 2
    for gap in (1e-12, 1e-9, 1e-6):
        vd = derive_vertical(0.40, z_star * (1 + gap), 0.845, 0.0, 9.81, "T_f")
        assert math.isfinite(vd.T_s) and vd.T_s > 0
        # eq. (8) as printed, where it is well-conditioned
    vd = derive_vertical(0.40, 0.365, 0.845, 0.0, 9.81, "T_f")
    assert vd.T_s == pytest.approx(
        2 / vd.omega * math.atanh(vd.zdot0 * vd.omega / (9.81 - vd.omega**2 * 0.40)), rel=1e-12
    )


def test_plan_times_outside_the_motion_are_refused() -> None:
    plan = plan_hop(BASE)
    with pytest.raises(InvalidParameter, match=r"^t = -1.0000 s lies outside the plan \[0, 5.1755\] s$"):
        plan.at(-1.0)
    with pytest.raises(InvalidParameter, match=r"lies outside the plan"):
        plan.at(np.array([0.0, plan.duration + 1.0]))
    assert plan.at(plan.duration).com_vx[0] == 0.0


def test_numpy_numbers_are_accepted() -> None:
    params = HopParams(hops=np.int64(2), z0=np.float64(0.4))  # type: ignore[arg-type]
    assert params.hops == 2 and isinstance(params.hops, int) and params.z0 == 0.4


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"z_d": 0.42},
            "z_d = 0.420 m is not below z0 = 0.400 m: the CoM has no downward stroke; lower z_d below 0.400 m or "
            "raise z0 above 0.420 m",
        ),
        (
            {"derive": "z_d", "T_f": 0.5},
            "T_f = 0.500 s needs a lift-off speed 2.453 m/s that z0 = 0.400 m cannot give at δ₁ = 0.845 Hz: "
            "derived z_d has no real solution; T_f must stay below 0.056 s, or raise z0 above 0.810 m or δ₁ above "
            "1.415 Hz",
        ),
        (
            {"derive": "delta_1", "T_f": 0.01},
            "T_f = 0.010 s is too short for z0 = 0.400 m and z_d = 0.365 m: the derived δ₁ = 0.807 Hz puts "
            "g/ω² = 0.381 m above z_d (the CoM has no bottom); T_f must exceed 0.037 s",
        ),
        (
            {"x0": 0.2},
            "X_zmp = 0.217 m of hop 1 lies outside the support polygon [-0.085, 0.085] m by 0.132 m; "
            "x0 must lie in [-0.093, 0.068] m at v_m = 0.050 m/s for the whole plan (hop 1's ZMP alone allows "
            "[-0.101, 0.068] m), or unset it (x0=none) to derive -0.0168 m (hop 1's ZMP at the sole's centre)",
            # rounded inwards: both ends plan (the start-up's ZMP refuses -0.101 m); unset, it plans (below)
        ),
        (
            {"t_startup": 0.1},
            "the feet leave the ground in the start-up at t = 0.521 s (z'' = -20.11 m/s² ≤ −g) with t_startup = "
            "0.100 s; unset t_startup (t_startup=none, derived from the design) avoids it",
        ),
    ],
)
def test_infeasible_designs_name_the_broken_condition(changes: dict[str, float], message: str) -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(BASE.replace(**changes))
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"t_mx": 1.0}, "t_mx = 1.000 must lie strictly between 0 and 1 (a fraction of T_s)"),
        ({"z0": -0.1}, "z0 = -0.100 m must be positive"),
        ({"delta_1": 0.0}, "delta_1 = 0.000 Hz must be positive"),
        ({"hops": 0}, "hops = 0 must lie between 1 and 100"),
        ({"hops": 100000}, "hops = 100000 must lie between 1 and 100"),
        ({"hops": 2.5}, "hops must be a whole number, got 2.5"),
        ({"z_d": float("nan")}, "z_d = nan is not finite"),
        ({"v_m": "fast"}, "v_m must be a number, got 'fast'"),
        ({"derive": "x0"}, "derive = 'x0' is not one of T_f, z_d, delta_1"),
        ({"sole_x": (0.1, -0.1)}, "sole_x = (0.100, -0.100) m: the back edge must lie behind the front"),
        ({"t_startup": 0.0}, "t_startup = 0.000 s must be positive"),
        ({"L_y": ((0.0, 0.0), (0.0, 1.0))}, "L_y knot times must increase strictly, got [0.0, 0.0]"),
        (
            {"L_y": ((0.0, 0.0),)},
            "L_y knots are given while L_y_mode = 'upright' designs L_y itself; set L_y_mode=given to use them",
        ),
        ({"L_y_mode": "free"}, "L_y_mode = 'free' is not one of upright, given (for the paper's L_y = 0, give L_y=0)"),
        ({"L_y": [[0, 1], [0.5]]}, "L_y must be a list of [time [s], L_y [kg·m²/s]] pairs, got [[0, 1], [0.5]]"),
        ({"sole_x": 0.1}, "sole_x must be (back, front) [m], got 0.1"),
        ({"delta_1": 1e-300}, "delta_1 = 1e-300 Hz lies outside [0.01, 100] Hz"),
        ({"z0": 1e308}, "z0 = 1e+308 m lies outside [0, 10] m"),
        ({"x0": -20.0}, "x0 = -20 m lies outside [-10, 10] m"),
        ({"sole_x": (-2.0, 0.1)}, "sole_x = (-2, 0.1) m lies outside [-1, 1] m"),
    ],
)
def test_invalid_parameters_are_refused_by_name(changes: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidParameter) as info:
        HopParams().replace(**changes)
    assert str(info.value) == message


def test_the_derived_parameter_may_hold_any_value() -> None:
    HopParams(derive="T_f", T_f=-1.0)
    HopParams(derive="delta_1", delta_1=0.0)


def test_parameter_files_and_assignments() -> None:
    params = HopParams.from_dict({"z0": 0.41, "hops": 2, "sole_x": [-0.06, 0.09]})
    assert params.z0 == 0.41 and params.hops == 2 and params.sole_x == (-0.06, 0.09)
    assert HopParams.from_dict(params.to_dict()) == params
    assert HopParams.parse_assignment("delta_1=0.9") == ("delta_1", 0.9)
    assert HopParams.parse_assignment("hops = 4") == ("hops", 4)
    with pytest.raises(InvalidParameter, match=r"^unknown parameter speed; valid keys: z0, z_d, v_m"):
        HopParams.parse_assignment("speed=3")
    with pytest.raises(InvalidParameter, match=r"^expected KEY=VALUE, got 'z0'$"):
        HopParams.parse_assignment("z0")
    with pytest.raises(InvalidParameter, match=r"^z0 must be a decimal number such as 0.4 or 1e-3, got 'high'$"):
        HopParams.parse_assignment("z0=high")


# --- the property over wide parameter ranges ----------------------------------------------------

CONDITIONS = (
    "is below g/ω²",
    "is not below z0",
    "is not above g/ω²",
    "has no real solution",
    "is too short",
    "lies outside the support polygon",
    "the ZMP leaves the support polygon",
    "the feet leave the ground",
    "no start-up reaches the bottom of hop 1 with the feet loaded",
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    z0=st.floats(0.2, 0.8),
    z_d=st.floats(0.1, 0.8),
    v_m=st.floats(-0.3, 0.3),
    t_mx=st.floats(0.05, 0.95),
    T_f=st.floats(0.01, 0.4),
    delta_1=st.floats(0.3, 3.0),
    hops=st.integers(1, 6),
    derive=st.sampled_from(["T_f", "z_d", "delta_1"]),
    x0=st.floats(-0.1, 0.1),
)
def test_property_every_design_plans_cleanly_or_names_its_condition(
    z0: float, z_d: float, v_m: float, t_mx: float, T_f: float, delta_1: float, hops: int, derive: str, x0: float
) -> None:
    params = HopParams(z0=z0, z_d=z_d, v_m=v_m, t_mx=t_mx, T_f=T_f, delta_1=delta_1, hops=hops, derive=derive, x0=x0)  # type: ignore[arg-type]
    try:
        plan = plan_hop(params)
    except InfeasibleHop as error:
        assert any(c in str(error) for c in CONDITIONS), str(error)
        return
    d = plan.derived
    assert d.z_star < d.z_d < params.z0 and d.zdot0 < 0 and d.T_s > 0 and d.T_f > 0
    s = plan.sample(200.0)
    for name in ("com_x", "com_z", "com_vx", "com_vz", "com_ax", "com_az", "foot_x", "foot_z", "grf_x", "grf_z"):
        assert np.all(np.isfinite(getattr(s, name))), name
    flight = s.phase == FLIGHT
    assert np.all(np.isnan(s.zmp_x[flight])) and np.all(np.isfinite(s.zmp_x[~flight]))
    back, front = params.sole_x
    rel = s.zmp_x[~flight] - s.foot_x[~flight]
    assert np.all(rel >= back - 1e-6) and np.all(rel <= front + 1e-6)
    assert np.all(s.grf_z[~flight] > 0.0)
    for _, _, dp, dv, _ in _boundary_jumps(plan):
        assert np.all(dp < 1e-9 * max(1.0, abs(s.com_x).max())) and np.all(dv < 1e-7 * max(1.0, abs(s.com_vx).max()))
    z = plan.at(np.array([h.t_start + 1e-9 for h in plan.hops[1:]])).com_z
    np.testing.assert_allclose(z, params.z0, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(
    delta_1=st.floats(0.6, 2.0),
    z0=st.floats(0.3, 0.7),
    frac=st.floats(0.02, 0.98),
    v_m=st.floats(-0.15, 0.15),
    t_mx=st.floats(0.3, 0.7),
    hops=st.integers(1, 8),
    derive=st.sampled_from(["T_f", "z_d", "delta_1"]),
)
@example(delta_1=1.0, z0=0.5, frac=0.03125, v_m=0.03125, t_mx=0.453125, hops=7, derive="T_f")  # ×2.18 per hop
@example(delta_1=0.6953125, z0=0.53125, frac=0.96875, v_m=0.0, t_mx=0.5, hops=1, derive="z_d")  # T_f = 3.8 ms
def test_property_designs_near_resonance_plan_and_round_trip(
    delta_1: float, z0: float, frac: float, v_m: float, t_mx: float, hops: int, derive: str
) -> None:
    """Designs built to satisfy eq. (10): they plan, and the derived parameter reproduces the third one."""
    g = 9.81
    z_star = g / (2 * math.pi * delta_1) ** 2
    if z0 <= z_star * 1.02:
        z0 = z_star * 1.02 + 0.05
    z_d = z_star + frac * (z0 - z_star)
    base = derive_vertical(z0, z_d, delta_1, 0.0, g, "T_f")
    values = dict(z0=z0, z_d=z_d, delta_1=delta_1, T_f=base.T_f, v_m=v_m, t_mx=t_mx, hops=hops, derive=derive)
    if derive != "T_f" and base.T_f < MIN_FLIGHT:  # z_d this close to z0: a flight too short to be given
        with pytest.raises(InvalidParameter, match=rf"^T_f = {base.T_f:.4g} s is shorter than the shortest flight"):
            HopParams(**values, x0=0.0, sole_x=(-0.5, 0.5))  # type: ignore[arg-type]
        return
    params = HopParams(**values, x0=0.0, sole_x=(-0.5, 0.5))  # type: ignore[arg-type]
    # The forward speed changes by this ratio per hop (t_mx ≠ ½); over the hops it compounds, so a t_mx close
    # to ½ is not enough for a gentle design when ωT_s is large (z_d near g/ω²): at δ₁ = 1 Hz, z₀ = 0.5 m,
    # z_d 3 % above g/ω², t_mx = 0.453 the ratio is ×2.18 and seven hops take 0.03 m/s to 19 m/s.
    ratio = speed_ratio(base.omega, base.T_s, t_mx * base.T_s)
    growth = max(ratio, 1.0 / ratio) ** hops
    try:
        plan = plan_hop(params)
    except InfeasibleHop as error:  # fast designs may put a ZMP off the sole; the derived ramps keep the feet loaded
        assert "support polygon" in str(error), str(error)
        if "lies outside the support polygon" in str(error):  # a hop's or the landing's ZMP: the speed growth
            assert f"(×{ratio:.3f} per hop at t_mx = {t_mx:.3f})" in str(error), str(error)
        gentle = delta_1 <= 1.2 and abs(v_m) <= 0.05 and growth <= 2.0
        assert not gentle, str(error)
        return
    s_ramps = plan.sample(500.0)
    ramps = (s_ramps.phase == PHASES.index("startup")) | (s_ramps.phase == PHASES.index("landing"))
    top = params.z0 + plan.derived.apex  # the hops' highest point
    assert np.all(s_ramps.com_z[ramps] <= max(params.z0, top) + 1e-9)  # never above the hops' highest point
    assert np.all(s_ramps.com_z[ramps] >= plan.derived.z_d - 1e-9)  # nor below their lowest
    assert np.all(s_ramps.grf_z[ramps] > 0.0)  # the feet stay loaded
    assert plan.derived.z_d == pytest.approx(z_d, rel=1e-9)
    assert plan.derived.delta_1 == pytest.approx(delta_1, rel=1e-9)
    assert plan.derived.T_f == pytest.approx(base.T_f, rel=1e-9)
    s = plan.sample(100.0)
    assert np.all(np.isfinite(s.com_x)) and np.all(np.isfinite(s.com_z))
    assert len(plan.hops) == hops + 1 and sum(ph.kind == "flight" for ph in plan.phases) == hops
    d = plan.derived
    for h in plan.hops:  # every support phase's ZMP is constant and is eq. (18) of its own x0, v_m
        assert h.X_zmp_in_sole == pytest.approx(zmp_for_x0(h.x0, h.v_m, d.omega, d.T_s, t_mx * d.T_s), abs=1e-12)
        inside = (s.t > h.t_start + 1e-6) & (s.t < h.t_end - 1e-6)
        np.testing.assert_allclose(s.zmp_x[inside], h.X_zmp, atol=1e-9)
    for i in range(len(plan.trajectory.segments)):  # and every dynamic segment integrates to the closed form
        if _is_dynamics_segment(plan, i):
            numeric, analytic = _integrate_segment(plan, i)
            scale = np.maximum(np.max(np.abs(numeric), axis=0), 1e-3)
            assert np.all(np.max(np.abs(numeric - analytic), axis=0) / scale <= 1e-8)


@pytest.mark.parametrize(
    "changes",
    [{"t_startup": 0.1, "v_m": 0.2}, {"t_startup": 0.1}, {"t_landing": 0.1}, {"t_startup": 0.05, "v_m": 0.2}],
)
def test_every_start_up_or_landing_advice_plans_when_applied(changes: dict[str, float]) -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(BASE.replace(**changes))
    advice = str(info.value).rsplit("; ", 1)[1]
    if advice.startswith("unset "):
        key = advice.split()[1]
        fixed = BASE.replace(**{**changes, key: None})
    else:
        key, value = advice.split(" avoids it")[0].split(" (")[0].split(" = ")
        fixed = BASE.replace(**{**changes, key: float(value.split()[0])})
    plan_hop(fixed)  # the advice, applied, plans


def test_the_derived_start_up_and_landing_never_rise_above_z0() -> None:
    plan = plan_hop(BASE.replace(z0=0.42, z_d=0.40))  # once a 13 mm overshoot with the old 1 s start-up
    s = plan.sample(1000.0)
    ramps = (s.phase == PHASES.index("startup")) | (s.phase == PHASES.index("landing"))
    assert s.com_z[ramps].max() <= 0.42 + 1e-12 and plan.warnings == ()
    assert plan.derived.t_startup == pytest.approx(
        0.9 * math.sqrt(20 * 0.02 / ((2 * math.pi * 0.845) ** 2 * 0.40 - 9.81))
    )


def test_a_given_start_up_beyond_the_quintics_reach_descends_and_brakes() -> None:
    """A 2 s start-up, whose quintic would lift the CoM above the hops, is a descent and a brake instead."""
    plan = plan_hop(BASE.replace(z0=0.42, z_d=0.40, t_startup=2.0))
    assert plan.derived.t_startup == 2.0
    s = plan.sample(1000.0)
    ramp = s.phase == STARTUP
    assert s.com_z[ramp].max() <= 0.42 + 1e-12 and s.com_z[ramp].min() >= 0.40 - 1e-12
    assert np.all(np.diff(s.com_z[ramp]) <= 1e-12)  # it only descends
    assert sum(seg.phase == STARTUP for seg in plan.trajectory.segments) == 2  # the descent and the brake
    assert sum(ph.kind == "startup" for ph in plan.phases) == 1  # one row of the phase table


def test_no_speed_ratio_warning_when_hopping_in_place() -> None:
    plan = plan_hop(preset("default").replace(t_mx=0.9, v_m=0.0))
    assert plan.warnings == ()
    moving = plan_hop(BASE.replace(t_mx=0.45))
    assert any("forward speed changes by ×" in w and "nan" not in w for w in moving.warnings)


def test_designated_angular_momentum_is_zero_at_rest_and_constant_in_flight() -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(BASE.replace(L_y=((0.0, 0.5),), L_y_mode="given"))
    assert str(info.value) == (
        "L_y = 0.5 kg·m²/s at t = 0.000 s, while the robot stands still: the designated angular momentum must be 0 at rest"
    )
    flight = next(p for p in plan_hop(BASE).phases if p.kind == "flight")
    ramp = ((flight.t_start - 0.1, 0.0), (flight.t_end + 0.1, 0.1))
    with pytest.raises(InfeasibleHop, match=r"^L_y changes at 0.39\d N·m at t = .* in flight 1: nothing applies"):
        plan_hop(BASE.replace(L_y=ramp, L_y_mode="given"))
    # a profile that is constant over the flights and 0 at rest plans
    support = next(p for p in plan_hop(BASE).phases if p.kind == "support")
    plan = plan_hop(
        BASE.replace(
            L_y=((support.t_start, 0.0), (support.t_start + 0.1, 0.01), (support.t_end - 0.1, 0.0)), L_y_mode="given"
        )
    )
    s = plan.sample(1000.0)
    assert s.L_y.max() == pytest.approx(0.01, abs=1e-12) and np.all(s.L_y_dot[s.phase == FLIGHT] == 0.0)


def test_a_rate_with_too_many_samples_is_refused() -> None:
    plan = plan_hop(BASE)
    with pytest.raises(InvalidParameter, match=r"^rate = 1e\+09 Hz gives more than 2000000 samples over the"):
        plan.sample(1e9)


@settings(max_examples=40, deadline=None)
@given(
    delta_1=st.floats(15.0, 100.0),
    z_d=st.sampled_from([0.001, 0.01, 0.3, 0.36]),
    derived_delta=st.booleans(),
    T_f=st.floats(1.0, 10.0),
)
@example(delta_1=50.0, z_d=0.36, derived_delta=False, T_f=1.0)  # cosh of a 12 s flight overflowed: "math range error"
@example(delta_1=25.0, z_d=0.01, derived_delta=False, T_f=1.0)  # exp(ω·τ) of a long start-up: "nan m" in the message
@example(delta_1=1.0, z_d=0.36, derived_delta=True, T_f=10.0)
def test_violent_designs_are_refused_with_finite_numbers(
    delta_1: float, z_d: float, derived_delta: bool, T_f: float
) -> None:
    """High δ₁ and long flights (lift-off at tens of m/s) plan or are refused for a stated reason with finite
    numbers: polynomial segments never evaluate a hyperbolic term, which overflows there (0·∞ is NaN)."""
    params = (
        HopParams(delta_1=delta_1, z_d=z_d, derive="delta_1", T_f=T_f)
        if derived_delta
        else HopParams(delta_1=delta_1, z_d=z_d)
    )
    try:
        plan = plan_hop(params)
    except (InfeasibleHop, InvalidParameter) as error:
        assert "nan" not in str(error).lower() and "inf" not in str(error).replace("infeasible", "").lower()
        return
    s = plan.sample(100.0)
    assert np.all(np.isfinite(s.com_z)) and np.all(np.isfinite(s.foot_z))


def _template(message: str) -> str:
    """The message without its numbers: which refusal it is."""
    import re

    return re.sub(r"[-+]?\d+\.\d+", "#", message)


def _advised(message: str) -> list[tuple[str, float, bool]]:
    """The (name, bound, above) of each "raise NAME above B", "NAME above B", "T_f must exceed / stay below B"."""
    import re

    out = []
    for name, bound in re.findall(r"(z_d|z0|δ₁) above (\d+\.\d+)", message):
        out.append(({"δ₁": "delta_1"}.get(name, name), float(bound), True))
    for verb, bound in re.findall(r"T_f must (exceed|stay below) (\d+\.\d+)", message):
        out.append(("T_f", float(bound), verb == "exceed"))
    return out


@settings(max_examples=300, deadline=None)
@given(
    z0=st.floats(0.1, 0.8),
    z_d=st.floats(0.05, 0.8),
    delta_1=st.floats(0.3, 2.0),
    T_f=st.floats(0.01, 2.0),
    derive=st.sampled_from(["T_f", "z_d", "delta_1"]),
)
@example(z0=0.36, z_d=0.30, delta_1=0.845, T_f=0.15, derive="T_f")  # the paper: z_d above 0.349, δ₁ above 0.911
def test_each_bound_the_vertical_design_advises_clears_its_refusal_when_just_passed(
    z0: float, z_d: float, delta_1: float, T_f: float, derive: str
) -> None:
    """Set to a hair past the printed bound (1e-4 of its unit), the advised value leaves the refusal behind:
    the bounds are rounded in the advice's direction (0.34801 m is "above 0.349 m", not "above 0.348 m")."""
    values = {"z0": z0, "z_d": z_d, "delta_1": delta_1, "T_f": T_f}
    try:
        derive_vertical(z0, z_d, delta_1, T_f, 9.81, derive)
        return
    except InfeasibleHop as error:
        message = str(error)
    advice = _advised(message)
    for name, bound, above in advice:
        if name == derive:
            continue
        changed = {**values, name: bound + (1e-4 if above else -1e-4)}
        try:
            derive_vertical(changed["z0"], changed["z_d"], changed["delta_1"], changed["T_f"], 9.81, derive)
        except InfeasibleHop as again:  # another refusal, or the same one with other numbers: not the advice's fault
            assert _template(str(again)) != _template(message), (name, bound, message, str(again))


def test_an_advised_duration_is_one_a_user_can_enter() -> None:
    """Once "set t_startup to 0.092 s", which the command line then refused (below 0.1 s, MIN_TRANSITION)."""
    params = HopParams(
        z0=0.4336, z_d=0.2893, v_m=-0.0351, t_mx=0.372, T_f=0.1434, delta_1=2.8703, hops=4, derive="z_d",
        x0=-0.0256, swing_height=0.0372,
    )  # fmt: skip
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(HopParams.from_dict({"t_startup": 1.22}, base=params))
    assert str(info.value).endswith("either shape allows at most 0.108 s; unset it (t_startup=none) to derive 0.050 s")
    plan_hop(params)  # the advice, applied
    for T in (0.1, 0.104, 0.108):  # no enterable duration up to the shapes' bound plans: none was advised
        with pytest.raises(InfeasibleHop):
            plan_hop(HopParams.from_dict({"t_startup": T}, base=params))


def test_the_advice_search_never_escapes_as_a_refusal_of_a_duration_the_user_never_set() -> None:
    """Its search once tried t_landing = 75.5 s, beyond the parameter's 60 s, and raised InvalidParameter for it."""
    params = HopParams(z0=0.3487, z_d=0.2867, v_m=0.0087, t_mx=0.425, delta_1=0.931, hops=5, x0=-0.0173)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params)
    assert str(info.value).endswith("; v_m = 0.000 m/s (now 0.009 m/s) avoids it")
    plan_hop(params.replace(v_m=0.0))  # the advice, applied


def _advised_x0(message: str) -> tuple[float, float]:
    lo, hi = message.split("x0 must lie in [")[1].split("]")[0].split(", ")
    return float(lo), float(hi)


def test_the_advised_x0_range_is_rounded_inwards_so_that_both_ends_plan() -> None:
    """Rounded to the nearest mm, an end lay outside in about half the cases (X_zmp outside by 0.000 m); then the
    start-up's ZMP refused the lower end of hop 1's range (-0.093 m): the range advised is the whole plan's."""
    params = HopParams(z0=0.3681, z_d=0.342, delta_1=1.0496, v_m=0.0925, t_mx=0.472, x0=-0.0954, hops=4)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params)
    message = str(info.value)
    lo, hi = _advised_x0(message)
    assert (lo, hi) == (-0.072, 0.076) and "(hop 1's ZMP alone allows [-0.093, 0.076] m)" in message
    for x0 in (lo, hi):
        plan_hop(params.replace(x0=x0))  # both ends plan
    with pytest.raises(InfeasibleHop, match="in the start-up"):
        plan_hop(params.replace(x0=-0.093))  # hop 1's end
    for x0 in (lo - 0.001, hi + 0.001):  # a mm beyond each end (the outermost whole mm that plans)
        with pytest.raises(InfeasibleHop):
            plan_hop(params.replace(x0=x0))
    assert message.endswith(", or unset it (x0=none) to derive -0.0086 m (hop 1's ZMP at the sole's centre)")
    derived = plan_hop(params.replace(x0=None))  # that advice, applied, plans, with the x0 it named
    assert derived.derived.x0 == pytest.approx(-0.0086, abs=5e-5)
    assert plan_hop(BASE.replace(x0=None)).derived.x0 == pytest.approx(-0.0168, abs=5e-5)  # the one in the table above


def test_no_derived_x0_is_advised_where_it_does_not_plan() -> None:
    """The derived x0 is offered only after the planner tried it: here the start-up's ZMP refuses it too."""
    params = HopParams(z0=0.41, z_d=0.40, delta_1=2.2865, v_m=-0.1425, t_mx=0.51, hops=1)
    with pytest.raises(InfeasibleHop, match="in the start-up"):
        plan_hop(params.replace(x0=None))
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params.replace(x0=0.3))
    assert str(info.value).endswith("; x0 must lie in [-0.082, 0.087] m at v_m = -0.142 m/s")


def test_a_range_end_that_the_start_up_refuses_is_not_advised() -> None:
    """x0 = −0.173 m, the lower end of hop 1's range once advised alone, clears hop 1's ZMP, and the start-up refuses
    it (found by a reviewing helper); the range advised now ends where the whole plan plans, -0.166 m."""
    params = HopParams(z0=0.36720, z_d=0.29199, delta_1=0.93053, v_m=0.14996, t_mx=0.5, hops=1, t_landing=2.47462)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params.replace(x0=0.2))
    assert _advised_x0(str(info.value)) == (-0.166, -0.004)
    assert "(hop 1's ZMP alone allows [-0.173, -0.004] m)" in str(info.value)
    with pytest.raises(InfeasibleHop, match="in the start-up"):
        plan_hop(params.replace(x0=-0.173))
    for x0 in (-0.166, -0.004, None):
        plan_hop(params.replace(x0=x0))


@pytest.mark.parametrize("derive", ["z_d", "delta_1"])
def test_a_stroke_too_short_advises_no_bound_of_the_derived_parameter(derive: str) -> None:
    """With z_d (δ₁) derived, "lower z_d (δ₁) to at most …" changed a value the planner ignores."""
    stiff = HopParams(z0=0.38, z_d=0.3799, delta_1=3.0)  # a tenth of a millimetre's stroke (README)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(stiff)
    assert "; lower z_d to at most " in str(info.value)
    vd = derive_vertical(stiff.z0, stiff.z_d, stiff.delta_1, stiff.T_f, stiff.g, "T_f")
    given = stiff.replace(derive=derive, T_f=vd.T_f)  # the same motion, one of its heights or δ₁ derived
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(given)
    assert str(info.value).endswith(
        f"; {derive} is derived here (derive={derive}), so no bound of z_d or δ₁ is advised: with derive=T_f this "
        "message gives the z_d or the δ₁ that plans"
    )


def test_a_bottom_below_g_over_omega2_advises_no_z_d_above_z0() -> None:
    """At δ₁ 0.672 Hz g/ω² = 0.550 m lies above z0 = 0.36 m: "raise z_d above 0.550 m" could not be followed."""
    params = preset("paper-model").replace(delta_1=0.6723)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params)
    assert str(info.value) == (
        "z_d = 0.300 m is below g/ω² = 0.550 m at δ₁ = 0.672 Hz: the CoM has no bottom; raise δ₁ above 0.911 Hz"
    )
    plan_hop(params.replace(delta_1=0.912))  # the advice, applied


def test_a_zmp_margin_of_half_the_robot_s_sole_or_more_is_refused_on_that_sole() -> None:
    """Checked by the planner on the robot's sole: the parameters are built on the paper robot's before it."""
    import robot
    from core import design_params

    talos = robot.load("talos")  # sole (-0.09, 0.12) m: half of it 0.105 m, more than the paper robot's 0.085
    assert plan_hop(design_params(talos, "default", assignments=["zmp_margin=0.09"])).params.zmp_margin == 0.09
    with pytest.raises(InvalidParameter) as caught:
        plan_hop(design_params(talos, "default", assignments=["zmp_margin=0.105"]))
    assert str(caught.value) == (
        "zmp_margin = 0.105 m leaves the ZMP no room in the sole: sole_x = (-0.09, 0.12) m is 0.21 m long, and a "
        "margin must stay below half of it, 0.105 m"
    )
    with pytest.raises(
        InvalidParameter, match=r"^zmp_margin = 0\.01 m .*\(-0\.01, 0\.005\) m is 0\.015 m long, .* 0\.0075 m$"
    ):
        plan_hop(HopParams(sole_x=(-0.01, 0.005)))


@settings(max_examples=200, deadline=None)
@given(z0=st.floats(0.2, 1.2), delta_1=st.floats(0.5, 2.0), share=st.floats(0.001, 0.999))
def test_the_flight_time_for_a_bottom_is_the_longest_to_the_millisecond(
    z0: float, delta_1: float, share: float
) -> None:
    """Its T_f's derived bottom is at least the one asked for, and 1 ms more gives a lower one (or none)."""
    g = 9.81
    z_star = g / (2.0 * math.pi * delta_1) ** 2
    bottom = z_star + share * (z0 - z_star)
    t_f = flight_time_for_bottom(z0, bottom, delta_1, g)
    if t_f is None:  # no bottom above g/ω² (z0 at or below it), or a flight under MIN_FLIGHT
        assert z0 <= z_star or derive_vertical(z0, bottom, delta_1, 1.0, g, "T_f").T_f < MIN_FLIGHT
        return
    assert t_f >= MIN_FLIGHT and round(t_f * 1000.0) == pytest.approx(t_f * 1000.0)
    assert derive_vertical(z0, 0.0, delta_1, t_f, g, "z_d").z_d >= bottom - 1e-9
    try:
        longer = derive_vertical(z0, 0.0, delta_1, t_f + 0.001, g, "z_d").z_d
    except InfeasibleHop:  # no bottom at all
        return
    assert longer < bottom


def test_an_x0_range_end_with_no_whole_mm_that_plans_is_the_derived_x0_to_its_tenth_of_a_mm(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where only x0 ≥ −0.0086 m plans (the derived x0 less than a mm inside), that end is −0.0086 m, printed so:
    rounded to "−0.009" it was an end that does not plan (found by a reviewing helper, with this stub)."""
    import core.plan.planner as planner

    def plans(p: HopParams) -> bool:
        return p.x0 is None or p.x0 >= -0.0086

    monkeypatch.setattr(planner, "_plans", plans)
    end = planner._plannable_end(BASE, -0.05, -0.0086, -1)
    assert end == -0.0086
    assert planner._plannable_end(BASE, 0.079, -0.0086, +1) == 0.079  # an end that plans stays
    assert planner._x0_hint(BASE, (-0.05, 0.079), (end, 0.079)) == (
        "; x0 must lie in [-0.0086, 0.079] m at v_m = 0.050 m/s for the whole plan (hop 1's ZMP alone allows "
        "[-0.050, 0.079] m)"
    )
    monkeypatch.setattr(planner, "_plans", lambda p: p.x0 is None or p.x0 >= -0.0721)
    assert planner._plannable_end(BASE, -0.05 - 0.04, 0.0, -1) == -0.072  # the outermost whole mm that plans
