"""The ``hop-designer`` command line.

``hop-designer`` alone serves the web app; the subcommands are listed in ``COMMANDS``.
Errors of the library (:class:`core.HopDesignerError`) and of the file system end the command with
status 2 and one line on stderr; nothing else is printed for them. Anything else is a bug: one line,
status 3, and the traceback only with ``HOP_DESIGNER_DEBUG=1``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType
from typing import NoReturn

from robot.errors import HopDesignerError

__all__ = ["COMMANDS", "build_parser", "main"]

#: Modules under ``app.commands`` that make up the subcommands, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("serve", "check", "export", "simulate", "sweep", "resonance", "identify", "simulate_chirp")

DEFAULT_COMMAND = "serve"


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"app.commands.{name}")


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2 (no usage block)."""

    def error(self, message: str) -> NoReturn:
        """Print ``<prog>: <message> (see --help)`` and exit with status 2."""
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every registered subcommand."""
    parser = _OneLineParser(
        prog="hop-designer",
        description="Design, check and export hopping motions at the resonance frequency.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    for name in COMMANDS:
        module = _load(name)
        command_parser = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(command_parser)
        command_parser.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit status.

    Args:
        argv: Arguments without the program name; ``sys.argv[1:]`` when None.

    Returns:
        0 on success, 2 when the design or the input is refused.
    """
    parser = build_parser()
    args_list = list(sys.argv[1:] if argv is None else argv)
    if not args_list or (args_list[0].startswith("-") and args_list[0] not in ("-h", "--help")):
        if DEFAULT_COMMAND in COMMANDS:
            args_list.insert(0, DEFAULT_COMMAND)
    args = parser.parse_args(args_list)
    module = getattr(args, "_module", None)
    if module is None:
        parser.print_help()
        return 0
    try:
        return int(module.run(args))
    except HopDesignerError as error:
        print(f"hop-designer {args.command}: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader left (``| head``): nothing more to say, as any command line tool
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's flush at exit would fail again
        return 141  # 128 + SIGPIPE, what a shell reports for a tool killed by it
    except (OSError, MemoryError) as error:
        print(f"hop-designer {args.command}: {error}", file=sys.stderr)
        return 2
    except Exception as error:  # a bug: one line for the user, the traceback when asked for
        if os.environ.get("HOP_DESIGNER_DEBUG"):
            traceback.print_exc()
        print(
            f"hop-designer {args.command}: unexpected failure ({error}); this is a bug, please report it "
            "(HOP_DESIGNER_DEBUG=1 prints the details)",
            file=sys.stderr,
        )
        return 3


if __name__ == "__main__":
    raise SystemExit(main())
