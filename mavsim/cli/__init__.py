"""The ``mavsim`` command line: argument parsing and printing only, no model logic.

Each command lives in its own module of this package with a ``register(subparsers)``
function that adds its parser and sets ``func`` to a callable ``(args) -> int``.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import sys
import traceback
from collections.abc import Container, Sequence
from typing import Any

from mavsim import __version__
from mavsim.cli._common import HelpFormatter
from mavsim.errors import MavsimError

#: Command modules, in the order a newcomer needs them (``mavsim --help`` lists them so):
#: simulate, check and look at a scenario, sweep and read the results, draw and watch
#: them, then the theory, the planner and the paper.
COMMANDS: tuple[str, ...] = (
    "run",
    "validate",
    "show",
    "sweep",
    "report",
    "plot",
    "replay",
    "view",
    "theory",
    "plan",
    "paper",
)


def help_examples(text: str) -> list[str]:
    """The example command lines of a ``--help`` text: the lines of its ``examples:``
    section that start with ``mavsim`` (a trailing ``# comment`` removed)."""
    # a line ending in a backslash continues on the next, as in a shell
    lines = text.replace("\\\n", " ").splitlines()
    out: list[str] = []
    inside = False
    for line in lines:
        if line.strip().lower().startswith("examples"):
            inside = True
            continue
        if inside and line and not line.startswith(" "):
            inside = False
        command = " ".join(line.split("#", 1)[0].split()).removeprefix("$ ")
        if inside and command.startswith("mavsim "):
            out.append(command)
    return out


def _commands_epilog(sub: Any) -> str:
    """One line and one example per command, in :data:`COMMANDS` order."""
    lines = ["commands, in the order you will need them (one example each):"]
    for action in sub._choices_actions:  # one per add_parser(help=...), in order
        name = action.dest
        mine = [e for e in help_examples(sub.choices[name].epilog or "") if e.split()[1] == name]
        lines.append(f"  {name:<9} {action.help}")
        if mine:
            lines.append(f"  {'':<9}   {mine[0]}")
    lines += [
        "",
        "The grammar is the same on every command: --seed N on every command that simulates;",
        "--format text|csv|json (and --wide) on every command that prints a table; --out DIR is",
        "always a folder and -o FILE always a file; --set KEY=VALUE and --terrain PATH wherever",
        "a scenario is read; an option that does not apply to the chosen --kind is an error.",
        "",
        "Run 'mavsim COMMAND --help' for the options and examples of a command.",
        "Exit codes: 0 ok, 2 bad input, 1 other errors.",
    ]
    return "\n".join(lines)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered command."""
    parser = _Parser(
        prog="mavsim",
        usage="mavsim [-h] [--version] [--debug] COMMAND ...",
        description="Simulate swarms of Micro Aerial Vehicles that navigate by landmarks and "
        "vote to cancel\nrecognition and advice errors; compare with the theory.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mavsim {__version__}")
    parser.add_argument(
        "--debug",
        action="store_true",
        help="print the traceback of an error (also: MAVSIM_DEBUG=1)",
    )
    sub = parser.add_subparsers(
        dest="command",
        metavar="COMMAND",
        parser_class=_Parser,
        help=argparse.SUPPRESS,
        prog="mavsim",
    )
    for name in COMMANDS:
        importlib.import_module(f"mavsim.cli.{name}").register(sub)
    parser.epilog = _commands_epilog(sub)
    return parser


#: errno values that are a fault of the machine, not of the input: exit 1.
_ENVIRONMENT_ERRNOS = frozenset(
    getattr(errno, name)
    for name in ("ENOSPC", "EDQUOT", "EFBIG", "EIO", "ENOMEM", "EMFILE", "ENFILE", "EROFS")
    if hasattr(errno, name)
)


def _one_line(text: str) -> str:
    """Library messages may span lines; the error path prints one."""
    return " ".join(str(text).split())


def _os_error(exc: OSError) -> tuple[str, int]:
    """An ``OSError`` in the user's words, naming the file; exit 1 if the machine is at fault."""
    where = exc.filename if exc.filename is not None else None
    what = exc.strerror or _one_line(str(exc)) or type(exc).__name__
    if where is None and exc.errno in _ENVIRONMENT_ERRNOS:
        where = "cannot write the output"  # print() on a full disk names no file
    message = f"{where}: {what}" if where is not None else what
    if exc.filename2 is not None:
        message += f" ({exc.filename2})"
    code = 1 if exc.errno in _ENVIRONMENT_ERRNOS else 2
    return message, code


def describe_error(exc: BaseException, options: Container[str] = ()) -> tuple[str, int]:
    """The one-line message and the exit code of an exception that reached the CLI.

    Parameters
    ----------
    exc : BaseException
        What a command raised.
    options : container of str
        The command's option strings: a library message about a scenario key that one of
        them sets names it (:func:`mavsim.cli._common.error_text`).

    Returns
    -------
    (str, int)
        The message (without the ``mavsim COMMAND: error:`` prefix) and the exit code: the
        error's own code for a :class:`MavsimError`; 1 for a fault of the environment (a
        full disk, an I/O error); 2 for anything that the input caused (an unreadable file,
        a value a library refuses, a request too big for memory); 1 for anything else,
        which is a bug (``--debug`` shows the traceback).
    """
    if isinstance(exc, MavsimError):
        from mavsim.cli._common import error_text

        return error_text(exc, options), exc.exit_code
    if isinstance(exc, MemoryError):
        return (
            "out of memory: the request is too big for this machine; lower the sizes "
            "(swarm.size, terrain.rows/cols, replications, grid values)",
            2,
        )
    if isinstance(exc, OSError):
        return _os_error(exc)
    if isinstance(exc, (ValueError, ArithmeticError, LookupError, TypeError)):
        return f"{type(exc).__name__}: {_one_line(str(exc))}", 2
    return (
        f"internal error ({type(exc).__name__}: {_one_line(str(exc))}); "
        "rerun with --debug for the traceback",
        1,
    )


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's last flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _command_options(parser: argparse.ArgumentParser, command: str) -> frozenset[str]:
    """The option strings of ``mavsim COMMAND`` (``--seed``, ``--set``...)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            sub = action.choices.get(command)
            if sub is not None:
                return frozenset(sub._option_string_actions)
    return frozenset()


def _debug_wanted(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "debug", False)) or os.environ.get("MAVSIM_DEBUG", "") not in (
        "",
        "0",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    Every error a command raises ends here as one line on stderr, ``mavsim COMMAND:
    error: ...``, and exit code 2 (bad input) or 1 (a fault of the environment, or a bug).
    ``--debug`` or ``MAVSIM_DEBUG=1`` adds the traceback.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    from mavsim.progress import set_stage_bars

    # --quiet also silences long stages, for this command only (main may run in process)
    stage_bars = set_stage_bars(not getattr(args, "quiet", False))
    try:
        code = int(args.func(args) or 0)
        try:
            sys.stdout.flush()  # a full disk under stdout fails here, not at exit
        except OSError as exc:
            _silence_stdout()
            if isinstance(exc, BrokenPipeError):
                raise
            raise OSError(exc.errno, exc.strerror, "<stdout>") from None
        return code
    except KeyboardInterrupt:
        print("mavsim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except Exception as exc:
        if _debug_wanted(args):
            traceback.print_exc()
        if isinstance(exc, OSError) and exc.errno in _ENVIRONMENT_ERRNOS:
            _silence_stdout()
        message, code = describe_error(exc, _command_options(parser, args.command))
        # a ScenarioError lists one problem a line; anything else is one line
        if not isinstance(exc, MavsimError):
            message = _one_line(message)
        print(f"mavsim {args.command}: error: {message}", file=sys.stderr)
        return code
    finally:
        set_stage_bars(stage_bars)
