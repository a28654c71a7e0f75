"""The start-up and landing ramps never decide feasibility on their own (issue 10, item 1).

Checked against closed forms and an independent integration (scipy) of the planned z'' from rest, and over
many designs (hypothesis), including the stiff bottoms (high δ₁) where no single quintic keeps the feet loaded.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from core import PHASES, HopParams, InfeasibleHop, plan_hop
from core.plan import ramps
from core.plan.checks import RampFailure
from core.plan.planner import HopPlan
from core.plan.support import derive_vertical, horizontal_design
from core.plan.trajectory import quintic

STARTUP, LANDING = PHASES.index("startup"), PHASES.index("landing")
#: A stiff bottom on the default geometry: a_b = ω²z_d − g = 45.5 m/s², above the 39 m/s² any quintic allows.
STIFF = HopParams(z0=0.38, z_d=0.35, delta_1=2.0, v_m=0.05)


def _ramp_segments(plan: HopPlan, phase: int) -> list[int]:
    return [
        i for i, s in enumerate(plan.trajectory.segments) if s.phase == phase and s.coeffs[1, 8] == 0.0
    ]  # the landing's support-dynamics part is a hop's


def _ramp_times(plan: HopPlan, phase: int, n: int = 2000) -> np.ndarray:
    segments = [plan.trajectory.segments[i] for i in _ramp_segments(plan, phase)]
    return np.linspace(segments[0].t_start, segments[-1].t_end, n)


def test_no_quintic_keeps_the_feet_loaded_on_a_stiff_bottom() -> None:
    """z'' = −D·P''(s)/T² + a_b·h''(s) at s = ½, where P'' = 0 and h'' = −¼: below −g for any T once a_b > 4g."""
    vd = derive_vertical(STIFF.z0, STIFF.z_d, STIFF.delta_1, STIFF.T_f, STIFF.g, STIFF.derive)
    a_b = vd.omega**2 * vd.z_d - vd.g
    assert a_b == pytest.approx(45.46, abs=0.01) and a_b > 4.0 * vd.g
    for T in (0.01, 0.1, 1.0, 10.0):  # the quintic of the planner's own constructor, at its middle
        row = quintic(STIFF.z0, 0.0, 0.0, STIFF.z_d, 0.0, a_b, T)
        assert np.polyval(np.polyder(row[:6][::-1], 2), T / 2) == pytest.approx(-a_b / 4, rel=1e-9)
        assert -a_b / 4 < -vd.g


def test_a_stiff_bottom_starts_by_a_descent_and_a_brake() -> None:
    """The closed form of the derived shape, and scipy integrating its z'' from rest to the bottom of hop 1."""
    plan = plan_hop(STIFF)
    vd = derive_vertical(STIFF.z0, STIFF.z_d, STIFF.delta_1, STIFF.T_f, STIFF.g, STIFF.derive)
    D, a_b, A = STIFF.z0 - STIFF.z_d, vd.omega**2 * vd.z_d - vd.g, 0.5 * vd.g
    T = math.sqrt(D * a_b / (0.05 * A * (3.0 * a_b + A)))
    assert plan.derived.t_startup == pytest.approx(T, rel=1e-12) and plan.derived.t_landing == pytest.approx(T)
    assert len(_ramp_segments(plan, STARTUP)) == 2 and len(_ramp_segments(plan, LANDING)) == 2
    brake = math.sqrt(D * A / (0.05 * a_b * (3.0 * a_b + A)))
    assert plan.derived.startup_brake == pytest.approx(brake, rel=1e-12) == plan.derived.landing_brake
    assert plan.derived.ramp_text("start-up") == f"start-up {T:.3f} s (descent {T - brake:.3f} s, brake {brake:.3f} s)"
    traj = plan.trajectory
    tt = _ramp_times(plan, STARTUP)
    pos, vel, acc, _ = traj.evaluate(tt)
    assert np.max(np.abs(vel[0])) < 1e-12 and abs(acc[0, 1]) < 1e-9  # from rest
    assert acc[:, 1].min() == pytest.approx(-A, rel=1e-6)  # the feet carry at least m·(g − A)
    assert np.all(vel[:, 1] <= 1e-12) and pos[:, 1].min() >= STIFF.z_d - 1e-12  # it only descends, to z_d

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[1], traj.evaluate(np.array([t]))[2][0, 1]])

    sol = solve_ivp(rhs, (tt[0], tt[-1]), [STIFF.z0, 0.0], rtol=1e-11, atol=1e-13, max_step=1e-3)
    assert sol.success
    assert sol.y[0, -1] == pytest.approx(STIFF.z_d, abs=1e-8) and sol.y[1, -1] == pytest.approx(0.0, abs=1e-7)
    assert acc[-1, 1] == pytest.approx(a_b, rel=1e-9)  # the support dynamics' acceleration at the bottom


@pytest.mark.parametrize("params", [STIFF, STIFF.replace(v_m=0.0), STIFF.replace(delta_1=1.6, z_d=0.33)])
def test_the_ramps_break_no_limit_that_the_hops_keep(params: HopParams) -> None:
    """Through the whole pipeline at 1 kHz: every joint's speed and torque peak of the start-up and the landing ramp
    stays within its limit wherever the hops keep it (``check --set delta_1=2.0 --set z0=0.38 --set z_d=0.35`` was
    refused by its start-up)."""
    import robot
    from core.pipeline import LIMITS_RATE_HZ, design_hop

    biped = robot.load("compliant_biped")
    design = design_hop(params, biped, LIMITS_RATE_HZ)  # the servo units' rate: a peak between coarser samples counts
    t = design.refs.t
    ramp, hops = np.zeros(t.size, bool), np.zeros(t.size, bool)
    landings = [ph for ph in design.plan.phases if ph.kind == "landing"]
    for ph in design.plan.phases:
        inside = (t >= ph.t_start) & (t <= ph.t_end)
        if ph.kind == "startup" or ph is landings[-1]:
            ramp |= inside
        elif ph.kind in ("support", "flight") or ph is landings[0]:
            hops |= inside
    assert ramp.sum() > 20 and hops.sum() > 20
    for values, caps in (
        (design.refs.joint_velocities, biped.velocity_cap),
        (design.dynamics.joint_torques, biped.effort_cap),
    ):
        ratio = np.abs(values) / np.asarray(caps)
        in_ramp, in_hops = ratio[ramp].max(axis=0), ratio[hops].max(axis=0)
        # The words: no limit broken that the hops keep. Before the L_y program held the torques, the
        # forward design's start-up read the knee at 1.012 of its cap at 1 kHz (the trunk's turn that the designed
        # L_y began at hop 1's bottom), its hops 0.986; the in-place design's 1.016 and 1.007 (both beyond it). Now
        # 0.973 and 0.965, and 0.986 and 0.983.
        assert np.all((in_ramp <= 1.0) | (in_hops > 1.0)), (in_ramp, in_hops)
        if values is design.dynamics.joint_torques:  # the program holds them: no torque broken anywhere
            assert max(in_ramp.max(), in_hops.max()) <= 1.0, (in_ramp, in_hops)


def test_a_quintic_that_leaves_little_weight_on_the_feet_gives_way_to_the_descent_and_brake() -> None:
    """At δ₁ 1.8 Hz the derived quintic (0.118 s) left 7 % of the weight on the feet, and the true ZMP left the
    sole by 5.6 mm in the start-up; the descent and brake leaves half, and the true ZMP stays 17 mm inside."""
    import robot
    from core.pipeline import design_hop

    params = STIFF.replace(delta_1=1.8)
    vd = derive_vertical(params.z0, params.z_d, params.delta_1, params.T_f, params.g, params.derive)
    quintic = min(ramps.RAMP_MAX, ramps.RAMP_FRACTION * ramps.no_overshoot_bound(vd))
    D, a_b = params.z0 - params.z_d, vd.omega**2 * vd.z_d - vd.g
    s = np.linspace(0.0, 1.0, 2001)
    load = vd.g - D * (60 * s - 180 * s**2 + 120 * s**3) / quintic**2 + a_b * (3 * s - 12 * s**2 + 10 * s**3)
    assert 0.0 < load.min() / vd.g < 0.08  # the quintic, written out: loaded, but barely
    plan = plan_hop(params)
    assert len(_ramp_segments(plan, STARTUP)) == 2
    _, _, acc, _ = plan.trajectory.evaluate(_ramp_times(plan, STARTUP))
    assert (acc[:, 1] + vd.g).min() / vd.g == pytest.approx(0.5, abs=1e-6)
    design = design_hop(params, robot.load("compliant_biped"), 200.0)
    assert design.dynamics.zmp_margin_min > 0.01


@settings(max_examples=60, deadline=None)
@given(
    z0=st.floats(0.30, 0.45),
    stroke=st.floats(0.005, 0.08),
    delta_1=st.floats(0.85, 4.0),
    v_m=st.one_of(st.just(0.0), st.floats(0.0, 0.08)),
    x0=st.sampled_from([0.0, None]),  # given 0 (HopParams' default) or derived (the presets')
)
def test_derived_ramps_plan_and_stay_between_the_hops_lowest_and_highest_points(
    z0: float, stroke: float, delta_1: float, v_m: float, x0: float | None
) -> None:
    """Derived start-ups and landings never refuse a design, never rise above z0 nor sink below z_d, keep
    the feet loaded and the ZMP on the sole, and are C² into rest and into the hops."""
    z_d = z0 - stroke
    if z_d <= 1.02 * 9.81 / (2.0 * math.pi * delta_1) ** 2:
        return  # no bottom (the hops' own condition, refused with its reason elsewhere)
    params = HopParams(z0=z0, z_d=z_d, delta_1=delta_1, v_m=v_m, hops=2, x0=x0)
    plan = plan_hop(params)  # never refused: the hop itself plans (X_zmp inside at these speeds)
    traj = plan.trajectory
    for phase in (STARTUP, LANDING):
        tt = _ramp_times(plan, phase)
        pos, _, acc, _ = traj.evaluate(tt)
        assert pos[:, 1].max() <= z0 + 1e-9 and pos[:, 1].min() >= z_d - 1e-9
        assert np.all(acc[:, 1] + params.g > 0.0)
        zmp = pos[:, 0] - acc[:, 0] * pos[:, 1] / (acc[:, 1] + params.g) - pos[:, 2]
        assert np.all((zmp >= params.sole_x[0]) & (zmp <= params.sole_x[1]))
    segments = traj.segments
    for i in range(len(segments) - 1):
        a, b = segments[i], segments[i + 1]
        if not ({a.phase, b.phase} & {STARTUP} or (a.phase == LANDING and b.phase in (LANDING, PHASES.index("rest")))):
            continue
        end = traj.evaluate_segment(i, np.array([a.t_end - a.t_start]))
        start = traj.evaluate_segment(i + 1, np.array([0.0]))
        for k, tol in enumerate((1e-12, 1e-9, 1e-6)):  # position, velocity, acceleration (the force): C²
            assert np.max(np.abs(end[k] - start[k])) < tol * max(1.0, np.max(np.abs(end[k]))), (i, k)


@settings(max_examples=30, deadline=None)
@given(delta_1=st.floats(1.2, 3.0), share=st.floats(0.0, 1.0), which=st.sampled_from(["t_startup", "t_landing"]))
def test_a_given_duration_past_the_quintics_reach_descends_and_brakes(delta_1: float, share: float, which: str) -> None:
    """A given start-up or landing past the quintic's reach (above the hops' highest point) and up to the longest
    descent and brake plans as a descent and brake of that duration, never above z0, the feet loaded."""
    vd = derive_vertical(0.38, 0.35, delta_1, 0.05, 9.81, "T_f")
    low = max(ramps.shortest_braked_ramp(vd), ramps.longest_ramp(vd)) + 1e-3
    high = ramps.longest_braked_ramp(vd)
    T = math.ceil(low * 1000.0) / 1000.0 + share * (math.floor(high * 1000.0) - math.ceil(low * 1000.0)) / 1000.0
    plan = plan_hop(HopParams(z0=0.38, z_d=0.35, delta_1=delta_1).replace(**{which: T}))
    d = plan.derived
    assert (d.t_startup if which == "t_startup" else d.t_landing) == T
    assert (d.startup_brake if which == "t_startup" else d.landing_brake) > 0.0  # the descent and brake
    pos, _, acc, _ = plan.trajectory.evaluate(_ramp_times(plan, STARTUP if which == "t_startup" else LANDING))
    assert pos[:, 1].max() <= 0.38 + 1e-9 and np.all(acc[:, 1] + 9.81 > 0.0)


@pytest.mark.parametrize(
    "changes", [{"z_d": 0.3799, "delta_1": 3.0}, {"delta_1": 20.0}, {"z_d": 0.375, "delta_1": 12.0}]
)
def test_a_stroke_too_short_for_its_bottom_is_refused_with_advice_that_plans(changes: dict[str, float]) -> None:
    """Where even the longest brake is under 1 ms, the refusal names a_b and the stroke; each advice plans."""
    params = HopParams(z0=0.38, z_d=0.35).replace(**changes)
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(params)
    message = str(info.value)
    assert message.startswith("no start-up reaches the bottom of hop 1 with the feet loaded: its acceleration ")
    advice = message.split("; ", 1)[1].split(" or ")
    assert advice
    for item in advice:
        key = "z_d" if item.startswith("lower z_d") else "delta_1"
        value = float(item.split(" at most ")[1].split()[0])
        plan = plan_hop(params.replace(**{key: value}))  # the advice, applied, plans
        assert plan.derived.startup_brake >= ramps.SHORTEST_PIECE * (1 - 1e-9)


def test_a_given_quintic_that_leaves_little_weight_is_warned_of() -> None:
    """t_startup = 0.118 s at δ₁ 1.8 Hz is the quintic that leaves 7 % of the weight: it plans, with a warning."""
    plan = plan_hop(STIFF.replace(delta_1=1.8, t_startup=0.118))
    assert plan.derived.startup_brake == 0.0
    (warning,) = [w for w in plan.warnings if w.startswith("the feet carry ")]
    assert "% of the weight at t = " in warning and warning.endswith(
        "in the start-up, below 50 %: a small error moves the ZMP far; unset t_startup to derive a ramp that keeps half"
    )
    assert not any(w.startswith("the feet carry ") for w in plan_hop(STIFF.replace(delta_1=1.8)).warnings)


def test_a_given_duration_too_long_for_either_shape_is_refused_with_a_bound_that_plans() -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(HopParams(z0=0.38, z_d=0.35, delta_1=3.0, t_startup=2.0))
    message = str(info.value)
    assert message.startswith("t_startup = 2.000 s is too long for the start-up: as one quintic it lifts the CoM to ")
    assert (
        "a descent and brake would brake in under 1 ms (the bottom's acceleration ω²z_d − g = 114.55 m/s²)" in message
    )
    assert message.endswith(
        "either shape allows at most 1.745 s; set t_startup to 1.745 s, or unset it (t_startup=none) to derive 0.201 s"
    )
    plan_hop(HopParams(z0=0.38, z_d=0.35, delta_1=3.0, t_startup=1.745))  # each advice, applied, plans
    plan_hop(HopParams(z0=0.38, z_d=0.35, delta_1=3.0))


#: A fast backward hop on a stiff bottom, whose CoM slides on through the landing ramp.
SLIDING = HopParams(z0=0.38, z_d=0.349, delta_1=2.0, v_m=-0.08, t_mx=0.45)


def test_a_too_long_landing_is_advised_a_duration_that_plans() -> None:
    """The shapes' bound, tried: it plans (when the landing's foothold was placed for the rest CoM, the bound,
    4.561 s, put the landing's ZMP 14 mm outside the sole, and the advice searched below it)."""
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(SLIDING.replace(t_landing=6.0))
    message = str(info.value)
    assert message.startswith("t_landing = 6.000 s is too long for the landing: as one quintic it lifts the CoM")
    assert message.endswith(
        "either shape allows at most 4.561 s; set t_landing to 4.561 s, or unset it (t_landing=none) to derive 0.202 s"
    )
    for advised in (SLIDING.replace(t_landing=4.561), SLIDING):  # each advice, applied, plans
        plan_hop(advised)


def _zmp_in_the_landing_s_support(plan: HopPlan) -> np.ndarray:
    """Eq. (1) without L̇_y from the sampled CoM alone, relative to the foothold, from touch-down to the bottom [m]."""
    s = plan.sample(2000.0)
    support = next(seg for seg in plan.trajectory.segments if seg.phase == LANDING and seg.coeffs[1, 8] != 0.0)
    k = (s.t >= support.t_start) & (s.t <= support.t_end) & s.in_contact
    return np.asarray(s.com_x[k] - s.com_z[k] * s.com_ax[k] / (s.com_az[k] + plan.params.g) - s.foot_x[k])


def _centred_landing_falls_short(params: HopParams) -> bool:
    """Whether the landing on a hop's foothold (its ZMP at the sole's centre) takes the ZMP off the sole or into
    the margin of its edge: the planner's own build of that landing, then its checks."""
    from core.plan import planner

    p = params
    vd = derive_vertical(p.z0, p.z_d, p.delta_1, p.T_f, p.g, p.derive)
    t_mx = p.t_mx * vd.T_s
    first = horizontal_design(planner.first_x0(p, vd.omega, vd.T_s, t_mx), p.v_m, vd.omega, vd.T_s, t_mx)
    shapes = ramps.ramps(p, vd)
    try:
        built = planner._built(p, vd, first, t_mx, shapes, ramps.swing_height(p, vd), ramps.swing_pickup(p))
    except RampFailure as error:
        assert error.duration == "t_landing" and error.zmp, str(error)  # only these move the foothold
        return True
    return any(w.startswith(("ZMP margin in the landing", "ZMP margin of landing")) for w in built.warnings)


@settings(max_examples=30, deadline=None)
@given(
    v_m=st.floats(-0.12, 0.12),
    t_mx=st.one_of(st.just(0.5), st.floats(0.42, 0.58)),
    hops=st.integers(1, 4),
    t_landing=st.one_of(st.none(), st.floats(0.2, 2.0)),
)
def test_the_landing_touches_down_with_every_hop_s_stride_unless_its_ramp_needs_a_step_on(
    v_m: float, t_mx: float, hops: int, t_landing: float | None
) -> None:
    """The last flight swings the feet as every other: the landing's foothold is a hop's, its ZMP at the sole's
    centre (placed for the rest CoM, it lengthened the last flight's stride by up to a half, and its hip was
    the fastest joint of the census' designs), and the CoM comes to rest ẋ_b·t_landing/2 ahead of the
    landing's bottom (the start-up mirrored) unless the septic moved it within the sole. Only where that
    landing's ZMP leaves the sole or comes within the margin of its edge is the foothold moved on for the rest
    CoM."""
    params = HopParams(z0=0.40, z_d=0.365, v_m=v_m, t_mx=t_mx, hops=hops, x0=None, t_landing=t_landing)
    try:
        plan = plan_hop(params)
    except InfeasibleHop:
        return  # the planner's own conditions (other tests); the property is of the plans it makes
    centre = plan.params.sole_centre
    zmp = _zmp_in_the_landing_s_support(plan)
    assert np.allclose(zmp, plan.hops[-1].X_zmp_in_sole, atol=1e-9)  # the summary's is the motion's
    if abs(plan.hops[-1].X_zmp_in_sole - centre) > 1e-12:
        assert _centred_landing_falls_short(params)
        return
    if t_mx == 0.5 and hops > 1:  # the same speed every hop: the same CoM offset over each foothold at touch-down
        offsets = [h.x0 for h in plan.hops[1:]]  # the landing's last
        assert np.allclose(offsets, offsets[0], atol=1e-12)
    ramp = [seg for seg in plan.trajectory.segments if seg.phase == LANDING and seg.coeffs[1, 8] == 0.0]
    x_b, v_b = ramp[0].coeffs[0, :2]  # the landing ramp's start: the bottom
    rest = plan.trajectory.segments[-1].coeffs[0, 0]
    foot = plan.hops[-1].foot_x
    back, front = (
        foot + plan.params.sole_x[0] + plan.params.zmp_margin,
        foot + plan.params.sole_x[1] - plan.params.zmp_margin,
    )
    if not np.any(ramp[0].coeffs[0, 6:8]):  # the quintic, kept: its ZMP kept the margin
        assert rest == pytest.approx(x_b + 0.5 * v_b * plan.derived.t_landing, abs=1e-9)
    inside = back - 1e-9 <= rest <= front + 1e-9  # the CoM at rest over the sole (its ZMP), by the margin
    assert inside or any(w.startswith("ZMP margin in the landing") for w in plan.warnings)
    assert foot + plan.params.sole_x[0] <= rest <= foot + plan.params.sole_x[1]  # on the sole, always


def test_a_landing_that_would_slide_off_the_sole_steps_on_for_the_rest_com() -> None:
    """Its forward speed grows ×5.2 a hop (t_mx 0.379): from a hop's foothold the landing ramp's ZMP reaches
    0.105 m, 20 mm past the sole's front edge; the foothold is moved on so that the landing's ZMP and the rest
    CoM of the quintic, ẋ_b·t_landing/2 past the bottom, sit symmetrically about the centre (found by Hypothesis,
    tests/test_joint_refs.py). That quintic's ZMP leaves the margin too: the septic keeps the rest on the sole."""
    params = HopParams(z0=0.37864090652510557, z_d=0.35001330889371296, v_m=0.0078125, t_mx=0.37890625, hops=3)
    assert _centred_landing_falls_short(params)
    plan = plan_hop(params)
    land = plan.hops[-1]
    ramp = next(seg for seg in plan.trajectory.segments if seg.phase == LANDING and seg.coeffs[1, 8] == 0.0)
    x_b, v_b = ramp.coeffs[0, 0] - land.foot_x, ramp.coeffs[0, 1]  # the bottom, over the foothold
    quintic_rest = x_b + 0.5 * v_b * plan.derived.t_landing
    assert land.X_zmp_in_sole + quintic_rest == pytest.approx(2.0 * plan.params.sole_centre, abs=1e-9)
    assert np.allclose(_zmp_in_the_landing_s_support(plan), land.X_zmp_in_sole, atol=1e-9)
    rest = plan.trajectory.segments[-1].coeffs[0, 0] - land.foot_x
    assert np.any(ramp.coeffs[0, 6:8]) and -0.075 <= rest <= 0.075  # the septic's, by the margin


def test_a_landing_whose_zmp_comes_within_the_margin_steps_on_where_that_keeps_it() -> None:
    """A fast backward hop whose speed grows ×1.3 a hop: from a hop's foothold the landing ramp's ZMP comes
    within 1 mm of the sole's edge (found by a reviewing helper); moved on for the rest CoM it keeps the margin."""
    params = HopParams(z0=0.40452, z_d=0.22985, delta_1=2.90677, v_m=-0.14881, t_mx=0.43741, hops=3, x0=None)
    assert _centred_landing_falls_short(params)
    plan = plan_hop(params)
    assert plan.hops[-1].X_zmp_in_sole == pytest.approx(0.0318, abs=1e-4)  # moved on (the centre is 0)
    assert not any("ZMP margin" in w for w in plan.warnings)


def test_a_given_duration_too_short_for_either_shape_is_refused_with_advice_that_plans() -> None:
    with pytest.raises(InfeasibleHop) as info:
        plan_hop(STIFF.replace(t_startup=0.05))
    message = str(info.value)
    assert message.startswith("the feet leave the ground in the start-up at t = ")
    assert message.endswith("; unset t_startup (t_startup=none, derived from the design) avoids it")
    plan_hop(STIFF)  # the advice, applied


def test_the_forward_start_up_keeps_the_zmp_on_the_sole_where_the_quintic_left_it() -> None:
    """BASE with a 0.15 s start-up at v_m 0.1: the quintic's ZMP went to −0.147 m (outside [−0.085, 0.085]);
    the septic keeps it inside, and the robot stands over its ZMP before it."""
    params = HopParams(z0=0.40, z_d=0.365, v_m=0.1, x0=0.005, swing_height=0.02, t_startup=0.15)
    plan = plan_hop(params)
    s = plan.sample(2000.0)
    ramp = s.phase == STARTUP
    assert np.all((s.zmp_x[ramp] >= -0.085) & (s.zmp_x[ramp] <= 0.085))
    assert plan.derived.t_startup == 0.15
    _assert_c2_at_ramp_boundaries(plan)


@pytest.mark.parametrize("changes", [{"t_startup": 0.15, "v_m": 0.1}, {"t_landing": 0.15, "v_m": -0.1}])
def test_a_septic_ramp_joins_rest_and_the_hops_c2(changes: dict[str, float]) -> None:
    """Where x is the septic (its standing position free), rest, ramp and hops still join in x, ẋ and ẍ."""
    params = HopParams(z0=0.40, z_d=0.365, v_m=0.05, x0=0.005, swing_height=0.02).replace(**changes)
    plan = plan_hop(params)
    phase = STARTUP if "t_startup" in changes else LANDING
    (i, *_) = _ramp_segments(plan, phase)
    assert plan.trajectory.segments[i].coeffs[0, 6:8].any()  # degree 7 in x: the septic is taken
    _assert_c2_at_ramp_boundaries(plan)


def _assert_c2_at_ramp_boundaries(plan: HopPlan) -> None:
    traj, segments = plan.trajectory, plan.trajectory.segments
    for i in range(len(segments) - 1):
        a, b = segments[i], segments[i + 1]
        if not {a.phase, b.phase} & {STARTUP, LANDING} or PHASES[a.phase] == "flight":
            continue
        end = traj.evaluate_segment(i, np.array([a.t_end - a.t_start]))
        start = traj.evaluate_segment(i + 1, np.array([0.0]))
        for k, tol in enumerate((1e-12, 1e-9, 1e-6)):
            assert np.max(np.abs(end[k] - start[k])) < tol * max(1.0, np.max(np.abs(end[k]))), (i, k, a.phase, b.phase)
