"""``hop-designer serve`` (and ``hop-designer`` alone): host, port and its fall-back, robot, preset, stop.

The command runs in this process (its SIGTERM handler stops it) so that the app it started can be inspected;
the robot is a copy of the bundled one given by its robot.toml path (TALOS in the app: test_talos.py).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import app.commands.serve as serve
import app.server
from app.cli import main

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.2"  # a loopback address other than the default 127.0.0.1 (Linux routes all of 127/8 to lo)


def _free_port(host: str) -> int:
    with socket.socket() as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def _accepts(host: str, port: int) -> bool:
    with socket.socket() as client:
        client.settimeout(2.0)
        return client.connect_ex((host, port)) == 0


@pytest.fixture
def restore_sigterm() -> Iterator[None]:
    handler = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, handler)


def test_hop_designer_alone_serves_the_default_robot_and_preset_on_localhost_8080(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    seen: list[argparse.Namespace] = []

    def run(args: argparse.Namespace) -> int:
        seen.append(args)
        return 0

    monkeypatch.setattr(serve, "run", run)
    assert main([]) == 0
    assert main(["--port", "9000"]) == 0  # options alone also mean serve
    assert [(a.command, a.host, a.port, a.robot, a.preset) for a in seen] == [
        ("serve", "127.0.0.1", 8080, None, "default"),
        ("serve", "127.0.0.1", 9000, None, "default"),
    ]


def test_serve_honours_host_robot_preset_falls_back_to_the_next_port_and_stops_on_sigterm(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], restore_sigterm: None, tmp_path: Path
) -> None:
    description = shutil.copytree(ROOT / "robot" / "compliant_biped", tmp_path / "mine") / "robot.toml"
    started: list[app.server.App] = []
    facts: dict[str, Any] = {}

    class Inspected(app.server.App):
        """The app as serve starts it; once its first design is drawn, look at it and send SIGTERM."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            started.append(self)
            threading.Thread(target=self._inspect_then_stop, daemon=True).start()

        def _inspect_then_stop(self) -> None:
            try:
                facts["idle"] = self.wait_idle(60.0)
                port = self.server.get_port()
                facts["port"] = port
                facts["served here"] = _accepts(HOST, port)
                facts["served on 127.0.0.1"] = _accepts("127.0.0.1", port)
                facts["params"] = self.controls.get_params()
                facts["level"] = self.status.state.level
            finally:
                os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(app.server, "App", Inspected)
    taken = _free_port(HOST)
    with socket.socket() as occupant:
        occupant.bind((HOST, taken))
        occupant.listen()
        status = main(
            ["serve", "--host", HOST, "--port", str(taken), "--robot", str(description), "--preset", "non-resonant"]
        )
    assert status == 0
    (application,) = started
    port = facts["port"]
    assert port != taken and facts["idle"]
    out, err = capsys.readouterr()
    assert f"hop-designer: port {taken} is taken; using port {port}\n" in err
    ready = [line for line in out.splitlines() if line.startswith("Hop Designer ready at ")]
    assert len(ready) == 1 and ready[0].startswith(f"Hop Designer ready at http://{HOST}:{port} ("), out
    assert facts["served here"] and not facts["served on 127.0.0.1"]  # bound to --host only
    assert application.robot.description_path == description  # --robot: the given description
    assert application.controls.preset.value == "non-resonant"
    assert facts["params"] == application.controls.preset_params("non-resonant")
    assert facts["params"].delta_1 != application.controls.preset_params("default").delta_1
    assert facts["level"] != "infeasible"  # the preset plans (it may exceed limits)
    # After SIGTERM: the app's threads and the server are stopped, the port is free again.
    assert not _accepts(HOST, port)
    assert not application.threads_alive


def test_an_unknown_preset_stops_the_server_and_says_which_exist(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["serve", "--port", "0", "--preset", "bogus"]) == 2
    assert capsys.readouterr().err == (
        "hop-designer serve: unknown preset 'bogus'; valid presets: paper, default, paper-model, non-resonant\n"
    )
