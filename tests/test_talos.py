# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""A robot we did not write, TALOS (example-robot-data, 90 kg, 32 joints), in the web app and on the command line.

Everything the app takes from the robot must be TALOS', not the default biped's: mass, sole, reachable heights,
the preset, the joints the viewer moves.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from shared import running_app

import robot
from app.cli import main
from app.server import App
from core.defaults import design_params


@pytest.fixture(scope="module")
def talos() -> robot.Robot:
    return robot.load("talos")


@pytest.fixture(scope="module")
def talos_app() -> Iterator[App]:
    with running_app(robot_name="talos", settle_s=0.05) as application:
        yield application


def test_the_app_designs_for_talos_with_its_own_numbers(talos_app: App, talos: robot.Robot) -> None:
    app = talos_app
    view = app.view
    assert view is not None and app.robot.name == "talos"
    assert view.params == design_params(talos)  # TALOS' own default hop (robot.toml), with its mass and sole
    assert view.params.mass == pytest.approx(talos.total_mass) and view.params.sole_x == talos.sole_x
    assert abs(view.params.mass - 18.042) > 50.0  # not the default biped's 18 kg
    lo, hi = talos.reachable_com_z()
    assert app.controls.sliders["z0"].min == pytest.approx(lo, abs=1e-3)
    assert app.controls.sliders["z0"].max == pytest.approx(hi, abs=1e-3)
    # Its preset, a forward hop, keeps every limit (the command line gives the same verdict).
    assert app.status.state.level == "feasible", app.status.text
    assert view.params.v_m > 0.05 and view.design.verdict == "feasible"
    # The viewer moves TALOS' sagittal joints along the references.
    moving = {talos.joint_names[j] for j in np.flatnonzero(np.ptp(view.refs.joint_positions, axis=0) > 0.0)}
    assert moving == {name for s in talos.sagittal_joints for name in s.joints}
    assert set(moving) <= set(app.scene.urdf.get_actuated_joint_names())


def test_a_change_on_talos_is_recomputed_with_talos(talos_app: App, talos: robot.Robot) -> None:
    app = talos_app
    before = app.view
    assert before is not None
    new_z_d = round(before.params.z_d - 0.01, 3)
    app.controls.sliders["z_d"].value = new_z_d
    assert app.wait_idle(60.0)
    view = app.view
    assert view is not None and view is not before and view.params.z_d == pytest.approx(new_z_d)
    assert view.params.mass == pytest.approx(talos.total_mass)
    assert view.refs.q.shape[1] == talos.model.nq  # TALOS' configuration, 39 values


def test_check_on_the_command_line_designs_for_talos(capsys: pytest.CaptureFixture[str], talos: robot.Robot) -> None:
    assert main(["check", "--robot", "talos", "--set", "hops=1", "--rate", "100"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"robot talos: {talos.total_mass:.3f} kg, soles x [-0.090, 0.120] m\n")
    params = design_params(talos, values={"hops": 1})
    assert f"z_d = {params.z_d:.4f} m" in out and "true dynamics: ZMP inside the support polygon" in out


def test_talos_preset_runs_on_the_simulated_robot_as_planned(talos: robot.Robot) -> None:
    """With the 18 kg robot's spring damping TALOS bounced on its (hypothetical) springs, 11 flights for 3, and fell;
    robot.toml now gives its own, with the reason: the preset flies as often as planned, lands, keeps its springs."""
    from core.dynamics.sim_inputs import simulate_design
    from core.pipeline import design_hop

    assert talos.simulation.spring_damping == 80.0
    design = design_hop(design_params(talos), talos, rate_hz=1000.0)
    summary = simulate_design(design, talos, "link").summary
    assert summary.hops_as_planned and not summary.fell
    assert all(p < a for p, a in zip(summary.peak_deflection, summary.max_deflection_allowed, strict=True))
    assert min(summary.clearance) > 0.01  # [m]: the feet leave the ground in every flight (planned 20 mm)
