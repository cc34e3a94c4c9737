"""A tour's street distances come from its stops' rows, searched per stop and kept per
terrain in a bounded cache: the floats of a whole search, whatever the landmark set."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from mavsim.terrain import Terrain
from mavsim.terrain import landmarks as landmarks_mod
from mavsim.terrain.landmarks import build_landmark_graph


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
    from mavsim.terrain.landmarks import street_rows_cache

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


def test_a_tour_searches_the_streets_from_its_stops_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Drawing a tour of 10 stops over 225 landmarks drawn per replication searches the
    streets from its 9 legs' sources, not from every landmark (which took 2 s a replication on
    a 100 x 100 grid and a landmarks x landmarks table per plan)."""
    import scipy.sparse.csgraph as csgraph

    from mavsim.scenario import scenario_from_dict
    from mavsim.sim.prepare import prepare

    scenario = scenario_from_dict(
        {
            "name": "tour-rows",
            "model": "mavsim-java",
            "terrain": {"kind": "grid", "rows": 30, "cols": 30, "spacing_m": 100.0},
            "landmarks": {"select": "random", "fraction": 0.25, "per_replication": True},
            "mission": {"kind": "tour", "segments": 10},
        }
    )
    prepared = prepare(scenario)
    searched: list[int] = []
    real = csgraph.dijkstra

    def counting(*args: object, **kwargs: object) -> object:
        indices = kwargs.get("indices")
        searched.append(int(np.size(indices)) if indices is not None else -1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(csgraph, "dijkstra", counting)
    for r in range(3):
        before = len(searched)
        plan = prepared.plan(r)
        assert len(plan.landmarks) == 225
        assert plan.mission.segments == 9  # a tour's segments are its stops
        rows = searched[before:]
        assert rows, "the tour's street distances were searched"
        assert -1 not in rows  # never an all-sources search
        assert sum(rows) <= 9, rows  # at most one row per leg's source
