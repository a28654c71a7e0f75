"""Designs computed in two threads at once are the designs computed one after the other.

The app designs in its worker thread while a callback checks a typed value's reach, exports, or the simulation
runs. A Pinocchio data shared between threads gave each thread the other's results: with a short switch interval
one design's joint positions came out 0.44 rad off and its verdict changed from feasible to "exceeds limits".
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

import robot
from core import design_hop, design_params
from robot._kinematics import support_velocity_map


@pytest.fixture
def switch_often() -> Iterator[None]:
    """Let the interpreter switch threads every microsecond (between any two Pinocchio calls)."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)


def _side_by_side(*jobs: Callable[[], Any]) -> list[Any]:
    results: list[Any] = [None] * len(jobs)
    errors: list[BaseException] = []

    def run(i: int) -> None:
        try:
            results[i] = jobs[i]()
        except BaseException as error:  # re-raised in the test's thread
            errors.append(error)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(jobs))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if errors:
        raise errors[0]
    return results


def test_the_kinematics_of_two_threads_do_not_mix(biped: robot.Robot, switch_often: None) -> None:
    postures = (np.array([-0.2, 0.5, -0.3]), np.array([-0.4, 0.9, -0.5]))
    expected = [support_velocity_map(biped, q) for q in postures]

    def mismatches(k: int) -> int:
        return sum(not np.array_equal(support_velocity_map(biped, postures[k]), expected[k]) for _ in range(1500))

    assert _side_by_side(lambda: mismatches(0), lambda: mismatches(1)) == [0, 0]


def test_two_designs_side_by_side_are_the_designs_one_after_the_other(biped: robot.Robot, switch_often: None) -> None:
    forward = design_params(biped, "default")
    in_place = forward.replace(v_m=0.0, hops=2)
    alone = [design_hop(p, biped, 200.0) for p in (forward, in_place)]
    together = _side_by_side(lambda: design_hop(forward, biped, 200.0), lambda: design_hop(in_place, biped, 200.0))
    for one, other in zip(alone, together, strict=True):
        assert other.verdict == one.verdict and other.warnings == one.warnings
        np.testing.assert_array_equal(other.refs.joint_positions, one.refs.joint_positions)
        np.testing.assert_array_equal(other.dynamics.joint_torques, one.dynamics.joint_torques)
