"""Landmark selection and the landmark graph, checked against its definition."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest

from mavsim.errors import InputError
from mavsim.scenario import LandmarkSpec
from mavsim.terrain import Terrain
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks


def random_terrain(seed: int, n: int = 18, m: int = 30) -> Terrain:
    """A random planar-positioned graph (possibly disconnected), lengths >= straight line."""
    rng = np.random.default_rng(seed)
    g0 = nx.gnm_random_graph(n, m, seed=seed)
    g = nx.Graph()
    for v in g0.nodes:
        g.add_node(f"v{v}", x=float(rng.uniform(0, 1000)), y=float(rng.uniform(0, 1000)))
    for u, v in g0.edges:
        a, b = g.nodes[f"v{u}"], g.nodes[f"v{v}"]
        straight = math.hypot(a["x"] - b["x"], a["y"] - b["y"])
        g.add_edge(f"v{u}", f"v{v}", length_m=straight * float(rng.uniform(1.0, 1.5)) + 1.0)
    return Terrain(f"random{seed}", g)


def reference_adjacency(t: Terrain, marks: set[str]) -> dict[tuple[str, str], float]:
    """By definition: u-v iff a shortest street path joins them through no other landmark,
    i.e. the shortest path inside (non-landmarks + {u, v}) is as short as any path."""
    out = {}
    free = set(t.graph.nodes) - marks
    for u, v in itertools.combinations(sorted(marks), 2):
        sub = t.graph.subgraph(free | {u, v})
        if nx.has_path(sub, u, v):
            inside = nx.shortest_path_length(sub, u, v, weight="length_m")
            best = nx.shortest_path_length(t.graph, u, v, weight="length_m")
            if inside <= best * (1 + 1e-9) + 1e-9:
                out[(u, v)] = inside
    return out


@pytest.mark.parametrize("seed", range(25))
def test_landmark_graph_matches_its_definition(seed: int) -> None:
    t = random_terrain(seed)
    rng = np.random.default_rng(100 + seed)
    nodes = sorted(t.graph.nodes)
    marks = {nodes[int(i)] for i in rng.choice(len(nodes), size=7, replace=False)}
    ref = reference_adjacency(t, marks)
    comps = sorted(nx.connected_components(nx.Graph(list(ref))), key=len, reverse=True)
    if not comps or len(comps[0]) < 2:
        with pytest.raises(InputError, match="fewer than 2 connected landmarks"):
            build_landmark_graph(t, marks)
        return
    keep = comps[0] if len(comps) == 1 or len(comps[0]) > len(comps[1]) else None
    lg = build_landmark_graph(t, marks, "streets")
    kept = set(lg.landmarks)
    if keep is not None:
        assert kept == keep
    assert set(lg.dropped) == marks - kept
    expected = {k: d for k, d in ref.items() if k[0] in kept}
    got = {tuple(sorted((u, v))): d for u, v, d in lg.graph.edges(data="street_m")}
    assert set(got) == set(expected)
    for k, d in expected.items():
        assert got[k] == pytest.approx(d)
        assert lg.length_m(*k) == pytest.approx(d)  # streets flight
    straight = build_landmark_graph(t, marks, "straight")
    for u, v, d in straight.graph.edges(data="length_m"):
        assert d == pytest.approx(t.distance_m(u, v))
    # path(): a street path through no other landmark whose length is the edge's
    for u, v in list(lg.graph.edges)[:6]:
        p = lg.path(u, v)
        assert p[0] == u
        assert p[-1] == v
        assert not (set(p[1:-1]) & marks)
        length = sum(t.graph.edges[a, b]["length_m"] for a, b in itertools.pairwise(p))
        assert length == pytest.approx(lg.graph.edges[u, v]["street_m"])
        assert lg.path(v, u) == p[::-1]


def test_grid_with_all_landmarks_is_the_grid() -> None:
    t = grid_terrain(6, 5, 100.0)
    lg = build_landmark_graph(t, t.graph.nodes)
    assert nx.utils.graphs_equal(nx.Graph(lg.graph.edges), nx.Graph(t.graph.edges))
    assert lg.candidates("r2c2") == ("r1c2", "r2c1", "r2c3", "r3c2")
    assert lg.candidates("r0c0") == ("r0c1", "r1c0")
    assert all(d == 100.0 for *_, d in lg.graph.edges(data="length_m"))


def test_street_and_hop_distances() -> None:
    t = grid_terrain(4, 4, 100.0)
    marks = ["r0c0", "r0c3", "r3c3", "r1c1"]
    lg = build_landmark_graph(t, marks)
    # unrestricted shortest street distances, whatever lies between
    assert lg.street_distance_m("r0c0", "r3c3") == pytest.approx(600.0)
    assert lg.street_distance_m("r0c0", "r1c1") == pytest.approx(200.0)
    hops = lg.hop_distances(["r0c0"])[0]
    order = list(lg.landmarks)
    assert hops[order.index("r0c0")] == 0
    assert set(hops) <= {0.0, 1.0, 2.0}


def test_path_between_non_adjacent_landmarks_is_an_error() -> None:
    t = grid_terrain(1, 5, 10.0)  # a line: r0c0 - r0c1 - ... - r0c4
    lg = build_landmark_graph(t, ["r0c0", "r0c2", "r0c4"])
    assert set(lg.graph.edges) == {("r0c0", "r0c2"), ("r0c2", "r0c4")}
    with pytest.raises(InputError, match="not adjacent"):
        lg.path("r0c0", "r0c4")


def test_disconnected_terrain_keeps_the_largest_component() -> None:
    g = nx.union(
        grid_terrain(3, 3, 10.0).graph,
        nx.relabel_nodes(grid_terrain(2, 1, 10.0).graph, {"r0c0": "far0", "r1c0": "far1"}),
    )
    t = Terrain("two", g)
    lg = build_landmark_graph(t, g.nodes)
    assert lg.dropped == ("far0", "far1")
    assert len(lg.landmarks) == 9
    assert any("dropped 2 unreachable" in n for n in lg.notes)


def test_unknown_flight_and_nodes() -> None:
    t = grid_terrain(3, 3, 10.0)
    with pytest.raises(InputError, match=r"mission\.flight"):
        build_landmark_graph(t, ["r0c0", "r1c1"], "teleport")
    with pytest.raises(InputError, match="'nope'"):
        build_landmark_graph(t, ["r0c0", "nope"])


# ------------------------------------------------------------------------ selection
def test_select_all_and_intersections() -> None:
    t = grid_terrain(4, 4, 100.0)
    assert select_landmarks(t, LandmarkSpec(select="all")) == tuple(sorted(t.graph.nodes))
    inter = select_landmarks(t, LandmarkSpec(select="intersections"))
    assert set(inter) == set(t.graph.nodes) - {"r0c0", "r0c3", "r3c0", "r3c3"}


def test_select_random_is_seeded_sorted_and_sized() -> None:
    t = grid_terrain(10, 10, 100.0)
    spec = LandmarkSpec(select="random", fraction=0.25)
    a = select_landmarks(t, spec, np.random.default_rng(5))
    b = select_landmarks(t, spec, np.random.default_rng(5))
    c = select_landmarks(t, spec, np.random.default_rng(6))
    assert a == b
    assert a != c
    assert len(a) == 25
    assert list(a) == sorted(a)
    tiny = select_landmarks(
        t, LandmarkSpec(select="random", fraction=0.001), np.random.default_rng(1)
    )
    assert len(tiny) == 2  # at least 2
    with pytest.raises(InputError, match="random generator"):
        select_landmarks(t, spec, None)


def test_select_random_is_uniform() -> None:
    # each node is drawn with probability 25/100; over 400 draws its count is
    # Binomial(400, 0.25): mean 100, sd 8.66; 5 sigma bounds for all 100 nodes
    t = grid_terrain(10, 10, 100.0)
    rng = np.random.default_rng(2024)
    counts = dict.fromkeys(t.graph.nodes, 0)
    for _ in range(400):
        for n in select_landmarks(t, LandmarkSpec(select="random", fraction=0.25), rng):
            counts[n] += 1
    sd = math.sqrt(400 * 0.25 * 0.75)
    assert all(abs(c - 100) < 5 * sd for c in counts.values())


def test_select_ids() -> None:
    t = grid_terrain(3, 3, 10.0)
    got = select_landmarks(t, LandmarkSpec(select="ids", ids=("r2c2", "r0c0", "r2c2")))
    assert got == ("r0c0", "r2c2")
    with pytest.raises(InputError, match=r"landmarks\.ids: .*'r9c9'"):
        select_landmarks(t, LandmarkSpec(select="ids", ids=("r0c0", "r9c9")))
    with pytest.raises(InputError, match="at least 2"):
        select_landmarks(t, LandmarkSpec(select="ids", ids=("r0c0",)))


def test_select_file_flags() -> None:
    t = grid_terrain(3, 3, 10.0)
    flagged = Terrain("f", t.graph, landmark_flags=frozenset({"r1c1", "r0c2"}))
    assert select_landmarks(flagged, LandmarkSpec(select="file")) == ("r0c2", "r1c1")
    with pytest.raises(InputError, match="marks no landmarks"):
        select_landmarks(t, LandmarkSpec(select="file"))


def test_select_tags_accepts_merged_lists() -> None:
    t = grid_terrain(3, 3, 10.0)
    g = t.graph.copy()
    g.nodes["r0c0"]["tags"] = {"highway": ["crossing", "stop"]}  # after consolidation
    g.nodes["r2c2"]["tags"] = {"highway": "traffic_signals"}
    g.nodes["r1c1"]["tags"] = {"highway": "street_lamp"}
    tagged = Terrain("tags", g)
    assert select_landmarks(tagged, LandmarkSpec(select="tags")) == ("r0c0", "r2c2")


def test_landmark_set_without_adjacency_serves_tours() -> None:
    t = grid_terrain(6, 6, 100.0)
    marks = ["r0c0", "r2c3", "r5c5", "r4c1"]
    full = build_landmark_graph(t, marks, "streets")
    bare = build_landmark_graph(t, marks, "streets", adjacency=False)
    assert bare.landmarks == full.landmarks
    assert bare.graph.number_of_edges() == 0
    for a, b in itertools.combinations(marks, 2):
        assert bare.street_distance_m(a, b) == pytest.approx(full.street_distance_m(a, b))
    with pytest.raises(InputError, match="fewer than 2 landmarks"):
        build_landmark_graph(t, ["r0c0"], adjacency=False)
