"""One client cannot break the shared design: malformed, out-of-option and oversized websocket messages.

Two real websocket clients on a real server: client A sends garbage, values outside a dropdown's
options, non-finite numbers, property changes a browser never sends and a message over the size
limit; client B keeps editing. B's design must keep working and the design must not change for A.
"""

from __future__ import annotations

import resource
import subprocess
import sys
from collections.abc import Iterator
from typing import Any

import msgspec
import pytest
import viser
from shared import CAMERA_MESSAGE, running_app, wait_until
from websockets.sync.client import ClientConnection, connect
from websockets.typing import Subprotocol

from app.server import App
from app.validation import MAX_MESSAGE_BYTES, bounded_server


@pytest.fixture
def guarded_app() -> Iterator[App]:
    with running_app(bounded_server("127.0.0.1", 0, verbose=False), settle_s=0.05) as application:
        yield application


def _client(app: App) -> ClientConnection:
    ws = connect(
        f"ws://127.0.0.1:{app.server.get_port()}",
        subprotocols=[Subprotocol(f"viser-v{viser.__version__}")],
        max_size=None,
    )
    ws.recv(timeout=10.0)
    ws.send(CAMERA_MESSAGE)
    return ws


def _update(handle: Any, updates: dict[str, Any]) -> bytes:
    return msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": handle._impl.uuid, "updates": updates})


def test_a_bad_client_cannot_break_the_design_another_one_edits(guarded_app: App) -> None:
    app = guarded_app
    c = app.controls
    a, b = _client(app), _client(app)
    try:
        assert wait_until(lambda: len(app.server.get_clients()) == 2)
        z_d = c.sliders["z_d"]
        before_derive, before_preset = c.derive.value, c.preset.value
        bad = [
            _update(c.derive, {"value": "bogus"}),  # not among the options: made every later change raise KeyError
            _update(c.preset, {"value": "no-such-preset"}),
            _update(c.derive, {"value": 3}),
            _update(z_d, {"value": float("nan")}),
            _update(z_d, {"value": "abc"}),
            _update(z_d, {"min": -100.0, "max": 100.0}),
            _update(c.hops, {"value": 2**62}),
            b"\x93\xff\x00 not msgpack",
            msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": "nope", "updates": {"value": 1}}),
        ]
        for value, half in ((0.362, bad[::2]), (0.37, bad[1::2])):
            for message in half:  # A's messages interleaved with B's edit
                a.send(message)
                b.send(_update(z_d, {"value": value - 0.004}))
            b.send(_update(z_d, {"value": value}))
            assert wait_until(lambda v=value: app.wait_idle(0.1) and app.view is not None and app.view.params.z_d == v)
            assert c.derive.value == before_derive and c.preset.value == before_preset
            assert app.status.state.level in ("feasible", "warnings", "limits"), app.status.state
        assert (c.derive.value, c.preset.value, float(z_d.min) < 0.3) == (before_derive, before_preset, True)
        assert z_d.min > -1.0 and int(c.hops.value) <= 10
        assert app.guard.dropped >= len(bad) - 2  # the unknown uuid and the garbage never reach the guard's checks
        assert not app.errors, app.errors
    finally:
        a.close()
        b.close()


#: A client in its own process (so that its 20 MB buffer does not count as the server's memory).
_BIG_CLIENT = """
import sys, time, viser
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect
from websockets.typing import Subprotocol
ws = connect(sys.argv[1], subprotocols=[Subprotocol(f"viser-v{viser.__version__}")], max_size=None)
try:
    ws.send(b"\\x00" * (20 * 1024 * 1024))
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        ws.recv(timeout=10.0)
except ConnectionClosed as closed:
    print(closed.rcvd.code if closed.rcvd is not None else "none")
"""


def test_an_oversized_message_is_refused_without_growing_memory(guarded_app: App) -> None:
    app = guarded_app
    # The app's own work (the design's fixes, its MuJoCo simulation) done first: only the message may grow the peak.
    assert app.wait_idle(20.0) and app.simulation.wait_idle(60.0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # [kB]
    url = f"ws://127.0.0.1:{app.server.get_port()}"
    done = subprocess.run([sys.executable, "-c", _BIG_CLIENT, url], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "1009", done.stdout + done.stderr  # closed: "message too big"
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - peak
    assert grown < 5_000, f"the server's peak memory grew by {grown} kB"  # 20 MB once grew it by 85 MB
    assert MAX_MESSAGE_BYTES < 20 * 1024 * 1024
    other = _client(app)  # the server carries on
    try:
        other.send(_update(app.controls.sliders["z_d"], {"value": 0.366}))
        assert wait_until(lambda: app.wait_idle(0.1) and app.view is not None and app.view.params.z_d == 0.366)
    finally:
        other.close()


def test_enter_applies_the_typed_value_and_echoes_no_submit(guarded_app: App, monkeypatch: pytest.MonkeyPatch) -> None:
    # viser would broadcast the submit back to every browser, whose client then holds everything after it
    # behind a 3D redraw (0.2-0.8 s in software WebGL): the app's form commits without that echo.
    app = guarded_app
    c = app.controls
    monkeypatch.setattr(c._debouncer, "delay_s", 60.0)  # only Enter can apply the draft within the test
    interface = app.server.gui._websock_interface
    original, queued = interface.queue_message, []

    def recording(message: Any) -> None:
        queued.append(type(message).__name__)
        original(message)

    monkeypatch.setattr(interface, "queue_message", recording)
    ws = _client(app)
    try:
        value = round(c.given("z_d") + 0.003, 3)
        ws.send(_update(c.sliders["z_d"], {"value": value}))
        assert wait_until(lambda: bool(c.drafts))  # typed, not applied
        assert c.given("z_d") != value
        ws.send(msgspec.msgpack.encode({"type": "GuiFormSubmitMessage", "uuid": c.form._impl.uuid}))
        assert wait_until(lambda: app.wait_idle(0.1) and app.view is not None and app.view.params.z_d == value)
        assert "GuiFormSubmitMessage" not in queued and "GuiUpdateMessage" in queued
    finally:
        ws.close()


def test_enter_applies_a_value_whose_callback_has_not_run_yet(guarded_app: App) -> None:
    # viser sets a control's value as its message arrives and runs the value callbacks in a thread pool: when
    # Enter is handled first, the box's value is not a draft yet. What viser does on arrival, without the callback:
    app = guarded_app
    c = app.controls
    value = round(c.given("z_d") - 0.002, 3)
    c.sliders["z_d"]._impl.value = value
    assert not c.drafts
    c.commit_typed()
    assert c.given("z_d") == value and not c.drafts
    assert app.wait_idle() and app.view is not None and app.view.params.z_d == value
    c.sliders["z_d"]._impl.value = 5.0  # out of range: a draft that stays as typed, not applied
    c.commit_typed()
    assert c.given("z_d") == value and [d.key for d in c.drafts if not d.valid] == ["z_d"]
