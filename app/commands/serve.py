"""``hop-designer serve``: the web app (the default command)."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from types import FrameType

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "serve"
HELP = "Serve the web hop designer (the default when no command is given)."

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--host``, ``--port``, ``--robot`` and ``--preset``."""
    parser.add_argument(
        "--host", default=DEFAULT_HOST, help=f"interface to bind (default {DEFAULT_HOST}; 0.0.0.0 for all)"
    )
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; the next free one if taken)"
    )
    parser.add_argument(
        "--robot", default=None, help="robot description name or robot.toml path (default compliant_biped)"
    )
    parser.add_argument("--preset", default="default", help="initial preset (default, paper, non-resonant, ...)")


def run(args: argparse.Namespace) -> int:
    """Start the server and the app, print the URL, and serve until Ctrl-C.

    Returns:
        0 after Ctrl-C.
    """
    import viser

    from app.server import DEFAULT_ROBOT, App

    started = time.perf_counter()
    server = viser.ViserServer(host=args.host, port=args.port, verbose=False)
    port = server.get_port()
    try:
        app = App(server, robot_name=args.robot or DEFAULT_ROBOT, preset=args.preset)
    except BaseException:
        server.stop()
        raise
    if args.port != 0 and port != args.port:
        print(f"hop-designer: port {args.port} is taken; using port {port}", file=sys.stderr)
    host = "127.0.0.1" if args.host in ("127.0.0.1", "localhost") else args.host
    signal.signal(signal.SIGTERM, _interrupt)  # before "ready": a caller may stop us as soon as it reads it
    print(f"Hop Designer ready at http://{host}:{port} ({time.perf_counter() - started:.2f} s)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
        server.stop()
    return 0


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt
