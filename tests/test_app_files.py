# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Headless tests of the web app's Files tab: export against the command line, design files, resonance, replay."""

from __future__ import annotations

import copy
import io
import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import app.compute
from app.cli import main
from app.files import design_json, parse_design
from app.server import App
from core import HopParams, InvalidParameter
from core.defaults import design_params
from core.plan.params import MAX_HOPS
from core.resonance.model import resonance_frequencies

ROOT = Path(__file__).resolve().parents[1]
EXPORTED = ("plan.csv", "refs.csv", "refs.json")


def _gui_export(app: App) -> dict[str, bytes]:
    app.files.export_zip.value = True
    name, content = app.files.downloads[-1]
    assert name == "hop_export.zip"
    with zipfile.ZipFile(io.BytesIO(content)) as archive:
        assert sorted(archive.namelist()) == list(EXPORTED)
        return {member: archive.read(member) for member in EXPORTED}


def _cli_export(tmp_path: Path, *options: str) -> dict[str, bytes]:
    out = tmp_path / "cli"
    assert main(["export", "--out", str(out), *options]) == 0
    return {name: (out / name).read_bytes() for name in EXPORTED}


def _no_recompute(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_: object, **__: object) -> None:
        raise AssertionError("export recomputed the design in the callback thread")

    monkeypatch.setattr(app.compute, "compute_view", refuse)


def test_default_design_exports_the_command_lines_bytes(
    app: App, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The GUI's first design against ``hop-designer export`` with no options, all three files."""
    _no_recompute(monkeypatch)  # the shown design is the controls' design: exported as is
    gui = _gui_export(app)
    cli = _cli_export(tmp_path)
    for name in EXPORTED:
        assert gui[name] == cli[name], name
    assert json.loads(gui["refs.json"])["parameters"]["T_f"] == app.controls.preset_params("default").T_f
    app.files.export_refs.value = True
    name, content = app.files.downloads[-1]
    assert name == "refs.csv" and content == cli["refs.csv"] and content.startswith(b"time,")


@pytest.mark.parametrize(
    ("gui_change", "options"),
    [({"z_d": 0.371}, ("--set", "z_d=0.371")), ({"derive": "z_d (lowest CoM)"}, ("--set", "derive=z_d"))],
    ids=["z_d", "derive"],
)
def test_a_changed_design_exports_the_command_lines_bytes(
    app: App, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, gui_change: dict[str, Any], options: tuple[str, ...]
) -> None:
    for key, value in gui_change.items():
        handle = app.controls.derive if key == "derive" else app.controls.sliders[key]
        handle.value = value
        assert app.wait_idle()
    _no_recompute(monkeypatch)
    gui = _gui_export(app)
    cli = _cli_export(tmp_path, *options)
    for name in EXPORTED:
        assert gui[name] == cli[name], name


def test_a_design_whose_file_fails_its_check_is_not_exported_and_the_advice_fits_the_app(app: App) -> None:
    """The paper preset with z_d one step past g/ω² plans (hip 35× its torque) but moves too fast for 1 kHz.

    The refusal said "the current design is infeasible (… raise --rate)": neither holds in the app.
    """
    app.controls.preset.value = "paper"
    assert app.wait_shown()  # the fixes are not read
    app.controls.sliders["z_d"].value = 0.349
    assert app.wait_shown() and app.status.state.level == "limits"
    count = len(app.files.downloads)
    assert not app.files.export(None, zipped=True)
    assert len(app.files.downloads) == count
    message = app.files.export_message.content
    assert message.startswith("**Not exported: the exported motion fails its independent check: "), message
    assert "velocity column does not match its positions" in message and "infeasible" not in message
    assert "the app exports at 1000 Hz; `hop-designer export --rate` exports finer)" in message
    assert "raise --rate" not in message
    app.controls.preset.value = "default"
    assert app.wait_shown()


def test_an_infeasible_design_is_not_exported(app: App) -> None:
    """The scene keeps the last feasible motion (stale); the export refuses rather than send it."""
    app.controls.sliders["delta_1"].value = 0.845  # the identified δ₁: z_d = 0.30 m has no bottom there
    app.controls.sliders["z_d"].value = 0.30
    assert app.wait_shown()  # the fixes are not read
    assert app.stale
    count = len(app.files.downloads)
    assert not app.files.export(None, zipped=True)
    assert not app.files.export(None, zipped=False)
    app.files.export_zip.value = True
    assert len(app.files.downloads) == count
    message = app.files.export_message.content
    assert message.startswith("**Not exported: the current design is infeasible") and "g/ω²" in message
    assert not app.files.download_replay(None)  # nor the replay of the stale motion
    assert len(app.files.downloads) == count
    assert app.files.replay_message.content.startswith("**Not recorded:** the current design is infeasible")


def test_bad_design_files_change_nothing(
    app: App, controls_state: Callable[[App], dict[str, tuple[float, float, float, bool]]]
) -> None:
    before = app.controls.get_params()
    sliders, presets, view, serial = controls_state(app), app.controls.preset_names, app.view, app.last_serial
    bad = {
        "broken.json": (b"{ not json", "not valid JSON"),
        "list.json": (b"[1, 2, 3]", "must hold a JSON object"),
        "unknown.json": (json.dumps({"z0": 0.4, "bogus": 1}).encode(), "unknown parameter bogus"),
        "range.json": (json.dumps({"t_mx": 1.5}).encode(), "t_mx = 1.500 must lie strictly between 0 and 1"),
        "type.json": (json.dumps({"z0": "high"}).encode(), "z0 must be a number, got 'high'"),
        "hops_type.json": (json.dumps({"hops": 2.5}).encode(), "hops must be a whole number"),
        "knots.json": (json.dumps({"L_y": [[1.0]]}).encode(), "L_y must be a list of [time [s], L_y [kg·m²/s]] pairs"),
        "binary.json": (b"\xff\xfe\x00", "design file is not UTF-8 text"),
        "z0.json": (json.dumps({"z0": 5.0}).encode(), "z₀ = 5 m is outside the slider's range [0.236, 0.436] m"),
        "hops.json": (json.dumps({"hops": 100000}).encode(), f"hops = 100000 must lie between 1 and {MAX_HOPS}"),
        "hops_slider.json": (json.dumps({"hops": 50}).encode(), "hops = 50 is outside the slider's range [1, 10]"),
        "v_m.json": (json.dumps({"v_m": -0.1}).encode(), "v_m = -0.1 m/s is outside the slider's range [0, 0.3]"),
        "reach.json": (
            json.dumps({"x0": 0.06, "z_d": 0.25}).encode(),
            "z_d = 0.25 m is outside the robot's reachable CoM heights [0.279, 0.431] m at x0 = 0.06 m",
        ),
        "far.json": (json.dumps({"x0": 5.0}).encode(), "x0 = 5 m: no reachable CoM height there"),
    }
    for name, (content, expected) in bad.items():
        assert not app.files.load_design(name, content)
        message = app.files.message.content
        assert message.startswith(f"**Not loaded:** {name}: "), message
        assert expected in message, message
        assert "Traceback" not in message and "Error" not in message
    assert controls_state(app) == sliders
    assert app.controls.preset_names == presets
    assert app.view is view
    assert app.last_serial == serial
    assert app.controls.get_params() == before
    with pytest.raises(InvalidParameter, match="unknown parameter bogus"):
        parse_design(bad["unknown.json"][0], app.base)


def test_save_and_load_design_round_trip(app: App) -> None:
    app.controls.sliders["v_m"].value = 0.07
    assert app.wait_idle()
    app.files.save.value = True
    name, content = app.files.downloads[-1]
    assert name == "design.json"
    assert app.files.message.content.startswith("**Saved** design.json")
    saved = parse_design(content, app.base)
    assert saved.v_m == pytest.approx(0.07)
    assert saved.T_f == app.controls.preset_params("default").T_f  # the given value, not the derived one
    app.controls.preset.value = "default"
    assert app.wait_idle()
    assert app.files.load_design("mine.json", content)
    assert app.wait_idle()
    assert app.controls.get_params() == saved
    assert "mine" in app.controls.preset_names
    assert HopParams.from_dict(json.loads(design_json(saved))["params"]) == saved


def test_a_partial_design_file_loads_over_the_default_preset_as_the_command_line_reads_it(app: App) -> None:
    """{"v_m": 0.02} was loaded over HopParams' own defaults (z0 0.405, δ₁ 0.845, x0 0), --params over the preset."""
    content = json.dumps({"v_m": 0.02}).encode()
    assert app.files.load_design("slow.json", content), app.files.message.content
    assert app.wait_idle()
    expected = design_params(app.robot, "default", {"v_m": 0.02})
    assert app.controls.get_params() == expected
    assert (expected.z0, expected.delta_1, expected.x0) == (0.38, 1.0396, None)


def test_resonance_model_and_identification_into_the_slider(app: App) -> None:
    params = app.controls.get_params()
    model = resonance_frequencies(app.robot, z0=params.z0, com_x=params.stance_x)
    assert app.files.model.content.startswith(f"Model δ₁ = {model.delta1:.3f} Hz, δ₂ = {model.delta2:.3f} Hz")
    log = (ROOT / "static" / "example_chirp_log.csv").read_bytes()
    assert app.files.identify("example_chirp_log.csv", log)
    result = app.files.identified
    assert result is not None
    assert "Identified δ₁" in app.files.identified_text.content
    assert app.files.amplitude.visible and len(app.files.amplitude.data[0]) > 10
    app.files.use_identified.value = True
    assert app.wait_idle()
    assert app.controls.sliders["delta_1"].value == pytest.approx(round(result.delta1.frequency, 4))
    assert not app.files.identify("bad.csv", b"time,frequency\n0,1\n")
    assert app.files.identified_text.content.startswith("**Not identified:**")


def test_the_replay_copies_the_live_urdf_only_while_the_playback_waits(
    app: App, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The playback poses the live URDF from its thread; a copy taken meanwhile failed at times ("dictionary
    changed size during iteration"), so the replay copies it under the app's lock and poses only its copy."""
    locked: list[bool] = []
    deepcopy = copy.deepcopy

    def watched(value: Any, *args: Any) -> Any:
        if value is app.robot.urdf:
            locked.append(app._lock._is_owned())  # type: ignore[attr-defined]
        return deepcopy(value, *args)

    monkeypatch.setattr(copy, "deepcopy", watched)
    app.simulation.toggle.value = True  # the simulated robot in the replay too
    assert app.simulation.wait_idle()
    assert app.files.download_replay(None)
    assert locked == [True]


def test_html_replay_is_a_standalone_page(app: App) -> None:
    assert app.files.download_replay(None)
    name, content = app.files.downloads[-1]
    assert name == "hop_replay.html"
    assert content.startswith(b"<!") and b"__VISER_EMBED_DATA__" in content


def test_a_fix_is_judged_on_the_design_the_files_tab_exports(app: App) -> None:
    """A candidate fix is confirmed at the full rate as the Files tab exports it, the ZMP placed: a near miss with the
    ZMP at the sole's centre that the placed ZMP makes clean is a fix that keeps the limits (and its files export)."""
    from app.compute import export_files
    from core.census import grid_for
    from core.pipeline import design_hop
    from core.plan.robot_presets import for_robot

    near = (0.845, 0.42, 0.36, 0.04)  # (δ₁, z₀, z_d, v_m): the hip 1.05× its speed limit at 1 kHz, centred
    params = for_robot(
        next(p for p in grid_for(app.robot) if (round(p.delta_1, 3), p.z0, p.z_d, p.v_m) == near), app.robot
    )
    centred = design_hop(params, app.robot, app.full_rate_hz, place_zmp=False)
    assert (
        centred.worst_limit is not None and 1.0 < centred.worst_limit.ratio < 1.1
    )  # the control: centred, a near miss
    files = export_files(params, app.robot, app.full_rate_hz, None)  # what the Files tab writes
    assert json.loads(files["refs.json"])["verdict"] == "feasible"
    assert app._judge(params, app.full_rate_hz)  # judged on that design: a fix that keeps every limit
