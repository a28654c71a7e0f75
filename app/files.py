"""The Files tab: export (zip, refs.csv), save and load the design, resonance, standalone HTML replay."""

from __future__ import annotations

import json
import sys
import tempfile
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import viser
import viser.uplot as up

from app.replay import replay_html
from app.simulated import Simulation
from app.status import fmt
from core import HopDesignerError, HopParams, InvalidParameter, UnsafeMotion
from core.dynamics import SimulationResult
from core.plan.params import read_design_json
from core.resonance.chirp_log import MAX_LOG_BYTES, read_chirp_log
from core.resonance.identify import IdentificationResult, identify_resonance
from core.resonance.model import resonance_frequencies

if TYPE_CHECKING:
    import robot as robot_pkg
    from app.compute import DesignView
    from app.controls import Controls
    from app.scene import Scene

__all__ = ["DESIGN_FORMAT", "Files", "design_json", "parse_design", "zip_files"]

#: Version tag written in saved design files.
DESIGN_FORMAT = "hop-designer-design/1"
_MAX_POINTS = 800


def parse_design(content: bytes, base: HopParams) -> HopParams:
    """Read a saved design file (JSON: the parameters, or ``{"params": {...}}``) on top of ``base``.

    Raises:
        InvalidParameter: When the file is not UTF-8 JSON, not an object, has unknown keys or bad values.
    """
    data = read_design_json(content, "")
    try:
        return HopParams.from_dict(data, base=base)
    except (TypeError, IndexError) as error:  # e.g. a list where a number belongs, caught by dataclasses.replace
        raise InvalidParameter(f"design file has a bad value: {error}") from None


#: The chirp plot's amplitude axis: joint deflection per unit of the excitation signal (linear).
_AMPLITUDE_LABEL = "|H| [rad per unit]"
_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def zip_files(files: dict[str, bytes]) -> bytes:
    """A zip archive of ``files`` (name → bytes), stored in the given order with a fixed timestamp."""
    import io
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, content in files.items():
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, content)
    return buffer.getvalue()


def design_json(params: HopParams) -> bytes:
    """The saved-design file of ``params`` (UTF-8 JSON)."""
    return (json.dumps({"format": DESIGN_FORMAT, "params": params.to_dict()}, indent=2) + "\n").encode("utf-8")


class FilesHost(Protocol):
    """What the Files tab needs of the app (the app's :class:`app.server.App` is one)."""

    robot: robot_pkg.Robot
    base: HopParams
    default_params: HopParams
    controls: Controls
    view: DesignView | None
    stale: bool  # the view is the last feasible design's: the current one does not plan
    full_rate_hz: float  # the export's rate [Hz]
    simulation: Simulation
    camera: tuple[tuple[float, float, float], tuple[float, float, float]]
    scene: Scene

    def check_design(self, params: HopParams) -> HopParams:
        """Refuse a design the sliders cannot hold (raises InvalidParameter)."""
        ...

    def set_params(self, params: HopParams) -> int | None:
        """Put ``params`` into the controls and compute it."""
        ...

    def export_files(self, params: HopParams) -> dict[str, bytes]:
        """The files ``hop-designer export`` writes for ``params`` (name → bytes)."""
        ...

    def replay_state(self, view: DesignView) -> tuple[Any, SimulationResult | None]:
        """A copy of the robot's URDF that nothing else poses, and ``view``'s simulation (None unless shown)."""
        ...


class Files:
    """The Files tab's buttons and their messages.

    Args:
        gui: Where to add them.
        app: The app (its current design, robot and controls).
    """

    def __init__(self, gui: viser.GuiApi, app: FilesHost) -> None:
        self.app = app
        self.downloads: list[tuple[str, bytes]] = []
        self.identified: IdentificationResult | None = None
        self.model_delta1: float | None = None
        with gui.add_folder("Export"):
            self.export_zip = gui.add_button("Export zip (refs.csv, plan.csv, refs.json)", icon=viser.Icon.FILE_ZIP)
            self.export_refs = gui.add_button("Export refs.csv", icon=viser.Icon.FILE_SPREADSHEET)
            self.export_message = gui.add_markdown("")
        with gui.add_folder("Design file"):
            self.save = gui.add_button("Save design", icon=viser.Icon.DEVICE_FLOPPY)
            self.load = gui.add_upload_button("Load design", icon=viser.Icon.UPLOAD, mime_type="application/json")
            self.message = gui.add_markdown("")
        with gui.add_folder("Resonance"):
            self.model = gui.add_markdown("Model δ₁, δ₂: –")
            self.use_model = gui.add_button("Use model δ₁", icon=viser.Icon.ARROW_RIGHT)
            self.chirp = gui.add_upload_button(
                "Identify δ₁ from a chirp log", icon=viser.Icon.UPLOAD, mime_type="text/csv"
            )
            self.identified_text = gui.add_markdown("Identified δ₁: – (upload a chirp log CSV)")
            self.use_identified = gui.add_button("Use identified δ₁", icon=viser.Icon.ARROW_RIGHT, disabled=True)
            empty = np.ones(2)
            self.amplitude = gui.add_uplot(
                data=(empty, empty),
                series=(up.Series(label="f [Hz]"), up.Series(label="|H|", stroke="#1f77b4")),
                title="Deflection amplitude vs frequency",
                scales={"x": {"time": False}, "y": {"auto": True}},
                axes=({"label": "f [Hz]"}, {"label": _AMPLITUDE_LABEL, "size": 84}),
                aspect=1.4,
                visible=False,
            )
        with gui.add_folder("Replay"):
            self.replay = gui.add_button("Download HTML replay", icon=viser.Icon.PLAYER_PLAY)
            self.replay_message = gui.add_markdown("A standalone page that plays the current hop offline.")
        self.export_zip.on_click(self._on_export_zip)
        self.export_refs.on_click(self._on_export_refs)
        self.save.on_click(self._on_save)
        self.load.on_upload(self._on_load)
        self.use_model.on_click(self._on_use_model)
        self.chirp.on_upload(self._on_chirp)
        self.use_identified.on_click(self._on_use_identified)
        self.replay.on_click(self._on_replay)

    # ----------------------------------------------------------------------------- callbacks

    def _on_export_zip(self, event: viser.GuiEvent[Any]) -> None:
        self.export(event.client, zipped=True)

    def _on_export_refs(self, event: viser.GuiEvent[Any]) -> None:
        self.export(event.client, zipped=False)

    def _on_save(self, event: viser.GuiEvent[Any]) -> None:
        self._send(event.client, "design.json", design_json(self.current_params()))
        self.message.content = "**Saved** design.json (the design's parameters; *Load design* reads it back)"

    def _on_use_model(self, _: viser.GuiEvent[Any]) -> None:
        self.use_model_delta1()

    def use_model_delta1(self) -> None:
        """Put the model's δ₁ at the current design's z₀ and stance into the slider (a few ms).

        Computed for the design the controls hold now: the one shown beside the button is the last computed
        design's, which a z₀ typed since does not have yet.
        """
        params = self.current_params()
        try:
            delta1 = resonance_frequencies(self.app.robot, z0=params.z0, com_x=params.stance_x).delta1
        except HopDesignerError as error:
            self.draw_model(None, None, params.z0, error=str(error))
            return
        self._use_delta1(delta1 if np.isfinite(delta1) else None)

    def _on_chirp(self, _: viser.GuiEvent[Any]) -> None:
        self.identify(self.chirp.value.name, self.chirp.value.content)

    def _on_use_identified(self, _: viser.GuiEvent[Any]) -> None:
        self._use_delta1(None if self.identified is None else self.identified.delta1.frequency)

    def _on_replay(self, event: viser.GuiEvent[Any]) -> None:
        self.download_replay(event.client)

    # ----------------------------------------------------------------------------- actions

    def current_params(self) -> HopParams:
        """The design shown by the controls (the last feasible one when they are invalid), for saving.

        A valid value typed and not yet applied is applied first (as Enter does), so the file holds what
        the boxes show.
        """
        self.app.controls.commit()
        try:
            return self.app.controls.get_params()
        except HopDesignerError:
            view = self.app.view
            if view is None:
                raise
            return view.params

    def load_design(self, name: str, content: bytes) -> bool:
        """Load a design file; on any problem show the message and change nothing. Return success.

        A file that gives some parameters only goes over the robot's default preset, as ``--params`` reads it.

        The file is refused unless every value plans on this robot's terms: :class:`HopParams`
        validation, each slider's range, z₀ and z_d within the robot's reachable CoM heights.
        """
        try:
            params = self.app.check_design(parse_design(content, self.app.default_params))
        except HopDesignerError as error:
            self.message.content = f"**Not loaded:** {name}: {error}"
            return False
        except Exception as error:  # a bug, not the file's fault: say so briefly, log the details
            traceback.print_exception(error, file=sys.stderr)
            self.message.content = f"**Not loaded:** {name}: unexpected error (details in the server's log)"
            return False
        stem = name.rsplit("/", 1)[-1].removesuffix(".json") or "loaded"
        self.app.controls.add_preset(stem, {k: v for k, v in params.to_dict().items()})
        self.app.controls.select_preset(stem)
        self.app.set_params(params)
        self.message.content = f"**Loaded** {name} (added as preset {stem!r})"
        return True

    def export(self, client: viser.ClientHandle | None, zipped: bool) -> bool:
        """Send the export of the current design (zip of the three files, or refs.csv); return success.

        The design is the controls' own: when it does not plan, nothing is exported (never the last
        feasible motion that the scene still shows as stale) and the message says why.
        """
        self.app.controls.commit()  # a value typed and not yet applied: as Enter does
        try:
            files = self.app.export_files(self.app.controls.get_params())
        except UnsafeMotion as error:  # it plans, and its file would not be what the servos should play
            text = str(error).replace(
                "raise --rate",
                f"the app exports at {self.app.full_rate_hz:g} Hz; `hop-designer export --rate` exports finer",
            )
            self.export_message.content = f"**Not exported: {text}**"
            if client is not None:
                client.add_notification(
                    "Not exported",
                    "The exported motion fails its check: see Files.",
                    color="red",
                    auto_close_seconds=10.0,
                )
            return False
        except HopDesignerError as error:
            message = f"Not exported: the current design is infeasible ({error})"
            self.export_message.content = f"**{message}**"
            if client is not None:
                client.add_notification(
                    "Not exported", "The design is infeasible: see the status.", color="red", auto_close_seconds=10.0
                )
            return False
        if zipped:
            self._send(client, "hop_export.zip", zip_files(files))
        else:
            self._send(client, "refs.csv", files["refs.csv"])
        self.export_message.content = "Exported " + (", ".join(files) + " (zip)" if zipped else "refs.csv")
        return True

    def download_replay(self, client: viser.ClientHandle | None) -> bool:
        """Send the standalone HTML replay of the shown design; return success (none while it is stale)."""
        view = self.app.view
        if view is None:
            self.replay_message.content = "Nothing to replay yet."
            return False
        if self.app.stale:  # as the export: never the last feasible motion in place of the design
            self.replay_message.content = (
                "**Not recorded:** the current design is infeasible; the scene shows the last feasible motion "
                "(stale), which is not this design (see the status)"
            )
            return False
        self.replay_message.content = "Recording the replay…"
        urdf, simulated = self.app.replay_state(view)
        content = replay_html(
            view,
            self.app.robot,
            urdf,
            simulated=simulated,
            camera=self.app.camera,
            see_through=self.app.scene.see_through,
        )
        self._send(client, "hop_replay.html", content)
        self.replay_message.content = f"Replay: {len(content) / 1e6:.1f} MB, {view.duration:.2f} s of motion."
        return True

    def draw_model(self, delta1: float | None, delta2: float | None, z0: float, error: str = "") -> None:
        """Show the model's δ₁, δ₂ at the design's z₀ [m] (or why they are not available)."""
        self.model_delta1 = delta1 if delta1 is not None and np.isfinite(delta1) else None
        if error:
            self.model.content = f"Model δ₁, δ₂ at z₀ = {z0:.3f} m: – ({error})"
        else:
            self.model.content = (
                f"Model δ₁ = {fmt(delta1, 'Hz')}, δ₂ = {fmt(delta2, 'Hz')} (feet clamped, z₀ = {z0:.3f} m)"
            )

    def identify(self, name: str, content: bytes) -> bool:
        """Identify δ₁ from an uploaded chirp log; show it and its amplitude plot. Return success."""
        if len(content) > MAX_LOG_BYTES:
            self.identified_text.content = f"**Not identified:** {name} is larger than {MAX_LOG_BYTES} bytes"
            return False
        try:
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "chirp.csv"
                path.write_bytes(content)
                result = identify_resonance(read_chirp_log(path))
        except (HopDesignerError, UnicodeDecodeError) as error:
            self.identified_text.content = f"**Not identified:** {name}: {error}"
            return False
        self.identified = result
        d1 = result.delta1
        lines = [f"Identified δ₁ = {d1.frequency:.4f} ± {d1.uncertainty:.4f} Hz from {name}"]
        if result.delta2 is not None:
            lines.append(f"δ₂ = {result.delta2.frequency:.4f} Hz")
        lines.extend(f"- {w}" for w in result.warnings)
        self.identified_text.content = "\n\n".join(lines)
        self.use_identified.disabled = False
        response = result.response
        step = max(1, int(np.ceil(len(response.frequency) / _MAX_POINTS)))
        f = response.frequency[::step]
        amplitude = response.amplitude[::step]
        keep = f > 0
        f, columns = f[keep], [amplitude[keep, j] for j in range(min(amplitude.shape[1], len(_COLORS)))]
        top = max((float(np.nanmax(c)) for c in columns if c.size and np.isfinite(c).any()), default=1.0)
        # The identified δ₁ as a vertical line: an extra series with two points at δ₁ (0 and the top).
        k = int(np.searchsorted(f, d1.frequency))
        f_out = np.insert(f, k, [d1.frequency, d1.frequency])
        marker = np.full(len(f_out), np.nan)
        marker[k], marker[k + 1] = 0.0, top
        self.amplitude.series = (
            up.Series(label="f [Hz]"),
            *(up.Series(label=joint, stroke=c) for joint, c in zip(response.joint_names, _COLORS, strict=False)),
            up.Series(label=f"δ₁ = {d1.frequency:.3f} Hz", stroke="#000", width=1.5, dash=(6.0, 4.0)),
        )
        self.amplitude.scales = {"x": {"time": False}, "y": {"auto": False, "range": (0.0, 1.05 * top)}}
        self.amplitude.data = (
            f_out,
            *(np.insert(c, k, [c[min(k, len(c) - 1)]] * 2) for c in columns),
            marker,
        )
        self.amplitude.visible = True
        return True

    def _use_delta1(self, value: float | None) -> None:
        if value is None:
            return
        params = self.current_params()
        derive = "T_f" if params.derive == "delta_1" else params.derive
        try:
            new = params.replace(delta_1=round(float(value), 4), derive=derive)
        except HopDesignerError as error:
            self.identified_text.content = f"**Not used:** {error}"
            return
        self.app.set_params(new)

    def _on_load(self, event: viser.GuiEvent[Any]) -> None:
        upload = self.load.value
        self.load_design(upload.name, upload.content)

    def _send(self, client: viser.ClientHandle | None, name: str, content: bytes) -> None:
        """Send a download to the client that clicked (kept in :attr:`downloads` for tests)."""
        self.downloads.append((name, content))
        del self.downloads[:-20]
        if client is not None:
            client.send_file_download(name, content, save_immediately=True)
