"""A standalone HTML replay of a design, recorded with viser's scene serializer on a private server.

The live app's scene is left alone: a second :class:`viser.ViserServer` on a free local port holds a copy of
the scene, is animated frame by frame into the serializer, and is stopped again.
"""

from __future__ import annotations

from typing import Any

import viser

from app.compute import DesignView
from app.scene import Scene, camera_pose
from app.simulated import SimulatedRobot
from core.dynamics import SimulationResult

__all__ = ["replay_html"]


Camera = tuple[tuple[float, float, float], tuple[float, float, float]]


def replay_html(
    view: DesignView,
    robot: Any,
    urdf: Any,
    fps: float = 30.0,
    simulated: SimulationResult | None = None,
    camera: Camera | None = None,
    see_through: bool = False,
) -> bytes:
    """Return a self-contained HTML file (UTF-8) that plays ``view`` offline.

    Args:
        view: The design to replay.
        robot: The robot.
        urdf: Its URDF, posed by the recording: a copy that no other thread poses (the app's live one is posed
            by its playback; copying it while it is posed failed at times).
        fps: Frames per second of the recording [Hz].
        simulated: The design's simulation, drawn as the translucent second robot (none when None).
        camera: The camera's (position, look_at) [m] the replay opens with (the app's); the side-front
            view of the motion when None.
        see_through: Whether the robot is translucent (as in the app).
    """
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = Scene(server, robot, urdf)
        if camera is None:
            x = view.samples.com_x
            camera = camera_pose("Side-front", (float(min(x)), float(max(x))), scene.height)
        server.initial_camera.position, server.initial_camera.look_at = camera
        scene.set_see_through(see_through, None)
        scene.draw_design(view, stale=False)
        scene.draw_frame(view, 0)
        twin = SimulatedRobot(server, robot, urdf) if simulated is not None else None
        if twin is not None and simulated is not None:
            twin.show(True)
            twin.draw(simulated, 0.0)
        serializer = server.get_scene_serializer()
        frames = max(2, int(view.duration * fps) + 1)
        for k in range(frames):
            scene.draw_frame(view, view.index_at(k / fps))
            if twin is not None and simulated is not None:
                twin.draw(simulated, k / fps)
            serializer.insert_sleep(1.0 / fps)
        return serializer.as_html().encode("utf-8")
    finally:
        server.stop()
