"""Flight plans: exact-k shortest landmark paths, explicit lists, tours; seeding."""

from __future__ import annotations

import itertools
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mavsim.errors import InputError
from mavsim.mission import Mission, make_mission
from mavsim.scenario import LandmarkSpec, MissionSpec
from mavsim.sim.prepare import plan_replication
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks
from mavsim.terrain.legacy import load_legacy


@pytest.fixture(scope="module")
def grid() -> tuple:
    t = grid_terrain(10, 10, 100.0)
    return t, build_landmark_graph(t, t.graph.nodes)


@pytest.mark.parametrize("k", [1, 2, 5, 9, 18])
def test_path_has_exactly_k_hops_and_is_shortest(grid: tuple, k: int) -> None:
    t, lg = grid
    for seed in range(10):
        m = make_mission(t, lg, MissionSpec(kind="path", segments=k), np.random.default_rng(seed))
        assert m.kind == "path"
        assert m.segments == k
        assert len(m.waypoints) == k + 1
        assert len(set(m.waypoints)) == k + 1
        assert all(lg.graph.has_edge(a, b) for a, b in itertools.pairwise(m.waypoints))
        assert nx.shortest_path_length(lg.graph, m.start, m.target) == k
        assert m.length_m == pytest.approx(100.0 * k)


def test_path_is_seeded(grid: tuple) -> None:
    t, lg = grid
    spec = MissionSpec(kind="path", segments=5)
    a = [make_mission(t, lg, spec, np.random.default_rng(s)) for s in range(20)]
    b = [make_mission(t, lg, spec, np.random.default_rng(s)) for s in range(20)]
    assert a == b
    assert len({m.waypoints for m in a}) > 10  # different seeds, different plans


def test_path_endpoints_spread_over_the_grid(grid: tuple) -> None:
    t, lg = grid
    starts = {
        make_mission(t, lg, MissionSpec(segments=3), np.random.default_rng(s)).start
        for s in range(300)
    }
    # s is uniform over the 100 landmarks: 300 draws miss a given one with probability
    # 0.99^300 = 0.049, so about 95 of 100 appear (sd ~2.2)
    assert len(starts) > 85


def test_too_many_segments_names_the_diameter(grid: tuple) -> None:
    t, lg = grid
    assert nx.diameter(lg.graph) == 18
    with pytest.raises(InputError, match=r"19 segments asked.*at most 18 \(its diameter"):
        make_mission(t, lg, MissionSpec(segments=19), np.random.default_rng(0))


def test_path_takes_the_shortest_of_the_k_hop_paths() -> None:
    # a square s-a-t / s-b-t with the a-side longer: both are 2-hop paths from s to t
    t = grid_terrain(2, 2, 100.0)
    g = t.graph
    g.nodes["r0c1"]["y"] = -60.0  # pull r0c1 away: the route through it is longer
    lg = build_landmark_graph(t, g.nodes)
    for seed in range(40):
        m = make_mission(t, lg, MissionSpec(segments=2), np.random.default_rng(seed))
        if {m.start, m.target} == {"r0c0", "r1c1"}:
            assert m.waypoints[1] == "r1c0"
            break
    else:
        pytest.fail("no seed drew the diagonal pair")
    best = min(
        sum(lg.length_m(a, b) for a, b in itertools.pairwise(p))
        for p in nx.all_shortest_paths(lg.graph, m.start, m.target)
    )
    assert m.length_m == pytest.approx(best)


def test_explicit_mission(grid: tuple) -> None:
    t, lg = grid
    spec = MissionSpec(kind="explicit", landmarks=("r0c0", "r0c1", "r1c1", "r1c2"))
    m = make_mission(t, lg, spec, np.random.default_rng(0))
    assert m == Mission("explicit", ("r0c0", "r0c1", "r1c1", "r1c2"), 3, 300.0)
    bad = MissionSpec(kind="explicit", landmarks=("r0c0", "r0c1", "r2c2"))
    with pytest.raises(InputError, match=r"'r0c1' -> 'r2c2' \(segment 2\) are not adjacent"):
        make_mission(t, lg, bad, np.random.default_rng(0))
    with pytest.raises(InputError, match="not a landmark"):
        make_mission(
            t, lg, MissionSpec(kind="explicit", landmarks=("r0c0", "x")), np.random.default_rng(0)
        )
    with pytest.raises(InputError, match="at least 2"):
        make_mission(
            t, lg, MissionSpec(kind="explicit", landmarks=("r0c0",)), np.random.default_rng(0)
        )


def test_tour_visits_k_distinct_landmarks_along_streets() -> None:
    t = grid_terrain(10, 10, 100.0)
    marks = select_landmarks(
        t, LandmarkSpec(select="random", fraction=0.25), np.random.default_rng(3)
    )
    lg = build_landmark_graph(t, marks, "streets")
    m = make_mission(t, lg, MissionSpec(kind="tour", segments=None), np.random.default_rng(4))
    assert sorted(m.waypoints) == sorted(marks)
    assert m.segments == len(marks) - 1
    expected = sum(
        nx.shortest_path_length(t.graph, a, b, weight="length_m")
        for a, b in itertools.pairwise(m.waypoints)
    )
    assert m.length_m == pytest.approx(expected)
    few = make_mission(t, lg, MissionSpec(kind="tour", segments=5), np.random.default_rng(4))
    assert len(few.waypoints) == 5
    assert few.segments == 4
    assert few.waypoints == m.waypoints[:5]  # the same seeded order, cut short
    with pytest.raises(InputError, match="between 2 and 25"):
        make_mission(t, lg, MissionSpec(kind="tour", segments=26), np.random.default_rng(4))


def test_tour_orders_are_uniform() -> None:
    # 3 landmarks: each of the 6 orders has probability 1/6; 1200 tours, 5-sigma bounds
    t = grid_terrain(1, 3, 100.0)
    lg = build_landmark_graph(t, t.graph.nodes, "streets")
    rng = np.random.default_rng(11)
    counts: dict[tuple[str, ...], int] = {}
    for _ in range(1200):
        w = make_mission(t, lg, MissionSpec(kind="tour", segments=None), rng).waypoints
        counts[w] = counts.get(w, 0) + 1
    assert len(counts) == 6
    sd = (1200 * (1 / 6) * (5 / 6)) ** 0.5
    assert all(abs(c - 200) < 5 * sd for c in counts.values())


def test_mission_must_match_the_landmark_graph(grid: tuple) -> None:
    _, lg = grid
    with pytest.raises(InputError, match="another terrain"):
        make_mission(grid_terrain(3, 3, 1.0), lg, MissionSpec(), np.random.default_rng(0))


def test_legacy_carleton_path_and_limit(shared_data: Path) -> None:
    t = load_legacy(shared_data / "mavsim-java" / "carleton")
    lg = build_landmark_graph(t, t.landmark_flags, "streets")
    diameter = nx.diameter(lg.graph)
    m = make_mission(t, lg, MissionSpec(segments=diameter), np.random.default_rng(1))
    assert nx.shortest_path_length(lg.graph, m.start, m.target) == diameter
    with pytest.raises(InputError, match=f"at most {diameter} "):
        make_mission(t, lg, MissionSpec(segments=diameter + 1), np.random.default_rng(1))


def test_plan_replication_uses_the_named_streams(tmp_path: Path) -> None:
    from mavsim.scenario import load_scenario, replace_dotted
    from mavsim.sim.prepare import prepare
    from mavsim.sim.streams import Streams, plan_stream
    from mavsim.terrain import load_terrain

    path = tmp_path / "s.yaml"
    path.write_text(
        "terrain: {kind: grid, rows: 8, cols: 8, spacing_m: 50}\n"
        "landmarks: {select: random, fraction: 0.5, per_replication: true}\n"
        "mission: {kind: path, segments: 3, per_replication: false}\n"
        "run: {seed: 99}\n"
    )
    sc = load_scenario(path)
    t = load_terrain(sc.terrain)
    marks0, lg0, m0 = plan_replication(sc, t, 0)
    marks1, lg1, m1 = plan_replication(sc, t, 1)
    assert marks0 == select_landmarks(t, sc.landmarks, Streams(99, 0).get("landmarks"))
    assert marks1 == select_landmarks(t, sc.landmarks, Streams(99, 1).get("landmarks"))
    assert marks0 != marks1
    # a landmark set per replication: each plan comes from its replication's stream
    assert m0 == make_mission(t, lg0, sc.mission, Streams(99, 0).get("mission"))
    assert m1 == make_mission(t, lg1, sc.mission, Streams(99, 1).get("mission"))
    # a fixed set and a shared plan: both from the replication-independent streams
    fixed = replace_dotted(sc, {"landmarks.per_replication": False})
    f0, flg, fm0 = plan_replication(fixed, t, 0)
    assert f0 == select_landmarks(t, fixed.landmarks, plan_stream(99, "landmarks"))
    assert fm0 == make_mission(t, flg, fixed.mission, plan_stream(99, "mission"))
    assert plan_replication(fixed, t, 5)[2] == fm0
    # and the simulator's preparation draws the same
    for scen in (sc, fixed):
        prep = prepare(scen)
        for rep in (0, 1):
            streams = Streams(99, rep)
            lg = prep.landmark_graph(streams)
            assert prep.mission_for(streams, lg) == plan_replication(scen, t, rep)[2]


@pytest.mark.parametrize("seed", range(12))
def test_path_on_random_graphs_is_the_least_length_k_hop_path(seed: int) -> None:
    from test_landmarks import random_terrain

    t = random_terrain(seed, n=16, m=28)
    comp = max(nx.connected_components(t.graph), key=len)
    lg = build_landmark_graph(t, sorted(comp))
    diameter = nx.diameter(lg.graph)
    rng = np.random.default_rng(seed)
    for k in range(1, diameter + 1):
        m = make_mission(t, lg, MissionSpec(segments=k), rng)
        assert nx.shortest_path_length(lg.graph, m.start, m.target) == k
        lengths = [
            sum(lg.length_m(a, b) for a, b in itertools.pairwise(p))
            for p in nx.all_shortest_paths(lg.graph, m.start, m.target)
        ]
        assert m.length_m == pytest.approx(min(lengths))
    with pytest.raises(InputError, match=f"at most {diameter} "):
        make_mission(t, lg, MissionSpec(segments=diameter + 1), rng)
