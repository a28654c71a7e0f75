"""Latency of the web app: a committed value until the new status and derived values are sent (server), shown (browser).

Server side: a real ViserServer on a free local port, a 5-hop design, 50 changes of z_d set from Python
(applied at once, as a committed value is), each timed from the assignment until the worker has computed the
design at the full rate (1 kHz, the design's verdict) and sent the status, the derived values, the scene and
the plots. Also the 50 Hz computation alone (the preview that a commit shows first), for comparison.

Browser side (``--browser``, 50 changes by default): Debian's Chromium through Playwright; a value typed into
z_d's number box and committed with Enter, timed in the page (performance.now) from the Enter keydown until
the new value is in the derived-values table (drawn in the same update as the new status: the 50 Hz
preview's, said as such), and until then with the status line reporting the full check at 1 kHz (the verdict). Target: median ≤ 150 ms, p95 ≤ 300 ms. The z_d values repeat every 9 changes: the
first round meets every cache cold.

Usage: ``.venv/bin/python bench/bench_app_latency.py [--changes 50] [--browser] [--browser-changes 50]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np
import viser

from app._chromium import CHROMIUM, chromium_context
from app._page import commit_latencies
from app._quiet import set_value
from app.compute import compute_view
from app.server import App


def _summary(name: str, values_s: list[float]) -> str:
    ms = np.asarray(values_s) * 1000.0
    lost = int(np.count_nonzero(~np.isfinite(ms)))
    return (
        f"{name}: median {np.median(ms):.1f} ms, p95 {np.percentile(ms, 95):.1f} ms, "
        f"max {ms.max():.1f} ms over {len(ms)} changes" + (f" ({lost} never shown within 15 s)" if lost else "")
    )


def _load() -> str:
    """The load averages (1, 5, 15 min), as ``uptime`` prints them."""
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def server_side(app: App, changes: int) -> tuple[list[float], list[float]]:
    """Return the latencies [s] of ``changes`` committed z_d values (to the full pass sent), and of 50 Hz passes."""
    handle = app.controls.sliders["z_d"]
    values = 0.362 + 0.006 * (0.5 + 0.5 * np.sin(np.arange(changes)))
    full = []
    for value in values:
        start = time.perf_counter()
        set_value(handle, round(float(value), 4))
        record = app.wait_published(app.last_serial, final=True)
        if record is None or not record.feasible:
            raise RuntimeError(f"z_d = {value:.4f} m was not drawn: {app.status.text}")
        full.append(record.done - start)
        assert app.wait_idle()
    params = app.controls.get_params()
    preview = []
    for value in values[:20]:
        start = time.perf_counter()
        compute_view(params.replace(z_d=round(float(value) + 1e-4, 4)), app.robot, app.preview_rate_hz, final=False)
        preview.append(time.perf_counter() - start)
    return full, preview


def browser_side(app: App, changes: int) -> tuple[list[float], list[float]]:
    """Return the browser-side latencies [s] of ``changes`` z_d values typed and committed with Enter.

    Two lists: until the new derived values show, and until they show with the full check's status.
    """
    shown, verdict = [], []
    with chromium_context(1400, 900) as context:
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        page.locator("label", has_text="z_d [m]").first.wait_for(timeout=20_000)
        time.sleep(3.0)  # software WebGL warm-up
        try:  # the first interaction is slow (WebGL warm-up); not counted
            commit_latencies(page, "z_d [m]", "0.360", "0.360 m")
        except TimeoutError as error:
            print(f"warm-up: {error}", file=sys.stderr)
        for k in range(changes):
            value = f"{0.361 + 0.001 * (k % 9):.3f}"
            assert app.wait_idle()
            try:
                first, full = commit_latencies(page, "z_d [m]", value, f"{value} m")
            except TimeoutError as error:  # counted as never shown (infinite), and said
                print(f"change {k}: {error}", file=sys.stderr)
                first = full = float("inf")
            shown.append(first / 1000.0)
            verdict.append(full / 1000.0)
    return shown, verdict


def main() -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=50)
    parser.add_argument("--browser", action="store_true", help="also measure in Chromium (Playwright)")
    parser.add_argument("--browser-changes", type=int, default=50)
    args = parser.parse_args()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(server)
    try:
        set_value(app.controls.sliders["z_d"], 0.362)
        set_value(app.controls.hops, 5)
        assert app.wait_idle()
        full, preview = server_side(app, args.changes)
        print(f"design: 5 hops, {app.view.duration if app.view else 0:.2f} s of motion; load average {_load()}")
        print(_summary(f"server, commit to the full pass sent ({app.full_rate_hz:g} Hz references)", full))
        print(
            _summary(
                f"server, a {app.preview_rate_hz:g} Hz computation alone (the preview a commit shows first)", preview
            )
        )
        if args.browser:
            if not CHROMIUM.exists():
                print(f"browser: {CHROMIUM} is missing", file=sys.stderr)
                return 1
            shown, verdict = browser_side(app, args.browser_changes)
            print(_summary("browser, Enter to the new derived values and the preview's status shown", shown))
            print(_summary("browser, Enter to the full check's status and derived values shown (the verdict)", verdict))
            print(
                f"browser median {statistics.median(shown) * 1000:.0f} ms (preview), "
                f"{statistics.median(verdict) * 1000:.0f} ms (full check); load average {_load()}"
            )
    finally:
        app.stop()
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
