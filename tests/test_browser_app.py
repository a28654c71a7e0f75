"""Browser tests of the web app with Playwright and Debian's Chromium (no browser download).

Skipped when /usr/bin/chromium is missing, unless the environment variable CI is set: then they fail.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from shared import open_app_page, require_chromium, running_app, wait_until

from app._chromium import chromium_context
from app._page import commit_latency
from app._screenshots import take_screenshots
from app.server import App
from app.simulated import MOTOR_LABELS

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
SLIDER_LABELS = ("z₀ [m]", "z_d [m]", "v_m [m/s]", "t_mx [×T_s]", "T_f [s]", "δ₁ [Hz]")

require_chromium()


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    with running_app() as application:
        yield application


@pytest.fixture(scope="module")
def browser_context(app: App) -> Iterator[Any]:
    # a 13-inch laptop's window: every control and the status in view, and software WebGL draws a smaller canvas
    # (a tenth to a fifth less CPU than 1400×900 or 1400×1000 for the same tests)
    with chromium_context(1280, 800, accept_downloads=True) as context:
        yield context


@pytest.fixture(scope="module")
def page(app: App, browser_context: Any) -> Any:
    return open_app_page(browser_context, app)


def _slider_id(page: Any, label: str) -> str:
    uuid = page.locator("label", has_text=label).first.get_attribute("for")
    assert uuid
    return str(uuid)


def _number_box(page: Any, label: str) -> Any:
    return page.locator(f'[id="{_slider_id(page, label)}"] ~ div input.mantine-NumberInput-input')


def _wait_text(page: Any, text: str, timeout_ms: float = 10_000) -> None:
    page.wait_for_function("(t) => document.body.innerText.includes(t)", arg=text, timeout=timeout_ms, polling="raf")


def _set_number(page: Any, label: str, value: str) -> None:
    box = _number_box(page, label)
    box.fill(value)
    time.sleep(0.15)  # a person's Enter comes a moment later (and clear of viser's 50 ms message throttle)
    box.press("Enter")


def test_six_sliders_are_found_by_their_labels(page: Any) -> None:
    for label in SLIDER_LABELS:
        uuid = _slider_id(page, label)
        thumb = page.locator(f'[id="{uuid}"] [role="slider"]')
        assert thumb.count() == 1
        assert float(thumb.get_attribute("aria-valuenow")) >= 0.0, label
        assert _number_box(page, label).count() == 1
    _wait_text(page, "Feasible")


def test_z_d_through_its_number_box_changes_status_and_derived_values(app: App, page: Any) -> None:
    assert app.view is not None
    _wait_text(page, f"{app.view.plan.derived.z_d:.3f} m")
    _set_number(page, "z_d [m]", "0.372")
    _wait_text(page, "0.372 m")
    # The text shows with the preview; the final pass follows it (wait_idle alone can fall between the two).
    assert wait_until(lambda: app.wait_idle(0.1) and app.view is not None and abs(app.view.params.z_d - 0.372) < 1e-9)
    thumb = page.locator(f'[id="{_slider_id(page, "z_d [m]")}"] [role="slider"]')
    assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(0.372)
    # Infeasible (at the identified δ₁, in place): the status says so with the fix, and the scene keeps the
    # last feasible motion.
    _set_number(page, "δ₁ [Hz]", "0.845")
    _set_number(page, "v_m [m/s]", "0")
    _set_number(page, "z_d [m]", "0.362")
    assert app.wait_idle()
    _set_number(page, "z_d [m]", "0.3")
    _wait_text(page, "Infeasible: the CoM's lowest point must be above 0.348 m")
    assert app.wait_idle(60.0)  # the fixes follow the verdict once they are confirmed (seconds on a loaded machine)
    _wait_text(page, "raise z_d to 0.349 m")
    _wait_text(page, "last feasible motion")
    _set_number(page, "z_d [m]", "0.362")
    page.wait_for_function(
        "() => document.querySelector('.hop-status-line').innerText.match(/^(Feasible|Exceeds limits)/)",
        timeout=10_000,
    )


def test_the_derived_slider_s_number_box_changes_nothing_and_says_so(app: App, page: Any) -> None:
    assert app.wait_idle() and app.view is not None and app.controls.derive_key == "T_f"
    shown = f"{app.view.plan.derived.T_f:.3f}"
    box = _number_box(page, "T_f [s]")
    thumb = page.locator(f'[id="{_slider_id(page, "T_f [s]")}"] [role="slider"]')
    before = float(thumb.get_attribute("aria-valuenow"))
    view = app.view
    # viser 1.1 leaves the number box beside a disabled slider editable (README): typing must be refused by the
    # app. Should a later viser disable the box, this fails and the test must be rewritten for that case.
    assert not box.is_disabled() and box.get_attribute("readonly") is None
    box.fill("0.1")
    box.press("Enter")
    _wait_text(page, "T_f = 0.1 s is derived")
    assert app.wait_idle()
    assert app.view is view  # nothing recomputed
    page.wait_for_function(
        '([uuid, v]) => Math.abs(Number(document.querySelector(`[id="${uuid}"] [role=slider]`)'
        ".getAttribute('aria-valuenow')) - v) < 1e-9",
        arg=[_slider_id(page, "T_f [s]"), before],
        timeout=10_000,
    )
    page.wait_for_function("(b) => b.value !== '0.1'", arg=box.element_handle(), timeout=5_000)
    assert float(box.input_value()) == pytest.approx(float(shown), abs=1e-3), box.input_value()


def test_each_committed_z_d_shows_in_the_derived_values(app: App, page: Any) -> None:
    """Enter in the number box puts each new value into the derived values on screen (timings: bench/)."""
    for value in ("0.361", "0.366", "0.371", "0.362"):
        assert app.wait_idle()
        latency = commit_latency(page, "z_d [m]", value, f"{value} m")  # raises when the value never shows
        assert app.wait_idle() and app.view is not None and app.view.params.z_d == pytest.approx(float(value))
        print(f"z_d = {value} m on the page {latency:.0f} ms after Enter")


def test_play_and_scrub(app: App, page: Any) -> None:
    """Play moves the time on, Pause holds it, and the page shows the frame of the paused time.

    The time is read while it plays (the default motion lasts 2.7 s and loops: under load a click can land more
    than that after the last), and the text expected is the drawn frame's, whose time is the nearest sample's.
    """
    assert app.wait_idle()  # no design of an earlier test still arriving
    _set_number(page, "Time [s]", "0.2")
    _wait_text(page, "at t = 0.20 s")
    assert app.playback.t == pytest.approx(0.2)
    page.get_by_role("button", name="Play").click()
    page.get_by_role("button", name="Pause").wait_for(timeout=5_000)
    assert wait_until(lambda: app.playback.t > 0.5, timeout=10.0)  # it plays (polled well within a loop)
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Play").wait_for(timeout=5_000)
    paused = app.playback.t
    time.sleep(0.5)
    assert app.playback.t == paused  # Pause holds the time
    view = app.view
    assert view is not None
    _wait_text(page, f"at t = {view.samples.t[view.index_at(paused)]:.2f} s")


def test_several_tabs_share_the_design_and_leave_no_thread(app: App, page: Any, browser_context: Any) -> None:
    threads = threading.active_count()
    other = open_app_page(browser_context, app)
    _set_number(other, "v_m [m/s]", "0.005")
    page.wait_for_function(  # the first tab sees the shared slider move
        "(u) => document.querySelector(`[id=\"${u}\"] [role=slider]`).getAttribute('aria-valuenow') === '0.005'",
        arg=_slider_id(page, "v_m [m/s]"),
        timeout=10_000,
    )
    other.close()
    time.sleep(0.5)
    assert app.wait_idle()
    assert threading.active_count() <= threads
    assert len(app.server.get_clients()) == 1


def test_download_export_and_design_then_upload_a_design(app: App, page: Any, tmp_path: Path) -> None:
    page.get_by_role("tab", name="Files").click()
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Export refs.csv").click()
    refs = Path(info.value.path()).read_text().splitlines()
    header = refs[0].split(",")
    assert header[0] == "time" and "l_knee_pitch" in header and "l_knee_pitch_vel" in header
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Save design").click()
    saved = json.loads(Path(info.value.path()).read_text())
    assert saved["params"]["v_m"] == pytest.approx(app.controls.get_params().v_m)
    # Upload a changed design.
    saved["params"]["v_m"] = 0.01
    design = tmp_path / "uploaded.json"
    design.write_text(json.dumps(saved))
    button_id = page.get_by_role("button", name="Load design").get_attribute("id")
    page.locator(f'[id="file_upload_{button_id}"]').set_input_files(str(design))
    _wait_text(page, "Loaded uploaded.json")
    assert app.wait_idle()
    assert app.controls.get_params().v_m == pytest.approx(0.01)
    # A bad file changes nothing.
    bad = tmp_path / "bad.json"
    bad.write_text('{"t_mx": 1.5}')
    page.locator(f'[id="file_upload_{button_id}"]').set_input_files(str(bad))
    _wait_text(page, "Not loaded: bad.json")
    assert app.controls.get_params().v_m == pytest.approx(0.01)


def test_upload_a_chirp_log_then_use_the_identified_and_the_model_delta_1(app: App, page: Any) -> None:
    from core.resonance.chirp_log import read_chirp_log
    from core.resonance.identify import identify_resonance

    log = ROOT / "static" / "example_chirp_log.csv"
    expected = identify_resonance(read_chirp_log(log)).delta1.frequency
    page.get_by_role("tab", name="Files").click()
    button_id = page.get_by_role("button", name="Identify δ₁ from a chirp log").get_attribute("id")
    page.locator(f'[id="file_upload_{button_id}"]').set_input_files(str(log))
    _wait_text(page, f"Identified δ₁ = {expected:.4f} ± ", timeout_ms=30_000)
    page.get_by_role("button", name="Use identified δ₁").click()
    delta_1 = page.locator(f'[id="{_slider_id(page, "δ₁ [Hz]")}"] [role="slider"]')
    page.wait_for_function(
        "([e, v]) => Math.abs(Number(e.getAttribute('aria-valuenow')) - v) < 1e-9",
        arg=[delta_1.element_handle(), round(expected, 4)],
        timeout=10_000,
    )
    assert app.wait_idle() and app.controls.get_params().delta_1 == pytest.approx(round(expected, 4))
    model = app.files.model_delta1
    assert model is not None and abs(model - expected) > 1e-3
    page.get_by_role("button", name="Use model δ₁").click()
    page.wait_for_function(
        "([e, v]) => Math.abs(Number(e.getAttribute('aria-valuenow')) - v) < 1e-9",
        arg=[delta_1.element_handle(), round(model, 4)],
        timeout=10_000,
    )
    assert app.wait_idle() and app.controls.get_params().delta_1 == pytest.approx(round(model, 4))


def test_downloaded_html_replay_renders_offline_from_file(app: App, page: Any, tmp_path: Path) -> None:
    from PIL import Image

    page.get_by_role("tab", name="Files").click()
    with page.expect_download(timeout=60_000) as info:
        page.get_by_role("button", name="Download HTML replay").click()
    replay = tmp_path / "hop_replay.html"
    info.value.save_as(str(replay))
    assert replay.read_bytes().startswith(b"<!")
    offline = page.context.new_page()
    errors: list[str] = []
    offline.on("pageerror", lambda error: errors.append(str(error)))
    offline.goto(replay.as_uri())
    canvas = offline.locator("canvas").first
    canvas.wait_for(timeout=30_000)
    shot = tmp_path / "replay.png"
    deadline = time.monotonic() + 30.0
    colors = 0  # how many colours the page shows
    while time.monotonic() < deadline and colors <= 50:
        time.sleep(0.5)  # software WebGL draws the first frames in seconds on a busy machine
        offline.screenshot(path=str(shot))
        with Image.open(shot) as image:
            colors = len(image.convert("RGB").getcolors(maxcolors=1 << 20) or ())
    offline.close()
    assert colors > 50, "the replay's canvas is blank"
    assert not errors, errors


def test_screenshots_for_the_readme_are_taken_into_a_temporary_folder(app: App, page: Any, tmp_path: Path) -> None:
    from PIL import Image

    app_png, status_png = take_screenshots(app, page, tmp_path)  # `make screenshots` writes them to static/
    assert app_png.stat().st_size > 20_000 and status_png.stat().st_size > 5_000
    with Image.open(status_png) as image:
        assert image.width > 200 and image.height > 100


def _panel_time(page: Any) -> str:
    """The time the Design tab's playback line shows [s], as text."""
    text = page.locator("p", has_text="Phase:").first.inner_text()
    return text.split("at t = ")[1].split(" s")[0]


def _plots_time(page: Any) -> str:
    """The time of the charts' marker, as the line above them says [s] (the Plots tab)."""
    page.get_by_role("tab", name="Plots").click()
    text = page.locator(".hop-plot-clock").first.inner_text()
    page.get_by_role("tab", name="Design").click()
    return text.split("t = ")[1].split(" s")[0]


def test_one_clock_for_the_3d_label_the_panel_and_the_plots(app: App, page: Any) -> None:
    """The panel and the charts' marker line read in the page; the 3D label is WebGL text, read from its handle."""
    page.get_by_role("tab", name="Design").click()
    assert app.view is not None
    times = [f"{share * app.view.duration:.2f}" for share in (0.3, 0.6, 0.9)]  # within any design's motion
    for t in times:  # scrubbing, then paused at each
        _set_number(page, "Time [s]", t)
        _wait_text(page, f"at t = {t} s")
        time.sleep(0.3)
        assert _panel_time(page) == t and _plots_time(page) == t
        assert app.scene.phase_label.text.endswith(f"· t = {t} s")
    page.get_by_role("button", name="Play").click()
    page.get_by_role("button", name="Pause").wait_for(timeout=5_000)
    time.sleep(1.0)
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Play").wait_for(timeout=5_000)
    view = app.view
    assert view is not None
    t = f"{view.samples.t[view.index_at(app.playback.t)]:.2f}"  # paused: the last frame's time, final
    _wait_text(page, f"at t = {t} s")  # its 3D batch waits for the page's next frame (seconds in software WebGL)
    assert _panel_time(page) == t != times[-1]  # it played (and may have looped)
    assert _plots_time(page) == t and app.scene.phase_label.text.endswith(f"· t = {t} s")


def test_the_motor_refs_dropdown_simulates_the_shown_design_again_with_them(app: App, page: Any) -> None:
    """A person picks the spring-aware motor references: the line under the status says so, then back to link."""
    assert app.wait_idle() and app.simulation.wait_idle(60.0)
    _wait_text(page, "simulated: ")
    sim = app.simulation
    for kind, prefix in (("spring-aware", "simulated (spring-aware motors): "), ("link", "simulated: ")):
        page.locator(f'[id="{_slider_id(page, "Motor refs")}"]').click()
        page.get_by_role("option", name=MOTOR_LABELS[kind], exact=True).click()

        def simulated(chosen: str = kind, start: str = prefix) -> bool:
            line = sim.line.content
            return sim.kind == chosen and sim.result is not None and line.startswith(start) and "running" not in line

        assert wait_until(simulated, timeout=60.0), sim.line.content
        _wait_text(page, sim.line.content, timeout_ms=20_000)  # the page shows the line of this simulation
