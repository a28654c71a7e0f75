"""The export files: formats, exact round trip, determinism, all-or-nothing writing."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

import robot
from core import EXPORT_FILES, preset
from core.export import ExportError, load_export, render_export, write_export
from core.pipeline import Design, design_hop


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module")
def design(biped: robot.Robot) -> Design:
    return design_hop(preset("default").replace(hops=1), biped, rate_hz=200.0)


@pytest.fixture(scope="module")
def files(design: Design, biped: robot.Robot) -> dict[str, bytes]:
    return render_export(design.plan, design.refs, design.dynamics, biped)


def test_refs_csv_is_header_and_numbers_at_a_uniform_step(files: dict[str, bytes], biped: robot.Robot) -> None:
    lines = files["refs.csv"].decode().splitlines()
    names = list(biped.joint_names)
    assert lines[0].split(",") == ["time", *names, *(f"{n}_vel" for n in names)]
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert rows.shape[1] == 1 + 2 * len(names) and np.isfinite(rows).all()
    np.testing.assert_array_equal(rows[:, 0], np.arange(len(rows)) / 200.0)


def test_plan_csv_columns_and_empty_zmp_in_flight(files: dict[str, bytes], design: Design, biped: robot.Robot) -> None:
    lines = files["plan.csv"].decode().splitlines()
    header = lines[0].split(",")
    assert header == [
        "time", "phase", "com_x", "com_z", "com_vx", "com_vz", "zmp_x", "foot_x", "foot_z", "grf_x", "grf_z",
        "zmp_x_true", "grf_z_true", *(f"{c.name}_deflection" for c in biped.compliant),
        *(f"{c.name}_{s}" for c in biped.compliant for s in ("motor", "motor_vel")),
    ]  # fmt: skip
    rows = [line.split(",") for line in lines[1:]]
    flight = [r for r in rows if r[1] == "flight"]
    assert flight and all(r[6] == "" and r[11] == "" for r in flight)
    assert {r[1] for r in rows} == {"rest", "startup", "support", "flight", "landing"}


def test_refs_json_documents_the_export(files: dict[str, bytes], design: Design, biped: robot.Robot) -> None:
    meta = json.loads(files["refs.json"])
    assert meta["tool"]["version"] == version("hop-designer")
    assert meta["rate_hz"] == 200.0 and meta["samples"] == len(design.refs)
    assert meta["robot"]["joint_names"] == list(biped.joint_names)
    assert meta["robot"]["sole_frames"] == [leg.sole_frame for leg in biped.legs]
    assert Path(meta["robot"]["urdf"]).is_file()
    assert meta["parameters"] == design.params.to_dict()
    assert meta["derived"]["T_s"] == design.plan.derived.T_s
    assert [p["kind"] for p in meta["phases"]] == [p.kind for p in design.plan.phases]
    assert meta["accuracy"]["com_error_max"] == design.refs.com_error_max
    assert meta["units"]["joint velocity"] == "rad/s"


def _numbers(node: object, key: str | None = None) -> list[tuple[str | None, object]]:
    """Every number of a parsed JSON tree with the key it stands under (a joint's entry takes its table's key)."""
    if isinstance(node, dict):
        by_joint = key in ("max_abs_deflection", "max_deflection_allowed")
        return [n for k, v in node.items() if k != "units" for n in _numbers(v, key if by_joint else k)]
    if isinstance(node, list):
        return [n for v in node for n in _numbers(v, key)]
    return [(key, node)] if isinstance(node, (int, float)) and not isinstance(node, bool) else []


def test_every_number_of_refs_json_has_its_unit(biped: robot.Robot) -> None:
    """A servo engineer reads stiffness, deflections, forces and energy off refs.json: each key with a number has
    its unit in ``units`` (a design beyond its limits, so that the violations' values are among them)."""
    design = design_hop(preset("non-resonant"), biped, 200.0)
    assert design.verdict == "exceeds limits"
    meta = json.loads(render_export(design.plan, design.refs, design.dynamics, biped)["refs.json"])
    keys = {str(key) for key, _ in _numbers(meta)}
    assert {"stiffness", "max_deflection", "touchdown_forces", "elastic_energy_max", "value", "limit"} <= keys
    assert sorted(k for k in keys if k not in meta["units"]) == []
    assert meta["units"]["stiffness"] == "N m/rad" and meta["units"]["elastic_energy_max"] == "J"


def test_round_trip_is_exact(tmp_path: Path, files: dict[str, bytes], design: Design) -> None:
    write_export(tmp_path / "out", files)
    back = load_export(tmp_path / "out")
    np.testing.assert_array_equal(back.time, design.refs.t)
    np.testing.assert_array_equal(back.joint_positions, design.refs.joint_positions)
    np.testing.assert_array_equal(back.joint_velocities, design.refs.joint_velocities)
    np.testing.assert_array_equal(back.plan["zmp_x_true"], design.dynamics.zmp_x_true)  # NaN where NaN
    np.testing.assert_array_equal(back.plan["com_x"], design.plan.sample(200.0).com_x)
    for i, c in enumerate(design.dynamics.compliant_names):
        np.testing.assert_array_equal(back.plan[f"{c}_deflection"], design.dynamics.deflection[:, i])
    assert back.joint_names == design.refs.joint_names
    assert math.isnan(back.plan["zmp_x"][list(back.phase).index("flight")])


def test_render_is_deterministic(design: Design, biped: robot.Robot, files: dict[str, bytes]) -> None:
    assert render_export(design.plan, design.refs, design.dynamics, biped) == files
    assert tuple(files) == EXPORT_FILES


def test_write_is_all_or_nothing(tmp_path: Path, files: dict[str, bytes]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(ExportError, match="cannot write the export"):
        write_export(blocker / "out", files)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_loader_refuses_a_malformed_file(tmp_path: Path, files: dict[str, bytes]) -> None:
    write_export(tmp_path, files)
    (tmp_path / "refs.csv").write_text("time,a,a_vel\n0.0,1.0\n")
    with pytest.raises(ExportError, match=r"refs\.csv does not match the SHA-256 recorded in refs\.json"):
        load_export(tmp_path)
    meta = json.loads((tmp_path / "refs.json").read_text())
    meta["sha256"]["refs.csv"] = hashlib.sha256((tmp_path / "refs.csv").read_bytes()).hexdigest()
    (tmp_path / "refs.json").write_text(json.dumps(meta))
    with pytest.raises(ExportError, match="line 2: 2 fields, the header has 3"):
        load_export(tmp_path)


def test_refs_json_lists_the_torque_violations_with_the_others(tmp_path: Path) -> None:
    """A design beyond a joint's effort limit lists that stretch in ``limit_violations`` (it held only its speeds).

    At 15 N m the L_y program keeps the default design's knee within it (14.96 N m); at 10 N m no profile does.
    """
    import shutil

    from core import design_params
    from robot._load import ROBOTS_DIR

    folder = tmp_path / "bot"
    shutil.copytree(ROBOTS_DIR / "compliant_biped", folder)
    urdf = folder / "compliant_biped.urdf"
    knee = '<limit lower="0" upper="2.3" effort="80" velocity="10"/>'
    assert urdf.read_text().count(knee) == 2
    urdf.write_text(urdf.read_text().replace(knee, knee.replace('effort="80"', 'effort="10"')))
    weak = robot.load(folder / "robot.toml")
    design = design_hop(design_params(weak, "default"), weak, 200.0)
    assert design.verdict == "exceeds limits" and design.dynamics.torque_violations
    meta = json.loads(render_export(design.plan, design.refs, design.dynamics, weak)["refs.json"])
    listed = [v for v in meta["limit_violations"] if v["kind"] == "torque"]
    assert {v["joint"] for v in listed} == {"l_knee_pitch", "r_knee_pitch"}
    assert listed == [{**dataclasses.asdict(v), "rate_hz": 200.0} for v in design.dynamics.torque_violations]
    assert all(abs(v["limit"]) == 10.0 and abs(v["value"]) > 10.0 for v in listed)  # [N m], signed as the torque
