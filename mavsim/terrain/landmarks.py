"""Landmark selection and the landmark graph (docs/model.md 3.1).

Landmarks are a subset of the terrain's nodes. Two landmarks are *adjacent* in the landmark
graph iff one of the shortest street paths between them passes through no other landmark:
a MAV that heads from a landmark toward a neighbour meets no other landmark on the way.
The candidate next landmarks at a landmark are its neighbours in that graph.

Edge lengths: the straight-line distance for ``flight="straight"`` (MAVs fly), the length
of that street path for ``flight="streets"``.

A landmark graph that is not connected (only possible on a disconnected terrain) keeps its
largest component; the landmarks dropped are listed in :attr:`LandmarkGraph.dropped` and
in its notes.
"""

from __future__ import annotations

import bisect
import heapq
import math
import weakref
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np

from mavsim.errors import InputError
from mavsim.limits import check_memory
from mavsim.terrain import Terrain
from mavsim.terrain.csgraph import (
    BoundedCache,
    NextHopTree,
    adjacent_pairs,
    compact_csr,
    hop_rows,
    next_hop_tree,
    street_csr,
)

if TYPE_CHECKING:
    from mavsim.scenario import LandmarkSpec

__all__ = ["LandmarkGraph", "build_landmark_graph", "select_landmarks"]

FLIGHTS = ("straight", "streets")


def _tag_values(value: Any) -> list[str]:
    # osmnx's consolidation may merge nodes with different tags into a list.
    if value is None:
        return []
    if isinstance(value, (list, tuple, set, frozenset)):
        return [str(v) for v in value]
    return [str(value)]


def select_landmarks(
    terrain: Terrain, spec: LandmarkSpec, rng: np.random.Generator | None = None
) -> tuple[str, ...]:
    """Choose the landmarks of ``terrain`` as ``spec.select`` says.

    Parameters
    ----------
    terrain : Terrain
    spec : LandmarkSpec
        ``all``: every node; ``intersections``: nodes of degree != 2; ``random``: a seeded
        fraction ``spec.fraction`` of the nodes (at least 2); ``ids``: ``spec.ids``;
        ``tags``: nodes whose ``highway`` tag is one of ``spec.tags``; ``file``: the
        terrain's own flags (legacy ``l`` prefix).
    rng : numpy.random.Generator, optional
        Needed for ``random`` (the ``landmarks`` stream).

    Returns
    -------
    tuple of str
        The landmark ids, sorted.

    Raises
    ------
    InputError
        Unknown ids, no tagged or flagged nodes, fewer than 2 landmarks.
    """
    g = terrain.graph
    nodes = sorted(g.nodes)
    how = spec.select
    chosen: list[str]
    if how == "all":
        chosen = nodes
    elif how == "intersections":
        chosen = [n for n in nodes if g.degree(n) != 2]
    elif how == "random":
        if rng is None:
            raise InputError("landmarks.select: random needs a random generator")
        count = max(2, round(spec.fraction * len(nodes)))
        count = min(count, len(nodes))
        picks = rng.choice(len(nodes), size=count, replace=False)
        chosen = [nodes[int(i)] for i in picks]
    elif how == "ids":
        ids = [str(i) for i in spec.ids]
        unknown = [i for i in ids if i not in g]
        if unknown:
            shown = ", ".join(repr(u) for u in unknown[:5])
            more = f" (and {len(unknown) - 5} more)" if len(unknown) > 5 else ""
            raise InputError(
                f"landmarks.ids: not a node of terrain {terrain.name!r}: "
                f"{shown}{more}; node ids look like {nodes[0]!r}"
            )
        chosen = list(dict.fromkeys(ids))
    elif how == "tags":
        wanted = {str(t) for t in spec.tags}
        chosen = [
            n
            for n in nodes
            if wanted.intersection(_tag_values((g.nodes[n].get("tags") or {}).get("highway")))
        ]
        if not chosen:
            raise InputError(
                f"landmarks.select: tags: no node of terrain {terrain.name!r} "
                f"has a highway tag in {sorted(wanted)}; choose other "
                "landmarks.tags or landmarks.select: intersections"
            )
    elif how == "file":
        chosen = sorted(terrain.landmark_flags)
        if not chosen:
            raise InputError(
                f"landmarks.select: file: terrain {terrain.name!r} marks no "
                "landmarks (only legacy vertices.txt files do, with the 'l' "
                "prefix); choose another landmarks.select"
            )
    else:
        raise InputError(
            f"landmarks.select: unknown value {how!r}; allowed: all, "
            "intersections, random, ids, tags, file"
        )
    if len(chosen) < 2:
        raise InputError(
            f"landmarks.select: {how} gives {len(chosen)} landmark(s) on "
            f"terrain {terrain.name!r}; a mission needs at least 2"
        )
    return tuple(sorted(chosen))


def _restricted_dijkstra(
    adj: Any, source: str, stops: frozenset[str] | set[str], target: str | None = None
) -> tuple[dict[str, float], dict[str, str]]:
    """Dijkstra from ``source`` that reaches but never expands nodes in ``stops``.

    Returns distances and predecessors of every node settled (stop nodes included).
    """
    dist: dict[str, float] = {source: 0.0}
    pred: dict[str, str] = {}
    done: set[str] = set()
    heap: list[tuple[float, str]] = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == target:
            break
        if u != source and u in stops:
            continue
        for w, data in adj[u].items():
            nd = d + data["length_m"]
            if nd < dist.get(w, math.inf):
                dist[w] = nd
                pred[w] = u
                heapq.heappush(heap, (nd, w))
    return {n: dist[n] for n in done}, pred


#: Landmark graphs up to this size keep an all-pairs hop table (at most 72 MB of floats).
_ALL_PAIRS_MAX = 3000

#: Bytes of next-hop trees a landmark graph keeps (4 bytes per landmark and target): 32 MiB
#: hold every whole tree of a 2,900-landmark graph (an all-pairs table at 90,000
#: landmarks would be 32 GB).
NEXT_HOP_CACHE_BYTES = 32 * 2**20

#: Bytes of street-distance rows (8 bytes per street node, one row per source node) kept
#: per terrain graph (:func:`street_rows_cache`), whatever the landmark set: a row does
#: not depend on it, so tours over a fixed set search each stop once (carleton: 335 rows
#: x 3,511 nodes = 9.4 MB, whole), and sets drawn per replication, which meet a stop
#: about once, never hold more than the bound (419 rows of a 100 x 100 grid).
STREET_ROWS_CACHE_BYTES = 32 * 2**20

#: The street-distance rows of each terrain graph (weakly: they die with it), with the
#: street matrix they were searched on.
_STREET_ROWS: weakref.WeakKeyDictionary[Any, tuple[Any, BoundedCache]] = (
    weakref.WeakKeyDictionary()
)

#: At most this many bytes of street-distance rows are computed at once (8 rows of a
#: 1,000,000-node map, 838 of a 10,000-node one): the rows of a tour's stops are searched
#: in blocks, never as one stops x nodes table.
_STREET_ROWS_BLOCK_BYTES = 64 * 2**20

#: Up to this many landmarks a next-hop tree is whole (every target's tree fits in the
#: cache, and is reused by every replication). Beyond, a tree covers a ball around its
#: target just wide enough for the landmark asked about: a mission's stops are a few hops
#: apart, and a whole tree (a search of the whole graph, several ms at 90,000 landmarks)
#: per stop and replication was most of a replication's time on big maps.
WHOLE_TREE_MAX = 2896

#: A bounded tree that misses its landmark is searched again with a radius this many times
#: wider, at most `_WIDENINGS` times before the whole graph is searched.
_WIDEN, _WIDENINGS = 4.0, 3


@dataclass(eq=False)
class LandmarkGraph:
    """The graph over landmarks that a MAV flies on.

    Attributes
    ----------
    terrain : Terrain
        The street graph the landmarks belong to.
    graph : networkx.Graph
        Nodes: the landmarks kept; edges join landmarks adjacent through the streets; edge
        attributes ``length_m`` (as ``flight`` says) and ``street_m`` (the street-path
        length, always).
    flight : str
        ``"straight"`` or ``"streets"``.
    landmarks : tuple of str
        The landmarks kept, sorted.
    dropped : tuple of str
        Landmarks outside the largest component of the landmark graph (unreachable).
    notes : tuple of str
        What the builder did.
    """

    terrain: Terrain
    graph: nx.Graph
    flight: str
    landmarks: tuple[str, ...]
    dropped: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    _paths: dict[tuple[str, str], list[str]] = field(default_factory=dict, repr=False)
    _candidates: dict[str, tuple[str, ...]] = field(default_factory=dict, repr=False)
    _hops: Any = field(default=None, repr=False)
    _all_hops: np.ndarray | None = field(default=None, repr=False)
    _weights: Any = field(default=None, repr=False)
    _next: BoundedCache | None = field(default=None, repr=False)
    _rank: dict[str, int] = field(default_factory=dict, repr=False)

    def candidates(self, v: str) -> tuple[str, ...]:
        """The neighbours of landmark ``v`` in the landmark graph, sorted (cached)."""
        got = self._candidates.get(v)
        if got is None:
            got = self._candidates[v] = tuple(sorted(self.graph.adj[v]))
        return got

    def length_m(self, u: str, v: str) -> float:
        """Length of the landmark-graph edge ``u``-``v`` (m)."""
        return float(self.graph.edges[u, v]["length_m"])

    def path(self, u: str, v: str) -> list[str]:
        """Street nodes from landmark ``u`` to adjacent landmark ``v`` (both included).

        The path is the shortest street path that passes through no other landmark.
        """
        if not self.graph.has_edge(u, v):
            raise InputError(f"landmarks {u!r} and {v!r} are not adjacent in the landmark graph")
        key = (u, v)
        if key not in self._paths:
            stops = set(self.graph.nodes) | set(self.dropped)
            _, pred = _restricted_dijkstra(self.terrain.graph._adj, u, stops, target=v)
            nodes = [v]
            while nodes[-1] != u:
                nodes.append(pred[nodes[-1]])
            nodes.reverse()
            self._paths[key] = nodes
            self._paths[(v, u)] = nodes[::-1]
        return list(self._paths[key])

    def next_hop(self, x: str, target: str) -> str:
        """The next landmark after `x` on a shortest landmark path to `target`.

        Shortest by ``length_m``; among equally short next hops (exact float ties, as
        networkx's ``dijkstra_predecessor_and_distance`` reports them), the smallest id.
        One Dijkstra tree per target (scipy), kept in an LRU cache bounded by
        :data:`NEXT_HOP_CACHE_BYTES`, never an all-pairs table; above
        :data:`WHOLE_TREE_MAX` landmarks a tree covers a ball around the target wide
        enough for `x` (the same next hops as the whole tree's, at the cost of the ball).

        Raises
        ------
        InputError
            `target` is not reachable from `x`.
        """
        if x == target:
            return target
        if self._next is None:
            self._next = BoundedCache(NEXT_HOP_CACHE_BYTES)
        index = self._rank_index()
        xi, ti = index[x], index[target]
        tree: NextHopTree | None = self._next.peek(ti)
        if tree is None or not tree.covers(xi):
            tree = self._next_hop_tree(x, target, tree)
            self._next.put(ti, tree)
        got = tree.hop(xi)
        if got < 0:
            raise InputError(f"landmark {target!r} is not reachable from landmark {x!r}")
        return self.landmarks[got]

    def _next_hop_tree(self, x: str, target: str, known: NextHopTree | None) -> NextHopTree:
        """A tree toward `target` that covers `x` (wider than `known`, which does not)."""
        matrix = self._weight_matrix()
        ti = self._rank_index()[target]
        if len(self.landmarks) <= WHOLE_TREE_MAX:
            return next_hop_tree(matrix, ti)
        # the edge x-target bounds d(x); otherwise guess from the straight line (a lower
        # bound of a landmark path's length) plus x's longest edge, and widen on a miss
        edge = self.graph.adj[x].get(target)
        if edge is not None:
            limit = float(edge["length_m"])
        else:
            (xx, yx), (xt, yt) = self._position(x), self._position(target)
            longest = max(float(d["length_m"]) for d in self.graph.adj[x].values())
            limit = 2.0 * math.hypot(xt - xx, yt - yx) + longest
        if known is not None:
            limit = max(limit, known.limit * _WIDEN)
        xi = self._rank_index()[x]
        for _ in range(_WIDENINGS):
            tree = next_hop_tree(matrix, ti, limit)
            if tree.covers(xi):
                return tree
            limit *= _WIDEN
        return next_hop_tree(matrix, ti)

    def weight_matrix(self) -> Any:
        """The landmark graph as a symmetric CSR matrix of ``length_m`` (rows and columns in
        :attr:`landmarks` order, columns sorted within rows; an edge of length 0 is an
        explicit entry), built once."""
        return self._weight_matrix()

    def _position(self, v: str) -> tuple[float, float]:
        data = self.terrain.graph.nodes[v]
        return float(data["x"]), float(data["y"])

    def _weight_matrix(self) -> Any:
        """The landmark graph as a symmetric CSR matrix of ``length_m``, rows in landmark
        order, columns sorted within rows."""
        if self._weights is None:
            self._weights = compact_csr(
                nx.to_scipy_sparse_array(
                    self.graph, nodelist=list(self.landmarks), weight="length_m", format="csr"
                )
            )
        return self._weights

    def street_distance_m(self, u: str, v: str) -> float:
        """Shortest street-path length between two landmarks (m), through any node.

        One Dijkstra search of the streets from `u` (scipy) on first use; its row is kept
        per terrain (:func:`street_rows_cache`).
        """
        return self.street_distances_m([(u, v)])[0]

    def street_distances_m(self, pairs: Sequence[tuple[str, str]]) -> list[float]:
        """:meth:`street_distance_m` of each pair ``(u, v)`` of landmarks (m).

        The rows of the distinct sources (a tour's stops) not in the terrain's cache are
        searched in multi-source calls of at most :data:`_STREET_ROWS_BLOCK_BYTES`, never
        a landmarks x nodes table.
        """
        nodes, _ = street_csr(self.terrain.graph)
        cache = street_rows_cache(self.terrain)
        rows: dict[str, np.ndarray] = {}
        for u, _ in pairs:
            got = cache.peek(u)
            if got is not None:
                rows[u] = got
        missing = [u for u in dict.fromkeys(u for u, _ in pairs) if u not in rows]
        step = max(1, _STREET_ROWS_BLOCK_BYTES // (8 * max(len(nodes), 1)))
        for lo in range(0, len(missing), step):
            block = missing[lo : lo + step]
            for u, row in zip(block, street_rows_m(self.terrain, block), strict=True):
                rows[u] = row = row.copy()  # a view would keep the block alive in the cache
                cache.put(u, row)
        return [float(rows[u][bisect.bisect_left(nodes, v)]) for u, v in pairs]

    def hop_matrix(self) -> Any:
        """The landmark graph as a CSR matrix of unit weights, rows in :attr:`landmarks` order
        (built once: missions are drawn per replication)."""
        if self._hops is None:
            self._hops = compact_csr(
                nx.to_scipy_sparse_array(
                    self.graph, nodelist=list(self.landmarks), weight=None, format="csr"
                )
            )
        return self._hops

    def _rank_index(self) -> dict[str, int]:
        if not self._rank:
            self._rank = {n: i for i, n in enumerate(self.landmarks)}
        return self._rank

    def hop_distances(self, sources: Sequence[str], max_hops: int | None = None) -> np.ndarray:
        """Hop counts from each of ``sources`` to every landmark (rows; columns in
        :attr:`landmarks` order; ``inf`` where unreachable).

        With `max_hops`, counts above it may be ``inf`` (a bounded search on graphs too
        big for the all-pairs table): enough for k-hop missions, and much cheaper."""
        from scipy.sparse.csgraph import shortest_path

        matrix = self.hop_matrix()
        index = self._rank_index()
        rows = [index[s] for s in sources]
        if len(self.landmarks) <= _ALL_PAIRS_MAX:
            # Missions are drawn per replication: one all-pairs table (L x L hops) is
            # cheaper than a graph search (and scipy's input checks) for every draw.
            if self._all_hops is None:
                self._all_hops = np.asarray(
                    shortest_path(matrix, method="D", directed=True, unweighted=True)
                )
            return self._all_hops[rows]
        if max_hops is not None:
            return hop_rows(matrix, rows, max_hops)
        return np.asarray(
            shortest_path(matrix, method="D", directed=True, unweighted=True, indices=rows)
        )


def street_rows_cache(terrain: Terrain) -> BoundedCache:
    """The street-distance rows of `terrain`'s graph by source node (an LRU cache bounded
    by :data:`STREET_ROWS_CACHE_BYTES`, one per graph, shared by its landmark graphs)."""
    _, matrix = street_csr(terrain.graph)
    got = _STREET_ROWS.get(terrain.graph)
    if got is None or got[0] is not matrix:  # new, or the graph was changed since
        got = _STREET_ROWS[terrain.graph] = (matrix, BoundedCache(STREET_ROWS_CACHE_BYTES))
    return got[1]


def street_rows_m(terrain: Terrain, sources: Sequence[str]) -> np.ndarray:
    """Street distances (m) from each of `sources` to every terrain node, one row each.

    Columns in sorted node-id order (:func:`~mavsim.terrain.csgraph.street_csr`, the
    street arrays kept per graph). One multi-source Dijkstra search (scipy); each row is
    that of a single-source search, and a Dijkstra distance is the fixed point
    ``d(v) = min_u fl(d(u) + w(u, v))`` whatever the node order, so these are the floats
    of any other exact search of the same graph.

    Returns
    -------
    numpy.ndarray of float, shape (len(sources), V)
        ``inf`` where a node is unreachable.
    """
    from scipy.sparse.csgraph import dijkstra

    nodes, matrix = street_csr(terrain.graph)
    if not sources:
        return np.empty((0, len(nodes)))
    _check_table_memory(terrain, 8.0 * len(sources) * len(nodes), len(sources))
    indices = [bisect.bisect_left(nodes, s) for s in sources]
    return np.atleast_2d(np.asarray(dijkstra(matrix, directed=True, indices=indices)))


def _check_table_memory(terrain: Terrain, needed_bytes: float, marks: int) -> None:
    """Refuse a landmark table bigger than the memory limit, before allocating it."""
    check_memory(
        needed_bytes,
        f"the landmark tables of terrain {terrain.name!r} ({terrain.graph.number_of_nodes():,} "
        f"nodes, {marks:,} landmarks)",
        "select fewer landmarks (landmarks.select: random with a small landmarks.fraction) "
        "or use a smaller terrain",
    )


def _build_progress(terrain: Terrain, marks: int, batch: int) -> Any:
    """A progress bar for a landmark graph of several batches (on a terminal only)."""
    from mavsim.progress import stage_progress

    return stage_progress(
        marks,
        "landmarks",
        f"building the landmark graph of {terrain.name}",
        worth=marks > 2 * batch,
    )


def _landmark_adjacency(
    terrain: Terrain, marks: Sequence[str], batch: int = 256
) -> Iterator[tuple[int, int, float]]:
    """Pairs ``(i, j, street_m)``, ``i < j`` (indices into `marks`), of landmarks that a
    shortest street path joins through no other landmark.

    One directed graph serves every search: landmark nodes only receive edges (a search
    stops at the first landmark it meets), and each landmark has a source copy with its
    outgoing edges. :func:`mavsim.terrain.csgraph.adjacent_pairs` searches it from the
    copies, in batches, each on the subgraph its searches can reach, and keeps the pairs
    whose landmark-free length is that of a shortest street path.
    """
    from scipy.sparse import csr_array

    nodes, free = street_csr(terrain.graph)
    n = len(nodes)
    index = {v: i for i, v in enumerate(nodes)}
    targets = np.array([index[m] for m in marks], dtype=np.int64)
    copy = np.full(n, -1, dtype=np.int64)
    copy[targets] = n + np.arange(len(marks))
    # the street entries, each from its row; a landmark's outgoing ones move to its copy
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(free.indptr))
    rows = np.where(copy[rows] >= 0, copy[rows], rows)
    size = n + len(marks)
    matrix = compact_csr(
        csr_array((free.data, (rows, free.indices.astype(np.int64))), shape=(size, size))
    )
    bar = _build_progress(terrain, len(marks), batch)
    sources = n + np.arange(len(marks), dtype=np.int64)
    try:
        yield from adjacent_pairs(matrix, free, sources, targets, bar.update)
    finally:
        bar.close()


def build_landmark_graph(
    terrain: Terrain,
    landmarks: Iterable[str],
    flight: str = "straight",
    *,
    adjacency: bool = True,
) -> LandmarkGraph:
    """Link landmarks that a shortest street path joins through no other landmark.

    Two landmarks are adjacent when one of the shortest street paths between them passes
    through no other landmark: a MAV at one can see the other as the next landmark on the
    way. (Requiring only *some* landmark-free path would join almost every pair of sparse
    landmarks through detours.)

    Parameters
    ----------
    terrain : Terrain
    landmarks : iterable of str
        Landmark node ids (e.g. from :func:`select_landmarks`).
    flight : {"straight", "streets"}
        Edge lengths: straight-line distance, or the street-path length.
    adjacency : bool
        False builds the landmark set alone (a graph without edges): enough for tours,
        which need only the landmarks and their street distances (the ``mavsim-java``
        model draws a new landmark set every replication on grids).

    Returns
    -------
    LandmarkGraph
        Its largest component; unreachable landmarks are listed in ``dropped``.

    Raises
    ------
    InputError
        Unknown flight or landmark ids, fewer than 2 connected landmarks.
    """
    if flight not in FLIGHTS:
        raise InputError(f"mission.flight: unknown value {flight!r}; allowed: straight, streets")
    g = terrain.graph
    marks = sorted(set(landmarks))
    unknown = [n for n in marks if n not in g]
    if unknown:
        raise InputError(
            f"landmarks not in terrain {terrain.name!r}: "
            + ", ".join(repr(u) for u in unknown[:5])
        )
    lg = nx.Graph()
    lg.add_nodes_from(marks)
    if not adjacency:
        if len(marks) < 2:
            raise InputError(f"terrain {terrain.name!r}: fewer than 2 landmarks; choose more")
        return LandmarkGraph(
            terrain=terrain,
            graph=lg,
            flight=flight,
            landmarks=tuple(marks),
            notes=(f"{len(marks)} landmarks (landmark set only, no adjacency)",),
        )
    pairs = list(_landmark_adjacency(terrain, marks))
    nodes = g.nodes
    xy = [(float(nodes[m]["x"]), float(nodes[m]["y"])) for m in marks]
    lengths: list[float] = []
    attrs: list[dict[str, float]] = []
    for i, j, street_m in pairs:
        (xs, ys), (xt, yt) = xy[i], xy[j]
        length_m = math.hypot(xt - xs, yt - ys) if flight == "straight" else street_m
        lengths.append(length_m)
        attrs.append({"street_m": street_m, "length_m": length_m})
    # in the order of the pairs, as one add_edge each did: the neighbour order is kept
    lg.add_edges_from((marks[i], marks[j], d) for (i, j, _), d in zip(pairs, attrs, strict=True))
    notes: list[str] = [f"{len(marks)} landmarks, {lg.number_of_edges()} landmark-graph edges"]
    dropped: tuple[str, ...] = ()
    weights = _pair_matrix(pairs, lengths, len(marks))
    if lg.number_of_nodes() and not _connected(weights):
        comps = sorted(nx.connected_components(lg), key=lambda c: (-len(c), min(c)))
        keep = comps[0]
        dropped = tuple(sorted(set(lg.nodes) - keep))
        lg = lg.subgraph(keep).copy()
        shown = ", ".join(dropped[:5]) + (" ..." if len(dropped) > 5 else "")
        notes.append(
            f"landmark graph has {len(comps)} components; kept the largest "
            f"({len(keep)} landmarks), dropped {len(dropped)} unreachable: {shown}"
        )
    if lg.number_of_nodes() < 2:
        raise InputError(
            f"terrain {terrain.name!r}: fewer than 2 connected landmarks; choose more landmarks"
        )
    out = LandmarkGraph(
        terrain=terrain,
        graph=lg,
        flight=flight,
        landmarks=tuple(sorted(lg.nodes)),
        dropped=dropped,
        notes=tuple(notes),
    )
    if not dropped:  # ranks are those of `marks`: the matrices need no networkx conversion
        out._weights = weights
        hops = weights.copy()
        hops.data = np.ones_like(hops.data)  # one per edge, zero-length ones included
        out._hops = hops
    return out


def _pair_matrix(pairs: list[tuple[int, int, float]], lengths: list[float], n: int) -> Any:
    """The symmetric CSR matrix of `lengths` on the landmark `pairs` (ranks)."""
    from scipy.sparse import coo_array

    ij = np.array([(i, j) for i, j, _ in pairs], dtype=np.int64).reshape(-1, 2)
    w = np.asarray(lengths, dtype=np.float64)
    rows = np.concatenate([ij[:, 0], ij[:, 1]])
    cols = np.concatenate([ij[:, 1], ij[:, 0]])
    return compact_csr(coo_array((np.concatenate([w, w]), (rows, cols)), shape=(n, n)).tocsr())


def _connected(matrix: Any) -> bool:
    """Whether the graph of the symmetric `matrix` is connected (scipy, compiled)."""
    from scipy.sparse.csgraph import connected_components

    return int(connected_components(matrix, directed=False, return_labels=False)) == 1
