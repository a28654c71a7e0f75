"""The README's pictures of the web app, taken in headless Chromium: the app mid-hop, and an infeasible design's status.

Usage: ``python -m app._screenshots [--out static]`` (``make screenshots``): writes ``app.png`` and
``status_infeasible.png`` into ``--out``. The browser test takes the same pictures into a temporary
folder, so the tests never change a tracked file.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import viser

from app._chromium import chromium_context
from app._page import type_into, wait_text
from app.server import App

__all__ = ["APP_PNG", "STATUS_PNG", "main", "take_screenshots"]

APP_PNG = "app.png"
STATUS_PNG = "status_infeasible.png"


def _settle(app: App) -> None:
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if not [d for d in app.controls.drafts if d.valid] and app.wait_idle(30.0):
            time.sleep(0.3)
            return
        time.sleep(0.05)


def _mid_support_time(app: App) -> float:
    view = app.view
    if view is None:
        raise RuntimeError("no design to show")
    support = [p for p in view.plan.phases if p.kind == "support"]
    flight = [p for p in view.plan.phases if p.kind == "flight"]
    if len(flight) > 1:
        return float(flight[1].t_start + 0.5 * (flight[1].t_end - flight[1].t_start))
    return float(support[0].t_start if support else 0.0)


def take_screenshots(app: App, page: Any, out: Path) -> tuple[Path, Path]:
    """Take both pictures of ``app`` shown in ``page`` into folder ``out``; return their paths.

    The app is put back on its default design first; the infeasible one is δ₁ = 0.8 Hz typed into its box.

    Raises:
        RuntimeError: When that design is not infeasible (the picture would show something else).
    """
    out.mkdir(parents=True, exist_ok=True)
    app.controls.select_preset("default")
    app.set_params(app.controls.preset_params("default"))
    _settle(app)
    page.get_by_role("tab", name="Design").click()
    # The software-WebGL and upload notices would cover the scene: hide them for the picture.
    page.add_style_tag(content=".mantine-Notification-root { display: none !important; }")
    t = _mid_support_time(app)
    type_into(page, "Time [s]", f"{t:.2f}")
    wait_text(page, f"at t = {t:.2f} s")
    time.sleep(1.5)  # software WebGL
    app_png = out / APP_PNG
    page.screenshot(path=str(app_png))
    type_into(page, "δ₁ [Hz]", "0.8")  # g/ω² = 0.388 m, above z₀ = 0.38 m: the CoM has no bottom
    _settle(app)
    if app.status.state.level != "infeasible":
        raise RuntimeError(f"δ₁ = 0.8 Hz on the default design is not infeasible: {app.status.state.first_line}")
    wait_text(page, "Apply: ")
    time.sleep(0.5)
    status_png = out / STATUS_PNG
    panel = page.locator(".hop-status-line").first
    box = panel.bounding_box()
    clip = {"x": 0, "y": max(0.0, box["y"] - 60), "width": box["x"] + box["width"] + 20, "height": 330}
    page.screenshot(path=str(status_png), clip=clip)
    app.set_params(app.controls.preset_params("default"))
    _settle(app)
    return app_png, status_png


def main() -> int:
    """Serve the app on a free port, take the pictures, stop."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("static"))
    args = parser.parse_args()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(server)
    try:
        _settle(app)
        with chromium_context(1400, 900) as context:
            page = context.new_page()
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.locator("label", has_text="z_d [m]").first.wait_for(timeout=30_000)
            time.sleep(3.0)  # software WebGL warm-up
            for path in take_screenshots(app, page, args.out):
                print(f"wrote {path} ({path.stat().st_size} bytes)")
    finally:
        app.stop()
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
