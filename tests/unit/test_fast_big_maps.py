"""The paper model's fast engine on every map size: no all-pairs table, no fallback.

Above 2,500 landmarks the fast engine used to draw each replication's plan with
:func:`mavsim.mission.make_mission` (about as slow as the DES). The plan sampler now
serves any size from local searches; these tests pin its k-hop sets to the all-pairs
result they replace and check that a big grid never takes the per-replication path.
"""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
import pytest
from conftest import grid_paper_scenario

from mavsim.models.paper import fast as paper_fast
from mavsim.scenario import LandmarkSpec, MissionSpec, TerrainSpec
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.terrain import Terrain
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import LandmarkGraph, build_landmark_graph


def _random_lgraph(seed: int) -> LandmarkGraph:
    g0 = nx.gnm_random_graph(300, 420, seed=seed)
    g = nx.Graph()
    rng = np.random.default_rng(seed)
    for v in g0.nodes:
        g.add_node(f"n{v:03d}", x=float(rng.uniform(0, 1e3)), y=float(rng.uniform(0, 1e3)))
    for u, v in g0.edges:
        g.add_edge(f"n{u:03d}", f"n{v:03d}", length_m=float(rng.uniform(1.0, 50.0)))
    t = Terrain(f"random{seed}", g)
    return build_landmark_graph(t, sorted(g.nodes))


@pytest.mark.parametrize("k", [1, 3, 7])
@pytest.mark.parametrize("seed", [0, 1])
def test_k_hop_sets_equal_the_all_pairs_table(seed: int, k: int) -> None:
    from mavsim.terrain.csgraph import hop_rows, nodes_at_hops

    lg = _random_lgraph(seed)
    full = lg.hop_distances(list(lg.landmarks))
    got = nodes_at_hops(lg.hop_matrix(), k)
    assert len(got) == len(lg.landmarks)
    for i, row in enumerate(full):
        assert np.array_equal(got[i], np.flatnonzero(row == k))
    rows = hop_rows(lg.hop_matrix(), [0, 5], k)
    capped = np.where(full[[0, 5]] <= k, full[[0, 5]], np.inf)
    assert np.array_equal(rows, capped)


def test_k_hop_sets_on_a_grid_in_small_batches(monkeypatch: pytest.MonkeyPatch) -> None:
    """Batches halved by the dense-size bound give the same sets."""
    t = grid_terrain(14, 15, 100.0)
    lg = build_landmark_graph(t, sorted(t.graph.nodes))
    full = lg.hop_distances(list(lg.landmarks))
    from mavsim.terrain import csgraph

    monkeypatch.setattr(csgraph, "_DENSE_MAX", 500)
    got = csgraph.nodes_at_hops(lg.hop_matrix(), 6)
    for i, row in enumerate(full):
        assert np.array_equal(got[i], np.flatnonzero(row == 6))


def test_fast_engine_uses_the_sampler_above_2500_landmarks(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    sc = dataclasses.replace(
        grid_paper_scenario(5, k=10),
        terrain=TerrainSpec(kind="grid", rows=51, cols=51, spacing_m=100.0),
        landmarks=LandmarkSpec(select="all"),
        mission=MissionSpec(kind="path", segments=10),
    )
    pr = prepare(sc)
    assert pr.lgraph is not None
    assert len(pr.lgraph.landmarks) > 2500

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("per-replication make_mission called by the fast engine")

    monkeypatch.setattr("mavsim.mission.make_mission", refuse)
    res = simulate(sc, range(40), engine="fast", prepared=pr)
    assert len(res.records) == 40
    sampler = paper_fast._SAMPLERS[pr.lgraph][10]
    assert sampler._list
    for plan in sampler._list:
        near = nx.single_source_shortest_path_length(pr.lgraph.graph, plan.waypoints[0], 10)
        assert near[plan.waypoints[-1]] == 10  # a k-hop plan, as make_mission draws
    assert pr.lgraph._all_hops is None  # no all-pairs hop table was built


def test_a_300_by_300_path_grid_is_not_refused_but_a_tour_is() -> None:
    """The landmark graph no longer needs landmark x node rows; tours still do."""
    from mavsim.errors import InputError
    from mavsim.scenario import scenario_from_dict

    big = {"terrain": {"kind": "grid", "rows": 300, "cols": 300}, "landmarks": {"select": "all"}}
    sc = scenario_from_dict({**big, "mission": {"kind": "path", "segments": 5}})
    assert sc.terrain.rows == 300
    with pytest.raises(InputError, match="300 x 300 grid"):
        scenario_from_dict({**big, "mission": {"kind": "tour"}})
    with pytest.raises(InputError, match="1000 x 1000 grid"):
        scenario_from_dict({"terrain": {"kind": "grid", "rows": 1000, "cols": 1000}})


@pytest.mark.parametrize("select", ["all", "random"])
def test_missions_from_bounded_hop_rows_equal_the_all_pairs_ones(
    monkeypatch: pytest.MonkeyPatch, select: str
) -> None:
    """Above the all-pairs size make_mission searches k hops only: the same missions."""
    from mavsim.mission import make_mission
    from mavsim.terrain import landmarks

    t = grid_terrain(9, 11, 100.0)
    rng = np.random.default_rng(5)
    nodes = sorted(t.graph.nodes)
    marks = nodes if select == "all" else sorted(rng.choice(nodes, 50, replace=False).tolist())
    spec = MissionSpec(kind="path", segments=4)
    whole = build_landmark_graph(t, marks)
    want = [make_mission(t, whole, spec, np.random.default_rng(s)) for s in range(30)]
    monkeypatch.setattr(landmarks, "_ALL_PAIRS_MAX", 0)
    bounded = build_landmark_graph(t, marks)
    got = [make_mission(t, bounded, spec, np.random.default_rng(s)) for s in range(30)]
    assert got == want
    assert bounded._all_hops is None
    full = whole.hop_distances(list(whole.landmarks))
    diameter = int(full[np.isfinite(full)].max())
    from mavsim.errors import InputError

    with pytest.raises(InputError, match=f"allows at most {diameter} "):
        make_mission(t, bounded, MissionSpec(kind="path", segments=60), np.random.default_rng(0))


def test_sampler_refuses_k_above_the_diameter_with_the_diameter() -> None:
    from mavsim.errors import InputError

    t = grid_terrain(4, 7, 100.0)  # hop diameter 3 + 6 = 9
    lg = build_landmark_graph(t, sorted(t.graph.nodes))
    assert paper_fast._PathSampler.build(lg, 9).sources
    with pytest.raises(InputError, match="allows at most 9 "):
        paper_fast._PathSampler.build(lg, 10)
