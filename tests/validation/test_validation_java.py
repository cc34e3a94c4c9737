"""Statistical validation of the ``mavsim-java`` model (DES engine) against exact theory.

At a landmark of street degree d, the swarm's move is the designated next hop with
probability ``theory.plurality_accuracy(m, d, p, q, tie)``; every "move" decision record
carries its landmark, so the accuracy is measured per degree. Tolerances are 4.5 binomial
standard errors of the theoretical rate.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest
from conftest import SCENARIOS

from mavsim import theory
from mavsim.analysis import summarize
from mavsim.records import REPLICATIONS_FILE, write_run
from mavsim.scenario import Scenario, load_scenario, replace_dotted, scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.sim.streams import Streams

Z = 4.5
#: Per metre energy of the original's formula at s = 5 m/s: 0.95 s^2 - 20.4 s + 130.
LEGACY_WM_PER_M = 0.95 * 5.0**2 - 20.4 * 5.0 + 130.0


def java_grid(**over: Any) -> Scenario:
    s = load_scenario(SCENARIOS / "java-grid10.yaml")
    return replace_dotted(s, over) if over else s


def assert_rate(k: int, n: int, expected: float, what: str) -> None:
    assert n > 0, f"{what}: no trials"
    se = math.sqrt(max(expected * (1.0 - expected), 1e-12) / n)
    observed = k / n
    assert abs(observed - expected) <= Z * se + 1e-12, (
        f"{what}: observed {observed:.5f} ({k}/{n}), theory {expected:.5f}, "
        f"{abs(observed - expected) / se:.1f} standard errors"
    )


def check_accuracy_by_degree(s: Scenario, reps: int, tie: str) -> dict[int, int]:
    """Run `s` with trace; compare the move accuracy per landmark degree with theory."""
    prepared = prepare(s)
    res = simulate(s, range(reps), engine="des", trace=True, prepared=prepared)
    graph = prepared.terrain.graph
    m, p, q = s.swarm.size, s.errors.recognition, s.errors.advice
    right: dict[int, int] = defaultdict(int)
    total: dict[int, int] = defaultdict(int)
    for d in res.decisions:
        assert d.kind == "move"
        assert d.group_size == m
        deg = graph.degree(d.landmark)
        total[deg] += 1
        right[deg] += d.correct
    for deg in sorted(total):
        expected = float(theory.plurality_accuracy(m, deg, p, q, tie))
        assert_rate(right[deg], total[deg], expected, f"m={m} d={deg} p={p} q={q} {tie}")
    # Off landmarks the swarm never errs: every incorrect round is a landmark move.
    wrong_moves = defaultdict(int)
    for d in res.decisions:
        wrong_moves[d.replication] += not d.correct
    for r in res.records:
        assert r.rounds - r.rounds_correct == wrong_moves[r.replication]
        assert r.advice_wrong == wrong_moves[r.replication]
        assert r.round_accuracy == pytest.approx(r.rounds_correct / r.rounds)
        assert r.energy_wm_per_mav == pytest.approx(r.distance_m * LEGACY_WM_PER_M, rel=1e-12)
    return dict(total)


@pytest.mark.parametrize("m", [1, 2, 3, 4, 5, 10])
def test_move_accuracy_per_degree_equals_plurality_accuracy(m: int) -> None:
    s = java_grid(**{"swarm.size": m, "errors.recognition": 0.2, "errors.advice": 0.2})
    counts = check_accuracy_by_degree(s, reps=250, tie="random")
    assert set(counts) <= {2, 3, 4}  # grid degrees
    assert counts.get(3, 0) > 1000
    assert counts.get(4, 0) > 1000


@pytest.mark.parametrize("m", [2, 4])
def test_optimistic_ties_follow_their_theory(m: int) -> None:
    s = java_grid(
        **{
            "swarm.size": m,
            "errors.recognition": 0.3,
            "errors.advice": 0.3,
            "decision.tie_break": "optimistic",
        }
    )
    check_accuracy_by_degree(s, reps=250, tie="optimistic")


@pytest.mark.slow
@pytest.mark.parametrize("m", [7, 15, 20, 30])
@pytest.mark.parametrize("pq", [0.1, 0.3])
def test_move_accuracy_exhaustive(m: int, pq: float) -> None:
    s = java_grid(**{"swarm.size": m, "errors.recognition": pq, "errors.advice": pq})
    check_accuracy_by_degree(s, reps=600, tie="random")


def legacy(shared_data: Path, name: str, **over: Any) -> Scenario:
    s = scenario_from_dict(
        {
            "name": f"java-{name}",
            "model": "mavsim-java",
            "terrain": {"kind": "legacy", "file": str(shared_data / "mavsim-java" / name)},
            "swarm": {"size": 3},
            "errors": {"recognition": 0.2, "advice": 0.2},
            "run": {"replications": 10, "seed": 2021},
        }
    )
    return replace_dotted(s, over) if over else s


@pytest.mark.shared
def test_legacy_map_energy_is_sum_over_edges_flown(shared_data: Path) -> None:
    # Without errors the tour follows shortest street paths, whose lengths the landmark
    # module computes independently: energy = sum of d (0.95 s^2 - 20.4 s + 130).
    s = legacy(shared_data, "unicamp", **{"errors.recognition": 0.0, "errors.advice": 0.0})
    prepared = prepare(s)
    res = simulate(s, range(3), engine="des", prepared=prepared)
    for r in res.records:
        mission = prepared.mission_for(Streams(s.run.seed, r.replication), prepared.lgraph)
        assert mission.segments == len(prepared.landmarks) - 1  # a tour of all landmarks
        assert r.distance_m == pytest.approx(mission.length_m, rel=1e-9)
        assert r.energy_wm_per_mav == pytest.approx(mission.length_m * LEGACY_WM_PER_M, rel=1e-9)
        assert r.round_accuracy == 1.0
        assert r.success_all


@pytest.mark.shared
@pytest.mark.slow
@pytest.mark.parametrize("name", ["unicamp", "paris"])
def test_legacy_map_accuracy_per_degree(shared_data: Path, name: str) -> None:
    s = legacy(shared_data, name, **{"swarm.size": 5})
    counts = check_accuracy_by_degree(s, reps=60, tie="random")
    assert 1 in counts  # dead-end landmarks: always the only hop
    assert min(counts) == 1


def _replications_bytes(tmp: Path, name: str, s: Scenario) -> bytes:
    res = simulate(s, range(30), engine="des")
    out = write_run(tmp / name, res, s, summarize(res.records, s))
    return (out / REPLICATIONS_FILE).read_bytes()


def test_same_seed_gives_byte_identical_replications(tmp_path: Path) -> None:
    s = java_grid(**{"errors.recognition": 0.3, "errors.advice": 0.3})
    assert _replications_bytes(tmp_path, "a", s) == _replications_bytes(tmp_path, "b", s)


@pytest.mark.shared
def test_legacy_hash_ties_go_to_smallest_line_mod_16(shared_data: Path) -> None:
    # The original's HashMap order: among the top-voted vertices the move is one with the
    # smallest (line in vertices.txt) mod 16 (the first voter settles equal keys).
    s = legacy(shared_data, "paris", **{"swarm.size": 4, "decision.tie_break": "legacy_hash"})
    prepared = prepare(s)
    res = simulate(s, range(4), engine="des", trace=True, prepared=prepared)
    graph = prepared.terrain.graph
    ties = 0
    for d in res.decisions:
        votes = json.loads(d.votes)
        top = max(votes.values())
        tied = [v for v, c in votes.items() if c == top]
        if len(tied) > 1:
            ties += 1
            key = min(graph.nodes[v]["line"] % 16 for v in tied)
            assert graph.nodes[d.chosen]["line"] % 16 == key
            assert d.chosen in tied
        else:
            assert d.chosen == tied[0]
    assert ties > 20
