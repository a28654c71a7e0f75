"""Shared fixtures: the default robot, and every bundled biped for the checks that must hold for any robot."""

from __future__ import annotations

import pytest

import robot

#: The bundled bipeds: ours, and one we did not write (TALOS from example-robot-data).
ROBOTS = ("compliant_biped", "talos")


@pytest.fixture(scope="module", params=ROBOTS)
def any_robot(request: pytest.FixtureRequest) -> robot.Robot:
    return robot.load(request.param)


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")
