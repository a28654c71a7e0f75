"""True-dynamics check: RNEA of the full model along the references against the plan."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import robot
from core import HopParams, InfeasibleHop, InvalidParameter, plan_hop
from core.defaults import design_params
from core.dynamics.rigid import DynamicsCheck, _support_weights, check_dynamics
from core.pipeline import design_hop
from core.plan.planner import HopPlan
from core.plan.robot_presets import for_robot
from core.refs.joint_refs import JointReferences, compute_joint_references
from core.refs.leg_torques import reduced_accelerations as _accelerations
from core.refs.sagittal import planar_rates, sagittal_model, to_full_acceleration
from core.resonance.clamped import ClampedDynamics
from core.resonance.model import reduced_model


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


#: The paper-literal L_y = 0 hop in place at the identified δ₁ (the old default preset): the planned and the true
#: ZMP agree exactly there, which these cross-checks rely on.
IN_PLACE = HopParams(
    z0=0.405, z_d=0.36, delta_1=0.845, swing_height=0.005, t_startup=1.0, t_landing=1.0, L_y_mode="given"
)


@pytest.fixture(scope="module")
def default(biped: robot.Robot) -> tuple[HopPlan, JointReferences, DynamicsCheck]:
    plan = plan_hop(for_robot(IN_PLACE, biped))
    refs = compute_joint_references(plan, biped, 500.0)
    return plan, refs, check_dynamics(plan, refs, biped)


def test_true_zmp_and_grf_agree_with_the_plan_when_l_y_vanishes(
    default: tuple[HopPlan, JointReferences, DynamicsCheck],
) -> None:
    plan, refs, dyn = default
    s = plan.sample(refs.rate_hz)
    support = s.in_contact
    np.testing.assert_allclose(dyn.zmp_x_true[support], s.zmp_x[support], atol=1e-6)
    np.testing.assert_allclose(dyn.grf_z_true[support], s.grf_z[support], atol=1e-3)
    assert np.isnan(dyn.zmp_x_true[~support]).all()
    assert dyn.zmp_deviation_max < 1e-6 and dyn.grf_deviation_max < 1e-3
    assert dyn.zmp_inside and dyn.zmp_margin_min > 0.0


def test_true_zmp_and_grf_agree_with_the_plan_on_a_forward_design(biped: robot.Robot) -> None:
    # Where the ZMP moves (not the in-place default, where it is trivially 0).
    plan = plan_hop(for_robot(FORWARD, biped))
    refs = compute_joint_references(plan, biped, 500.0)
    dyn = check_dynamics(plan, refs, biped)
    s = plan.sample(refs.rate_hz)
    support = s.in_contact
    assert np.ptp(s.zmp_x[support]) > 5e-3 and np.ptp(s.grf_x[support]) > 1.0
    np.testing.assert_allclose(dyn.zmp_x_true[support], s.zmp_x[support], rtol=0.0, atol=1e-6)
    np.testing.assert_allclose(dyn.grf_x_true[support], s.grf_x[support], rtol=0.0, atol=1e-3)
    np.testing.assert_allclose(dyn.grf_z_true[support], s.grf_z[support], rtol=0.0, atol=1e-3)
    assert dyn.zmp_deviation_max < 1e-6 and dyn.grf_deviation_max < 1e-3


def test_flight_residual_wrench_vanishes(default: tuple[HopPlan, JointReferences, DynamicsCheck]) -> None:
    _, _, dyn = default
    flight = ~dyn.in_contact
    assert flight.any()
    assert dyn.flight_residual_max < 1e-3  # [N and N m about the CoM], against a weight of 177 N
    assert np.abs(dyn.moment_y_true[flight]).max() < 1e-3
    assert not any("in flight" in w for w in dyn.warnings)


def test_a_designated_l_y_varying_in_flight_is_infeasible(biped: robot.Robot) -> None:
    # In flight L_y about the CoM is conserved: knots that change it there are refused before any reference.
    base = for_robot(IN_PLACE.replace(hops=1), biped)
    flight = next(p for p in plan_hop(base).phases if p.kind == "flight")
    knots = ((flight.t_start - 0.05, 0.0), (flight.t_end, 0.02))  # ramps over the whole flight [s], [kg m²/s]
    rate = 0.02 / (flight.t_end - flight.t_start + 0.05)  # L̇_y [N m]
    with pytest.raises(InfeasibleHop, match=r"^L_y changes at (\S+) N·m at t = \d\.\d{3} s in flight 1: ") as error:
        design_hop(base.replace(L_y=knots), biped, rate_hz=500.0)
    assert float(str(error.value).split("changes at ")[1].split(" ")[0]) == pytest.approx(rate, rel=1e-3)
    with pytest.raises(InfeasibleHop, match=r"must be 0 at rest$"):
        plan_hop(base.replace(L_y=((0.0, 0.01),)))


def test_true_zmp_carries_the_angular_momentum_term_the_planner_left_out(biped: robot.Robot) -> None:
    base = for_robot(IN_PLACE.replace(hops=1), biped)
    support = plan_hop(base).phases[2]
    t0 = support.t_start + 0.05
    knots = ((t0, 0.0), (t0 + 0.1, 0.08), (t0 + 0.2, 0.0))  # [s], [kg m²/s]
    plan = plan_hop(base.replace(L_y=knots))
    refs = compute_joint_references(plan, biped, 500.0)
    dyn = check_dynamics(plan, refs, biped)
    s = plan.sample(refs.rate_hz)
    loaded = s.in_contact
    with_l_y = s.zmp_x[loaded] - s.L_y_dot[loaded] / (biped.total_mass * (s.com_az[loaded] + plan.params.g))
    np.testing.assert_allclose(dyn.zmp_x_true[loaded], with_l_y, atol=1e-6)  # eq. (1) in full
    assert np.abs(dyn.zmp_x_true[loaded] - s.zmp_x[loaded]).max() > 1e-3  # what the planner's formula misses


def test_springs_deflect_link_minus_motor_by_minus_torque_over_stiffness(
    default: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    _, _, dyn = default
    names = list(biped.joint_names)
    for i, c in enumerate(biped.compliant):
        tau = dyn.joint_torques[:, names.index(c.name)]
        np.testing.assert_allclose(dyn.deflection[:, i], -tau / c.stiffness)
        np.testing.assert_allclose(dyn.elastic_energy[:, i], 0.5 * c.stiffness * (tau / c.stiffness) ** 2)
        assert dyn.max_abs_deflection[i] == pytest.approx(np.abs(tau).max() / c.stiffness)


def test_static_deflection_at_rest_from_gravity_and_the_contact_forces(
    default: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    # Independent of core's torques: statics (computeGeneralizedGravity, each sole's half weight at its ZMP),
    # and the spring's −Kθ holding the joint torque, θ = link − motor.
    _, refs, dyn = default
    q = refs.q[0]
    tau = point_force_torques(biped, q, pin.computeGeneralizedGravity(biped.model, biped.model.createData(), q))
    names = list(biped.joint_names)
    expected = np.array([-tau[names.index(c.name)] / c.stiffness for c in biped.compliant])
    np.testing.assert_allclose(dyn.deflection[0], expected, rtol=0.0, atol=1e-12)
    knees = [i for i, c in enumerate(biped.compliant) if "knee" in c.name]
    np.testing.assert_allclose(dyn.deflection[0, knees], 0.0117501162, rtol=1e-6)  # the trunk bends the knee +


def test_deflection_convention_agrees_with_the_resonance_simulation(
    default: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    # One convention (link − motor) in the true-dynamics check and in core.resonance.clamped, same posture.
    _, refs, dyn = default
    reduced = reduced_model(biped, refs.q_sag[0])
    clamped = ClampedDynamics(biped, reduced, np.zeros((len(reduced.coordinates),) * 2))
    at_rest = dict(zip(clamped.joint_names, clamped.deflections(np.zeros(biped.model.nv)), strict=True))
    assert set(at_rest) == set(dyn.compliant_names)
    np.testing.assert_allclose(dyn.deflection[0], [at_rest[n] for n in dyn.compliant_names], rtol=1e-9, atol=1e-15)
    assert max(abs(v) for v in at_rest.values()) > 1e-3


def test_touchdown_force_is_the_first_support_sample_after_each_flight(
    default: tuple[HopPlan, JointReferences, DynamicsCheck],
) -> None:
    # Independent of the check's own index arithmetic: the touch-downs are the ends of the plan's flight phases,
    # and there the springs take the support dynamics at z = z0, GRF_z = m(z'' + g) = m ω² z0.
    plan, refs, dyn = default
    flights = [p for p in plan.phases if p.kind == "flight"]
    assert len(flights) == plan.params.hops == len(dyn.touchdown_forces)
    for flight, force in zip(flights, dyn.touchdown_forces, strict=True):
        k = int(np.searchsorted(dyn.t, flight.t_end - 1e-9))  # the first sample of the next support phase
        assert dyn.in_contact[k] and not dyn.in_contact[k - 1] and dyn.t[k] - flight.t_end < 1.0 / refs.rate_hz
        assert force == dyn.grf_z_true[k]
        assert force == pytest.approx(plan.params.mass * plan.derived.omega**2 * plan.params.z0, rel=2e-3)
    assert dyn.touchdown_force == max(dyn.touchdown_forces) > 1.1 * biped_weight(plan)


def biped_weight(plan: HopPlan) -> float:
    return plan.params.mass * plan.params.g


def test_references_from_another_plan_are_refused(
    default: tuple[HopPlan, JointReferences, DynamicsCheck], biped: robot.Robot
) -> None:
    _, refs, _ = default
    other = plan_hop(for_robot(HopParams(hops=1), biped))
    with pytest.raises(InvalidParameter, match="samples"):
        check_dynamics(other, refs, biped)


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_drift_terms_are_the_derivative_of_k_along_v(name: str) -> None:
    # K̇·v from Pinocchio's momentum time variation and the sole's classical acceleration at a = 0.
    r = robot.load(name)
    sm = sagittal_model(r)
    rng = np.random.default_rng(3)
    data = sm.model.createData()

    def K_at(q: np.ndarray) -> np.ndarray:
        pin.computeCentroidalMap(sm.model, data, q)
        J = pin.getFrameJacobian(sm.model, data, sm.sole_frames[0], pin.LOCAL_WORLD_ALIGNED)
        return np.vstack((data.Ag[0:5:2], J[0:5:2]))

    for _ in range(5):
        q = np.array([0.0, 0.45, 0.0, 0.0, 0.0, 0.0]) + rng.uniform(-0.4, 0.4, 6)
        v, h = rng.normal(size=6), rng.normal(size=6)
        eps = 1e-6
        K_dot_v = (K_at(q + eps * v) - K_at(q - eps * v)) @ v / (2.0 * eps)
        a = _accelerations(sm, q[None], v[None], h[None])[0]
        np.testing.assert_allclose(K_at(q) @ a, h - K_dot_v, rtol=0.0, atol=1e-7)


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_vectorised_momentum_rates_are_pinocchio_s(name: str) -> None:
    # K and K̇·v of the planar chain against Pinocchio's centroidal map, sole Jacobian, momentum time variation
    # and sole classical acceleration at a = 0, sample by sample; then the accelerations of both paths.
    r = robot.load(name)
    sm = sagittal_model(r)
    assert sm.chain is not None
    rng = np.random.default_rng(7)
    q = np.array([0.0, 0.45, 0.0, 0.0, 0.0, 0.0]) + rng.uniform(-0.6, 0.6, (40, 6))
    v, h = rng.normal(size=(40, 6)), rng.normal(size=(40, 6))
    K, drift = planar_rates(sm.chain, q, v)
    data, fid, lwa, zero = sm.model.createData(), sm.sole_frames[0], pin.LOCAL_WORLD_ALIGNED, np.zeros(6)
    for k in range(len(q)):
        pin.computeCentroidalMap(sm.model, data, q[k])
        K_pin = np.vstack((data.Ag[0:5:2], pin.getFrameJacobian(sm.model, data, fid, lwa)[0:5:2]))
        momentum = pin.computeCentroidalMomentumTimeVariation(sm.model, data, q[k], v[k], zero).vector[0:5:2]
        sole = pin.getFrameClassicalAcceleration(sm.model, data, fid, lwa).vector[0:5:2]
        np.testing.assert_allclose(K[k], K_pin, rtol=0.0, atol=1e-14)
        np.testing.assert_allclose(drift[k], np.concatenate((momentum, sole)), rtol=0.0, atol=1e-13)
    by_pinocchio = _accelerations(dataclasses.replace(sm, chain=None), q, v, h)
    np.testing.assert_allclose(_accelerations(sm, q, v, h), by_pinocchio, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_both_soles_world_jacobians_are_the_weighted_joint_jacobian(name: str) -> None:
    r = robot.load(name)
    model, data = r.model, r.model.createData()
    q = r.q_nominal.copy()
    q[7:] += np.random.default_rng(5).uniform(-0.3, 0.3, model.nq - 7)
    J = pin.computeJointJacobians(model, data, q).copy()
    both = sum(pin.getFrameJacobian(model, data, leg.sole_frame_id, pin.WORLD) for leg in r.legs)
    np.testing.assert_array_equal(both, J * _support_weights(r))


FORWARD = HopParams(z0=0.40, z_d=0.365, v_m=0.03, x0=0.005, swing_height=0.01, L_y_mode="given")


def roll_columns(r: robot.Robot) -> list[int]:
    """Joint columns (of joint_torques) of the roll (x-axis) joints of the legs."""
    model = r.model
    legs = {j for leg in r.legs for j in model.supports[model.frames[leg.sole_frame_id].parentJoint][2:]}
    return [model.joints[j].idx_v - 6 for j in sorted(legs) if model.joints[j].shortname() == "JointModelRX"]


def point_force_torques(r: robot.Robot, q: np.ndarray, tau_rnea: np.ndarray) -> np.ndarray:
    """Joint torques with each sole pushing half the ground force at its own ZMP (independent of core).

    The total contact wrench is the base rows of ``tau_rnea`` moved to the world by Pinocchio's SE3
    action. Each sole gets f/2 applied at the point (x_zmp, y_sole + Δy, z_sole), the offset (Δx, Δy)
    from the soles' midpoint that reproduces the moment about the midpoint, plus half the remaining
    free yaw moment; the point's Jacobian is the sole's LOCAL_WORLD_ALIGNED Jacobian shifted to it.
    """
    model, data = r.model, r.model.createData()
    pin.framesForwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    base = pin.SE3(pin.Quaternion(q[6], q[3], q[4], q[5]).matrix(), q[0:3])
    w = base.act(pin.Force(tau_rnea[0:3], tau_rnea[3:6]))  # at the world origin
    f, n = w.linear, w.angular
    soles = [data.oMf[leg.sole_frame_id].translation.copy() for leg in r.legs]
    mid = 0.5 * (soles[0] + soles[1])
    n_mid = n - np.cross(mid, f)
    dy, dx = n_mid[0] / f[2], -n_mid[1] / f[2]
    free_z = n_mid[2] - (dx * f[1] - dy * f[0])
    tau = tau_rnea.copy()
    for leg, p in zip(r.legs, soles, strict=True):
        J = pin.getFrameJacobian(model, data, leg.sole_frame_id, pin.LOCAL_WORLD_ALIGNED)
        arm = np.array([dx, dy, 0.0]) + np.array([mid[0] - p[0], 0.0, 0.0])  # from the sole frame to its ZMP
        J_point = J[0:3] - pin.skew(arm) @ J[3:6]
        tau -= J_point.T @ (0.5 * f) + J[5] * (0.5 * free_z)
    return tau[6:]


def robot_design(name: str) -> tuple[robot.Robot, HopPlan, float]:
    r = robot.load(name)
    if name == "talos":
        return r, plan_hop(design_params(r, values={"hops": 1})), 250.0
    return r, plan_hop(for_robot(FORWARD, r)), 500.0


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_contact_wrench_is_split_per_sole_at_rest_by_statics(name: str) -> None:
    # At rest, CoM over the soles' centre: statics from computeGeneralizedGravity and the sole Jacobians,
    # half the weight on each sole at its own ZMP. Nothing of core's wrench split is used.
    r, plan, rate = robot_design(name)
    refs = compute_joint_references(plan, r, rate)
    dyn = check_dynamics(plan, refs, r)
    model, data = r.model, r.model.createData()
    q = refs.q[0]
    gravity = pin.computeGeneralizedGravity(model, data, q)
    expected = point_force_torques(r, q, gravity)
    np.testing.assert_allclose(dyn.joint_torques[0], expected, rtol=0.0, atol=1e-9)
    com = pin.centerOfMass(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    sole_y = [data.oMf[leg.sole_frame_id].translation[1] for leg in r.legs]
    if name == "compliant_biped":  # symmetric: the CoM is midway between the soles, no roll torque
        assert abs(com[1] - np.mean(sole_y)) < 1e-12
        np.testing.assert_allclose(dyn.joint_torques[0, roll_columns(r)], 0.0, atol=1e-9)
        assert np.abs(dyn.joint_torques[0]).max() > 1.0  # the pitch joints do carry the weight


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_contact_wrench_is_split_per_sole_along_a_motion(name: str) -> None:
    r, plan, rate = robot_design(name)
    refs = compute_joint_references(plan, r, rate)
    dyn = check_dynamics(plan, refs, r)
    sm = sagittal_model(r)
    s = plan.sample(rate)
    zeros = np.zeros(len(s))
    h_dot = np.column_stack((s.com_ax, s.com_az, s.L_y_dot / sm.mass, s.foot_ax, s.foot_az, zeros))
    a = to_full_acceleration(refs.q_red, refs.v_red, _accelerations(sm, refs.q_red, refs.v_red, h_dot), r, sm)
    model, data = r.model, r.model.createData()
    loaded = np.flatnonzero(s.in_contact & (dyn.grf_z_true > 1.0))
    assert loaded.size > 10 and (~s.in_contact).any()
    for k in loaded[:: max(1, loaded.size // 40)]:
        tau = pin.rnea(model, data, refs.q[k], refs.v[k], a[k])
        np.testing.assert_allclose(dyn.joint_torques[k], point_force_torques(r, refs.q[k], tau), rtol=0.0, atol=1e-8)
    if name == "compliant_biped":
        assert np.ptp(s.com_x) > 0.01  # a forward design
        np.testing.assert_allclose(dyn.joint_torques[:, roll_columns(r)], 0.0, atol=1e-9)


def test_every_result_array_is_read_only(default: tuple[HopPlan, JointReferences, DynamicsCheck]) -> None:
    _, _, dyn = default
    arrays = {name: value for name, value in vars(dyn).items() if isinstance(value, np.ndarray)}
    assert {"t", "in_contact", "max_abs_deflection", "max_deflection_allowed", "deflection"} <= set(arrays)
    for name, array in arrays.items():
        assert not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[(0,) * array.ndim] = array[(0,) * array.ndim]
