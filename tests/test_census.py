"""The census of ordinary designs (issue 10): what plans produces references or is refused for a stated reason,
and a clean design is clean (no warning, no limit). The full 240-design census per robot is slow
(``pytest -m slow``; figures in bench/bench_census.py and the README)."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import robot
from core.census import DEFAULT_GRID, census, grid_for
from robot.errors import HopDesignerError

_WORST = re.compile(
    r"^\S+ ((speed|torque) \d+\.\d of \d+\.\d (rad/s|N m)|deflection \d+\.\d\d° of \d+\.\d\d° \(\d+\.\d{3} of \d+\.\d{3} rad\)), (\d+\.\d|1\.0\d\d)× at t = \d+\.\d{3} s$"
)
_SMALL = ((0.937, 1.12), (0.36, 0.40), (0.04,), (0.0, 0.04))


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


def _check_rows(result) -> None:  # type: ignore[no-untyped-def]
    for row in result.rows:
        assert row.outcome in ("unplanned", "refused", "exceeds limits", "feasible with warnings", "feasible")
        if row.outcome in ("unplanned", "refused"):
            assert row.reason and "nan" not in row.reason.lower()  # a stated reason, with its numbers
        if row.outcome == "exceeds limits":
            assert _WORST.match(row.reason) or "position" in row.reason, row.reason
        if row.outcome == "feasible":
            assert row.reason == ""


def test_a_small_census_sorts_every_design_and_clean_means_clean(biped: robot.Robot) -> None:
    designs = grid_for(biped, _SMALL)
    assert len(designs) == 8 and designs[0].mass == biped.total_mass
    result = census(biped, designs, rate_hz=100.0)
    _check_rows(result)
    planned = result.count()
    assert planned == 8
    assert result.count("refused") == 0  # these ordinary designs all produce references
    assert result.count("feasible") >= 3 and result.count("feasible", forward=True) >= 1


def test_the_grid_scales_with_the_robot_s_leg(biped: robot.Robot) -> None:
    talos = robot.load("talos")
    ours, theirs = grid_for(biped), grid_for(talos)
    assert len(ours) == len(theirs) == 240
    scale = talos.reachable_com_z(0.0, 0.0)[1] / biped.reachable_com_z(0.0, 0.0)[1]
    assert theirs[0].z0 == pytest.approx(ours[0].z0 * scale, abs=1e-4)
    assert theirs[0].delta_1 == pytest.approx(ours[0].delta_1 / scale**0.5, abs=1e-4)
    assert sorted({p.delta_1 for p in ours}) == pytest.approx(DEFAULT_GRID[0], abs=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["compliant_biped", "talos", "robot/g1/robot.toml"])
def test_the_full_census(name: str) -> None:
    r = robot.load(name)
    result = census(r, grid_for(r), workers=2)  # the rows of one process (tested above), in half the time
    _check_rows(result)
    planned = result.count()
    assert planned > 0
    assert result.count() - result.count("refused") >= 0.9 * planned  # ≥ 90 % produce references, every robot
    if name == "compliant_biped":  # the figures of the README (issue 10 asks ≥ 90 % of the upright bound)
        assert result.count("feasible", bound=True) >= 0.9 * result.count(bound=True)  # 122 of 135 (90 %)
        both = result.count(bound=True, physics=True)
        assert both > 0 and result.count("feasible", bound=True, physics=True) >= 0.9 * both
        assert all(row.swing in (None, 0) for row in result.rows)  # the first swing suits every design
    else:  # the heavy torsos: only a gentler swing makes a design clean (README: 45 on TALOS, 1 on G1)
        clean = [row for row in result.rows if row.outcome == "feasible"]
        assert len(clean) >= (43 if name == "talos" else 1)
        assert all(row.swing is not None and row.swing > 0 for row in clean)
    lo, hi = r.reachable_com_z(0.0, 0.0)
    for z in np.linspace(lo + 1e-3, hi - 1e-3, 25):  # the sliders' range is what the IK reaches: no hole
        try:
            r.inverse_kinematics(0.0, float(z))
        except HopDesignerError:
            pytest.fail(f"{name}: the CoM height {z:.4f} m in the reachable range is not reached by the IK")


def test_a_census_shared_between_processes_is_the_census_in_one(biped: robot.Robot) -> None:
    """Two workers, each with the robot loaded from its description, give the rows and reasons of one process."""
    designs = grid_for(biped, ((0.937,), (0.36, 0.40), (0.04,), (0.0, 0.04)))
    alone, shared = census(biped, designs, rate_hz=100.0), census(biped, designs, rate_hz=100.0, workers=2)
    assert shared.rows == alone.rows and shared.reasons == alone.reasons


def test_a_census_in_workers_refuses_a_robot_changed_in_memory(biped: robot.Robot) -> None:
    changed = dataclasses.replace(biped, velocity_limit=biped.velocity_limit * 2.0)
    with pytest.raises(ValueError, match=r"^census with 2 workers: the robot differs from what .*robot\.toml loads"):
        census(changed, grid_for(changed, _SMALL)[:2], workers=2)


def test_a_design_beyond_the_legs_reach_counts_as_unplanned_with_the_reach(biped: robot.Robot) -> None:
    """The pipeline refuses it before it plans (a crouch the legs do not reach): not one that plans and fails."""
    from core import HopParams, for_robot, plan_hop

    z_min = biped.reachable_com_z(0.0, 0.0)[0]
    deep = for_robot(HopParams(z0=0.30, z_d=round(z_min - 0.01, 4), delta_1=1.12, hops=3), biped)
    plan_hop(deep)  # the planner alone plans it
    result = census(biped, [deep], rate_hz=100.0)
    (row,) = result.rows
    assert (row.outcome, row.within_bound) == ("unplanned", None)
    assert row.reason == (
        f"z_d = {deep.z_d:.4f} m is out of reach of compliant_biped: its CoM reaches [{z_min:.4f}, "
        f"{biped.reachable_com_z(0.0, 0.0)[1]:.4f}] m over the sole with the trunk upright"
    )
    assert result.count() == 0


def test_the_screened_bound_decides_as_the_full_1_khz_pass(biped: robot.Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    """Below and above the band the 200 Hz screen decides; inside it the 1 kHz pass does, which can differ."""
    from core import census as census_module
    from core.census import SCREEN_BAND, upright_bound
    from core.plan.planner import plan_hop
    from core.refs.angular_momentum import sagittal_speed_limits, upright_support_speeds, upright_within_limits

    grid, limits = grid_for(biped), sagittal_speed_limits(biped)
    full_passes: list[float] = []

    def counted(plan: object, r: robot.Robot, rate: float) -> bool:
        full_passes.append(rate)
        return upright_within_limits(plan, r, rate)  # type: ignore[arg-type]

    monkeypatch.setattr(census_module, "upright_within_limits", counted)
    # below the band, above it, in it and within at 200 Hz yet beyond at 1 kHz, in it and within at both
    for index, expected, in_band in ((63, True, False), (119, False, False), (168, False, True), (154, True, True)):
        plan = plan_hop(grid[index])
        share = float(np.max(upright_support_speeds(plan, biped, 200.0) / limits))
        assert (SCREEN_BAND[0] <= share <= SCREEN_BAND[1]) is in_band, (index, share)
        before = len(full_passes)
        assert upright_bound(plan, biped) is expected
        assert upright_within_limits(plan, biped, 1000.0) is expected  # the full pass agrees
        assert len(full_passes) - before == (1 if in_band else 0)  # the bound ran it only inside the band
        if index == 168:
            assert share <= 1.0  # the screen alone would have counted it within
