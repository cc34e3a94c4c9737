"""Analysis: Wilson intervals, means, the run summary and when theory applies."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from mavsim.analysis import (
    METRICS,
    Z95,
    RateSums,
    mean_ci,
    rate_interval,
    summarize,
    summary_row,
    theory_conditions,
    theory_for,
    theory_outside,
    wilson_interval,
)
from mavsim.records import ReplicationRecord, records_table
from mavsim.scenario import replace_dotted, scenario_from_dict

SUMMARY_KEYS = [
    "scenario", "model", "replications", "swarm_size", "recognition_error", "advice_error",
    "mission_success", "recognition_decision_error", "advice_decision_error", "segment_error",
    "round_accuracy", "energy_j_per_mav", "energy_j_swarm", "energy_radio_j_per_mav",
    "energy_wm_per_mav", "distance_m",
    "flight_time_s", "messages", "decisions", "rounds", "splits", "mavs_lost", "mavs_lost_by",
]  # fmt: skip


def p_major(m: int, p: float) -> float:
    """p_m of the paper, optimistic ties: 1 - sum_{i >= ceil(m/2)} C(m,i) (1-p)^i p^(m-i)."""
    return 1.0 - sum(
        math.comb(m, i) * (1 - p) ** i * p ** (m - i) for i in range(math.ceil(m / 2), m + 1)
    )


# -- Wilson ---------------------------------------------------------------------------------


def test_wilson_known_values():
    lo, hi = wilson_interval(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    # k = 0: lo = 0 and hi = z^2 / (n + z^2).
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0
    assert hi == pytest.approx(Z95**2 / (10 + Z95**2), rel=1e-12)
    assert wilson_interval(10, 10) == pytest.approx((1 - hi, 1.0))
    # A textbook case (Newcombe 1998, 81/263): 0.2553-0.3662.
    lo, hi = wilson_interval(81, 263)
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)


def test_wilson_symmetry_and_width():
    for k in range(0, 21):
        lo, hi = wilson_interval(k, 20)
        _lo2, hi2 = wilson_interval(20 - k, 20)
        assert lo == pytest.approx(1 - hi2, abs=1e-12)
        assert 0 <= lo <= k / 20 <= hi <= 1
    assert (
        np.diff([np.subtract(*wilson_interval(50 * n, 100 * n)[::-1]) for n in (1, 4, 16)]).max()
        < 0
    )
    lo99, hi99 = wilson_interval(5, 10, z=2.575829)
    assert lo99 < 0.2366
    assert hi99 > 0.7634


def test_wilson_coverage_is_near_nominal():
    # Exact coverage for p = 0.3, n = 60: sum of Binomial pmf over k whose interval covers p.
    n, p = 60, 0.3
    cover = sum(
        stats.binom.pmf(k, n, p) for k in range(n + 1)
        if wilson_interval(k, n)[0] <= p <= wilson_interval(k, n)[1]
    )  # fmt: skip
    assert 0.93 < cover < 0.97


@given(st.integers(0, 10_000), st.integers(0, 10_000))
def test_wilson_contains_the_estimate(a, b):
    k, n = min(a, b), max(a, b)
    lo, hi = wilson_interval(k, n)
    if n == 0:
        assert math.isnan(lo)
        assert math.isnan(hi)
    else:
        assert 0.0 <= lo <= k / n <= hi <= 1.0
        # Wider for a larger z, narrower for more data at the same proportion.
        lo2, hi2 = wilson_interval(k, n, z=3.0)
        assert lo2 <= lo
        assert hi2 >= hi
        lo4, hi4 = wilson_interval(4 * k, 4 * n)
        assert hi4 - lo4 < hi - lo


@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=50))
def test_mean_ci_brackets_the_mean(xs):
    mean, lo, hi = mean_ci(xs)
    assert mean == pytest.approx(np.mean(xs), abs=1e-6)
    assert lo <= mean + 1e-9
    assert hi >= mean - 1e-9
    assert hi - lo == pytest.approx(2 * Z95 * np.std(xs, ddof=1) / math.sqrt(len(xs)), abs=1e-6)


def test_wilson_edge_cases():
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(3, 2)
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(-1, 2)


# -- mean_ci --------------------------------------------------------------------------------


def test_mean_ci():
    mean, lo, hi = mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0
    assert hi - mean == pytest.approx(Z95 * 1.0 / math.sqrt(3))
    assert mean - lo == pytest.approx(hi - mean)
    m1 = mean_ci([4.0])
    assert m1[0] == 4.0
    assert math.isnan(m1[1])
    assert math.isnan(m1[2])
    assert all(math.isnan(x) for x in mean_ci([]))
    assert all(math.isnan(x) for x in mean_ci([math.nan, math.nan]))
    # NaNs are left out.
    assert mean_ci(np.array([1.0, math.nan, 3.0]))[0] == 2.0
    assert mean_ci([5.0, 5.0, 5.0]) == (5.0, 5.0, 5.0)


# -- summarize ------------------------------------------------------------------------------


def rec(i: int, **over: object) -> ReplicationRecord:
    base = ReplicationRecord(
        replication=i, seed=1, swarm_size=5, segments=5, segments_correct=5,
        success_all=True, success_any=True, success_majority=True, recognition_decisions=5,
        recognition_wrong=0, advice_decisions=5, advice_wrong=0, group_decisions=10,
        advice_group_decisions=5, recognition_group_decisions=5, segment_pairs=25,
        segment_pairs_wrong=0, segment_groups=5, recognition_readings=25,
        recognition_readings_wrong=0, advice_readings=25, advice_readings_wrong=0, rounds=0,
        rounds_correct=0, round_accuracy=math.nan, round_accuracy_theory=math.nan,
        energy_j_per_mav=1000.0, energy_j_per_mav_theory=math.nan, energy_j_swarm=5000.0,
        energy_wm_per_mav=math.nan,
        distance_m=500.0, flight_time_s=100.0, messages_sent=200,
        messages_delivered=200, messages_lost=0, splits=0, mavs_lost=0, mavs_failed=0,
        mavs_battery_out=0, mavs_lost_wrong=0, mavs_lost_retries=0, mavs_lost_legs=0,
        mavs_lost_separated=0, events=400, engine="des",
    )  # fmt: skip
    return dataclasses.replace(base, **over)  # type: ignore[arg-type]


def hand_made() -> list[ReplicationRecord]:
    """Four replications of a 5-segment plan; the third fails at segment 3."""
    return [
        rec(0, recognition_wrong=0, energy_j_per_mav=1000.0),
        rec(1, recognition_wrong=1, advice_wrong=1, energy_j_per_mav=1100.0, splits=1),
        rec(2, segments_correct=2, success_majority=False, recognition_decisions=3,
            advice_decisions=3, group_decisions=6, recognition_wrong=1, energy_j_per_mav=900.0,
            advice_group_decisions=3, recognition_group_decisions=3, segment_pairs=15,
            segment_pairs_wrong=5, segment_groups=3, mavs_lost=5, mavs_lost_wrong=5,
            messages_lost=7, messages_delivered=193),
        rec(3, recognition_wrong=2, energy_j_per_mav=1200.0),
    ]  # fmt: skip


SCEN = scenario_from_dict({"name": "unit", "swarm": {"size": 5}, "errors": {
    "recognition": 0.2, "advice": 0.1}})  # fmt: skip


def test_summary_keys_and_counts():
    s = summarize(hand_made(), SCEN)
    assert list(s) == SUMMARY_KEYS
    assert (s["scenario"], s["model"], s["replications"], s["swarm_size"]) == (
        "unit",
        "paper",
        4,
        5,
    )
    assert (s["recognition_error"], s["advice_error"]) == (0.2, 0.1)
    assert s["mission_success"]["rate"] == 0.75
    assert s["mission_success"]["ci95"] == pytest.approx(list(rate_interval(3, 4)))
    # recognition: 0 + 1 + 1 + 2 wrong of 5 + 5 + 3 + 5 decisions
    assert s["recognition_decision_error"]["rate"] == pytest.approx(4 / 18)
    clustered = RateSums.of([0, 1, 1, 2], [5, 5, 3, 5], [5, 5, 3, 5]).interval()
    assert s["recognition_decision_error"]["ci95"] == pytest.approx(list(clustered))
    assert s["advice_decision_error"]["rate"] == pytest.approx(1 / 18)
    # (MAV, segment) pairs started: 25 + 25 + 15 + 25, the 5 of one segment flown wrong
    assert s["segment_error"]["rate"] == pytest.approx(5 / 90)
    seg = RateSums.of([0, 0, 5, 0], [25, 25, 15, 25], [5, 5, 3, 5]).interval()
    assert s["segment_error"]["ci95"] == pytest.approx(list(seg))
    _mean, lo, hi = mean_ci([1000.0, 1100.0, 900.0, 1200.0])
    assert s["energy_j_per_mav"] == {
        "mean": pytest.approx(1050.0), "ci95": [lo, hi], "theory": None}  # fmt: skip
    assert s["energy_j_swarm"] == {"mean": 5000.0, "ci95": [5000.0, 5000.0], "theory": None}
    assert s["round_accuracy"] == {"mean": None, "ci95": [None, None], "theory": None}
    assert s["energy_wm_per_mav"]["mean"] is None
    assert s["messages"] == {"sent": 800, "delivered": 793, "lost": 7}
    assert s["decisions"] == 36
    assert s["rounds"] is None
    assert (s["splits"], s["mavs_lost"]) == (1, 5)
    lost_by = {"wrong": 5, "retries": 0, "legs": 0, "separated": 0, "battery": 0, "failure": 0}
    assert s["mavs_lost_by"] == lost_by


def test_summary_theory_values():
    s = summarize(hand_made(), SCEN)
    pm, qm = p_major(5, 0.2), p_major(5, 0.1)
    assert s["recognition_decision_error"]["theory"] == pytest.approx(pm, rel=1e-12)
    assert s["advice_decision_error"]["theory"] == pytest.approx(qm, rel=1e-12)
    assert s["segment_error"]["theory"] == pytest.approx(1 - (1 - pm) * (1 - qm), rel=1e-12)
    assert s["mission_success"]["theory"] == pytest.approx(((1 - pm) * (1 - qm)) ** 5, rel=1e-12)


def test_mission_theory_follows_each_replications_segments():
    recs = [rec(0, segments=2, segments_correct=2), rec(1, segments=4, segments_correct=4)]
    pm, qm = p_major(5, 0.2), p_major(5, 0.1)
    expected = (((1 - pm) * (1 - qm)) ** 2 + ((1 - pm) * (1 - qm)) ** 4) / 2
    assert summarize(recs, SCEN)["mission_success"]["theory"] == pytest.approx(expected)


def test_summary_accepts_tables_and_dataframes():
    recs = hand_made()
    direct = summarize(recs, SCEN)
    assert summarize(records_table(recs), SCEN) == direct
    assert summarize(records_table(recs).to_pandas(), SCEN) == direct


def test_summary_of_no_records():
    s = summarize([], SCEN)
    assert s["replications"] == 0
    assert s["mission_success"]["rate"] is None
    assert s["mission_success"]["ci95"] == [None, None]
    assert s["decisions"] == 0


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("radio.model", "disk"),
        ("radio.loss", 0.1),
        ("faults.failure_rate_per_s", 0.001),
        ("swarm.battery_j", 1e5),
        ("errors.alternatives", "neighbours"),
        ("decision.rule", "plurality"),
        ("decision.on_error", "backtrack"),
        ("decision.tie_break", "lowest_id"),
        ("faults.blackouts", [{"start_s": 1.0, "end_s": 2.0}]),
    ],
)
def test_theory_does_not_apply(key, value):
    sc = replace_dotted(SCEN, {key: value})
    assert theory_conditions(sc)
    assert all(v is None for v in theory_for(sc).values())
    s = summarize(hand_made(), sc)
    for m in ("mission_success", "recognition_decision_error", "advice_decision_error",
              "segment_error"):  # fmt: skip
        assert s[m]["theory"] is None
        assert s[m]["rate"] is not None


def test_theory_applies_to_the_default_paper_scenario():
    assert theory_conditions(SCEN) == []
    t = theory_for(SCEN)
    assert set(t) == set(METRICS)
    assert t["mission_success"] == pytest.approx(
        ((1 - p_major(5, 0.2)) * (1 - p_major(5, 0.1))) ** 5
    )
    assert t["energy_j_per_mav"] is None
    assert t["round_accuracy"] is None
    assert theory_for(SCEN, segments=2)["mission_success"] == pytest.approx(
        ((1 - p_major(5, 0.2)) * (1 - p_major(5, 0.1))) ** 2
    )


def test_random_tie_makes_even_swarms_like_odd_ones():
    sc = replace_dotted(SCEN, {"decision.tie_break": "random", "swarm.size": 4})
    t = theory_for(sc)
    assert t["recognition_decision_error"] == pytest.approx(p_major(3, 0.2), rel=1e-12)
    opt = theory_for(replace_dotted(SCEN, {"swarm.size": 4}))
    assert opt["recognition_decision_error"] == pytest.approx(p_major(4, 0.2), rel=1e-12)
    assert opt["recognition_decision_error"] < t["recognition_decision_error"]


def test_shared_advice_keeps_q():
    sc = replace_dotted(SCEN, {"errors.advice_scope": "shared"})
    t = theory_for(sc)
    assert t["advice_decision_error"] == 0.1
    assert t["recognition_decision_error"] == pytest.approx(p_major(5, 0.2))
    assert t["mission_success"] == pytest.approx(((1 - p_major(5, 0.2)) * 0.9) ** 5)
    assert summarize(hand_made(), sc)["advice_decision_error"]["theory"] == 0.1


def test_java_model_summary():
    sc = scenario_from_dict({"name": "j", "model": "mavsim-java"})
    recs = [rec(i, rounds=100, rounds_correct=90 + i, round_accuracy=(90 + i) / 100,
                group_decisions=5) for i in range(3)]  # fmt: skip
    s = summarize(recs, sc)
    assert s["model"] == "mavsim-java"
    assert s["rounds"] == 300
    # One move vote per landmark round: the swarm's decisions.
    assert s["decisions"] == 15
    assert s["round_accuracy"]["mean"] == pytest.approx(0.91)
    _mean, lo, hi = mean_ci([0.90, 0.91, 0.92])
    assert s["round_accuracy"]["ci95"] == pytest.approx([lo, hi])
    assert s["mission_success"]["theory"] is None
    assert "model is mavsim-java, not paper" in theory_conditions(sc)


def test_summary_row_flattens_for_sweeps():
    s = summarize(hand_made(), SCEN)
    row = summary_row(s)
    assert set(row) == {
        f"{m}{suffix}" for m in METRICS for suffix in ("", "_lo", "_hi", "_theory")
    } | {"theory_in_ci"}
    assert row["mission_success"] == 0.75
    assert row["mission_success_lo"] == s["mission_success"]["ci95"][0]
    assert row["energy_j_per_mav"] == pytest.approx(1050.0)
    assert math.isnan(row["energy_j_per_mav_theory"])
    assert math.isnan(row["round_accuracy"])


def test_rate_sums_of_independent_trials_is_wilson():
    rng = np.random.default_rng(7)
    n = np.full(400, 10)
    k = rng.binomial(n, 0.2)
    sums = RateSums.of(k, n)
    assert sums.rate == pytest.approx(k.sum() / n.sum())
    # independent trials: the effective count is the raw count up to sampling noise
    assert sums.effective_trials() == pytest.approx(n.sum(), rel=0.15)
    assert (RateSums.of(k[:150], n[:150]) + RateSums.of(k[150:], n[150:])) == sums


def test_rate_sums_of_identical_decisions_counts_replications():
    """m MAVs deciding alike carry the information of one decision, not m."""
    rng = np.random.default_rng(8)
    m, reps = 7, 500
    wrong = rng.binomial(4, 0.1, size=reps)  # 4 group decisions per replication
    sums = RateSums.of(m * wrong, np.full(reps, 4 * m))
    assert sums.effective_trials() == pytest.approx(4 * reps, rel=0.15)
    lo, hi = sums.interval()
    lo_g, hi_g = wilson_interval(int(wrong.sum()), 4 * reps)
    assert hi - lo == pytest.approx(hi_g - lo_g, rel=0.1)


def test_rate_sums_interval_covers_at_95_percent():
    """Coverage over 2000 clustered data sets: 0.95 within 4 standard errors (0.0049)."""
    rng = np.random.default_rng(9)
    m, reps, p = 5, 60, 0.15
    hits = 0
    trials = 2000
    for _ in range(trials):
        groups = rng.binomial(3, p, size=reps)
        lone = rng.binomial(2 * m, p, size=reps)  # half the decisions taken alone
        sums = RateSums.of(m * groups + lone, np.full(reps, 5 * m))
        lo, hi = sums.interval()
        hits += lo <= p <= hi
    se = math.sqrt(0.95 * 0.05 / trials)
    assert abs(hits / trials - 0.95) < 4 * se


# -- honest intervals at (near) zero counts, on clustered data like the engine's ---------


def clustered_datasets(
    rng: np.random.Generator, rate: float, sets: int, reps: int = 200
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Data sets of `reps` replications shaped like the engine's records.

    A replication takes 5 to 10 swarm decisions; the deciding group is the whole swarm
    of 9 MAVs (80%) or, after a split, 4 or 5 of them. A group decision is wrong with
    probability `rate` and then all its MAVs are wrong, so the pooled MAV rate is `rate`
    and the MAV decisions of a group are one trial. Returns (wrong MAV decisions, MAV
    decisions, group decisions) per replication for every set.
    """
    out = []
    for _ in range(sets):
        g = rng.integers(5, 11, size=reps)
        total = int(g.sum())
        sizes = np.where(rng.random(total) < 0.8, 9, rng.integers(4, 6, size=total))
        wrong = rng.random(total) < rate
        rep_of = np.repeat(np.arange(reps), g)
        k = np.bincount(rep_of, weights=sizes * wrong, minlength=reps)
        n = np.bincount(rep_of, weights=sizes, minlength=reps)
        out.append((k, n, g))
    return out


@pytest.mark.parametrize("rate", [0.0, 0.0001, 0.0004, 0.0007, 0.00095])
def test_clustered_interval_coverage_at_tiny_rates(rate: float) -> None:
    """Coverage >= 0.93 at nominal 0.95 for 0 <= r < 0.001 (docs/metrics.md "Intervals").

    2000 data sets of ~1500 swarm decisions (~13,500 MAV decisions): at these rates most
    sets have 0 to 2 events. The check is one-sided at two standard errors of the
    simulated coverage, so it holds for the true coverage with ~97.7% confidence.
    """
    rng = np.random.default_rng(13)
    sets = clustered_datasets(rng, rate, 2000)
    hits = 0
    for k, n, g in sets:
        lo, hi = RateSums.of(k, n, g).interval()
        hits += lo <= rate <= hi
    cover = hits / len(sets)
    se = math.sqrt(max(cover * (1 - cover), 0.95 * 0.05) / len(sets))
    assert cover - 2 * se >= 0.93


def test_zero_events_bound_is_the_group_decisions_bound() -> None:
    """The issue's sweep: 13,500 MAV decisions by ~1,500 swarm decisions, none wrong.

    The bound is Wilson's at 0 of the 1,500 independent trials (about 0.0026), not of the
    13,500 MAV decisions (0.000284); and it covers every rate that 0 events cannot rule
    out at the 5% level, 1 - 0.05^(1/G).
    """
    reps = 200
    groups = np.full(reps, 7.5)
    sums = RateSums.of(np.zeros(reps), 9 * groups, groups)
    assert sums.effective_trials() == 1500
    lo, hi = sums.interval()
    assert lo == 0.0
    assert hi == pytest.approx(wilson_interval(0, 1500)[1], rel=1e-12)
    assert 0.0025 < hi < 0.0027
    assert hi >= 1 - 0.05 ** (1 / 1500)
    # all events: the mirror image
    full = RateSums.of(9 * groups, 9 * groups, groups)
    assert full.interval() == pytest.approx((1 - hi, 1.0), rel=1e-12)


def test_one_event_interval_reaches_down_to_the_exact_bound() -> None:
    """Wilson's lower bound at 1 event of n is ~0.18 / n; the exact one 0.0253 / n."""
    n = 1500
    lo, hi = rate_interval(1, n)
    assert lo == pytest.approx(stats.beta.ppf(0.025, 1, n), rel=1e-9)
    assert lo < wilson_interval(1, n)[0] / 5
    assert hi == wilson_interval(1, n)[1]
    # beyond 3 events Wilson's own bounds stand
    assert rate_interval(4, n) == wilson_interval(4, n)
    assert rate_interval(n - 2, n)[1] == pytest.approx(stats.beta.ppf(0.975, n - 1, 2))


def test_theory_in_ci_flags_a_closed_form_outside_its_interval():
    s = summarize(hand_made(), SCEN)
    # hand_made: success 3 of 4 [0.30, 0.95]; theory ((1 - p_5)(1 - q_5))^5 = 0.91 inside
    assert "mission_success" not in theory_outside(s)
    inside = {m for m in METRICS if s[m]["theory"] is not None} - set(theory_outside(s))
    assert "mission_success" in inside
    moved = dict(s)
    moved["mission_success"] = {**s["mission_success"], "theory": 0.01}
    assert "mission_success" in theory_outside(moved)
    assert summary_row(moved)["theory_in_ci"] == 0.0
    # no closed form at all: nothing to check
    no_theory = summarize(hand_made(), replace_dotted(SCEN, {"decision.on_error": "reroute"}))
    assert theory_outside(no_theory) == []
    assert math.isnan(summary_row(no_theory)["theory_in_ci"])
