"""Headless Debian Chromium driven by Playwright, as this machine runs it (no browser download).

Shared by the browser tests, the latency benchmark and the screenshot scripts. The flags are those
checked on this machine (``../shared/notes/stack-facts.md``): no sandbox as root, no GPU (WebGL 2
through SwiftShader), and no background networking, which the closed network would refuse.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "chromium_context"]

#: Debian's Chromium (``apt-get install -y chromium``).
CHROMIUM = Path("/usr/bin/chromium")

CHROMIUM_ARGS: tuple[str, ...] = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
)


@contextmanager
def chromium_context(width: int = 1400, height: int = 900, accept_downloads: bool = False) -> Iterator[Any]:
    """Yield a Playwright browser context of a fresh headless Chromium profile (closed on exit).

    Args:
        width: Viewport width [px].
        height: Viewport height [px].
        accept_downloads: Whether downloads are allowed (``page.expect_download()``).
    """
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile,
            executable_path=str(CHROMIUM),
            headless=True,
            accept_downloads=accept_downloads,
            args=list(CHROMIUM_ARGS),
            viewport={"width": width, "height": height},
        )
        try:
            yield context
        finally:
            context.close()
