"""What the vectorised runners share: their view of a prepared scenario and the records.

:class:`_RunContext` is what a model's fast runner takes from a
:class:`~mavsim.sim.prepare.Prepared`; :func:`_records` assembles
:class:`~mavsim.records.ReplicationRecord` objects from columns of arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.errors import EngineError
from mavsim.models.registry import get_model

if TYPE_CHECKING:
    from mavsim.physics.energy import PowerModel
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


def _records(columns: dict[str, Any], n: int) -> list[Any]:
    """ReplicationRecords from columns (arrays or lists of length n, or scalars)."""
    from mavsim.records import REPLICATION_FIELDS, ReplicationRecord

    cols = []
    for name in REPLICATION_FIELDS:
        v = columns[name]
        if isinstance(v, np.ndarray):
            cols.append(v.tolist())
        elif isinstance(v, list):
            cols.append(v)
        else:
            cols.append([v] * n)
    if any(len(c) != n for c in cols):
        raise EngineError(f"record columns of unequal lengths (want {n} rows)")
    # map over the columns: half the cost of unpacking one zipped row per record
    return list(map(ReplicationRecord, *cols))
