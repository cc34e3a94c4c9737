"""Helpers shared by the command modules: list/range parsing, tables, JSON."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from mavsim.errors import InputError


def parse_number_list(text: str, *, integer: bool, what: str) -> list[float] | list[int]:
    """Parse ``"1,3,5"``, ``"2-21"`` or ``"1-21:2"`` (and mixes of them).

    Ranges are inclusive; ``a-b:step``. Raises :class:`InputError` naming ``what``.
    """
    values: list[Any] = []
    conv = int if integer else float
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            lohi, _, step_s = part.partition(":")
            # a leading minus sign is not a range separator
            idx = lohi.find("-", 1)
            if idx > 0 and not lohi[idx - 1] in "eE":
                lo, hi = conv(lohi[:idx]), conv(lohi[idx + 1:])
                step = conv(step_s) if step_s else conv(1)
                if step <= 0:
                    raise ValueError
                n = int(math.floor((hi - lo) / step + 1e-9)) + 1
                values.extend(lo + i * step for i in range(max(n, 0)))
                if integer is False:
                    values[-max(n, 0):] = [round(v, 12) for v in values[-max(n, 0):]]
            elif step_s:
                raise ValueError
            else:
                values.append(conv(lohi))
        except ValueError:
            kind = "integers" if integer else "numbers"
            raise InputError(
                f"{what}: cannot read {part!r}; give {kind} as a list or range, "
                f"e.g. 1,3,5 or 2-21 or 1-21:2"
            ) from None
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


def add_format_argument(parser: Any, choices: Iterable[str] = ("text", "csv", "json")) -> None:
    """Add the common ``--format`` option."""
    parser.add_argument("--format", choices=tuple(choices), default="text",
                        help="output format (default: text)")
