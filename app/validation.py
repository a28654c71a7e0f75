"""Checks before anything changes: designs, and every message a client sends.

A design is checked against what the GUI can show and the robot can do (:func:`check_design`); a
client's message against the control it is for (:class:`MessageGuard`).
"""

from __future__ import annotations

import inspect
import math
import sys
import threading
from collections.abc import Callable, Mapping
from typing import Any

import viser

from app.specs import SliderSpec
from app.symbols import SYMBOLS, UNITS
from core import HopDesignerError, HopParams, InvalidParameter
from core.resonance.chirp_log import MAX_LOG_BYTES

__all__ = [
    "MAX_MESSAGE_BYTES",
    "MAX_UPLOAD_BYTES",
    "MessageGuard",
    "bounded_server",
    "check_client_value",
    "check_design",
]

#: The GUI's symbols of the fields (its own messages use z₀, δ₁).


def check_design(params: HopParams, robot: Any, specs: Mapping[str, SliderSpec], hops_range: tuple[int, int]) -> None:
    """Refuse a design the GUI cannot show or the robot cannot reach.

    Args:
        params: The design (already validated by :class:`HopParams`).
        robot: The robot (``robot.load``): z₀ and z_d must be reachable CoM heights at the design's x0.
        specs: The sliders' specifications (key → range); every slider value must lie in its range.
        hops_range: The hops slider's range (lowest, highest).

    Raises:
        InvalidParameter: Naming the field, its value and the bound it breaks.
    """
    for key, spec in specs.items():
        value = float(getattr(params, key))
        if not spec.low <= value <= spec.high:
            unit = UNITS.get(key, "")
            raise InvalidParameter(
                f"{SYMBOLS.get(key, key)} = {value:g} {unit} is outside the slider's range [{spec.low:g}, {spec.high:g}] {unit}"
            )
    low, high = hops_range
    if not low <= params.hops <= high:
        raise InvalidParameter(f"hops = {params.hops} is outside the slider's range [{low}, {high}]")
    where = f"x = {params.stance_x:g} m (x0 derived)" if params.x0 is None else f"x0 = {params.x0:g} m"
    try:
        z_min, z_max = (float(z) for z in robot.reachable_com_z(com_x=params.stance_x))
    except HopDesignerError as error:
        raise InvalidParameter(f"{where}: no reachable CoM height there ({error})") from None
    for key in ("z0", "z_d"):
        if key == params.derive:
            continue
        value = float(getattr(params, key))
        if not z_min <= value <= z_max:
            raise InvalidParameter(
                f"{SYMBOLS.get(key, key)} = {value:g} m is outside the robot's reachable CoM heights "
                f"[{z_min:.3f}, {z_max:.3f}] m at {where}"
            )


# --------------------------------------------------------------------------- client messages

#: Largest websocket message a client may send [bytes] (viser's upload parts are 512 kB; viser
#: itself allows 50 MB, which a single message then holds in memory).
MAX_MESSAGE_BYTES = 4 * 1024 * 1024
#: Largest file a client may upload [bytes] (the chirp log limit; design files are far smaller).
MAX_UPLOAD_BYTES = MAX_LOG_BYTES


def check_client_value(handle: Any, updates: Mapping[str, Any]) -> str:
    """Why a client's update of a GUI control is invalid, or "" when it may be applied.

    A client may only change a control's ``value``: a dropdown's to one of its options, a slider's
    or number's to a finite number (its range is the control's own concern: a typed value outside
    it is reverted with a message), a checkbox's to a bool, text to a string of at most 10,000
    characters, a button's to a bool.

    Args:
        handle: The viser GUI handle the update is for.
        updates: The message's property updates.
    """
    other = sorted(set(updates) - {"value"})
    if other:
        return f"a client may only change a control's value, not {', '.join(other)}"
    if "value" not in updates:
        return ""
    value = updates["value"]
    current = handle.value
    label = getattr(handle, "label", "?")
    if isinstance(handle, viser.GuiDropdownHandle):
        options = tuple(handle.options)
        if not isinstance(value, str) or value not in options:
            shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:60] + "..."
            return f"{label!r} = {shown} is not one of its options {list(options)}"
        return ""
    if isinstance(current, bool):
        return "" if isinstance(value, bool) else f"{label!r} expects true or false, got {type(value).__name__}"
    if isinstance(current, int | float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"{label!r} expects a number, got {type(value).__name__}"
        if not math.isfinite(float(value)) or abs(float(value)) > 1e15:
            return f"{label!r} = {value!r} is not a finite number of sensible size"
        return ""
    if isinstance(current, str):
        if not isinstance(value, str) or len(value) > 10_000:
            return f"{label!r} expects a text of at most 10000 characters"
        return ""
    return f"{label!r} cannot be set by a client"


class MessageGuard:
    """Checks every GUI update and upload a client sends before viser applies it.

    Installed on a server's GUI (:meth:`install`): an invalid update is dropped (the controls and
    the shared design stay as they were) and logged once per control and reason on stderr; an
    upload larger than :data:`MAX_UPLOAD_BYTES` is refused before any part is buffered.

    viser 1.1 has no public hook for this, so the guard wraps the handlers it registered with its
    websocket interface (``tests/test_fuzz_inputs.py`` fails if a viser upgrade changes them).
    """

    def __init__(self, gui: viser.GuiApi, log: Callable[[str], None] | None = None) -> None:
        self._gui = gui
        self._logged: set[str] = set()
        self._log = log if log is not None else (lambda line: print(line, file=sys.stderr, flush=True))
        self.dropped = 0

    def _drop(self, reason: str) -> None:
        self.dropped += 1
        if reason not in self._logged:
            self._logged.add(reason)
            self._log(f"hop-designer: dropped a client message: {reason} (such messages are dropped, logged once)")

    def install(self) -> MessageGuard:
        """Wrap the GUI-update and upload-start handlers of viser's websocket interface; return self."""
        from viser import _messages

        interface = self._gui._websock_interface
        handlers = interface._incoming_handlers
        for message_type, check in (
            (_messages.GuiUpdateMessage, self._check_update),
            (_messages.FileTransferStartUpload, self._check_upload),
        ):
            originals = list(handlers.get(message_type, []))
            if not originals:
                raise RuntimeError(f"viser registered no handler for {message_type.__name__}: the guard cannot work")
            handlers[message_type] = [self._wrap(original, check) for original in originals]
        return self

    def _wrap(self, original: Callable[..., Any], check: Callable[[Any], str]) -> Callable[..., Any]:
        async def guarded(client_id: Any, message: Any) -> None:
            try:
                reason = check(message)
            except Exception as error:  # a message the checks cannot even read is invalid
                reason = f"unreadable message ({type(error).__name__})"
            if reason:
                self._drop(reason)
                return
            result = original(client_id, message)
            if inspect.isawaitable(result):
                await result

        return guarded

    def _check_update(self, message: Any) -> str:
        handle = self._gui._gui_input_handle_from_uuid.get(message.uuid)
        if handle is None:
            return ""  # viser ignores updates of unknown controls itself
        updates = message.updates
        if not isinstance(updates, Mapping):
            return "a GUI update that is not a mapping"
        return check_client_value(handle, updates)

    def _check_upload(self, message: Any) -> str:
        size = message.size_bytes
        if isinstance(size, bool) or not isinstance(size, int) or not 0 <= size <= MAX_UPLOAD_BYTES:
            return f"an upload of {size!r} bytes (at most {MAX_UPLOAD_BYTES} bytes)"
        return ""


def bounded_server(host: str, port: int, **kwargs: Any) -> viser.ViserServer:
    """A :class:`viser.ViserServer` whose websocket refuses client messages over :data:`MAX_MESSAGE_BYTES`.

    viser passes ``max_size`` = 50 MB to ``websockets.asyncio.server.serve``; while the server starts,
    ``serve`` is given :data:`MAX_MESSAGE_BYTES` instead, so that a larger frame closes the connection
    (code 1009) before its payload is read.
    """
    import websockets.asyncio.server as ws_server

    original = ws_server.serve

    class _BoundedServe(original):  # type: ignore[misc, valid-type]
        def __init__(self, *args: Any, **options: Any) -> None:
            options["max_size"] = MAX_MESSAGE_BYTES
            super().__init__(*args, **options)

    with _SERVE_LOCK:
        ws_server.serve = _BoundedServe  # type: ignore[misc]
        try:
            return viser.ViserServer(host=host, port=port, **kwargs)
        finally:
            ws_server.serve = original  # type: ignore[misc]


_SERVE_LOCK = threading.Lock()
