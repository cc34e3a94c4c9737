"""The grid of a sweep: ``--grid`` parsing, merging with ``sweep:``, expansion into cells."""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import pyarrow as pa

from mavsim.errors import InputError
from mavsim.scenario.grid import grid_columns, merge_grid, parse_grid, parse_grid_item, tied_keys
from mavsim.scenario.sweep import check_grid, problems_text

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


# Grid parsing and merging live in the scenario leaf (mavsim.scenario.grid), so that a
# command checks its grid before it loads this package; they are re-exported here.
__all__ = [
    "Cell",
    "expand",
    "grid_columns",
    "merge_grid",
    "parse_grid",
    "parse_grid_item",
    "tied_keys",
]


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


def expand(scenario: Scenario, grid: Mapping[str, Sequence[Any]]) -> list[Cell]:
    """Expand a scenario over a grid into validated cells with their seeds.

    Every key and single value is first checked on its own
    (:func:`mavsim.scenario.sweep.check_grid`, so an error names the key and the value),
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
    check_grid(scenario, grid)
    columns = grid_columns(grid)
    root_seed = int(scenario.run.seed)
    keys = list(grid)
    cells: list[Cell] = []
    for index, combo in enumerate(itertools.product(*(grid[k] for k in keys))):
        raw = {k: v for key, v in zip(keys, combo, strict=True) for k in tied_keys(key)}
        try:
            resolved = replace_dotted(scenario, raw) if raw else scenario
        except InputError as exc:
            desc = ", ".join(f"{k}={v!r}" for k, v in raw.items())
            raise InputError(f"grid cell {index} ({desc}): {problems_text(exc)}") from None
        plain = scenario_to_dict(resolved)
        cell_values = {k: _dotted_get(plain, k) for k in columns}
        seed = cell_seed(root_seed, cell_values) if cell_values else root_seed
        plan_seed = resolved.run.plan_seed
        if plan_seed is None:  # common random plans (docs/metrics.md)
            plan_seed = root_seed
        # Both seeds are in range by construction (cell_seed, and the validated root
        # seed) and no cross-check reads them: replacing them needs no second validation
        # of the whole scenario (half the cost of expanding a grid).
        cell_scn = replace(resolved, run=replace(resolved.run, seed=seed, plan_seed=plan_seed))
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
