"""Overrides: ``KEY=VALUE`` strings whose dotted keys win over the file."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from mavsim._yaml import parse
from mavsim.errors import OVERRIDE_FILE, Problem
from mavsim.scenario.schema import (
    _TOP_LEAVES,
    SECTIONS,
    _section_fields,
    schema,
)
from mavsim.scenario.validate import (
    _check_sweep_cells,
    _check_sweep_entry,
    _Ctx,
    _put,
    _unknown_key,
)


def _apply_overrides(
    overrides: Sequence[str],
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
    problems: list[Problem],
) -> None:
    """Parse ``KEY=VALUE`` strings into ``explicit`` (they win over the file)."""
    keys = schema()
    ctx = _Ctx(OVERRIDE_FILE)
    for text in overrides:
        key, sep, raw = str(text).partition("=")
        key = key.strip()
        if not sep or not key:
            ctx.add((), key, f"expected KEY=VALUE, got {text!r}; e.g. swarm.size=7")
            continue
        located = parse(raw)
        if located.problems:
            for _, _, msg in located.problems:
                ctx.add((), key, f"cannot read the value {raw!r}: {msg}")
            continue
        value = located.data
        if key.startswith("sweep."):
            checked = _check_sweep_entry(key[len("sweep.") :], value, ctx, ())
            if checked is not None:
                grid = dict(explicit.get("sweep", {}))
                grid[key[len("sweep.") :]] = checked
                explicit["sweep"] = grid
                _check_sweep_cells(grid, ctx, (), key)
            continue
        if key in SECTIONS or key == "sweep":
            # `swarm={size: 3}`: the key is a whole section
            ctx.add(
                (),
                key,
                f"{key} is a section: an override takes one dotted key, not a mapping of "
                f"keys; e.g. {key}.{_section_fields(key)[0] if key in SECTIONS else 'swarm.size'}"
                "=VALUE",
            )
            continue
        if key not in keys:
            section, _, leaf = key.rpartition(".")
            allowed = (
                _section_fields(section) if section in SECTIONS else (*_TOP_LEAVES, *SECTIONS)
            )
            prefix = f"{section}." if section in SECTIONS else ""
            name = leaf if section in SECTIONS else key
            _unknown_key(ctx, (), prefix, name, allowed)
            continue
        _put(keys[key], value, ctx, (), explicit, where)
    problems.extend(ctx.problems)
