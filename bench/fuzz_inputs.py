"""Fuzz: random designs (hypothesis) and random files through the command line; print the counts.

    .venv/bin/python bench/fuzz_inputs.py [--designs 10000] [--files 1200] [--seed 13]

* Designs: hypothesis draws parameters (mostly near the feasible region, one in eight with a wild
  field: NaN, inf, huge, wrong types), each planned at 50 or 100 Hz. A refusal must be a
  ``HopDesignerError``; a design that plans is rendered and run through the independent motion
  check (:func:`core.export_check.verify_export`), as ``check`` and ``export`` do: "feasible" is a
  design that passes both (exit 0); one the check refuses exits 2 there. Every 50th feasible
  design is re-run through ``hop-designer check --params`` and must exit 0 with the check passed.
* Files: mutated robot descriptions (robot.toml and URDF), chirp logs and design files, each run
  through ``hop-designer check`` / ``identify`` in this process with stdout and stderr captured at
  the file-descriptor level (so urdfdom's or LAPACK's own output counts too). Exit 0 or 2 is
  fine; exit 3 (a bug), an exception escaping ``main`` or "Traceback" in the output is a crash.

The counts go into the README ("Robustness").
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import random
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robot  # noqa: E402
from app.cli import main  # noqa: E402
from core import HopDesignerError, HopParams  # noqa: E402
from core.export import render_export  # noqa: E402
from core.export_check import verify_export  # noqa: E402
from core.pipeline import design_hop  # noqa: E402
from core.plan.robot_presets import for_robot  # noqa: E402

WILD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.text(max_size=5),
    st.none(),
    st.booleans(),
)


def _near(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(low, high)


NEAR = st.fixed_dictionaries(
    {
        "z0": _near(0.37, 0.435),
        "z_d": _near(0.34, 0.42),
        "v_m": st.one_of(st.just(0.0), _near(0.0, 0.02)),
        "t_mx": _near(0.3, 0.7),
        "T_f": _near(0.01, 0.2),
        "delta_1": _near(0.8, 1.3),
        "hops": st.integers(1, 4),
        "derive": st.sampled_from(["T_f", "T_f", "T_f", "z_d", "delta_1"]),
        "x0": _near(-0.02, 0.02),
        "t_rest": _near(0.0, 1.0),
        "t_startup": st.one_of(st.none(), st.none(), _near(0.3, 2.0)),
        "t_landing": st.one_of(st.none(), st.none(), _near(0.3, 2.0)),
        "swing_height": st.one_of(st.none(), st.none(), _near(0.0, 0.02)),
    },
    optional={"L_y": st.lists(st.tuples(st.floats(0, 10), st.floats(-0.5, 0.5)), max_size=3)},
)


@st.composite
def designs(draw: st.DrawFn) -> dict[str, Any]:
    """A design near the feasible region; one in eight with one field replaced by a wild value."""
    values = draw(NEAR)
    if "L_y" in values:
        values["L_y_mode"] = "given"  # designated knots (the default mode designs L_y itself)
    if draw(st.integers(0, 7)) == 0:
        values[draw(st.sampled_from(sorted(values)))] = draw(WILD)
    return values


def fuzz_designs(count: int, seed: int) -> Counter[str]:
    """Plan ``count`` hypothesis designs; count refusals, feasible results and problems."""
    biped = robot.load("compliant_biped")
    base = for_robot(HopParams(), biped)
    counts: Counter[str] = Counter()
    rng = random.Random(seed)

    @settings(
        max_examples=count,
        database=None,
        deadline=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )
    @given(designs())
    def one(values: dict[str, Any]) -> None:
        counts["designs"] += 1
        rate = rng.choice((50.0, 100.0))
        try:
            params = for_robot(HopParams.from_dict(values, base=base), biped)
            design = design_hop(params, biped, rate_hz=rate)
        except HopDesignerError:
            counts["refused"] += 1
            return
        except Exception as error:
            counts["crash"] += 1
            print(f"CRASH {type(error).__name__}: {error} for {values!r}", file=sys.stderr)
            return
        counts["planned"] += 1
        files = render_export(design.plan, design.refs, design.dynamics, biped, version="fuzz")
        try:
            verify_export(design.refs, design.dynamics, biped, files)
        except HopDesignerError as error:  # `check` and `export` exit 2 with this message
            counts["planned, refused by the independent check"] += 1
            print(f"refused by the check at {rate:g} Hz: {str(error)[:160]}", file=sys.stderr)
            return
        except Exception as error:
            counts["crash"] += 1
            print(f"CRASH in the check {type(error).__name__}: {error} for {values!r}", file=sys.stderr)
            return
        counts["feasible (planned and checked)"] += 1
        if counts["feasible (planned and checked)"] % 50 == 1:  # the command line agrees, exit 0
            path = Path(tempfile.mkdtemp()) / "design.json"
            path.write_text(json.dumps(params.to_dict()))
            status, output = _run_captured(["check", "--params", str(path), "--rate", f"{rate:g}"])
            counts["feasible re-run through `check`"] += 1
            if status != 0 or "independent motion check: passed" not in output:
                counts["feasible failing the independent check"] += 1
                print(f"UNSAFE through the CLI: {output[-300:]}", file=sys.stderr)
            shutil.rmtree(path.parent, ignore_errors=True)

    one()
    return counts


# --------------------------------------------------------------------------------------- files

POOL = (
    "nan", "inf", "-inf", "-1", "0", "1e308", "1e-320", '"x"', "[]", "{}", "1" * 400, "[" * 3000 + "]" * 3000,
    "true", '"../../../../etc/passwd"', "-0.0", "0_4", "1e999",
)  # fmt: skip
URDF_POOL = ("nan", "inf", "-1", "0", "1e308", "abc", "", "-0.02", "1e-300", "0.5 0.5", "../../../etc/passwd")


def _mutate_robot(folder: Path, rng: random.Random) -> None:
    toml, urdf = folder / "robot.toml", folder / "compliant_biped.urdf"
    for _ in range(rng.randint(1, 3)):
        if rng.random() < 0.5:
            lines = toml.read_text().splitlines()
            candidates = [i for i, line in enumerate(lines) if "=" in line and not line.lstrip().startswith("#")]
            i = rng.choice(candidates)
            key = lines[i].split("=", 1)[0]
            choice = rng.random()
            if choice < 0.8:
                lines[i] = f"{key}= {rng.choice(POOL)}"
            elif choice < 0.9:
                lines.insert(i, lines[i])  # a duplicated key
            else:
                del lines[i]
            toml.write_text("\n".join(lines) + "\n")
        else:
            text = urdf.read_text()
            choice = rng.random()
            if choice < 0.7:
                attributes = [
                    a
                    for a in ("mass value", "ixx", "iyy", "izz", "ixy", "effort", "velocity", "lower", "upper", "xyz")
                    if f'{a}="' in text or f'{a.split()[-1]}="' in text
                ]
                name = rng.choice(attributes).split()[-1]
                parts = text.split(f'{name}="')
                k = rng.randrange(1, len(parts))
                rest = parts[k].split('"', 1)
                parts[k] = rng.choice(URDF_POOL) + '"' + rest[1]
                text = f'{name}="'.join(parts)
            elif choice < 0.85:
                mesh = f'<visual><geometry><mesh filename="{rng.choice((*URDF_POOL, "file:///etc/passwd", "package://x/y.stl"))}"/></geometry></visual>'
                text = text.replace('<link name="trunk_link">', '<link name="trunk_link">' + mesh, 1)
            else:
                text = text[: rng.randrange(len(text))]
            urdf.write_text(text)


def _mutate_log(text: str, rng: random.Random) -> bytes:
    lines = text.splitlines()
    choice = rng.random()
    if choice < 0.4:
        for _ in range(rng.randint(1, 5)):
            i = rng.randrange(len(lines))
            fields = lines[i].split(",")
            fields[rng.randrange(len(fields))] = rng.choice((*POOL, "", " ", "1,2", "x" * 200000))
            lines[i] = ",".join(fields)
    elif choice < 0.5:
        lines = lines[: rng.randrange(1, len(lines))]
    elif choice < 0.6:
        header = lines[0].split(",")
        header[rng.randrange(len(header))] = rng.choice(header)
        lines[0] = ",".join(header)
    elif choice < 0.7:
        column = rng.randrange(len(lines[0].split(",")))
        lines = [lines[0]] + [
            ",".join("0" if j == column else f for j, f in enumerate(row.split(","))) for row in lines[1:]
        ]
    elif choice < 0.75:
        rng.shuffle(lines)
    elif choice < 0.8:
        return text.encode("utf-16")
    elif choice < 0.85:
        return b"\xef\xbb\xbf" + text.encode()
    elif choice < 0.9:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 5000)))
    else:
        step = rng.choice((2, 7, 50))
        lines = [lines[0], *lines[1::step]]
    return ("\n".join(lines) + "\n").encode()


def _random_json(rng: random.Random, depth: int = 0) -> Any:
    kind = rng.random()
    if depth > 3 or kind < 0.4:
        return rng.choice([rng.uniform(-1, 1), 0.4, 1e308, -0.0, 10 ** rng.randint(0, 400), "x", True, None])
    if kind < 0.7:
        return [_random_json(rng, depth + 1) for _ in range(rng.randint(0, 3))]
    keys = [*HopParams.__dataclass_fields__, "params", "junk"]
    return {rng.choice(keys): _random_json(rng, depth + 1) for _ in range(rng.randint(0, 6))}


def _design_file(rng: random.Random) -> bytes:
    choice = rng.random()
    if choice < 0.6:
        values = {k: v for k, v in HopParams().to_dict().items() if k not in ("mass", "sole_x")}
        for _ in range(rng.randint(1, 3)):
            values[rng.choice(list(values))] = _random_json(rng, 2)
        return json.dumps(values).encode()
    if choice < 0.8:
        return json.dumps(_random_json(rng)).encode()
    if choice < 0.9:
        return ("[" * rng.randint(900, 200_000)).encode()
    return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 2000)))


def _run_captured(argv: list[str]) -> tuple[int | str, str]:
    """Run ``main(argv)`` with its output captured; return the status (or the escaped exception) and the output.

    Both Python's streams (``sys.stdout``/``sys.stderr``: under pytest-xdist they are not fds 1 and 2, and the
    output was lost, so that every re-run looked failed) and fds 1 and 2 (what C code writes) are captured.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    text = io.StringIO()
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            with contextlib.redirect_stdout(text), contextlib.redirect_stderr(text):
                status: int | str = main(argv)
        except SystemExit as exit_:
            status = int(str(exit_.code)) if str(exit_.code).isdigit() else str(exit_.code)
        except BaseException as error:
            status = f"escaped {type(error).__name__}: {error}"
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        sink.seek(0)
        return status, text.getvalue()[:200_000] + sink.read(200_000).decode("utf-8", "replace")


def fuzz_files(count: int, seed: int) -> Counter[str]:
    """Run ``count`` random files (a third each: descriptions, logs, design files); count the outcomes."""
    rng = random.Random(seed)
    counts: Counter[str] = Counter()
    log_text = (ROOT / "static" / "example_chirp_log.csv").read_text()
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        for i in range(count):
            kind = ("description", "log", "design")[i % 3]
            if kind == "description":
                folder = work / f"bot{i}"
                shutil.copytree(ROOT / "robot" / "compliant_biped", folder)
                _mutate_robot(folder, rng)
                argv = ["check", "--robot", str(folder / "robot.toml"), "--rate", "50", "--set", "hops=1"]
            elif kind == "log":
                path = work / f"log{i}.csv"
                path.write_bytes(_mutate_log(log_text, rng))
                argv = ["identify", str(path)]
            else:
                path = work / f"design{i}.json"
                path.write_bytes(_design_file(rng))
                argv = ["check", "--params", str(path), "--rate", "50"]
            status, output = _run_captured(argv)
            counts[f"{kind} files"] += 1
            counts[f"exit {status}" if isinstance(status, int) else "escaped"] += 1
            if status not in (0, 2) or "Traceback" in output:
                counts["crash"] += 1
                print(f"CRASH ({kind}, status {status}): {output[-400:]}", file=sys.stderr)
            if kind == "description" and status == 0 and "feasible" not in output:
                counts["description accepted without a report"] += 1
            if kind == "description":
                shutil.rmtree(folder, ignore_errors=True)
    return counts


def main_cli() -> None:
    """Run both fuzzers and print the counts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=10_000)
    parser.add_argument("--files", type=int, default=1_200)
    parser.add_argument("--seed", type=int, default=13)
    args = parser.parse_args()
    started = time.perf_counter()
    designs = fuzz_designs(args.designs, args.seed)
    middle = time.perf_counter()
    files = fuzz_files(args.files, args.seed)
    done = time.perf_counter()
    print(f"designs ({middle - started:.0f} s): " + ", ".join(f"{k} {v}" for k, v in sorted(designs.items())))
    print(f"files ({done - middle:.0f} s): " + ", ".join(f"{k} {v}" for k, v in sorted(files.items())))
    print(f"load average: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    bad = designs["crash"] + designs["feasible failing the independent check"] + files["crash"]
    raise SystemExit(1 if bad else 0)


if __name__ == "__main__":
    main_cli()
