"""Render a robot in viser and save a screenshot with headless Chromium (for the README).

Usage: ``python -m app._screenshot_robot [--robot NAME] [--out static/robot.png]``. Needs Debian's
Chromium at /usr/bin/chromium and the python playwright package (no browser download).
The robot stands at its nominal posture (both soles flat); the CoM is a red sphere with its
ground projection, and each sole's support rectangle is drawn in green.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import viser
from viser.extras import ViserUrdf

import robot
from app._chromium import chromium_context

__all__ = ["main", "show_robot"]


def show_robot(server: viser.ViserServer, r: robot.Robot, q: np.ndarray) -> None:
    """Draw ``r`` at configuration ``q`` (nq,), its CoM and its sole rectangles, in ``server``'s scene."""
    server.scene.set_up_direction("+z")
    server.scene.add_grid("/grid", width=2.0, height=2.0, plane="xy", cell_size=0.1)
    position, wxyz = r.urdf_root_pose(q)
    server.scene.add_frame("/robot", wxyz=wxyz, position=position, show_axes=False)
    viewer = ViserUrdf(server, r.urdf, root_node_name="/robot")
    viewer.update_cfg(r.urdf_cfg(q))
    data = r.model.createData()
    com = pin.centerOfMass(r.model, data, q)
    pin.framesForwardKinematics(r.model, data, q)
    server.scene.add_icosphere("/com", radius=0.02, color=(0.9, 0.1, 0.1), position=com)
    server.scene.add_line_segments(
        "/com_line", np.array([[com, [com[0], com[1], 0.0]]]), colors=(0.9, 0.1, 0.1), thickness=0.004
    )
    (x0, x1), (y0, y1) = r.sole_x, r.sole_y
    corners = np.array([[x0, y0, 0.001], [x1, y0, 0.001], [x1, y1, 0.001], [x0, y1, 0.001]])
    for leg in r.legs:
        T = data.oMf[leg.sole_frame_id]
        world = np.array([T.act(c) for c in corners])
        segments = np.stack([world, np.roll(world, -1, axis=0)], axis=1)
        server.scene.add_line_segments(f"/sole_{leg.side}", segments, colors=(0.1, 0.7, 0.2), thickness=0.004)


def screenshot(url: str, out: Path, settle_s: float = 8.0) -> None:
    """Open ``url`` in headless Chromium and save a 1100x800 screenshot to ``out``."""
    with chromium_context(1100, 800) as context:
        page = context.new_page()
        page.goto(url)
        page.wait_for_selector("canvas", timeout=30_000)
        time.sleep(settle_s)  # software WebGL warms up and meshes arrive
        for button in page.locator(".mantine-Notification-closeButton").all():
            button.click()  # the "software WebGL" notice
        time.sleep(1.0)
        out.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(out))
        context.close()


def main(argv: list[str] | None = None) -> int:
    """Render the robot and write the screenshot; return 0."""
    parser = argparse.ArgumentParser(description="Screenshot a robot in viser.")
    parser.add_argument("--robot", default=robot.DEFAULT_ROBOT, help="bundled name or robot.toml path")
    parser.add_argument("--out", type=Path, default=Path("static/robot.png"))
    args = parser.parse_args(argv)
    r = robot.load(args.robot)
    server = viser.ViserServer(host="127.0.0.1", port=0)
    try:
        server.gui.configure_theme(control_width="small", show_logo=False, show_share_button=False)
        height = float(r.reachable_com_z()[1])
        server.initial_camera.position = (1.3 * height, -2.4 * height, 1.1 * height)
        server.initial_camera.look_at = (0.0, 0.0, 0.6 * height)
        server.gui.add_markdown(f"**{r.name}** - {r.total_mass:.3f} kg, nominal posture")
        show_robot(server, r, r.q_nominal)
        screenshot(f"http://127.0.0.1:{server.get_port()}", args.out)
    finally:
        server.stop()
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
