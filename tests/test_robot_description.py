"""robot.toml: loading by name and path, and every bad description refused with a message naming the field."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

import robot
from robot._load import ROBOTS_DIR
from robot.errors import RobotDescriptionError

BASE = ROBOTS_DIR / "compliant_biped" / "robot.toml"
URDF = ROBOTS_DIR / "compliant_biped" / "compliant_biped.urdf"
LINKS = (
    "pelvis, l_hip_yaw_link, l_hip_roll_link, l_thigh_link, l_shank_link, l_ankle_link, l_foot_link, l_sole, "
    "r_hip_yaw_link, r_hip_roll_link, r_thigh_link, r_shank_link, r_ankle_link, r_foot_link, r_sole, "
    "waist_yaw_link, waist_roll_link, trunk_link"
)
JOINTS = (
    "l_hip_yaw, l_hip_roll, l_hip_pitch, l_knee_pitch, l_ankle_pitch, l_ankle_roll, r_hip_yaw, r_hip_roll, "
    "r_hip_pitch, r_knee_pitch, r_ankle_pitch, r_ankle_roll, waist_yaw, waist_roll, waist_pitch"
)


def _write(tmp_path: Path, *replacements: tuple[str, str]) -> Path:
    text = BASE.read_text().replace('urdf = "compliant_biped.urdf"', f'urdf = "{URDF}"')
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _message(path: Path) -> str:
    with pytest.raises(RobotDescriptionError) as info:
        robot.load(path)
    return str(info.value)


def test_bundled_robots_and_load_by_name_path_or_folder(tmp_path: Path) -> None:
    assert robot.available_robots() == ("compliant_biped", "g1", "talos")
    by_name = robot.load("compliant_biped")
    by_path = robot.load(BASE)
    by_folder = robot.load(BASE.parent)
    copy = robot.load(_write(tmp_path))
    assert by_name.description_path == by_path.description_path == by_folder.description_path == BASE
    assert copy.urdf_path == by_name.urdf_path == URDF
    assert copy.joint_names == by_name.joint_names
    assert robot.load().name == "compliant_biped"


def test_the_package_urdf_resolves_through_the_installed_package() -> None:
    talos = robot.load("talos")
    assert talos.package_dir is not None
    assert talos.urdf_path == talos.package_dir / "example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
    assert talos.urdf_path.is_file()
    assert talos.hop_preset == {
        "z0": 0.7686,
        "z_d": 0.6832,
        "delta_1": 0.7035,
        "v_m": 0.0584,
        "hops": 3,
        "derive": "T_f",
    }


def test_unknown_robot_lists_the_bundled_ones() -> None:
    with pytest.raises(RobotDescriptionError) as info:
        robot.load("nao")
    assert str(info.value) == (
        "robot description 'nao' not found: neither a robot.toml path nor a bundled robot; "
        "bundled robots: compliant_biped, g1, talos"
    )


def test_missing_urdf_file(tmp_path: Path) -> None:
    path = _write(tmp_path, (f'urdf = "{URDF}"', 'urdf = "missing.urdf"'))
    assert _message(path) == f"{path}: field 'urdf': file not found: {tmp_path / 'missing.urdf'}"


def test_unknown_package(tmp_path: Path) -> None:
    path = _write(tmp_path, ('name = "compliant_biped"', 'name = "x"\npackage = "robot-zoo"'))
    assert _message(path) == f"{path}: field 'package': unknown package 'robot-zoo'; valid packages: example-robot-data"


def test_unknown_joint_lists_the_valid_joints(tmp_path: Path) -> None:
    path = _write(tmp_path, ('knee_pitch = "l_knee_pitch"', 'knee_pitch = "l_knee"'))
    assert _message(path) == (
        f"{path}: field 'legs.left.knee_pitch': unknown joint 'l_knee' in compliant_biped.urdf; valid joints: {JOINTS}"
    )


def test_unknown_sole_frame_lists_the_valid_frames(tmp_path: Path) -> None:
    path = _write(tmp_path, ('sole_frame = "r_sole"', 'sole_frame = "r_toe"'))
    assert _message(path) == (
        f"{path}: field 'legs.right.sole_frame': unknown frame 'r_toe' (or give sole_parent and sole_offset); "
        f"valid frames: {LINKS}"
    )


def test_sole_frame_from_a_parent_link_and_offset(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        (
            'sole_frame = "l_sole"',
            'sole_frame = "left_sole_made"\nsole_parent = "l_foot_link"\nsole_offset = [0, 0, -0.0603]',
        ),
    )
    made, bundled = robot.load(path), robot.load("compliant_biped")
    q_sag = [-0.5, 1.2, -0.7]
    assert made.legs[0].sole_frame == "left_sole_made"
    assert made.com_in_sole(q_sag) == pytest.approx(bundled.com_in_sole(q_sag), abs=1e-15)


def test_a_made_sole_frame_may_not_take_an_existing_frame_s_name(tmp_path: Path) -> None:
    """The made frame under an existing name was planned on, while the export check found the URDF's frame."""
    path = _write(
        tmp_path,
        (
            'sole_frame = "l_sole"',
            'sole_frame = "l_sole"\nsole_parent = "l_foot_link"\nsole_offset = [0.03, 0, -0.0603]',
        ),
    )
    assert _message(path) == (
        f"{path}: field 'legs.left.sole_frame': frame 'l_sole' exists already (in compliant_biped.urdf or as the "
        "other leg's sole): sole_parent and sole_offset make a new frame, so give it a new name, or leave both out "
        "to use the existing frame"
    )
    both = 'sole_frame = "made"\nsole_parent = "l_foot_link"\nsole_offset = [0, 0, -0.0603]'
    path = _write(
        tmp_path, ('sole_frame = "l_sole"', both), ('sole_frame = "r_sole"', both.replace("l_foot", "r_foot"))
    )
    assert "field 'legs.right.sole_frame': frame 'made' exists already" in _message(path)


def test_a_fixed_joint_named_as_a_pitch_joint(tmp_path: Path) -> None:
    path = _write(tmp_path, ('ankle_pitch = "l_ankle_pitch"', 'ankle_pitch = "l_sole_fixed"'))
    assert _message(path) == (
        f"{path}: field 'legs.left.ankle_pitch': 'l_sole_fixed' is a fixed joint in compliant_biped.urdf, not a "
        f"moving one; valid joints: {JOINTS}"
    )


def test_unknown_sole_parent_link(tmp_path: Path) -> None:
    path = _write(
        tmp_path, ('sole_frame = "l_sole"', 'sole_frame = "s"\nsole_parent = "l_toe_link"\nsole_offset = [0, 0, 0]')
    )
    assert _message(path) == f"{path}: field 'legs.left.sole_parent': unknown link 'l_toe_link'; valid links: {LINKS}"


def test_non_sagittal_axis(tmp_path: Path) -> None:
    path = _write(tmp_path, ('hip_pitch = "l_hip_pitch"', 'hip_pitch = "l_hip_roll"'))
    assert _message(path) == (
        f"{path}: field 'legs.left.hip_pitch': joint 'l_hip_roll' turns about [1.0, 0.0, 0.0] in the base frame at "
        "the zero posture, not about the pitch axis (0, ±1, 0)"
    )


def test_non_sagittal_trunk_joint(tmp_path: Path) -> None:
    path = _write(tmp_path, ('pitch_joint = "waist_pitch"', 'pitch_joint = "waist_yaw"'))
    assert _message(path) == (
        f"{path}: field 'trunk.pitch_joint': joint 'waist_yaw' turns about [0.0, 0.0, 1.0] in the base frame at "
        "the zero posture, not about the pitch axis (0, ±1, 0); if it is a pitch joint, the URDF's root link has y "
        "up: add a z-up root link in a copy"
    )


def test_joint_of_the_other_leg(tmp_path: Path) -> None:
    path = _write(tmp_path, ('ankle_pitch = "l_ankle_pitch"', 'ankle_pitch = "r_ankle_pitch"'))
    assert (
        _message(path)
        == f"{path}: field 'legs.left.ankle_pitch': joint 'r_ankle_pitch' does not carry the sole 'l_sole'"
    )


def test_sync_sign_against_the_axes(tmp_path: Path) -> None:
    path = _write(tmp_path, ('sole_frame = "r_sole"\nsign = 1', 'sole_frame = "r_sole"\nsign = -1'))
    assert _message(path) == (
        f"{path}: field 'legs.right.sign': -1 moves 'r_ankle_pitch' against 'l_ankle_pitch' (their axes are +1y and "
        "+1y); valid: 1"
    )


def test_sign_must_be_plus_or_minus_one(tmp_path: Path) -> None:
    path = _write(tmp_path, ('sole_frame = "r_sole"\nsign = 1', 'sole_frame = "r_sole"\nsign = 2'))
    assert _message(path) == f"{path}: field 'legs.right.sign': expected 1 or -1 (q_right = sign * q_sag), got 2.0"


def test_negative_stiffness(tmp_path: Path) -> None:
    text = BASE.read_text()
    first = text[text.index("[[compliant]]") :].split("stiffness = ", 1)[1].split("\n", 1)[0]
    path = _write(tmp_path, (f"stiffness = {first}", "stiffness = -5.0"))
    assert _message(path) == (
        f"{path}: field 'compliant[0].stiffness': must be > 0 [N m/rad], got -5.0 for joint 'l_ankle_pitch'"
    )


def test_unknown_compliant_joint(tmp_path: Path) -> None:
    path = _write(tmp_path, ('joint = "r_knee_pitch"', 'joint = "r_knee_spring"'))
    assert _message(path) == (
        f"{path}: field 'compliant[3].joint': unknown joint 'r_knee_spring' in compliant_biped.urdf; "
        f"valid joints: {JOINTS}"
    )


def test_malformed_toml(tmp_path: Path) -> None:
    path = _write(tmp_path, ("[sole]", "[sole"))
    with pytest.raises(tomllib.TOMLDecodeError) as toml_error:
        tomllib.loads(path.read_text())
    assert _message(path) == f"{path}: malformed TOML: {toml_error.value}"


def test_missing_field_and_wrong_type(tmp_path: Path) -> None:
    path = _write(tmp_path, ('hip_pitch = "l_hip_pitch"\n', ""))
    assert _message(path) == f"{path}: field 'legs.left.hip_pitch': missing"
    path = _write(tmp_path, ("x = [-0.085, 0.085]", 'x = "wide"'))
    assert _message(path) == f"{path}: field 'sole.x': expected a list, got 'wide'"
    path = _write(tmp_path, ("x = [-0.085, 0.085]", "x = [0.085, -0.085]"))
    assert _message(path) == f"{path}: field 'sole.x': expected [min, max] with min < max [m], got [0.085, -0.085]"


def test_missing_description_file(tmp_path: Path) -> None:
    with pytest.raises(RobotDescriptionError) as info:
        robot.load(tmp_path / "robot.toml")
    assert str(info.value) == (
        f"robot description {str(tmp_path / 'robot.toml')!r} not found: neither a robot.toml path nor a bundled "
        "robot; bundled robots: compliant_biped, g1, talos"
    )


def test_nominal_outside_the_joint_limits(tmp_path: Path) -> None:
    text = BASE.read_text()
    line = next(line for line in text.splitlines() if line.startswith("sagittal = "))
    path = _write(tmp_path, (line, "sagittal = [-0.6, -0.2, -0.6]"))
    assert _message(path) == (
        f"{path}: field 'nominal': joint 'l_knee_pitch' at -0.2 rad is outside its limits [0, 2.3] rad"
    )


def test_documented_mass_must_match_the_urdf(tmp_path: Path) -> None:
    path = _write(tmp_path, ("total_mass = 18.042", "total_mass = 17.772"))
    assert _message(path) == f"{path}: field 'total_mass': 17.772 kg documented but the URDF weighs 18.042 kg"


def test_tilted_soles_at_the_nominal_posture(tmp_path: Path) -> None:
    path = _write(tmp_path, ("[nominal]", "[nominal.joints]\nl_ankle_roll = 0.1\n\n[nominal]"))
    assert _message(path) == (
        f"{path}: field 'nominal': the soles are not flat on one plane at the nominal posture: the right sole is "
        "tilted by 0.1 rad and 0.0153 m above the left one (tolerances 0.0001 rad, 2e-06 m)"
    )


@pytest.mark.parametrize(
    ("joint", "message"),
    [
        (  # the resonance and hop models carry springs in the ankle, knee and hip pitch only: it was ignored
            "r_hip_roll",
            "field 'compliant[3].joint': joint 'r_hip_roll' is not a legs' ankle_pitch, knee_pitch or hip_pitch: "
            "the hop's model (the sagittal chain, both legs in sync) has its springs there only, and one elsewhere "
            "would go unmodelled",
        ),
        (  # the left knee keeps its spring, the right one's moves to the hip
            "r_hip_pitch",
            "field 'compliant[1].joint': joint 'l_knee_pitch' (legs.left.knee_pitch) is compliant but its twin "
            "'r_knee_pitch' (legs.right.knee_pitch) is not: the legs move in sync, so their springs come in pairs; "
            "add a [[compliant]] entry for 'r_knee_pitch', or remove this one",
        ),
    ],
)
def test_springs_only_on_the_legs_pitch_joints_and_in_pairs(tmp_path: Path, joint: str, message: str) -> None:
    path = _write(tmp_path, ('joint = "r_knee_pitch"', f'joint = "{joint}"'))
    assert _message(path) == f"{path}: {message}"


@pytest.mark.parametrize("rpy", ["3.141592653589793 0 0", "0 1.5707963267948966 0", "0 -1.5707963267948966 0"])
def test_a_sole_frame_facing_down_or_sideways_is_refused_naming_it(tmp_path: Path, rpy: str) -> None:
    """Loaded, a sole facing down stood the robot on its head: every height came out negative and "z0 = -0.858 m
    must be positive" (the derived default's z0, whatever the user set) was all a user saw."""
    turned = tmp_path / "turned.urdf"
    sole = '<origin xyz="0 0 -0.0603" rpy="0 0 0"/>'
    text = URDF.read_text()
    assert text.count(sole) == 2
    turned.write_text(text.replace(sole, f'<origin xyz="0 0 -0.0603" rpy="{rpy}"/>'))
    path = _write(tmp_path, (f'urdf = "{URDF}"', f'urdf = "{turned}"'))
    message = _message(path)
    assert re.fullmatch(
        rf"{re.escape(str(path))}: field 'legs\.left\.sole_frame': at the nominal posture the CoM lies at \[.*\] m in "
        r"the frame 'l_sole' of the URDF: a sole frame's z must point up, out of the ground, towards the body \(the "
        r"robot stands on its soles with their z up\)",
        message,
    ), message


@pytest.mark.parametrize(
    ("old", "new", "field", "valid"),
    [
        ("total_mass = 18.042", "total_mas = 18.042", "total_mas", "name, package, urdf, total_mass"),
        ("sign = 1", "sing = 1", "legs.left.sing", "ankle_pitch, knee_pitch, hip_pitch, sign"),
        ('pitch_joint = "waist_pitch"', 'pitch_join = "waist_pitch"', "trunk.pitch_join", "pitch_joint"),
        ("x = [-0.085, 0.085]", "x = [-0.085, 0.085]\nz = 0.0", "sole.z", "x, y"),
        ('joint = "l_ankle_pitch"', 'joint = "l_ankle_pitch"\nk = 1.0', "compliant[0].k", "joint, stiffness"),
        ("[nominal]", "[hop_presets]\nz0 = 0.4\n\n[nominal]", "hop_presets", "hop_preset, simulation"),
    ],
)
def test_an_unknown_field_is_refused_with_the_valid_ones(
    tmp_path: Path, old: str, new: str, field: str, valid: str
) -> None:
    """A typo (``sing = 1``, ``[hop_presets]``) was read as nothing at all: the robot loaded without it."""
    path = _write(tmp_path, (old, new))
    message = _message(path)
    assert message.startswith(f"{path}: field {field!r}: unknown field; valid: ") and valid in message, message


def test_a_sole_offset_without_its_parent_link_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, ('sole_frame = "l_sole"', 'sole_frame = "l_sole"\nsole_offset = [0.0, 0.0, -0.06]'))
    assert _message(path) == (
        f"{path}: field 'legs.left.sole_offset': given without sole_parent (the link it is measured in)"
    )
