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
- :func:`next_hop_ranks`: the next landmark toward a target on a shortest landmark path
  (ties: the lowest id), one Dijkstra tree per target, kept in a byte-bounded LRU cache
  (:class:`BoundedCache`) rather than in an all-pairs table.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BoundedCache",
    "adjacent_pairs",
    "entry_rows",
    "hop_rows",
    "next_hop_ranks",
    "nodes_at_hops",
]

#: Dense distances of one batch of searches on its region stay under this many entries
#: (8 MiB entries = 64 MiB of float64): the batch is halved until they do.
_DENSE_MAX = 8 * 2**20

#: Landmarks searched together; at most `_DENSE_MAX` dense entries per batch.
_BATCH = 512

#: Relative and absolute slack of "as short as the shortest street path" (the float sums
#: of two searches over the same path may differ in the last bits).
_REL, _ABS = 1e-9, 1e-9


def _reached(
    matrix: Any, sources: NDArray[np.int64], directed: bool, limit: float, unweighted: bool = False
) -> Any:
    """Nodes any of `sources` reaches within `limit` (one multi-source search), sorted."""
    from scipy.sparse.csgraph import dijkstra

    near = dijkstra(
        matrix,
        directed=directed,
        indices=sources,
        min_only=True,
        limit=limit,
        unweighted=unweighted,
    )
    return np.flatnonzero(np.isfinite(near))


def _local_dist(
    matrix: Any,
    region: NDArray[np.int64],
    sources: NDArray[np.int64],
    directed: bool,
    limit: float,
    unweighted: bool = False,
) -> NDArray[np.float64]:
    """Distances from `sources` to the nodes of `region` inside the subgraph on `region`.

    Exact when `region` holds every node the searches reach within `limit`: each of their
    shortest paths stays inside it, so Dijkstra computes the same float sums.
    """
    from scipy.sparse.csgraph import dijkstra

    sub = matrix[region][:, region]
    local = np.searchsorted(region, sources)
    return np.asarray(
        dijkstra(sub, directed=directed, indices=local, limit=limit, unweighted=unweighted)
    )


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
        The undirected street graph (its first rows are the street nodes of `restricted`).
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
    rank_of = np.full(free.shape[0], -1, dtype=np.int64)
    rank_of[targets] = np.arange(targets.size)
    lo, step = 0, _BATCH
    while lo < sources.size:
        part = np.arange(lo, min(lo + step, sources.size))
        region = _reached(restricted, sources[part], True, np.inf)
        if part.size > 1 and part.size * region.size > _DENSE_MAX:
            step = max(1, part.size // 2)  # too wide a region: fewer landmarks at a time
            continue
        pairs = _batch_pairs(restricted, free, sources, targets, rank_of, part, region)
        if pairs is None:  # the unrestricted ball is too wide: fewer landmarks at a time
            step = max(1, part.size // 2)
            continue
        yield from pairs
        if on_batch is not None:
            on_batch(part.size)
        lo += part.size
        step = _BATCH


def _batch_pairs(
    restricted: Any,
    free: Any,
    sources: NDArray[np.int64],
    targets: NDArray[np.int64],
    rank_of: NDArray[np.int64],
    part: NDArray[np.int64],
    region: NDArray[np.int64],
) -> list[tuple[int, int, float]] | None:
    """The adjacent pairs of one batch `part` of landmarks (see :func:`adjacent_pairs`),
    or None when its dense distances would exceed `_DENSE_MAX` entries (several
    landmarks)."""
    # landmark-free street lengths to the landmarks each search reaches
    reach_all = _local_dist(restricted, region, sources[part], True, np.inf)
    in_region = region < free.shape[0]
    cols = region[in_region]
    col_rank = rank_of[cols]
    is_mark = col_rank >= 0
    reach = reach_all[:, np.flatnonzero(in_region)[is_mark]]
    col_rank = col_rank[is_mark]
    finite = np.isfinite(reach)
    if not finite.any():
        return []
    # the unrestricted street distance of those pairs: no shortest path is longer than
    # the longest landmark-free one, so searches bounded by it see every shortest path
    limit = float(reach[finite].max()) * (1 + _REL) + _ABS
    ball = _reached(free, targets[part], False, limit)
    if part.size > 1 and part.size * ball.size > _DENSE_MAX:
        return None
    best_all = _local_dist(free, ball, targets[part], False, limit)
    best = best_all[:, np.searchsorted(ball, targets[col_rank])]
    direct = finite & (reach <= best * (1 + _REL) + _ABS)
    rows, js = np.nonzero(direct)
    ranks_i, ranks_j = part[rows], col_rank[js]
    keep = ranks_j > ranks_i
    ranks_i, ranks_j, lengths = ranks_i[keep], ranks_j[keep], reach[rows[keep], js[keep]]
    order = np.lexsort((ranks_j, ranks_i))
    return list(
        zip(ranks_i[order].tolist(), ranks_j[order].tolist(), lengths[order].tolist(), strict=True)
    )


def next_hop_ranks(matrix: Any, rows: NDArray[np.int64], target: int) -> NDArray[np.int32]:
    """Next landmark (rank) of every landmark toward `target` on a shortest path.

    Parameters
    ----------
    matrix : scipy.sparse.csr_array
        The landmark graph, symmetric, ``length_m`` weights, rows in rank (sorted-id) order,
        columns sorted within rows.
    rows : numpy.ndarray of int
        :func:`entry_rows` of `matrix`.
    target : int
        Rank of the target.

    Returns
    -------
    numpy.ndarray of int32
        ``out[v]``: among the neighbours ``u`` of ``v`` with ``d(u) + length(u, v) ==
        d(v)`` (``d``: distance to the target), the lowest rank, i.e. the lowest id;
        ``-1`` at the target and where it is unreachable. The exact float equality is the
        tie rule of networkx's ``dijkstra_predecessor_and_distance``, which this replaces.
    """
    from scipy.sparse.csgraph import dijkstra

    d = np.asarray(dijkstra(matrix, directed=False, indices=target), dtype=np.float64)
    n = matrix.shape[0]
    cols = matrix.indices
    on_tree = np.isfinite(d[rows]) & (d[cols] + matrix.data == d[rows])
    on_tree[matrix.indptr[target] : matrix.indptr[target + 1]] = False
    hits = np.flatnonzero(on_tree)
    # columns are sorted within each row: a row's first hit is its lowest rank
    first_rows, first = np.unique(rows[hits], return_index=True)
    out = np.full(n, -1, dtype=np.int32)
    out[first_rows] = cols[hits[first]]
    return out


def entry_rows(matrix: Any) -> NDArray[np.int64]:
    """The row of every stored entry of the CSR `matrix`, whose columns it sorts in place
    (:func:`next_hop_ranks` takes both)."""
    matrix.sort_indices()
    return np.repeat(np.arange(matrix.shape[0], dtype=np.int64), np.diff(matrix.indptr))


class BoundedCache:
    """A least-recently-used cache of numpy arrays bounded by their total bytes.

    Parameters
    ----------
    max_bytes : int
        Entries are evicted, oldest use first, while the total exceeds it (the newest
        entry is always kept, whatever its size).
    """

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = int(max_bytes)
        self.bytes = 0
        self._items: OrderedDict[Any, NDArray[Any]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: Any, make: Callable[[], NDArray[Any]]) -> NDArray[Any]:
        """The entry of `key`, made by ``make()`` on a miss."""
        got = self._items.get(key)
        if got is not None:
            self._items.move_to_end(key)
            return got
        got = make()
        self._items[key] = got
        self.bytes += got.nbytes
        while self.bytes > self.max_bytes and len(self._items) > 1:
            _, old = self._items.popitem(last=False)
            self.bytes -= old.nbytes
        return got


def nodes_at_hops(matrix: Any, k: int) -> list[NDArray[np.int64]]:
    """For every node of the undirected graph `matrix`, the nodes exactly `k` hops away.

    Batches of nodes are searched on the subgraph of the nodes within `k` hops of the
    batch (found by one multi-source search): every path of at most `k` hops stays in it.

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
        ball = _reached(matrix, part, False, float(k), unweighted=True)
        if part.size > 1 and part.size * ball.size > _DENSE_MAX:
            step = max(1, part.size // 2)
            continue
        hops = _local_dist(matrix, ball, part, False, float(k), unweighted=True)
        out.extend(ball[np.flatnonzero(row == k)].astype(np.int64) for row in hops)
        lo += part.size
        step = _BATCH
    return out


def hop_rows(matrix: Any, sources: list[int], k: int) -> NDArray[np.float64]:
    """Hop counts from each of `sources` to every node, ``inf`` beyond `k` hops."""
    from scipy.sparse.csgraph import dijkstra

    return np.asarray(
        dijkstra(matrix, directed=False, indices=sources, unweighted=True, limit=float(k))
    )
