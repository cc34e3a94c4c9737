"""Helpers shared by the command modules: list/range parsing, tables, JSON."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Container, Iterable, Mapping, Sequence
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


def format_value(value: Any) -> str:
    """Format one table cell for text output."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != 0 and (abs(value) < 1e-4 or abs(value) >= 1e7):
            return f"{value:.6e}"
        return f"{value:.6f}".rstrip("0").rstrip(".") if value != int(value) else f"{value:g}"
    return str(value)


def render_rows(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], fmt: str) -> str:
    """Render rows as ``text`` (aligned columns), ``csv`` or ``json`` (list of objects)."""
    if fmt == "json":
        return json.dumps([{c: r.get(c) for c in columns} for r in rows], indent=2)
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in columns])
        return buf.getvalue().rstrip("\n")
    cells = [[format_value(r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def dumps_json(obj: Any) -> str:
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

    return json.dumps(clean(obj), indent=2)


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


def add_format_argument(parser: Any, choices: Iterable[str] = ("text", "csv", "json")) -> None:
    """Add the common ``--format`` option."""
    parser.add_argument(
        "--format", choices=tuple(choices), default="text", help="output format (default: text)"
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
    if w is not None and not (math.isfinite(w) and 0 < w < 1):
        raise InputError(f"--target-ci {w}: give a half-width in (0, 1), e.g. 0.01")
