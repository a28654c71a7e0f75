"""The elastic robot, simulated, in the app: a second, translucent robot, overlaid plots and a status line.

After each full (released) design the app submits it here; a :class:`app.worker.LatestWorker` of its own
runs :func:`core.dynamics.simulate_design` (MuJoCo) off the drag path, newest design only. A result is
drawn only if its design is still the one shown; a drag preview or an infeasible change hides the previous
result at once (it belongs to another design). What is shown:

* the simulated robot, blue and translucent, over the planned one, when its checkbox is ticked (off by default:
  a second animated robot doubles the scene updates that software WebGL renders); the HTML replay then has it too;
* four charts of planned, rigid-check and simulated vertical GRF, ZMP, largest spring deflection and total
  elastic energy;
* one status line, e.g. "simulated: 3 of 3 flights, clearance 4–4 mm, l_knee_pitch 1.6° of 11.45°, ...".
"""

from __future__ import annotations

import copy
import sys
import threading
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
from viser.extras import ViserUrdf

from app.compute import DesignView
from app.plots import TimeChart, _chart, _decimation
from app.worker import LatestWorker, Request
from core.dynamics import SimulationResult, simulate_design
from core.dynamics.simulator import SimulationCancelled
from robot.errors import HopDesignerError

__all__ = ["SIM_COLOR", "SimulatedPlots", "SimulatedRobot", "Simulation"]

#: The simulated robot's colour and opacity (RGBA, 0-1).
SIM_COLOR = (0.15, 0.45, 0.95, 0.35)
_SIM = "#1f9e89"


class SimulatedRobot:
    """The translucent second robot in a scene (the live app's or a replay's), posed from a simulation."""

    def __init__(self, server: viser.ViserServer, robot: Any, urdf: Any, root: str = "/simulated") -> None:
        self.robot = robot
        self.frame = server.scene.add_frame(root, show_axes=False, visible=False)
        self.urdf = ViserUrdf(server, copy.deepcopy(urdf), root_node_name=root, mesh_color_override=SIM_COLOR)

    def show(self, visible: bool) -> None:
        """Show or hide the simulated robot."""
        self.frame.visible = visible

    def draw(self, result: SimulationResult, t: float) -> None:
        """Pose it as simulated at time ``t`` [s] (clipped to the simulation)."""
        k = int(np.clip(np.searchsorted(result.t, t), 0, len(result.t) - 1))
        q = result.q[k]
        self.frame.position = q[:3]
        self.frame.wxyz = (q[6], q[3], q[4], q[5])  # Pinocchio's quaternion is (x, y, z, w)
        self.urdf.update_cfg(self.robot.urdf_cfg(q))


class SimulatedPlots:
    """Planned, rigid-check ("true") and simulated GRF, ZMP, deflection and energy on four charts."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.grf = _chart(
            gui,
            "Vertical GRF: simulated",
            (("planned [N]", "#d62728"), ("rigid check [N]", "#1f3fd4"), ("simulated [N]", _SIM)),
            "N",
            planned=1,
        )
        self.zmp = _chart(
            gui,
            "ZMP: simulated",
            (("planned [m]", "#d62728"), ("simulated [m]", _SIM)),
            "x [m]",
            points=True,
            planned=1,
        )
        self.springs = _chart(
            gui,
            "Spring deflection: simulated",
            (("rigid check max |θ| [rad]", "#8c564b"), ("simulated max |θ| [rad]", _SIM)),
            "rad",
        )
        self.energy = _chart(
            gui, "Elastic energy: simulated", (("rigid check [J]", "#e377c2"), ("simulated [J]", _SIM)), "J"
        )
        self.charts: tuple[TimeChart, ...] = (self.grf, self.zmp, self.springs, self.energy)

    def draw(self, view: DesignView, result: SimulationResult | None, marker_t: float) -> None:
        """Draw the charts for ``view``; the simulated series are NaN while there is no ``result``."""
        s = view.samples
        idx = _decimation(len(s))
        t = s.t[idx]
        dyn = view.dynamics
        nan = np.full(len(idx), np.nan)
        if result is not None and len(result.t) == len(s):
            sim = (
                result.grf_z[idx],
                result.zmp[idx, 0],
                np.max(np.abs(result.deflection), axis=1)[idx],
                result.elastic_energy_total[idx],
            )
        else:
            sim = (nan, nan, nan, nan)
        grf_true = np.where(s.in_contact, np.asarray(dyn.grf_z_true), 0.0)[idx]
        self.grf.set_data(t, (s.grf_z[idx], grf_true, sim[0]), marker_t)
        self.zmp.set_data(t, (s.zmp_x[idx], sim[1]), marker_t)
        self.springs.set_data(t, (view.extra_arrays["deflection_max"][idx], sim[2]), marker_t)
        self.energy.set_data(t, (view.extra_arrays["elastic_energy"][idx], sim[3]), marker_t)

    def draw_marker(self, marker_t: float) -> None:
        """Move the playback marker of every chart to ``marker_t`` [s]."""
        for chart in self.charts:
            chart.draw_marker(marker_t)

    def clear_simulated(self, marker_t: float) -> None:
        """Blank the simulated series (they belong to another design); the others stay until redrawn."""
        for chart in self.charts:
            chart.set_data(chart.t, (*chart.ys[:-1], np.full(len(chart.t), np.nan)), marker_t)


class Simulation:
    """The app's simulation: its own latest-wins worker, the toggle and the status line, the robot and plots.

    Args:
        gui: Where the toggle and the status line go (the Design tab).
        robot: The robot.
        lock: The app's drawing lock.
        flush: Sends the drawn updates (``server.flush``).
    """

    def __init__(self, gui: viser.GuiApi, robot: Any, lock: threading.RLock, flush: Callable[[], None]) -> None:
        self.robot = robot
        self._lock = lock
        self._flush = flush
        self.toggle = gui.add_checkbox("Show the simulated robot", initial_value=False, hint="MuJoCo, series springs")
        self.line = gui.add_markdown("simulated: –")
        self.view: DesignView | None = None  # the design whose simulation is wanted
        self.result: SimulationResult | None = None  # the simulation of ``view``, once done
        self.marker_t = 0.0
        self.robot3d: SimulatedRobot | None = None
        self.plots: SimulatedPlots | None = None
        self.errors: list[BaseException] = []
        self._stopping = False
        self.toggle.on_update(lambda _: self._on_toggle())
        self.worker: LatestWorker[DesignView] = LatestWorker(
            self._handle, self._on_error, settle_s=0.0, name="hop-designer-simulation"
        )

    def add_scene(self, server: viser.ViserServer, urdf: Any) -> None:
        """Add the translucent robot to the scene."""
        self.robot3d = SimulatedRobot(server, self.robot, urdf)

    def add_plots(self, gui: viser.GuiApi) -> None:
        """Add the four overlay charts (in the Plots tab)."""
        self.plots = SimulatedPlots(gui)

    # ------------------------------------------------------------------ from the app (worker thread)

    def submit(self, view: DesignView) -> int:
        """Simulate ``view`` (a full design) in the background; its plots show the plan until it is done."""
        with self._lock:
            self.view, self.result = view, None
            self.line.content = "simulated: running…"
            self._draw_locked()
        return self.worker.submit(view, final=True)

    def clear(self, why: str) -> None:
        """Forget the shown simulation (the design changed): hide the robot, say ``why``."""
        line = f"simulated: – ({why})"
        with self._lock:
            if self.view is None and self.line.content == line:
                return  # already cleared: nothing to send while a slider is dragged
            self.view, self.result = None, None
            self.line.content = line
            if self.robot3d is not None:
                self.robot3d.show(False)
            if self.plots is not None:
                self.plots.clear_simulated(self.marker_t)

    def draw_frame(self, t: float, markers: bool) -> None:
        """Pose the simulated robot at ``t`` [s], or (``markers``) move the charts' markers there. Under the app's lock."""
        self.marker_t = t
        if markers:
            if self.plots is not None and self.view is not None:
                self.plots.draw_marker(t)
            return
        if self.result is not None and self.robot3d is not None and self.toggle.value:
            self.robot3d.draw(self.result, t)

    # ------------------------------------------------------------------ own worker

    def _handle(self, request: Request[DesignView]) -> None:
        view = request.payload
        try:  # given up between chunks as soon as a newer design (or stop) is waiting
            result = simulate_design(view.design, self.robot, cancel=lambda: self.worker.pending or self._stopping)
        except SimulationCancelled:
            return
        except HopDesignerError as error:
            with self._lock:
                if self.view is view:
                    self.line.content = f"simulated: failed ({error})"
            self._flush()
            return
        with self._lock:
            if self.view is not view:  # a newer design is shown: this result is not wanted any more
                return
            self.result = result
            self.line.content = result.summary.line()
            self._draw_locked()
        self._flush()

    def _draw_locked(self) -> None:
        if self.plots is not None and self.view is not None:
            self.plots.draw(self.view, self.result, self.marker_t)
        if self.robot3d is not None:
            shown = self.result is not None and bool(self.toggle.value)
            self.robot3d.show(shown)
            if shown and self.result is not None:
                self.robot3d.draw(self.result, self.marker_t)

    def _on_toggle(self) -> None:
        with self._lock:
            self._draw_locked()
        self._flush()

    def _on_error(self, error: BaseException) -> None:
        self.errors.append(error)
        traceback.print_exception(error, file=sys.stderr)
        try:
            with self._lock:
                self.line.content = "simulated: internal error (details in the server's log)"
            self._flush()
        except Exception as again:  # the server may be stopping
            self.errors.append(again)

    def wait_idle(self, timeout: float = 20.0) -> bool:
        """Block until the pending simulation is done [s]."""
        return self.worker.wait_idle(timeout)

    def stop(self) -> None:
        """Stop and join the simulation thread (a running simulation gives up at its next chunk)."""
        self._stopping = True
        self.worker.stop()

    @property
    def alive(self) -> bool:
        """Whether the simulation thread still runs."""
        return self.worker.alive
