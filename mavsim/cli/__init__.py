"""The ``mavsim`` command line: argument parsing and printing only, no model logic.

Each command lives in its own module of this package with a ``register(subparsers)``
function that adds its parser and sets ``func`` to a callable ``(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from mavsim import __version__
from mavsim.errors import MavsimError

#: Command modules, in the order ``mavsim --help`` lists them. Only commands that work
#: are listed here.
COMMANDS: tuple[str, ...] = (
    "run",
    "theory",
    "validate",
    "show",
    "sweep",
    "plot",
    "replay",
    "view",
    "report",
    "plan",
    "paper",
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered command."""
    parser = _Parser(
        prog="mavsim",
        description="Simulate swarms of Micro Aerial Vehicles that navigate by landmarks "
        "and vote to cancel recognition and advice errors; compare with the theory.",
        epilog="Run 'mavsim COMMAND --help' for the options of a command. "
        "Exit codes: 0 ok, 2 bad input, 1 other errors.",
    )
    parser.add_argument("--version", action="version", version=f"mavsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"mavsim.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except MavsimError as exc:
        print(f"mavsim {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("mavsim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
