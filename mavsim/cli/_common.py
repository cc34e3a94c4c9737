"""Helpers shared by the command modules: the options every command spells alike, list and
range parsing, tables, JSON.

The grammar (README, "Commands"): ``--seed N`` on every command that simulates;
``--format text|csv|json`` (and ``--wide``) on every command that prints a table;
``--out DIR`` is always a folder and ``-o FILE`` always a file; an option that does not
apply to the chosen ``--kind`` or mode is an error naming the kinds it applies to
(:class:`Scope`).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import textwrap
from collections.abc import Container, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mavsim.errors import (
    OVERRIDE_FILE,
    TERRAIN_FILE,
    InputError,
    MavsimError,
    Problem,
    ScenarioError,
)

# the list-and-range syntax is the scenario's (a sweep: block reads it too)
from mavsim.scenario.grid import parse_number_list as parse_number_list

#: Scenario keys that a command's own options set. The library names the key; a message
#: about one of them printed by a command that has the option adds it, e.g.
#: ``run.replications: ... (--replications)``.
KEY_FLAGS: dict[str, str] = {
    "run.seed": "--seed",
    "run.replications": "--replications",
    "run.engine": "--engine",
}

#: Keys that an option sets as a remedy: a library error whose ``hint_keys`` name one
#: says so (a failed download names terrain.file, which ``--terrain FILE.osm`` sets).
_HINT_FLAGS: dict[str, str] = {**KEY_FLAGS, "terrain.file": "--terrain"}

#: The library's names for what comes beside a scenario file, as the options that give it.
_SOURCE_FLAGS: dict[str, str] = {OVERRIDE_FILE: "--set", TERRAIN_FILE: "--terrain"}


def _with_flag(text: str, key: str, options: Container[str]) -> str:
    """``text`` with the option that sets ``key`` (a scenario key of :data:`KEY_FLAGS`,
    or a library parameter such as ``max_m`` for ``--max-m``), if the command has one."""
    flag = KEY_FLAGS.get(key)
    if flag is None and key.isidentifier():
        flag = "--" + key.replace("_", "-")
    return f"{text} ({flag})" if flag is not None and flag in options else text


def problem_line(problem: Problem, options: Container[str] = ()) -> str:
    """One scenario problem in the command line's words.

    Parameters
    ----------
    problem : Problem
    options : container of str
        The option strings of the command that prints it (``--replications``...): a
        problem at a key one of them sets names the option.

    Returns
    -------
    str
        ``FILE:LINE:COL: KEY: message``, with ``--set`` for an override and
        ``--terrain PATH`` for the terrain path.
    """
    if problem.file == TERRAIN_FILE and not problem.key:
        text = f"--terrain {problem.message}"  # the message starts with the path
    else:
        shown = _SOURCE_FLAGS.get(problem.file, problem.file)
        text = str(Problem(shown, problem.line, problem.col, problem.key, problem.message))
    return _with_flag(text, problem.key, options)


def error_text(exc: MavsimError, options: Container[str] = ()) -> str:
    """The message of a library error in the command line's words (see :func:`problem_line`).

    A message that starts with a dotted key or a parameter (``run.engine: ...``,
    ``max_m: ...``) names the option that sets it, when the command has one.
    """
    if isinstance(exc, ScenarioError):
        return "\n".join(problem_line(p, options) for p in exc.problems)
    text = _with_flag(str(exc), str(exc).partition(": ")[0], options)
    hints = [_HINT_FLAGS[k] for k in exc.hint_keys if _HINT_FLAGS.get(k) in options]
    if hints:
        text += f"; on the command line: {', '.join(dict.fromkeys(hints))}"
    return text


def render_rows(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    fmt: str,
    *,
    wide: bool = False,
    keys: int = 1,
    left: Sequence[str] = (),
    groups: Sequence[Sequence[str]] = (),
    headers: Mapping[str, str] | None = None,
) -> str:
    """Render rows as ``text`` (aligned, wrapped to 100 columns unless ``wide``), ``csv``
    or ``json`` (a list of objects); numbers of the text go through :mod:`mavsim.fmt`."""
    from mavsim.fmt import TEXT_WIDTH, render_table

    if fmt == "json":
        return dumps_json([{c: r.get(c) for c in columns} for r in rows])
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in columns])
        return buf.getvalue().rstrip("\n")
    width = None if wide else TEXT_WIDTH
    return render_table(
        rows, columns, keys=keys, width=width, left=left, groups=groups, headers=headers
    )


def dumps_json(obj: Any, indent: int | None = 2) -> str:
    """JSON with NaN/inf turned into null, so the output is valid JSON."""

    def clean(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, Mapping):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if hasattr(x, "item") and callable(x.item):  # numpy scalars
            return clean(x.item())
        return x

    return json.dumps(clean(obj), indent=indent)


def add_scenario_options(parser: Any, *, dest: str = "overrides", context: str = "") -> None:
    """Add ``--set KEY=VALUE`` (into ``dest``) and ``--terrain PATH``: every command that
    takes a scenario has both. ``context`` prefixes the help (e.g. ``"map: "``)."""
    parser.add_argument(
        "--set",
        dest=dest,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"{context}override a scenario key with a YAML value, e.g. --set swarm.size=7 "
        "(repeatable)",
    )
    parser.add_argument(
        "--terrain",
        default=None,
        metavar="PATH",
        help=f"{context}replace the scenario's terrain: a .osm, .osm.bz2 or .graphml file, "
        "or a folder with the original tool's vertices.txt and edges.txt",
    )


#: The choices of ``--format`` on every command that prints a table.
FORMATS = ("text", "csv", "json")

#: The image formats of :data:`mavsim.plot.FORMATS`, repeated here so that refusing an
#: image path does not import matplotlib (a test keeps them equal).
IMAGE_FORMATS = (".png", ".pdf", ".svg")


def add_format_argument(parser: Any, *, json_alias: bool = False, wide: bool = True) -> None:
    """Add ``--format text|csv|json`` (with ``--json`` as its alias) and ``--wide``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    json_alias : bool
        Also accept ``--json`` for ``--format json`` (commands that had it).
    wide : bool
        Add ``--wide``: text tables in one block, however wide (default: 100 columns).
    """
    parser.add_argument(
        "--format",
        choices=FORMATS,
        default="text",
        help="output format: text for reading, csv or json for programs (default: text)",
    )
    if json_alias:
        parser.add_argument(
            "--json",
            dest="format",
            action="store_const",
            const="json",
            help="the same as --format json",
        )
    if wide:
        parser.add_argument(
            "--wide",
            action="store_true",
            help="text: every column on one line, however wide (default: tables wrap "
            "into blocks of at most 100 columns)",
        )


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the layout of descriptions and epilogs (tables, examples) but wraps a line
    that starts a paragraph and is wider than the terminal."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        out = []
        for line in text.splitlines():
            if len(indent + line) > width and not line.startswith(" "):
                out.append(textwrap.fill(line, width, initial_indent=indent,
                                         subsequent_indent=indent))  # fmt: skip
            else:
                out.append(indent + line)
        return "\n".join(out)


class DeprecatedAlias(argparse.Action):
    """An old spelling of an option that still works and says what replaces it.

    Hidden from ``--help``; stores its value like the option it stands for and prints one
    note on stderr naming that option.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, *, use: str, **kw: Any):
        kw.setdefault("help", argparse.SUPPRESS)
        super().__init__(option_strings, dest, **kw)
        self.use = use

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        print(
            f"{parser.prog}: note: {option_string} is deprecated here, use {self.use} "
            "(--out DIR names a folder and -o FILE a file on every command)",
            file=sys.stderr,
        )
        setattr(namespace, self.dest, values)


def add_out_dir(
    parser: Any, help: str, *, default: str | None = None, old_o: bool = False
) -> None:
    """Add ``--out DIR`` (a folder); ``old_o`` keeps ``-o DIR`` as a deprecated alias."""
    parser.add_argument("--out", default=default, metavar="DIR", help=help)
    if old_o:
        parser.add_argument(
            "-o", dest="out", action=DeprecatedAlias, use="--out DIR", metavar="DIR"
        )


def add_output_file(parser: Any, help: str, *, default: str | None = None) -> None:
    """Add ``-o/--output FILE`` (a file); ``--out FILE`` stays as a deprecated alias."""
    parser.add_argument(
        "-o", "--output", dest="output", default=default, metavar="FILE", help=help
    )
    parser.add_argument(
        "--out", dest="output", action=DeprecatedAlias, use="-o/--output FILE", metavar="FILE"
    )


def add_seed_argument(parser: Any, what: str = "") -> None:
    """Add ``--seed N``: the root seed, i.e. ``--set run.seed=N`` (every simulating command)."""
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        metavar="N",
        help=f"{what}root seed, the same as --set run.seed=N (default: run.seed of the scenario)",
    )


def seed_override(seed: int | None) -> list[str]:
    """The ``--set`` override of ``--seed`` (checked), or none."""
    check_seed(seed)
    return [] if seed is None else [f"run.seed={seed}"]


@dataclass(frozen=True)
class Scope:
    """An option that applies to some kinds (or modes) of a command only.

    Attributes
    ----------
    flag : str
        The option as the user types it, e.g. ``"--log"``.
    dest : str
        Its attribute on the parsed arguments.
    kinds : tuple of str
        The kinds (values of the mode option) it applies to.
    unset : object
        The value it has when not given (its parser default: None, False or []).
    """

    flag: str
    dest: str
    kinds: tuple[str, ...]
    unset: Any = None


def check_scope(args: Any, scopes: Iterable[Scope], mode_option: str, mode: str) -> None:
    """Refuse an option that does not apply to the chosen kind or mode (exit 2).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    scopes : iterable of Scope
        The command's table of kind-dependent options.
    mode_option : str
        What chooses the kind, as the user sees it, e.g. ``"--kind"``.
    mode : str
        The chosen kind.

    Raises
    ------
    InputError
        Naming the option, the chosen kind and the kinds the option applies to.
    """
    for scope in scopes:
        value = getattr(args, scope.dest, scope.unset)
        if scope.unset is None:  # store_true flags are False and lists [] when not given
            given = value is not None and value is not False and value != []
        else:
            given = value != scope.unset
        if given and mode not in scope.kinds:
            raise InputError(
                f"{scope.flag} applies only to {mode_option} {' | '.join(scope.kinds)}, "
                f"not to {mode_option} {mode}"
            )


def check_seed(seed: int | None, option: str = "--seed") -> None:
    """Refuse a root seed outside ``0 <= seed < 2**63`` (seeds are 63-bit)."""
    from mavsim.limits import MAX_SEED

    if seed is not None and not 0 <= seed <= MAX_SEED:
        raise InputError(f"{option} {seed}: give a whole number with 0 <= seed < 2**63")


def check_output_path(path: str | os.PathLike[str], option: str, *, folder: bool) -> None:
    """Refuse an output path that cannot be written, before any work is done.

    Parameters
    ----------
    path : path
        The ``--out`` value: a folder to create (``folder=True``) or a file to write.
    option : str
        The option's name in messages, e.g. ``"--out"``.
    folder : bool
        Whether the path is a folder (it may exist) or a file (it must not be a folder).

    Raises
    ------
    InputError
        Naming the option and the path: under a file, not creatable, not writable.
    """
    from mavsim._atomic import check_writable

    shown = os.fspath(path)
    if "\0" in shown or not shown.strip():
        raise InputError(f"{option} {shown!r}: not a usable path")
    p = Path(shown).expanduser()
    if folder:
        check_writable(p, option)
    elif p.is_dir():
        raise InputError(f"{option} {shown}: is a folder; give a file name")
    else:
        ancestor = p.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise InputError(
                f"{option} {shown}: cannot write it ({ancestor} is a file, not a folder)"
            )
        check_writable(p.parent, option)


def check_int_option(value: int | None, option: str, lo: int, hi: int) -> None:
    """Refuse a whole-number option outside ``[lo, hi]``, naming the option as typed."""
    if value is not None and not lo <= value <= hi:
        raise InputError(f"{option} {value}: give a whole number from {lo:,} to {hi:,}")


def check_replications(value: int | None, option: str = "--replications") -> None:
    """The one replication cap of ``run``, ``sweep`` and scenario files (``run.replications``)."""
    from mavsim.limits import MAX_REPLICATIONS

    check_int_option(value, option, 1, MAX_REPLICATIONS)


#: Schemes of a Dask scheduler address (``distributed.comm`` backends).
_DASK_SCHEMES = ("tcp", "tls", "ucx", "inproc", "ws", "wss")


def check_dask_address(address: str | None) -> None:
    """Refuse a ``--dask`` value that is neither ``local`` nor ``[SCHEME://]HOST:PORT``."""
    from urllib.parse import urlsplit

    if address is None or address == "local":
        return
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    hint = "give tcp://HOST:PORT of the scheduler (e.g. tcp://10.0.0.5:8786) or 'local'"
    if scheme not in _DASK_SCHEMES:
        extra = " (that is the dashboard's web address)" if scheme in ("http", "https") else ""
        raise InputError(f"--dask {address}: {scheme}:// is not a Dask scheduler{extra}; {hint}")
    try:
        parts = urlsplit(f"{scheme}://{rest}")
        port = parts.port
    except ValueError:
        port = None
        parts = None
    if parts is None or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise InputError(f"--dask {address}: not a scheduler address; {hint}")


def check_sweep_options(args: Any) -> None:
    """Bounds of the ``sweep`` options, checked before the scenario is even read.

    ``--workers`` and ``--dask-workers`` are named as the user typed them.
    """
    from mavsim.limits import MAX_REPLICATIONS

    most = max(os.cpu_count() or 1, 1) * 64
    check_replications(args.replications, "--replications")
    check_replications(args.max_replications, "--max-replications")
    check_int_option(args.chunk_size, "--chunk-size", 1, MAX_REPLICATIONS)
    check_int_option(args.workers, "--workers", 1, most)
    check_int_option(args.dask_workers, "--dask-workers", 1, most)
    check_dask_address(args.dask)
    w = args.target_ci
    if w is not None and not (math.isfinite(w) and 0 < w < 0.5):
        raise InputError(f"--target-ci {w}: give a half-width in (0, 0.5), e.g. 0.01")
