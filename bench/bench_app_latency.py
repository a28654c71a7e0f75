"""Latency of the web app: a committed value until the new status and derived values are sent (server), shown (browser).

Server side: a real ViserServer on a free local port, a 5-hop design, 200 changes of z_d set from Python
(applied at once, as a committed value is), each timed from the assignment until the worker has drawn the
scene, the plots and the status and flushed them (the 50 Hz preview that comes first), then 20 full
1 kHz passes.

Browser side (``--browser``, 50 changes by default): Debian's Chromium through Playwright; a value typed into
z_d's number box and committed with Enter, timed in the page (performance.now) from the Enter keydown until
the new value is in the derived-values table, which is drawn in the same update as the new status. Target:
median ≤ 150 ms, p95 ≤ 300 ms.

Usage: ``.venv/bin/python bench/bench_app_latency.py [--changes 200] [--browser] [--browser-changes 50]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
import viser

from app._chromium import CHROMIUM, chromium_context
from app._page import commit_latency
from app._quiet import set_value
from app.server import App


def _summary(name: str, values_s: list[float]) -> str:
    ms = np.asarray(values_s) * 1000.0
    return (
        f"{name}: median {np.median(ms):.1f} ms, p95 {np.percentile(ms, 95):.1f} ms, "
        f"max {ms.max():.1f} ms over {len(ms)} changes"
    )


def server_side(app: App, changes: int) -> tuple[list[float], list[float]]:
    """Return the preview latencies of ``changes`` slider changes and 20 final (release) latencies [s]."""
    handle = app.controls.sliders["z_d"]
    values = 0.362 + 0.006 * (0.5 + 0.5 * np.sin(np.arange(changes)))
    preview = []
    for value in values:
        start = time.perf_counter()
        set_value(handle, round(float(value), 4))
        record = app.wait_published(app.last_serial, final=False)
        if record is None or not record.feasible:
            raise RuntimeError(f"z_d = {value:.4f} m was not drawn: {app.status.text}")
        preview.append(record.done - start)
    assert app.wait_idle()
    final = []
    for value in values[:20]:
        set_value(handle, round(float(value) + 1e-4, 4))
        record = app.wait_published(app.last_serial, final=True)
        if record is None:
            raise RuntimeError("no final pass")
        final.append(record.done - record.submitted)
        assert app.wait_idle()
    return preview, final


def browser_side(app: App, changes: int) -> list[float]:
    """Return browser-side latencies [s] of ``changes`` z_d values typed and committed with Enter."""
    out = []
    with chromium_context(1400, 900) as context:
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        page.locator("label", has_text="z_d [m]").first.wait_for(timeout=20_000)
        time.sleep(3.0)  # software WebGL warm-up
        commit_latency(page, "z_d [m]", "0.360", "0.360 m")  # the first interaction is slow (WebGL warm-up)
        for k in range(changes):
            value = f"{0.361 + 0.001 * (k % 9):.3f}"
            assert app.wait_idle()
            out.append(commit_latency(page, "z_d [m]", value, f"{value} m") / 1000.0)
    return out


def main() -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=200)
    parser.add_argument("--browser", action="store_true", help="also measure in Chromium (Playwright)")
    parser.add_argument("--browser-changes", type=int, default=50)
    args = parser.parse_args()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(server)
    try:
        set_value(app.controls.sliders["z_d"], 0.362)
        set_value(app.controls.hops, 5)
        assert app.wait_idle()
        preview, final = server_side(app, args.changes)
        print(f"design: 5 hops, {app.view.duration if app.view else 0:.2f} s of motion")
        print(_summary(f"server, drag preview ({app.preview_rate_hz:g} Hz references)", preview))
        print(_summary(f"server, release ({app.full_rate_hz:g} Hz references)", final))
        if args.browser:
            if not CHROMIUM.exists():
                print(f"browser: {CHROMIUM} is missing", file=sys.stderr)
                return 1
            latencies = browser_side(app, args.browser_changes)
            print(_summary("browser (Enter to new status and derived values shown, software WebGL)", latencies))
            print(f"browser median {statistics.median(latencies) * 1000:.0f} ms")
    finally:
        app.stop()
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
