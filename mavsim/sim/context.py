"""What the vectorised runners share: their view of a prepared scenario and the records.

:class:`_RunContext` is what a model's fast runner takes from a
:class:`~mavsim.sim.prepare.Prepared`; :func:`_records` wraps the runner's columns of
arrays in a :class:`~mavsim.record_columns.RecordColumns` (no record objects are built).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mavsim.errors import EngineError
from mavsim.models.registry import get_model

if TYPE_CHECKING:
    from mavsim.physics.energy import PowerModel
    from mavsim.record_columns import RecordColumns
    from mavsim.scenario import Scenario
    from mavsim.sim.prepare import Prepared
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

__all__: list[str] = []


@dataclass
class _RunContext:
    """What the fast engine takes from a prepared scenario."""

    prepared: Prepared  # the one owner of each replication's landmarks and mission
    terrain: Terrain
    lgraph: LandmarkGraph | None
    power: PowerModel
    streets: Any = None  # mavsim.sim.prepare.StreetIndex, for its cached next hops
    terrain_hash: str | None = None


def _context(prepared: Prepared | None, scenario: Scenario) -> _RunContext:
    """Terrain, landmark graph and power model, from `prepared` or built here."""
    from mavsim.sim.prepare import prepare

    if prepared is None or not prepared.compatible(scenario):
        prepared = prepare(scenario)
    return _RunContext(
        prepared=prepared,
        terrain=prepared.terrain,
        lgraph=prepared.lgraph,
        power=prepared.power,
        streets=prepared.streets,
        terrain_hash=prepared.terrain_hash if get_model(scenario.model).street_tables else None,
    )


def _fixed_lgraph(ctx: _RunContext) -> LandmarkGraph:
    """The landmark graph shared by all replications (landmarks not per replication)."""
    lgraph = ctx.prepared.lgraph
    if lgraph is None:
        raise EngineError("the landmark set is drawn per replication: no fixed landmark graph")
    return lgraph


def _records(columns: dict[str, Any], n: int) -> RecordColumns:
    """The records of `n` replications from columns (arrays or lists of length n, or scalars).

    Raises
    ------
    EngineError
        If a column's length is not `n` (or a field is missing).
    """
    from mavsim.record_columns import RecordColumns

    # the records stay columns: building one object per replication cost a fifth of the
    # engine's time, and every writer and summary turned them back into columns
    return RecordColumns(columns, n)
