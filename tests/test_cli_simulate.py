"""``hop-designer simulate`` and ``hop-designer sweep``: files, the export round trip, refusals."""

from __future__ import annotations

import dataclasses
import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import robot
from app.cli import main
from core import design_hop, design_params
from core.dynamics import SimulationResult, simulate_design
from core.pipeline import Design


@cache
def _design() -> tuple[robot.Robot, Design]:
    r = robot.load("compliant_biped")
    return r, design_hop(design_params(r, "default"), r)


@cache
def _simulated(kind: str) -> SimulationResult:
    r, d = _design()
    return simulate_design(d, r, kind)


def test_simulate_prints_the_summary_and_writes_sim_csv_and_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["simulate", "--preset", "default", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    expected = _simulated("link")
    assert expected.summary.line() in out and expected.summary.report() in out
    assert out.splitlines()[1] == "design: feasible"  # check's verdict first: a run that stands says nothing of limits
    meta = json.loads((tmp_path / "sim.json").read_text())
    assert meta["summary"]["line"] == expected.summary.line()
    assert meta["summary"]["units"]["peak_grf"].startswith("N")
    assert meta["source"]["motor"] == "link" and meta["settings"]["spring_damping"] == 2.0
    data = np.genfromtxt(tmp_path / "sim.csv", delimiter=",", names=True)
    assert data.dtype.names is not None and list(data.dtype.names) == meta["columns"]
    np.testing.assert_array_equal(data["com_z"], expected.com[:, 2])
    np.testing.assert_array_equal(data["l_ankle_pitch_deflection"], expected.deflection[:, 0])
    np.testing.assert_array_equal(data["left_contact"], expected.contact[:, 0].astype(float))
    assert np.isnan(data["zmp_x"][~np.any(expected.contact, axis=1)]).all()  # empty where nothing is loaded


@pytest.mark.parametrize("kind", [pytest.param("link", marks=pytest.mark.slow), "spring-aware"])
def test_simulating_the_export_is_simulating_the_design(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The export's refs.csv and its motor columns in plan.csv carry everything the simulation needs."""
    assert main(["export", "--preset", "default", "--out", str(tmp_path / "refs")]) == 0
    # The results into a folder of their own: a folder is swapped in whole, so one holding the export is refused.
    # With spring-aware motor references the default design bounces (7 flights for 3): status 1.
    status = main(["simulate", "--refs", str(tmp_path / "refs"), "--motor", kind, "--out", str(tmp_path / "sim")])
    assert status == (0 if kind == "link" else 1)
    capsys.readouterr()
    meta = json.loads((tmp_path / "sim" / "sim.json").read_text())
    assert meta["source"]["verdict"] == "feasible"  # read from the export's refs.json
    expected = json.loads(json.dumps(_simulated(kind).summary.to_dict()))
    assert meta["summary"] == expected  # bit for bit: the export holds the design's references exactly


def test_the_export_holds_the_spring_aware_motor_references(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from core import load_export
    from core.dynamics import motor_references

    assert main(["export", "--preset", "default", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    data = load_export(tmp_path)
    r, d = _design()
    motors = motor_references(d.refs, d.dynamics, r, "spring-aware")
    for c in r.compliant:
        j = r.joint_names.index(c.name)
        np.testing.assert_array_equal(data.plan[f"{c.name}_motor"], motors.positions[:, j])
        np.testing.assert_array_equal(data.plan[f"{c.name}_motor_vel"], motors.velocities[:, j])
        # θ_m = q + τ/K: the motor leads the link by −deflection.
        np.testing.assert_allclose(
            data.plan[f"{c.name}_motor"], data.joint_positions[:, j] - data.plan[f"{c.name}_deflection"], atol=1e-15
        )


def test_refs_with_design_options_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--refs", str(tmp_path), "--set", "hops=2"]) == 2
    assert capsys.readouterr().err.strip() == (
        "hop-designer simulate: --refs simulates an export as it is: leave out --preset, --params and --set"
    )


def test_sweep_says_why_a_point_is_infeasible_and_goes_on(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "sweep.png"
    in_place = ["--set", "z0=0.405", "--set", "z_d=0.36", "--set", "v_m=0", "--set", "delta_1=0.845", "--set", "hops=3"]
    assert main(["sweep", *in_place, "--factors", "0.6,1", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "   0.60   0.5070  infeasible: z_d = 0.360 m is below g/ω² = 0.967 m at δ₁ = 0.507 Hz" in out
    assert "   1.00   0.8450  " in out and " of 3 " in out
    assert "no ratio, no feasible design at 1.25 δ₁" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_prints_no_touch_down_force_for_a_design_that_never_flew(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """It printed "0 of 3 … touch-down [N] 0", a force of 0 N that no touch-down had."""
    import app.commands.sweep as sweep_command
    from core.dynamics.sweep import SweepPoint, SweepResult

    grounded = dataclasses.replace(_simulated("link").summary, flights=(), touchdown_forces=(), clearance=())
    point = SweepPoint(1.0, 0.845, grounded, "", 0.1, 0.2, 0.3)
    monkeypatch.setattr(sweep_command, "resonance_sweep", lambda *_, **__: SweepResult(0.845, "link", (point,)))
    assert main(["sweep", "--factors", "1"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("   1.00"))
    assert row.endswith("  – (none)  no") and " 0 of 3 " in row


def test_sweep_designs_every_point_with_the_given_rate_method_and_strictness(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--rate``, ``--method`` and ``--strict`` were accepted and silently ignored (every point at 1 kHz)."""
    import core.dynamics.sweep as sweep_module
    from core.pipeline import design_hop as real

    seen = []

    def recorded(*args, **kwargs):  # type: ignore[no-untyped-def]
        seen.append(args[2:])
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_module, "design_hop", recorded)
    options = ["--rate", "200", "--method", "trapezoidal", "--set", "hops=1", "--factors", "1"]
    assert main(["sweep", *options]) == 0
    assert seen == [(200.0, "trapezoidal"), (200.0, "trapezoidal", False, 1000.0)]  # the ZMP's place at δ₁, the point
    capsys.readouterr()
    assert main(["sweep", "--set", "hops=1", "--factors", "1.25", "--rate", "200"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("   1.25"))
    # Without --strict the point is simulated, and its row says what check and simulate say of it.
    assert row.endswith(
        "; exceeds limits: l_knee_pitch speed 10.4 of 10.0 rad/s, 1.036× at t = 0.760 s; a spring BEYOND its allowed "
        "deflection"
    )
    assert main(["sweep", "--preset", "non-resonant", "--set", "hops=1", "--factors", "1", "--strict"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("   1.00"))
    assert "infeasible: exceeds limits: " in row  # with --strict, a broken limit makes the point infeasible


#: A slow forward hop with a 32 ms flight: its legs swing 5 cm in it, and the simulated robot falls at 2.00 s.
FALLING = ["--set", "delta_1=0.845", "--set", "z0=0.38", "--set", "z_d=0.36", "--set", "v_m=0.08"]


def test_simulate_exits_1_when_the_robot_falls_after_printing_and_writing_the_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["simulate", *FALLING, "--out", str(tmp_path)]) == 1
    line = capsys.readouterr().out.splitlines()[-3]  # the summary line, then the two files
    assert line.startswith("simulated: ") and ", FELL at 2.00 s" in line
    meta = json.loads((tmp_path / "sim.json").read_text())
    assert meta["summary"]["fell"] is True and (tmp_path / "sim.csv").stat().st_size > 0


@pytest.mark.parametrize("flights", [0, 2, 4])
def test_simulate_exits_1_when_the_robot_does_not_fly_as_often_as_planned(
    flights: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A trial's design flew 0 of 3 times (a 0.4 mm hop) and exited 0, as if it had hopped."""
    import app.commands.simulate as simulate_command

    result = _simulated("link")
    planned = result.summary.planned_flights
    assert len(result.summary.flights) == len(planned) == 3 and result.summary.hops_as_planned
    flown = tuple((0.9 + 0.3 * i, 1.0 + 0.3 * i) for i in range(flights))
    other = dataclasses.replace(result, summary=dataclasses.replace(result.summary, flights=flown))
    assert not other.summary.hops_as_planned
    monkeypatch.setattr(simulate_command, "simulate", lambda *_, **__: other)
    assert main(["simulate"]) == 1
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith(
        f"simulated: {flights} of 3 flights" if flights <= 3 else f"simulated: {flights} flights for 3"
    )
    assert line.endswith("no fall")


def test_a_spring_beyond_its_allowed_deflection_is_flagged_in_the_summary_line() -> None:
    """non-resonant's simulated ankle reaches 21.3° of 11.45°: the line says BEYOND, as it says FELL."""
    from core.dynamics.sim_summary import SimulationSummary

    s = _simulated("link").summary
    assert isinstance(s, SimulationSummary) and "BEYOND" not in s.line()
    k = s.worst_spring()
    allowed = list(s.max_deflection_allowed)
    allowed[k] = 0.5 * float(s.peak_deflection[k])
    assert f"{s.compliant_names[k]}" in (line := dataclasses.replace(s, max_deflection_allowed=tuple(allowed)).line())
    assert "(BEYOND its allowed deflection)" in line
