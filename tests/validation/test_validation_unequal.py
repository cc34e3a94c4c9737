"""Unequal MAVs (per-MAV lists and distributions) and the weighted rule, both engines.

With ``q = 0`` and one segment a replication succeeds iff its one recognition vote is
correct, so the success rate estimates one minus the Poisson-binomial majority error
(:func:`mavsim.theory_beyond.poisson_binomial_majority_success`) or the log-odds weighted
vote's (:func:`mavsim.theory_beyond.weighted_vote_success`); with ``q > 0`` and several
segments it estimates ``((1 - p_m)(1 - q_m))^k``. Fixed seeds; the tolerance is ``Z``
standard errors of the theoretical binomial rate, so a correct engine fails about once in
150,000 comparisons.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from conftest import assert_within_se, grid_paper_scenario, success_majority_rate
from scipy.special import betaincinv

from mavsim.analysis import theory_conditions, theory_for
from mavsim.scenario import Scenario, replace_dotted
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.sim.streams import Streams
from mavsim.theory import majority_error
from mavsim.theory_beyond import (
    poisson_binomial_majority_success,
    weighted_vote_error,
    weighted_vote_success,
)

Z = 4.5
N = {"des": 2500, "fast": 20000}
SEED = 20261215


def unequal(
    p: Any, q: Any, k: int, rule: str = "majority", tie: str = "random", m: int | None = None
) -> Scenario:
    size = m if m is not None else len(p) if isinstance(p, list) else len(q)
    sc = grid_paper_scenario(size, 0.1, 0.0, k, seed=SEED, tie=tie)
    return replace_dotted(sc, {"errors.recognition": p, "errors.advice": q, "decision.rule": rule})


def within(observed: float, expected: float, n: int, what: str) -> None:
    assert_within_se(observed, expected, n, what, Z)


def flown(record: Any) -> dict[str, Any]:
    """What a replication flew: its record without the closed-form column (NaN-safe)."""
    out = dataclasses.asdict(record)
    del out["energy_j_per_mav_theory"]  # a closed form of the scenario, not of the flight
    return {k: "nan" if isinstance(v, float) and math.isnan(v) else v for k, v in out.items()}


CASES = [
    ([0.05, 0.1, 0.2, 0.3, 0.4], "random"),
    ([0.1, 0.2, 0.3, 0.4], "random"),
    ([0.1, 0.2, 0.3, 0.4], "optimistic"),
    # log 9 = 2 log 3: the weighted vote ties with probability 0.1125 (the tie policy counts)
    ([0.1, 0.25, 0.25], "optimistic"),
    ([0.0, 0.3, 0.45], "random"),  # a certain vote: the weighted vote never errs
]


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize("rule", ["majority", "weighted"])
@pytest.mark.parametrize(("p", "tie"), CASES)
def test_one_vote_matches_the_closed_form(
    engine: str, rule: str, p: list[float], tie: str
) -> None:
    sc = unequal(p, 0.0, 1, rule, tie)
    if rule == "weighted":
        expected = float(weighted_vote_success(p, tie))
    else:
        expected = float(poisson_binomial_majority_success(p, tie))
    n = N[engine]
    within(success_majority_rate(sc, engine, n), expected, n, f"{engine} {rule} p={p} {tie}")
    # the summaries print this very closed form
    assert theory_for(sc)["recognition_decision_error"] == pytest.approx(1.0 - expected, abs=1e-12)


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize("rule", ["majority", "weighted"])
def test_plan_success_with_unequal_advice_and_recognition(engine: str, rule: str) -> None:
    p, q, k = [0.05, 0.3, 0.2, 0.35, 0.1], [0.2, 0.1, 0.3, 0.05, 0.25], 3
    sc = unequal(p, q, k, rule, "optimistic")
    expected = theory_for(sc)["mission_success"]
    assert expected is not None
    err = weighted_vote_error if rule == "weighted" else None
    if err is not None:  # the weighted plan success, from its own closed form
        ok = (1 - float(err(p, "optimistic"))) * (1 - float(err(q, "optimistic")))
        assert expected == pytest.approx(ok**k, rel=1e-12)
    n = N[engine]
    within(success_majority_rate(sc, engine, n), expected, n, f"{engine} {rule} plan")


def test_weighted_beats_majority_by_many_standard_errors() -> None:
    """Two good MAVs and three poor ones: the majority follows the poor, weighting does not."""
    p = [0.02, 0.02, 0.4, 0.4, 0.4]
    n = N["fast"]
    rates = {
        rule: success_majority_rate(unequal(p, 0.0, 1, rule), "fast", n)
        for rule in ("majority", "weighted")
    }
    se = math.sqrt(sum(r * (1 - r) for r in rates.values()) / n)
    assert rates["weighted"] - rates["majority"] > 10 * se, rates


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_a_distribution_gives_the_binomial_of_its_mean_for_one_decision(engine: str) -> None:
    """iid Beta p_i: each MAV errs with the mean marginally, so one majority vote is binomial."""
    dist = {"dist": "beta", "mean": 0.25, "sd": 0.15}
    sc = unequal(0.0, dist, 1, "majority", m=5)
    expected = 1.0 - float(majority_error(5, 0.25, "random"))
    n = N[engine]
    within(success_majority_rate(sc, engine, n), expected, n, f"{engine} beta advice")
    # over a plan the drawn vector is shared by the decisions: no closed form is printed
    assert theory_for(sc)["advice_decision_error"] is None
    assert any("errors.advice is a distribution" in r for r in theory_conditions(sc))


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_a_distribution_draws_from_its_own_stream_only(engine: str) -> None:
    """Replication r of a Beta scenario flies as the list of its drawn p_i: nothing else moved.

    The p_i are the Beta quantiles of the ``unequal`` stream's first (2, m) uniforms (row 0
    recognition, row 1 advice), recomputed here from :class:`Streams` alone.
    """
    m, mean, sd = 5, 0.2, 0.1
    dist = {"dist": "beta", "mean": mean, "sd": sd}
    sc = unequal(dist, 0.05, 3, "weighted", m=m)
    t = mean * (1 - mean) / sd**2 - 1
    prepared = prepare(sc)
    reps = range(40)
    records = [flown(r) for r in simulate(sc, reps, engine=engine, prepared=prepared).records]
    again = [flown(r) for r in simulate(sc, reps, engine=engine, prepared=prepared).records]
    assert records == again
    drawn = []
    for r in reps:
        u = Streams(SEED, r).get("unequal").random((2, m))
        p_r = betaincinv(mean * t, (1 - mean) * t, u[0]).tolist()
        drawn.append(p_r)
        listed = replace_dotted(sc, {"errors.recognition": p_r})
        (rec,) = simulate(listed, [r], engine=engine, prepared=prepared).records
        assert flown(rec) == records[r]
    # the draws are a Beta sample, not one p for all
    assert np.std(drawn) > 0.05


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_a_list_of_equal_values_keeps_the_records_of_the_number(engine: str) -> None:
    sc = grid_paper_scenario(4, 0.2, 0.1, 4, seed=SEED, tie="random")
    listed = replace_dotted(sc, {"errors.recognition": [0.2] * 4, "errors.advice": [0.1] * 4})
    prepared = prepare(sc)
    a = simulate(sc, range(200), engine=engine, prepared=prepared).records
    b = simulate(listed, range(200), engine=engine, prepared=prepared).records
    assert a == b


@pytest.mark.parametrize("rule", ["majority", "weighted"])
def test_fast_agrees_with_the_des_under_neighbour_alternatives(rule: str) -> None:
    """No closed form holds for several wrong options: the two engines are compared."""
    base = grid_paper_scenario(5, 0.1, 0.0, 3, seed=SEED, tie="random", alternatives="neighbours")
    sc = replace_dotted(
        base,
        {
            "errors.recognition": [0.05, 0.3, 0.3, 0.45, 0.2],
            "errors.advice": [0.1, 0.3, 0.35, 0.05, 0.2],
            "decision.rule": rule,
        },
    )
    assert theory_for(sc)["mission_success"] is None
    des, fast = (success_majority_rate(sc, e, N[e]) for e in ("des", "fast"))
    pooled = (des * N["des"] + fast * N["fast"]) / (N["des"] + N["fast"])
    se = math.sqrt(pooled * (1 - pooled) * (1 / N["des"] + 1 / N["fast"]))
    assert abs(des - fast) <= Z * se, (des, fast)


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_each_mav_keeps_its_own_probability_after_a_split(engine: str) -> None:
    """MAV 0 always errs, MAV 1 never: they split at once (``own`` ties) and MAV 1, now
    alone and first of its group, still never errs, at every decision of the plan."""
    sc = grid_paper_scenario(2, 0.1, 0.1, 4, seed=SEED, tie="own")
    sc = replace_dotted(sc, {"errors.recognition": [1.0, 0.0], "errors.advice": [1.0, 0.0]})
    records = simulate(sc, range(30), engine=engine).records
    for r in records:
        assert r.splits >= 1
        assert r.mavs_lost == 1  # MAV 0, at its first wrong decision
        assert r.success_majority  # MAV 1 flew all four segments right
        assert r.advice_wrong == 1
        assert r.recognition_wrong == 0
