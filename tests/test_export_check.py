"""The independent check of an exported motion (core/export_check.py), on the rendered bytes: a clean export passes,
each kind of wrong file is refused with its own message, listed limit excursions are warnings (refused with strict).

Fast (one 1-hop one_hop at 100 Hz for the module): the selection `make mutate` runs against core/export_check.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import robot
from core.defaults import design_params
from core.export import render_export
from core.export_check import (
    POSITION_TOLERANCE,
    VELOCITY_TOLERANCE,
    MotionCheck,
    UnsafeMotion,
    check_motion,
    verify_export,
)
from core.pipeline import Design, design_hop
from core.refs.joint_limits import LimitViolation

RATE = 200.0  # the rate of ``one_hop`` (conftest.py)


def _tampered(
    files: dict[str, bytes], row: int, column: int | str, value: float | str, name: str = "refs.csv"
) -> dict[str, bytes]:
    """``files`` with one field of ``name`` (data ``row``, ``column`` by index or header) replaced by ``value``."""
    lines = files[name].decode().splitlines()
    index = column if isinstance(column, int) else lines[0].split(",").index(column)
    fields = lines[row + 1].split(",")
    fields[index] = value if isinstance(value, str) else repr(value)
    lines[row + 1] = ",".join(fields)
    return {**files, name: ("\n".join(lines) + "\n").encode()}


def _tampered_refs(files: dict[str, bytes], row: int, column: int, value: float) -> dict[str, bytes]:
    return _tampered(files, row, column, value)


def test_the_exported_motion_passes_its_own_check(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    result = verify_export(one_hop.refs, one_hop.dynamics, biped, one_hop_files, strict=True)
    assert result.failures == () and result.excursions == ()
    assert result.step_ratio_max < 1.0 and result.com_error_max < 1e-9 and result.sole_error_max < 1e-9
    # The largest step over velocity limit × dt, recomputed here from the references themselves.
    steps = np.abs(np.diff(one_hop.refs.joint_positions, axis=0))
    expected = np.max(steps / (np.asarray(biped.velocity_limit) / RATE))
    assert result.step_ratio_max == pytest.approx(expected, rel=1e-9) and expected > 0.1
    assert 0.0 < result.velocity_mismatch_max < VELOCITY_TOLERANCE


def test_a_jump_the_velocity_column_does_not_show_is_refused(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    j = biped.joint_names.index("l_hip_pitch")
    k = len(one_hop.refs) // 2
    limit = float(biped.velocity_limit[j])
    bad = _tampered_refs(one_hop_files, k, 1 + j, float(one_hop.refs.joint_positions[k, j]) + 2.0 * limit / RATE)
    failures = check_motion(one_hop.refs, one_hop.dynamics, biped, bad).failures
    written = one_hop.refs.joint_positions[:, j].copy()
    written[k] += 2.0 * limit / RATE
    steps = np.abs(np.diff(written))
    worst = int(np.argmax(steps))
    assert worst in (k - 1, k)
    assert failures[0] == (
        f"l_hip_pitch moves {steps[worst]:.4g} rad in one {1 / RATE:g} s step at t = {one_hop.refs.t[worst]:.4g} s, "
        f"{steps[worst] * RATE / limit:.3g} times its velocity limit {limit:g} rad/s × dt"
    )
    with pytest.raises(UnsafeMotion, match=r"^the exported motion fails its independent check: l_hip_pitch"):
        verify_export(one_hop.refs, one_hop.dynamics, biped, bad)


def _knee_column(design: Design, biped: robot.Robot) -> tuple[int, int, np.ndarray]:
    """The joint count, l_knee_pitch's index and the phase per sample at the export rate."""
    return len(biped.joint_names), biped.joint_names.index("l_knee_pitch"), design.plan.sample(RATE).phase


def test_a_velocity_column_that_disagrees_with_the_positions_is_refused(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    n, j, phase = _knee_column(one_hop, biped)
    steady = np.convolve(np.r_[0, np.diff(phase) != 0], np.ones(9), "same") == 0  # 4 samples from a phase change
    k = int(np.argmax(np.where(steady, np.abs(one_hop.refs.joint_velocities[:, j]), 0.0)))
    bad = _tampered_refs(one_hop_files, k, 1 + n + j, 0.0)
    with pytest.raises(UnsafeMotion, match=r"l_knee_pitch's velocity column does not match its positions"):
        verify_export(one_hop.refs, one_hop.dynamics, biped, bad)


def test_nan_and_a_wrong_com_are_refused(one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]) -> None:
    with pytest.raises(UnsafeMotion, match=r"refs\.csv holds 1 non-finite number"):
        verify_export(one_hop.refs, one_hop.dynamics, biped, _tampered_refs(one_hop_files, 3, 2, float("nan")))
    shifted = dataclasses.replace(one_hop.refs, q=one_hop.refs.q + np.r_[0.001, np.zeros(one_hop.refs.q.shape[1] - 1)])
    assert check_motion(shifted, one_hop.dynamics, biped, one_hop_files).com_error_max == pytest.approx(0.001, rel=1e-6)
    with pytest.raises(UnsafeMotion, match=r"the CoM by forward kinematics is 0\.001 m from the plan"):
        verify_export(shifted, one_hop.dynamics, biped, one_hop_files)


def test_an_unlisted_limit_excursion_is_refused_and_strict_refuses_listed_ones(biped: robot.Robot) -> None:
    slow = dataclasses.replace(biped, velocity_limit=np.asarray(biped.velocity_limit) * 0.6)  # limits the hops break
    # 1 kHz: against limits 0.6× as fast, 200 Hz samples would be too coarse for the check's 10 % of the limit.
    fast = design_hop(design_params(slow, "default", None, ["hops=1"]), slow, rate_hz=1000.0)
    assert any(v.kind == "velocity" for v in fast.refs.limit_violations)
    one_hop_files = render_export(fast.plan, fast.refs, fast.dynamics, slow, version="test")
    assert verify_export(fast.refs, fast.dynamics, slow, one_hop_files).excursions  # listed: a warning
    with pytest.raises(UnsafeMotion, match=r"^--strict: \w+ velocity beyond its limit"):
        verify_export(fast.refs, fast.dynamics, slow, one_hop_files, strict=True)
    hidden = dataclasses.replace(fast.refs, limit_violations=())
    with pytest.raises(UnsafeMotion, match=r"times its velocity limit .* rad/s × dt|leaves its limit but no velocity"):
        verify_export(hidden, fast.dynamics, slow, one_hop_files)


def _failures(one_hop: Design, biped: robot.Robot, files: dict[str, bytes]) -> tuple[str, ...]:
    return check_motion(one_hop.refs, one_hop.dynamics, biped, files).failures


def test_a_row_with_a_missing_field_cannot_be_read_back(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    for name in ("refs.csv", "plan.csv"):
        lines = one_hop_files[name].decode().splitlines()
        lines[5] = lines[5].rsplit(",", 1)[0]
        bad = {**one_hop_files, name: ("\n".join(lines) + "\n").encode()}
        with pytest.raises(UnsafeMotion) as error:
            verify_export(one_hop.refs, one_hop.dynamics, biped, bad)
        assert str(error.value) == (
            f"the export cannot be read back for its check: {name}: a row's field count differs from the header's"
        )


def test_a_wrong_header_is_named(one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]) -> None:
    lines = one_hop_files["refs.csv"].decode().splitlines()
    lines[0] = lines[0].replace("l_hip_roll,", "left_hip_roll,", 1)
    bad = {**one_hop_files, "refs.csv": ("\n".join(lines) + "\n").encode()}
    assert _failures(one_hop, biped, bad) == (
        "refs.csv header ['time', 'l_hip_yaw', 'left_hip_roll']... is not time, the joints, <joint>_vel",
    )


def test_non_finite_plan_fields_are_refused_but_the_zmp_may_be_empty_in_flight(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    phases = [line.split(",")[1] for line in one_hop_files["plan.csv"].decode().splitlines()[1:]]
    flight = phases.index("flight")
    assert _failures(one_hop, biped, _tampered(one_hop_files, flight, "zmp_x", "", "plan.csv")) == ()
    assert _failures(one_hop, biped, _tampered(one_hop_files, flight, "zmp_x_true", "", "plan.csv")) == ()
    assert _failures(one_hop, biped, _tampered(one_hop_files, flight, "zmp_x", "inf", "plan.csv")) == (
        "plan.csv column zmp_x holds non-finite numbers",
    )
    assert _failures(one_hop, biped, _tampered(one_hop_files, 3, "grf_z", "", "plan.csv")) == (
        "plan.csv column grf_z holds non-finite numbers",
    )
    assert _failures(one_hop, biped, _tampered(one_hop_files, 3, "grf_x", "-inf", "plan.csv")) == (
        "plan.csv column grf_x holds non-finite numbers",
    )


def test_the_time_column_must_start_at_zero_with_the_rate_s_step(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    message = f"the time column is not uniform from 0 with step {1 / RATE:g} s"
    assert _failures(one_hop, biped, _tampered(one_hop_files, 0, 0, 1e-12)) == (message,)
    k = 50
    t = float(one_hop.refs.t[k])
    assert _failures(one_hop, biped, _tampered(one_hop_files, k, 0, t + 1e-6)) == (message,)
    # Within the tolerance (1e-9 of the motion's length, at least 1e-9 s): the same time.
    duration = float(one_hop.refs.t[-1])
    assert 1.0 < duration < 1.99  # (so that the tolerance is the motion's length, not the 1 s floor, nor 2 s)
    assert _failures(one_hop, biped, _tampered(one_hop_files, k, 0, t + 0.998e-9 * duration)) == ()
    assert _failures(one_hop, biped, _tampered(one_hop_files, k, 0, t + 1.002e-9 * duration)) == (message,)


def test_files_of_different_lengths_are_refused_before_any_other_check(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    n = len(one_hop.refs)
    short_plan = {**one_hop_files, "plan.csv": b"\n".join(one_hop_files["plan.csv"].split(b"\n")[:-2]) + b"\n"}
    assert check_motion(one_hop.refs, one_hop.dynamics, biped, short_plan) == MotionCheck(
        (f"refs.csv has {n} rows, plan.csv {n - 1}, the references {n}",), (), np.inf, np.inf, np.inf, np.inf
    )
    short_refs = {**one_hop_files, "refs.csv": b"\n".join(one_hop_files["refs.csv"].split(b"\n")[:-2]) + b"\n"}
    assert check_motion(one_hop.refs, one_hop.dynamics, biped, short_refs).failures == (
        f"refs.csv has {n - 1} rows, plan.csv {n}, the references {n}",
    )
    assert check_motion(
        dataclasses.replace(one_hop.refs, t=one_hop.refs.t[:-1]), one_hop.dynamics, biped, one_hop_files
    ).failures[-1] == (f"refs.csv has {n} rows, plan.csv {n}, the references {n - 1}")


def test_a_sole_away_from_the_plan_is_refused_and_the_com_tolerance_is_10_micrometres(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    foot = float(one_hop_files["plan.csv"].decode().splitlines()[11].split(",")[7])
    bad = _tampered(one_hop_files, 10, "foot_x", foot + 0.002, "plan.csv")
    result = check_motion(one_hop.refs, one_hop.dynamics, biped, bad)
    assert result.sole_error_max == pytest.approx(0.002, rel=1e-6)
    assert result.failures == ("a sole by forward kinematics is 0.002 m from the plan (at most 1e-05 m)",)
    base = np.zeros(one_hop.refs.q.shape[1])
    for shift, refused in ((0.8 * POSITION_TOLERANCE, False), (1.2 * POSITION_TOLERANCE, True)):
        base[2] = shift  # the base (and so the CoM and the soles) raised
        moved = dataclasses.replace(one_hop.refs, q=one_hop.refs.q + base)
        result = check_motion(moved, one_hop.dynamics, biped, one_hop_files)
        assert result.com_error_max == pytest.approx(shift, rel=1e-6)
        assert result.sole_error_max == pytest.approx(shift, rel=1e-6)
        assert bool(result.failures) is refused, result.failures


def test_a_position_beyond_a_limit_must_be_listed(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    j = biped.joint_names.index("l_knee_pitch")
    peak = float(np.max(one_hop.refs.joint_positions[:, j]))
    upper = np.asarray(biped.upper, dtype=float).copy()
    upper[j] = peak - 0.01
    narrow = dataclasses.replace(biped, upper=upper)
    result = check_motion(one_hop.refs, one_hop.dynamics, narrow, one_hop_files)
    assert result.excursions == ("l_knee_pitch position beyond its limit",)
    assert result.failures == ("l_knee_pitch position leaves its limit but no position violation is listed",)
    low = float(np.min(one_hop.refs.joint_positions[:, j]))
    lower = np.asarray(biped.lower, dtype=float).copy()
    lower[j] = low + 0.01
    result = check_motion(one_hop.refs, one_hop.dynamics, dataclasses.replace(biped, lower=lower), one_hop_files)
    assert result.excursions == ("l_knee_pitch position beyond its limit",)
    upper = upper.copy()
    upper[j] = peak  # exactly at the limit: within it
    assert (
        check_motion(one_hop.refs, one_hop.dynamics, dataclasses.replace(biped, upper=upper), one_hop_files).excursions
        == ()
    )
    listed = dataclasses.replace(
        one_hop.refs, limit_violations=(LimitViolation("l_knee_pitch", 0.5, peak, peak - 0.01, "position", 0.4, 0.6),)
    )
    result = check_motion(listed, one_hop.dynamics, narrow, one_hop_files)
    assert result.failures == () and result.excursions == ("l_knee_pitch position beyond its limit",)
    with pytest.raises(UnsafeMotion) as error:
        verify_export(listed, one_hop.dynamics, narrow, one_hop_files, strict=True)
    assert str(error.value) == (
        "--strict: l_knee_pitch position beyond its limit (1 limit excursion(s) in all; see `hop-designer check`)"
    )
    # A listed velocity violation does not cover a position excursion.
    other = dataclasses.replace(
        listed, limit_violations=(dataclasses.replace(listed.limit_violations[0], kind="velocity"),)
    )
    assert check_motion(other, one_hop.dynamics, narrow, one_hop_files).failures == (
        "l_knee_pitch position leaves its limit but no position violation is listed",
    )


def test_a_velocity_beyond_its_limit_is_an_excursion_at_the_limit_is_not(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    j = biped.joint_names.index("l_knee_pitch")
    written = np.array(
        [
            float(line.split(",")[1 + len(biped.joint_names) + j])
            for line in one_hop_files["refs.csv"].decode().splitlines()[1:]
        ]
    )
    peak = float(np.max(np.abs(written)))
    limits = np.asarray(biped.velocity_limit, dtype=float).copy()
    limits[j] = peak
    assert (
        "l_knee_pitch velocity beyond its limit"
        not in check_motion(
            one_hop.refs, one_hop.dynamics, dataclasses.replace(biped, velocity_limit=limits), one_hop_files
        ).excursions
    )
    limits[j] = peak * 0.999
    assert (
        "l_knee_pitch velocity beyond its limit"
        in check_motion(
            one_hop.refs, one_hop.dynamics, dataclasses.replace(biped, velocity_limit=limits), one_hop_files
        ).excursions
    )


def test_torques_beyond_the_effort_limit_need_a_warning_and_must_be_finite(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    j = biped.joint_names.index("l_knee_pitch")
    peak = float(np.max(np.abs(one_hop.dynamics.joint_torques[:, j])))
    effort = np.asarray(biped.effort_limit, dtype=float).copy()
    effort[j] = 10.0
    assert peak > 10.0
    weak = dataclasses.replace(biped, effort_limit=effort)
    result = check_motion(one_hop.refs, one_hop.dynamics, weak, one_hop_files)
    assert result.excursions == ("l_knee_pitch torque beyond its effort limit 10 N m",)
    assert result.failures == ("l_knee_pitch needs more torque than its 10 N m but no warning says so",)
    warned = dataclasses.replace(one_hop.dynamics, warnings=("l_knee_pitch needs 17.5 N m, beyond its 10 N m",))
    result = check_motion(one_hop.refs, warned, weak, one_hop_files)
    assert result.failures == () and result.excursions == ("l_knee_pitch torque beyond its effort limit 10 N m",)
    effort[j] = peak  # exactly at the limit: within it
    assert (
        check_motion(
            one_hop.refs, one_hop.dynamics, dataclasses.replace(biped, effort_limit=effort), one_hop_files
        ).excursions
        == ()
    )
    torques = np.array(one_hop.dynamics.joint_torques, dtype=float)
    torques[7, 3] = np.nan
    broken = dataclasses.replace(one_hop.dynamics, joint_torques=torques)
    assert check_motion(one_hop.refs, broken, biped, one_hop_files).failures == (
        "the joint torques of the true-dynamics check are not finite",
    )


def test_a_spring_beyond_its_allowed_deflection_is_an_excursion(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    dyn = one_hop.dynamics
    peak = np.array(dyn.max_abs_deflection, dtype=float)
    allowed = np.array(dyn.max_deflection_allowed, dtype=float)
    assert np.all(peak < allowed)
    at_limit = dataclasses.replace(dyn, max_deflection_allowed=peak.copy())
    assert check_motion(one_hop.refs, at_limit, biped, one_hop_files).excursions == ()
    allowed[0] = 0.1
    peak[2] = np.nan
    bad = dataclasses.replace(dyn, max_deflection_allowed=allowed, max_abs_deflection=peak)
    result = check_motion(one_hop.refs, bad, biped, one_hop_files)
    assert result.failures == ()
    assert result.excursions == (
        f"l_ankle_pitch deflection {peak[0]:.4g} rad beyond its allowed 0.1 rad",
        f"r_ankle_pitch deflection nan rad beyond its allowed {allowed[2]:.4g} rad",
    )


def test_the_refusal_names_the_first_problem_and_counts_them_all(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    bad = _tampered(_tampered(one_hop_files, 3, 2, float("nan")), 4, "com_x", "", "plan.csv")
    with pytest.raises(UnsafeMotion) as error:
        verify_export(one_hop.refs, one_hop.dynamics, biped, bad)
    assert str(error.value).startswith(
        "the exported motion fails its independent check: refs.csv holds 1 non-finite number(s) ("
    )
    failures = _failures(one_hop, biped, bad)
    assert failures[:2] == ("refs.csv holds 1 non-finite number(s)", "plan.csv column com_x holds non-finite numbers")
    assert str(error.value).endswith(f" ({len(failures)} problem(s) in all)")


def test_velocity_samples_off_at_a_phase_change_are_refused_within_the_wider_tolerance(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    # Across a phase change the step's mean velocity must lie between its two sampled velocities, within half
    # the velocity limit: both samples shifted by 0.3 of the limit pass, by 0.7 they do not.
    n, j, phase = _knee_column(one_hop, biped)
    k = int(np.flatnonzero(np.diff(phase) != 0)[0]) + 1  # the first sample after the first phase change
    v = one_hop.refs.joint_velocities[:, j]
    limit = float(biped.velocity_limit[j])
    assert abs(v[k] - v[k - 1]) < 0.1 * limit  # a smooth change (rest to start-up)
    for offset, refused in ((0.3 * limit, False), (0.7 * limit, True)):
        bad = _tampered(
            _tampered(one_hop_files, k - 1, 1 + n + j, float(v[k - 1]) + offset), k, 1 + n + j, float(v[k]) + offset
        )
        failures = _failures(one_hop, biped, bad)
        mismatch = [f for f in failures if f.startswith("l_knee_pitch's velocity column does not match its positions")]
        assert bool(mismatch) is refused, failures


def test_a_step_within_2_percent_of_velocity_limit_times_dt_passes(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    j = biped.joint_names.index("l_hip_pitch")
    k = 10  # at rest: the neighbouring steps are zero
    assert np.ptp(one_hop.refs.joint_positions[k - 1 : k + 2, j]) < 1e-9
    limit = float(biped.velocity_limit[j])
    for ratio, refused in ((1.01, False), (1.03, True)):
        bad = _tampered(one_hop_files, k, 1 + j, float(one_hop.refs.joint_positions[k, j]) + ratio * limit / RATE)
        moves = [f for f in _failures(one_hop, biped, bad) if f.startswith("l_hip_pitch moves ")]
        assert bool(moves) is refused, moves


def test_a_velocity_column_off_names_the_step_its_mean_and_both_samples(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    n = len(biped.joint_names)
    j = biped.joint_names.index("l_knee_pitch")
    k = 20  # at rest, away from the ends and from any phase change
    positions = one_hop.refs.joint_positions[:, j]
    bad = _tampered(one_hop_files, k, 1 + n + j, 3.0)  # the velocity column says 3 rad/s where nothing moves
    failures = [f for f in _failures(one_hop, biped, bad) if "velocity column" in f]
    step = k - 1  # the first step whose quadrature reads the bad sample with weight 13/24
    mean = (positions[step + 1] - positions[step]) * RATE
    v = one_hop.refs.joint_velocities[:, j]
    assert failures == [
        f"l_knee_pitch's velocity column does not match its positions at t = {one_hop.refs.t[step]:.4g} s: the step's "
        f"mean velocity is {mean:.4g} rad/s, the column reads {v[step]:.4g} and 3 rad/s (at {RATE:g} Hz the samples are "
        "too coarse for this motion: raise --rate)"
    ]


def test_header_only_and_two_row_files_are_refused_by_their_lengths(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    n = len(one_hop.refs)
    lines = one_hop_files["refs.csv"].split(b"\n")
    header_only = {**one_hop_files, "refs.csv": lines[0] + b"\n"}
    assert _failures(one_hop, biped, header_only) == (
        f"the time column is not uniform from 0 with step {1 / RATE:g} s",
        f"refs.csv has 0 rows, plan.csv {n}, the references {n}",
    )
    two_rows = {**one_hop_files, "refs.csv": b"\n".join(lines[:3]) + b"\n"}  # two samples, 0 and 1/rate: uniform
    assert _failures(one_hop, biped, two_rows) == (f"refs.csv has 2 rows, plan.csv {n}, the references {n}",)


def test_a_position_at_its_lower_limit_is_within_it(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    lower = np.min(one_hop.refs.joint_positions, axis=0)
    upper = np.max(one_hop.refs.joint_positions, axis=0)
    tight = dataclasses.replace(biped, lower=lower, upper=upper)  # every joint touches both its limits
    assert check_motion(one_hop.refs, one_hop.dynamics, tight, one_hop_files).excursions == ()


def test_each_joint_s_torque_is_held_against_its_own_effort_limit(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    peaks = np.max(np.abs(one_hop.dynamics.joint_torques), axis=0)
    assert peaks.min() < 1.0 < peaks.max()  # some joints carry (almost) nothing, some a lot
    exact = dataclasses.replace(biped, effort_limit=peaks)  # every joint at exactly its own peak
    assert check_motion(one_hop.refs, one_hop.dynamics, exact, one_hop_files).excursions == ()


def test_springs_and_their_deflections_must_pair_up(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    dyn = dataclasses.replace(one_hop.dynamics, compliant_names=one_hop.dynamics.compliant_names[:-1])
    with pytest.raises(UnsafeMotion, match=r"^the export cannot be read back for its check: zip"):
        verify_export(one_hop.refs, dyn, biped, one_hop_files)


def _every_joint(
    files: dict[str, bytes], positions: np.ndarray, velocities: np.ndarray, phases: list[str]
) -> dict[str, bytes]:
    """``files`` with every joint's position and velocity column replaced, and plan.csv's phase column."""
    refs = files["refs.csv"].decode().splitlines()
    n = (len(refs[0].split(",")) - 1) // 2
    for r in range(len(refs) - 1):
        fields = refs[r + 1].split(",")
        fields[1 : 1 + n] = [repr(float(positions[r]))] * n
        fields[1 + n :] = [repr(float(velocities[r]))] * n
        refs[r + 1] = ",".join(fields)
    plan = files["plan.csv"].decode().splitlines()
    for r in range(len(plan) - 1):
        fields = plan[r + 1].split(",")
        fields[1] = phases[r]
        plan[r + 1] = ",".join(fields)
    return {**files, "refs.csv": ("\n".join(refs) + "\n").encode(), "plan.csv": ("\n".join(plan) + "\n").encode()}


def test_the_velocity_quadrature_is_exact_for_a_cubic(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    t = np.asarray(one_hop.refs.t)
    files = _every_joint(one_hop_files, 0.1 * t**3 - 0.2 * t**2, 0.3 * t**2 - 0.4 * t, ["support"] * len(t))
    slow = dataclasses.replace(biped, velocity_limit=np.ones(len(biped.joint_names)))
    result = check_motion(one_hop.refs, one_hop.dynamics, slow, files)
    assert result.velocity_mismatch_max < 1e-9  # dt·(v₀+v₁)/2 − dt·(v₋₁ − v₀ − v₁ + v₂)/24 integrates a quadratic v
    assert not [f for f in result.failures if "velocity column" in f]


def test_a_kink_at_a_phase_change_is_masked_two_steps_either_side_and_bounded_there(
    one_hop: Design, biped: robot.Robot, one_hop_files: dict[str, bytes]
) -> None:
    # Every joint moves at -1.5 rad/s, then (between samples c and c+1, where the phase changes) at +1.5 rad/s.
    # Beside the kink the 4-point quadrature is off by |Δv|/24 = 0.125 of the 1 rad/s limit (steps c-1 and c+1):
    # masked (two steps either side of the change), they pass; elsewhere the linear motion is exact.
    t = np.asarray(one_hop.refs.t)
    c = 60
    tk = t[c] + 0.5 / RATE
    v1, v2 = -1.5, 1.5
    positions = np.where(t <= tk, v1 * t, v1 * tk + v2 * (t - tk))
    velocities = np.where(t <= tk, v1, v2)
    phases = ["support" if r <= c else "flight" for r in range(len(t))]
    slow = dataclasses.replace(biped, velocity_limit=np.ones(len(biped.joint_names)))

    def column_failures(velocity: np.ndarray, phase: list[str]) -> list[str]:
        files = _every_joint(one_hop_files, positions, velocity, phase)
        return [f for f in _failures(one_hop, slow, files) if "velocity column" in f]

    assert column_failures(velocities, phases) == []
    masked = check_motion(
        one_hop.refs, one_hop.dynamics, slow, _every_joint(one_hop_files, positions, velocities, phases)
    )
    assert masked.velocity_mismatch_max < 1e-9  # the unmasked steps are exact
    assert column_failures(velocities, ["support"] * len(t))  # the same kink without a phase change is refused
    # The step across the kink has a mean velocity of 0: with both its samples raised by 1.9 (so [0.4, 3.4] rad/s)
    # that is 0.4 of the limit outside them, within the 0.5 allowed; raised by 2.1, 0.6 outside: refused.
    for shift, refused in ((1.9, False), (2.1, True)):
        shifted = velocities.copy()
        shifted[[c, c + 1]] += shift
        assert bool(column_failures(shifted, phases)) is refused, shift
