"""Joint limit violations: every stretch beyond a position or velocity limit reported, with its worst sample.

Against hand-made signals on the real robot's limits, and against a plain loop over the samples (an independent
reading of "a stretch beyond a limit") for random signals.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import robot
from core.refs.joint_limits import LimitViolation, find_limit_violations, find_torque_violations

RATE = 100.0  # [Hz]


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


def _still(biped: robot.Robot, n: int = 12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n samples at mid-range, not moving: inside every limit."""
    t = np.arange(n) / RATE
    q = np.tile(0.5 * (np.asarray(biped.lower) + np.asarray(biped.upper)), (n, 1))
    return t, q, np.zeros_like(q)


def test_inside_every_limit_nothing_is_reported(biped: robot.Robot) -> None:
    t, q, v = _still(biped)
    assert find_limit_violations(biped, t, q, v) == ()
    # Exactly at the limits (and within the rounding slack) is not beyond them.
    at = np.tile(np.asarray(biped.upper), (len(t), 1))
    speed = np.tile(np.asarray(biped.velocity_limit), (len(t), 1))
    assert find_limit_violations(biped, t, at, -speed) == ()
    assert find_limit_violations(biped, t, np.tile(np.asarray(biped.lower), (len(t), 1)) - 1e-10, speed) == ()
    knee = biped.joint_names.index("l_knee_pitch")
    assert biped.lower[knee] == 0.0
    q[:, knee] = -1e-9  # exactly the rounding slack below the knee's lower limit 0: still not beyond it
    assert find_limit_violations(biped, t, q, v) == ()
    q[:, knee] = -2e-9
    assert len(find_limit_violations(biped, t, q, v)) == 1


def test_above_the_upper_position_limit_is_one_stretch_with_its_worst_sample(biped: robot.Robot) -> None:
    t, q, v = _still(biped)
    j = biped.joint_names.index("l_knee_pitch")
    upper = float(biped.upper[j])
    q[3:6, j] = upper + np.array([0.01, 0.03, 0.02])
    (found,) = _positions(find_limit_violations(biped, t, q, v))
    assert found == LimitViolation(
        joint="l_knee_pitch", time=t[4], value=upper + 0.03, limit=upper, kind="position", start=t[3], end=t[5]
    )
    assert str(found) == (
        f"l_knee_pitch position {upper + 0.03:.4f} rad beyond its limit {upper:.4f} rad at t = 0.040 s "
        "(from 0.030 s to 0.050 s)"
    )


def test_below_the_lower_position_limit_names_the_lower_limit(biped: robot.Robot) -> None:
    t, q, v = _still(biped)
    j = biped.joint_names.index("r_hip_pitch")
    lower = float(biped.lower[j])
    q[7, j] = lower - 0.2
    (found,) = _positions(find_limit_violations(biped, t, q, v))
    assert (found.joint, found.kind, found.limit, found.value) == ("r_hip_pitch", "position", lower, lower - 0.2)
    assert found.time == found.start == found.end == t[7]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_velocity_beyond_its_limit_either_way_names_the_signed_limit(biped: robot.Robot, sign: float) -> None:
    t, q, v = _still(biped)
    j = biped.joint_names.index("l_ankle_pitch")
    limit = float(biped.velocity_limit[j])
    v[2:4, j] = sign * (limit + np.array([0.5, 0.25]))
    (found,) = find_limit_violations(biped, t, q, v)
    assert found == LimitViolation("l_ankle_pitch", t[2], sign * (limit + 0.5), sign * limit, "velocity", t[2], t[3])
    assert f"beyond its limit {sign * limit:.4f} rad/s" in str(found)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_torque_beyond_its_effort_limit_is_one_stretch_named_with_the_signed_limit(
    biped: robot.Robot, sign: float
) -> None:
    t = np.arange(12) / RATE
    torques = np.zeros((12, len(biped.joint_names)))
    j = biped.joint_names.index("l_knee_pitch")
    limit = float(biped.effort_limit[j])
    torques[5:8, j] = sign * (limit + np.array([1.0, 3.0, 0.5]))
    torques[9, j] = sign * limit  # at the limit: not beyond it
    (found,) = find_torque_violations(biped, t, torques)
    assert found == LimitViolation("l_knee_pitch", t[6], sign * (limit + 3.0), sign * limit, "torque", t[5], t[7])
    assert found.unit == "N m" and f"beyond its limit {sign * limit:.4f} N m" in str(found)
    assert find_torque_violations(biped, t, np.zeros_like(torques)) == ()


def test_separate_stretches_and_joints_are_reported_apart_in_time_order(biped: robot.Robot) -> None:
    t, q, v = _still(biped)
    knee, hip = biped.joint_names.index("l_knee_pitch"), biped.joint_names.index("l_hip_pitch")
    q[[1, 2, 8], knee] = biped.upper[knee] + 0.1  # two stretches: samples 1-2 and 8
    q[5, hip] = biped.lower[hip] - 0.1
    v[5, hip] = 2.0 * biped.velocity_limit[hip]
    found = find_limit_violations(biped, t, q, v)
    assert [(f.joint, f.kind, f.start, f.end) for f in _positions(found)] == [
        ("l_knee_pitch", "position", t[1], t[2]),
        ("l_hip_pitch", "position", t[5], t[5]),
        ("l_knee_pitch", "position", t[8], t[8]),
    ]
    hip_speed = [f for f in found if f.joint == "l_hip_pitch" and f.kind == "velocity"]
    assert [(f.start, f.end) for f in hip_speed] == [(t[4], t[6])]  # the sampled 2× and the steps into and out of it


def _positions(found: tuple[LimitViolation, ...]) -> list[LimitViolation]:
    """The position violations (a synthetic jump to a limit also breaks the speed limit between the samples)."""
    return [f for f in found if f.kind == "position"]


def _speeds_by_loop(t: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per sample and joint, the fastest of the sampled velocity and the mean velocities of the steps beside it."""
    out = v.copy()
    for k in range(len(t)):
        for j in range(q.shape[1]):
            for a, b in ((k - 1, k), (k, k + 1)):
                if 0 <= a and b < len(t):
                    step = (q[b, j] - q[a, j]) / (t[b] - t[a])
                    if abs(step) > abs(out[k, j]):
                        out[k, j] = step
    return out


def _by_loop(biped: robot.Robot, t: np.ndarray, q: np.ndarray, v: np.ndarray) -> set[tuple[str, str, float, float]]:
    """(joint, kind, start, end) of every stretch beyond a limit, sample by sample."""
    out = set()
    v = _speeds_by_loop(t, q, v)
    for j, name in enumerate(biped.joint_names):
        for kind, beyond in (
            ("position", [q[k, j] > biped.upper[j] + 1e-9 or q[k, j] < biped.lower[j] - 1e-9 for k in range(len(t))]),
            ("velocity", [abs(v[k, j]) > biped.velocity_limit[j] + 1e-9 for k in range(len(t))]),
        ):
            k = 0
            while k < len(t):
                if beyond[k]:
                    first = k
                    while k + 1 < len(t) and beyond[k + 1]:
                        k += 1
                    out.add((name, kind, float(t[first]), float(t[k])))
                k += 1
    return out


@settings(max_examples=40, deadline=None)
@given(
    scale=arrays(np.float64, (20, 2), elements=st.floats(-1.6, 1.6)),
    columns=st.lists(st.integers(0, 14), min_size=2, max_size=2, unique=True),
)
def test_property_every_stretch_beyond_a_limit_is_found_as_a_plain_loop_finds_it(
    biped: robot.Robot, scale: np.ndarray, columns: list[int]
) -> None:
    # Two joints swept across their ranges (±1 = at a limit) and speeds (±1 = at the limit), the rest still.
    t, q, v = _still(biped, len(scale))
    lower, upper, speed = (np.asarray(a, dtype=float) for a in (biped.lower, biped.upper, biped.velocity_limit))
    for c, j in enumerate(columns):
        mid, half = 0.5 * (lower[j] + upper[j]), 0.5 * (upper[j] - lower[j])
        q[:, j] = mid + scale[:, c] * half
        v[:, j] = scale[::-1, c] * speed[j]
    found = find_limit_violations(biped, t, q, v)
    assert {(f.joint, f.kind, f.start, f.end) for f in found} == _by_loop(biped, t, q, v)
    assert [f.time for f in found] == sorted(f.time for f in found)
    for f in found:  # the worst sample of its stretch, and the limit it breaks
        j = biped.joint_names.index(f.joint)
        inside = (t >= f.start) & (t <= f.end)
        values = q[inside, j] if f.kind == "position" else _speeds_by_loop(t, q, v)[inside, j]
        bound = (upper[j], lower[j]) if f.kind == "position" else (speed[j], -speed[j])
        excess = np.maximum(values - bound[0], bound[1] - values)
        assert f.value == values[np.argmax(excess)]
        assert f.limit == (bound[0] if f.value > bound[0] else bound[1])


def test_a_step_faster_than_the_limit_between_two_samples_is_found_in_the_shortest_motion(biped: robot.Robot) -> None:
    # Two samples, both sampled velocities zero, but the step between them is twice the knee's velocity limit.
    t, q, v = _still(biped, n=2)
    knee = biped.joint_names.index("l_knee_pitch")
    q[1, knee] += 2.0 * float(biped.velocity_limit[knee]) / RATE
    (violation,) = find_limit_violations(biped, t, q, v)
    assert (violation.joint, violation.kind, violation.limit) == (
        "l_knee_pitch",
        "velocity",
        biped.velocity_limit[knee],
    )
    assert violation.value == pytest.approx(2.0 * biped.velocity_limit[knee])
    assert find_limit_violations(biped, t[:1], q[:1], v[:1]) == ()  # one sample: no step, its velocity only


def test_the_verdict_counts_a_step_faster_than_the_limit_as_an_exceeded_limit(biped: robot.Robot) -> None:
    # The same step through the verdict: the design "exceeds limits" (not "feasible with warnings"), by 2×.
    from types import SimpleNamespace
    from typing import Any, cast

    from core.verdict import worst_limit

    t, q, v = _still(biped, n=3)
    knee = biped.joint_names.index("l_knee_pitch")
    q[2:, knee] += 2.0 * float(biped.velocity_limit[knee]) / RATE
    refs: Any = SimpleNamespace(t=t, joint_positions=q, joint_velocities=v)
    dyn = cast(
        Any,
        SimpleNamespace(
            joint_torques=np.zeros_like(q), compliant_names=(), max_abs_deflection=(), max_deflection_allowed=()
        ),
    )
    worst = worst_limit(biped, refs, dyn)
    assert worst is not None and (worst.joint, worst.kind) == ("l_knee_pitch", "speed")
    assert worst.ratio == pytest.approx(2.0) and worst.time in (t[1], t[2])
    still: Any = SimpleNamespace(t=t, joint_positions=_still(biped, 3)[1], joint_velocities=v)
    assert worst_limit(biped, still, dyn) is None  # the same samples without the step: within every limit
