"""A sweep's grid checked against its scenario, key by key and value by value.

The checks that need the scenario but not its cells: a grid column set twice, a reserved
key, an empty or repeated list, and every single value validated on its own with
:func:`~mavsim.scenario.load.replace_dotted` (so an error names the key and the value).
They cost one validation per value, not per cell, and load nothing beyond the scenario
package, so ``mavsim sweep`` refuses a bad grid before it imports the sweep machinery;
:func:`mavsim.batch.expand` runs them again before it checks every combination.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mavsim.errors import InputError
from mavsim.scenario.grid import check_unique, grid_columns, tied_keys
from mavsim.scenario.load import replace_dotted
from mavsim.scenario.spec import Scenario

__all__ = ["RESERVED_KEYS", "check_grid", "problems_text"]

#: Keys the command line controls; sweeping them would be ambiguous.
RESERVED_KEYS = ("run.replications", "run.engine")


def problems_text(exc: InputError) -> str:
    """The problems of a scenario error without the file name (the grid is not a file)."""
    problems = getattr(exc, "problems", None)
    if problems:
        return "; ".join(f"{p.key}: {p.message}" if p.key else p.message for p in problems)
    return str(exc)


def check_grid(scenario: Scenario, grid: Mapping[str, Sequence[Any]]) -> None:
    """Check every key and every single value of a grid against ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The base scenario of the sweep.
    grid : mapping
        Dotted key (tied keys joined by ``+``) -> values.

    Raises
    ------
    InputError
        For a key set by two entries, a reserved, unknown or invalid key, an empty or
        repeated list, or a value the key does not allow (``grid: swarm.size=0: ...``).
    """
    columns = grid_columns(grid)
    repeated = sorted({k for k in columns if columns.count(k) > 1})
    if repeated:
        raise InputError(f"grid: {', '.join(repeated)} set by two grid entries")
    for key, values in grid.items():
        for k in tied_keys(key):
            if k in RESERVED_KEYS:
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
                raise InputError(f"grid: {key}={v!r}: {problems_text(exc)}") from None
