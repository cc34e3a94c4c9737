"""``decision.rule: weighted``: log-odds votes, scalar and vectorised, against the majority.

The rule (:class:`mavsim.sim.rules.Weighted`) weighs each vote by its MAV's
``log((1 - p_i)/p_i)``; a ``p_i = 0`` vote is certain and a ``p_i >= 1/2`` vote weighs 0.
With equal error probabilities it decides as the majority, so the two rules fly the same
records; with unequal ones its closed form is never worse than the majority's with fair
ties (docs/theory.md).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import grid_paper_scenario

from mavsim.scenario import replace_dotted
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.sim.rules import (
    engine_problems,
    get_rule,
    model_problems,
    vote_weight,
    vote_weights,
)
from mavsim.sim.voting import decide
from mavsim.theory_beyond import poisson_binomial_majority_error, weighted_vote_error

WEIGHTED = get_rule("weighted")


def test_vote_weight_is_the_log_odds_with_certain_and_worthless_votes() -> None:
    assert vote_weight(0.1) == (0, pytest.approx(math.log(9.0)))
    assert vote_weight(0.0) == (1, 0.0)  # never wrong: outweighs every finite vote
    assert vote_weight(0.5) == (0, 0.0)
    assert vote_weight(0.9) == (0, 0.0)  # worse than a coin: not heard
    p = np.array([0.0, 0.1, 0.25, 0.5, 0.7, 1.0])
    certain, log_odds = vote_weights(p)
    assert [vote_weight(float(x)) for x in p] == list(
        zip(certain.tolist(), log_odds.tolist(), strict=True)
    )


def _tally(votes: list[tuple[str, float]]) -> tuple[dict[str, int], dict[str, tuple[int, float]]]:
    counts: dict[str, int] = {}
    weights: dict[str, tuple[int, float]] = {}
    for value, p in votes:
        counts[value] = counts.get(value, 0) + 1
        c, w = weights.get(value, (0, 0.0))
        dc, dw = vote_weight(p)
        weights[value] = (c + dc, w + dw)
    return counts, weights


def test_the_heaviest_value_wins_and_a_certain_vote_beats_any_sum() -> None:
    counts, weights = _tally([("N", 0.4), ("N", 0.4), ("N", 0.4), ("S", 0.05)])
    assert WEIGHTED.winners(counts, 4, weights) == ["S"]  # 2.94 against 3 x 0.405
    counts, weights = _tally([("N", 0.01)] * 5 + [("S", 0.0)])
    assert WEIGHTED.winners(counts, 6, weights) == ["S"]
    # log 9 = 2 log 3: a tie however the sums round, settled by the tie policy
    counts, weights = _tally([("N", 0.1), ("S", 0.25), ("S", 0.25)])
    assert sorted(WEIGHTED.winners(counts, 3, weights)) == ["N", "S"]
    assert decide(counts, "S", 3, rule="weighted", correct="N", weights=weights) == "N"
    assert decide(counts, "N", 3, rule="weighted", tie_break="own", weights=weights) == "N"


def test_scalar_and_vectorised_forms_agree() -> None:
    rng = np.random.default_rng(7)
    grid = np.array([0.0, 0.05, 0.1, 0.25, 0.3, 0.5, 0.8])  # commensurate log-odds tie
    n_groups, n_mavs, width = 3000, 7, 3
    values = rng.integers(0, width, size=(n_groups, n_mavs))
    probs = grid[rng.integers(0, grid.size, size=(n_groups, n_mavs))]
    certain, log_odds = vote_weights(probs)
    counts = np.stack([(values == v).sum(axis=1) for v in range(width)], axis=1)
    held = (
        np.stack([np.where(values == v, certain, 0).sum(axis=1) for v in range(width)], axis=1),
        np.stack([np.where(values == v, log_odds, 0.0).sum(axis=1) for v in range(width)], axis=1),
    )
    qualify = WEIGHTED.qualify_many(counts, np.full(n_groups, n_mavs), held)
    ties = 0
    for g in range(n_groups):
        c, w = _tally([(str(v), float(p)) for v, p in zip(values[g], probs[g], strict=True)])
        scalar = sorted(int(v) for v in WEIGHTED.winners(c, n_mavs, w))
        assert scalar == np.flatnonzero(qualify[g]).tolist(), g
        ties += len(scalar) > 1
    assert ties > 50  # the cases include ties, which both forms must find


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 7])
@pytest.mark.parametrize("p", [0.0, 0.1, 0.3])
def test_equal_weights_decide_as_the_majority(n: int, p: float) -> None:
    """Every binary tally of n votes: the same value under both rules (ties alike)."""
    for wrong in range(n + 1):
        votes = [("S", p)] * wrong + [("N", p)] * (n - wrong)
        counts, weights = _tally(votes)
        for own, tie in itertools.product(("N", "S"), ("optimistic", "random", "own")):
            if counts.get(own, 0) == 0:
                continue
            kw = {"tie_break": tie, "correct": "N", "coin": 0.7}
            majority = decide(counts, own, n, rule="majority", **kw)
            assert decide(counts, own, n, rule="weighted", weights=weights, **kw) == majority


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize(
    "extra", [{}, {"errors.correlation": 0.3}, {"swarm.byzantine": 1}], ids=["", "rho", "liar"]
)
def test_equal_probabilities_fly_the_same_records_as_the_majority(
    engine: str, extra: dict[str, float]
) -> None:
    """Equal weights: the weighted rule decides as the majority, also with correlated
    errors (weights of the mean p) and with liars (weighing as honest MAVs)."""
    sc = replace_dotted(grid_paper_scenario(4, 0.25, 0.15, 4, seed=99, tie="random"), extra)
    weighted = replace_dotted(sc, {"decision.rule": "weighted"})
    prepared = prepare(sc)
    a = simulate(sc, range(300), engine=engine, prepared=prepared).records
    b = simulate(weighted, range(300), engine=engine, prepared=prepared).records
    assert a == b
    assert sum(r.recognition_wrong for r in a) > 0  # the votes did err: the rules were tested


def test_the_registry_has_both_forms_and_the_paper_model_only() -> None:
    assert engine_problems("weighted", "random", vectorised=True) == []
    assert model_problems("paper", "weighted", "random") == []
    assert model_problems("mavsim-java", "weighted", "random") == [
        "decision.rule is weighted; the mavsim-java model allows plurality"
    ]


def test_weighted_closed_form_is_never_worse_than_the_majority_with_fair_ties() -> None:
    rng = np.random.default_rng(2026)
    gaps = []
    for _ in range(400):
        m = int(rng.integers(1, 10))
        p = rng.uniform(0.0, 0.5, size=m)
        weighted = float(weighted_vote_error(p, "random"))
        majority = float(poisson_binomial_majority_error(p, "random"))
        assert weighted <= majority + 1e-12, p
        gaps.append(majority - weighted)
    assert max(gaps) > 0.05  # and often strictly better


def test_weights_travel_with_the_votes_over_a_lossy_radio() -> None:
    """Over a lossy radio each MAV weighs the votes it received (its inbox), its own too.

    Two reliable MAVs and three poor ones, 30 % packet loss: the weighted vote still
    follows the reliable MAVs whose votes arrive, so it errs far less than the majority.
    """
    base = grid_paper_scenario(5, 0.1, 0.0, 1, seed=5, tie="random")
    lossy = replace_dotted(
        base, {"errors.recognition": [0.02, 0.02, 0.4, 0.4, 0.4], "radio.loss": 0.3}
    )
    prepared = prepare(lossy)
    n = 1500
    wrong = {}
    for rule in ("majority", "weighted"):
        sc = replace_dotted(lossy, {"decision.rule": rule})
        res = simulate(sc, range(n), engine="des", prepared=prepared)
        assert res.engine == "des"
        wrong[rule] = sum(r.recognition_wrong for r in res.records) / sum(
            r.recognition_decisions for r in res.records
        )
    # the rates' standard errors over effective trials (tests/conftest.py effective_counts)
    # are about 0.006 and 0.003 at these seeds: 0.05 is over 7 of them (seen: 0.17 vs 0.04)
    assert wrong["weighted"] < wrong["majority"] - 0.05, wrong
