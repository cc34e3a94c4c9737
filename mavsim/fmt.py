"""The one number formatter of the text outputs, and text tables that fit a terminal.

Every command that prints numbers for a reader (``run``, ``sweep``, ``report``, ``show``,
``theory``, ``plan``) formats them here, so that a rate, an energy or a count looks the
same everywhere. The digits follow the metric, chosen from its name
(:func:`metric_kind`):

========  =====================================================  ==========================
kind      what                                                   examples
========  =====================================================  ==========================
rate      probabilities, error rates, gains, accuracies:          0.916, 0.008375,
          4 significant digits; below 0.001 in scientific form    8.893e-04, 1.108
quantity  joules, metres, seconds: 4 significant digits below     477.6, 105.1, 22,244
          1,000, whole units with thousands separators above
count     whole numbers of things (messages, replications)        95,960
param     values the user gave (p, q, m, seed): as given          0.1, 20210714
========  =====================================================  ==========================

``None``, NaN and infinities print as ``-``; booleans as ``yes`` / ``no``. CSV and JSON
outputs never pass through here: they carry the full-precision values.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any, Literal

Kind = Literal["rate", "quantity", "count", "param", "text"]

#: Columns of a terminal that a text table keeps within, unless asked for all (``--wide``).
TEXT_WIDTH = 100

#: Significant digits of rates and of quantities below 1,000.
SIGNIFICANT = 4

#: Suffixes of a metric's companion columns (interval bounds, closed form): same kind.
_COMPANIONS = ("_lo", "_hi", "_theory", "_sim")

#: Exact names of user-given parameters (their value is printed as given).
_PARAMS = frozenset(
    {
        "m",
        "p",
        "q",
        "k",
        "seed",
        "swarm_size",
        "swarm.size",
        "recognition_error",
        "advice_error",
        "cell",
        "target",
    }
)

#: Exact names of counts.
_COUNTS = frozenset(
    {"replications", "decisions", "rounds", "splits", "events", "nodes", "edges", "messages"}
)

#: Unit suffixes of physical quantities (units are in the names: distance_m, time_s).
_UNIT_SUFFIXES = ("_j", "_m", "_s", "_wm", "_mps")


def metric_kind(name: str) -> Kind:
    """The kind of number a column or metric holds, from its name.

    Parameters
    ----------
    name : str
        A metric or column name, e.g. ``"energy_j_per_mav"``, ``"rec_err_lo"``, ``"p"``,
        ``"errors.recognition"`` (a swept key).

    Returns
    -------
    str
        ``"rate"``, ``"quantity"``, ``"count"`` or ``"param"``.

    Examples
    --------
    >>> metric_kind("energy_j_per_mav_theory"), metric_kind("segment_error_lo")
    ('quantity', 'rate')
    >>> metric_kind("replications"), metric_kind("errors.recognition")
    ('count', 'param')
    """
    base = name
    for suffix in _COMPANIONS:
        if base.endswith(suffix):
            base = base[: -len(suffix)]
            break
    if base in _PARAMS or "." in base:  # dotted: a swept scenario key, a given value
        return "param"
    if base in _COUNTS:
        return "count"
    if "energy" in base or base.endswith(_UNIT_SUFFIXES):
        return "quantity"
    return "rate"


def _finite(value: Any) -> float | None:
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        value = value.item()
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _significant(x: float, digits: int) -> str:
    """``x`` to ``digits`` significant digits, in positional notation (no exponent)."""
    if x == 0:
        return "0"
    decimals = max(digits - 1 - math.floor(math.log10(abs(x))), 0)
    text = f"{x:,.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def format_number(value: Any, kind: Kind = "rate") -> str:
    """Format one number for a reader.

    Parameters
    ----------
    value : number, bool, str or None
        The value; strings are returned as they are.
    kind : str
        ``"rate"``, ``"quantity"``, ``"count"``, ``"param"`` (see the module's table) or
        ``"text"`` (``str(value)``).

    Returns
    -------
    str

    Examples
    --------
    >>> format_number(0.00088931), format_number(0.91604), format_number(1.10808)
    ('8.893e-04', '0.916', '1.108')
    >>> format_number(14140.4, "quantity"), format_number(105.116, "quantity")
    ('14,140', '105.1')
    >>> format_number(95960, "count"), format_number(20210714, "param")
    ('95,960', '20210714')
    >>> format_number(None), format_number(float("nan")), format_number(True)
    ('-', '-', 'yes')
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, str) or kind == "text":
        return str(value)
    if isinstance(value, numbers.Integral) and kind in ("param", "count"):
        return f"{int(value)}" if kind == "param" else f"{int(value):,}"
    x = _finite(value)
    if x is None:
        return "-"
    if kind == "param":
        return f"{int(x)}" if x == int(x) and abs(x) < 1e15 else f"{x:g}"
    if kind == "count":
        return f"{round(x):,}" if x == int(x) else _significant(x, SIGNIFICANT)
    if x != 0 and abs(x) < 1e-3:
        return f"{x:.{SIGNIFICANT - 1}e}"
    if kind == "quantity" and abs(x) >= 10**SIGNIFICANT / 10:
        return f"{x:,.0f}"
    if abs(x) >= 1e15:
        return f"{x:.{SIGNIFICANT - 1}e}"
    return _significant(x, SIGNIFICANT)


def format_metric(name: str, value: Any) -> str:
    """Format ``value`` with the digits of the metric ``name`` (:func:`metric_kind`)."""
    return format_number(value, metric_kind(name))


def format_interval(name: str, lo: Any, hi: Any) -> str:
    """A 95% interval as ``[lo, hi]`` in the digits of metric ``name`` (empty if unknown)."""
    if _finite(lo) is None or _finite(hi) is None:
        return ""
    return f"[{format_metric(name, lo)}, {format_metric(name, hi)}]"


def _blocks(
    widths: Sequence[int], keys: int, groups: Sequence[Sequence[int]], width: int
) -> list[list[int]]:
    """Column indices of each block: the key columns, then as many groups as fit."""
    head = list(range(min(keys, len(widths))))

    def span(idx: Sequence[int]) -> int:
        return sum(widths[i] for i in idx) + 2 * max(len(idx) - 1, 0)

    blocks: list[list[int]] = []
    current: list[int] = []
    # a group wider than a block on its own is cut into its columns
    parts = [
        part
        for group in groups
        for part in ([list(group)] if span(head + list(group)) <= width else [[i] for i in group])
    ]
    for group in parts:
        if current and span(head + current + list(group)) > width:
            blocks.append(head + current)
            current = []
        current += list(group)
    if current or not blocks:
        blocks.append(head + current)
    return blocks


def render_table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    *,
    keys: int = 1,
    width: int | None = TEXT_WIDTH,
    kinds: Mapping[str, Kind] | None = None,
    left: Sequence[str] = (),
    groups: Sequence[Sequence[str]] = (),
    headers: Mapping[str, str] | None = None,
) -> str:
    """Rows as an aligned text table, wrapped into blocks that fit ``width`` columns.

    Parameters
    ----------
    rows : sequence of mappings
        Column name -> value (numbers are formatted by :func:`format_metric`).
    columns : sequence of str
        The columns, in order; also the headers.
    keys : int
        How many leading columns identify a row: every block repeats them.
    width : int or None
        Widest line (default :data:`TEXT_WIDTH`); None puts every column in one block
        (``--wide``).
    kinds : mapping, optional
        Kinds that override :func:`metric_kind` for some columns.
    left : sequence of str
        Columns aligned to the left (text); the others are aligned to the right.
    groups : sequence of sequences of str
        Columns that stay in one block (a value, its interval and its theory); any other
        column is a group of its own.
    headers : mapping, optional
        Headers shown instead of some column names (e.g. ``lo`` beside its metric); the
        names still choose the digits.

    Returns
    -------
    str
        The table; blocks are separated by an empty line.
    """
    chosen = dict(kinds or {})
    cells = [
        [format_number(r.get(c), chosen.get(c) or metric_kind(c)) for c in columns] for r in rows
    ]
    shown = [(headers or {}).get(c, c) for c in columns]
    widths = [max([len(h)] + [len(row[i]) for row in cells]) for i, h in enumerate(shown)]
    index = {c: i for i, c in enumerate(columns)}
    grouped = {c for g in groups for c in g}
    parts: list[list[int]] = []
    for i, c in enumerate(columns[keys:], start=keys):
        if c not in grouped:
            parts.append([i])
    for g in groups:
        parts.append([index[c] for c in g if c in index and index[c] >= keys])
    parts = sorted((p for p in parts if p), key=lambda p: p[0])
    every = [list(range(len(columns)))]
    blocks = every if width is None else _blocks(widths, keys, parts, width)

    def line(values: Sequence[str], idx: Sequence[int]) -> str:
        parts = [
            values[i].ljust(widths[i]) if columns[i] in left else values[i].rjust(widths[i])
            for i in idx
        ]
        return "  ".join(parts).rstrip()

    out: list[str] = []
    for block in blocks:
        if out:
            out.append("")
        out.append(line(shown, block))
        out += [line(row, block) for row in cells]
    return "\n".join(out)


def widest_line(text: str) -> int:
    """The length of the longest line of ``text`` (0 for an empty text)."""
    return max((len(line) for line in text.splitlines()), default=0)
