"""Enter in the design form commits what was typed, without viser's echo of the submit to every browser.

viser 1.1 answers each form submit (``GuiFormSubmitMessage``, sent by the browser on Enter) by firing the
form's callbacks and broadcasting the message back to every client, so that a titled form clears its
"unsaved" mark. Its browser side treats that message as a scene message: it queues it, and everything
after it, behind a redraw of the 3D view. In software WebGL (this machine's Chromium, no GPU) that redraw
takes 0.2-0.8 s, during which the new status cannot show. The app's form has no title, hence no mark to
clear: :func:`commit_without_echo` fires the form's commit alone.

viser 1.1 has no public hook for this, so the handler it registered with its websocket interface is
replaced for this one form (others keep viser's handling); ``tests/test_app_headless.py`` fails if a
viser upgrade changes that interface.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

import viser

__all__ = ["commit_without_echo"]


def commit_without_echo(
    gui: viser.GuiApi,
    form: viser.GuiFormHandle,
    commit: Callable[[], None],
    on_error: Callable[[BaseException], None],
) -> None:
    """Call ``commit()`` (in a worker thread of the event loop) when a browser submits ``form``, and echo nothing.

    Args:
        gui: The server's GUI (``server.gui``).
        form: The form whose submits are handled here.
        commit: What a submit does.
        on_error: Called with an exception ``commit`` raised.

    Raises:
        RuntimeError: When viser registered no handler for form submits (its interface changed).
    """
    from viser import _messages

    handlers = gui._websock_interface._incoming_handlers
    message_type = _messages.GuiFormSubmitMessage
    originals = list(handlers.get(message_type, []))
    if not originals:
        raise RuntimeError("viser registered no handler for GuiFormSubmitMessage: Enter would not commit")
    uuid = form._impl.uuid

    def run() -> None:
        try:
            commit()
        except Exception as error:  # the app reports it; the event loop carries on
            on_error(error)

    async def submitted(client_id: Any, message: Any) -> None:
        if getattr(message, "uuid", None) != uuid:
            for original in originals:
                result = original(client_id, message)
                if asyncio.iscoroutine(result):
                    await result
            return
        asyncio.get_running_loop().run_in_executor(None, run)

    handlers[message_type] = [submitted]
