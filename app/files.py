"""The Files tab: export (zip, refs.csv), save and load the design, resonance, standalone HTML replay."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import viser

from core import HopDesignerError, HopParams, InvalidParameter

if TYPE_CHECKING:
    from app.server import App

__all__ = ["DESIGN_FORMAT", "Files", "parse_design"]

#: Version tag written in saved design files.
DESIGN_FORMAT = "hop-designer-design/1"
_MAX_UPLOAD = 1_000_000  # bytes


def parse_design(content: bytes, base: HopParams) -> HopParams:
    """Read a saved design file (JSON: the parameters, or ``{"params": {...}}``) on top of ``base``.

    Raises:
        InvalidParameter: When the file is not UTF-8 JSON, not an object, has unknown keys or bad values.
    """
    if len(content) > _MAX_UPLOAD:
        raise InvalidParameter(f"design file of {len(content)} bytes is larger than {_MAX_UPLOAD} bytes")
    try:
        data = json.loads(content.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InvalidParameter(f"design file is not valid JSON: {error}") from None
    if isinstance(data, dict) and "params" in data:
        data = data["params"]
    if not isinstance(data, dict):
        raise InvalidParameter(f"design file must hold a JSON object of parameters, got {type(data).__name__}")
    try:
        return HopParams.from_dict(data, base=base)
    except TypeError as error:  # e.g. a list where a number belongs, caught by dataclasses.replace
        raise InvalidParameter(f"design file has a bad value: {error}") from None


def design_json(params: HopParams) -> bytes:
    """The saved-design file of ``params`` (UTF-8 JSON)."""
    return (json.dumps({"format": DESIGN_FORMAT, "params": params.to_dict()}, indent=2) + "\n").encode("utf-8")


class Files:
    """The Files tab's buttons and their messages.

    Args:
        gui: Where to add them.
        app: The app (its current design, robot and controls).
    """

    def __init__(self, gui: viser.GuiApi, app: App) -> None:
        self.app = app
        self.downloads: list[tuple[str, bytes]] = []
        with gui.add_folder("Design file"):
            self.save = gui.add_button("Save design", icon=viser.Icon.DEVICE_FLOPPY)
            self.load = gui.add_upload_button("Load design", icon=viser.Icon.UPLOAD, mime_type="application/json")
            self.message = gui.add_markdown("")
        self.save.on_click(lambda event: self._send(event.client, "design.json", design_json(self.current_params())))
        self.load.on_upload(self._on_load)

    # ----------------------------------------------------------------------------- actions

    def current_params(self) -> HopParams:
        """The design shown by the controls (the last feasible one when they are invalid)."""
        try:
            return self.app.controls.get_params()
        except HopDesignerError:
            view = self.app.view
            if view is None:
                raise
            return view.params

    def load_design(self, name: str, content: bytes) -> bool:
        """Load a design file; on any problem show the message and change nothing. Return success."""
        try:
            params = parse_design(content, self.app.base)
        except HopDesignerError as error:
            self.message.content = f"**Not loaded:** {name}: {error}"
            return False
        stem = name.rsplit("/", 1)[-1].removesuffix(".json") or "loaded"
        self.app.controls.add_preset(stem, {k: v for k, v in params.to_dict().items()})
        self.app.controls.select_preset(stem)
        self.app.set_params(params)
        self.message.content = f"**Loaded** {name} (added as preset {stem!r})"
        return True

    def _on_load(self, event: viser.GuiEvent[Any]) -> None:
        upload = self.load.value
        self.load_design(upload.name, upload.content)

    def _send(self, client: viser.ClientHandle | None, name: str, content: bytes) -> None:
        """Send a download to the client that clicked (kept in :attr:`downloads` for tests)."""
        self.downloads.append((name, content))
        del self.downloads[:-20]
        if client is not None:
            client.send_file_download(name, content, save_immediately=True)
