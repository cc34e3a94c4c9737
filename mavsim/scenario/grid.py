"""Lists and ranges of values: the syntax of a ``sweep:`` entry and of a grid item.

``"1-21:2"``, ``"0.1,0.2,0.3"``, ``"random,own"``: the scenario's ``sweep:`` block and the
command line's grid items read values the same way, so the syntax lives here, in the
leaf, as pure functions, with the grid built from several items and merged with the
``sweep:`` block (so a command checks its grid before it loads the sweep machinery).
Messages name the dotted key (``swarm.size: ...``); a command line that took the item
from an option adds the option's name.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import yaml

from mavsim.errors import InputError
from mavsim.limits import MAX_VALUES, check_count, check_grid_cells

__all__ = [
    "check_unique",
    "grid_columns",
    "merge_grid",
    "parse_grid",
    "parse_grid_item",
    "parse_number_list",
    "tied_keys",
]

_INT = r"[+-]?\d+"
_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_INT_RANGE = re.compile(rf"{_INT}-{_INT}(?::\d+)?")
_NUM_RANGE = re.compile(rf"{_NUM}-{_NUM}(?::{_NUM})?")


def parse_number_list(
    text: str, *, integer: bool, what: str, max_values: int = MAX_VALUES
) -> list[Any]:
    """Parse ``"1,3,5"``, ``"2-21"`` or ``"1-21:2"`` (and mixes of them).

    Ranges are inclusive, ``a-b:step`` (step 1 by default). Numbers must be finite and a
    list may hold at most ``max_values`` values, counted before any is built. Raises
    :class:`InputError` naming ``what``.

    Examples
    --------
    >>> parse_number_list("1-7:2,10", integer=True, what="swarm.size")
    [1, 3, 5, 7, 10]
    >>> parse_number_list("0.1-0.3:0.1", integer=False, what="errors.recognition")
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
                value = conv(span)
                if not math.isfinite(value):
                    raise ValueError(part)
                values.append(value)
                check_count(
                    len(values), max_values, f"{what} {text.strip()!r}", "list fewer values"
                )
                continue
            lo, hi = conv(span[:dash]), conv(span[dash + 1 :])
            step = conv(step_text) if step_text else conv(1)
            if step <= 0 or not all(math.isfinite(v) for v in (lo, hi, step)):
                raise ValueError(part)
        except (ValueError, OverflowError):
            kind = "integers" if integer else "finite numbers"
            raise InputError(
                f"{what}: cannot read {part!r}; give {kind} as a list or range, "
                f"e.g. 1,3,5 or 2-21 or 1-21:2"
            ) from None
        # count in floats first: (hi - lo) / step may be astronomically large
        try:
            span_steps = (hi - lo) / step
        except OverflowError:
            span_steps = math.inf
        if not math.isfinite(span_steps):
            span_steps = math.inf
        count = 0 if span_steps < 0 else math.floor(min(span_steps, 1e18) + 1e-9) + 1
        check_count(
            len(values) + count,
            max_values,
            f"{what} {text.strip()!r}",
            "use a coarser step or a shorter range",
        )
        # rounding keeps 0.1-0.3:0.1 at 0.1, 0.2, 0.3 rather than 0.30000000000000004
        values.extend(lo + i * step if integer else round(lo + i * step, 12) for i in range(count))
    if not values:
        raise InputError(f"{what}: empty list")
    return values


def _yaml_scalar(text: str) -> Any:
    """A YAML scalar, as an override reads it; ``5e4`` (a string to YAML 1.1) is a number."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str) and re.fullmatch(_NUM, value.strip()):
        return float(value)
    return value


def tied_keys(grid_key: str) -> tuple[str, ...]:
    """The scenario keys of one grid entry: ``"a+b"`` -> ``("a", "b")``."""
    return tuple(grid_key.split("+"))


def parse_grid_item(text: str) -> tuple[str, tuple[Any, ...]]:
    """Parse one grid item ``KEY=V1,V2,...``.

    Parameters
    ----------
    text : str
        ``"swarm.size=1,3,5"``, ``"swarm.size=1-21:2"`` (inclusive range with a step),
        ``"errors.recognition=0.1-0.3:0.1"`` or ``"decision.tie_break=random,own"``.
        Numeric ranges go through :func:`parse_number_list`; other items are read as
        YAML scalars (``7`` is an int, ``0.1`` a float, ``null`` None). Keys joined by
        ``+`` are tied: ``"errors.recognition+errors.advice=0.1,0.2"`` sweeps p = q (each
        value goes to every key; one grid dimension).

    Returns
    -------
    (str, tuple)
        The dotted key (tied keys joined by ``+``) and its values, in order.

    Raises
    ------
    InputError
        For a missing ``=``, an empty list, an unreadable range or a repeated value; the
        message starts with the key (or the whole item when there is no key).
    """
    key, sep, rest = text.partition("=")
    key = "+".join(k.strip() for k in key.split("+"))
    if not sep or not key or not rest.strip() or "" in key.split("+"):
        raise InputError(
            f"{text!r}: expected KEY=V1,V2,... (e.g. swarm.size=1,3,5 or swarm.size=1-21:2)"
        )
    values: list[Any] = []
    for part in (p.strip() for p in rest.split(",")):
        if not part:
            continue
        # the bound counts the values already listed, so "1-9000,1-9000" is refused too
        room = max(MAX_VALUES - len(values), 0)
        if _INT_RANGE.fullmatch(part):
            values.extend(parse_number_list(part, integer=True, what=key, max_values=room))
        elif _NUM_RANGE.fullmatch(part):
            values.extend(parse_number_list(part, integer=False, what=key, max_values=room))
        else:
            values.append(_yaml_scalar(part))
        check_count(len(values), MAX_VALUES, key, "list fewer values")
    if not values:
        raise InputError(f"{key}: empty list of values")
    check_unique(key, values)
    return key, tuple(values)


def check_unique(key: str, values: Sequence[Any]) -> None:
    """Refuse a value listed twice for ``key`` (the grid's cells would repeat).

    Raises
    ------
    InputError
        Naming the key and the repeated value.
    """
    seen: set[str] = set()  # a set: a list made this quadratic in the number of values
    for v in values:
        canon = json.dumps(v, sort_keys=True, default=str)
        if canon in seen:
            raise InputError(f"{key}: value {v!r} is listed twice (cells would repeat)")
        seen.add(canon)


def parse_grid(items: Iterable[str]) -> dict[str, tuple[Any, ...]]:
    """Parse several grid items (``KEY=V1,V2,...``) into an ordered ``{key: values}``.

    Raises
    ------
    InputError
        For a malformed item or a key given twice.
    """
    grid: dict[str, tuple[Any, ...]] = {}
    for item in items:
        key, values = parse_grid_item(item)
        taken = {k for g in grid for k in tied_keys(g)}
        for k in tied_keys(key):
            if k in taken:
                raise InputError(f"{k} is given twice in the grid; list all its values once")
        grid[key] = values
    return grid


def grid_columns(grid: Iterable[str]) -> list[str]:
    """The grid-key columns of shards and summaries: every tied key on its own."""
    return [k for g in grid for k in tied_keys(g)]


def merge_grid(
    yaml_grid: Mapping[str, Sequence[Any]] | None, cli_grid: Mapping[str, Sequence[Any]]
) -> dict[str, tuple[Any, ...]]:
    """The grid of a sweep: the scenario's ``sweep:`` section, then ``--grid`` (which wins).

    A key given on the command line replaces the YAML values of that key and keeps its
    position; new keys are appended in command-line order. A tied entry (``a+b``) replaces
    every YAML entry that sets one of its keys.

    Raises
    ------
    InputError
        When the grid has more cells than :func:`mavsim.limits.check_grid_cells` allows.
    """
    grid = {k: tuple(v) for k, v in (yaml_grid or {}).items()}
    for k, v in cli_grid.items():
        mine = set(tied_keys(k))
        clashing = [g for g in grid if g != k and mine & set(tied_keys(g))]
        if clashing:
            # Rebuild so that the new entry takes the place of the first one it replaces.
            first = clashing[0]
            grid = {
                (k if g == first else g): (tuple(v) if g == first else vals)
                for g, vals in grid.items()
                if g == first or g not in clashing
            }
        else:
            grid[k] = tuple(v)
    check_grid_cells(grid)
    return grid
