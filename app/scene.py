"""The 3D view: ground, URDF robot on a floating-base frame, CoM path, ZMP, support polygon, footprints, GRF.

One ``draw_*`` method per family of scene objects; each reads only the :class:`~app.compute.DesignView`
(and the playback index) it is given.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import viser
from numpy.typing import NDArray
from viser.extras import ViserUrdf

from app.compute import DesignView
from core import PHASES

__all__ = ["PHASE_COLORS", "STALE_COLOR", "VIEWS", "Scene", "camera_pose", "sole_offsets_y"]

#: RGB per phase name: support and flight clearly apart.
PHASE_COLORS: dict[str, tuple[int, int, int]] = {
    "rest": (120, 120, 120),
    "startup": (40, 110, 220),
    "support": (30, 160, 60),
    "flight": (245, 130, 20),
    "landing": (150, 60, 200),
}
STALE_COLOR = (170, 170, 170)
_ZMP_PLANNED = (220, 30, 30)
_ZMP_TRUE = (30, 30, 220)
_COM = (250, 200, 0)
_GROUND = 0.002  # lift of the ground markings above the grid [m], against z-fighting
_LABEL_LIFT = 0.08  # the phase label above the head [m]
_PHASE_RGB = np.array([PHASE_COLORS[p] for p in PHASES], dtype=np.uint8)


def sole_offsets_y(robot: Any) -> tuple[float, ...]:
    """Return the lateral position [m] of each sole centre at the nominal posture (left, right)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_nominal)
    return tuple(float(data.oMf[leg.sole_frame_id].translation[1]) for leg in robot.legs)


def _head_above_base(robot: Any, urdf: Any) -> float:
    """Height of the top of the robot's geometry above its floating base at the nominal posture [m]."""
    try:
        urdf.update_cfg(robot.urdf_cfg(robot.q_nominal))
        top = float(urdf.scene.bounds[1][2])  # in the URDF's root (base) frame
    except Exception:  # no geometry: the highest frame instead
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.q_nominal)
        top = max(float(frame.translation[2]) for frame in data.oMf) - float(robot.q_nominal[2])
    return max(0.05, top)


#: The camera views: direction from the target to the camera (x forward, y left, z up), unnormalised.
VIEWS: dict[str, tuple[float, float, float]] = {
    "Side-front": (0.45, -1.0, 0.22),
    "Side": (0.0, -1.0, 0.05),
    "Front": (1.0, 0.0, 0.1),
}


def camera_pose(
    view_name: str, x_range: tuple[float, float], height: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The camera (position, look_at) [m] of view ``view_name`` framing a robot of ``height`` [m] over ``x_range``.

    Close enough that the robot fills about two thirds of the view's height: a 2 cm flight is then
    plainly visible (about 3 % of the view).
    """
    direction = np.asarray(VIEWS[view_name], dtype=float)
    direction /= np.linalg.norm(direction)
    x_lo, x_hi = x_range
    target = np.array([0.5 * (x_lo + x_hi), 0.0, 0.5 * height])
    distance = 1.5 * height + 0.6 * (x_hi - x_lo)
    position = target + distance * direction
    return (
        (float(position[0]), float(position[1]), float(position[2])),
        (float(target[0]), float(target[1]), float(target[2])),
    )


def _solid(segments: NDArray[np.float64], rgb: tuple[int, int, int]) -> NDArray[np.uint8]:
    """Per-point colours (N, 2, 3) of one colour for ``segments`` (N, 2, 3)."""
    return np.broadcast_to(np.asarray(rgb, dtype=np.uint8), segments.shape).copy()


def _rectangle(x: tuple[float, float], y: tuple[float, float], z: float) -> NDArray[np.float64]:
    corners = np.array([[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]])
    starts = np.column_stack([corners, np.full(4, z)])
    return np.stack([starts, np.roll(starts, -1, axis=0)], axis=1)  # (4, 2, 3)


class Scene:
    """The scene objects of one server (the live app, or a private one for the HTML replay).

    Args:
        server: The server whose scene to draw in.
        robot: The robot (its URDF, soles and nominal configuration).
        urdf: The yourdfpy URDF to animate (a copy for a second server, since it keeps its configuration).
    """

    def __init__(self, server: viser.ViserServer, robot: Any, urdf: Any) -> None:
        self.server = server
        self.robot = robot
        scene = server.scene
        scene.set_up_direction("+z")
        self.grid = scene.add_grid(
            "/ground", width=4.0, height=2.0, cell_size=0.1, section_size=0.5, position=(1.0, 0, 0)
        )
        self.base = scene.add_frame("/robot", show_axes=False)
        self.urdf = ViserUrdf(server, urdf, root_node_name="/robot")
        # The same robot, grey and translucent, shown instead while the motion is stale (last feasible design).
        self.urdf_stale = ViserUrdf(
            server, urdf, root_node_name="/robot/stale", mesh_color_override=(0.62, 0.62, 0.62, 0.35)
        )
        self.urdf_stale.show_visual = False
        # The same robot in translucent blue (see-through), so that the CoM path, the ZMP and the
        # footprints under and inside it stay visible.
        self.urdf_glass = ViserUrdf(
            server, urdf, root_node_name="/robot/glass", mesh_color_override=(0.35, 0.55, 0.9, 0.35)
        )
        self.urdf_glass.show_visual = False
        self.stale = False
        self.see_through = False
        self._head = _head_above_base(robot, urdf)
        self.height = float(robot.q_nominal[2]) + self._head  # top of the standing robot above the ground [m]
        self._urdf_model = urdf
        self.sole_y = sole_offsets_y(robot)
        self.sole_x = tuple(robot.sole_x)
        self.sole_width = tuple(robot.sole_y)
        self._q_nominal = np.asarray(robot.q_nominal, dtype=float)
        empty = np.zeros((1, 2, 3))
        self.com_path = scene.add_line_segments("/plan/com_path", empty, (0, 0, 0), thickness=0.008)
        self.zmp_path = scene.add_line_segments("/plan/zmp_path", empty, _ZMP_PLANNED, thickness=0.003)
        self.footprints = scene.add_line_segments("/plan/footprints", empty, (90, 90, 90), thickness=0.003)
        self.polygon = scene.add_line_segments("/now/support_polygon", empty, PHASE_COLORS["support"], thickness=0.006)
        self.com = scene.add_icosphere("/now/com", radius=0.015, color=_COM)
        self.com_ground = scene.add_icosphere("/now/com_ground", radius=0.006, color=_COM)
        self.zmp = scene.add_icosphere("/now/zmp_planned", radius=0.012, color=_ZMP_PLANNED)
        self.zmp_true = scene.add_icosphere("/now/zmp_true", radius=0.009, color=_ZMP_TRUE)
        self.grf = scene.add_arrows(
            "/now/grf",
            np.zeros((1, 2, 3)),
            PHASE_COLORS["support"],
            shaft_radius=0.006,
            head_radius=0.014,
            head_length=0.03,
        )
        head = float(self._q_nominal[2]) + self._head
        self.phase_label = scene.add_label("/now/phase", "rest", position=(0.0, 0.0, head + _LABEL_LIFT))
        self.stale_label = scene.add_label(
            "/plan/stale", "STALE: last feasible motion", position=(0, 0, head + 2.5 * _LABEL_LIFT), visible=False
        )
        self.frame_index = -1
        self.phase_name = "rest"

    # ------------------------------------------------------------------------------ per design

    def draw_design(self, view: DesignView, stale: bool) -> None:
        """Draw everything that depends on the design only (paths, footprints), and the stale marking."""
        self.draw_com_path(view, stale)
        self.draw_zmp_path(view, stale)
        self.draw_footprints(view, stale)
        self.draw_stale(view, stale)

    def draw_com_path(self, view: DesignView, stale: bool) -> None:
        """The CoM path, coloured by phase (grey when stale)."""
        s = _decimate(view, 600)
        points = np.column_stack([s["com_x"], np.zeros_like(s["com_x"]), s["com_z"]])
        segments = np.stack([points[:-1], points[1:]], axis=1)
        if stale:
            colors = _solid(segments, STALE_COLOR)
        else:
            rgb = _PHASE_RGB[s["phase"][:-1]]
            colors = np.stack([rgb, rgb], axis=1)
        self.com_path.points = segments.astype(np.float32)
        self.com_path.colors = colors

    def draw_zmp_path(self, view: DesignView, stale: bool) -> None:
        """The planned ZMP on the ground during support (segments between consecutive support samples)."""
        s = _decimate(view, 600)
        zmp = s["zmp_x"]
        ok = np.isfinite(zmp[:-1]) & np.isfinite(zmp[1:])
        if not np.any(ok):
            self.zmp_path.visible = False
            return
        a = np.column_stack([zmp[:-1], np.zeros(len(zmp) - 1), np.full(len(zmp) - 1, _GROUND)])[ok]
        b = np.column_stack([zmp[1:], np.zeros(len(zmp) - 1), np.full(len(zmp) - 1, _GROUND)])[ok]
        segments = np.stack([a, b], axis=1)
        self.zmp_path.points = segments.astype(np.float32)
        self.zmp_path.colors = _solid(segments, STALE_COLOR if stale else _ZMP_PLANNED)
        self.zmp_path.visible = True

    def draw_footprints(self, view: DesignView, stale: bool = False) -> None:
        """Both soles' outlines at the foothold of every hop and of the landing."""
        rects = [
            _rectangle(
                (hop.foot_x + self.sole_x[0], hop.foot_x + self.sole_x[1]),
                (y + self.sole_width[0], y + self.sole_width[1]),
                _GROUND,
            )
            for hop in view.plan.hops
            for y in self.sole_y
        ]
        segments = np.concatenate(rects, axis=0)
        self.footprints.points = segments.astype(np.float32)
        self.footprints.colors = _solid(segments, STALE_COLOR if stale else (90, 90, 90))

    def draw_stale(self, view: DesignView, stale: bool) -> None:
        """The stale label above the shown (last feasible) motion; the robot grey and translucent while stale."""
        z = float(self._q_nominal[2]) + self._head + 2.5 * _LABEL_LIFT
        self.stale_label.position = (float(view.samples.com_x[0]), 0.0, z)
        self.stale_label.visible = stale
        if stale != self.stale:
            self.stale = stale
            self._show_robot(view)
        self.com.color = STALE_COLOR if stale else _COM
        self.zmp.color = STALE_COLOR if stale else _ZMP_PLANNED
        self.zmp_true.color = STALE_COLOR if stale else _ZMP_TRUE
        self.grf.colors = np.asarray(STALE_COLOR if stale else PHASE_COLORS["support"], dtype=np.uint8)

    def set_see_through(self, see_through: bool, view: DesignView | None) -> None:
        """Show the robot translucent (True) or opaque; ``view`` poses it at the current frame."""
        self.see_through = see_through
        self._show_robot(view)

    @property
    def active_urdf(self) -> ViserUrdf:
        """The robot shown: grey when stale, else translucent when see-through, else opaque."""
        if self.stale:
            return self.urdf_stale
        return self.urdf_glass if self.see_through else self.urdf

    def _show_robot(self, view: DesignView | None) -> None:
        active = self.active_urdf
        for urdf in (self.urdf, self.urdf_stale, self.urdf_glass):
            urdf.show_visual = urdf is active
        if view is not None and self.frame_index >= 0:
            self.draw_robot(view, min(self.frame_index, len(view.samples) - 1))

    # ------------------------------------------------------------------------------ per frame

    def draw_frame(self, view: DesignView, index: int) -> None:
        """Draw the state at sample ``index``: robot, CoM, ZMP, polygon, GRF, phase name."""
        self.frame_index = index
        self.draw_robot(view, index)
        self.draw_com(view, index)
        self.draw_zmp(view, index)
        self.draw_support_polygon(view, index)
        self.draw_grf(view, index)
        self.draw_phase(view, index)

    def draw_robot(self, view: DesignView, index: int) -> None:
        """Pose the URDF and its floating base from the joint references (nominal when there are none)."""
        q = np.asarray(view.refs.q[index])
        self.base.position, self.base.wxyz = self.robot.urdf_root_pose(q)  # the URDF's root link
        self.active_urdf.update_cfg(self.robot.urdf_cfg(q))

    def draw_com(self, view: DesignView, index: int) -> None:
        """The current CoM, and its projection on the ground."""
        s = view.samples
        x, z = float(s.com_x[index]), float(s.com_z[index])
        self.com.position = (x, 0.0, z)
        self.com_ground.position = (x, 0.0, _GROUND)

    def draw_zmp(self, view: DesignView, index: int) -> None:
        """Planned and true-dynamics ZMP on the ground, shown in support only."""
        s = view.samples
        planned = float(s.zmp_x[index])
        in_support = bool(s.in_contact[index]) and np.isfinite(planned)
        self.zmp.visible = in_support
        if in_support:
            self.zmp.position = (planned, 0.0, _GROUND)
        true = _true_zmp(view, index)
        self.zmp_true.visible = in_support and true is not None
        if in_support and true is not None:
            self.zmp_true.position = (true, 0.0, 2 * _GROUND)

    def draw_support_polygon(self, view: DesignView, index: int) -> None:
        """Outline of both soles at the current foot position; support colour on the ground, flight colour in the air."""
        s = view.samples
        fx, fz = float(s.foot_x[index]), float(s.foot_z[index])
        rects = [
            _rectangle(
                (fx + self.sole_x[0], fx + self.sole_x[1]),
                (y + self.sole_width[0], y + self.sole_width[1]),
                fz + _GROUND,
            )
            for y in self.sole_y
        ]
        segments = np.concatenate(rects, axis=0)
        self.polygon.points = segments.astype(np.float32)
        rgb = STALE_COLOR if self.stale else PHASE_COLORS["support" if s.in_contact[index] else "flight"]
        self.polygon.colors = _solid(segments, rgb)

    def draw_grf(self, view: DesignView, index: int) -> None:
        """The ground reaction force as an arrow from the ZMP, 0.3 m per body weight."""
        s = view.samples
        in_support = bool(s.in_contact[index]) and np.isfinite(s.zmp_x[index])
        self.grf.visible = in_support
        if not in_support:
            return
        weight = view.params.mass * view.params.g
        start = np.array([float(s.zmp_x[index]), 0.0, _GROUND])
        force = 0.3 * np.array([float(s.grf_x[index]), 0.0, float(s.grf_z[index])]) / weight
        self.grf.points = np.stack([start, start + force])[None, :, :].astype(np.float32)

    def draw_phase(self, view: DesignView, index: int) -> None:
        """The current phase's name above the robot, in its colour's words."""
        s = view.samples
        name = PHASES[int(s.phase[index])]
        hop = int(s.hop[index])
        text = f"{name} {hop}" if name in ("support", "flight") else name
        self.phase_name = text
        self.phase_label.text = f"{text} · t = {float(s.t[index]):.2f} s"
        base_z = float(np.asarray(view.refs.q[index])[2])
        self.phase_label.position = (float(s.com_x[index]), 0.0, base_z + self._head + _LABEL_LIFT)


def _true_zmp(view: DesignView, index: int) -> float | None:
    dyn = view.dynamics
    value = float(np.asarray(dyn.zmp_x_true)[index])
    return value if np.isfinite(value) else None


def _decimate(view: DesignView, max_points: int) -> dict[str, NDArray[Any]]:
    s = view.samples
    step = max(1, int(np.ceil(len(s) / max_points)))
    idx = np.arange(0, len(s), step)
    if idx[-1] != len(s) - 1:
        idx = np.append(idx, len(s) - 1)
    return {name: np.asarray(getattr(s, name))[idx] for name in ("com_x", "com_z", "zmp_x", "phase", "t")}
