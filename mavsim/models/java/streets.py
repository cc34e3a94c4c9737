"""The street graph as the ``mavsim-java`` model's vectorised walks read it.

CSR arrays of the street graph (nodes in sorted-id order), the local next-hop rows toward
each target (the slot of the next hop in each node's neighbour list, ``int16``), and,
for a fixed landmark set, the pointer-jump rows that fly a vote-free stretch in one step
(:mod:`mavsim.models.java.fast` walks on them). Both kinds of rows are kept in LRU caches
bounded by bytes (:data:`LOCAL_HOPS_CACHE_BYTES`, :data:`JUMPS_CACHE_BYTES`), and the
tables of a terrain are kept per graph object and per content hash (a sweep's worker
prepares each cell anew).
"""

from __future__ import annotations

import hashlib
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mavsim.terrain.csgraph import BoundedCache

if TYPE_CHECKING:
    from mavsim.terrain import Terrain

__all__ = ["JUMPS_CACHE_BYTES", "LOCAL_HOPS_CACHE_BYTES"]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Bytes of local next-hop rows (``int16``, 2 bytes per street node and target) the street
#: tables of a terrain keep across calls: every landmark target of carleton (335 x 3,511
#: x 2 = 2.4 MB) many times over, 16,777 rows of a 1,000-node map, 1,677 of a 100 x 100
#: grid. The Prepared's ``int32`` tables they are made from are not kept for them.
LOCAL_HOPS_CACHE_BYTES = 32 * 2**20

#: Bytes of pointer-jump rows (``node``, ``hops``, ``length_m``: 24 bytes per street node
#: and target) kept across calls, keyed by landmark set and target: 64 MiB hold every
#: target of carleton (335 x 3,511 x 24 = 28 MB), so a fixed landmark set builds each
#: row once per run. Only a fixed landmark set has them (a set drawn per replication
#: is met once, so its walks fly edge by edge and build none).
JUMPS_CACHE_BYTES = 64 * 2**20

#: Rows of next hops converted at once (their int64 temporaries, 32 bytes per node).
_CONVERT_ROWS_BYTES = 32 * 2**20


@dataclass(frozen=True, eq=False)
class _JumpRow:
    """Where the vote-free walk toward one target stops, from every node
    (:meth:`_StreetTables.jumps`)."""

    node: IntArray
    hops: IntArray
    length_m: FloatArray

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays (what a :class:`BoundedCache` counts)."""
        return int(self.node.nbytes + self.hops.nbytes + self.length_m.nbytes)


@dataclass(eq=False)
class _StreetTables:
    """The street graph as CSR arrays, nodes in sorted-id order."""

    nodes: tuple[str, ...]
    index: dict[str, int]
    indptr: IntArray
    indices: IntArray
    length_m: FloatArray
    degree: IntArray
    _nhl: BoundedCache  # target -> int16 row, LOCAL_HOPS_CACHE_BYTES
    _jumps: BoundedCache  # (landmark set, target) -> _JumpRow, JUMPS_CACHE_BYTES

    @classmethod
    def build(cls, terrain: Terrain) -> _StreetTables:
        import networkx as nx

        nodes = tuple(sorted(terrain.graph.nodes))
        mat = nx.to_scipy_sparse_array(
            terrain.graph, nodelist=list(nodes), weight="length_m", format="csr"
        )
        mat.sort_indices()
        indptr = mat.indptr.astype(np.int64)
        indices = mat.indices.astype(np.int64)
        return cls(
            nodes=nodes,
            index={n: i for i, n in enumerate(nodes)},
            indptr=indptr,
            indices=indices,
            length_m=np.asarray(mat.data, dtype=np.float64),
            degree=np.diff(indptr),
            _nhl=BoundedCache(LOCAL_HOPS_CACHE_BYTES),
            _jumps=BoundedCache(JUMPS_CACHE_BYTES),
        )

    def next_hop_local(self, targets: IntArray, streets: Any = None) -> NDArray[np.int16]:
        """Rows: for each target, the local index (in v's neighbour list) of v's next hop.

        The next hop of v toward t is v's predecessor in a shortest-path tree rooted at t
        (undirected graph): from ``streets.next_hops_many`` (the Prepared's cached tables,
        the same designated hops as the DES) when given, else one Dijkstra tree per target
        here. Rows are kept in an LRU cache bounded by :data:`LOCAL_HOPS_CACHE_BYTES`; -1
        at the target itself.
        """
        wanted = [int(t) for t in targets]
        have, missing = self._nhl.peek_many(wanted)
        v = len(self.nodes)
        step = max(1, _CONVERT_ROWS_BYTES // (32 * max(v, 1)))
        same_ids = streets is not None and list(streets.ids) == list(self.nodes)
        for lo in range(0, len(missing), step):
            block = missing[lo : lo + step]
            rows = self._local_rows(block, streets if same_ids else None)
            for t, row in zip(block, rows, strict=True):
                have[t] = row = row.copy()  # a view would keep the block alive in the cache
                self._nhl.put(t, row)
        return np.stack([have[t] for t in wanted])

    def _local_rows(self, targets: list[int], streets: Any) -> NDArray[np.int16]:
        """:meth:`next_hop_local` rows of `targets`, none cached, shape (T, V)."""
        v = len(self.nodes)
        if streets is not None:
            # the int16 rows made here are what this cache keeps: the int32 tables would
            # double the bytes per target for nothing the walks read
            pred = np.stack(streets.next_hops_many(targets, keep=False)).astype(np.int64)
        else:
            from scipy.sparse import csr_array
            from scipy.sparse.csgraph import dijkstra

            mat = csr_array((self.length_m, self.indices, self.indptr), shape=(v, v))
            _, got = dijkstra(mat, directed=False, indices=targets, return_predecessors=True)
            pred = np.atleast_2d(got).astype(np.int64)
        cols = np.arange(v, dtype=np.int64)
        tg = np.asarray(targets, dtype=np.int64)
        pred[(pred < 0) | (cols[None, :] == tg[:, None])] = -1
        local = np.full(pred.shape, -1, dtype=np.int16)
        # the slot of each node's predecessor in its (sorted, duplicate-free) neighbour
        # list: one comparison per slot (a few on street maps) beats a sorted search of
        # every CSR key per node
        last = max(self.indices.size - 1, 0)
        for j in range(int(self.degree.max(initial=0))):
            nbr = np.where(
                j < self.degree, self.indices[np.minimum(self.indptr[:-1] + j, last)], -2
            )
            local[pred == nbr[None, :]] = j
        return local

    def jumps(
        self, targets: IntArray, nhl: NDArray[np.int16], stops: BoolArray
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """Where the deterministic next-hop walk from each node toward each target stops.

        From a node that is not a stop (a landmark, or the target itself) the swarm
        moves along exact next hops without a vote, so those rounds can be taken in one
        step. Returns ``(node, hops, length_m)`` arrays of shape (T, V): the first stop
        reached from each node, after how many edges and metres (0 at a stop). Built by
        pointer jumping (O(log depth) passes) and kept per landmark set and target in an
        LRU cache bounded by :data:`JUMPS_CACHE_BYTES`.

        Parameters
        ----------
        targets : ndarray of int, shape (T,)
            Target nodes; `nhl` holds their rows of :meth:`next_hop_local`.
        nhl : ndarray of int16, shape (T, V)
        stops : ndarray of bool, shape (V,)
            The landmarks.
        """
        key = hashlib.sha1(np.packbits(stops).tobytes()).hexdigest()
        have: dict[int, _JumpRow] = {}
        for t in targets.tolist():
            got = self._jumps.peek((key, t))
            if got is not None:
                have[t] = got
        missing = [i for i, t in enumerate(targets.tolist()) if t not in have]
        if missing:
            for t, row in self._jump_rows(targets, nhl, stops, np.asarray(missing)).items():
                have[t] = row
                self._jumps.put((key, t), row)
        got_rows = [have[t] for t in targets.tolist()]
        return (
            np.stack([g.node for g in got_rows]),
            np.stack([g.hops for g in got_rows]),
            np.stack([g.length_m for g in got_rows]),
        )

    def _jump_rows(
        self, targets: IntArray, nhl: NDArray[np.int16], stops: BoolArray, rows: IntArray
    ) -> dict[int, _JumpRow]:
        """:meth:`jumps` rows of ``targets[rows]``, by pointer jumping."""
        v = len(self.nodes)
        tg = targets[rows]
        local = nhl[rows].astype(np.int64)
        nodes = np.arange(v, dtype=np.int64)
        at_stop = stops[None, :] | (nodes[None, :] == tg[:, None])
        edge = self.indptr[None, :-1] + np.maximum(local, 0)
        base = (np.arange(rows.size, dtype=np.int64) * v)[:, None]
        jump = np.where(at_stop, nodes[None, :], self.indices[edge]) + base
        hops = np.where(at_stop, 0, 1).astype(np.int64)
        length = np.where(at_stop, 0.0, self.length_m[edge])
        jump, hops, length = jump.ravel(), hops.ravel(), length.ravel()
        stop_flat = at_stop.ravel()
        while True:
            going = ~stop_flat[jump]
            if not going.any():
                break
            hops = np.where(going, hops + hops[jump], hops)
            length = np.where(going, length + length[jump], length)
            jump = np.where(going, jump[jump], jump)
        jump = jump.reshape(rows.size, v) - base
        hops = hops.reshape(rows.size, v)
        length = length.reshape(rows.size, v)
        return {
            t: _JumpRow(jump[j].copy(), hops[j].copy(), length[j].copy())
            for j, t in enumerate(tg.tolist())
        }


_STREET_CACHE: weakref.WeakKeyDictionary[Any, _StreetTables] = weakref.WeakKeyDictionary()
#: Tables by terrain content hash: a sweep prepares each cell anew (a new terrain object
#: with the same streets), and the next-hop and jump tables take about a second to build
#: on a map like carleton, so a worker keeps the tables of its last few terrains.
_STREET_BY_HASH: dict[str, _StreetTables] = {}
_STREET_BY_HASH_MAX = 4


def _street_tables(terrain: Terrain, terrain_hash: str | None = None) -> _StreetTables:
    """CSR tables of the terrain's street graph, cached per graph object and content."""
    tables = _STREET_CACHE.get(terrain.graph)
    if tables is None and terrain_hash is not None:
        tables = _STREET_BY_HASH.get(terrain_hash)
    if tables is None:
        tables = _StreetTables.build(terrain)
    _STREET_CACHE[terrain.graph] = tables
    if terrain_hash is not None and terrain_hash not in _STREET_BY_HASH:
        while len(_STREET_BY_HASH) >= _STREET_BY_HASH_MAX:
            _STREET_BY_HASH.pop(next(iter(_STREET_BY_HASH)))
        _STREET_BY_HASH[terrain_hash] = tables
    return tables
