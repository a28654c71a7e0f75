"""Nothing wrong reaches the robot: every bad input of issue 13 refused with one clear message.

One case per finding (the independent motion check of an export: ``tests/test_export_check.py``): duration and
rate bounds, all-or-none exports,
robot descriptions as physics and as files, bounded inputs (nesting, number size, file size, CSV
encodings, duplicate columns, Python-only spellings), modes inside the sweep, and the server's
checks of client messages, ports and hosts. The long random fuzz is ``bench/fuzz_inputs.py`` (and
``-m slow`` below); the websocket test with two clients is ``tests/test_websocket_guard.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import viser

import core.export_write as export_module
import robot
from app.cli import main
from app.validation import MessageGuard, check_client_value
from core import HopParams, InvalidParameter, LogError, RobotDescriptionError
from core.defaults import design_params
from core.export import ExportError, load_export, render_export, write_export
from core.pipeline import design_hop
from core.plan.params import MAX_NESTING, read_design_json
from core.refs.joint_refs import MAX_RATE_HZ, check_rate
from core.resonance.chirp_log import read_chirp_log
from robot._load import ROBOTS_DIR

RATE = 200.0  # the soles are picked up within 20 ms: 100 Hz samples are too coarse for the check
EXAMPLE_LOG = Path(__file__).resolve().parents[1] / "static" / "example_chirp_log.csv"


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        status = main(argv)
    except SystemExit as exit_:  # argparse refuses an option before the command runs
        status = int(str(exit_.code))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return status, err.strip()


# --- 1. the physical lower bounds ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        (
            "t_startup=1e-20",
            "t_startup = 1e-20 s is shorter than 0.1 s, the shortest start-up or landing that may be given; leave "
            "t_startup unset (t_startup=none) and it is derived from the stroke and the limits (shorter only where the "
            "stroke is a few millimetres)",
        ),
        (
            "t_landing=1e-95",
            "t_landing = 1e-95 s is shorter than 0.1 s, the shortest start-up or landing that may be given; leave "
            "t_landing unset (t_landing=none) and it is derived from the stroke and the limits (shorter only where the "
            "stroke is a few millimetres)",
        ),
    ],
)
def test_durations_have_physical_lower_bounds(
    assignment: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert _run(["export", "--strict", "--out", str(out), "--set", assignment], capsys) == (
        2,
        f"hop-designer export: {message}",
    )
    assert not out.exists()
    with pytest.raises(InvalidParameter, match=r"^T_f = 1e-06 s is shorter than the shortest flight 0\.005 s$"):
        HopParams(T_f=1e-6, derive="z_d")


def test_rates_are_bounded_and_non_finite_ones_named(capsys: pytest.CaptureFixture[str]) -> None:
    status, err = _run(["check", "--rate", "nan"], capsys)
    assert status == 2 and err.startswith("hop-designer check: argument --rate: rate = nan is not a finite number")
    with pytest.raises(InvalidParameter, match=r"^rate = 350000 Hz is above the maximum 10000 Hz"):
        check_rate(350000.0, 5.0)
    with pytest.raises(InvalidParameter, match=r"^rate = inf Hz is not a finite number"):
        check_rate(float("inf"), 5.0)
    with pytest.raises(InvalidParameter, match=r"more than the 200000 the joint references allow .* at most 6666 Hz"):
        check_rate(MAX_RATE_HZ, 30.0)


# --- 2. exports all-or-none ------------------------------------------------------------------------


def test_a_failed_export_leaves_the_previous_set(
    tmp_path: Path, one_hop_files: dict[str, bytes], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    write_export(out, one_hop_files)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    calls = []
    real_fsync = os.fsync

    def failing_fsync(fd: int) -> None:
        calls.append(fd)
        if len(calls) == 3:  # refs.json
            raise OSError(28, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(export_module.os, "fsync", failing_fsync)
    with pytest.raises(ExportError, match="No space left on device"):
        write_export(out, {name: content + b"\n" for name, content in one_hop_files.items()})
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary folder left


def test_stale_temporary_folders_are_removed_and_a_lost_target_restored(
    tmp_path: Path, one_hop_files: dict[str, bytes]
) -> None:
    out = tmp_path / "out"
    dead = 2**22 + 12345  # above Linux's pid_max default: no such process
    (tmp_path / f".out.hop-export-{dead}-abc").mkdir()
    (out / f".hop-export-{dead}").mkdir(parents=True)  # left inside by the previous version
    write_export(out, one_hop_files)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in out.iterdir()) == ["plan.csv", "refs.csv", "refs.json"]
    # Killed between the two renames of the fallback: the old set waits in an "-old" folder.
    old = tmp_path / f".out.hop-export-{dead}-xyz-old"
    out.rename(old)
    write_export(tmp_path / "other", one_hop_files)  # a different target leaves it alone
    assert old.exists()
    load_export(_recovered(tmp_path, one_hop_files))


def _recovered(tmp_path: Path, files: dict[str, bytes]) -> Path:
    export_module._recover((tmp_path / "out").absolute())
    return tmp_path / "out"


def test_the_fallback_without_renameat2_is_all_or_none(
    tmp_path: Path, one_hop_files: dict[str, bytes], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(export_module, "_RENAMEAT2", None)
    out = tmp_path / "out"
    (tmp_path / "out").mkdir()
    (out / "notes.txt").write_text("mine")
    write_export(out, one_hop_files)
    write_export(out, one_hop_files)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "plan.csv", "refs.csv", "refs.json"]
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_load_export_refuses_a_mixed_set(tmp_path: Path, one_hop_files: dict[str, bytes], biped: robot.Robot) -> None:
    write_export(tmp_path / "a", one_hop_files)
    other = design_hop(design_params(biped, "default", None, ["hops=2"]), biped, rate_hz=RATE)
    write_export(tmp_path / "b", render_export(other.plan, other.refs, other.dynamics, biped, version="test"))
    shutil.copy(tmp_path / "b" / "refs.csv", tmp_path / "a" / "refs.csv")
    shutil.copy(tmp_path / "b" / "plan.csv", tmp_path / "a" / "plan.csv")
    with pytest.raises(ExportError, match=r"refs\.csv does not match the SHA-256 recorded in refs\.json"):
        load_export(tmp_path / "a")
    meta = json.loads((tmp_path / "a" / "refs.json").read_text())
    for name in ("refs.csv", "plan.csv"):
        meta["sha256"][name] = hashlib.sha256((tmp_path / "a" / name).read_bytes()).hexdigest()
    (tmp_path / "a" / "refs.json").write_text(json.dumps(meta))
    with pytest.raises(ExportError, match=r"refs\.csv has \d+ rows, plan\.csv \d+, refs\.json says \d+"):
        load_export(tmp_path / "a")


# --- 3. robot descriptions as physics and as files -------------------------------------------------


def _robot_copy(tmp_path: Path, toml: tuple[str, str] | None = None, urdf: tuple[str, str] | None = None) -> Path:
    folder = tmp_path / "bot"
    shutil.copytree(ROBOTS_DIR / "compliant_biped", folder)
    for name, change in (("robot.toml", toml), ("compliant_biped.urdf", urdf)):
        if change is not None:
            text = (folder / name).read_text()
            assert change[0] in text, change[0]
            (folder / name).write_text(text.replace(change[0], change[1], 1))
    return folder / "robot.toml"


TRUNK_INERTIA = '<inertia ixx="0.0107553333" ixy="0" ixz="0" iyy="0.00545133333" iyz="0" izz="0.0125233333"/>'
TRUNK_MASS = '<mass value="2.21"/>'


def test_a_whole_number_beyond_any_float_is_an_invalid_parameter() -> None:
    """A 400-digit integer given to HopParams: InvalidParameter, not float()'s OverflowError."""
    with pytest.raises(InvalidParameter) as info:
        HopParams(z0=int("1" * 400))
    assert str(info.value) == f"z0 = {'1' * 20}… (400 digits) is not finite as a float"


@pytest.mark.parametrize(
    ("toml", "urdf", "message"),
    [
        (None, ('ixx="0.0107553333"', 'ixx="nan"'), r"link 'trunk_link' <inertia>: ixx='nan' must be 1 finite number"),
        (None, ('ixx="0.0107553333"', 'ixx="inf"'), r"ixx='inf' must be 1 finite number"),
        (
            None,
            ('ixx="0.0107553333"', 'ixx="-0.0107553333"'),
            r"link 'trunk_link': inertia tensor is not positive definite",
        ),
        (
            None,
            ('izz="0.0125233333"', 'izz="0.02"'),
            r"link 'trunk_link': principal moments .* break the triangle inequality",
        ),
        (None, (TRUNK_MASS, '<mass value="-2.21"/>'), r"link 'trunk_link': mass -2\.21 kg must not be negative"),
        (
            None,
            (TRUNK_MASS, '<mass value="0"/>'),
            r"link 'trunk_link': mass 0 kg with a non-zero inertia tensor \(principal moments \[.*\] kg m²\): no body "
            r"has inertia without mass; in a copy of the URDF give the link its mass \(and robot\.toml's total_mass the "
            r"new sum\), or zero its inertia if it is a massless frame$",
        ),
        (
            ("stiffness = 82.29", "stiffness = inf"),
            None,
            r"field 'compliant\[0\]\.stiffness': expected a finite number, got inf",
        ),
        (("total_mass = 18.042", "total_mass = nan"), None, r"field 'total_mass': expected a finite number, got nan"),
        (("total_mass = 18.042", "total_mass = -1.0"), None, r"field 'total_mass': must be > 0 \[kg\], got -1\.0"),
        (
            ("max_deflection = 0.19984", "max_deflection = 1e999"),
            None,
            r"field 'compliant\[0\]\.max_deflection': expected a finite",
        ),
        (
            ('joint = "l_knee_pitch"', 'joint = "l_ankle_pitch"'),
            None,
            r"field 'compliant\[1\]\.joint': joint 'l_ankle_pitch' is already compliant\[0\]",
        ),
        (
            ('knee_pitch = "l_knee_pitch"', 'knee_pitch = "l_hip_pitch"'),
            None,
            r"field 'legs\.left\.hip_pitch': joint 'l_hip_pitch' is already legs\.left\.knee_pitch",
        ),
        (
            ("name = ", "deep = " + "[" * 5000 + "]" * 5000 + "\nname = "),
            None,
            r"malformed TOML: arrays or tables nested too deeply",
        ),
        (
            ('urdf = "compliant_biped.urdf"', 'urdf = "/etc/passwd"'),
            None,
            r"field 'urdf': '/etc/passwd' is not a \.urdf file",
        ),
        (  # found by the fuzz: TOML's integers have no bound, and math.isfinite raised OverflowError (exit 3)
            ("servo_kp = 3000.0", "servo_kp = " + "1" * 400),
            None,
            r"field '.*servo_kp': expected a finite number, got 1{60}\.\.\. \(400 characters\)$",
        ),
    ],
)
def test_robot_descriptions_are_checked_as_physics(
    tmp_path: Path, toml: tuple[str, str] | None, urdf: tuple[str, str] | None, message: str
) -> None:
    path = _robot_copy(tmp_path, toml, urdf)
    with pytest.raises(RobotDescriptionError, match=message):
        robot.load(path)


def test_the_trunk_fixture_strings_are_the_urdf_s() -> None:
    text = (ROBOTS_DIR / "compliant_biped" / "compliant_biped.urdf").read_text()
    assert TRUNK_INERTIA in text and TRUNK_MASS in text


def test_a_nan_sole_offset_and_a_mesh_outside_the_robot_are_refused(tmp_path: Path) -> None:
    path = _robot_copy(
        tmp_path,
        ('sole_frame = "l_sole"', 'sole_frame = "l_sole2"\nsole_parent = "l_foot_link"\nsole_offset = [0.0, nan, 0.0]'),
    )
    with pytest.raises(RobotDescriptionError, match=r"field 'legs\.left\.sole_offset': expected 3 finite numbers"):
        robot.load(path)
    mesh = '<visual><geometry><mesh filename="../../../../../../etc/passwd"/></geometry></visual>'
    path = _robot_copy(tmp_path / "m", None, ('<link name="trunk_link">', '<link name="trunk_link">' + mesh))
    with pytest.raises(RobotDescriptionError, match=r"mesh '\.\./.*etc/passwd' resolves outside the robot's files"):
        robot.load(path)


def test_the_viewer_opens_only_files_inside_the_robot(tmp_path: Path) -> None:
    biped = robot.load(_robot_copy(tmp_path))
    from robot._urdf_check import resolve_resource

    with pytest.raises(RobotDescriptionError, match="resolves outside the robot's files"):
        resolve_resource("file:///etc/passwd", biped.urdf_path.parent, None, biped.resource_roots)
    assert biped.urdf is not None  # primitives only: loads without opening anything else


def test_urdf_parser_reports_become_our_error(tmp_path: Path) -> None:
    path = _robot_copy(tmp_path, None, ('effort="40"', 'effort="abc"'))
    with pytest.raises(
        RobotDescriptionError, match=r"Pinocchio cannot read .*effort value \(abc\) is not a valid float"
    ):
        robot.load(path)


# --- 4. every input bounded ------------------------------------------------------------------------


def test_design_files_are_bounded(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    assert _run(["check", "--params", str(deep)], capsys) == (
        2,
        f"hop-designer check: design file {deep} nests deeper than {MAX_NESTING} levels",
    )
    digits = tmp_path / "digits.json"
    digits.write_text('{"hops": ' + "1" * 5000 + "}")
    status, err = _run(["check", "--params", str(digits)], capsys)
    assert (
        status == 2
        and "a whole number = '11111111111111111111'... (5000 characters) is longer than 64 characters" in err
    )
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 1_000_001)
    assert _run(["check", "--params", str(big)], capsys)[1].endswith("is 1000001 bytes, more than 1000000 bytes")
    assert read_design_json(b'\xef\xbb\xbf{"z0": 0.4}', "bom.json") == {"z0": 0.4}
    with pytest.raises(InvalidParameter, match=r"NaN is not a number JSON allows"):
        read_design_json(b'{"z0": NaN}', "nan.json")


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("z0=0_4", "z0 must be a decimal number such as 0.4 or 1e-3, got '0_4'"),
        (
            "sole_x=[" + "1" * 5000 + ", 2]",
            "sole_x = '11111111111111111111'... (5000 characters) is longer than 64 characters",
        ),
        ("sole_x=" + "[" * 5000, "sole_x must be JSON, got"),
        ("hops=1e3", "hops must be a whole number, got '1e3'"),
        ("z0=inf", "z0 = inf is not a finite number"),
    ],
)
def test_assignments_are_bounded(assignment: str, message: str, capsys: pytest.CaptureFixture[str]) -> None:
    status, err = _run(["check", "--set", assignment], capsys)
    assert status == 2 and err.startswith(f"hop-designer check: {message}"), err


def _log_text() -> str:
    return EXAMPLE_LOG.read_text()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x00\x01\x02binary" * 100, "is not text (it holds NUL bytes: binary, or UTF-16); save it as UTF-8 CSV"),
        (_log_text()[:2000].encode("utf-16"), "is not text (it holds NUL bytes: binary, or UTF-16)"),
        (b"time,frequency,a_deflection\n\xff\xfe,1,2\n", "is not UTF-8 text"),
        (
            ("time,frequency,a_deflection\n0,x" + "1" * 200_000 + ",0\n").encode(),
            "'x111111111111111111111111111111111111111... (200001 characters)' is not a decimal",
        ),
        (b"time,frequency,a_deflection,a_deflection\n0,1,2,3\n", "has the column(s) ['a_deflection'] more than once"),
        (b"time,frequency,a_deflection\n0,1_0,2\n", "line 2, column 'frequency': '1_0' is not a decimal number"),
        (b"time,frequency,a_deflection\n0,nan,2\n", "column 'frequency' holds a NaN or infinite value at line 2"),
    ],
)
def test_chirp_logs_are_bounded(
    tmp_path: Path, content: bytes, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "log.csv"
    path.write_bytes(content)
    status, err = _run(["identify", str(path)], capsys)
    assert status == 2 and message in err, err


def test_a_bom_is_read_and_a_huge_log_refused_by_its_size(tmp_path: Path) -> None:
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + EXAMPLE_LOG.read_bytes())
    assert read_chirp_log(path).joint_names == read_chirp_log(EXAMPLE_LOG).joint_names
    huge = tmp_path / "huge.csv"
    with huge.open("wb") as handle:
        handle.truncate(100_000_001)  # sparse: refused by its size before a byte is read
    with pytest.raises(LogError, match=r"is 100000001 bytes, more than the 100000000 bytes a chirp log may have"):
        read_chirp_log(huge)


def test_zero_excitation_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = _log_text().splitlines()
    header = lines[0].split(",")
    column = header.index("excitation")
    rows = [line.split(",") for line in lines[1:]]
    for row in rows:
        row[column] = "0"
    path = tmp_path / "zero.csv"
    path.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    status, err = _run(["identify", str(path)], capsys)
    assert (
        status == 2
        and "the excitation holds no power in the swept band 0.25-8 Hz (it is constant): nothing excited the robot"
        in err
    )


def test_identification_reports_only_modes_inside_the_sweep() -> None:
    from core.resonance.identify import identify_resonance

    result = identify_resonance(read_chirp_log(EXAMPLE_LOG))
    low, high = result.response.band
    for mode in (result.delta1, result.delta2):
        assert mode is None or low <= mode.frequency <= high


# --- 5. the server ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["serve", "--port", "70000"],
            "hop-designer serve: argument --port: port = 70000 is outside [0, 65535] (0: any free port)",
        ),
        (["serve", "--port", "-1"], "hop-designer serve: argument --port: port = -1 is outside [0, 65535]"),
        (
            ["serve", "--host", "999.1.1.1"],
            "hop-designer serve: --host '999.1.1.1' is neither an IP address nor a host name",
        ),
        (["serve", "--host", "10.254.254.254"], "hop-designer serve: --host 10.254.254.254: cannot listen there"),
    ],
)
def test_a_bad_port_or_host_exits_2_with_one_line(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        status = main(argv)
    except SystemExit as exit_:  # argparse refuses the port before the command runs
        status = int(str(exit_.code))
    err = capsys.readouterr().err.strip()
    assert status == 2 and err.startswith(message) and "\n" not in err, err


def test_client_values_are_checked_against_the_control() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        dropdown = server.gui.add_dropdown("Derived", ("a", "b"), initial_value="a")
        slider = server.gui.add_slider("z", min=0.0, max=1.0, step=0.1, initial_value=0.5)
        assert check_client_value(dropdown, {"value": "b"}) == ""
        assert (
            check_client_value(dropdown, {"value": "bogus"})
            == "'Derived' = 'bogus' is not one of its options ['a', 'b']"
        )
        assert (
            check_client_value(slider, {"value": float("nan")}) == "'z' = nan is not a finite number of sensible size"
        )
        assert check_client_value(slider, {"value": "abc"}) == "'z' expects a number, got str"
        assert check_client_value(slider, {"min": -1.0}) == "a client may only change a control's value, not min"
        logged: list[str] = []
        guard = MessageGuard(server.gui, logged.append).install()
        guard._drop("x")
        guard._drop("x")
        assert len(logged) == 1 and guard.dropped == 2
    finally:
        server.stop()


@pytest.mark.slow
def test_random_designs_and_files_never_crash() -> None:
    """A shorter run of bench/fuzz_inputs.py (the README's counts come from the full one)."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    import fuzz_inputs

    designs = fuzz_inputs.fuzz_designs(1000, seed=7)
    files = fuzz_inputs.fuzz_files(150, seed=7)
    assert designs["designs"] == 1000 and designs["feasible (planned and checked)"] > 20, designs
    assert designs["crash"] == 0 and designs["feasible failing the independent check"] == 0, designs
    assert files["crash"] == 0 and files["exit 2"] > 50, files


def test_an_export_refuses_a_file_or_the_current_directory_as_target(
    tmp_path: Path, one_hop_files: dict[str, bytes], monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "plain").write_text("mine")
    with pytest.raises(ExportError, match=r"plain: it exists and is not a directory$"):
        write_export(tmp_path / "plain", one_hop_files)
    assert (tmp_path / "plain").read_text() == "mine"
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ExportError, match=r"it is the current directory; name a folder for it$"):
        write_export(".", one_hop_files)


def test_l_y_profiles_are_bounded() -> None:
    with pytest.raises(InvalidParameter, match=r"^L_y has 4000 knots, more than 1000$"):
        HopParams(L_y=tuple((float(i), 0.0) for i in range(4000)))


def test_a_zero_inertia_written_with_round_off_is_a_point_mass(tmp_path: Path) -> None:
    """iCub's head: principal moments −2.4e-35, 0, 2.4e-35 kg m² (refused as not positive definite before)."""
    tiny = '<inertia ixx="2.4e-35" ixy="0" ixz="0" iyy="0" iyz="0" izz="-2.4e-35"/>'
    r = robot.load(_robot_copy(tmp_path, urdf=(TRUNK_INERTIA, tiny)))
    assert r.total_mass == pytest.approx(18.042, abs=1e-3)
    slightly = '<inertia ixx="2.4e-6" ixy="0" ixz="0" iyy="0" iyz="0" izz="-2.4e-6"/>'  # not round-off: refused
    with pytest.raises(RobotDescriptionError, match=r"link 'trunk_link': inertia tensor is not positive definite"):
        robot.load(_robot_copy(tmp_path / "b", urdf=(TRUNK_INERTIA, slightly)))


def test_a_pitch_axis_off_by_round_off_is_a_pitch_axis(tmp_path: Path) -> None:
    """iCub's ankle axes are 7e-6 off (0, 1, 0): accepted (tolerance 1e-5); a 1e-3 tilt is still refused."""
    r = robot.load(_robot_copy(tmp_path, urdf=('<axis xyz="0 1 0"/>', '<axis xyz="4e-6 1 6e-6"/>')))
    assert "l_hip_pitch" in r.joint_names
    with pytest.raises(RobotDescriptionError, match=r"joint 'l_hip_pitch' turns about .* not about the pitch axis"):
        robot.load(_robot_copy(tmp_path / "b", urdf=('<axis xyz="0 1 0"/>', '<axis xyz="1e-3 1 0"/>')))


def test_a_mesh_linked_from_outside_the_robot_s_folder_is_named_as_such(tmp_path: Path) -> None:
    """A symbolic link into another folder was refused as "file not found" although the file exists."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "foot.stl").write_bytes(b"solid foot\nendsolid foot\n")
    path = _robot_copy(tmp_path, urdf=("<geometry>", '<geometry><mesh filename="foot.stl"/></geometry><geometry>'))
    (path.parent / "foot.stl").symlink_to(elsewhere / "foot.stl")
    with pytest.raises(
        RobotDescriptionError, match=r"'foot\.stl': .* is .*elsewhere/foot\.stl, outside the robot's files"
    ):
        robot.load(path)


def test_a_held_joint_without_limits_holds_still_and_its_torque_is_not_held_to_zero(tmp_path: Path) -> None:
    """A URDF's 0 velocity and effort (Romeo's 24 finger joints) means no limit given: the joint holds its pose."""
    waist = '<limit lower="-0.8" upper="0.8" effort="40" velocity="5"/>'
    path = _robot_copy(tmp_path, None, (waist, '<limit lower="-0.8" upper="0.8" effort="0" velocity="0"/>'))
    biped = robot.load(path)
    assert biped.unlimited_joints == (("waist_yaw",), ("waist_yaw",))
    report = robot.report(biped)
    assert "joints without a velocity limit in the URDF (0; they hold their nominal positions): 1 (waist_yaw)" in report
    assert (
        "joints without an effort limit (their torques go unchecked) in the URDF (0; they hold their nominal "
        "positions): 1 (waist_yaw)"
    ) in report
    j = biped.joint_names.index("waist_yaw")
    assert biped.velocity_cap[j] == biped.effort_cap[j] == np.inf
    design = design_hop(design_params(biped, "default"), biped, 200.0)
    assert design.verdict == "feasible", design.warnings  # as on the bundled robot: nothing held to 0 N m
    assert np.all(design.refs.joint_velocities[:, j] == 0.0)


@pytest.mark.parametrize(
    ("limit", "message"),
    [
        (
            '<limit lower="0" upper="2.3" effort="80" velocity="0"/>',
            r"field 'legs\.left\.knee_pitch': joint 'l_knee_pitch' has velocity limit 0 rad/s and effort 80 N m in "
            r"the URDF: a joint the hops move needs positive limits \(0 means none given\)",
        ),
        (
            '<limit lower="0" upper="2.3" effort="0" velocity="10"/>',
            r"field 'legs\.left\.knee_pitch': joint 'l_knee_pitch' has velocity limit 10 rad/s and effort 0 N m",
        ),
    ],
)
def test_a_moving_joint_needs_positive_limits(tmp_path: Path, limit: str, message: str) -> None:
    knee = '<limit lower="0" upper="2.3" effort="80" velocity="10"/>'
    with pytest.raises(RobotDescriptionError, match=message):
        robot.load(_robot_copy(tmp_path, None, (knee, limit)))


def test_a_massless_link_on_a_joint_of_its_own_simulates(tmp_path: Path) -> None:
    """A frame between two joints (the human model's virtual upper legs): MuJoCo refused the massless moving body."""
    from core.dynamics.elastic_model import MIN_BODY_MASS, build_elastic_model

    massless = (
        '<mass value="0.35"/>\n      <inertia ixx="0.000186666667" ixy="0" ixz="0" iyy="0.000186666667" iyz="0" '
        'izz="0.00028"/>',
        '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
    )
    r = robot.load(_robot_copy(tmp_path, ("total_mass = 18.042", "total_mass = 17.692"), massless))
    assert r.total_mass == pytest.approx(17.692, abs=1e-3)
    model = build_elastic_model(r).model
    assert model.body("waist_yaw_link").mass[0] == MIN_BODY_MASS
    assert model.body("waist_roll_link").mass[0] == 0.35  # a link with its own mass keeps it
