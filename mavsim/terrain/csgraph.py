"""Graph searches of the landmark graph on CSR arrays (scipy.sparse.csgraph, compiled).

networkx stays the interchange format of terrains; the searches that grow with the map run
here on numeric arrays:

- :func:`adjacent_pairs`: the landmark adjacency of docs/model.md 3.1 (two landmarks are
  adjacent iff a shortest street path joins them through no other landmark). Each batch of
  landmarks costs one multi-source search (``min_only=True``) that finds the region its
  searches can reach, and dense searches on that region's subgraph alone, so the work is
  local to the landmarks, not ``landmarks x nodes`` as one dense row per landmark would be.
- :func:`nodes_at_hops`, :func:`hop_rows`: the landmarks exactly k hops from each
  landmark, and hop counts bounded by k, by the same local batches (no all-pairs table).
- :func:`next_hop_tree`: the next landmark toward a target on a shortest landmark path
  (ties: the lowest id), one Dijkstra tree per target, bounded by a search radius on big
  graphs, kept in a byte-bounded LRU cache (:class:`BoundedCache`) rather than in an
  all-pairs table.

Every search runs with ``directed=True``: the undirected graphs are stored symmetric (both
directions of each edge, same weight), which gives the floats of an undirected search
without the transpose scipy builds on every undirected call.
"""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BoundedCache",
    "NextHopTree",
    "adjacent_pairs",
    "compact_csr",
    "hop_rows",
    "next_hop_tree",
    "nodes_at_hops",
    "street_csr",
]

#: Dense distances of one batch of searches on its region stay under this many entries
#: (8 MiB entries = 64 MiB of float64): the batch is halved until they do.
_DENSE_MAX = 8 * 2**20

#: No adjacent pair (a batch whose searches reach no other landmark).
_NO_PAIRS = (np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0))

#: Landmarks searched together; at most `_DENSE_MAX` dense entries per batch.
_BATCH = 512

#: Relative and absolute slack of "as short as the shortest street path" (the float sums
#: of two searches over the same path may differ in the last bits).
_REL, _ABS = 1e-9, 1e-9


def _reached(matrix: Any, sources: NDArray[np.int64], limit: float) -> Any:
    """Nodes any of `sources` reaches within `limit` (one multi-source search), sorted."""
    from scipy.sparse.csgraph import dijkstra

    near = dijkstra(
        matrix,
        directed=True,
        indices=sources,
        min_only=True,
        limit=limit,
    )
    return np.flatnonzero(np.isfinite(near))


def _local_dist(
    matrix: Any,
    region: NDArray[np.int64],
    sources: NDArray[np.int64],
    limit: float,
) -> NDArray[np.float64]:
    """Distances from `sources` to the nodes of `region` inside the subgraph on `region`.

    Exact when `region` holds every node the searches reach within `limit`: each of their
    shortest paths stays inside it, so Dijkstra computes the same float sums.
    """
    from scipy.sparse.csgraph import dijkstra

    sub = matrix[region][:, region]
    local = np.searchsorted(region, sources)
    return np.asarray(dijkstra(sub, directed=True, indices=local, limit=limit))


def adjacent_pairs(
    restricted: Any,
    free: Any,
    sources: NDArray[np.int64],
    targets: NDArray[np.int64],
    on_batch: Callable[[int], None] | None = None,
) -> Iterator[tuple[int, int, float]]:
    """Pairs ``(i, j, street_m)`` of landmarks ``i < j`` (ranks) that are adjacent.

    Parameters
    ----------
    restricted : scipy.sparse.csr_array
        The directed search graph: landmark nodes only receive edges, each landmark has a
        source copy with its outgoing edges, so a search stops at the first landmark.
    free : scipy.sparse.csr_array
        The undirected street graph, stored symmetric (its first rows are the street nodes of
        `restricted`).
    sources : numpy.ndarray of int
        ``sources[i]``: the copy of landmark ``i`` in `restricted`.
    targets : numpy.ndarray of int
        ``targets[i]``: the street node of landmark ``i``.
    on_batch : callable, optional
        Called with the number of landmarks of each batch done (progress).

    Yields
    ------
    tuple of (int, int, float)
        In order of ``i`` then ``j``; ``street_m`` is the length of the shortest
        landmark-free street path.
    """
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    rank_of = np.full(free.shape[0], -1, dtype=np.int64)
    rank_of[targets] = np.arange(targets.size)
    # batches of landmarks near one another (in the reverse Cuthill-McKee order of the
    # streets, a breadth-first order): a batch's searches then share their region, which
    # sorted ids (scattered over the map, as OSM ids are) would not
    place = np.empty(free.shape[0], dtype=np.int64)
    place[np.asarray(reverse_cuthill_mckee(free, symmetric_mode=True))] = np.arange(free.shape[0])
    order = np.argsort(place[targets], kind="stable")
    found: list[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]] = []
    lo, step = 0, _BATCH
    while lo < sources.size:
        part = order[lo : lo + step]
        region = _reached(restricted, sources[part], np.inf)
        if part.size > 1 and part.size * region.size > _DENSE_MAX:
            step = max(1, part.size // 2)  # too wide a region: fewer landmarks at a time
            continue
        pairs = _batch_pairs(restricted, free, sources, targets, rank_of, part, region)
        if pairs is None:  # the unrestricted ball is too wide: fewer landmarks at a time
            step = max(1, part.size // 2)
            continue
        found.append(pairs)
        if on_batch is not None:
            on_batch(part.size)
        lo += part.size
        step = _BATCH
    if not found:
        return
    ranks_i, ranks_j, lengths = (np.concatenate(col) for col in zip(*found, strict=True))
    ranked = np.lexsort((ranks_j, ranks_i))
    yield from zip(
        ranks_i[ranked].tolist(), ranks_j[ranked].tolist(), lengths[ranked].tolist(), strict=True
    )


def _batch_pairs(
    restricted: Any,
    free: Any,
    sources: NDArray[np.int64],
    targets: NDArray[np.int64],
    rank_of: NDArray[np.int64],
    part: NDArray[np.int64],
    region: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]] | None:
    """The adjacent pairs of one batch `part` of landmarks (see :func:`adjacent_pairs`) as
    arrays ``(i, j, street_m)``, or None when its dense distances would exceed `_DENSE_MAX`
    entries (several landmarks)."""
    # landmark-free street lengths to the landmarks each search reaches (sparse: a search
    # stops at the first landmarks it meets), each pair once, from its lower rank
    reach_all = _local_dist(restricted, region, sources[part], np.inf)
    col_rank = np.full(region.size, -1, dtype=np.int64)
    in_streets = region < free.shape[0]  # not a landmark's source copy
    col_rank[in_streets] = rank_of[region[in_streets]]
    rows, cols = np.nonzero(np.isfinite(reach_all))
    ranks_i, ranks_j = part[rows], col_rank[cols]
    keep = ranks_j > ranks_i  # a landmark (not a plain node) of higher rank
    if not keep.any():
        return _NO_PAIRS
    rows, ranks_i, ranks_j = rows[keep], ranks_i[keep], ranks_j[keep]
    reach = reach_all[rows, cols[keep]]
    # the unrestricted street distance of those pairs: no shortest path is longer than
    # the longest landmark-free one, so searches bounded by it see every shortest path
    limit = float(reach.max()) * (1 + _REL) + _ABS
    ball = _reached(free, targets[part], limit)
    if part.size > 1 and part.size * ball.size > _DENSE_MAX:
        return None
    best_all = _local_dist(free, ball, targets[part], limit)
    best = best_all[rows, np.searchsorted(ball, targets[ranks_j])]
    direct = reach <= best * (1 + _REL) + _ABS
    return ranks_i[direct], ranks_j[direct], reach[direct]


class NextHopTree:
    """Next landmarks (ranks) toward one target, on a shortest path (ties: lowest rank).

    A tree bounded by `limit` knows the landmarks within that distance of the target
    (``nodes``, sorted); an unbounded one (``nodes`` None) knows every landmark.

    Attributes
    ----------
    limit : float
        The search radius (inf: the whole graph).
    nodes : numpy.ndarray of int32 or None
        The ranks the tree knows, sorted (None: all).
    hops : numpy.ndarray of int32
        The next rank of each of `nodes` (of every rank when `nodes` is None); ``-1`` at
        the target and where it is unreachable.
    """

    __slots__ = ("hops", "limit", "nodes")

    def __init__(
        self, limit: float, nodes: NDArray[np.int32] | None, hops: NDArray[np.int32]
    ) -> None:
        self.limit = limit
        self.nodes = nodes
        self.hops = hops

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays (what a :class:`BoundedCache` counts)."""
        return int(self.hops.nbytes + (0 if self.nodes is None else self.nodes.nbytes))

    def _slot(self, v: int) -> int:
        if self.nodes is None:
            return v
        i = int(np.searchsorted(self.nodes, v))
        return i if i < self.nodes.size and int(self.nodes[i]) == v else -1

    def covers(self, v: int) -> bool:
        """Whether the tree knows the next hop of rank `v` (or that it has none)."""
        return self._slot(v) >= 0

    def hop(self, v: int) -> int:
        """The next rank of `v`; ``-1`` at the target or where it is unreachable (ask
        :meth:`covers` first on a bounded tree)."""
        return int(self.hops[self._slot(v)])


def next_hop_tree(matrix: Any, target: int, limit: float = np.inf) -> NextHopTree:
    """Next landmark (rank) toward `target` of every landmark within `limit` of it.

    Parameters
    ----------
    matrix : scipy.sparse.csr_array
        The landmark graph, symmetric, ``length_m`` weights, rows in rank (sorted-id) order,
        columns sorted within rows (:func:`compact_csr`).
    target : int
        Rank of the target.
    limit : float
        Search radius: the tree knows the landmarks at most `limit` from the target. Their
        distances are the floats of an unbounded search (a path to one of them never
        passes a landmark farther away), and so are those of their tree neighbours (a
        neighbour ``u`` of ``v`` on a shortest path is nearer than ``v``), so their next
        hops are those of the whole tree.

    Returns
    -------
    NextHopTree
        For each landmark ``v`` it knows: among the neighbours ``u`` of ``v`` with
        ``d(u) + length(u, v) == d(v)`` (``d``: distance to the target), the lowest rank,
        i.e. the lowest id; ``-1`` at the target and where it is unreachable. The exact
        float equality is the tie rule of networkx's ``dijkstra_predecessor_and_distance``,
        which this replaces.
    """
    from scipy.sparse.csgraph import dijkstra

    d = np.asarray(dijkstra(matrix, directed=True, indices=target, limit=limit))
    n = matrix.shape[0]
    bounded = math.isfinite(limit)
    ball = np.flatnonzero(np.isfinite(d)) if bounded else np.arange(n)
    sub = matrix[ball] if bounded else matrix
    counts = np.diff(sub.indptr)
    rows = np.repeat(np.arange(ball.size), counts)
    cols = sub.indices
    on_tree = (d[cols] + sub.data) == d[ball][rows]  # inf + w == inf never holds: unreached
    on_tree[rows == np.searchsorted(ball, target)] = False  # the target has no next hop
    hits = np.flatnonzero(on_tree)
    hit_rows = rows[hits]
    # columns are sorted within each row: a row's first hit is its lowest rank
    first = np.flatnonzero(np.r_[True, hit_rows[1:] != hit_rows[:-1]]) if hits.size else hits
    hops = np.full(ball.size, -1, dtype=np.int32)
    hops[hit_rows[first]] = cols[hits[first]]
    return NextHopTree(limit, ball.astype(np.int32) if bounded else None, hops)


def compact_csr(matrix: Any) -> Any:
    """`matrix` as a CSR array with sorted columns, summed duplicates and int32 indices
    (scipy's searches take int32 indices; int64 ones are copied on every call)."""
    from scipy.sparse import csr_array

    out = csr_array(matrix)
    out.sum_duplicates()  # also sorts the columns
    if out.nnz < 2**31 and out.shape[0] < 2**31:
        out.indices = out.indices.astype(np.int32, copy=False)
        out.indptr = out.indptr.astype(np.int32, copy=False)
    return out


#: The street arrays of each terrain graph, built once (:func:`street_csr`); a graph is
#: never changed after its loader returns it.
_STREETS: weakref.WeakKeyDictionary[Any, tuple[int, int, list[Any], Any]] = (
    weakref.WeakKeyDictionary()
)


def street_csr(graph: Any) -> tuple[list[Any], Any]:
    """The street graph as a symmetric CSR array of ``length_m``, nodes in sorted id order.

    One pass over the edges in Python, the rest in numpy; kept per graph (weakly), so the
    landmark adjacency and the street index of a prepared scenario share it.

    Parameters
    ----------
    graph : networkx.Graph
        Undirected, edge attribute ``length_m``.

    Returns
    -------
    nodes : list
        Node ids, sorted; row ``i`` is ``nodes[i]``.
    matrix : scipy.sparse.csr_array
        Both directions of every edge, columns sorted within rows, int32 indices.
    """
    from scipy.sparse import coo_array

    # a changed graph is built again; the count of adjacency entries tells, in C (networkx's
    # number_of_edges sums the degrees in a Python loop, 10 ms at 10,000 nodes, and this
    # runs several times per replication that draws its own landmark set)
    size = (graph.number_of_nodes(), sum(map(len, graph._adj.values())))
    got = _STREETS.get(graph)
    if got is not None and got[:2] == size:
        return got[2], got[3]
    nodes = sorted(graph.nodes)
    index = {n: i for i, n in enumerate(nodes)}
    edges = graph.edges(data="length_m")
    count = graph.number_of_edges()
    u = np.fromiter((index[a] for a, _, _ in edges), dtype=np.int64, count=count)
    v = np.fromiter((index[b] for _, b, _ in edges), dtype=np.int64, count=count)
    w = np.fromiter((float(x) for _, _, x in edges), dtype=np.float64, count=count)
    back = u != v  # a self-loop is one entry, as networkx's own conversion has it
    matrix = compact_csr(
        coo_array(
            (
                np.concatenate([w, w[back]]),
                (np.concatenate([u, v[back]]), np.concatenate([v, u[back]])),
            ),
            shape=(size[0], size[0]),
        ).tocsr()
    )
    _STREETS[graph] = (size[0], size[1], nodes, matrix)
    return nodes, matrix


class BoundedCache:
    """A least-recently-used cache of arrays (anything with ``nbytes``) bounded by their
    total bytes.

    Parameters
    ----------
    max_bytes : int
        Entries are evicted, oldest use first, while the total exceeds it (the newest
        entry is always kept, whatever its size).
    """

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = int(max_bytes)
        self.bytes = 0
        self._items: OrderedDict[Any, Any] = OrderedDict()

    def __len__(self) -> int:
        return len(self._items)

    def peek(self, key: Any) -> Any:
        """The entry of `key` (now the most recently used), or None."""
        got = self._items.get(key)
        if got is not None:
            self._items.move_to_end(key)
        return got

    def peek_many(self, keys: Sequence[Any]) -> tuple[dict[Any, Any], list[Any]]:
        """The entries of `keys` held (as :meth:`peek`), and the missing keys, each once
        in first-asked order."""
        have = {}
        for key in keys:
            got = self.peek(key)
            if got is not None:
                have[key] = got
        return have, [key for key in dict.fromkeys(keys) if key not in have]

    def put(self, key: Any, value: Any) -> None:
        """Store `value` under `key` (replacing any entry), then evict to the bound."""
        old = self._items.pop(key, None)
        if old is not None:
            self.bytes -= int(old.nbytes)
        self._items[key] = value
        self.bytes += int(value.nbytes)
        while self.bytes > self.max_bytes and len(self._items) > 1:
            _, gone = self._items.popitem(last=False)
            self.bytes -= int(gone.nbytes)

    def get(self, key: Any, make: Callable[[], Any]) -> Any:
        """The entry of `key`, made by ``make()`` on a miss."""
        got = self.peek(key)
        if got is None:
            got = make()
            self.put(key, got)
        return got


def nodes_at_hops(matrix: Any, k: int) -> list[NDArray[np.int64]]:
    """For every node of the undirected graph `matrix`, the nodes exactly `k` hops away.

    `matrix` has unit weights (:meth:`LandmarkGraph.hop_matrix`): its weighted distances
    are the hop counts, exactly, without the unit copy of its entries scipy's
    ``unweighted=True`` makes on every call. Batches of nodes are searched on the subgraph
    of the nodes within `k` hops of the batch (found by one multi-source search): every
    path of at most `k` hops stays in it.

    Returns
    -------
    list of numpy.ndarray of int
        Sorted node indices, one array per node.
    """
    n = matrix.shape[0]
    out: list[NDArray[np.int64]] = []
    lo, step = 0, _BATCH
    while lo < n:
        part = np.arange(lo, min(lo + step, n))
        ball = _reached(matrix, part, float(k))
        if part.size > 1 and part.size * ball.size > _DENSE_MAX:
            step = max(1, part.size // 2)
            continue
        hops = _local_dist(matrix, ball, part, float(k))
        out.extend(ball[np.flatnonzero(row == k)].astype(np.int64) for row in hops)
        lo += part.size
        step = _BATCH
    return out


def hop_rows(matrix: Any, sources: list[int], k: int) -> NDArray[np.float64]:
    """Hop counts from each of `sources` to every node, ``inf`` beyond `k` hops.

    `matrix` has unit weights (see :func:`nodes_at_hops`)."""
    from scipy.sparse.csgraph import dijkstra

    return np.asarray(dijkstra(matrix, directed=True, indices=sources, limit=float(k)))
