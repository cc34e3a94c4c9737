"""Unit tests of the vectorised engines (sim.fast and the models) against voting.py and theory.

Statistical checks use fixed seeds and tolerances of 4 binomial standard errors around the
exact closed forms of mavsim.theory, so a correct engine fails them with probability below
1e-4 per check (and, the seeds being fixed, never intermittently).
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from typing import Any

import numpy as np
import pytest
from conftest import effective_counts, grid_paper_scenario
from scipy import stats

from mavsim import theory
from mavsim.errors import EngineError
from mavsim.models.java import fast as java_fast
from mavsim.models.paper import fast as paper_fast
from mavsim.scenario import (
    DecisionSpec,
    EnergySpec,
    ErrorsSpec,
    LandmarkSpec,
    MissionSpec,
    RadioSpec,
    RunSpec,
    Scenario,
    SwarmSpec,
    TerrainSpec,
)
from mavsim.sim import bulk as bulk_streams
from mavsim.sim import context, fast, simulate, vector, voting
from mavsim.sim.prepare import prepare

Z = 4.0  # standard errors allowed around the exact value


def paper(m: int, p: float = 0.2, q: float = 0.2, k: int = 10, **kw: Any) -> Scenario:
    """A paper-model scenario on the 10 x 10 grid (ideal radio, abort)."""
    return grid_paper_scenario(m, p, q, k, **kw)


def java(m: int, p: float = 0.2, q: float = 0.2, rows: int = 10) -> Scenario:
    """A mavsim-java scenario on a grid with 25% random landmarks per replication."""
    return Scenario(
        model="mavsim-java",
        terrain=TerrainSpec(kind="grid", rows=rows, cols=rows, spacing_m=100.0),
        landmarks=LandmarkSpec(select="random", fraction=0.25, per_replication=True),
        mission=MissionSpec(kind="tour", segments=None, flight="streets"),
        swarm=SwarmSpec(size=m, speed_mps=5.0),
        errors=ErrorsSpec(recognition=p, advice=q, alternatives="neighbours"),
        decision=DecisionSpec(rule="plurality", tie_break="random", on_error="reroute"),
        energy=EnergySpec(model="legacy_quadratic"),
        run=RunSpec(seed=7),
    )


def rate(records: list, wrong: str, total: str) -> tuple[float, float]:
    """A pooled rate and its trials; decisions count in effective independent trials
    (the MAVs of a group decide alike), readings MAV by MAV."""
    if total.endswith("_decisions"):
        k, n_eff = effective_counts(records, wrong, total)
        return k / n_eff, n_eff
    n = sum(getattr(r, total) for r in records)
    return sum(getattr(r, wrong) for r in records) / n, n


def assert_close_rate(observed: float, n: int, expected: float) -> None:
    se = math.sqrt(max(expected * (1 - expected), 1e-12) / n)
    assert abs(observed - expected) <= Z * se + 1e-12, (observed, expected, se)


def same_record(a, b) -> bool:
    ta, tb = dataclasses.astuple(a), dataclasses.astuple(b)
    return all(
        (isinstance(x, float) and math.isnan(x) and math.isnan(y)) or x == y
        for x, y in zip(ta, tb, strict=True)
    )


# ------------------------------------------------------------------ vote kernels
def test_vote_counts_equal_per_row_bincount() -> None:
    rng = np.random.default_rng(1)
    values = rng.integers(0, 5, size=(50, 9))
    mask = rng.random((50, 9)) < 0.7
    counts = vector.vote_counts(values, 5, mask)
    for g in range(50):
        assert counts[g].tolist() == np.bincount(values[g][mask[g]], minlength=5).tolist()
    assert vector.vote_counts(values, 5).sum() == values.size


@pytest.mark.parametrize("rule", ["majority", "plurality"])
@pytest.mark.parametrize("tie", ["optimistic", "random", "lowest_id", "own"])
def test_choose_values_agrees_with_voting_decide(rule: str, tie: str) -> None:
    """Every MAV ends on the value voting.decide gives it, with the same coin.

    Value ids 'a' < 'b' < ... sort in index order, so the fast engine's uniform pick
    (the k-th tied value in index order) is the DES's (the k-th in id order).
    """
    rng = np.random.default_rng(zlib.crc32(f"{rule}/{tie}".encode()))
    ids = "abcde"
    n_groups, m, width = 400, 6, 4
    values = rng.integers(0, width, size=(n_groups, m))
    mask = rng.random((n_groups, m)) < 0.9
    mask[:, 0] = True
    counts = vector.vote_counts(values, width, mask)
    coins = rng.random(n_groups)
    correct = rng.integers(0, width, size=n_groups)
    n_alive = mask.sum(axis=1)
    thr = np.full(n_groups, (m + 1) // 2) if rule == "majority" else None
    chosen, keep = vector.choose_values(counts, thr, tie, lambda rows: coins[rows], correct)
    for g in range(n_groups):
        tally = {ids[v]: int(c) for v, c in enumerate(counts[g]) if c}
        for j in np.flatnonzero(mask[g]):
            own = int(values[g, j])
            want = voting.decide(
                tally,
                ids[own],
                m,
                rule=rule,
                tie_break=tie,
                correct=ids[int(correct[g])],
                coin=float(coins[g]),
            )
            got = own if keep[g, own] else int(chosen[g])
            assert ids[got] == want, (g, tally, ids[own], n_alive[g])


def test_choose_values_draws_coins_only_for_ties() -> None:
    counts = np.array([[3, 0], [2, 2], [1, 1]])
    asked: list[list[int]] = []

    def draw(rows: np.ndarray) -> np.ndarray:
        asked.append(rows.tolist())
        return np.full(rows.size, 0.99)

    chosen, _ = vector.choose_values(counts, None, "random", draw, np.zeros(3, np.int64))
    assert asked == [[1, 2]]
    assert chosen.tolist() == [0, 1, 1]


# ------------------------------------------------------------ paper model: theory
@pytest.mark.parametrize("m", [1, 2, 3, 4, 5, 7])
def test_paper_decision_errors_and_success_match_theory(m: int) -> None:
    sc = paper(m, p=0.2, q=0.3, k=5)
    res = simulate(sc, range(3000), engine="fast")
    assert res.engine == "fast"
    recs = res.records
    rec_rate, n_rec = rate(recs, "recognition_wrong", "recognition_decisions")
    adv_rate, n_adv = rate(recs, "advice_wrong", "advice_decisions")
    assert_close_rate(rec_rate, n_rec, float(theory.majority_error(m, 0.2)))
    assert_close_rate(adv_rate, n_adv, float(theory.majority_error(m, 0.3)))
    success = np.mean([r.success_majority for r in recs])
    assert_close_rate(success, len(recs), float(theory.plan_success(5, m, 0.2, 0.3)))
    # readings: individual errors at the raw rates
    r_read, n_read = rate(recs, "recognition_readings_wrong", "recognition_readings")
    assert_close_rate(r_read, n_read, 0.2)


def test_paper_random_ties_make_even_swarms_like_odd() -> None:
    recs = simulate(paper(4, tie="random"), range(4000), engine="fast").records
    adv_rate, n = rate(recs, "advice_wrong", "advice_decisions")
    expected = float(theory.majority_error(4, 0.2, tie="random"))
    assert expected == pytest.approx(float(theory.majority_error(3, 0.2)))
    assert_close_rate(adv_rate, n, expected)


def test_paper_shared_advice_is_not_amplified() -> None:
    recs = simulate(paper(7, scope="shared"), range(3000), engine="fast").records
    adv_rate, n = rate(recs, "advice_wrong", "advice_decisions")
    assert_close_rate(adv_rate, n, 0.2)


def test_paper_accounting_of_a_clean_flight() -> None:
    """Without errors every MAV flies every leg: exact energy, time, messages."""
    sc = paper(5, p=0.0, q=0.0, k=6)
    pr = prepare(sc)
    recs = simulate(sc, range(20), engine="fast", prepared=pr).records
    w = sc.radio.vote_window_s
    for r in recs:
        assert r.success_all
        assert r.segments_correct == 6
        assert r.mavs_lost == 0
        assert r.distance_m == pytest.approx(600.0)  # 6 grid edges of 100 m
        assert r.flight_time_s == pytest.approx(600.0 / 5.0 + 12 * w)
        e = pr.power.flight_energy_j(600.0, 5.0) + pr.power.hover_power_w * 12 * w
        assert r.energy_j_per_mav == pytest.approx(e)
        assert r.energy_j_swarm == pytest.approx(5 * e)
        assert r.messages_sent == r.messages_delivered == 12 * 5 * 4
        assert r.advice_decisions == r.recognition_decisions == 6 * 5  # one per MAV
        assert r.group_decisions == 12
        assert math.isnan(r.round_accuracy)
        assert r.rounds == 0


def test_paper_own_ties_split_the_swarm() -> None:
    recs = simulate(paper(4, tie="own"), range(500), engine="fast").records
    assert sum(r.splits for r in recs) > 0
    # a split leaves some MAVs on the plan: success_any without success_all
    assert any(r.success_any and not r.success_all for r in recs)
    for r in recs:
        assert r.success_all <= r.success_majority <= r.success_any
        assert r.success_all == (r.mavs_lost == 0)


# ------------------------------------------------------------ mavsim-java model
def test_java_landmark_accuracy_matches_plurality_theory() -> None:
    sc = java(5, p=0.2, q=0.2)
    ctx = context._context(prepare(sc), sc)
    out, _ = java_fast._java_outcome(ctx, sc, range(150))
    checked = 0
    for d in range(1, out.by_degree_rounds.size):
        n = int(out.by_degree_rounds[d])
        if n < 500:
            continue
        acc = 1 - out.by_degree_wrong[d] / n
        assert_close_rate(acc, n, float(theory.plurality_accuracy(5, d, 0.2, 0.2)))
        checked += 1
    assert checked >= 2  # grids have landmarks of degree 2, 3 and 4


def test_java_records_off_landmark_rounds_and_energy() -> None:
    sc = java(3, p=0.3, q=0.3)
    res = simulate(sc, range(40), engine="fast")
    for r in res.records:
        assert r.success_all
        # every wrong round is a wrong move at a landmark
        assert r.rounds - r.rounds_correct == r.advice_wrong
        assert r.round_accuracy == pytest.approx(r.rounds_correct / r.rounds)
        per_m = 0.95 * 5.0**2 - 20.4 * 5.0 + 130.0  # legacy_quadratic at 5 m/s
        assert r.energy_wm_per_mav == pytest.approx(r.distance_m * per_m)
        assert math.isnan(r.energy_j_per_mav)
        assert r.segments == 24  # a tour of the 25 landmarks of the 10 x 10 grid
    assert np.mean([r.round_accuracy for r in res.records]) < 1.0


# ---------------------------------------------------------------- reproducibility
@pytest.mark.parametrize("make", [lambda: paper(5, tie="random"), lambda: java(4)])
def test_records_do_not_depend_on_the_batch(make) -> None:
    sc = make()
    pr = prepare(sc)
    whole = simulate(sc, range(12), engine="fast", prepared=pr).records
    part = simulate(sc, [9, 3], engine="fast", prepared=pr).records
    assert same_record(part[0], whole[9])
    assert same_record(part[1], whole[3])
    again = simulate(sc, [3], engine="fast", prepared=prepare(sc)).records
    assert same_record(again[0], whole[3])
    assert not same_record(whole[3], whole[4])


# ------------------------------------------------------------------ applicability
def test_fast_refuses_what_it_cannot_simulate() -> None:
    sc = dataclasses.replace(paper(5), radio=RadioSpec(model="disk", range_m=50.0))
    ok, why = fast.fast_applicable(sc)
    assert not ok
    assert "radio.model" in why
    with pytest.raises(EngineError, match=r"radio\.model"):
        simulate(sc, range(2), engine="fast")
    with pytest.raises(EngineError, match=r"radio\.model"):
        fast.run_fast(None, sc, [0])
    reroute = dataclasses.replace(sc, decision=DecisionSpec(on_error="reroute"))
    assert "on_error" in fast.fast_applicable(reroute)[1]
    ok, why = fast.fast_applicable(paper(5), trace=True)
    assert not ok
    assert "trace" in why
    assert fast.fast_applicable(paper(5)) == (True, "")
    assert fast.fast_applicable(java(5)) == (True, "")


def test_auto_picks_fast_when_it_applies() -> None:
    assert simulate(paper(3), range(3), engine="auto").engine == "fast"
    sc = dataclasses.replace(paper(3), radio=RadioSpec(model="ideal", loss=0.1))
    assert simulate(sc, range(2), engine="auto").engine == "des"


# ------------------------------------------------------------------ bulk seeding
@pytest.mark.parametrize("seed", [0, 1, 20210714, 2**40 + 3, 2**63 - 5, 2**70 + 11])
def test_bulk_streams_are_bit_identical_to_streams(seed: int) -> None:
    from mavsim.sim.streams import MAX_REPLICATION, STREAM_ID, Streams

    reps = [0, 1, 7, 123_456, MAX_REPLICATION]
    for seeding in bulk_streams.SEEDING_PATHS:  # both paths, whatever MAVSIM_SEEDING says
        bulk = bulk_streams._BulkStreams(seed, reps, seeding=seeding)
        assert bulk.path == seeding
        for name in STREAM_ID:
            block = bulk.uniforms(name, (3, 4))
            for i, r in enumerate(reps):
                assert np.array_equal(block[i], Streams(seed, r).get(name).random((3, 4)))
        ints = [int(g.integers(1000)) for g in bulk.each("mission")]
        assert ints == [int(Streams(seed, r).get("mission").integers(1000)) for r in reps]


# ------------------------------------------------------------------- plan sampler
@pytest.mark.parametrize(("select", "k"), [("all", 6), ("random", 4)])
def test_path_sampler_plans_equal_make_mission(select: str, k: int) -> None:
    """For the endpoints make_mission draws, the sampler builds the very same plan."""
    from mavsim.mission import make_mission
    from mavsim.sim.streams import Streams

    sc = dataclasses.replace(
        paper(5, k=k),
        terrain=TerrainSpec(kind="grid", rows=8, cols=8, spacing_m=100.0),
        landmarks=LandmarkSpec(select=select, fraction=0.6),
    )
    pr = prepare(sc)
    lg = pr.lgraph
    sampler = paper_fast._PathSampler.build(lg, k)
    index = {n: i for i, n in enumerate(lg.landmarks)}
    hops = lg.hop_distances(list(lg.landmarks))
    for r in range(60):
        mission = make_mission(pr.terrain, lg, sc.mission, Streams(sc.run.seed, r).get("mission"))
        s, t = index[mission.waypoints[0]], index[mission.waypoints[-1]]
        assert s in sampler.sources
        assert t in sampler.targets[s].tolist()
        assert sampler._path(s, t) == mission.waypoints
    rng = np.random.default_rng(3)
    for _ in range(200):
        plan = sampler.draw(rng)
        assert len(plan.waypoints) == k + 1
        assert hops[index[plan.waypoints[0]], index[plan.waypoints[-1]]] == k
    plans, (legs, n_adv, n_rec) = sampler.draw_many(rng.random((300, 2)))
    for i, plan in enumerate(plans):
        assert hops[index[plan.waypoints[0]], index[plan.waypoints[-1]]] == k
        assert np.array_equal(legs[i], plan.leg_m)
        assert np.array_equal(n_adv[i], plan.n_adv)
        assert np.array_equal(n_rec[i], plan.n_rec)
    # every source (and, from a source, every target) is drawn with equal chance
    counts = np.bincount(
        [index[p.waypoints[0]] for p in sampler.draw_many(rng.random((6000, 2)))[0]],
        minlength=len(lg.landmarks),
    )[list(sampler.sources)]
    assert stats.chisquare(counts).pvalue > 1e-4


def test_java_jumps_between_stops_change_nothing() -> None:
    """Vote-free stretches flown in one jump or stepped edge by edge: the same outcome."""
    from mavsim.sim.streams import Streams

    sc = dataclasses.replace(
        java(4, p=0.3, q=0.3, rows=12),
        landmarks=LandmarkSpec(select="random", fraction=0.2, per_replication=False),
    )
    pr = prepare(sc)
    ctx = context._context(pr, sc)
    st = java_fast._street_tables(ctx.terrain)
    reps = range(30)
    outs = []
    for jumps in (False, True):
        streams = [Streams(sc.run.seed, r) for r in reps]
        tours, masks = java_fast._java_tours(ctx, sc, st, streams)
        outs.append(
            java_fast._java_walk(
                st,
                tours,
                masks,
                java_fast._JavaSwarm(4, 0.3, 0.3, "random"),
                streams,
                pr.streets,
                fixed_landmarks=jumps,
            )
        )
    by_round, jumped = outs
    for name in (
        "rounds",
        "rounds_correct",
        "landmark_rounds",
        "landmark_wrong",
        "votes_off_hop",
        "legs_correct",
        "finished",
    ):
        assert np.array_equal(getattr(by_round, name), getattr(jumped, name)), name
    assert np.allclose(by_round.distance_m, jumped.distance_m, rtol=1e-12)
    assert jumped.steps == by_round.steps  # one vote round per step either way
