"""Joint references from momenta: accuracy by full-model FK, the support dynamics, singularity, limits."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

import robot
from core import (
    HopDesignerError,
    HopParams,
    InfeasibleHop,
    InvalidParameter,
    SingularPosture,
    UnreachableTarget,
    plan_hop,
    preset,
)
from core.defaults import design_params
from core.pipeline import design_hop
from core.plan.planner import HopPlan
from core.plan.robot_presets import for_robot
from core.plan.samples import PHASES
from core.refs import joint_refs, singularity
from core.refs.joint_refs import JointReferences, compute_joint_references, condition_numbers
from core.refs.sagittal import _planar_chain, planar_kinematics, sagittal_model

SUPPORT = PHASES.index("support")


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


#: The old default preset, a hop in place at the identified δ₁ with L_y = 0 and the old 1 s ramps: these tests
#: check the reference machinery on it (the new default's supports are 0.22 s long, too short for some fits).
IN_PLACE = HopParams(
    z0=0.405, z_d=0.36, delta_1=0.845, swing_height=0.005, t_startup=1.0, t_landing=1.0, L_y_mode="given"
)


@pytest.fixture(scope="module")
def default(biped: robot.Robot) -> tuple[HopPlan, JointReferences]:
    plan = plan_hop(for_robot(IN_PLACE, biped))
    return plan, compute_joint_references(plan, biped)


def full_fk(biped: robot.Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CoM (N, 3) and both soles (N, 2, 3) by the robot's own free-flyer model, independent of core."""
    model, data = biped.model, biped.model.createData()
    com, soles = np.empty((len(q), 3)), np.empty((len(q), 2, 3))
    for k, qk in enumerate(q):
        com[k] = pin.centerOfMass(model, data, qk)
        pin.updateFramePlacements(model, data)
        for i, leg in enumerate(biped.legs):
            soles[k, i] = data.oMf[leg.sole_frame_id].translation
    return com, soles


def assert_accurate(plan: HopPlan, refs: JointReferences, biped: robot.Robot, step: int = 1) -> None:
    s = plan.sample(refs.rate_hz)
    com, soles = full_fk(biped, refs.q[::step])
    com_error = np.hypot(com[:, 0] - s.com_x[::step], com[:, 2] - s.com_z[::step])
    assert com_error.max() <= 1e-5
    contact = s.in_contact[::step]
    drift = np.hypot(soles[:, :, 0] - s.foot_x[::step, None], soles[:, :, 2] - s.foot_z[::step, None])
    assert drift[contact].max() <= 1e-6
    assert refs.com_error_max <= 1e-5 and refs.sole_error_max <= 1e-6


def test_default_preset_meets_the_accuracy_by_full_model_fk(
    default: tuple[HopPlan, JointReferences], biped: robot.Robot
) -> None:
    plan, refs = default
    assert_accurate(plan, refs, biped)
    assert refs.q.shape == (len(refs), biped.model.nq) and refs.v.shape == (len(refs), biped.model.nv)
    assert refs.joint_positions.shape == (len(refs), len(biped.joint_names))
    np.testing.assert_array_equal(np.diff(refs.t), np.diff(np.arange(len(refs)) / 1000.0))


def test_momenta_follow_the_plan_and_l_y_is_zero(default: tuple[HopPlan, JointReferences], biped: robot.Robot) -> None:
    plan, refs = default
    s = plan.sample(refs.rate_hz)
    model, data = biped.model, biped.model.createData()
    for k in range(0, len(refs), 97):
        h = pin.computeCentroidalMap(model, data, refs.q[k]) @ refs.v[k]
        np.testing.assert_allclose(h[[0, 2]] / biped.total_mass, [s.com_vx[k], s.com_vz[k]], atol=1e-6)
        assert abs(h[4]) < 1e-6  # L_y about the CoM, as designated


def test_velocities_integrate_to_the_positions(default: tuple[HopPlan, JointReferences]) -> None:
    _, refs = default
    dt = 1.0 / refs.rate_hz
    trapezoid = 0.5 * dt * (refs.v_red[1:] + refs.v_red[:-1])
    smooth = refs.in_contact[1:] & refs.in_contact[:-1]
    assert np.abs(np.diff(refs.q_red, axis=0) - trapezoid)[smooth].max() < 1e-6


def fit_resonance(t: np.ndarray, z: np.ndarray, omega0: float) -> tuple[float, float]:
    """Least-squares fit of z(t) = z* + A cosh(ωt) + B sinh(ωt), the solutions of z'' = ω² z − ω² z*: (ω, z*)."""
    tc = t - t.mean()  # centred: cosh/sinh stay O(1), the fit well conditioned

    def residual(x: np.ndarray) -> np.ndarray:
        return x[0] + x[1] * np.cosh(x[3] * tc) + x[2] * np.sinh(x[3] * tc) - z

    start = 1.05 * omega0  # off the answer: the fit must find ω itself
    linear = np.linalg.lstsq(np.column_stack((np.ones_like(tc), np.cosh(start * tc), np.sinh(start * tc))), z)[0]
    fit = least_squares(residual, [*linear, start], xtol=1e-15, ftol=1e-15, gtol=1e-15, x_scale="jac")
    assert np.abs(fit.fun).max() < 1e-11  # the closed form fits the FK CoM to its accuracy
    return float(fit.x[3]), float(fit.x[0])


@pytest.mark.parametrize("design", ["default", "forward"])
def test_support_com_satisfies_the_resonance_dynamics(
    design: str, default: tuple[HopPlan, JointReferences], biped: robot.Robot
) -> None:
    if design == "default":
        plan, refs = default
    else:  # walking forward off the sole's centre: the x motion must not leak into z
        params = HopParams(z0=0.40, z_d=0.365, v_m=0.02, x0=0.005, swing_height=0.005)
        plan = plan_hop(for_robot(params, biped))
        refs = compute_joint_references(plan, biped)
    s = plan.sample(refs.rate_hz)
    com, _ = full_fk(biped, refs.q)  # exact to ~1e-14 m
    omega, g = plan.derived.omega, plan.params.g
    z = com[:, 2] - s.foot_z
    supports = [(p.t_start, p.t_end) for p in plan.phases if p.kind == "support"]
    assert len(supports) == plan.params.hops
    for start, end in supports:
        k = np.flatnonzero((s.t > start) & (s.t < end))
        assert len(k) > 300
        fitted_omega, z_star = fit_resonance(s.t[k], z[k], omega)
        # Measured ~1e-13 on both designs: 1e-9 leaves room for the platform, not for a wrong ω.
        assert fitted_omega == pytest.approx(omega, rel=1e-9)  # z'' = ω² z − g ...
        assert z_star == pytest.approx(g / omega**2, rel=1e-9)  # ... with its fixed point g/ω²


def test_open_loop_trapezoidal_drifts_and_feedback_does_not(biped: robot.Robot) -> None:
    plan = plan_hop(for_robot(IN_PLACE, biped))
    open_loop = compute_joint_references(plan, biped, 500.0, "trapezoidal")
    closed = compute_joint_references(plan, biped, 500.0, "feedback")
    assert open_loop.com_error_max > 1e-6 and open_loop.sole_error_max > 1e-6
    assert closed.com_error_max < 1e-8 and closed.sole_error_max < 1e-8


def test_limit_violations_are_reported_not_clamped(biped: robot.Robot) -> None:
    # A 3.6 cm step in a 53 ms flight with L_y = 0: the legs swing far faster than the servos allow.
    params = HopParams(z0=0.40, z_d=0.365, v_m=0.05, swing_height=0.02, hops=1)
    refs = compute_joint_references(plan_hop(for_robot(params, biped)), biped, 500.0)
    speed = np.abs(refs.joint_velocities).max(axis=0)
    over = speed > np.asarray(biped.velocity_limit)
    assert over.any()
    reported = {v.joint for v in refs.limit_violations if v.kind == "velocity"}
    assert reported == {biped.joint_names[j] for j in np.flatnonzero(over)}
    worst = max((v for v in refs.limit_violations if v.kind == "velocity"), key=lambda v: abs(v.value))
    k = round(worst.time * refs.rate_hz)
    assert worst.value == refs.joint_velocities[k, biped.joint_names.index(worst.joint)]
    assert abs(worst.value) == pytest.approx(speed.max())


def test_straight_knee_is_an_unreachable_target_with_a_bound_on_z0(biped: robot.Robot) -> None:
    # z0 0.2 mm below the straight leg: the flight apex leaves the reach (the start-up no longer rises above z0).
    z_max = biped.reachable_com_z()[1]
    plan = plan_hop(for_robot(HopParams(z0=z_max - 2e-4, z_d=0.40, hops=1), biped))
    with pytest.raises(
        UnreachableTarget,
        match=r"CoM height over the sole of 0\.43\d\d m at t = \d\.\d{3} s \(flight; up to 0\.43\d\d m .*"
        r"reachable range \[0\.2359, 0\.4360\] m .*last good posture at t = \d\.\d{3} s: "
        r"ankle -?\d+\.\d°, knee -?\d\.\d°, hip -?\d+\.\d°\): lower z0 below",
    ) as error:
        compute_joint_references(plan, biped, 250.0)
    bound = float(str(error.value).split("lower z0 below ≈")[1].split(" m")[0])
    assert bound < plan.params.z0 and bound <= z_max - joint_refs.SINGULAR_MARGIN
    assert f"straight leg at {z_max:.4f} m" in str(error.value)
    lower = plan_hop(for_robot(HopParams(z0=bound, z_d=0.40, hops=1), biped))
    compute_joint_references(lower, biped, 250.0)  # the advice works


def test_singular_posture_quotes_a_posture_that_follows_the_plan(
    biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Within reach M never gets near singular on this robot: lower the limit to reach that branch.
    for module in (joint_refs, singularity):
        monkeypatch.setattr(module, "SINGULAR_CONDITION", 30.0)
    plan = plan_hop(for_robot(HopParams(hops=1), biped))
    with pytest.raises(SingularPosture) as error:
        compute_joint_references(plan, biped, 250.0)
    assert str(error.value).startswith(
        "the momentum matrix M (24) is singular near t = 0.000 s (rest): condition number up to 35.5 (limit 3e+01), "
        "ankle -23.1°, knee 49.4°, hip -26.3° (CoM z = 0.4050 m above the sole)"
    )
    # T_f derived: the apex follows the stroke's lift-off speed; T_f given: the flight time sets it
    assert str(error.value).endswith(
        f"or lower the flight apex: a smaller stroke z0 − z_d (z_d above {plan.params.z_d:.4f} m: a slower lift-off)"
    )
    higher = plan_hop(plan.params.replace(z_d=plan.params.z_d + 0.005))
    assert higher.derived.apex < plan.derived.apex
    given = plan_hop(plan.params.replace(derive="z_d", T_f=0.05))
    with pytest.raises(SingularPosture, match=r"or lower the flight apex: a shorter T_f \(now 0\.0500 s\)$"):
        compute_joint_references(given, biped, 250.0)


def unbounded_swing(biped: robot.Robot, swing_height: float) -> HopPlan:
    """The default preset with any swing_height (HopParams may bound it; the joint references must still explain)."""
    params = for_robot(IN_PLACE, biped)
    object.__setattr__(params, "swing_height", swing_height)
    return plan_hop(params)


def test_an_unreachable_swing_names_swing_height(biped: robot.Robot) -> None:
    # Was: "ankle -25362.0°, knee -13678.4° ... CoM z = -6.7587 m ... lower z0 below ≈0.3970 m".
    with pytest.raises(UnreachableTarget) as error:
        compute_joint_references(unbounded_swing(biped, 10.0), biped)
    assert str(error.value) == (
        "the plan asks for a CoM height over the sole of 0.2018 m at t = 1.925 s (flight; down to -9.5900 m at "
        "t = 1.952 s), outside compliant_biped's reachable range [0.2359, 0.4360] m within its joint limits; the "
        "joint references fail from t = 1.926 s (last good posture at t = 1.924 s: ankle -34.8°, knee 84.4°, "
        "hip -80.3°): lower swing_height (now 10.0000 m, the soles' rise in flight) to at most ≈0.1726 m"
    )
    with pytest.raises(UnreachableTarget, match=r"\(flight; .* lower swing_height \(now 1\.0000 m.* ≈0\.1726 m$"):
        compute_joint_references(unbounded_swing(biped, 1.0), biped)
    compute_joint_references(unbounded_swing(biped, 0.17), biped)  # the advice works


def test_a_long_given_start_up_stays_below_z0_and_clear_of_the_straight_leg(biped: robot.Robot) -> None:
    # Once a singular posture in the references (the 2 s start-up quintic overshot z0 into the straight leg),
    # then refused by the planner: the 2 s start-up now descends and brakes, never above z0.
    plan = plan_hop(for_robot(HopParams(z0=0.41, z_d=0.38, hops=1, t_startup=2.0), biped))
    s = plan.sample(250.0)
    assert s.com_z[s.phase == PHASES.index("startup")].max() <= 0.41 + 1e-12
    compute_joint_references(plan, biped, 250.0)
    derived = plan_hop(for_robot(HopParams(z0=0.41, z_d=0.38, hops=1), biped))
    compute_joint_references(derived, biped, 250.0)


def test_convergence_error_quotes_the_accuracy_bound(biped: robot.Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    plan = plan_hop(for_robot(HopParams(hops=1), biped))
    monkeypatch.setattr(joint_refs, "REFINE_TOLERANCE", 1e-30)  # refine every sample ...
    monkeypatch.setattr(joint_refs, "ACCURACY_LIMIT", 1e-30)  # ... and refuse what is left
    with pytest.raises(InfeasibleHop, match=r"CoM/sole error \d\.\d+e-\d+ m \(limit 1e-30 m\) at t = "):
        compute_joint_references(plan, biped, 250.0)


@pytest.mark.parametrize("rate", [49.9, 10.0, 0.0, -5.0])
def test_rates_below_the_minimum_are_refused(biped: robot.Robot, rate: float) -> None:
    plan = plan_hop(for_robot(HopParams(hops=1), biped))
    with pytest.raises(InvalidParameter, match=rf"rate = {rate:g} Hz is below the minimum 50 Hz"):
        compute_joint_references(plan, biped, rate)


@pytest.mark.parametrize("rate", [float("nan"), float("inf")])
def test_non_finite_rates_are_named_as_such(biped: robot.Robot, rate: float) -> None:
    plan = plan_hop(for_robot(HopParams(hops=1), biped))
    with pytest.raises(InvalidParameter, match=rf"^rate = {rate} Hz is not a finite number"):
        compute_joint_references(plan, biped, rate)


def test_bad_input_is_refused(biped: robot.Robot) -> None:
    plan = plan_hop(preset("default").replace(mass=20.0))
    with pytest.raises(InvalidParameter, match=r"mass = 20\.0000 kg is not compliant_biped's total mass"):
        compute_joint_references(plan, biped)
    with pytest.raises(InvalidParameter, match="method = 'euler'"):
        compute_joint_references(plan_hop(for_robot(preset("default"), biped)), biped, method="euler")  # type: ignore[arg-type]


#: The sweep's δ₁ [Hz] (HopParams' default, the identified 0.845 Hz) and its g/ω² [m]: below it no z_d gives a
#: bottom (the planner refuses).
_DELTA_1 = HopParams().delta_1
_Z_STAR = 9.81 / (2.0 * np.pi * _DELTA_1) ** 2


#: The sweep's draws (see the docstring of :func:`_check_accuracy`).
_SWEEP = given(
    # Where the planner's feasible designs are also the joint references' (scanned): higher z0 brings the
    # hops near the straight leg, faster v_m the trunk's bounds; both are refused with a reason, outside this
    # sweep. z_d is drawn between g/ω² (+2 mm) and z0 − 1 cm, at most 6 cm below z0: drawn as a depth below
    # z0 it fell under g/ω² three times in four, and that filter tripped Hypothesis' health check.
    z0=st.floats(_Z_STAR + 0.014, 0.40),
    depth=st.floats(0.0, 1.0),
    v_m=st.floats(0.0, 0.01),
    t_mx=st.floats(0.35, 0.65),
    hops=st.integers(1, 3),
    x0=st.sampled_from([0.0, None]),  # given 0 (HopParams' default) or derived (the presets')
)


def _check_accuracy(
    biped: robot.Robot, z0: float, depth: float, v_m: float, t_mx: float, hops: int, x0: float | None
) -> None:
    """At the export rate (1 kHz), every sample: CoM ≤ 1e-5 m and support soles ≤ 1e-6 m by full-model FK.

    Only the planner may refuse a design (about 1 in 50 here: the landing's ZMP); whatever it plans in these
    ranges must give joint references, with the designed L_y (the pipeline's default), unless the legs break a
    speed limit with the trunk upright and no profile holds it within 45°, refused as such. Hypothesis found
    z0 0.3906, z_d 0.3306, v_m 0.0098, t_mx 0.375, 2 hops, whose last flight throws the feet 0.2 m forward in
    46 ms (to the plan's landing stance): with L_y = 0 the trunk, left to counter-rotate them, turned the hip to
    92° (a singular M); the designed L_y turned it into a spin (the program's worst-case cost let the rest of
    the motion go), which the program's stretch-wise cost and its 45° limit ended. It also found z0 0.3867, z_d
    0.3517, v_m 0.0039, t_mx 0.35, 3 hops, whose CoM, ahead of the soles by 0.14 m at the last lift-off, lands
    0.21 m behind the landing stance, beyond the straight leg: refused for the reach with advice that works (the
    pipeline had raised its 2.7 mm swing to 195 mm for it, folding the legs in every flight, and blamed the swing).
    And z0 0.3786, z_d 0.3500, v_m 0.0078, t_mx 0.379, 3 hops: its forward speed grows ×5.2 a hop, and after a
    1.29 s support the CoM, far ahead of the sole, rises beyond the straight leg there before the last lift-off,
    more than z0 can drop above z_d. It was told to lower its lift-off speed (δ₁ or the stroke): δ₁ could not go
    lower (g/ω² reaches z_d at 0.843 Hz); now "lower v_m or bring t_mx closer to 0.5", and t_mx = 0.5 is clean.
    Since the landing touches down on a hop's foothold it found z0 0.3906, z_d 0.3500, v_m 0.00096, t_mx 0.36,
    3 hops (its 1.4 s supports speed the CoM up ×3 a hop): refused once the trunk needed 48°, it now reaches a
    singular M 2 ms into the last flight (hip 68°), refused with "lower z0 below ≈0.3885 m", which plans (the hip
    then exceeds its limit 6.9×).
    """
    lo, hi = max(_Z_STAR + 0.002, z0 - 0.06), z0 - 0.01
    z_d = lo + depth * (hi - lo)
    params = HopParams(z0=z0, z_d=z_d, v_m=v_m, t_mx=t_mx, hops=hops, t_rest=0.1, x0=x0)
    try:
        plan_hop(for_robot(params, biped))
    except InfeasibleHop:
        assume(False)
        return
    try:
        design = design_hop(params, biped, 1000.0)  # any other error fails the test
    except InfeasibleHop as error:  # only where the legs, with the trunk upright, break a speed limit
        found = re.search(
            r"the best needs ([-+.\d]+)°.* turns at ([-+.\d]+) rad/s .*, ([.\d]+)× its ([.\d]+) rad/s", str(error)
        )
        assert found is not None, str(error)
        pitch, speed, ratio, limit = (float(x) for x in found.groups())
        rounding = 0.05 + 0.05 / limit  # the message gives the ratio and the speed to 0.1
        assert abs(pitch) > 45.0 and ratio > 1.0 and abs(speed) / limit == pytest.approx(ratio, abs=rounding)
        return
    except SingularPosture as error:  # M singular at the apex's posture: lowering z0 as advised leaves it
        lower = re.search(r"lower z0 below ≈([.\d]+) m", str(error))
        assert lower is not None, str(error)
        try:
            design_hop(params.replace(z0=float(lower.group(1))), biped, 1000.0)
        except HopDesignerError as again:
            assert not isinstance(again, SingularPosture), str(again)
        return
    except UnreachableTarget as error:  # only the plan's own stance beyond the legs, with advice that works
        text = str(error)
        assert "swing_height" not in text, text  # never the pipeline's own swing
        offered = re.search(r"the CoM, carried away from the sole in \w+, .*: lower v_m \(now ([.\d]+) m/s\)", text)
        if offered is not None:  # the CoM runs beyond the reach over the sole: each change offered leaves that refusal
            changes = [{"v_m": 0.5 * float(offered.group(1))}] + [{"t_mx": 0.5}] * ("bring t_mx closer to 0.5" in text)
            for change in changes:
                try:
                    design_hop(params.replace(**change), biped, 1000.0)
                except HopDesignerError as again:
                    assert "beyond the straight leg" not in str(again), (change, str(again))
            return
        lower = re.search(r"lower z0 below ≈([.\d]+) m", text)
        assert lower is not None, text
        design = design_hop(params.replace(z0=float(lower.group(1))), biped, 1000.0)
    assert_accurate(design.plan, design.refs, biped)


@settings(
    max_examples=int(__import__("os").environ.get("SWEEP_N", 6)),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@_SWEEP
@example(z0=0.390625, depth=0.0, v_m=0.009765625, t_mx=0.375, hops=2, x0=0.0)  # found by Hypothesis (docstring)
@example(z0=0.3671875, depth=0.0, v_m=0.0078125, t_mx=0.375, hops=3, x0=0.0)  # refused: the knee at 18× its limit
@example(
    z0=0.375, depth=0.0, v_m=0.005859375, t_mx=0.375, hops=3, x0=0.0
)  # out of reach at an apex: the soles rise more
@example(
    z0=0.3974638065068028, depth=0.0, v_m=0.005972348494227461, t_mx=0.38671875, hops=3, x0=0.0
)  # 39.85 given as 39.8×
@example(
    z0=0.38671875, depth=0.0625, v_m=0.00390625, t_mx=0.3515625, hops=3, x0=0.0
)  # lands 0.21 m behind its feet (docstring)
@example(
    z0=0.37864090652510557, depth=0.0, v_m=0.0078125, t_mx=0.37890625, hops=3, x0=0.0
)  # runs beyond the reach over the sole: v_m or t_mx (docstring)
@example(
    z0=0.39062395894834584, depth=5.960464477539063e-08, v_m=0.0009599648618629212, t_mx=0.36, hops=3, x0=0.0
)  # a singular M in the last flight (docstring)
def test_sweep_of_feasible_designs_meets_the_accuracy(
    biped: robot.Robot, z0: float, depth: float, v_m: float, t_mx: float, hops: int, x0: float | None
) -> None:
    """The cases Hypothesis found (the examples above) and SWEEP_N new draws (6): :func:`_check_accuracy`.

    ``pytest -m slow`` draws 60 (:func:`test_the_long_sweep_of_feasible_designs_meets_the_accuracy`).
    """
    _check_accuracy(biped, z0, depth, v_m, t_mx, hops, x0)


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@_SWEEP
def test_the_long_sweep_of_feasible_designs_meets_the_accuracy(
    biped: robot.Robot, z0: float, depth: float, v_m: float, t_mx: float, hops: int, x0: float | None
) -> None:
    """60 draws of :func:`_check_accuracy` (some 2.5 s each at 1 kHz: a slow test)."""
    _check_accuracy(biped, z0, depth, v_m, t_mx, hops, x0)


def test_any_biped_description_works_talos() -> None:
    talos = robot.load("talos")  # 32 joints, from example-robot-data: arms, torso and head held at nominal
    plan = plan_hop(design_params(talos, values={"hops": 1}))
    refs = compute_joint_references(plan, talos, 250.0)
    assert_accurate(plan, refs, talos, step=3)
    moving = np.flatnonzero(np.ptp(refs.joint_positions, axis=0) > 0.0)
    assert {talos.joint_names[j] for j in moving} == {n for s in talos.sagittal_joints for n in s.joints}


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_planar_kinematics_is_pinocchio_forward_kinematics(name: str) -> None:
    r = robot.load(name)
    sm = sagittal_model(r)
    assert sm.chain is not None  # every joint rotates about y, every placement is a pure pitch
    rng = np.random.default_rng(4)
    q = rng.uniform(-1.5, 1.5, (200, 6)) + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    com, soles = planar_kinematics(sm.chain, q)
    data = sm.model.createData()
    for k, qk in enumerate(q):
        pin.centerOfMass(sm.model, data, qk)
        pin.updateFramePlacements(sm.model, data)
        np.testing.assert_allclose(com[k], data.com[0][[0, 2]], rtol=0.0, atol=2e-15)
        for i, frame in enumerate(sm.sole_frames):
            np.testing.assert_allclose(soles[k, i], data.oMf[frame].translation[[0, 2]], rtol=0.0, atol=2e-15)


def test_a_chain_out_of_the_sagittal_plane_falls_back_to_pinocchio(
    default: tuple[HopPlan, JointReferences], biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    sm = sagittal_model(biped)
    model = sm.model.copy()
    tilted = model.jointPlacements[2]
    model.jointPlacements[2] = pin.SE3(pin.utils.rotate("x", 1e-3), tilted.translation)
    assert _planar_chain(model, sm.sole_frames, {5, 6, 7}) is None
    plan, refs = default
    monkeypatch.setattr(joint_refs, "sagittal_model", lambda _: dataclasses.replace(sm, chain=None))
    slow = compute_joint_references(plan, biped)
    np.testing.assert_array_equal(slow.q, refs.q)
    np.testing.assert_allclose(slow.com, refs.com, rtol=0.0, atol=1e-15)
    assert slow.com_error_max == pytest.approx(refs.com_error_max, abs=1e-15)


def test_the_predictor_needs_no_refinement_on_the_default_preset(default: tuple[HopPlan, JointReferences]) -> None:
    # Flight (swinging soles) and the samples after a phase change take one more Newton step in the loop.
    _, refs = default
    assert refs.refined_samples == 0
    assert refs.com_error_max < 1e-13 and refs.sole_error_max < 1e-13


def test_condition_numbers_are_those_of_the_schur_complement() -> None:
    rng = np.random.default_rng(7)
    K = rng.normal(size=(300, 6, 6))
    r = rng.normal(size=(300, 2))
    K[:, 3:, :3] = 0.0
    K[:, 3, 0] = K[:, 4, 1] = K[:, 5, 2] = 1.0
    K[:, 3, 2], K[:, 4, 2] = r[:, 1], -r[:, 0]  # the (PX, PZ, RY) root's sole block
    length = 0.4
    M = K[:, :3, 3:] - K[:, :3, :3] @ np.linalg.solve(K[:, 3:, :3], K[:, 3:, 3:])
    M[:, 2] /= length
    np.testing.assert_allclose(condition_numbers(K, length), np.linalg.cond(M), rtol=1e-8)
    K[0, :, 3] = 0.0  # a joint that moves nothing: M loses rank
    assert condition_numbers(K[:1], length)[0] == np.inf


def test_every_result_array_is_read_only(default: tuple[HopPlan, JointReferences]) -> None:
    _, refs = default
    arrays = {name: value for name, value in vars(refs).items() if isinstance(value, np.ndarray)}
    assert {"t", "in_contact", "q", "joint_positions", "condition", "com", "q_red"} <= set(arrays)
    for name, array in arrays.items():
        assert not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[(0,) * array.ndim] = array[(0,) * array.ndim]


def test_the_split_modules_keep_the_public_api() -> None:
    from core.refs import integration as momentum_integration
    from core.refs import singularity

    assert joint_refs.condition_numbers is singularity.condition_numbers
    assert joint_refs.evaluate is momentum_integration.evaluate
    assert joint_refs.SINGULAR_CONDITION == singularity.SINGULAR_CONDITION
    assert set(joint_refs.__all__) <= set(dir(joint_refs))


def test_the_rest_phases_hold_the_posture_the_integration_would(
    biped: robot.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Standing still, the integrators keep the posture instead of stepping: the whole design as if they stepped.

    Both the upright pass of the L_y design and the joint references' integration (TALOS' L_y program turns the
    round-off into 4e-3 kg·m²/s of its knots and 1e-5 rad: README; on the default robot it stays round-off).
    """
    from core.refs import angular_momentum, integration

    params = design_params(biped, "default")
    kept = design_hop(params, biped, 500.0)
    still = integration.standing_still(*_targets(kept.plan, 500.0))
    rest = kept.plan.sample(500.0).phase == PHASES.index("rest")
    assert np.count_nonzero(still) >= np.count_nonzero(rest) - 4  # all of rest but its first samples
    never = lambda H, X: np.zeros(len(H), dtype=bool)  # noqa: E731
    monkeypatch.setattr(integration, "standing_still", never)
    monkeypatch.setattr(angular_momentum, "standing_still", never)
    stepped = design_hop(params, biped, 500.0)
    np.testing.assert_allclose(np.array(kept.plan.L_y_knots), np.array(stepped.plan.L_y_knots), rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(kept.refs.q_red, stepped.refs.q_red, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(kept.refs.v_red, stepped.refs.v_red, rtol=0.0, atol=1e-10)


def _targets(plan: HopPlan, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    from core.refs.angular_momentum import _targets as targets

    _, H, X, _ = targets(plan, rate_hz)
    return H, X


def test_a_derived_clearance_raised_for_the_reach_stops_at_the_parameters_bound(biped: robot.Robot) -> None:
    """Raised past 1 m, it once escaped as "swing_height = 1.133 m lies outside [0, 1] m", a value nobody set."""
    params = for_robot(
        HopParams(z0=0.3579, z_d=0.3137, v_m=0.1856, t_mx=0.426, delta_1=3.8129, hops=5, x0=-0.0095), biped
    )
    with pytest.raises(UnreachableTarget) as info:
        design_hop(params, biped, 200.0)
    message = str(info.value)
    assert "outside compliant_biped's reachable range" in message and message.endswith(
        "lower z0 below ≈0.3511 m (now 0.3579 m: the straight leg at 0.4360 m, margin 2 mm)"
    )


def test_a_flight_too_high_for_any_z0_above_z_d_is_told_to_lower_the_lift_off_speed(biped: robot.Robot) -> None:
    """Once "lower z0 below ≈0.2323 m", below z_d = 0.2361 m and the legs' reach: advice nobody could follow."""
    params = for_robot(
        HopParams(z0=0.3518, z_d=0.2361, delta_1=3.9265, v_m=0.0711, t_mx=0.441, x0=0.0176, hops=2), biped
    )
    with pytest.raises(UnreachableTarget) as info:
        design_hop(params, biped, 200.0)
    assert str(info.value).endswith(
        "the CoM rises 117.5 mm beyond the straight leg at 0.4348 m, more than z0 can drop above z_d = 0.2361 m: "
        "the hop is too high for this robot; lower its lift-off speed (δ₁, now 3.9265 Hz, not below 1.0259 Hz where "
        "g/ω² reaches z_d, or the stroke z0 − z_d)"
    )
    with pytest.raises(InfeasibleHop, match="below g/ω²"):  # the bound given is the planner's
        plan_hop(params.replace(delta_1=1.025))
    plan_hop(params.replace(delta_1=1.026))
    for lower in (params.replace(delta_1=2.0), params.replace(z0=0.30)):  # either, lowered, leaves that refusal
        try:
            design_hop(lower, biped, 200.0)
        except UnreachableTarget as error:
            assert "beyond the straight leg" not in str(error)
    T_f = plan_hop(params).derived.T_f  # the same motion with z_d or δ₁ derived: there T_f sets the lift-off speed
    for derive in ("z_d", "delta_1"):
        same = params.replace(derive=derive, T_f=T_f)
        with pytest.raises(UnreachableTarget) as info:
            design_hop(same, biped, 200.0)
        assert str(info.value).endswith(
            f"lower its lift-off speed (a shorter T_f, now {T_f:.4f} s: the lift-off speed is g·T_f/2 with {derive} "
            "derived)"
        )
        assert design_hop(same.replace(T_f=0.5 * T_f), biped, 200.0).verdict  # followed: references (over limits)


def test_a_com_that_runs_beyond_the_reach_over_the_sole_is_told_to_slow_down_or_even_out(biped: robot.Robot) -> None:
    """Once "lower its lift-off speed (δ₁, now 0.8450 Hz, or the stroke)": δ₁ could not go lower, and the cause was
    the forward speed, growing ×5.2 a hop at t_mx = 0.379, not the lift-off speed (found by Hypothesis)."""
    params = HopParams(z0=0.37864090652510557, z_d=0.35001330889371296, v_m=0.0078125, t_mx=0.37890625, hops=3)
    params = for_robot(params.replace(t_rest=0.1), biped)
    with pytest.raises(InfeasibleHop, match=r"^no L_y profile holds the trunk within 45° of upright: the best needs"):
        design_hop(params, biped, 200.0)  # the designed L_y: the trunk it needs is told first
    with pytest.raises(UnreachableTarget) as info:  # L_y = 0: the references themselves fail on the reach
        design_hop(params.replace(L_y_mode="given"), biped, 200.0)
    assert str(info.value).endswith(  # at 200 Hz the first sample out of reach is in flight, where none is
        "the CoM, carried away from the sole in flight, gets where no height is within the legs' reach: lower v_m "
        "(now 0.0078 m/s) or bring t_mx closer to 0.5 (now 0.379: the forward speed changes ×5.215 per hop)"
    )  # at 1 kHz, in the support before: "... rises 35.3 mm beyond the straight leg there at 0.3432 m" (the sweep)
    assert design_hop(params.replace(t_mx=0.5), biped, 200.0).verdict == "feasible"
    for slower in (0.004, 0.0):
        try:
            design_hop(params.replace(v_m=slower), biped, 200.0)
        except HopDesignerError as error:
            assert "beyond the straight leg" not in str(error)
    with pytest.raises(InfeasibleHop, match="below g/ω²"):  # why δ₁ was no advice: it cannot go lower
        plan_hop(params.replace(delta_1=0.84))


def test_references_that_cannot_follow_are_told_only_changes_that_can_be_made_and_each_helps(
    biped: robot.Robot,
) -> None:
    """A census design (δ₁ 0.845, z0 0.42, z_d 0.36, v_m 0.08, x0 0 as the census had it): "a longer T_f" was
    offered with T_f derived. (With x0 derived its flight comes near the straight knee: refused as singular.)"""
    params = for_robot(HopParams(z0=0.42, z_d=0.36, v_m=0.08, hops=3, x0=0.0), biped)
    with pytest.raises(InfeasibleHop) as info:
        design_hop(params, biped, 200.0)
    assert str(info.value).endswith(
        "raise the rate, or slow the motion down (a lower v_m than 0.0800 m/s, or a lower z0 than 0.4200 m, further "
        "from the straight knee)"
    )
    assert "cannot follow" in str(info.value) and "T_f" not in str(info.value)
    for change in ({"v_m": 0.04}, {"z0": 0.40}):  # each, followed, gives references (that exceed limits)
        assert design_hop(params.replace(**change), biped, 200.0).verdict == "exceeds limits"
    with pytest.raises(HopDesignerError) as finer:  # the rate, raised, leaves that refusal for what binds there
        design_hop(params, biped, 2000.0)
    assert "cannot follow" not in str(finer.value) and "lower z0 below" in str(finer.value)


@pytest.mark.parametrize("rise", [0.002, 0.01, 0.03])
def test_the_advice_to_raise_a_derived_bottom_is_a_flight_time_that_raises_it(rise: float) -> None:
    """Where z_d is derived its given value is not used: "raise z_d (now …)" named that unused value and looped."""
    params = preset("default").replace(derive="z_d", T_f=0.15)
    plan = plan_hop(params)
    advice = singularity._raise_bottom(plan, rise)
    z_d = plan.derived.z_d
    match = re.fullmatch(
        rf"the derived z_d \(now {z_d:.4f} m\) must rise {1000 * rise:.1f} mm: a T_f of at most (\d\.\d+) s "
        r"\(now 0\.150 s\)",
        advice,
    )
    assert match is not None, advice
    assert plan_hop(params.replace(T_f=float(match.group(1)))).derived.z_d >= z_d + rise - 1e-9
    given = singularity._raise_bottom(plan_hop(preset("default")), rise)
    assert given == f"raise z_d (now {preset('default').z_d:.4f} m) by at least {1000 * rise:.1f} mm"


def test_a_derived_bottom_that_must_rise_past_z0_is_told_to_raise_z0() -> None:
    params = preset("default").replace(derive="z_d", T_f=0.15)
    plan = plan_hop(params)
    rise = params.z0 - plan.derived.z_d + 0.001  # no flight time lifts the bottom above z0
    assert singularity._raise_bottom(plan, rise) == (
        f"the derived z_d (now {plan.derived.z_d:.4f} m) must rise {1000 * rise:.1f} mm, more than any T_f gives: "
        f"raise z0 (now {params.z0:.4f} m)"
    )
