"""An export killed at a random moment leaves the old complete set or the new complete set, never a mix.

A forked writer process exports two different designs into one directory in a loop; it is killed with
SIGKILL at a random moment, and the directory must then hold exactly one of the two sets (which
``load_export`` reads, its SHA-256 matching). ``-m slow`` runs 200 kills on the atomic exchange and 50
on the two-rename fallback; the default run does 50.
"""

from __future__ import annotations

import multiprocessing
import os
import random
import signal
import time
from pathlib import Path
from typing import Any

import pytest

import core.export_write as export
import robot
from core.defaults import design_params
from core.export import load_export, render_export, write_export
from core.pipeline import design_hop


def _writer(sets: list[dict[str, bytes]], out: Path, fallback: bool, ready: Any) -> None:
    """Export the two sets into ``out`` in turn, forever (in a forked child, until it is killed)."""
    if fallback:
        export._RENAMEAT2 = None
    export.write_export(out, sets[1])
    ready.set()
    k = 0
    while True:
        export.write_export(out, sets[k % 2])
        k += 1


@pytest.fixture(scope="module")
def two_sets(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    biped = robot.load("compliant_biped")
    folders = []
    for hops in (1, 2):
        d = design_hop(design_params(biped, "default", None, [f"hops={hops}"]), biped, rate_hz=100.0)
        folder = tmp_path_factory.mktemp(f"set{hops}")
        for name, content in render_export(d.plan, d.refs, d.dynamics, biped, version="kill").items():
            (folder / name).write_bytes(content)
        folders.append(folder)
    return folders[0], folders[1]


def _kill_once(sets: tuple[Path, Path], out: Path, mode: str, delay: float) -> str:
    contents = [{p.name: p.read_bytes() for p in folder.iterdir()} for folder in sets]
    context = multiprocessing.get_context("fork")  # the child needs no imports: a kill every few ms
    ready = context.Event()
    process = context.Process(target=_writer, args=(contents, out, mode == "fallback", ready), daemon=True)
    process.start()
    assert ready.wait(10.0)
    time.sleep(delay)
    assert process.pid is not None
    os.kill(process.pid, signal.SIGKILL)
    process.join()
    if mode == "fallback":  # a kill between the two renames: the next export puts the old set back
        export._recover(out.absolute())
    found = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert found in contents, sorted(found)
    load_export(out)  # the SHA-256 in refs.json matches the CSVs
    return "first" if found == contents[0] else "second"


def _kills(sets: tuple[Path, Path], tmp_path: Path, mode: str, count: int) -> dict[str, int]:
    rng = random.Random(13)
    out = tmp_path / "out"
    seen = {"first": 0, "second": 0}
    for _ in range(count):
        seen[_kill_once(sets, out, mode, rng.uniform(0.0, 0.03))] += 1
    write_export(out, {p.name: p.read_bytes() for p in sets[0].iterdir()})  # the next export cleans up
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], sorted(p.name for p in tmp_path.iterdir())
    return seen


def test_a_killed_export_leaves_one_complete_set(two_sets: tuple[Path, Path], tmp_path: Path) -> None:
    seen = _kills(two_sets, tmp_path, "exchange", 50)
    assert sum(seen.values()) == 50 and min(seen.values()) > 0, seen  # the kills hit both states


@pytest.mark.slow
def test_many_kills_leave_one_complete_set_each(two_sets: tuple[Path, Path], tmp_path: Path) -> None:
    seen = _kills(two_sets, tmp_path / "exchange", "exchange", 200)
    assert sum(seen.values()) == 200 and min(seen.values()) > 0, seen
    fallback = _kills(two_sets, tmp_path / "fallback", "fallback", 50)
    assert sum(fallback.values()) == 50 and min(fallback.values()) > 0, fallback
