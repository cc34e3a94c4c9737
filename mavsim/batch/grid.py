"""The grid of a sweep: ``--grid`` parsing, merging with ``sweep:``, expansion into cells."""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pyarrow as pa

from mavsim.errors import InputError
from mavsim.limits import check_grid_cells
from mavsim.scenario.grid import check_unique, parse_grid_item, tied_keys

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: Keys the command line controls; sweeping them would be ambiguous.
_RESERVED_KEYS = ("run.replications", "run.engine")


# -- grid parsing --------------------------------------------------------------------------


def parse_grid(items: Iterable[str]) -> dict[str, tuple[Any, ...]]:
    """Parse several ``--grid`` arguments into an ordered ``{key: values}`` mapping.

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


# -- expansion -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    """One point of the grid.

    Attributes
    ----------
    index : int
        Position in the expansion (0-based); the ``cell`` column.
    values : dict
        Dotted key -> resolved value (as the validated scenario holds it, plain types).
    key : str
        Canonical description: JSON of `values` with sorted keys.
    seed : int
        The cell's root seed (``run.seed`` of :attr:`scenario`).
    scenario : Scenario
        The validated scenario of the cell, with ``run.seed = seed``.
    scenario_hash : str
        :func:`mavsim.scenario.scenario_hash` of :attr:`scenario`.
    terrain_hash : str or None
        The hash of the cell's loaded terrain (set by :func:`run_sweep` once the terrain
        is built; None before).
    """

    index: int
    values: dict[str, Any]
    key: str
    seed: int
    scenario: Scenario
    scenario_hash: str = ""
    terrain_hash: str | None = None

    def describe(self) -> str:
        """``"swarm.size=5, errors.recognition=0.1"`` (or ``"(no grid)"``)."""
        if not self.values:
            return "(no grid)"
        return ", ".join(f"{k}={v}" for k, v in self.values.items())


def _dotted_get(data: Mapping[str, Any], key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _canonical(values: Mapping[str, Any]) -> str:
    return json.dumps(dict(values), sort_keys=True, separators=(",", ":"), default=str)


def _reason(exc: InputError) -> str:
    """The problems of a scenario error without the file name (the grid is not a file)."""
    problems = getattr(exc, "problems", None)
    if problems:
        return "; ".join(f"{p.key}: {p.message}" if p.key else p.message for p in problems)
    return str(exc)


def expand(scenario: Scenario, grid: Mapping[str, Sequence[Any]]) -> list[Cell]:
    """Expand a scenario over a grid into validated cells with their seeds.

    Every single value is first checked on its own with
    :func:`mavsim.scenario.replace_dotted` (so an error names the key and the value),
    then every combination. Nothing is written.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; ``run.seed`` is the sweep's root seed.
    grid : mapping
        Dotted key -> values, in the order of expansion.

    Returns
    -------
    list of Cell
        The cartesian product in a fixed order (last key fastest).

    Raises
    ------
    InputError
        For a reserved, unknown or invalid key or value.
    """
    from mavsim.scenario import replace_dotted, scenario_hash, scenario_to_dict
    from mavsim.sim.streams import cell_seed

    grid = {k: tuple(v) for k, v in grid.items()}
    columns = grid_columns(grid)
    repeated = sorted({k for k in columns if columns.count(k) > 1})
    if repeated:
        raise InputError(f"grid: {', '.join(repeated)} set by two grid entries")
    for key, values in grid.items():
        for k in tied_keys(key):
            if k in _RESERVED_KEYS:
                raise InputError(
                    f"grid {k}: cannot be swept; set the sweep's replications and engine instead"
                )
        if not values:
            raise InputError(f"grid {key}: empty list of values")
        check_unique(key, values)
        for v in values:
            try:
                replace_dotted(scenario, dict.fromkeys(tied_keys(key), v))
            except InputError as exc:
                raise InputError(f"grid: {key}={v!r}: {_reason(exc)}") from None
    root_seed = int(scenario.run.seed)
    keys = list(grid)
    cells: list[Cell] = []
    for index, combo in enumerate(itertools.product(*(grid[k] for k in keys))):
        raw = {k: v for key, v in zip(keys, combo, strict=True) for k in tied_keys(key)}
        try:
            resolved = replace_dotted(scenario, raw) if raw else scenario
        except InputError as exc:
            desc = ", ".join(f"{k}={v!r}" for k, v in raw.items())
            raise InputError(f"grid cell {index} ({desc}): {_reason(exc)}") from None
        plain = scenario_to_dict(resolved)
        cell_values = {k: _dotted_get(plain, k) for k in columns}
        seed = cell_seed(root_seed, cell_values) if cell_values else root_seed
        fixed = {"run.seed": seed}
        if resolved.run.plan_seed is None:  # common random plans (docs/metrics.md)
            fixed["run.plan_seed"] = root_seed
        cell_scn = replace_dotted(resolved, fixed)
        cells.append(
            Cell(
                index,
                cell_values,
                _canonical(cell_values),
                seed,
                cell_scn,
                scenario_hash(cell_scn),
            )
        )
    keys_seen = {c.key for c in cells}
    if len(keys_seen) != len(cells):
        raise InputError("grid: two cells resolve to the same values (e.g. 1 and 1.0)")
    return cells


def _grid_type(values: Sequence[Any]) -> str:
    """The Arrow type name of a grid column: one type for every shard of the sweep."""
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return "bool"
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return "int64"
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return "float64"
    if all(isinstance(v, str) for v in present):
        return "string"
    return "json"


def _grid_column(value: Any, type_name: str, n: int) -> pa.Array:
    if type_name == "json":
        return pa.array([json.dumps(value, default=str)] * n, type=pa.string())
    arrow = {
        "bool": pa.bool_(),
        "int64": pa.int64(),
        "float64": pa.float64(),
        "string": pa.string(),
    }[type_name]
    if value is not None and type_name == "float64":
        value = float(value)
    return pa.array([value] * n, type=arrow)


def _jsonable_grid(grid: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    return json.loads(json.dumps({k: list(v) for k, v in grid.items()}, default=str))


def _normal_grid(grid: Mapping[str, Sequence[Any]]) -> dict[str, list[str]]:
    """A grid as a set of keys with sets of values.

    The order of keys and values does not change which cells a sweep has (and cells are
    matched by value), so it does not make another sweep.
    """
    jsonable = _jsonable_grid(grid)
    return {
        k: sorted(json.dumps(v, sort_keys=True) for v in jsonable[k]) for k in sorted(jsonable)
    }
