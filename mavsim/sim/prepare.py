"""What every replication of a scenario shares, built once: :func:`prepare` -> :class:`Prepared`.

Loading a terrain (an OSM file, a legacy map) and building its landmark graph can take far
longer than a replication, so they are done once per scenario and reused. A
:class:`Prepared` holds:

- the terrain and an integer index of its street graph (node ids in sorted order,
  neighbour lists sorted by id, edge lengths), used by the ``mavsim-java`` model;
- the landmark set and landmark graph when they are fixed, or the recipe to draw them per
  replication (``landmarks.per_replication``) from the ``landmarks`` stream;
- the fixed flight plan when ``mission.per_replication`` is false;
- the power model;
- next-hop tables: for a target node, the next hop of every street node on a shortest
  path toward it (one ``int32`` array of V entries per target, computed lazily with
  scipy's Dijkstra), kept in LRU caches bounded by bytes
  (:data:`NEXT_HOPS_CACHE_BYTES`, :data:`HOP_ARRAYS_CACHE_BYTES`). Never a V x V matrix:
  the carleton map with 335 landmark targets needs 335 x 3511 x 4 bytes = 4.7 MB, which
  the bounds hold whole; a 100 x 100 grid whose landmark set is drawn per replication
  meets up to 10,000 targets, 400 MB of tables that the bounds never let accumulate.

Shortest paths that tie (common on grids) are resolved by scipy's Dijkstra from the
target: the designated next hop of ``v`` is its predecessor in the shortest-path tree
rooted at the target. Any shortest path is equally valid (docs/model.md 3.4); with fair vote
ties the round accuracy does not depend on the choice.

:meth:`Prepared.plan` is the one owner of what replication ``r`` flies (its landmark set,
landmark graph and mission): both engines, ``validate``, ``show``, ``plan`` and
``replay`` ask it, so they cannot draw different plans from different streams.
:meth:`Prepared.plans` is its bulk variant for the vectorised engine.

A :class:`Prepared` is picklable (the caches are dropped and rebuilt lazily in the worker),
so sweeps can ship it to worker processes, or rebuild it there with :func:`prepare`.
"""

from __future__ import annotations

import itertools
from array import array
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.errors import InputError
from mavsim.models.registry import get_model
from mavsim.sim.streams import plan_seed_of, plan_stream, streams_for
from mavsim.terrain.csgraph import BoundedCache

if TYPE_CHECKING:
    from mavsim.mission import Mission
    from mavsim.physics.energy import PowerModel
    from mavsim.scenario import Scenario
    from mavsim.sim.streams import Streams
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = [
    "HOP_ARRAYS_CACHE_BYTES",
    "NEXT_HOPS_CACHE_BYTES",
    "Prepared",
    "ReplicationPlan",
    "StreetIndex",
    "plan_replication",
    "prepare",
]

#: Bytes of next-hop tables (4 bytes per street node and target) a :class:`StreetIndex`
#: keeps. 64 MiB hold every landmark target of the original maps many times over (carleton:
#: 335 targets x 3,511 nodes = 4.7 MB), so a fixed landmark set searches each target once
#: in a run; a 100 x 100 grid keeps 1,677 of its 10,000 possible targets. A landmark set
#: drawn per replication draws its targets at random, where no bound would give many hits
#: and a miss costs one Dijkstra search of the streets (about 1 ms at 10,000 nodes).
NEXT_HOPS_CACHE_BYTES = 64 * 2**20

#: Bytes of the ``array('i')`` copies of next-hop tables (:meth:`Prepared.hop_array`, the
#: mavsim-java DES's per-round lookups, which leave the ``int32`` tables uncached), 4
#: bytes per node and target: half the bound of :data:`NEXT_HOPS_CACHE_BYTES` (the DES
#: flies one tour at a time, a few targets at once), still every target of carleton.
HOP_ARRAYS_CACHE_BYTES = 32 * 2**20

#: Next-hop trees searched in one scipy call hold scipy's output (distances, 8 bytes per
#: node and target, and predecessors, 4) at most this many bytes at once.
_SEARCH_BLOCK_BYTES = 32 * 2**20


def _next_hops_cache() -> BoundedCache:
    return BoundedCache(NEXT_HOPS_CACHE_BYTES)


def _hop_arrays_cache() -> BoundedCache:
    return BoundedCache(HOP_ARRAYS_CACHE_BYTES)


class _HopArray:
    """An ``array('i')`` with its ``nbytes`` (what a :class:`BoundedCache` counts)."""

    __slots__ = ("nbytes", "table")

    def __init__(self, table: array[int]) -> None:
        self.table = table
        self.nbytes = table.itemsize * len(table)


@dataclass(eq=False)
class StreetIndex:
    """The street graph as integer arrays (for the synchronous-round model).

    Attributes
    ----------
    ids : list of str
        Node ids, sorted; node ``i`` is ``ids[i]``.
    index : dict of str to int
        Node id -> index.
    neighbours : list of list of int
        ``neighbours[i]``: the indices of the neighbours of node ``i``, in id order.
    lengths_m : list of list of float
        ``lengths_m[i][j]``: length of the edge to ``neighbours[i][j]`` (m).
    """

    ids: list[str]
    index: dict[str, int]
    neighbours: list[list[int]]
    lengths_m: list[list[float]]
    _csr: Any = field(default=None, repr=False)
    _next: BoundedCache = field(default_factory=_next_hops_cache, repr=False)

    @classmethod
    def from_terrain(cls, terrain: Terrain) -> StreetIndex:
        """Index the street graph of `terrain` (from its CSR arrays, which the landmark
        adjacency shares: no per-edge lookups in Python)."""
        from mavsim.terrain.csgraph import street_csr

        nodes, matrix = street_csr(terrain.graph)
        ids = [str(n) for n in nodes]
        index = {n: i for i, n in enumerate(ids)}
        cols = matrix.indices.tolist()
        data = matrix.data.tolist()
        bounds = list(itertools.pairwise(matrix.indptr.tolist()))
        neighbours = [cols[a:b] for a, b in bounds]
        lengths = [data[a:b] for a, b in bounds]
        out = cls(ids, index, neighbours, lengths)
        out._csr = matrix
        return out

    def _matrix(self) -> Any:
        if self._csr is None:
            from scipy.sparse import csr_matrix

            rows, cols, data = [], [], []
            for i, (nbrs, lens) in enumerate(zip(self.neighbours, self.lengths_m, strict=True)):
                rows.extend([i] * len(nbrs))
                cols.extend(nbrs)
                data.extend(lens)
            n = len(self.ids)
            self._csr = csr_matrix((np.asarray(data, dtype=float), (rows, cols)), shape=(n, n))
        return self._csr

    def next_hops(self, target: int) -> np.ndarray:
        """Next hop of every node toward node `target` on a shortest street path.

        Parameters
        ----------
        target : int
            Index of the target node.

        Returns
        -------
        numpy.ndarray of int32
            ``hops[v]``: the neighbour of ``v`` to move to; ``hops[target] = target``;
            ``-1`` where the target is unreachable. Kept in an LRU cache bounded by
            :data:`NEXT_HOPS_CACHE_BYTES`.
        """
        got = self._next.peek(int(target))
        return got if got is not None else self.next_hops_many([target])[0]

    def next_hops_many(self, targets: Sequence[int], keep: bool = True) -> list[np.ndarray]:
        """:meth:`next_hops` of each of `targets`; `keep` False leaves the tables searched
        here out of the cache (a caller that keeps its own copy of them).

        The missing tables are searched together (multi-source scipy calls of at most
        :data:`_SEARCH_BLOCK_BYTES`), with a progress bar on a terminal when they are many
        on a big map (a search of the whole street graph each). The tables returned are
        held here, so a bounded cache that evicts some of them while the rest are searched
        costs no second search.
        """
        from mavsim.progress import stage_progress

        wanted = [int(t) for t in targets]
        have, missing = self._next.peek_many(wanted)
        n = len(self.ids)
        bar = stage_progress(
            len(missing),
            "targets",
            f"next-hop tables of {n:,} street nodes",
            worth=len(missing) * n > 20_000_000,
        )
        step = max(1, _SEARCH_BLOCK_BYTES // (12 * max(n, 1)))
        try:
            for lo in range(0, len(missing), step):
                block = missing[lo : lo + step]
                for t, hops in zip(block, self._search(block), strict=True):
                    have[t] = hops
                    if keep:
                        self._next.put(t, hops)
                bar.update(len(block))
        finally:
            bar.close()
        return [have[t] for t in wanted]

    def _search(self, targets: list[int]) -> list[np.ndarray]:
        """The next-hop tables of `targets`, from one scipy Dijkstra call.

        Each row of a multi-source call is the single-source search's, predecessors and
        their ties included; on the symmetric street matrix ``directed=True`` relaxes
        the same edges in the same order as ``directed=False`` (which also walks the
        transpose, copied on every call, and finds nothing shorter there).
        """
        from scipy.sparse.csgraph import dijkstra

        _, pred = dijkstra(
            self._matrix(), directed=True, indices=targets, return_predecessors=True
        )
        out = []
        for t, row in zip(targets, np.atleast_2d(pred), strict=True):
            hops = np.array(row, dtype=np.int32)  # a copy: a view would keep all rows alive
            hops[hops < 0] = -1  # scipy marks the root and unreachable nodes with -9999
            hops[t] = t
            out.append(hops)
        return out

    def __getstate__(self) -> dict[str, Any]:
        # Caches are cheap to rebuild; do not ship them to worker processes.
        state = dict(self.__dict__)
        state["_csr"] = None
        state["_next"] = _next_hops_cache()
        return state


@dataclass(frozen=True, eq=False)
class ReplicationPlan:
    """What one replication flies.

    Attributes
    ----------
    landmarks : tuple of str
        The selected landmark set (sorted ids), before the landmark graph drops any.
    lgraph : LandmarkGraph
        The landmark graph over it.
    mission : Mission
        The flight plan.
    """

    landmarks: tuple[str, ...]
    lgraph: LandmarkGraph
    mission: Mission


def landmarks_per_replication(scenario: Scenario) -> bool:
    """Whether each replication draws its own landmark set (``landmarks.per_replication``)."""
    spec = scenario.landmarks
    return spec.select == "random" and bool(spec.per_replication)


def mission_shared(scenario: Scenario) -> bool:
    """Whether one mission serves every replication.

    ``mission.per_replication: false`` shares the plan drawn from the plan seed, but only
    over a fixed landmark set: a landmark set drawn per replication gets a mission drawn
    from that replication's ``mission`` stream.
    """
    return not scenario.mission.per_replication and not landmarks_per_replication(scenario)


@dataclass(eq=False)
class Prepared:
    """Everything the replications of one scenario share.

    Attributes
    ----------
    scenario : Scenario
        The scenario it was prepared for (replications may use a copy that differs only in
        keys that do not touch terrain, landmarks or mission, e.g. ``swarm.size``).
    terrain : Terrain
        The loaded terrain.
    power : PowerModel
        The power model of ``energy.model``.
    landmarks : tuple of str or None
        The fixed landmark set, or None when it is drawn per replication.
    lgraph : LandmarkGraph or None
        The landmark graph over ``landmarks`` (None when drawn per replication).
    mission : Mission or None
        The one plan shared by all replications (``mission.per_replication: false``), else
        None.
    streets : StreetIndex
        Integer index of the street graph, with cached next-hop tables.
    """

    scenario: Scenario
    terrain: Terrain
    power: PowerModel
    landmarks: tuple[str, ...] | None
    lgraph: LandmarkGraph | None
    mission: Mission | None
    streets: StreetIndex
    _terrain_hash: str | None = field(default=None, repr=False)
    _positions: dict[str, tuple[float, float]] | None = field(default=None, repr=False)
    _hop_arrays: BoundedCache = field(default_factory=_hop_arrays_cache, repr=False)
    _power_rates: dict[float, tuple[float, float]] = field(default_factory=dict, repr=False)

    def __getstate__(self) -> dict[str, Any]:
        # Caches are rebuilt lazily where the object lands (e.g. a worker process).
        state = dict(self.__dict__)
        state["_positions"] = None
        state["_hop_arrays"] = _hop_arrays_cache()
        return state

    def hop_array(self, target: int) -> array[int]:
        """:meth:`StreetIndex.next_hops` toward street node `target` as an ``array('i')``.

        Scalar indexing of an ``array`` is several times faster than of a numpy array,
        which matters in the per-round loop of the ``mavsim-java`` model. Kept in an LRU
        cache bounded by :data:`HOP_ARRAYS_CACHE_BYTES`.
        """
        got: _HopArray | None = self._hop_arrays.peek(target)
        if got is None:
            # this cache keeps the copy: the int32 table is not kept a second time
            hops = self.streets.next_hops_many([target], keep=False)[0]
            table = array("i")
            table.frombytes(hops.astype(np.int32).tobytes())
            got = _HopArray(table)
            self._hop_arrays.put(target, got)
        return got.table

    def power_rates(self, speed_mps: float) -> tuple[float, float]:
        """Hover power (W) and flight energy per metre at `speed_mps` (J/m), computed once.

        Every DES replication needs both; the power model evaluates (and range-checks) its
        polynomial on each call, which is a fair share of a short replication's cost.
        """
        got = self._power_rates.get(speed_mps)
        if got is None:
            got = (
                float(self.power.hover_power_w),
                float(self.power.flight_energy_j(1.0, speed_mps)),
            )
            self._power_rates[speed_mps] = got
        return got

    @property
    def positions(self) -> dict[str, tuple[float, float]]:
        """Node id -> ``(x, y)`` of every terrain node (m), computed once."""
        if self._positions is None:
            self._positions = self.terrain.positions()
        return self._positions

    def landmark_next_hop(self, lgraph: LandmarkGraph, x: str, target: str) -> str:
        """The next landmark after `x` on a shortest landmark path to `target`.

        Shortest by the landmark graph's ``length_m``; among equally short next hops, the
        smallest id (:meth:`LandmarkGraph.next_hop`, which caches its trees).
        """
        return lgraph.next_hop(x, target)

    @property
    def terrain_hash(self) -> str:
        """SHA-256 of the terrain geometry (computed once)."""
        if self._terrain_hash is None:
            from mavsim.terrain import terrain_hash

            self._terrain_hash = terrain_hash(self.terrain)
        return self._terrain_hash

    def landmark_set(self, streams: Streams) -> tuple[str, ...]:
        """The landmark set of one replication: the fixed one, or one drawn from the
        replication's ``landmarks`` stream (``landmarks.per_replication``)."""
        if self.landmarks is not None:
            return self.landmarks
        from mavsim.terrain.landmarks import select_landmarks

        return select_landmarks(self.terrain, self.scenario.landmarks, streams.get("landmarks"))

    def landmark_graph(
        self, streams: Streams, landmarks: tuple[str, ...] | None = None
    ) -> LandmarkGraph:
        """The landmark graph of one replication.

        The fixed one, or (``landmarks.per_replication``) one over `landmarks` (default:
        :meth:`landmark_set` of `streams`).
        """
        if self.lgraph is not None:
            return self.lgraph
        from mavsim.terrain.landmarks import build_landmark_graph

        s = self.scenario
        marks = self.landmark_set(streams) if landmarks is None else landmarks
        # a model whose tours walk the street graph needs the landmark set and street
        # distances only, not the adjacency that paper-model advice follows
        adjacency = get_model(s.model).needs_adjacency(s.mission.kind)
        return build_landmark_graph(self.terrain, marks, s.mission.flight, adjacency=adjacency)

    def mission_for(
        self, streams: Streams, lgraph: LandmarkGraph, scenario: Scenario | None = None
    ) -> Mission:
        """The flight plan of one replication.

        The shared plan (:func:`mission_shared`: drawn once from the plan seed), else one
        drawn from the replication's ``mission`` stream. `scenario` (default: the
        prepared one) gives the mission section, so that one :class:`Prepared` serves
        scenarios that differ in ``mission.segments``.
        """
        if self.mission is not None:
            return self.mission
        from mavsim.mission import make_mission

        scn = scenario or self.scenario
        rng = (
            plan_stream(plan_seed_of(scn), "mission")
            if mission_shared(scn)
            else streams.get("mission")
        )
        return make_mission(self.terrain, lgraph, scn.mission, rng)

    def plan(self, replication: int, scenario: Scenario | None = None) -> ReplicationPlan:
        """What replication `replication` flies: landmark set, landmark graph and mission.

        Parameters
        ----------
        replication : int
        scenario : Scenario, optional
            A scenario this :class:`Prepared` is :meth:`compatible` with (default: the
            prepared one); its run seed and plan seed name the streams.

        Returns
        -------
        ReplicationPlan

        Raises
        ------
        InputError
            The landmark set or the mission cannot be drawn (too few landmarks, no path
            of ``mission.segments`` hops, ...).
        """
        scn = scenario or self.scenario
        streams = streams_for(scn, replication)
        marks = self.landmark_set(streams)
        lgraph = self.landmark_graph(streams, marks)
        return ReplicationPlan(marks, lgraph, self.mission_for(streams, lgraph, scn))

    def plans(
        self, replications: Sequence[int], scenario: Scenario | None = None
    ) -> list[ReplicationPlan]:
        """:meth:`plan` of many replications, drawing the shared parts once."""
        scn = scenario or self.scenario
        fixed_plan = mission_shared(scn) or scn.mission.kind == "explicit"  # draws nothing
        if self.lgraph is not None and fixed_plan:
            one = self.plan(0, scn)  # the same for every replication
            return [one] * len(replications)
        return [self.plan(int(r), scn) for r in replications]

    def compatible(self, scenario: Scenario) -> bool:
        """Whether this :class:`Prepared` can serve `scenario` (same terrain, landmarks,
        flight mode and power model; and same plan when the plan is fixed)."""
        mine = self.scenario
        if (
            scenario.terrain != mine.terrain
            or scenario.landmarks != mine.landmarks
            or scenario.mission.flight != mine.mission.flight
            or scenario.energy != mine.energy
        ):
            return False
        fixed_random = self.lgraph is not None and mine.landmarks.select == "random"
        if (fixed_random or self.mission is not None) and plan_seed_of(scenario) != plan_seed_of(
            mine
        ):
            return False
        if self.mission is not None and scenario.mission != mine.mission:
            return False
        return (
            self.mission is not None or scenario.mission.per_replication or (self.lgraph is None)
        )


def prepare(
    scenario: Scenario, *, terrain: Terrain | None = None, draw_mission: bool = True
) -> Prepared:
    """Load the terrain and build what the replications of `scenario` share.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    terrain : Terrain, optional
        ``load_terrain(scenario.terrain)`` when the caller has it already.
    draw_mission : bool
        Draw the shared mission now (default). False leaves it to :meth:`Prepared.plan`,
        which draws the same plan, so a caller can tell a landmark failure from a mission
        failure.

    Returns
    -------
    Prepared

    Raises
    ------
    TerrainError, InputError
        The terrain cannot be loaded, too few landmarks, no mission of the asked length.
    """
    from mavsim.physics.energy import get_power_model
    from mavsim.terrain import load_terrain
    from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks

    if terrain is None:
        terrain = load_terrain(scenario.terrain)
    if terrain.graph.number_of_nodes() < 2:
        raise InputError(f"terrain {terrain.name!r} has fewer than 2 nodes")
    power = get_power_model(scenario.energy.model)
    spec = scenario.landmarks
    landmarks: tuple[str, ...] | None = None
    lgraph = None
    if not landmarks_per_replication(scenario):
        # A random set that is not per replication comes from the plan seed alone.
        rng = plan_stream(plan_seed_of(scenario), "landmarks") if spec.select == "random" else None
        landmarks = select_landmarks(terrain, spec, rng)
        lgraph = build_landmark_graph(terrain, landmarks, scenario.mission.flight)
    prepared = Prepared(
        scenario=scenario,
        terrain=terrain,
        power=power,
        landmarks=landmarks,
        lgraph=lgraph,
        mission=None,
        streets=StreetIndex.from_terrain(terrain),
    )
    if draw_mission and lgraph is not None and mission_shared(scenario):
        prepared.mission = prepared.plan(0).mission
    return prepared


def plan_replication(
    scenario: Any,
    terrain: Terrain,
    replication: int = 0,
) -> tuple[tuple[str, ...], LandmarkGraph, Mission]:
    """Landmarks, landmark graph and mission of one replication of ``scenario``.

    A shorthand for ``prepare(scenario, terrain=terrain).plan(replication)``
    (:meth:`Prepared.plan`, the one owner of what a replication flies);
    callers that plan many replications should keep the :class:`Prepared` instead.

    Parameters
    ----------
    scenario : Scenario
    terrain : Terrain
        ``load_terrain(scenario.terrain)``.
    replication : int

    Returns
    -------
    landmarks : tuple of str
    lgraph : LandmarkGraph
    mission : Mission
    """
    plan = prepare(scenario, terrain=terrain, draw_mission=False).plan(replication)
    return plan.landmarks, plan.lgraph, plan.mission
