"""The compiled landmark searches equal the networkx results they replace (docs/model.md 3.1).

References, all networkx or pure Python: the adjacency from a pure-Python landmark-bounded
Dijkstra per landmark plus networkx's unrestricted Dijkstra (same tolerance), and the next
hop from ``networkx.dijkstra_predecessor_and_distance`` with the lowest id among the
predecessors (the previous implementation's tie rule, kept). Grids have many equal-length
paths: the next hop must be the same one, not just any shortest.
"""

from __future__ import annotations

import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mavsim.terrain import Terrain
from mavsim.terrain.csgraph import BoundedCache
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import (
    LandmarkGraph,
    _restricted_dijkstra,
    build_landmark_graph,
)
from mavsim.terrain.legacy import load_legacy

LEGACY = ("carleton", "grid10", "grid25", "paris", "unicamp")


def random_terrain(seed: int, n: int = 60, m: int = 110) -> Terrain:
    """A random graph (possibly disconnected); half the edges at their straight length."""
    rng = np.random.default_rng(seed)
    g0 = nx.gnm_random_graph(n, m, seed=seed)
    g = nx.Graph()
    for v in g0.nodes:
        g.add_node(f"v{v:02d}", x=float(rng.integers(0, 10)), y=float(rng.integers(0, 10)))
    for u, v in g0.edges:
        a, b = g.nodes[f"v{u:02d}"], g.nodes[f"v{v:02d}"]
        straight = math.hypot(a["x"] - b["x"], a["y"] - b["y"])
        stretch = 1.0 if rng.random() < 0.5 else float(rng.integers(1, 4))
        g.add_edge(f"v{u:02d}", f"v{v:02d}", length_m=max(straight, 1.0) * stretch)
    return Terrain(f"random{seed}", g)


def reference_pairs(t: Terrain, marks: list[str]) -> dict[tuple[str, str], float]:
    """Adjacent pairs by the previous pure-Python/networkx searches."""
    stops = set(marks)
    out = {}
    for s in marks:
        reach, _ = _restricted_dijkstra(t.graph._adj, s, stops)
        best = nx.single_source_dijkstra_path_length(t.graph, s, weight="length_m")
        for v, r in reach.items():
            if v in stops and v > s and r <= best[v] * (1 + 1e-9) + 1e-9:
                out[(s, v)] = r
    return out


def reference_next(lg: LandmarkGraph, target: str) -> dict[str, str]:
    pred, _ = nx.dijkstra_predecessor_and_distance(lg.graph, target, weight="length_m")
    return {v: min(p) for v, p in pred.items() if p}


def check_adjacency(t: Terrain, marks: list[str]) -> LandmarkGraph:
    lg = build_landmark_graph(t, marks, "streets")
    ref = reference_pairs(t, sorted(marks))
    keep = set(lg.landmarks)
    want = {k: v for k, v in ref.items() if k[0] in keep and k[1] in keep}
    got = {(min(u, v), max(u, v)): d["street_m"] for u, v, d in lg.graph.edges(data=True)}
    assert got.keys() == want.keys()
    for key, street_m in want.items():
        assert got[key] == street_m, key  # the same float sums: exact
    return lg


def check_next_hops(lg: LandmarkGraph, targets: list[str]) -> int:
    """Every landmark's next hop toward each of `targets`; returns how many were compared."""
    compared = 0
    for target in targets:
        ref = reference_next(lg, target)
        for x in lg.landmarks:
            if x != target:
                assert lg.next_hop(x, target) == ref[x], (x, target)
                compared += 1
    return compared


@pytest.mark.parametrize("seed", range(12))
def test_random_graphs_adjacency_and_next_hops(seed: int) -> None:
    t = random_terrain(seed)
    rng = np.random.default_rng(seed)
    nodes = sorted(t.graph.nodes)
    for marks in (nodes, sorted(rng.choice(nodes, size=20, replace=False).tolist())):
        check_adjacency(t, marks)
        for flight in ("straight", "streets"):
            lgf = build_landmark_graph(t, marks, flight)
            assert check_next_hops(lgf, list(lgf.landmarks)) > 0


@pytest.mark.parametrize(("rows", "fraction"), [(9, 1.0), (12, 0.3), (15, 0.1)])
def test_grids_with_ties(rows: int, fraction: float) -> None:
    t = grid_terrain(rows, rows + 2, 100.0)
    nodes = sorted(t.graph.nodes)
    rng = np.random.default_rng(rows)
    count = max(2, round(fraction * len(nodes)))
    marks = sorted(rng.choice(nodes, size=count, replace=False).tolist())
    check_adjacency(t, marks)
    for flight in ("straight", "streets"):
        lg = build_landmark_graph(t, marks, flight)
        assert check_next_hops(lg, list(lg.landmarks)) > 0


@pytest.mark.parametrize("name", LEGACY)
def test_legacy_maps(shared_data: Path, name: str) -> None:
    t = load_legacy(shared_data / "mavsim-java" / name)
    nodes = sorted(t.graph.nodes)
    marks = sorted(t.landmark_flags) or [n for n in nodes if t.graph.degree(n) != 2]
    lg = check_adjacency(t, marks)
    rng = np.random.default_rng(7)
    targets = rng.choice(list(lg.landmarks), size=min(12, len(lg.landmarks)), replace=False)
    assert check_next_hops(lg, [str(x) for x in targets]) > 0
    lgs = build_landmark_graph(t, marks, "streets")
    assert check_next_hops(lgs, [str(x) for x in targets[:4]]) > 0


def test_next_hop_cache_is_bounded() -> None:
    t = grid_terrain(10, 10, 100.0)
    lg = build_landmark_graph(t, sorted(t.graph.nodes))
    tree_bytes = 4 * len(lg.landmarks)
    lg._next = BoundedCache(3 * tree_bytes)
    for target in lg.landmarks[:20]:
        lg.next_hop(lg.landmarks[-1], target)
    assert len(lg._next) == 3
    assert lg._next.bytes == 3 * tree_bytes


def test_bounded_cache_evicts_the_least_recently_used() -> None:
    cache = BoundedCache(2 * 8)
    made: list[int] = []

    def make(k: int) -> np.ndarray:
        made.append(k)
        return np.zeros(1, dtype=np.float64) + k

    cache.get(1, lambda: make(1))
    cache.get(2, lambda: make(2))
    cache.get(1, lambda: make(1))  # hit: 1 is now the newest
    cache.get(3, lambda: make(3))  # evicts 2
    cache.get(1, lambda: make(1))
    cache.get(2, lambda: make(2))
    assert made == [1, 2, 3, 2]


def test_bounded_cache_peek_many_splits_held_and_missing_keys() -> None:
    cache = BoundedCache(2 * 8)
    cache.put(1, np.ones(1))
    cache.put(2, np.ones(1) * 2)
    have, missing = cache.peek_many([3, 1, 3, 4, 1])
    assert list(have) == [1]
    assert have[1][0] == 1.0
    assert missing == [3, 4]  # each once, in first-asked order
    cache.put(5, np.ones(1) * 5)  # evicts 2: the peek made 1 the newest
    assert cache.peek(2) is None
    assert cache.peek(1) is not None


@pytest.mark.parametrize("dense_max", [1, 40, 400])
def test_adjacency_in_halved_batches(monkeypatch: pytest.MonkeyPatch, dense_max: int) -> None:
    """Batches split by the dense-size bound (down to one landmark) give the same graph."""
    from mavsim.terrain import csgraph

    monkeypatch.setattr(csgraph, "_DENSE_MAX", dense_max)
    t = random_terrain(3)
    rng = np.random.default_rng(3)
    check_adjacency(t, sorted(rng.choice(sorted(t.graph.nodes), size=25, replace=False).tolist()))
    g = grid_terrain(8, 9, 100.0)
    check_adjacency(g, sorted(g.graph.nodes)[::3])


@pytest.fixture
def bounded_trees(monkeypatch: pytest.MonkeyPatch) -> None:
    """Next-hop trees bounded by a search radius on every graph, however small (the big-map
    path, which the default size threshold keeps for graphs above a few thousand
    landmarks)."""
    from mavsim.terrain import landmarks

    monkeypatch.setattr(landmarks, "WHOLE_TREE_MAX", 0)


def check_next_hops_shuffled(lg: LandmarkGraph, targets: list[str], seed: int) -> int:
    """As :func:`check_next_hops`, asking in a random order, so bounded trees are asked about
    landmarks near and far from their target in any order (and widen)."""
    rng = np.random.default_rng(seed)
    refs = {t: reference_next(lg, t) for t in targets}
    asks = [(x, t) for t in targets for x in lg.landmarks if x != t]
    for i in rng.permutation(len(asks)):
        x, t = asks[int(i)]
        assert lg.next_hop(x, t) == refs[t][x], (x, t)
    return len(asks)


@pytest.mark.usefixtures("bounded_trees")
@pytest.mark.parametrize("seed", range(6))
def test_bounded_next_hops_on_random_graphs(seed: int) -> None:
    t = random_terrain(seed)
    nodes = sorted(t.graph.nodes)
    for flight in ("straight", "streets"):
        lg = build_landmark_graph(t, nodes, flight)
        assert check_next_hops_shuffled(lg, list(lg.landmarks), seed) > 0


@pytest.mark.usefixtures("bounded_trees")
@pytest.mark.parametrize(("rows", "fraction"), [(9, 1.0), (14, 0.3)])
def test_bounded_next_hops_on_grids_with_ties(rows: int, fraction: float) -> None:
    t = grid_terrain(rows, rows + 2, 100.0)
    nodes = sorted(t.graph.nodes)
    rng = np.random.default_rng(rows)
    marks = sorted(rng.choice(nodes, size=max(2, round(fraction * len(nodes))), replace=False))
    for flight in ("straight", "streets"):
        lg = build_landmark_graph(t, [str(m) for m in marks], flight)
        targets = [str(x) for x in rng.choice(list(lg.landmarks), size=15, replace=False)]
        assert check_next_hops_shuffled(lg, targets, rows) > 0


@pytest.mark.usefixtures("bounded_trees")
@pytest.mark.parametrize("name", LEGACY)
def test_bounded_next_hops_on_legacy_maps(shared_data: Path, name: str) -> None:
    t = load_legacy(shared_data / "mavsim-java" / name)
    nodes = sorted(t.graph.nodes)
    marks = sorted(t.landmark_flags) or [n for n in nodes if t.graph.degree(n) != 2]
    rng = np.random.default_rng(11)
    for flight in ("straight", "streets"):
        lg = build_landmark_graph(t, marks, flight)
        targets = rng.choice(list(lg.landmarks), size=min(6, len(lg.landmarks)), replace=False)
        assert check_next_hops_shuffled(lg, [str(x) for x in targets], 5) > 0


@pytest.mark.usefixtures("bounded_trees")
def test_bounded_tree_of_a_near_stop_searches_a_ball_only() -> None:
    """A next hop toward an adjacent landmark (each stop of a path mission) searches a ball
    around the target, not the whole graph, and gives the whole tree's answer."""
    t = grid_terrain(30, 30, 100.0)
    lg = build_landmark_graph(t, sorted(t.graph.nodes))
    x, target = "r10c10", "r10c11"
    assert lg.next_hop(x, target) == target
    tree = lg._next.peek(lg._rank_index()[target]) if lg._next is not None else None
    assert tree is not None
    assert tree.nodes is not None
    assert tree.nodes.size <= 13  # the ball of radius one edge: 5 nodes (ties included)
    # a far landmark widens the tree; the answers stay those of networkx
    ref = reference_next(lg, target)
    for far in ("r0c0", "r29c29", "r10c0"):
        assert lg.next_hop(far, target) == ref[far]


def test_bounded_cache_replaces_an_entry_and_counts_its_bytes() -> None:
    cache = BoundedCache(100)
    cache.put("a", np.zeros(4, dtype=np.int32))
    cache.put("a", np.zeros(8, dtype=np.int32))  # a wider tree replaces the narrow one
    assert len(cache) == 1
    assert cache.bytes == 32
    assert cache.peek("b") is None


@pytest.mark.parametrize("seed", range(4))
def test_street_csr_and_prebuilt_matrices_equal_networkx(seed: int) -> None:
    """The arrays built without networkx's conversion hold networkx's entries exactly: the
    street CSR (a self-loop included), the street index, and the landmark graph's weight
    and hop matrices."""
    from mavsim.sim.prepare import StreetIndex
    from mavsim.terrain.csgraph import street_csr

    t = random_terrain(seed)
    first = sorted(t.graph.nodes)[0]
    t.graph.add_edge(first, first, length_m=3.5)
    nodes, matrix = street_csr(t.graph)
    assert nodes == sorted(t.graph.nodes)
    want = nx.to_scipy_sparse_array(t.graph, nodelist=nodes, weight="length_m", format="csr")
    assert (matrix != want).nnz == 0
    assert matrix.indices.dtype == np.int32
    index = StreetIndex.from_terrain(t)
    for i, n in enumerate(index.ids):
        nbrs = sorted(index.index[w] for w in t.graph.adj[n])
        assert index.neighbours[i] == nbrs
        assert index.lengths_m[i] == [t.graph.edges[n, index.ids[j]]["length_m"] for j in nbrs]
    t.graph.remove_edge(first, first)
    lg = build_landmark_graph(t, nodes, "straight")
    if lg.dropped:  # ranks moved: the matrices are converted from networkx, lazily
        assert lg._weights is None
    order = list(lg.landmarks)
    weights = nx.to_scipy_sparse_array(lg.graph, nodelist=order, weight="length_m", format="csr")
    hops = nx.to_scipy_sparse_array(lg.graph, nodelist=order, weight=None, format="csr")
    assert (lg._weight_matrix() != weights).nnz == 0
    assert (lg.hop_matrix() != hops).nnz == 0


def test_street_csr_is_rebuilt_for_a_changed_graph() -> None:
    from mavsim.terrain.csgraph import street_csr

    t = grid_terrain(3, 3, 100.0)
    _, before = street_csr(t.graph)
    t.graph.add_edge("r0c0", "r2c2", length_m=1.0)
    _, after = street_csr(t.graph)
    assert after.nnz == before.nnz + 2
