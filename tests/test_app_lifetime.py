# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""The web app's threads, clients, unexpected errors and the ``serve`` command."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import viser
from shared import CAMERA_MESSAGE, wait_until
from websockets.sync.client import connect
from websockets.typing import Subprotocol

import app.hints as hints_module
import app.server as server_module
from app.cli import build_parser
from app.server import INTERNAL_ERROR, App
from core import InvalidParameter

ROOT = Path(__file__).resolve().parents[1]


def test_a_client_connects_and_closes_and_stop_leaves_no_thread() -> None:
    before = set(threading.enumerate())
    started: set[threading.Thread] = set()
    for _ in range(2):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        application = App(server, settle_s=0.05)
        assert application.wait_idle()
        with connect(
            f"ws://127.0.0.1:{server.get_port()}", subprotocols=[Subprotocol(f"viser-v{viser.__version__}")]
        ) as ws:
            ws.recv(timeout=10.0)  # the server sends the GUI and the scene
            ws.send(CAMERA_MESSAGE)
            assert wait_until(lambda: len(server.get_clients()) == 1)  # noqa: B023
            started |= set(threading.enumerate()) - before
        assert wait_until(lambda: len(server.get_clients()) == 0)  # noqa: B023
        application.stop()
        assert not application.threads_alive
        server.stop()
    names = {t.name for t in started}
    assert {"hop-designer-worker", "hop-designer-playback"} <= names, names  # the check is not vacuous
    assert wait_until(lambda: not (set(threading.enumerate()) - before), timeout=5.0), (
        set(threading.enumerate()) - before
    )


def test_stop_ends_a_running_fix_search_at_its_next_candidate(app: App, monkeypatch: pytest.MonkeyPatch) -> None:
    """A fix search still running when the app stops gives up at its next candidate, and stop joins the worker
    (the search does not run on, unjoined, on the CPU of whatever comes next)."""
    judging = threading.Event()

    def slow(candidate: object, rate_hz: float) -> bool:
        judging.set()
        time.sleep(0.3)
        return False  # the search goes on to its next candidate

    monkeypatch.setattr(app, "_judge", slow)
    app.controls.sliders["z_d"].value = float(app.controls.sliders["z0"].value) + 0.01  # infeasible: a search
    assert judging.wait(60.0)
    assert app.status.state.searching, app.status.text
    start = time.perf_counter()
    app.stop()
    assert time.perf_counter() - start < 2.0
    assert not app.threads_alive


def test_an_unexpected_exception_shows_a_short_message_and_logs_the_traceback(
    app: App, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    last = app.view

    def overflow(*_: object, **__: object) -> None:
        raise OverflowError("int too large to convert to float")

    monkeypatch.setattr(server_module, "compute_view", overflow)
    app.controls.sliders["v_m"].value = 0.03
    assert app.wait_shown(5.0)  # a pass that failed is recorded as shown: nothing waits for it
    assert app.wait_idle()
    content = app.status.text
    assert content.startswith("Infeasible") and INTERNAL_ERROR in content
    assert "OverflowError" not in content and "int too large" not in content
    assert app.view is last and app.stale
    err = capsys.readouterr().err
    assert "Traceback" in err and "OverflowError: int too large to convert to float" in err
    assert app.worker.alive  # the worker carries on


def test_our_errors_outside_the_planner_show_their_message(app: App, monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_: object, **__: object) -> None:
        raise InvalidParameter("feasibility map refused")

    monkeypatch.setattr(hints_module, "feasibility_map", refuse)
    app.controls.sliders["v_m"].value = 0.03
    assert app.wait_idle()
    assert "feasibility map refused" in app.status.text
    assert "InvalidParameter" not in app.status.text


def test_serve_binds_localhost_prints_the_url_and_stops_on_sigterm() -> None:
    args = build_parser().parse_args(["serve"])
    assert (args.host, args.port, args.preset) == ("127.0.0.1", 8080, "default")
    process = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", "0"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert process.stdout is not None
        deadline = time.monotonic() + 20.0
        line = ""
        while time.monotonic() < deadline and "ready at" not in line:
            line = process.stdout.readline()
        match = re.search(r"ready at http://127\.0\.0\.1:(\d+) \((\d+\.\d+) s\)", line)
        assert match, line
        # Ready before the first full check, the fixes, the simulation and the map: 0.9 s on this machine; the
        # bound is a loaded CI machine's (a start-up that waited for them all takes longer still).
        assert int(match.group(1)) > 0 and float(match.group(2)) <= 10.0
    finally:
        process.send_signal(signal.SIGTERM)
        assert process.wait(10) == 0
