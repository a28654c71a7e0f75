"""``hop-designer serve``: the web app (the default command)."""

from __future__ import annotations

import argparse
import ipaddress
import re
import signal
import socket
import sys
import threading
import time

from core.plan.params import parse_whole
from robot.errors import InvalidParameter

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "serve"
HELP = "Serve the web hop designer (the default when no command is given)."

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


#: Longest a host name may take to resolve before the command gives up [s].
RESOLVE_TIMEOUT = 3.0


def _port(text: str) -> int:
    try:
        port = parse_whole(text, "port")
    except InvalidParameter as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port = {port} is outside [0, 65535] (0: any free port)")
    return port


def check_host(host: str, port: int) -> None:
    """Refuse a host the server cannot bind, at once (viser itself would hang or retry forever).

    An IP address must be one of this machine's (a test bind on it, port 0); a name must resolve
    within :data:`RESOLVE_TIMEOUT`.

    Raises:
        InvalidParameter: Naming the host and why.
    """
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        if re.fullmatch(r"[0-9.]+", host) or not re.fullmatch(r"[A-Za-z0-9.-]{1,253}", host):
            raise InvalidParameter(f"--host {host!r} is neither an IP address nor a host name") from None
        found: list[str] = []
        resolver = threading.Thread(target=lambda: found.extend(_resolve(host)), daemon=True)
        resolver.start()
        resolver.join(RESOLVE_TIMEOUT)
        if not found:
            raise InvalidParameter(f"--host {host!r} does not resolve (within {RESOLVE_TIMEOUT:g} s)") from None
        address = ipaddress.ip_address(found[0])
    family = socket.AF_INET6 if address.version == 6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((str(address), 0))
        except OSError as error:
            raise InvalidParameter(f"--host {host}: cannot listen there ({error.strerror})") from None


def _resolve(host: str) -> list[str]:
    try:
        return [str(info[4][0]) for info in socket.getaddrinfo(host, None, proto=socket.IPPROTO_TCP)]
    except OSError:
        return []


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--host``, ``--port``, ``--robot`` and ``--preset``."""
    parser.add_argument(
        "--host", default=DEFAULT_HOST, help=f"interface to bind (default {DEFAULT_HOST}; 0.0.0.0 for all)"
    )
    parser.add_argument(
        "--port", type=_port, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; the next free one if taken)"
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
    check_host(args.host, args.port)
    from app.server import DEFAULT_ROBOT, App
    from app.validation import bounded_server

    started = time.perf_counter()
    server = bounded_server(args.host, args.port, verbose=False)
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
