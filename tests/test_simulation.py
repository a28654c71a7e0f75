"""The elastic-robot simulator (MuJoCo), each check against something independent of it."""

from __future__ import annotations

import dataclasses
import math
from functools import cache
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import robot
from core import design_hop, design_params, resonance_frequencies
from core.dynamics import (
    MotorReferences,
    PlannedMotion,
    build_elastic_model,
    inputs_from_design,
    motor_references,
    simulate,
    simulate_design,
)
from core.dynamics.simulator import SimulationCancelled, SimulationResult
from core.pipeline import Design
from core.refs import angular_momentum as am
from robot._simulation import SIMULATION_FIELDS
from robot.errors import InvalidParameter, RobotDescriptionError, SimulationError

G = 9.81


@cache
def _robot() -> robot.Robot:
    return robot.load("compliant_biped")


@cache
def _design(preset: str = "default") -> Design:
    r = _robot()
    return design_hop(design_params(r, preset), r)


#: A hop in place at the identified δ₁ = 0.845 Hz, 5 mm swing, 25 mm down to z_d: it lands without bouncing, so
#: every figure of the step-halving test is a smooth function of the motion. (From 45 mm down, z_d = 0.36, each
#: touch-down is followed by a 0.1-mm bounce whose lift-off hangs on micro-newtons, and the figures change by up to
#: 3 %; from 35 or 30 mm down the largest change is 2.6 % or 1.9 %, from 25 mm 1.4 %: main after issue 10's LP L_y.)
IN_PLACE = ("z0=0.405", "z_d=0.38", "v_m=0", "delta_1=0.845", "hops=3", "swing_height=0.005")


@cache
def _in_place() -> Design:
    r = _robot()
    return design_hop(design_params(r, "default", None, IN_PLACE), r)


def _hold(
    motor_row: np.ndarray, rest: np.ndarray, q_start: np.ndarray, duration: float, rate: float = 1000.0
) -> tuple[MotorReferences, PlannedMotion]:
    """Motors held at ``motor_row`` for ``duration`` s, sampled at ``rate``."""
    r = _robot()
    t = np.arange(round(duration * rate) + 1) / rate
    positions = np.tile(motor_row, (len(t), 1))
    motors = MotorReferences(t, "link", r.joint_names, positions, np.zeros_like(positions), rest)
    com = pin.centerOfMass(r.model, r.model.createData(), q_start)
    planned = PlannedMotion(t, np.tile([com[0], com[2]], (len(t), 1)), np.ones(len(t), bool), q_start)
    return motors, planned


def _zero_crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Frequency [Hz] from the interpolated zero crossings of ``x`` − its mean (first to last crossing)."""
    y = x - np.mean(x)
    k = np.flatnonzero(np.signbit(y[1:]) != np.signbit(y[:-1]))
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0]))


# --- the model ---------------------------------------------------------------------------------------------------


def test_sole_corners_are_the_support_rectangle_of_the_sole_frames() -> None:
    r = _robot()
    em = build_elastic_model(r)
    data = mujoco.MjData(em.model)
    q = r.q_nominal
    data.qpos[0:3], data.qpos[3:7] = q[0:3], [q[6], q[3], q[4], q[5]]
    data.qpos[em.qpos_index] = q[7:]
    mujoco.mj_forward(em.model, data)
    pdata = r.model.createData()
    pin.framesForwardKinematics(r.model, pdata, q)
    (x0, x1), (y0, y1) = r.sole_x, r.sole_y
    for leg, start in zip(r.legs, em.sensor_corners, strict=True):
        sole = pdata.oMf[leg.sole_frame_id]
        expected = [sole.act(np.array([x, y, 0.0])) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        np.testing.assert_allclose(data.sensordata[start : start + 12].reshape(4, 3), expected, atol=1e-12)
    np.testing.assert_allclose(data.subtree_com[1], pin.centerOfMass(r.model, pdata, q), atol=1e-12)


def test_standing_still_the_floor_carries_the_weight_under_the_com() -> None:
    d, r = _design(), _robot()
    motors = motor_references(d.refs, d.dynamics, r, "spring-aware")
    held, planned = _hold(motors.positions[0], motors.rest_deflection, d.refs.q[0], 1.0)
    res = simulate(r, held, planned)
    late = res.t > 0.5
    np.testing.assert_allclose(res.grf_z[late], r.total_mass * G, rtol=2e-3)
    np.testing.assert_allclose(res.zmp[late, 0], res.com[late, 0], atol=1e-3)
    # The spring-aware motors hold the planned posture: the links stay where the references put them.
    assert np.max(np.abs(res.com[:, [0, 2]] - d.refs.com[0])) < 1e-3
    assert res.summary.flights == () and not res.summary.fell


def test_bad_inputs_are_refused_with_their_values() -> None:
    r = _robot()
    with pytest.raises(SimulationError, match=r"time step must be in \(0, 0.001\] s, got 0.002 s"):
        build_elastic_model(r, 0.002)
    with pytest.raises(InvalidParameter, match="unknown motor references 'motor'; valid: link, spring-aware"):
        motor_references(_design().refs, _design().dynamics, r, "motor")


def test_a_diverging_simulation_is_refused_and_a_smaller_step_runs_it() -> None:
    """MuJoCo resets an unstable state and goes on (its states stay finite): the simulator still refuses it.

    Stiff, strongly damped springs (1000×, 63 N m s/rad) standing still: explicit damping at 0.5 ms is unstable.
    """
    d, r = _design(), _robot()
    motors = motor_references(d.refs, d.dynamics, r, "link")
    held, planned = _hold(motors.positions[0], motors.rest_deflection, d.refs.q[0], 0.05)
    damped = dataclasses.replace(r.simulation, spring_damping=63.0)
    with pytest.raises(
        SimulationError,
        match=r"diverged \(MuJoCo met a non-finite or huge acceleration between t = 0 and 0.05 s\) at a step of "
        r"0.0005 s; use a smaller one",
    ):
        simulate(r, held, planned, stiffness_scale=1000.0, settings=damped)
    res = simulate(r, held, planned, stiffness_scale=1000.0, settings=damped, timestep=0.000025)
    assert res.grf_z[-1] == pytest.approx(r.total_mass * G, rel=0.01) and not res.summary.fell


def test_simulation_settings_are_read_and_checked(tmp_path: Path) -> None:
    source = _robot().description_path
    text = source.read_text().replace(
        'urdf = "compliant_biped.urdf"', f'urdf = "{source.parent / "compliant_biped.urdf"}"'
    )
    text = text[: text.index("\n[simulation]")]  # without the bundled table: each case adds its own
    path = tmp_path / "robot.toml"
    path.write_text(
        text
        + "\n[simulation]\nspring_damping = 0.5\nfoot_friction = 0.8\n[simulation.torque_limits]\nl_hip_pitch = 50\n"
    )
    r = robot.load(path)
    assert (r.simulation.spring_damping, r.simulation.foot_friction) == (0.5, 0.8)
    assert dict(r.simulation.torque_limits) == {"l_hip_pitch": 50.0}
    assert r.simulation.servo_kp == robot.SimulationSettings().servo_kp  # the default where not given
    path.write_text(text + "\n[simulation]\nfoot_friction = 0\n")
    with pytest.raises(RobotDescriptionError, match=r"field 'simulation.foot_friction': must be > 0 \[-\], got 0"):
        robot.load(path)
    path.write_text(text + "\n[simulation]\nfriction = 1\n")
    with pytest.raises(RobotDescriptionError, match=r"field 'simulation\.friction': unknown; valid fields: servo_kp"):
        robot.load(path)
    path.write_text(text + "\n[simulation.torque_limits]\nl_knee_pitch = 50\n")
    with pytest.raises(RobotDescriptionError, match="is a compliant joint"):
        robot.load(path)


# --- validation against independent computations ------------------------------------------------------------------


def test_clamped_feet_sway_at_the_models_delta1() -> None:
    """Feet welded to the world, springs undamped: the free sway is the linear model's first mode."""
    d, r = _design(), _robot()
    com = d.refs.com[0]
    model_delta1 = resonance_frequencies(r, z0=float(com[1]), com_x=float(com[0])).delta1
    motors = motor_references(d.refs, d.dynamics, r, "spring-aware")
    start = motors.positions[0].copy()
    ankles = [r.joint_names.index(leg.ankle_pitch) for leg in r.legs]
    kicked = start.copy()
    kicked[ankles] += 0.01  # the motors step: the links sway about the new equilibrium
    held, planned = _hold(
        kicked, motors.rest_deflection + (start - kicked)[list(_compliant_columns())], d.refs.q[0], 8.0
    )
    stiff = dataclasses.replace(r.simulation, spring_damping=0.0, servo_kp=2e4, servo_kd=20.0)
    res = simulate(r, held, planned, settings=stiff, clamp_feet=True)
    simulated = _zero_crossing_frequency(res.t, res.com[:, 0])
    assert simulated == pytest.approx(model_delta1, rel=0.02)


def _compliant_columns() -> list[int]:
    r = _robot()
    return [r.joint_names.index(c.name) for c in r.compliant]


def test_hanging_ankle_spring_rings_at_the_closed_form_frequency() -> None:
    """Root link fixed, legs in the air, everything but the ankles rigid: each foot is a pendulum on its spring.

    Closed form: ω² = (K + m g d) / I about the ankle pitch axis, with the mass m, the CoM distance d below
    the axis and the inertia I of everything below it (Pinocchio's inertias of the URDF links).
    """
    r = _robot()
    q = r.q_nominal.copy()
    data = r.model.createData()
    pin.forwardKinematics(r.model, data, q)
    leg = r.legs[0]
    jid = r.model.getJointId(leg.ankle_pitch)
    axis = data.oMi[jid]
    # Composite inertia of the subtree below the ankle pitch, about its axis (world y through its origin).
    mass, first_moment, inertia = 0.0, np.zeros(3), 0.0
    for j in range(jid, r.model.njoints):
        if jid not in r.model.supports[j]:
            continue
        body = data.oMi[j].act(r.model.inertias[j])
        rel = body.lever - axis.translation
        mass += body.mass
        first_moment += body.mass * rel
        inertia += body.inertia[1, 1] + body.mass * (rel[0] ** 2 + rel[2] ** 2)
    d_x, d_z = first_moment[0] / mass, first_moment[2] / mass
    k = next(c.stiffness for c in r.compliant if c.name == leg.ankle_pitch)
    gravity_stiffness = -mass * G * d_z  # the foot hangs below the axis: gravity adds stiffness
    omega = math.sqrt((k + gravity_stiffness) / inertia)
    assert abs(d_x) < 1e-3  # the foot's CoM is under the axis in this posture: no static torque to speak of
    motors = np.array(q[7:])
    ankle = r.joint_names.index(leg.ankle_pitch)
    kicked = motors.copy()
    kicked[ankle] += 0.02
    rest = np.zeros(len(r.compliant))
    rest[[c.name for c in r.compliant].index(leg.ankle_pitch)] = -0.02
    held, planned = _hold(kicked, rest, q, 0.5, rate=20000.0)
    # Knee springs and servos made rigid (and the step small enough for them): only the ankle spring is left.
    scale = np.array([1.0 if "ankle" in c.name else 1e4 for c in r.compliant])
    rigid = dataclasses.replace(r.simulation, spring_damping=0.0, servo_kp=1e6, servo_kd=100.0)
    res = simulate(r, held, planned, settings=rigid, fixed_base=True, stiffness_scale=scale, timestep=0.00005)
    column = [c.name for c in r.compliant].index(leg.ankle_pitch)
    simulated = _zero_crossing_frequency(res.t, res.deflection[:, column])
    assert simulated == pytest.approx(omega / (2 * math.pi), rel=0.01)


def test_an_undamped_drop_loses_energy_only_at_the_contact() -> None:
    """No damping anywhere, motors still: in the air the mechanical energy stays; the impact takes some."""
    d, r = _design(), _robot()
    undamped = dataclasses.replace(r.simulation, spring_damping=0.0, servo_kd=0.0)
    em = build_elastic_model(r, 0.0002, settings=undamped)
    m = em.model
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    # Runge-Kutta, so that what is left in the air is the model's, not the first-order Euler drift of a fall.
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(m)
    q = d.refs.q[0]
    data.qpos[0:3], data.qpos[3:7] = q[0:3] + np.array([0.0, 0.0, 0.05]), [q[6], q[3], q[4], q[5]]
    data.qpos[em.qpos_index] = q[7:]
    n = len(em.joint_names)
    data.ctrl[:n] = q[7:]  # the links start on their motors: no spring is loaded
    gains = m.actuator_gainprm[:n, 0]
    energy, touching = [], []
    for _ in range(1500):  # 0.3 s: about 0.1 s of fall, then the impact and the bounce
        mujoco.mj_step(m, data)
        springs = 0.5 * np.sum(gains * (data.ctrl[:n] - data.qpos[em.qpos_index]) ** 2)
        energy.append(data.energy[0] + data.energy[1] + springs)
        touching.append(data.ncon > 0)
    energy_arr, touching_arr = np.array(energy), np.array(touching)
    first = int(np.argmax(touching_arr))
    assert first > 100  # it fell for a while
    in_air = energy_arr[:first]
    assert np.ptp(in_air) < 1e-3 * r.total_mass * G * 0.05  # < 0.1 % of the drop's potential energy
    assert energy_arr[-1] < in_air[-1] - 0.05 * r.total_mass * G * 0.05  # the contact took more than 5 % of it


def _sole_corner_heights(q: np.ndarray) -> np.ndarray:
    """Heights [m] of the four sole corners of each foot in the configuration ``q`` (Pinocchio), (n_legs·4,)."""
    r = _robot()
    data = r.model.createData()
    pin.framesForwardKinematics(r.model, data, q)
    (x0, x1), (y0, y1) = r.sole_x, r.sole_y
    corners = [np.array([x, y, 0.0]) for x in (x0, x1) for y in (y0, y1)]
    return np.array([float(data.oMf[leg.sole_frame_id].act(c)[2]) for leg in r.legs for c in corners])


def _lowest_sole_corner(q: np.ndarray) -> float:
    """Height [m] of the lowest sole corner of either foot in the configuration ``q`` (Pinocchio)."""
    return float(np.min(_sole_corner_heights(q)))


#: The stiff robot for the issue's validation: springs 1000× stiffer at their own damping ratio (c × √1000; with
#: c = 2 N m s/rad the stiff robot standing has a 389 Hz knee-and-ankle mode at ζ = 0.04, with c × √1000 at
#: ζ = 0.22, from MuJoCo's linearisation), servos 100× stiffer (3·10⁵ N m/rad, 300 N m s/rad), the robot's own
#: 5 ms contact, a 25 µs step (at 0.1 ms that damping diverges). Stiffer contacts (2 ms, 1 ms) rock the stiff
#: robot on its sole edges instead.
STIFF_SCALE = 1000.0
STIFF_STEP = 0.000025


def _stiff_settings() -> robot.SimulationSettings:
    s = _robot().simulation
    return dataclasses.replace(
        s, servo_kp=3e5, servo_kd=300.0, spring_damping=s.spring_damping * math.sqrt(STIFF_SCALE)
    )


def _corner_lift_before_first_lift_off(res: SimulationResult, planned: PlannedMotion) -> float:
    """Highest any sole corner gets [m] while the plan is in support, from the start to the first lift-off."""
    first = int(np.argmin(planned.in_contact))
    return max(float(np.max(_sole_corner_heights(res.q[k]))) for k in range(first) if planned.in_contact[k])


def _stiff_run(d: Design) -> tuple[SimulationResult, PlannedMotion]:
    """The issue's stiff robot playing ``d``'s link references, and the plan it should realise."""
    motors, planned = inputs_from_design(d, _robot(), "link")
    res = simulate(
        _robot(), motors, planned, timestep=STIFF_STEP, stiffness_scale=STIFF_SCALE, settings=_stiff_settings()
    )
    return res, planned


def _largest_zmp_step(d: Design, near_lift_off: bool) -> float:
    """Largest step of the true ZMP [m] between two support samples, within 5 ms of a lift-off or elsewhere."""
    dyn = d.dynamics
    lift_offs = np.array([ph.t_start for ph in d.plan.phases if ph.kind == "flight"])
    near = np.min(np.abs(dyn.t[:, None] - lift_offs[None, :]), axis=1) <= 0.005
    both = dyn.in_contact[1:] & dyn.in_contact[:-1] & (near[1:] == near_lift_off)
    return float(np.max(np.abs(np.diff(dyn.zmp_x_true))[both]))


@pytest.mark.parametrize("mode", ["upright", "given"])
def test_stiff_springs_meet_the_issues_numbers(mode: str) -> None:
    """Springs 1000× stiffer: the CoM within 5 mm of the plan and every flight within 10 ms of it.

    The issue's check, on the default preset as users get it (the trunk held upright by the designed L_y) and
    with the paper-literal L_y = 0 (``L_y_mode = "given"``, no knots: the trunk turns instead). Upright: CoM
    4.1 mm off, lift-offs within 1.0 ms, touch-downs −5.0, +5.6 and +8.2 ms; L_y = 0: 3.5 mm, lands 1.9, 4.7
    and 2.4 ms late (implicitfast: within 3.4 and 6.5 ms; RK4 lands within 3.8 ms but lifts off 15-20 ms early).

    Both plans' true ZMP moves without steps: the designed L_y is C¹ (:mod:`core.refs.rounded_profile`), and
    its ZMP's room tapers to nothing over the 40 ms before each lift-off, so the centre of pressure comes back
    towards the planned ZMP as the feet leave: the sole stays flat until it lifts off (the heel rises 5 µm).
    :func:`test_without_the_lift_off_taper_the_stiff_robot_rocks_onto_its_toe` shows what the taper mends.
    """
    r = _robot()
    d = design_hop(design_params(r, "default", None, (f"L_y_mode={mode}",)), r)
    assert d.verdict == ("feasible" if mode == "upright" else "feasible with warnings")  # L_y = 0: the trunk turns
    res, planned = _stiff_run(d)
    s = res.summary
    assert s.com_departure < 0.005
    assert len(s.flights) == len(s.planned_flights) == 3
    for (lo, td), (plo, ptd) in zip(s.flights, s.planned_flights, strict=True):
        assert abs(lo - plo) < 0.010
        assert abs(td - ptd) < 0.010
    assert _corner_lift_before_first_lift_off(res, planned) < 20e-6  # flat on the floor up to the first lift-off
    assert _largest_zmp_step(d, near_lift_off=True) < 0.015  # 10 mm designed (41 mm untapered), 0.1 mm L_y = 0
    assert _largest_zmp_step(d, near_lift_off=False) < 0.015


def test_without_the_lift_off_taper_the_stiff_robot_rocks_onto_its_toe(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the taper the designed ZMP stays near the toe up to the lift-offs; the nearly rigid robot rocks.

    With the taper off (the L_y program's full ZMP room up to each lift-off, l ramping to the flight's value up
    to the lift-off instant), the default design's true ZMP sits 15 mm from the toe edge as the feet leave (it no
    longer steps there: when l was held on the sample before the lift-off, it stepped 41 mm in the last
    millisecond), and moves by up to 18 mm a millisecond 30 ms before it. The stiff robot's centre of pressure runs
    on to the toe edge, the heel lifts 105 µm, and the robot pitches about its toe and lands 11.7, 4.0 and 11.1 ms
    late, the CoM 7.2 mm off the plan (held: 64 µm, 11.5, 11.0, 10.5 ms and 4.5 mm). Other integrators at the same
    step gave 5-43 mm of CoM departure: that plan was a chaotic one for a nearly rigid robot.
    """
    monkeypatch.setattr(am, "LIFT_OFF_TAPER_S", 0.0)
    r = _robot()
    untapered = design_hop(design_params(r, "default"), r)
    assert untapered.angular_momentum is not None and untapered.angular_momentum.lift_off_taper_s == 0.0
    assert _largest_zmp_step(untapered, near_lift_off=True) < 0.005  # no step as the feet leave
    assert untapered.dynamics.zmp_margin_min < 0.016  # but near the toe's edge
    assert _largest_zmp_step(untapered, near_lift_off=False) < 0.02
    res, planned = _stiff_run(untapered)
    assert _corner_lift_before_first_lift_off(res, planned) > 50e-6  # the heel lifts before the robot leaves
    late = [td - ptd for (_, td), (_, ptd) in zip(res.summary.flights, res.summary.planned_flights, strict=True)]
    assert max(late) > 0.008


def test_halving_the_time_step_changes_no_summary_figure_by_more_than_2_percent() -> None:
    """0.5 ms against 0.25 ms on the in-place hop (:data:`IN_PLACE`): every figure within 2 % of itself.

    Measured (with the lift-off taper of the L_y program): peak deflection 0.7 %, energy 0.7 %, ground forces
    1.5 % (5 ms means, :mod:`core.dynamics.sim_summary`), clearance 1.8 %, CoM departure 0.2 %, drift 0.3 mm,
    event times 0.25 ms. Some figures are not compared relative to themselves, each for its reason:

    * instants (lift-offs, touch-downs) are measured from an arbitrary origin, so they are held to 2 % of the
      scale that matters, the shortest simulated flight (~43 ms → 0.9 ms);
    * the time of the largest departure is an argmax, held to what it means: at the coarse run's instant, the
      fine run departs by at least 98 % of its largest departure;
    * the final CoM's x and z, and the drift (final x against the plan's), are positions in the world frame,
      whose origin is as arbitrary: they are held to 2 % of the motion's own extent, the planned CoM's
      largest range in x or z (28 mm → 0.56 mm). With the lift-off taper the in-place hop drifts by 1.2-1.5
      mm (7.2 mm without), 0.3 mm apart between the steps: relative to itself that is 24 %, while the 7.2 mm
      drift without the taper changed by 0.13 mm (2 %);
    * the final CoM's y is 0 up to rounding (the motion is sagittal and symmetric): floor 1 µm;
    * slip: no sole slides (friction 1.0, |f_x/f_z| < 0.05); what it measures is the soft contact's creep under
      load, about 0.3 mm, which changes by 10-20 % (40-60 µm) with the step: floor 0.1 mm, a tenth of the
      millimetres a slip that matters would have.
    """
    d, r = _in_place(), _robot()
    coarse_run, fine_run = (simulate_design(d, r, "link", timestep=dt) for dt in (0.0005, 0.00025))
    coarse, fine = coarse_run.summary, fine_run.summary
    assert len(coarse.flights) == len(fine.flights) == len(coarse.planned_flights)  # no bounce
    shortest = min(b - a for a, b in fine.flights)
    extent = float(np.max(np.ptp(inputs_from_design(d, r, "link")[1].com, axis=0)))  # [m]
    figures = {  # name: (coarse, fine, absolute floor)
        "peak deflection [rad]": (coarse.peak_deflection, fine.peak_deflection, 0.0),
        "peak energy [J]": (coarse.peak_energy, fine.peak_energy, 0.0),
        "peak ground force [N]": (coarse.peak_grf, fine.peak_grf, 0.0),
        "touch-down forces [N]": (coarse.touchdown_forces, fine.touchdown_forces, 0.0),
        "clearance [m]": (coarse.clearance, fine.clearance, 0.0),
        "CoM departure [m]": (coarse.com_departure, fine.com_departure, 0.0),
        "final CoM x, z [m]": (coarse.final_com[0::2], fine.final_com[0::2], 0.02 * extent),
        "drift [m]": (coarse.drift, fine.drift, 0.02 * extent),
        "final CoM y [m]": (coarse.final_com[1], fine.final_com[1], 1e-6),
        "slip [m]": (coarse.slip, fine.slip, 1e-4),
        "flight times [s]": (coarse.flights, fine.flights, 0.02 * shortest),
    }
    for name, (a, b, floor) in figures.items():
        rtol = 0.0 if name.endswith("times [s]") else 0.02
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=rtol, atol=floor, err_msg=name)
    # The time of the largest departure is an argmax: where the departure has a flat top (here just after a
    # touch-down), 0.1 % of change moves it by 5 ms. What must hold is that the coarse run's instant is one of
    # the fine run's largest departures, within the 2 % of the figures.
    _, planned = inputs_from_design(d, r, "link")
    plan = np.column_stack([np.interp(fine_run.t, planned.t, planned.com[:, i]) for i in range(2)])
    departure = np.linalg.norm(fine_run.com[:, [0, 2]] - plan, axis=1)
    assert np.interp(coarse.com_departure_time, fine_run.t, departure) >= 0.98 * fine.com_departure


def test_ground_force_peaks_are_5_ms_means() -> None:
    """A constant force stays; a one-step spike is spread over the window; a shorter run over what there is."""
    from core.dynamics.sim_summary import mean_force

    dt, window = 0.0005, 0.005
    force = np.full(100, 180.0)
    np.testing.assert_allclose(mean_force(force, dt, window), 180.0)
    force[50] += 500.0
    assert np.max(mean_force(force, dt, window)) == pytest.approx(180.0 + 500.0 * dt / window)
    np.testing.assert_allclose(mean_force(np.array([0.0, 30.0, 0.0]), dt, window), [15.0, 10.0, 15.0])
    assert simulate_design(_in_place(), _robot()).summary.force_window == _robot().simulation.contact_timeconst


def test_the_bundled_robot_documents_the_default_settings() -> None:
    """robot/compliant_biped/robot.toml writes out every default of [simulation]: the comments cannot drift."""
    assert _robot().simulation == robot.SimulationSettings()
    text = _robot().description_path.read_text()
    for name in SIMULATION_FIELDS:
        assert f"\n{name} = " in text


def test_chunks_change_nothing_and_a_cancel_stops_between_them(monkeypatch: pytest.MonkeyPatch) -> None:
    import core.dynamics.simulator as simulator

    d, r = _design(), _robot()
    asked: list[int] = []

    def second_time() -> bool:
        asked.append(1)
        return len(asked) > 1

    with pytest.raises(SimulationCancelled, match="the simulation was cancelled"):
        simulate_design(d, r, cancel=second_time)
    assert len(asked) == 2
    chunked = simulate_design(d, r)
    monkeypatch.setattr(simulator, "CHUNK_STEPS", 10**9)  # the whole motion in one call of the C rollout
    whole = simulate_design(d, r)
    assert chunked.summary == whole.summary
    np.testing.assert_array_equal(chunked.q, whole.q)


def test_the_worst_spring_of_a_symmetric_pair_is_the_first_in_the_robot_s_order() -> None:
    s = simulate_design(_in_place(), _robot(), "link").summary
    assert len(s.compliant_names) == 4
    allowed = (0.2, 0.2, 0.2, 0.2)
    tied = dataclasses.replace(s, peak_deflection=(0.1, 0.05, 0.1 * (1 + 1e-12), 0.05), max_deflection_allowed=allowed)
    assert tied.worst_spring() == 0  # left and right equal but for rounding: the first, whatever the rounding
    apart = dataclasses.replace(s, peak_deflection=(0.1, 0.05, 0.11, 0.05), max_deflection_allowed=allowed)
    assert apart.worst_spring() == 2


def test_two_flights_joined_by_a_brush_of_the_floor_are_one_flight() -> None:
    from core.dynamics.sim_summary import _flights

    t = np.arange(0.0, 1.0, 0.0005)
    airborne = ((t >= 0.2) & (t < 0.3)) | ((t >= 0.301) & (t < 0.45)) | ((t >= 0.7) & (t < 0.8))
    flights = _flights(t, airborne, min_duration=0.01, min_contact=0.002)
    assert [(round(float(t[a]), 4), round(float(t[b]), 4)) for a, b in flights] == [(0.2, 0.45), (0.7, 0.8)]
    # A touch longer than min_contact separates two flights.
    assert len(_flights(t, airborne, min_duration=0.01, min_contact=0.0005)) == 3
