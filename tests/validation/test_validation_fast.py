"""Statistical equivalence of the fast engine with the DES (docs/model.md 6), and both with theory.

For each configuration the DES runs a few hundred replications and the fast engine a few
thousand, on disjoint replication indices (independent samples), at fixed seeds. Per
replication metrics must pass two-sample tests at level ALPHA: Fisher's exact test on
success counts and on pooled decision errors, the Kolmogorov-Smirnov and Mann-Whitney
tests on energy, distance, flight time and round accuracy. Where a closed form applies
(mavsim.theory), both engines must also lie within 4 standard errors of it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest
from conftest import SHARED_DATA, effective_counts, grid_paper_scenario, needs_shared
from scipy import stats

from mavsim import theory
from mavsim.analysis import RateSums
from mavsim.scenario import (
    DecisionSpec,
    EnergySpec,
    ErrorsSpec,
    LandmarkSpec,
    MissionSpec,
    RunSpec,
    Scenario,
    SwarmSpec,
    TerrainSpec,
)
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare

ALPHA = 1e-3
Z = 4.0
FAST_OFFSET = 100_000  # fast replications use indices disjoint from the DES's


def paper(m: int, p: float, q: float, k: int, **kw: Any) -> Scenario:
    return grid_paper_scenario(m, p, q, k, seed=20210714, **kw)


def java(m: int, p: float, terrain: TerrainSpec, landmarks: LandmarkSpec) -> Scenario:
    return Scenario(
        model="mavsim-java",
        terrain=terrain,
        landmarks=landmarks,
        mission=MissionSpec(kind="tour", segments=None, flight="streets"),
        swarm=SwarmSpec(size=m, speed_mps=5.0),
        errors=ErrorsSpec(recognition=p, advice=p, alternatives="neighbours"),
        decision=DecisionSpec(rule="plurality", tie_break="random", on_error="reroute"),
        energy=EnergySpec(model="legacy_quadratic"),
        run=RunSpec(seed=4731),
    )


GRID10 = TerrainSpec(kind="grid", rows=10, cols=10, spacing_m=100.0)
RANDOM_QUARTER = LandmarkSpec(select="random", fraction=0.25, per_replication=True)


def run_both(sc: Scenario, n_des: int, n_fast: int) -> tuple[list, list]:
    pr = prepare(sc)
    des = simulate(sc, range(n_des), engine="des", prepared=pr)
    fast = simulate(sc, range(FAST_OFFSET, FAST_OFFSET + n_fast), engine="fast", prepared=pr)
    assert des.engine == "des"
    assert fast.engine == "fast"
    return des.records, fast.records


def col(records: Sequence, name: str) -> np.ndarray:
    return np.array([getattr(r, name) for r in records], dtype=float)


def same_proportion(a_hits: int, a_n: int, b_hits: int, b_n: int, what: str) -> None:
    table = [[a_hits, a_n - a_hits], [b_hits, b_n - b_hits]]
    p = stats.fisher_exact(table).pvalue
    assert p > ALPHA, f"{what}: des {a_hits}/{a_n} vs fast {b_hits}/{b_n}, Fisher p={p:.2g}"


def snap(b: np.ndarray, a: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """`b` with each value replaced by an equal-within-`rel` value of `a`.

    The engines sum the same energies in different orders, so equal values may differ in
    the last bits, which rank-based tests would read as different values.
    """
    ref = np.unique(a)
    i = np.clip(np.searchsorted(ref, b), 1, max(ref.size - 1, 1))
    out = b.copy()
    for j in (i - 1, np.minimum(i, ref.size - 1)):
        near = np.abs(ref[j] - b) <= rel * np.maximum(np.abs(b), 1.0)
        out = np.where(near, ref[j], out)
    return out


def same_distribution(a: np.ndarray, b: np.ndarray, what: str) -> None:
    b = snap(b, a)
    if np.all(a == a[0]) and np.all(b == b[0]):
        assert a[0] == pytest.approx(b[0]), what
        return
    ks = stats.ks_2samp(a, b).pvalue
    mw = stats.mannwhitneyu(a, b).pvalue
    msg = f"{what}: des mean {a.mean():.6g} vs fast {b.mean():.6g}, KS p={ks:.2g}, MW p={mw:.2g}"
    assert ks > ALPHA, msg
    assert mw > ALPHA, msg


def same_clustered_rate(des: list, fast: list, wrong: str, total: str) -> None:
    """Two-sided z test of two pooled decision-error rates.

    The MAVs of a group decide alike, so the variance of each rate is taken with the
    replications as clusters (:class:`mavsim.analysis.RateSums`), not as if every MAV's
    decision were an independent trial.
    """
    a = RateSums.of(col(des, wrong), col(des, total))
    b = RateSums.of(col(fast, wrong), col(fast, total))
    if not (a.n and b.n):
        return
    var = sum(s.rate * (1 - s.rate) / s.effective_trials() for s in (a, b) if 0 < s.rate < 1)
    if var == 0:
        assert a.rate == b.rate, f"{wrong}: des {a.rate} vs fast {b.rate}"
        return
    p = 2 * stats.norm.sf(abs(a.rate - b.rate) / math.sqrt(var))
    assert p > ALPHA, f"{wrong}: des {a.rate:.5f} vs fast {b.rate:.5f}, clustered z p={p:.2g}"


def near_theory(hits: int, n: int, expected: float, what: str) -> None:
    se = math.sqrt(max(expected * (1 - expected), 1e-12) / n)
    assert abs(hits / n - expected) <= Z * se, f"{what}: {hits / n:.5f} vs theory {expected:.5f}"


def pooled(records: Sequence, wrong: str, total: str) -> tuple[int, int]:
    return int(col(records, wrong).sum()), int(col(records, total).sum())


def check_common(des: list, fast: list, metrics: Sequence[str]) -> None:
    for name in ("success_all", "success_any", "success_majority"):
        same_proportion(
            int(col(des, name).sum()), len(des), int(col(fast, name).sum()), len(fast), name
        )
    for wrong, total in (
        ("advice_wrong", "advice_decisions"),
        ("recognition_wrong", "recognition_decisions"),
    ):
        same_clustered_rate(des, fast, wrong, total)
    dw, dn = pooled(des, "advice_readings_wrong", "advice_readings")
    fw, fn = pooled(fast, "advice_readings_wrong", "advice_readings")
    if dn and fn:  # readings are independent draws, MAV by MAV
        same_proportion(dw, dn, fw, fn, "advice_readings_wrong")
    for name in metrics:
        same_distribution(col(des, name), col(fast, name), name)
    for r in fast:  # the ideal radio delivers every message
        assert r.messages_lost == 0
        assert r.messages_sent == r.messages_delivered


PAPER_METRICS = (
    "energy_j_per_mav",
    "distance_m",
    "flight_time_s",
    "messages_sent",
    "segments_correct",
    "mavs_lost",
)


# --------------------------------------------------------------------- paper model
def test_paper_validation_configuration() -> None:
    """m = 11, p = q = 0.2, k = 10 (the benchmark's configuration)."""
    m, p, q, k = 11, 0.2, 0.2, 10
    des, fast = run_both(paper(m, p, q, k), 300, 3000)
    check_common(des, fast, PAPER_METRICS)
    for recs in (des, fast):
        near_theory(
            int(col(recs, "success_majority").sum()),
            len(recs),
            float(theory.plan_success(k, m, p, q)),
            "mission success",
        )
        near_theory(
            *effective_counts(recs, "recognition_wrong", "recognition_decisions"),
            float(theory.majority_error(m, p)),
            "recognition decision error",
        )
        near_theory(
            *effective_counts(recs, "advice_wrong", "advice_decisions"),
            float(theory.majority_error(m, q)),
            "advice decision error",
        )


def test_paper_random_ties_even_swarm() -> None:
    m, p, q, k = 4, 0.25, 0.15, 6
    des, fast = run_both(paper(m, p, q, k, tie="random"), 300, 3000)
    check_common(des, fast, PAPER_METRICS)
    for recs in (des, fast):
        near_theory(
            int(col(recs, "success_majority").sum()),
            len(recs),
            float(theory.plan_success(k, m, p, q, tie="random")),
            "mission success",
        )


def test_paper_own_ties_split_alike() -> None:
    des, fast = run_both(paper(4, 0.3, 0.3, 6, tie="own"), 300, 3000)
    check_common(des, fast, (*PAPER_METRICS, "splits"))
    assert col(des, "splits").sum() > 0
    assert col(fast, "splits").sum() > 0


def test_paper_neighbour_alternatives_plurality() -> None:
    sc = paper(6, 0.3, 0.3, 8, alternatives="neighbours", rule="plurality", tie="random")
    des, fast = run_both(sc, 300, 3000)
    check_common(des, fast, PAPER_METRICS)


def test_paper_shared_advice() -> None:
    m, p, q, k = 5, 0.1, 0.2, 5
    des, fast = run_both(paper(m, p, q, k, scope="shared"), 300, 3000)
    check_common(des, fast, PAPER_METRICS)
    for recs in (des, fast):
        near_theory(
            *effective_counts(recs, "advice_wrong", "advice_decisions"), q, "shared advice"
        )


def test_paper_lowest_id_ties_neighbours() -> None:
    sc = paper(4, 0.3, 0.3, 6, alternatives="neighbours", tie="lowest_id")
    des, fast = run_both(sc, 300, 3000)
    check_common(des, fast, PAPER_METRICS)


def test_paper_alive_quorum_after_splits() -> None:
    """quorum: alive lets a split-off group keep voting by its own size."""
    sc = paper(6, 0.3, 0.3, 8, alternatives="neighbours", tie="own")
    sc = dataclasses.replace(sc, decision=dataclasses.replace(sc.decision, quorum="alive"))
    des, fast = run_both(sc, 300, 3000)
    check_common(des, fast, (*PAPER_METRICS, "splits"))


def test_paper_streets_flight_plurality_binary() -> None:
    sc = paper(5, 0.2, 0.3, 6, rule="plurality")
    sc = dataclasses.replace(sc, mission=dataclasses.replace(sc.mission, flight="streets"))
    des, fast = run_both(sc, 300, 3000)
    check_common(des, fast, PAPER_METRICS)


# --------------------------------------------------------------- mavsim-java model
JAVA_METRICS = (
    "round_accuracy",
    "round_accuracy_theory",
    "rounds",
    "energy_wm_per_mav",
    "distance_m",
    "flight_time_s",
    "segments_correct",
    "messages_sent",
)


def test_java_grid10() -> None:
    des, fast = run_both(java(5, 0.2, GRID10, RANDOM_QUARTER), 200, 2000)
    check_common(des, fast, JAVA_METRICS)
    for recs in (des, fast):
        for r in recs:  # off-landmark rounds are always correct
            assert r.rounds - r.rounds_correct == r.advice_wrong


def test_java_grid10_battery_runs_out() -> None:
    """A battery for about half a tour: both engines stop every MAV at the same distance."""
    sc = java(3, 0.2, GRID10, RANDOM_QUARTER)
    sc = dataclasses.replace(sc, swarm=dataclasses.replace(sc.swarm, battery_j=4.0e5))
    des, fast = run_both(sc, 150, 1500)
    check_common(des, fast, ("rounds", "round_accuracy", "segments_correct"))
    per_m = 0.95 * 5.0**2 - 20.4 * 5.0 + 130.0
    for recs in (des, fast):
        out = [r for r in recs if r.mavs_battery_out]
        assert len(out) > len(recs) // 2
        for r in out:
            assert not r.success_any
            assert r.distance_m == pytest.approx(4.0e5 / per_m)
            assert r.energy_wm_per_mav == pytest.approx(4.0e5)


@pytest.mark.slow
def test_java_grid10_single_mav_high_error() -> None:
    des, fast = run_both(java(1, 0.3, GRID10, RANDOM_QUARTER), 400, 4000)
    check_common(des, fast, JAVA_METRICS)


@pytest.mark.slow
@needs_shared
def test_java_carleton_tour() -> None:
    """The full carleton tour (335 landmarks), m = 5, p = q = 0.2, on the legacy map."""
    terrain = TerrainSpec(kind="legacy", file=str(SHARED_DATA / "mavsim-java" / "carleton"))
    sc = java(5, 0.2, terrain, LandmarkSpec(select="file"))
    des, fast = run_both(sc, 30, 300)
    check_common(des, fast, JAVA_METRICS)


@pytest.mark.slow
def test_paper_validation_configuration_large() -> None:
    m, p, q, k = 7, 0.2, 0.2, 10
    sc = dataclasses.replace(paper(m, p, q, k), run=RunSpec(seed=99))
    des, fast = run_both(sc, 2000, 20000)
    check_common(des, fast, PAPER_METRICS)
