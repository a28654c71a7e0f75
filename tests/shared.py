"""Scaffolding the test modules share (not tests): waiting for a condition, a browser's first message, the web app
on a real ViserServer, the browser-test guard, and a page of the app in Debian's Chromium.

Imported as ``shared`` (pytest puts tests/ on the path: the folder has no ``__init__.py``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import msgspec
import pytest
import viser

from app._chromium import CHROMIUM
from app.server import App

#: What a browser sends first: its camera (viser counts a client as connected from then on).
CAMERA: dict[str, Any] = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (1.0, 1.0, 0.5),
    "fov": 1.0,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": (0.0, 0.0, 0.4),
    "up_direction": (0.0, 0.0, 1.0),
}
CAMERA_MESSAGE = msgspec.msgpack.encode(CAMERA)


def wait_until(condition: Callable[..., object], timeout: float = 20.0, poll_s: float = 0.01) -> bool:
    """Whether ``condition()`` became true within ``timeout`` [s] (polled every ``poll_s`` [s])."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(poll_s)
    return True


#: How long a test waits by default for the app to be idle [s]. The app's own default (20 s) is exceeded by its
#: search for confirmed fixes on this 2-core machine under load (load average 8); how long that takes is a figure
#: for bench/, not something a test asserts. A hang still fails, after this long.
IDLE_TIMEOUT_S = 120.0


@contextmanager
def running_app(server: viser.ViserServer | None = None, **options: Any) -> Iterator[App]:
    """The web app on ``server`` (a new one on a free local port by default), its first design drawn; stopped after.

    Its ``wait_idle()`` and ``wait_shown()`` wait up to :data:`IDLE_TIMEOUT_S` unless given a timeout.
    """
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False) if server is None else server
    application = App(server, **options)
    wait, shown = application.wait_idle, application.wait_shown

    def wait_idle(timeout: float = IDLE_TIMEOUT_S) -> bool:
        return wait(timeout)

    def wait_shown(timeout: float = IDLE_TIMEOUT_S) -> bool:
        return shown(timeout)

    setattr(application, "wait_idle", wait_idle)  # noqa: B010 (an instance attribute over the method, for mypy)
    setattr(application, "wait_shown", wait_shown)  # noqa: B010
    try:
        assert application.wait_idle()
        yield application
    finally:
        application.stop()
        server.stop()


def require_chromium() -> None:
    """Skip the calling browser-test module without /usr/bin/chromium or playwright; in CI (``CI`` set) fail instead."""
    if not CHROMIUM.exists():
        if os.environ.get("CI"):
            pytest.fail(
                f"{CHROMIUM} is missing: install Debian's chromium (apt-get install -y chromium)", pytrace=False
            )
        pytest.skip(f"{CHROMIUM} is missing (apt-get install -y chromium)", allow_module_level=True)
    if not os.environ.get("CI"):
        pytest.importorskip("playwright.sync_api")  # in CI a missing playwright fails at the first launch


def open_app_page(context: Any, app: App) -> Any:
    """A new page of ``context`` on ``app``, once its controls show."""
    page = context.new_page()
    page.goto(f"http://127.0.0.1:{app.server.get_port()}")
    page.locator("label", has_text="z_d [m]").first.wait_for(timeout=20_000)
    return page
