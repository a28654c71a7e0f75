"""Shared fixtures: the default robot, every bundled biped for the checks that must hold for any robot, the web app."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import viser
from hypothesis import settings
from shared import running_app

import robot
from app.server import App
from core.defaults import design_params
from core.export import render_export
from core.pipeline import Design, design_hop

# Hypothesis: deterministic in CI (derandomized: the same examples on every run, no example database, so a
# red CI is reproducible and nothing is written into the checkout); random locally, with its database in the
# ignored .hypothesis/ folder, so that new examples keep being tried. HYPOTHESIS_PROFILE picks one explicitly.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))

#: The bundled bipeds: ours, and one we did not write (TALOS from example-robot-data).
ROBOTS = ("compliant_biped", "talos")


@pytest.fixture(scope="module", params=ROBOTS)
def any_robot(request: pytest.FixtureRequest) -> robot.Robot:
    return robot.load(request.param)


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module")
def one_hop(biped: robot.Robot) -> Design:
    """One hop of the default design on the default robot at 200 Hz (plan, references, dynamics; 100 Hz is too coarse)."""
    return design_hop(design_params(biped, "default", None, ["hops=1"]), biped, rate_hz=200.0)


@pytest.fixture(scope="module")
def one_hop_files(one_hop: Design, biped: robot.Robot) -> dict[str, bytes]:
    """The export files of :func:`one_hop` (rendered, not checked; version "test")."""
    return render_export(one_hop.plan, one_hop.refs, one_hop.dynamics, biped, version="test")


@pytest.fixture
def app() -> Iterator[App]:
    """The web app on a real ViserServer on a free local port, its first design drawn (stopped after)."""
    with running_app(settle_s=0.05) as application:
        yield application


ControlsState = dict[str, tuple[float, float, float, bool]]


def _controls_state(application: App) -> ControlsState:
    handles: dict[str, viser.GuiSliderHandle[Any]] = {**application.controls.sliders, "hops": application.controls.hops}
    return {k: (float(h.value), float(h.min), float(h.max), bool(h.disabled)) for k, h in handles.items()}


@pytest.fixture
def controls_state() -> Callable[[App], ControlsState]:
    """A function of the app: every slider's (value, min, max, disabled), to assert that nothing changed."""
    return _controls_state
