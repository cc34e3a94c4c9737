"""Checking a parsed document key by key, collecting every problem with its position."""

from __future__ import annotations

import difflib
import math
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import fields, is_dataclass
from typing import Any

from mavsim._yaml import Located
from mavsim._yaml import Path as TreePath
from mavsim.errors import InputError, Problem
from mavsim.limits import MAX_GRID_CELLS, MAX_SWARM_SIZE, MAX_VALUES
from mavsim.scenario.grid import parse_grid_item
from mavsim.scenario.schema import (
    _TOP_LEAVES,
    SECTIONS,
    KeyInfo,
    _allowed_text,
    _section_fields,
    _show,
    _strip_optional,
    schema,
    subsections,
)
from mavsim.scenario.spec import MAV_ERRORS_ALLOWED, BlackoutSpec, ErrorDist, PerMavErrors


class _Ctx:
    """Where problems go, and how tree paths map to file positions."""

    def __init__(self, file: str, located: Located | None = None) -> None:
        self.file = file
        self.located = located
        self.problems: list[Problem] = []

    def pos(self, path: TreePath, *, on_key: bool = False) -> tuple[int | None, int | None]:
        if self.located is None:
            return (None, None)
        table = self.located.key_pos if on_key else self.located.value_pos
        p = table.get(path)
        if p is None and not on_key:
            p = self.located.key_pos.get(path)
        while p is None and path:
            # fall back to the nearest enclosing key that has a position
            path = path[:-1]
            p = self.located.key_pos.get(path) or self.located.value_pos.get(path)
        return p if p is not None else (None, None)

    def add(self, path: TreePath, key: str, message: str, *, on_key: bool = False) -> None:
        if not on_key and self.located is not None and self._reported(path):
            return  # the YAML reader already said what is wrong with this value
        line, col = self.pos(path, on_key=on_key)
        self.problems.append(Problem(self.file, line, col, key, message))

    def _reported(self, path: TreePath) -> bool:
        assert self.located is not None
        return any(path[: len(p)] == p for _, p, _ in self.located.problems if p)

    def location(self, path: TreePath) -> tuple[str, int | None, int | None]:
        line, col = self.pos(path)
        return (self.file, line, col)


_MISSING = object()


def _check_value(
    tp: Any, meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    """Check and convert one value; return ``_MISSING`` (and record why) if it is bad."""
    if meta.get("per_mav"):
        return _check_mav_errors(meta, value, ctx, path, key)
    inner, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        ctx.add(path, key, f"null is not allowed; {_allowed_text(tp, meta)}")
        return _MISSING

    def bad_type() -> Any:
        ctx.add(path, key, f"wrong type: got {_show(value)}; {_allowed_text(tp, meta)}")
        return _MISSING

    is_scalar = _scalar_type(inner, value)
    if is_scalar is False:
        return bad_type()
    if is_scalar:
        out = _to_float(tp, meta, value, ctx, path, key) if inner is float else value
        if out is _MISSING:
            return _MISSING
        return _check_constraints(tp, meta, out, ctx, path, key, shown=value)
    if typing.get_origin(inner) is tuple:
        return _check_tuple(tp, inner, meta, value, ctx, path, key)
    if is_dataclass(inner):
        if not isinstance(value, dict):
            return bad_type()
        return _check_record(inner, value, ctx, path, key)
    return value


def _check_mav_errors(
    meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    """An error probability: a number, a list of one per MAV, or a distribution."""
    number_meta = {**meta, "per_mav": False}
    if isinstance(value, list):
        if not value:
            ctx.add(path, key, f"an empty list; {_allowed_text(float, meta)}")
            return _MISSING
        if len(value) > MAX_SWARM_SIZE:
            ctx.add(path, key, f"a list of {len(value):,} values; at most {MAX_SWARM_SIZE:,}")
            return _MISSING
        items = [
            _check_value(float, number_meta, item, ctx, (*path, i), f"{key}[{i}]")
            for i, item in enumerate(value)
        ]
        return _MISSING if any(x is _MISSING for x in items) else PerMavErrors(items)
    if isinstance(value, dict):
        missing = [k for k in ("mean", "sd") if k not in value]
        if missing:
            ctx.add(
                path,
                key,
                f"a distribution without {' and '.join(missing)}; allowed: {MAV_ERRORS_ALLOWED}",
            )
            return _MISSING
        got = _check_record(ErrorDist, value, ctx, path, key)
        if got is _MISSING:
            return _MISSING
        if got.sd**2 >= got.mean * (1.0 - got.mean):
            ctx.add(
                path,
                key,
                f"no Beta distribution has mean {got.mean:g} and sd {got.sd:g} (sd^2 must be "
                f"below mean (1 - mean) = {got.mean * (1.0 - got.mean):g}); "
                f"{_allowed_text(float, meta)}",
            )
            return _MISSING
        return got
    if isinstance(value, bool) or not isinstance(value, int | float):
        what = "null" if value is None else _show(value)
        ctx.add(path, key, f"wrong type: got {what}; {_allowed_text(float, meta)}")
        return _MISSING
    return _check_value(float, number_meta, value, ctx, path, key)


def _scalar_type(inner: Any, value: Any) -> bool | None:
    """Whether `value` has the scalar type `inner` (a bool is no number); None when `inner`
    is not a scalar type."""
    if inner is bool:
        return isinstance(value, bool)
    if inner in (int, float):
        kinds = int if inner is int else int | float
        return isinstance(value, kinds) and not isinstance(value, bool)
    if inner is str:
        return isinstance(value, str)
    return None


def _to_float(
    tp: Any, meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    """`value` (an int or float) as a finite float, else ``_MISSING`` (and why)."""
    try:
        out = float(value)
    except OverflowError:
        ctx.add(path, key, f"{_show(value)} is too large; {_allowed_text(tp, meta)}")
        return _MISSING
    if not math.isfinite(out):
        ctx.add(path, key, f"{_show(value)} is not a finite number; {_allowed_text(tp, meta)}")
        return _MISSING
    return out


def _check_constraints(
    tp: Any,
    meta: dict[str, Any],
    value: Any,
    ctx: _Ctx,
    path: TreePath,
    key: str,
    shown: Any = None,
) -> Any:
    choices = meta.get("choices")
    if choices and value not in choices:
        close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        ctx.add(
            path, key, f"{_show(value)} is not a valid choice{hint}; {_allowed_text(tp, meta)}"
        )
        return _MISSING
    if isinstance(value, int | float) and not isinstance(value, bool):
        lo, hi = meta.get("lo"), meta.get("hi")
        bad = (lo is not None and (value <= lo if meta.get("lo_open") else value < lo)) or (
            hi is not None and (value >= hi if meta.get("hi_open") else value > hi)
        )
        if bad:
            ctx.add(
                path,
                key,
                f"{_show(value if shown is None else shown)} is out of range; "
                f"{_allowed_text(tp, meta)}",
            )
            return _MISSING
    return value


def _check_tuple(
    tp: Any, inner: Any, meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    if not isinstance(value, list):
        ctx.add(path, key, f"wrong type: got {_show(value)}; {_allowed_text(tp, meta)}")
        return _MISSING
    args = typing.get_args(inner)
    if len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
    else:
        if len(value) != len(args):
            ctx.add(
                path,
                key,
                f"wrong length: got a list of {len(value)} values; {_allowed_text(tp, meta)}",
            )
            return _MISSING
        item_types = list(args)
    items = []
    ok = True
    for i, (item_tp, item) in enumerate(zip(item_types, value, strict=True)):
        if item_tp is str and isinstance(item, int) and not isinstance(item, bool):
            # node ids such as 12 are names: YAML reads them as integers
            item = str(item)
        item_meta = {"doc": meta.get("doc")} if not is_dataclass(item_tp) else {}
        got = _check_value(item_tp, item_meta, item, ctx, (*path, i), f"{key}[{i}]")
        ok = ok and got is not _MISSING
        items.append(got)
    return tuple(items) if ok else _MISSING


def _unknown_key(
    ctx: _Ctx, path: TreePath, prefix: str, name: str, allowed: Sequence[str]
) -> None:
    """Report an unknown key with the closest known key as a suggestion."""
    dotted = f"{prefix}{name}"
    suggestion = _suggest(name, prefix, allowed)
    if suggestion:
        msg = f"unknown key {name!r}; did you mean {suggestion}?"
    else:
        msg = f"unknown key {name!r}; allowed: {', '.join(allowed)}"
    ctx.add(path, dotted, msg, on_key=True)


def _suggest(name: str, prefix: str, allowed: Sequence[str]) -> str | None:
    """The closest key, in this section first, then anywhere in the schema."""
    local = difflib.get_close_matches(name, list(allowed), n=1, cutoff=0.7)
    if local:
        return f"{prefix}{local[0]}"
    everywhere = [*schema(), *SECTIONS]
    leaves: dict[str, list[str]] = {}
    for k in everywhere:
        leaves.setdefault(k.rsplit(".", 1)[-1], []).append(k)
    close = difflib.get_close_matches(name, list(leaves), n=1, cutoff=0.75)
    if close:
        return " or ".join(leaves[close[0]][:3])
    full = difflib.get_close_matches(f"{prefix}{name}", everywhere, n=1, cutoff=0.75)
    if full:
        return full[0]
    local = difflib.get_close_matches(name, list(allowed), n=1, cutoff=0.6)
    return f"{prefix}{local[0]}" if local else None


def _check_record(cls: Any, value: dict[str, Any], ctx: _Ctx, path: TreePath, key: str) -> Any:
    """A list item that is itself a record (e.g. one blackout)."""
    hints = typing.get_type_hints(cls)
    flds = {f.name: f for f in fields(cls)}
    kwargs: dict[str, Any] = {}
    ok = True
    for name, item in value.items():
        sub = (*path, name)
        if name not in flds:
            _unknown_key(ctx, sub, f"{key}.", name, list(flds))
            ok = False
            continue
        got = _check_value(hints[name], dict(flds[name].metadata), item, ctx, sub, f"{key}.{name}")
        if got is _MISSING:
            ok = False
        else:
            kwargs[name] = got
    if not ok:
        return _MISSING
    record = cls(**kwargs)
    if isinstance(record, BlackoutSpec) and record.end_s < record.start_s:
        ctx.add(
            (*path, "end_s") if "end_s" in value else path,
            f"{key}.end_s",
            f"end_s {record.end_s:g} is before start_s {record.start_s:g}; "
            "allowed: end_s >= start_s",
        )
        return _MISSING
    return record


# ------------------------------------------------------------------ the document walk


def _collect(
    data: Any,
    ctx: _Ctx,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    """Check a whole document; put each good explicit value in ``explicit``."""
    if not isinstance(data, dict):
        what = "a list" if isinstance(data, list) else _show(data)
        ctx.add(
            (),
            "",
            f"the top level must be a mapping of sections, got {what}; "
            f"allowed keys: {', '.join((*_TOP_LEAVES, *SECTIONS, 'sweep'))}",
        )
        return
    keys = schema()
    top_allowed = (*_TOP_LEAVES, *SECTIONS, "sweep")
    for name, value in data.items():
        path: TreePath = (name,)
        if name in _TOP_LEAVES:
            _put(keys[name], value, ctx, path, explicit, where)
        elif name in SECTIONS:
            if value is None:
                continue  # an empty section: all defaults
            if not isinstance(value, dict):
                ctx.add(
                    path,
                    name,
                    f"expected a mapping of {name} keys, got "
                    f"{_show(value)}; allowed keys: {', '.join(_section_fields(name))}",
                )
                continue
            allowed = _section_fields(name)
            for sub, item in value.items():
                if sub in subsections(name):
                    _collect_subsection(f"{name}.{sub}", item, ctx, explicit, where)
                    continue
                if sub not in allowed:
                    _unknown_key(ctx, (name, sub), f"{name}.", sub, allowed)
                    continue
                _put(keys[f"{name}.{sub}"], item, ctx, (name, sub), explicit, where)
        elif name == "sweep":
            _collect_sweep(value, ctx, explicit, where)
        elif name in keys:
            # a dotted key at the top level (`swarm.size: 7`), as on the command line
            _put(keys[name], value, ctx, path, explicit, where)
        else:
            _unknown_key(ctx, path, "", name, top_allowed)


def _collect_subsection(
    prefix: str,
    value: Any,
    ctx: _Ctx,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    """The keys of a sub-section mapping such as ``energy: {radio: {send_j: ...}}``."""
    path: TreePath = tuple(prefix.split("."))
    if value is None:
        return  # an empty sub-section: all defaults
    keys = schema()
    allowed = [k.rsplit(".", 1)[1] for k in keys if k.startswith(prefix + ".")]
    if not isinstance(value, dict):
        ctx.add(
            path,
            prefix,
            f"expected a mapping of {prefix} keys, got {_show(value)}; allowed keys: "
            f"{', '.join(allowed)}",
        )
        return
    for leaf, item in value.items():
        if leaf not in allowed:
            _unknown_key(ctx, (*path, leaf), f"{prefix}.", leaf, allowed)
            continue
        _put(keys[f"{prefix}.{leaf}"], item, ctx, (*path, leaf), explicit, where)


def _put(
    info: KeyInfo,
    value: Any,
    ctx: _Ctx,
    path: TreePath,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    got = _check_value(info.type, info.meta, value, ctx, path, info.key)
    where[info.key] = ctx.location(path)
    if got is not _MISSING:
        explicit[info.key] = got


def _collect_sweep(
    value: Any,
    ctx: _Ctx,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    if value is None:
        return
    if not isinstance(value, dict):
        ctx.add(
            ("sweep",),
            "sweep",
            f"expected a mapping of dotted keys to lists of "
            f"values, got {_show(value)}; e.g. swarm.size: [1, 3, 5]",
        )
        return
    grid: dict[str, tuple[Any, ...]] = dict(explicit.get("sweep", {}))
    for key, values, path in _flatten_sweep(value, ("sweep",), ""):
        checked = _check_sweep_entry(key, values, ctx, path)
        if checked is not None:
            grid[key] = checked
    where["sweep"] = ctx.location(("sweep",))
    explicit["sweep"] = grid
    _check_sweep_cells(grid, ctx, ("sweep",), "sweep")


def _check_sweep_cells(
    grid: Mapping[str, Sequence[Any]], ctx: _Ctx, path: TreePath, key: str
) -> None:
    """A sweep of more than ``MAX_GRID_CELLS`` cells is a problem of the file."""
    cells = math.prod(len(v) for v in grid.values())
    if cells > MAX_GRID_CELLS:
        shape = " x ".join(f"{len(v)} {k}" for k, v in grid.items())
        ctx.add(
            path,
            key,
            f"the grid ({shape}) has {cells:,} cells; at most {MAX_GRID_CELLS:,}; sweep "
            "fewer values per key",
        )


def _flatten_sweep(
    value: dict[str, Any], path: TreePath, prefix: str
) -> Iterator[tuple[str, Any, TreePath]]:
    """``{swarm: {size: [..]}}`` and ``{swarm.size: [..]}`` both name ``swarm.size``."""
    for k, v in value.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in schema() and prefix.count(".") < 3:
            yield from _flatten_sweep(v, (*path, k), key + ".")
        else:
            yield key, v, (*path, k)


def _check_sweep_entry(key: str, values: Any, ctx: _Ctx, path: TreePath) -> tuple[Any, ...] | None:
    keys = schema()
    dotted = f"sweep.{key}"
    if key not in keys:
        suggestion = difflib.get_close_matches(key, list(keys), n=1, cutoff=0.6)
        if suggestion is None or not suggestion:
            leaf = key.rsplit(".", 1)[-1]
            suggestion = [k for k in keys if k.endswith("." + leaf) or k == leaf][:1]
        hint = (
            f"; did you mean {suggestion[0]}?"
            if suggestion
            else ("; allowed: a dotted key such as swarm.size")
        )
        ctx.add(path, dotted, f"{key!r} is not a scenario key{hint}", on_key=True)
        return None
    if isinstance(values, str) and values.strip():
        # The same list-and-range syntax as a grid item: "1-21:2", "0.1,0.2,0.3".
        try:
            values = list(parse_grid_item(f"{key}={values}")[1])
        except InputError as exc:
            # the problem already names the key: drop the message's own mention of it
            text = str(exc)
            for prefix in (f"{key}: ", f"{key} "):
                text = text.removeprefix(prefix)
            ctx.add(path, dotted, f"{text}; e.g. [1, 3, 5] or '1-21:2'")
            return None
    if not isinstance(values, list) or not values:
        ctx.add(
            path,
            dotted,
            f"expected a non-empty list of values or a range, got {_show(values)}; "
            "e.g. [1, 3, 5] or '1-21:2'",
        )
        return None
    if len(values) > MAX_VALUES:
        ctx.add(
            path,
            dotted,
            f"{len(values):,} values; at most {MAX_VALUES:,} per key; list fewer values",
        )
        return None
    info = keys[key]
    # a sweep of an error probability lists numbers: a grid column holds one number a cell
    tp, meta = (
        (float, {**info.meta, "per_mav": False})
        if info.meta.get("per_mav")
        else (
            info.type,
            info.meta,
        )
    )
    out = []
    ok = True
    for i, item in enumerate(values):
        got = _check_value(tp, meta, item, ctx, (*path, i), f"{dotted}[{i}]")
        ok = ok and got is not _MISSING
        out.append(got)
    return tuple(out) if ok else None
