"""``hop-designer export``: write refs.csv, plan.csv and refs.json of a design for the servo units.

Everything is computed, and the motion in the files checked on its own (:mod:`core.export_check`),
before a file is written: a refused design (exit 2) writes no file at all.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from app.commands._design_args import add_design_arguments, design_from_args
from core.export import render_design, write_export

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "export"
HELP = "Write the joint references (refs.csv), the plan (plan.csv) and refs.json of a design into a directory."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--out`` and the design options."""
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (created if needed)")
    add_design_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Compute the design, then write its three files; 0 on success."""
    r, design = design_from_args(args)
    files = render_design(design, r, strict=args.strict)
    for path in write_export(args.out, files):
        print(path)
    if design.worst_limit is not None:
        print(f"exceeds limits: {design.worst_limit}; {len(design.warnings)} warning(s), see `hop-designer check`")
    elif design.warnings:
        print(f"{len(design.warnings)} warning(s); see `hop-designer check`")
    return 0
