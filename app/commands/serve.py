"""``hop-designer serve``: the web app (the default command)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time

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
    stop = threading.Event()
    # Installed before "ready": a caller may stop us as soon as it reads the line. The handler only sets
    # the event, so SIGTERM cannot interrupt the shutdown itself.
    signal.signal(signal.SIGTERM, lambda _signum, _frame: stop.set())
    try:
        print(f"Hop Designer ready at http://{host}:{port} ({time.perf_counter() - started:.2f} s)", flush=True)
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:  # Ctrl-C
        pass
    finally:
        app.stop()
        server.stop()
    return 0
