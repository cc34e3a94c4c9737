"""The fast engine's batched k-hop plans equal make_mission's, ties included (issue 18).

:mod:`mavsim.models.paper.plans` builds the plans of many endpoint pairs at once. Each
must be the plan :func:`mavsim.mission.make_mission` flies between the same endpoints:
the least-length k-hop path, ties to the lexicographically smallest prefix, layer by
layer. The references are ``mavsim.mission._plan_between`` (make_mission's own code) and
a pure-Python layered programme on networkx written here; the same programme with a
slipped tie rule (the smallest last predecessor instead of the smallest prefix) is run
beside them, to show that the graphs below do tell the two rules apart.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mavsim.mission import _plan_between
from mavsim.models.paper import plans as paper_plans
from mavsim.models.paper.plans import _make_plan, _PathSampler, _plan_arrays
from mavsim.terrain import Terrain
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import LandmarkGraph, build_landmark_graph
from mavsim.terrain.legacy import load_legacy

LEGACY = ("carleton", "grid10", "grid25", "paris", "unicamp")

Option = tuple[float, tuple[str, ...]]


def prefix_rule(options: list[Option]) -> Option:
    """make_mission's rule: least length, then the smallest path so far."""
    return min(options)


def last_step_rule(options: list[Option]) -> Option:
    """A slipped rule: least length, then the smallest predecessor alone."""
    return min(options, key=lambda o: (o[0], o[1][-2]))


def layered_path(
    lg: LandmarkGraph, s: str, t: str, k: int, rule: Callable[[list[Option]], Option]
) -> tuple[str, ...]:
    """The layered least-length k-hop programme, on networkx, with tie rule `rule`."""
    g = lg.graph
    from_s = nx.single_source_shortest_path_length(g, s, cutoff=k)
    to_t = nx.single_source_shortest_path_length(g, t, cutoff=k)
    assert from_s[t] == k
    layers: list[list[str]] = [[] for _ in range(k + 1)]
    for v, h in from_s.items():
        if to_t.get(v) == k - h:
            layers[h].append(v)
    best: dict[str, Option] = {s: (0.0, (s,))}
    for level in range(1, k + 1):
        for v in layers[level]:
            options = [
                (best[u][0] + float(g.edges[u, v]["length_m"]), (*best[u][1], v))
                for u in layers[level - 1]
                if g.has_edge(u, v)
            ]
            best[v] = rule(options)
    return best[t][1]


def k_hop_pairs(lg: LandmarkGraph, k: int, most: int, seed: int) -> list[tuple[int, int]]:
    """Up to `most` endpoint pairs (ranks) exactly k hops apart, drawn with `seed`."""
    sampler = _PathSampler.build(lg, k)
    pairs = [(s, int(t)) for s in sampler.sources for t in sampler.targets[s]]
    if len(pairs) > most:
        pick = np.random.default_rng(seed).choice(len(pairs), size=most, replace=False)
        pairs = [pairs[int(i)] for i in np.sort(pick)]
    return pairs


def check_batched(lg: LandmarkGraph, k: int, most: int = 300, seed: int = 0) -> int:
    """Every batched plan equals the references; returns how many pairs the slipped tie
    rule gets wrong (the pairs whose plan a tie decides)."""
    pairs = k_hop_pairs(lg, k, most, seed)
    assert pairs
    src = np.array([s for s, _ in pairs], dtype=np.int64)
    dst = np.array([t for _, t in pairs], dtype=np.int64)
    ranks, legs, n_adv, n_rec = _plan_arrays(lg, src, dst, k)
    marks = lg.landmarks
    slipped = 0
    for i, (s, t) in enumerate(pairs):
        got = tuple(marks[int(j)] for j in ranks[i])
        hops = lg.hop_distances([marks[s]], max_hops=k)[0]
        want = tuple(_plan_between(lg, marks[s], marks[t], hops))
        assert got == want, (marks[s], marks[t])
        assert layered_path(lg, marks[s], marks[t], k, prefix_rule) == want
        slipped += layered_path(lg, marks[s], marks[t], k, last_step_rule) != want
        plan = _make_plan(lg, want)
        assert np.array_equal(legs[i], plan.leg_m)  # the same floats, bit for bit
        assert np.array_equal(n_adv[i], plan.n_adv)
        assert np.array_equal(n_rec[i], plan.n_rec)
    return slipped


def lattice_terrain(rows: int, cols: int, seed: int) -> Terrain:
    """A lattice with edges of 100 or 200 m and some diagonal chords: many equal lengths.

    Node ids ``n0``, ``n1``, ... sort as strings (``n10 < n2``), not as numbers.
    """
    rng = np.random.default_rng(seed)
    g = nx.Graph()
    name = {(r, c): f"n{r * cols + c}" for r in range(rows) for c in range(cols)}
    for (r, c), v in name.items():
        g.add_node(v, x=100.0 * c, y=100.0 * r)
    for (r, c), v in name.items():
        for dr, dc in ((0, 1), (1, 0)):
            if (r + dr, c + dc) in name:
                g.add_edge(v, name[(r + dr, c + dc)], length_m=float(rng.choice([100, 200])))
        if (r + 1, c + 1) in name and rng.random() < 0.3:
            g.add_edge(v, name[(r + 1, c + 1)], length_m=float(rng.choice([200, 300])))
    return Terrain(name=f"lattice{seed}", graph=g)


def test_the_tie_rule_is_the_smallest_prefix_not_the_smallest_last_step() -> None:
    """Two 3-hop paths of equal length: (s, a, z, t) has the smaller prefix, (s, b, y, t)
    the smaller last predecessor; make_mission flies the first."""
    g = nx.Graph()
    for v, (x, y) in {"s": (0, 0), "a": (1, 1), "b": (1, -1), "z": (2, 1), "y": (2, -1)}.items():
        g.add_node(v, x=100.0 * x, y=100.0 * y)
    g.add_node("t", x=300.0, y=0.0)
    for u, v in (("s", "a"), ("a", "z"), ("z", "t"), ("s", "b"), ("b", "y"), ("y", "t")):
        g.add_edge(u, v, length_m=100.0)
    lg = build_landmark_graph(Terrain(name="diamond", graph=g), sorted(g.nodes), "streets")
    index = {v: i for i, v in enumerate(lg.landmarks)}
    ranks = _plan_arrays(lg, np.array([index["s"]]), np.array([index["t"]]), 3)[0]
    assert tuple(lg.landmarks[int(i)] for i in ranks[0]) == ("s", "a", "z", "t")
    assert layered_path(lg, "s", "t", 3, last_step_rule) == ("s", "b", "y", "t")
    # and from t back to s: (t, y, b, s) < (t, z, a, s)
    ranks = _plan_arrays(lg, np.array([index["t"]]), np.array([index["s"]]), 3)[0]
    assert tuple(lg.landmarks[int(i)] for i in ranks[0]) == ("t", "y", "b", "s")


@pytest.mark.parametrize(("seed", "fraction", "k"), [(1, 1.0, 4), (2, 1.0, 7), (3, 0.4, 3)])
def test_random_lattices_with_ties(seed: int, fraction: float, k: int) -> None:
    t = lattice_terrain(8, 9, seed)
    nodes = sorted(t.graph.nodes)
    rng = np.random.default_rng(seed)
    marks = sorted(rng.choice(nodes, size=round(fraction * len(nodes)), replace=False).tolist())
    for flight in ("streets", "straight"):
        lg = build_landmark_graph(t, marks, flight)
        slipped = check_batched(lg, k, seed=seed)
        if flight == "streets":  # lengths are sums of whole hundreds: ties abound
            assert slipped > 0


@pytest.mark.parametrize(("rows", "fraction", "k"), [(9, 1.0, 3), (9, 1.0, 10), (14, 0.3, 4)])
def test_grids(rows: int, fraction: float, k: int) -> None:
    t = grid_terrain(rows, rows + 2, 100.0)
    nodes = sorted(t.graph.nodes)
    rng = np.random.default_rng(rows)
    marks = sorted(rng.choice(nodes, size=round(fraction * len(nodes)), replace=False).tolist())
    lg = build_landmark_graph(t, marks)
    # most plans of a grid are decided by ties (equal legs), though a grid's ids make
    # the slipped rule agree with the true one: the lattices above tell them apart
    check_batched(lg, k, seed=rows)


def test_pairs_split_over_several_chunks_give_the_same_plans(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The scratch arrays are reset between chunks of pairs: chunking changes nothing."""
    t = lattice_terrain(8, 9, 4)
    lg = build_landmark_graph(t, sorted(t.graph.nodes), "streets")
    pairs = k_hop_pairs(lg, 5, 200, 4)
    src = np.array([s for s, _ in pairs], dtype=np.int64)
    dst = np.array([d for _, d in pairs], dtype=np.int64)
    whole = _plan_arrays(lg, src, dst, 5)
    for states in (len(lg.landmarks), 7 * len(lg.landmarks)):  # 1 and 7 pairs per chunk
        monkeypatch.setattr(paper_plans, "_STATES_MAX", states)
        for got, want in zip(_plan_arrays(lg, src, dst, 5), whole, strict=True):
            assert np.array_equal(got, want)


@pytest.mark.parametrize("name", LEGACY)
def test_legacy_maps(shared_data: Path, name: str) -> None:
    t = load_legacy(shared_data / "mavsim-java" / name)
    marks = sorted(t.landmark_flags) or [
        n for n in sorted(t.graph.nodes) if t.graph.degree(n) != 2
    ]
    for flight, k in (("straight", 3), ("streets", 6)):
        lg = build_landmark_graph(t, marks, flight)
        diameter = nx.diameter(lg.graph)
        check_batched(lg, min(k, diameter), most=150, seed=len(name))
        check_batched(lg, diameter, most=40, seed=len(name))
