"""A tour's street distances come from its stops' rows, searched per stop and kept per
terrain in a bounded cache: the floats of a whole search, whatever the landmark set."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from mavsim.terrain import Terrain
from mavsim.terrain import landmarks as landmarks_mod
from mavsim.terrain.landmarks import build_landmark_graph, street_rows_cache


def _random_terrain(seed: int) -> Terrain:
    g0 = nx.gnm_random_graph(400, 700, seed=seed)
    g = nx.Graph()
    rng = np.random.default_rng(seed)
    for v in g0.nodes:
        g.add_node(f"n{v:03d}", x=float(rng.uniform(0, 1e3)), y=float(rng.uniform(0, 1e3)))
    for u, v in g0.edges:
        g.add_edge(f"n{u:03d}", f"n{v:03d}", length_m=float(rng.uniform(1.0, 50.0)))
    return Terrain(f"random{seed}", g)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_street_distances_equal_networkx(seed: int) -> None:
    t = _random_terrain(seed)
    rng = np.random.default_rng(seed)
    marks = sorted(str(n) for n in rng.choice(sorted(t.graph.nodes), 60, replace=False))
    lg = build_landmark_graph(t, marks, "streets", adjacency=False)
    pairs = [(marks[int(i)], marks[int(j)]) for i, j in rng.integers(0, 60, size=(80, 2))]
    got = lg.street_distances_m(pairs)
    for (u, v), d in zip(pairs, got, strict=True):
        exact = nx.single_source_dijkstra_path_length(t.graph, u, weight="length_m")
        # the same floats: a Dijkstra distance is min over neighbours of d(u) + w
        assert d == exact.get(v, np.inf)
        assert lg.street_distance_m(u, v) == d


def test_rows_are_shared_by_landmark_sets_and_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    t = _random_terrain(3)
    row_bytes = 8 * t.graph.number_of_nodes()
    monkeypatch.setattr(landmarks_mod, "STREET_ROWS_CACHE_BYTES", 10 * row_bytes)
    nodes = sorted(t.graph.nodes)
    first = build_landmark_graph(t, nodes[:50], "streets", adjacency=False)
    first.street_distances_m([(nodes[0], nodes[1]), (nodes[2], nodes[3])])
    cache = street_rows_cache(t)
    assert len(cache) == 2
    # another landmark set over the same stop reuses its row
    second = build_landmark_graph(t, nodes[:40], "streets", adjacency=False)
    row = cache.peek(nodes[0])
    second.street_distances_m([(nodes[0], nodes[5])])
    assert cache.peek(nodes[0]) is row
    # 30 stops more: the cache holds its bound, not a row per stop
    second.street_distances_m([(nodes[i], nodes[i + 1]) for i in range(4, 34)])
    assert cache.bytes <= 10 * row_bytes
    assert len(cache) == 10


def test_rows_are_searched_again_for_a_changed_graph() -> None:
    t = _random_terrain(4)
    nodes = sorted(t.graph.nodes)
    lg = build_landmark_graph(t, nodes[:20], "streets", adjacency=False)
    before = lg.street_distance_m(nodes[0], nodes[1])
    t.graph.add_edge(nodes[0], nodes[1], length_m=before / 2)
    assert lg.street_distance_m(nodes[0], nodes[1]) == before / 2
