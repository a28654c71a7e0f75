"""Wiring of the web app: the :class:`App` ties the controls, the worker, the scene, the plots and the files.

The design is **shared**: every browser tab connected to the server sees and edits the same design and
the same animation (the GUI and the scene are the server's, not per client). There is no per-client
thread: the app runs exactly two threads, the worker and the playback, whatever the number of tabs, so
a closed tab leaves nothing behind. :meth:`App.stop` joins both before the server stops.
"""

from __future__ import annotations

import copy
import sys
import threading
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import viser

import robot as robot_pkg
from app._form_echo import commit_without_echo
from app.compute import FULL_RATE_HZ, PREVIEW_RATE_HZ, DesignView, compute_view, export_files
from app.controls import SLIDER_KEYS, Controls
from app.files import Files
from app.fix import Fix
from app.hints import MapCache, exportable_judge, fixes_of_changes, reach_of
from app.playback import Playback
from app.plots import FeasibilityMap, Plots
from app.published import Published, PublishedLog
from app.scene import VIEWS, Scene, camera_pose
from app.simulated import Simulation
from app.status import Status, StatusState, split_warnings
from app.validation import MessageGuard, check_design
from app.worker import LatestWorker, Request
from core import HopDesignerError, HopParams, InvalidParameter
from core.defaults import robot_presets
from core.dynamics import SimulationResult
from core.pipeline import Design
from core.plan.planner import HopPlan
from core.plan.robot_presets import for_robot
from core.refs.angular_momentum import upright_within_limits
from core.resonance.model import resonance_frequencies
from robot import DEFAULT_ROBOT

__all__ = ["DEFAULT_ROBOT", "INTERNAL_ERROR", "App", "Published"]

_MAP_SIZE = 14
#: Pause after sending the status, before the scene and charts are drawn [s]: the event loop sends it meanwhile.
_SEND_FIRST_S = 0.005
#: What the status says of an unexpected exception (its traceback goes to stderr).
INTERNAL_ERROR = "internal error: the computation failed unexpectedly (details in the server's log)"


@dataclass(frozen=True)
class _Job:
    params: HopParams
    key: str
    changed: tuple[str, ...] = ()  #: the sliders changed since the last preset or load, the last first


class App:
    """The Hop Designer web app on a running :class:`viser.ViserServer`.

    Args:
        server: The server (e.g. ``viser.ViserServer(host="127.0.0.1", port=0)`` in tests).
        robot_name: Robot description name or path (``robot.load``).
        preset: Initial preset name.
        settle_s: Quiet time after a preview before the full-rate pass [s] (changes arrive as commits).
        preview_rate_hz: Reference rate while dragging [Hz].
        full_rate_hz: Reference rate on release and for export [Hz].
    """

    def __init__(
        self,
        server: viser.ViserServer,
        robot_name: str = DEFAULT_ROBOT,
        preset: str = "default",
        settle_s: float = 0.02,
        preview_rate_hz: float = PREVIEW_RATE_HZ,
        full_rate_hz: float = FULL_RATE_HZ,
    ) -> None:
        self.server = server
        self.robot = robot_pkg.load(robot_name)
        self.preview_rate_hz = preview_rate_hz
        self.full_rate_hz = full_rate_hz
        self.base = for_robot(HopParams(), self.robot)
        presets: dict[str, Mapping[str, Any]] = robot_presets(self.robot)
        if preset not in presets:
            raise InvalidParameter(f"unknown preset {preset!r}; valid presets: {', '.join(presets)}")
        self.z_range = tuple(float(z) for z in self.robot.reachable_com_z())
        self._lock = threading.RLock()
        self.published = PublishedLog()
        #: The full-rate passes drawn whole (status, scene, model, simulated robot, map), before their fix search.
        self.shown = PublishedLog()
        self.view: DesignView | None = None
        self.stale = False
        self.last_serial = -1
        self.errors: list[BaseException] = []
        self._maps = MapCache(self._within_limits)  # the worker's only, as the fixes' outcomes
        self._outcomes: dict[tuple[HopParams, float], tuple[bool, bool]] = {}
        self._changed: tuple[str, ...] = ()  # the sliders changed since the last preset or load, the last first
        # a fix offered also exports: judged at the full rate on the design the Files tab exports (the ZMP placed)
        self._judge = exportable_judge(self.robot, self.full_rate_hz, self._exported)

        self.guard = MessageGuard(server.gui).install()  # every client message checked before it applies
        server.gui.configure_theme(control_width="large", dark_mode=False)
        tabs = server.gui.add_tab_group()
        with tabs.add_tab("Design", viser.Icon.ADJUSTMENTS):
            self.status = Status(server.gui, on_fix=self.apply_fix)
            self.controls = Controls(
                server.gui,
                self.base,
                presets,
                preset,
                (self.z_range[0], self.z_range[1]),
                on_error=self._on_worker_error,
            )
            #: What a partial design file is loaded over: the robot's default preset, as `--params` reads one.
            self.default_params = self.controls.preset_params("default")
            commit_without_echo(server.gui, self.controls.form, self.controls.commit_typed, self._on_worker_error)
            self.playback = Playback(
                server.gui,
                self._draw_frame,
                views=tuple(VIEWS),
                on_view=self.set_view,
                on_see_through=self.set_see_through,
            )
            self.status.add_derived_panel(server.gui)
            # Last in the tab: its summary line changes length, and nothing below it may move.
            self.simulation = Simulation(server.gui, self.robot, self._lock, server.flush)
        with tabs.add_tab("Plots", viser.Icon.CHART_LINE):
            self.plots = Plots(server.gui)
            self.simulation.add_plots(self.plots)
        with tabs.add_tab("Map", viser.Icon.MAP):
            self.feasibility = FeasibilityMap(server.gui)
        self.tabs = tabs
        self.scene = Scene(server, self.robot, self.robot.urdf)
        self.simulation.add_scene(server, self.robot.urdf)
        self.scene.set_see_through(bool(self.playback.see_through.value), None)
        server.scene.configure_default_lights(cast_shadow=False)  # shadows double the browser's frame time
        self._frame_camera()
        self.files_tab = tabs.add_tab("Files", viser.Icon.FILE)
        with self.files_tab:
            self.files = Files(server.gui, self)
        self.worker: LatestWorker[_Job] = LatestWorker(self._handle, self._on_worker_error, settle_s=settle_s)
        self.controls.on_change(self._on_change)
        self.submit("preset", final=True)

    # ----------------------------------------------------------------------------- requests

    def submit(self, key: str, final: bool = False, settle_s: float | None = None) -> int | None:
        """Read the controls and queue a recomputation; return its serial, None when refused at once.

        Args:
            key: The control that changed (for the nearest-feasible hint).
            final: Compute at full rate at once (no preview).
            settle_s: Quiet time after the preview before the full-rate pass [s]; None: the worker's.
        """
        try:
            params = self.controls.get_params()
        except HopDesignerError as error:
            self._show_infeasible(str(error))
            return None
        self._changed = _changed_after(self._changed, key)
        serial = self.worker.submit(_Job(params, key, self._changed), final=final, settle_s=settle_s)
        self.last_serial = serial
        return serial

    def _on_change(self, key: str) -> None:
        if key == "preset":
            name = str(self.controls.preset.value)
            try:
                params = self.controls.preset_params(name)
            except HopDesignerError as error:
                self._show_infeasible(f"preset {name}: {error}")
                return
            self.controls.set_params(params)
            self.commit(key)
            return
        self.commit(key)

    def commit(self, key: str) -> int | None:
        """Recompute after a committed change: the preview at once, then the full-rate pass without waiting.

        A change arrives committed (Enter, a pause in typing, a value set from Python, a preset, a fix, a load).
        The preview (the drag rate) puts the new derived values and a status saying "preview at 50 Hz, full
        check follows" on the page within a fraction of the full pass's time; the full check replaces it.
        """
        return self.submit(key, settle_s=0.0)

    def apply_fix(self, fix: Fix) -> int | None:
        """Apply ``fix`` (a status button): set its parameter and recompute at full rate; return the serial."""
        try:
            params = self.controls.get_params().replace(**{fix.key: fix.value})
        except HopDesignerError as error:
            self._show_infeasible(str(error))
            return None
        self.controls.set_params(params)
        return self.commit(fix.key)

    def set_params(self, params: HopParams) -> int | None:
        """Show ``params`` in the controls and recompute at full rate; return the request's serial."""
        self.controls.set_params(params)
        return self.commit("load")

    def wait_idle(self, timeout: float = 20.0) -> bool:
        """Block until every change has been computed and drawn, final pass included [s]."""
        return self.worker.wait_idle(timeout)

    def wait_shown(self, timeout: float = 20.0) -> bool:
        """Block until the last change's full-rate pass is drawn whole, its fix search aside (which may still run) [s].

        Status, scene, charts, resonance model, simulated robot and feasibility map: what a change draws before
        its search for fixes, which the next change cancels (:meth:`wait_idle` waits for that search too).
        """
        return self.shown.wait(self.last_serial, final=True, timeout=timeout) is not None

    def wait_published(self, serial: int, final: bool = False, timeout: float = 10.0) -> Published | None:
        """Block until request ``serial`` (preview or final) is drawn; return its record, None on timeout [s]."""
        return self.published.wait(serial, final, timeout)

    def check_design(self, params: HopParams) -> HopParams:
        """Return ``params`` on this robot when the GUI can show it and the robot reach it.

        Raises:
            InvalidParameter: Naming the field, its value and the bound (slider range, reachable CoM height).
        """
        params = for_robot(params, self.robot)
        check_design(
            params, self.robot, self.controls.specs, (int(self.controls.hops.min), int(self.controls.hops.max))
        )
        return params

    # ----------------------------------------------------------------------------- worker side

    def _handle(self, request: Request[_Job]) -> None:
        fixes = self._draw_pass(request)
        if fixes is not None:  # after the record: the next change cancels the search
            self._show_fixes(*fixes)

    def _draw_pass(self, request: Request[_Job]) -> tuple[_Job, str, StatusState, bool] | None:
        """Compute and draw ``request``'s pass; return the fix search it asks for, if any (job, message, status, limits).

        A full-rate pass is recorded in :attr:`shown` once drawn whole, or once it failed (an unexpected error too):
        :meth:`wait_shown` never waits for a pass that will not come.
        """
        job = request.payload
        rate = self.full_rate_hz if request.final else self.preview_rate_hz
        feasible = False
        try:
            try:
                view = compute_view(job.params, self.robot, rate, request.final)
            except HopDesignerError as error:
                drawn = self._show_infeasible(str(error), final=request.final, rate_hz=rate, searching=request.final)
                self._record(request, feasible=False)
                if not request.final:
                    return None
                self._draw_map(job.params, None)  # the map first: a fraction of a second, the fix search seconds
                return job, str(error), drawn, False
            feasible = True
            state = self._publish(view, searching=view.final)
            self._record(request, feasible=True)
            if not request.final:
                return None
            self._draw_model(job.params)  # the model, the simulated robot and the map are not held back by a search
            self._await_simulation()
            self._draw_map(job.params, view)
            return (job, "", state, True) if state.level == "limits" else None
        finally:
            if request.final:
                self._record(request, feasible=feasible, log=self.shown)

    def _await_simulation(self, timeout: float = 10.0) -> None:
        """Let the simulation of the shown design finish first (the map's 196 planner calls would share the CPU).

        Returns at once when a newer change is waiting (the map is skipped then anyway) or after ``timeout`` [s].
        """
        deadline = time.perf_counter() + timeout
        while not self.simulation.wait_idle(0.01):
            if self.worker.cancelled or time.perf_counter() > deadline:
                return

    def _record(self, request: Request[_Job], feasible: bool, log: PublishedLog | None = None) -> None:
        record = Published(request.serial, request.final, feasible, request.submitted, time.perf_counter())
        (self.published if log is None else log).add(record)

    def _publish(self, view: DesignView, searching: bool = False) -> StatusState:
        """Draw ``view``; ``searching``: a search for fixes follows where it exceeds limits. Return the status drawn."""
        warnings, limits = split_warnings(view)
        level = "limits" if limits else "warnings" if warnings else "feasible"
        state = StatusState(
            level,
            warnings=warnings,
            limits=limits,
            final=view.final,
            rate_hz=view.rate_hz,
            detail=view.design.report,
            searching=searching and level == "limits",
        )
        with self._lock:
            # What a user reads first goes first: the status and the derived values, then the 3D view and
            # the charts (the browser takes longest over those).
            with self.server.atomic():
                self.status.draw(state)
                self.status.draw_derived(view)
                self.controls.show_derived(view.plan.derived)
            self.server.flush()
            if view.final:  # the motion, its scene and its charts follow with the full-rate pass
                # viser holds every message back while an atomic block is open: let the status go out first
                # (the browser draws a batch without 3D content at once, one with scene updates at its next frame).
                time.sleep(_SEND_FIRST_S)
                with self.server.atomic():
                    self.view, self.stale = view, False
                    self.playback.set_duration(view.duration)
                    self.scene.draw_design(view, stale=False)
                    self.plots.draw(view, self.playback.t)
                    self._draw_frame_locked(self.playback.t)
        self.server.flush()
        if view.final:  # the elastic robot, simulated off the drag path (its own latest-wins thread)
            self.simulation.submit(view)
        else:
            self.simulation.clear("simulated after the full check")
        return state

    def _show_infeasible(
        self, message: str, final: bool = True, rate_hz: float = 0.0, searching: bool = False
    ) -> StatusState:
        """Show the design as infeasible (the last feasible motion stale); return the status drawn.

        ``searching``: a search for fixes follows (the fix button says so until it ends).
        """
        self.simulation.clear("infeasible design")
        with self._lock, self.server.atomic():
            self.stale = self.view is not None
            state = StatusState(
                "infeasible", message=message, stale=self.stale, final=final, rate_hz=rate_hz, searching=searching
            )
            self.status.draw(state)
            if self.view is not None:
                self.scene.draw_design(self.view, stale=True)
                self.controls.mark_stale(True)
        self.server.flush()
        return state

    def _show_fixes(self, job: _Job, message: str, drawn: StatusState, within_limits: bool) -> None:
        """Find the changes that fix ``job``'s design and add them to the status (unless a newer change waits).

        The controls changed since the last preset or load are searched, the last first, until one gives a fix (as
        ``check --fixes`` searches its ``--set`` keys): a last change that has none (the hops, or a slider whose
        every value breaks the limit) does not hide the fix of one changed before it.

        Only to ``drawn``, the status that ``job``'s design drew: a value refused at once by a callback since
        draws its own, which the old design's fixes do not fix.
        """
        fixes: tuple[Fix, ...] = ()
        try:
            fixes = fixes_of_changes(
                job.params,
                (job.key, *job.changed),
                message,
                self.controls.specs,
                self.robot,
                (self.preview_rate_hz, self.full_rate_hz),
                within_limits=within_limits,
                enough=1,  # the first control that has a fix: its fixes, at once
                cancelled=lambda: self.worker.cancelled,
                known=self._outcomes,
                judge=self._judge,
            )
        finally:  # found, none found, or the search failed: the button stops saying "Searching"
            with self._lock:
                if self.status.state is drawn and not self.worker.cancelled:  # else a newer status is drawn
                    self.status.draw(replace(drawn, fixes=fixes, searching=False))
            self.server.flush()

    def _draw_model(self, params: HopParams) -> None:
        try:
            result = resonance_frequencies(self.robot, z0=params.z0, com_x=params.stance_x)
        except HopDesignerError as error:
            self.files.draw_model(None, None, params.z0, error=str(error))
            return
        self.files.draw_model(result.delta1, result.delta2, params.z0)

    def export_files(self, params: HopParams) -> dict[str, bytes]:
        """The files ``hop-designer export`` writes for ``params`` on this robot at the full rate (name → bytes).

        Raises:
            HopDesignerError: When the design is infeasible or its references fail.
        """
        return export_files(for_robot(params, self.robot), self.robot, self.full_rate_hz, self.view)

    def replay_state(self, view: DesignView) -> tuple[Any, SimulationResult | None]:
        """A copy of the robot's URDF and ``view``'s simulation (None unless the simulated robot is shown).

        Taken under the lock: the playback poses the live URDF, and a copy made meanwhile failed at times.
        """
        with self._lock:
            sim = self.simulation
            shown = sim.view is view and bool(sim.toggle.value)
            return copy.deepcopy(self.robot.urdf), sim.result if shown else None

    def _draw_map(self, params: HopParams, view: DesignView | None) -> None:
        """The map for ``params``'s δ₁ (the computed one when δ₁ is derived and ``view`` has it).

        ``view`` is None for an infeasible design: its marker is at its given z₀, z_d (the last shown z_d
        when z_d is derived), and the δ₁ is the given one.
        """
        if view is not None:
            z_d = float(view.plan.derived.z_d)
            delta_1 = float(view.plan.derived.delta_1)
        else:
            last = self.view
            z_d = float(last.plan.derived.z_d) if params.derive == "z_d" and last is not None else float(params.z_d)
            delta_1 = float(params.delta_1)
        if params.derive == "delta_1" and view is None and self.view is not None:
            delta_1 = float(self.view.plan.derived.delta_1)  # no computed δ₁ for this design: the last one
        with self._lock:
            self.feasibility.mark_current((float(params.z0), z_d), feasible=view is not None, delta_1=delta_1)
        try:
            map_params = params.replace(delta_1=delta_1, derive="T_f")  # on the robot already (self.base)
        except HopDesignerError:
            return
        reach = reach_of(self.robot, params)
        grid = self._maps.get(
            map_params, (self.z_range[0], self.z_range[1]), _MAP_SIZE, lambda: self.worker.cancelled, reach
        )
        if grid is None:
            return
        with self._lock:
            self.feasibility.draw(grid[0], grid[0], grid[1], delta_1, grid[2])

    def _exported(self, params: HopParams) -> Design:
        """The design the Files tab exports of ``params``: at the full rate, the ZMP placed (:func:`app.compute.compute_view`)."""
        return compute_view(params, self.robot, self.full_rate_hz, final=True).design

    def _within_limits(self, plan: HopPlan) -> bool:
        """The map's limit check of a cell's plan: the joint speeds in support with the trunk upright (see the note)."""
        try:
            return upright_within_limits(plan, self.robot)
        except HopDesignerError:
            return False

    def _on_worker_error(self, error: BaseException) -> None:
        """Show our errors' messages; for anything else a short notice, the traceback on stderr."""
        self.errors.append(error)
        if isinstance(error, HopDesignerError):
            message = str(error)
        else:
            message = INTERNAL_ERROR
            traceback.print_exception(error, file=sys.stderr)
        try:
            self._show_infeasible(message)
        except Exception as again:  # the server may be stopping
            self.errors.append(again)

    def _frame_camera(self) -> None:
        """Start every browser framed on the standing robot from the side-front (see :func:`camera_pose`)."""
        x = float(self.base.stance_x)
        self.camera = camera_pose("Side-front", (x, x), self.scene.height)
        self.server.initial_camera.position, self.server.initial_camera.look_at = self.camera

    def set_view(self, name: str) -> None:
        """Move every browser's camera to view ``name`` ("Side", "Front", "Side-front") of the current motion."""
        view = self.view
        if view is not None:
            x = np.asarray(view.samples.com_x, dtype=float)
            x_range = (float(x.min()), float(x.max()))
        else:
            x_range = (float(self.base.stance_x), float(self.base.stance_x))
        self.camera = camera_pose(name, x_range, self.scene.height)
        self.server.initial_camera.position, self.server.initial_camera.look_at = self.camera
        for client in self.server.get_clients().values():
            with client.atomic():
                client.camera.position, client.camera.look_at = self.camera

    def set_see_through(self, see_through: bool) -> None:
        """Show the robot translucent (so the CoM path, ZMP and footprints stay visible) or opaque."""
        with self._lock, self.server.atomic():
            self.scene.set_see_through(see_through, self.view)

    # ----------------------------------------------------------------------------- drawing

    def _draw_frame(self, t: float) -> None:
        with self._lock:
            self._draw_frame_locked(t)

    def _draw_frame_locked(self, t: float) -> None:
        """Draw the frame at ``t`` [s]: one sample, one time for the 3D view, the panel and every plot's marker.

        All in one atomic update, so that the browser shows them together (one clock).
        """
        view = self.view
        if view is None:
            return
        index = view.index_at(t)
        with self.server.atomic():
            self.scene.draw_frame(view, index)
            t_k = float(view.samples.t[index])
            phase = self.scene.phase_name
            self.playback.phase.content = f"Phase: **{phase}** at t = {t_k:.2f} s of {view.duration:.2f} s"
            self.plots.draw_marker(t_k, phase)
            self.simulation.draw_frame(t_k)

    # ----------------------------------------------------------------------------- lifetime

    def stop(self) -> None:
        """Stop and join the app's threads (worker, playback). Call before ``server.stop()``."""
        self.playback.stop()
        self.controls.stop()
        self.worker.stop()
        self.simulation.stop()

    @property
    def threads_alive(self) -> bool:
        """Whether any of the app's threads still runs."""
        return self.playback.alive or self.worker.alive or self.controls.alive or self.simulation.alive


def _changed_after(changed: tuple[str, ...], key: str) -> tuple[str, ...]:
    """The sliders changed (the last first) once ``key`` changed: a preset or a load starts them afresh."""
    if key in ("preset", "load"):
        return ()
    if key not in SLIDER_KEYS:
        return changed
    return (key, *(k for k in changed if k != key))
