"""Helpers shared by the command modules: list/range parsing, tables, JSON."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from mavsim.errors import InputError


def parse_number_list(text: str, *, integer: bool, what: str) -> list[Any]:
    """Parse ``"1,3,5"``, ``"2-21"`` or ``"1-21:2"`` (and mixes of them).

    Ranges are inclusive, ``a-b:step`` (step 1 by default). Raises :class:`InputError`
    naming ``what``.

    Examples
    --------
    >>> parse_number_list("1-7:2,10", integer=True, what="--m")
    [1, 3, 5, 7, 10]
    >>> parse_number_list("0.1-0.3:0.1", integer=False, what="--p")
    [0.1, 0.2, 0.3]
    """
    conv: Any = int if integer else float
    values: list[Any] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        span, _, step_text = part.partition(":")
        # a minus sign at the start, or after an exponent's "e", is not a range dash
        dash = next(
            (i for i in range(1, len(span)) if span[i] == "-" and span[i - 1] not in "eE"), -1
        )
        try:
            if dash < 0:
                if step_text:
                    raise ValueError(part)
                values.append(conv(span))
                continue
            lo, hi = conv(span[:dash]), conv(span[dash + 1 :])
            step = conv(step_text) if step_text else conv(1)
            if step <= 0:
                raise ValueError(part)
        except ValueError:
            kind = "integers" if integer else "numbers"
            raise InputError(
                f"{what}: cannot read {part!r}; give {kind} as a list or range, "
                f"e.g. 1,3,5 or 2-21 or 1-21:2"
            ) from None
        count = math.floor((hi - lo) / step + 1e-9) + 1
        # rounding keeps 0.1-0.3:0.1 at 0.1, 0.2, 0.3 rather than 0.30000000000000004
        values.extend(lo + i * step if integer else round(lo + i * step, 12) for i in range(count))
    if not values:
        raise InputError(f"{what}: empty list")
    return values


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
