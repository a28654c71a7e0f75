"""The elastic robot, simulated, in the app: a second, translucent robot, overlaid plots and a status line.

After each full (released) design the app submits it here; a :class:`app.worker.LatestWorker` of its own
runs :func:`core.dynamics.simulate_design` (MuJoCo) off the drag path, newest design only. A result is
drawn only if its design is still the one shown; a drag preview or an infeasible change hides the previous
result at once (it belongs to another design). What is shown:

* the simulated robot, blue and translucent, over the planned one, when its checkbox is ticked (off by default:
  a second animated robot doubles the scene updates that software WebGL renders); the HTML replay then has it too;
* the simulated vertical GRF, ZMP, largest spring deflection and total elastic energy as the last series of the
  planned / rigid-check charts (:meth:`app.plots.Plots.draw_simulated`);
* one status line, e.g. "simulated: 3 of 3 flights, clearance 4–4 mm, l_knee_pitch 1.6° of 11.45°, ...".

What the simulated servos play is chosen beside the checkbox (:data:`core.dynamics.MOTOR_KINDS`): the link
references (refs.csv's positions, the default), or the spring-aware motor references θ_m = q + τ/K (plan.csv's
``<joint>_motor`` columns), which a robot whose springs deflect far under load may need to leave the ground.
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
from app.plots import Plots
from app.worker import LatestWorker, Request
from core.dynamics import MOTOR_KINDS, SimulationResult, simulate_design
from core.dynamics.simulator import SimulationCancelled
from robot.errors import HopDesignerError

__all__ = ["MOTOR_LABELS", "SIM_COLOR", "SimulatedRobot", "Simulation"]

#: The simulated robot's colour and opacity (RGBA, 0-1).
SIM_COLOR = (0.15, 0.45, 0.95, 0.35)
#: The motor-references dropdown's option for each kind of :data:`core.dynamics.MOTOR_KINDS`.
MOTOR_LABELS = {"link": "link (refs.csv)", "spring-aware": "spring-aware θ_m = q + τ/K (plan.csv)"}

#: The motor references of each option of the dropdown.
_KIND_OF_LABEL = {label: kind for kind, label in MOTOR_LABELS.items()}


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
        self.frame.position, self.frame.wxyz = self.robot.urdf_root_pose(q)  # the URDF's root link
        self.urdf.update_cfg(self.robot.urdf_cfg(q))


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
        self.motor = gui.add_dropdown(
            "Motor refs",
            tuple(MOTOR_LABELS[kind] for kind in MOTOR_KINDS),
            initial_value=MOTOR_LABELS["link"],
            hint="What the simulated servos play: the link references, or θ_m = q + τ/K (the springs pre-wound)",
        )
        self.line = gui.add_markdown("simulated: –")
        self.view: DesignView | None = None  # the design whose simulation is wanted
        self.result: SimulationResult | None = None  # the simulation of ``view``, once done
        self.marker_t = 0.0
        self.robot3d: SimulatedRobot | None = None
        self.plots: Plots | None = None
        self.errors: list[BaseException] = []
        self.toggle.on_update(lambda _: self._on_toggle())
        self.motor.on_update(lambda _: self._on_motor())
        self.worker: LatestWorker[DesignView] = LatestWorker(
            self._handle, self._on_error, settle_s=0.0, name="hop-designer-simulation"
        )

    def add_scene(self, server: viser.ViserServer, urdf: Any) -> None:
        """Add the translucent robot to the scene."""
        self.robot3d = SimulatedRobot(server, self.robot, urdf)

    def add_plots(self, plots: Plots) -> None:
        """Draw the simulated series into the app's charts."""
        self.plots = plots

    # ------------------------------------------------------------------ from the app (worker thread)

    @property
    def kind(self) -> str:
        """The motor references the simulated servos play (one of :data:`core.dynamics.MOTOR_KINDS`)."""
        return _KIND_OF_LABEL[str(self.motor.value)]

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
                self.plots.draw_simulated(None, None)

    def draw_frame(self, t: float) -> None:
        """Pose the simulated robot at ``t`` [s] when it is shown. Call under the app's lock."""
        self.marker_t = t
        if self.result is not None and self.robot3d is not None and self.toggle.value:
            self.robot3d.draw(self.result, t)

    # ------------------------------------------------------------------ own worker

    def _handle(self, request: Request[DesignView]) -> None:
        view, kind = request.payload, self.kind
        try:  # given up between chunks as soon as a newer design (or stop) is waiting
            result = simulate_design(view.design, self.robot, kind, cancel=lambda: self.worker.cancelled)
        except SimulationCancelled:
            return
        except HopDesignerError as error:
            with self._lock:
                if self.view is view:
                    self.line.content = f"simulated: failed ({error})"
            self._flush()
            return
        with self._lock:
            if self.view is not view or self.kind != kind:  # a newer design or motor choice: not wanted any more
                return
            self.result = result
            self.line.content = result.summary.line()
            self._draw_locked()
        self._flush()

    def _draw_locked(self) -> None:
        if self.plots is not None and self.view is not None:
            self.plots.draw_simulated(self.view, self.result)
        if self.robot3d is not None:
            shown = self.result is not None and bool(self.toggle.value)
            self.robot3d.show(shown)
            if shown and self.result is not None:
                self.robot3d.draw(self.result, self.marker_t)

    def _on_motor(self) -> None:
        """Simulate the shown design again with the motor references now chosen (none shown: nothing to do)."""
        with self._lock:
            view = self.view
        if view is not None:
            self.submit(view)
        self._flush()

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
        self.worker.stop()

    @property
    def alive(self) -> bool:
        """Whether the simulation thread still runs."""
        return self.worker.alive
