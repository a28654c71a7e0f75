"""The README's command examples print what the tools print (so the docs cannot drift)."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from app.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def _examples() -> list[tuple[list[str], list[str]]]:
    """Each indented ``$ hop-designer ...`` block: its arguments and its expected output lines."""
    blocks: list[tuple[list[str], list[str]]] = []
    lines = README.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if line.startswith("    $ hop-designer "):
            expected = []
            for following in lines[i + 1 :]:
                if not following.startswith("    ") or following.startswith("    $ "):
                    break
                expected.append(following[4:])
            blocks.append((shlex.split(line[len("    $ hop-designer ") :]), expected))
    return blocks


EXAMPLES = _examples()


def test_the_readme_has_command_examples() -> None:
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize(("args", "expected"), EXAMPLES, ids=[" ".join(a[:1]) for a, _ in EXAMPLES])
def test_readme_example_output_is_what_the_command_prints(
    args: list[str], expected: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = README.parent
    args = [
        str(tmp_path / Path(a).name) if a.endswith(".png") else str(root / a) if (root / a).is_file() else a
        for a in args
    ]
    assert main(args) == 0
    printed = capsys.readouterr().out.replace(str(root) + "/", "").splitlines()
    position = 0
    for line in expected:
        if line == "...":
            continue
        assert line in printed[position:], f"README line not printed (in order): {line!r}"
        position = printed.index(line, position) + 1
