"""Typing into the app as a person does, in Debian's Chromium: key by key, in and out of range, fast and slow.

What is checked each time: the box shows what was typed, the slider, the applied design, the computed
design, the saved file and the exported refs.json hold the same value, and nothing was applied (nor
computed) for a partial or invalid text. Skipped without /usr/bin/chromium unless CI is set.
"""

from __future__ import annotations

import io
import json
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from shared import open_app_page, require_chromium, running_app
from viser._messages import GuiUpdateMessage

from app._chromium import chromium_context
from app._page import number_box, slider_id, thumb_value, type_into, wait_text
from app.drafts import pause_s
from app.server import App

pytestmark = pytest.mark.browser

require_chromium()

LABELS = {"z0": "z₀ [m]", "z_d": "z_d [m]", "v_m": "v_m [m/s]", "t_mx": "t_mx [×T_s]", "T_f": "T_f [s]"}
LABELS.update({"delta_1": "δ₁ [Hz]", "hops": "Hops"})


class Recorder:
    """Every change the app applies (key, applied value), as the controls report it."""

    def __init__(self, app: App) -> None:
        self.app = app
        self.applied: list[tuple[str, float]] = []
        self._lock = threading.Lock()
        app.controls.on_change(self._on_change)

    def _on_change(self, key: str) -> None:
        params = self.app.controls.get_params()
        with self._lock:
            self.applied.append((key, float(getattr(params, key)) if hasattr(params, key) else float("nan")))

    def take(self) -> list[tuple[str, float]]:
        with self._lock:
            taken, self.applied = self.applied, []
            return taken


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    with running_app() as application:
        yield application


@pytest.fixture(scope="module")
def recorder(app: App) -> Recorder:
    return Recorder(app)


@pytest.fixture(scope="module")
def page(app: App) -> Iterator[Any]:
    # a 13-inch laptop's window: every control and the status in view, and software WebGL draws a smaller canvas
    # (a tenth to a fifth less CPU than 1400×900 or 1400×1000 for the same tests)
    with chromium_context(1280, 800, accept_downloads=True) as context:
        yield open_app_page(context, app)


def settle(app: App, timeout: float = 20.0) -> None:
    """Wait until every valid draft is applied (or waits for Enter) and every computation is drawn."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pending = [d for d in app.controls.drafts if d.valid]
        if not pending and app.wait_idle(timeout):
            time.sleep(0.15)  # the last messages reach the page
            if not [d for d in app.controls.drafts if d.valid] and app.wait_idle(timeout):
                return
        time.sleep(0.05)
    raise AssertionError(f"not settled: drafts {app.controls.drafts}")


def assert_agree(app: App, page: Any, key: str, typed: str) -> None:
    """Box, slider, applied design and computed design all hold ``typed``."""
    value = float(typed)
    label = LABELS[key]
    page.wait_for_function(
        "([el, v]) => Number(el.value) === v", arg=[number_box(page, label).element_handle(), value], timeout=5_000
    )
    assert number_box(page, label).input_value() == typed
    assert thumb_value(page, label) == pytest.approx(value)
    params = app.controls.get_params()
    assert float(getattr(params, key)) == pytest.approx(value, abs=1e-12)
    if app.status.state.level != "infeasible":
        assert app.view is not None and float(getattr(app.view.params, key)) == pytest.approx(value, abs=1e-12)


def choose(page: Any, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown ``label`` as a person does (click, then click the option)."""
    page.locator(f'[id="{slider_id(page, label)}"]').click()
    page.get_by_role("option", name=option, exact=True).click()


def test_each_box_typed_key_by_key_applies_only_what_was_committed(app: App, page: Any, recorder: Recorder) -> None:
    settle(app)
    recorder.take()
    # In range, key by key at 120 ms, then Enter: in-between values ("0", "0.3" for "0.33") are not applied.
    cases = [("z0", "0.37"), ("z_d", "0.355"), ("delta_1", "0.9"), ("v_m", "0.002"), ("v_m", "0")]
    cases += [("t_mx", "0.45"), ("hops", "2")]
    for key, typed in cases:
        type_into(page, LABELS[key], typed, delay_ms=120)
        settle(app)
        assert recorder.take() == [(key, float(typed))], key  # applied once, the whole value
        assert_agree(app, page, key, typed)
    # T_f is derived by default: make z_d derived through the browser's dropdown, then type T_f.
    choose(page, "Derived", "z_d (lowest CoM)")
    settle(app)
    assert app.controls.derive_key == "z_d"
    recorder.take()
    type_into(page, LABELS["T_f"], "0.045", delay_ms=120)
    settle(app)
    assert recorder.take() == [("T_f", 0.045)]
    assert_agree(app, page, "T_f", "0.045")
    choose(page, "Derived", "T_f (flight time)")
    settle(app)
    recorder.take()


def test_a_pause_applies_and_slow_typing_applies_only_the_whole_value(app: App, page: Any, recorder: Recorder) -> None:
    settle(app)
    recorder.take()
    type_into(page, LABELS["z_d"], "0.352", delay_ms=300, enter=False)  # slow, no Enter: the pause applies it
    settle(app)
    assert recorder.take() == [("z_d", 0.352)]
    assert_agree(app, page, "z_d", "0.352")
    type_into(page, LABELS["z_d"], "0.361", delay_ms=60)  # fast (60 ms a key), Enter at once
    settle(app)
    assert recorder.take() == [("z_d", 0.361)]
    assert_agree(app, page, "z_d", "0.361")
    # Slow through keys the browser does not send: "0", then "0." "0.0" "0.00" unseen, then "0.002" 1.2 s later.
    type_into(page, LABELS["v_m"], "0.05")
    settle(app)
    recorder.take()
    type_into(page, LABELS["v_m"], "0.002", delay_ms=300, enter=False)
    settle(app)
    assert recorder.take() == [("v_m", 0.002)]
    assert_agree(app, page, "v_m", "0.002")


def test_a_pause_applies_without_writing_to_the_box(
    app: App, page: Any, recorder: Recorder, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A value applied after a pause is not sent back to the box: the page may still hold keys not sent yet.

    A busy page (software WebGL's first frames take seconds) can hold the rest of "0.002" past the pause of
    its "0": the server applies the 0, and a value sent back then reached the box after those keys and reset it
    to 0, and the "0.002" was never sent (seen in a person-check on a fresh server). Enter still sends the
    applied value back (viser's 50 ms throttle can drop the last key's message before Enter's).
    """
    type_into(page, LABELS["v_m"], "0.02")
    settle(app)
    recorder.take()
    uuid = app.controls.sliders["v_m"]._impl.uuid
    interface = app.server.gui._websock_interface
    queue, sent = interface.queue_message, []

    def spy(message: Any) -> None:
        to_typist = getattr(message, "excluded_self_client", None) is None  # not viser's sync of the others
        if isinstance(message, GuiUpdateMessage) and message.uuid == uuid and "value" in message.updates and to_typist:
            sent.append(message.updates["value"])
        queue(message)

    monkeypatch.setattr(interface, "queue_message", spy)
    type_into(page, LABELS["v_m"], "0.05", delay_ms=120, enter=False)
    settle(app)
    assert recorder.take() == [("v_m", 0.05)]
    assert sent == []  # nothing written to the box it was typed into
    assert_agree(app, page, "v_m", "0.05")
    type_into(page, LABELS["v_m"], "0.04")  # Enter
    settle(app)
    assert recorder.take() == [("v_m", 0.04)] and sent[-1] == 0.04


def test_out_of_range_text_stays_as_typed_marked_and_is_never_applied(app: App, page: Any, recorder: Recorder) -> None:
    settle(app)
    recorder.take()
    before, serial = app.controls.get_params(), app.last_serial
    type_into(page, LABELS["delta_1"], "5", delay_ms=120)  # Enter on an out-of-range value
    time.sleep(pause_s(5.0, True, app.controls.commit_after_s) + 0.3)  # and a pause (a whole number's)
    settle(app)
    box = number_box(page, LABELS["delta_1"])
    assert box.input_value() == "5"  # left as typed
    wait_text(page, "δ₁ = 5 Hz is outside [0.3, 3] Hz: not applied (δ₁ stays 0.9 Hz)")
    assert recorder.take() == [] and app.last_serial == serial and app.controls.get_params() == before
    # Leaving the box: the browser clamps the text to 3, a value nobody typed. It is not applied, now, after a
    # pause, on Enter in another box or by saving, and the box shows the applied value again.
    page.keyboard.press("Tab")
    page.wait_for_function("(el) => el.value === '0.9'", arg=box.element_handle(), timeout=5_000)
    wait_text(page, "δ₁ = 5 Hz is outside [0.3, 3] Hz: not applied (δ₁ stays 0.9 Hz; its box shows it again)")
    time.sleep(pause_s(3.0, True, app.controls.commit_after_s) + 0.3)
    settle(app)
    assert recorder.take() == [] and app.controls.get_params() == before
    z_d = f"{before.z_d - 0.01:.3f}"
    type_into(page, LABELS["z_d"], z_d, delay_ms=120)  # Enter in another box
    settle(app)
    assert recorder.take() == [("z_d", float(z_d))]
    assert app.controls.get_params() == before.replace(z_d=float(z_d))
    app.controls.commit()  # what Save design and the exports do first
    assert recorder.take() == [] and app.controls.get_params().delta_1 == before.delta_1
    assert box.input_value() == "0.9"
    # A valid value replaces it.
    type_into(page, LABELS["delta_1"], "0.88", delay_ms=120)
    settle(app)
    assert recorder.take() == [("delta_1", 0.88)]
    assert_agree(app, page, "delta_1", "0.88")
    wait_text(page, "A typed value applies on Enter or after a pause in typing.")


def test_no_change_is_dropped_after_reset_preset_and_load(
    app: App, page: Any, recorder: Recorder, tmp_path: Path
) -> None:
    settle(app)
    preset_v_m = f"{app.controls.preset_params(app.controls.preset.value).v_m:g}"  # what a reset puts back
    other = "0" if preset_v_m != "0" else "0.05"
    type_into(page, LABELS["v_m"], other)
    settle(app)
    assert_agree(app, page, "v_m", other)
    for _ in range(2):  # reset puts v_m back to the preset's; the next value typed is applied, every time
        page.get_by_role("button", name="Reset to preset").click()
        settle(app)
        assert app.controls.get_params().v_m == float(preset_v_m)
        assert number_box(page, LABELS["v_m"]).input_value() == preset_v_m
        recorder.take()
        type_into(page, LABELS["v_m"], other)
        settle(app)
        assert recorder.take() == [("v_m", float(other))]
        assert_agree(app, page, "v_m", other)
    page.get_by_role("button", name="Reset to preset").click()
    choose(page, "Preset", "paper")
    settle(app)
    choose(page, "Preset", "default")
    settle(app)
    type_into(page, LABELS["z_d"], "0.355")
    settle(app)
    assert_agree(app, page, "z_d", "0.355")
    # Load a design file, then type into a box it set.
    design = tmp_path / "loaded.json"
    design.write_text(json.dumps({"params": {**app.controls.get_params().to_dict(), "z_d": 0.365, "v_m": 0.0}}))
    page.get_by_role("tab", name="Files").click()
    button_id = page.get_by_role("button", name="Load design").get_attribute("id")
    page.locator(f'[id="file_upload_{button_id}"]').set_input_files(str(design))
    wait_text(page, "Loaded loaded.json")
    settle(app)
    page.get_by_role("tab", name="Design").click()
    assert number_box(page, LABELS["z_d"]).input_value() == "0.365"
    recorder.take()
    type_into(page, LABELS["z_d"], "0.358")
    settle(app)
    assert recorder.take() == [("z_d", 0.358)]
    assert_agree(app, page, "z_d", "0.358")


def test_saved_design_and_exported_refs_hold_what_was_typed(app: App, page: Any) -> None:
    settle(app)
    type_into(page, LABELS["z_d"], "0.362")
    type_into(page, LABELS["v_m"], "0.003", enter=False)  # not yet applied when Save is clicked
    page.get_by_role("tab", name="Files").click()
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Save design").click()
    saved = json.loads(Path(info.value.path()).read_text())["params"]
    assert (saved["z_d"], saved["v_m"]) == (0.362, 0.003)
    settle(app)
    with page.expect_download(timeout=60_000) as info:
        page.get_by_role("button", name="Export zip (refs.csv, plan.csv, refs.json)").click()
    with zipfile.ZipFile(io.BytesIO(Path(info.value.path()).read_bytes())) as archive:
        exported = json.loads(archive.read("refs.json"))["parameters"]
    assert (exported["z_d"], exported["v_m"]) == (0.362, 0.003)
    page.get_by_role("tab", name="Design").click()
    assert_agree(app, page, "z_d", "0.362")
    assert_agree(app, page, "v_m", "0.003")


def _layout(page: Any) -> tuple[float, float, float]:
    """The y of the z₀ slider's label, of the Design folder's first dropdown and of the L_y one below the sliders,
    the input line and the t_mx line (tagged "(last feasible design)" while infeasible) [px]."""
    z0 = page.locator("label", has_text="z₀ [m]").first.bounding_box()
    preset = page.locator("label", has_text="Preset").first.bounding_box()
    l_y = page.get_by_text("L_y", exact=True).first.bounding_box()
    return round(z0["y"], 1), round(preset["y"], 1), round(l_y["y"], 1)


def test_status_first_line_names_verdict_reason_and_fix_and_the_layout_stays(app: App, page: Any) -> None:
    settle(app)
    type_into(page, LABELS["delta_1"], "0.845")  # the identified δ₁, in place: z_d = 0.30 m has no bottom there
    type_into(page, LABELS["v_m"], "0")
    type_into(page, LABELS["z_d"], "0.36")
    settle(app)
    before = _layout(page)
    type_into(page, LABELS["z_d"], "0.3")
    settle(app)
    line = page.locator(".hop-status-line")
    text = line.inner_text()
    assert text.startswith("Infeasible: the CoM's lowest point must be above 0.348 m at δ₁ = 0.845 Hz"), text
    assert "raise z_d to 0.349 m" in text
    assert _layout(page) == before  # the panel did not move
    fix = page.get_by_role("button", name="Apply: raise z_d to 0.349 m")
    fix.click()
    settle(app)
    assert_agree(app, page, "z_d", "0.349")
    assert not line.inner_text().startswith("Infeasible")
    assert _layout(page) == before
