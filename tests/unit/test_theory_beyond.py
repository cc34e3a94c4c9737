"""Unit tests of mavsim.theory_beyond: exact rationals, brute force, mpmath, Monte Carlo."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import pytest
from conftest import markdown_table

from mavsim import theory, theory_beyond
from mavsim.errors import InputError
from mavsim.theory_beyond import (
    byzantine_majority_error,
    byzantine_majority_success,
    byzantine_plan_success,
    correlated_error_floor,
    correlated_gain,
    correlated_majority_error,
    correlated_majority_success,
    correlated_plan_success,
    max_byzantine,
    max_correlation,
    messages_per_decision,
    poisson_binomial_majority_error,
    poisson_binomial_majority_success,
    poisson_binomial_pmf,
    radio_energy_per_decision_j,
    weighted_vote_error,
    weighted_vote_success,
)

TIES = theory.TIE_POLICIES
TIE_RIGHT = {"optimistic": Fraction(1), "random": Fraction(1, 2), "pessimistic": Fraction(0)}
#: Monte Carlo draws of each model; the tolerance is 4 standard errors of a proportion.
DRAWS = 200_000


def vote_error_weight(m: int, wrong: int, tie: str) -> Fraction:
    """Probability that a vote with ``wrong`` of ``m`` wrong readings is wrong."""
    if 2 * wrong > m:
        return Fraction(1)
    if 2 * wrong == m:
        return 1 - TIE_RIGHT[tie]
    return Fraction(0)


def rising(x: Fraction, n: int) -> Fraction:
    out = Fraction(1)
    for j in range(n):
        out *= x + j
    return out


def exact_correlated_error(m: int, p: float, rho: float, tie: str) -> Fraction:
    """Beta-binomial majority error by enumerating all 2^m outcomes, in exact rationals.

    Each outcome with w wrong MAVs has probability rising(a, w) rising(b, m-w) /
    rising(a+b, m) (the exchangeable law of Beta-mixed Bernoulli errors).
    """
    pf, rf = Fraction(p), Fraction(rho)
    t = 1 / rf - 1
    a, b = pf * t, (1 - pf) * t
    total = Fraction(0)
    for outcome in itertools.product((0, 1), repeat=m):
        w = sum(outcome)
        prob = rising(a, w) * rising(b, m - w) / rising(a + b, m)
        total += prob * vote_error_weight(m, w, tie)
    return total


def monte_carlo_tolerance(p_hat: float) -> float:
    """Four standard errors of a proportion estimated from DRAWS draws (floored)."""
    return 4.0 * math.sqrt(max(p_hat * (1.0 - p_hat), 1e-4) / DRAWS)


# ===================================================================== correlated errors
@pytest.mark.parametrize("tie", TIES)
@pytest.mark.parametrize(("p", "rho"), [(0.1, 0.2), (0.3, 0.05), (0.45, 0.7), (0.8, 0.5)])
def test_correlated_error_matches_exact_enumeration(tie: str, p: float, rho: float) -> None:
    for m in range(1, 9):
        exact = exact_correlated_error(m, p, rho, tie)
        got = correlated_majority_error(m, p, rho, tie)
        assert got == pytest.approx(float(exact), rel=1e-12), (m, p, rho, tie)
        success = correlated_majority_success(m, p, rho, tie)
        assert success == pytest.approx(float(1 - exact), rel=1e-12), (m, p, rho, tie)


@pytest.mark.parametrize("tie", TIES)
def test_correlated_success_plus_error_is_one(tie: str) -> None:
    m = np.arange(1, 40)
    total = correlated_majority_error(m, 0.3, 0.25, tie) + correlated_majority_success(
        m, 0.3, 0.25, tie
    )
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-13)


def mp_correlated_error(m: int, p: float, rho: float, dps: int = 60) -> mpmath.mpf:
    """Beta-binomial tail P[W > m/2] (odd m) from mpmath Beta functions at high precision."""
    with mpmath.workdps(dps):
        t = 1 / mpmath.mpf(rho) - 1
        a, b = mpmath.mpf(p) * t, (1 - mpmath.mpf(p)) * t
        total = mpmath.mpf(0)
        for w in range(m // 2 + 1, m + 1):
            total += mpmath.binomial(m, w) * mpmath.beta(w + a, m - w + b) / mpmath.beta(a, b)
        return total


@pytest.mark.parametrize(
    ("m", "p", "rho"),
    [
        (1001, 0.1, 1e-9),
        (1001, 0.1, 1e-3),
        (201, 0.3, 0.5),
        (51, 0.05, 0.999),
        (3001, 0.2, 0.01),
        (101, 0.3, 0.9999),
    ],
)
def test_correlated_error_matches_mpmath(m: int, p: float, rho: float) -> None:
    want = mp_correlated_error(m, p, rho)
    got = correlated_majority_error(m, p, rho)
    assert got == pytest.approx(float(want), rel=1e-12)


def test_correlated_limits_are_exact() -> None:
    m = np.arange(1, 60)
    for tie in TIES:
        for p in (0.0, 0.1, 0.5, 0.7, 1.0):
            np.testing.assert_array_equal(
                correlated_majority_error(m, p, 0.0, tie), theory.majority_error(m, p, tie)
            )
            np.testing.assert_array_equal(correlated_majority_error(m, p, 1.0, tie), p)
            np.testing.assert_array_equal(correlated_majority_success(m, p, 1.0, tie), 1.0 - p)


def test_correlated_is_continuous_at_both_limits() -> None:
    m = np.arange(1, 30)
    np.testing.assert_allclose(
        correlated_majority_error(m, 0.2, 1e-12), theory.majority_error(m, 0.2), rtol=1e-9
    )
    np.testing.assert_allclose(correlated_majority_error(m, 0.2, 1.0 - 1e-12), 0.2, rtol=1e-9)


def test_degenerate_mean_gives_certain_outcomes_without_nan() -> None:
    m = np.arange(1, 20)
    rho = np.array([[1e-6], [0.3], [0.999]])
    np.testing.assert_array_equal(correlated_majority_error(m, 0.0, rho), 0.0)
    np.testing.assert_array_equal(correlated_majority_error(m, 1.0, rho), 1.0)
    assert not np.any(np.isnan(correlated_gain(m, 1.0, rho)))


def test_majority_error_delegates_when_rho_is_given() -> None:
    m, rho = np.array([3, 4, 7]), np.array([[0.0], [0.2], [1.0]])
    got = theory.majority_error(m, 0.25, "random", rho=rho)
    assert got.shape == (3, 3)
    np.testing.assert_array_equal(got, correlated_majority_error(m, 0.25, rho, "random"))
    assert theory.majority_error(5, 0.1, rho=0.0) == theory.majority_error(5, 0.1)


@pytest.mark.parametrize(("m", "p", "rho"), [(3, 0.1, 0.2), (5, 0.3, 0.05), (11, 0.2, 0.5)])
def test_correlated_error_against_monte_carlo(m: int, p: float, rho: float) -> None:
    rng = np.random.default_rng(20261215 + m)
    t = 1.0 / rho - 1.0
    pi = rng.beta(p * t, (1.0 - p) * t, size=DRAWS)
    wrong = rng.binomial(m, pi)
    p_hat = float(np.mean(2 * wrong > m))
    assert abs(p_hat - correlated_majority_error(m, p, rho)) < monte_carlo_tolerance(p_hat)


def test_correlated_gain_definition_and_limits() -> None:
    m = np.arange(1, 25)
    for tie in TIES:
        gain = correlated_gain(m, 0.3, 0.4, tie)
        np.testing.assert_allclose(
            gain, correlated_majority_success(m, 0.3, 0.4, tie) / 0.7, rtol=1e-12
        )
        np.testing.assert_array_equal(
            correlated_gain(m, 0.3, 0.0, tie), theory.fractional_gain(m, 0.3, tie)
        )
        np.testing.assert_array_equal(correlated_gain(m, 0.3, 1.0, tie), 1.0)
        # p = 1 is the limit p -> 1
        near = correlated_majority_success(m, 1.0 - 1e-9, 0.4, tie) / 1e-9
        np.testing.assert_allclose(correlated_gain(m, 1.0, 0.4, tie), near, rtol=1e-6)


def test_correlation_erodes_the_gain() -> None:
    rho = np.linspace(0.0, 0.99, 100)
    for m in (3, 5, 7, 11):
        gain = correlated_gain(m, 0.1, rho)
        assert np.all(np.diff(gain) < 0)
        assert np.all(gain > 1.0)


def test_large_swarms_approach_the_error_floor() -> None:
    # the floor P[pi > 1/2] from scipy's Beta tail, independently of the beta-binomial sum
    for p, rho in [(0.1, 0.1), (0.3, 0.05), (0.45, 0.5)]:
        floor = correlated_error_floor(p, rho)
        t = 1.0 / rho - 1.0
        assert floor == pytest.approx(float(mpmath.betainc(p * t, (1 - p) * t, 0.5, 1, True)))
        gaps = [abs(correlated_majority_error(m, p, rho) - floor) for m in (101, 1001, 10001)]
        assert gaps[0] > gaps[1] > gaps[2]
        assert gaps[2] < 0.02 * floor
        assert correlated_majority_error(10001, p, rho) > floor  # no swarm beats the floor


def test_error_floor_limits() -> None:
    np.testing.assert_array_equal(
        correlated_error_floor([0.0, 0.2, 0.5, 0.8, 1.0], 0.0), [0.0, 0.0, 0.5, 1.0, 1.0]
    )
    np.testing.assert_array_equal(
        correlated_error_floor([0.0, 0.2, 0.8, 1.0], 1.0), [0, 0.2, 0.8, 1]
    )
    np.testing.assert_array_equal(correlated_error_floor([0.0, 1.0], 0.4), [0.0, 1.0])


def test_correlated_plan_success() -> None:
    k, m = np.array([0, 1, 7]), np.array([[1], [4], [9]])
    np.testing.assert_array_equal(
        correlated_plan_success(k, m, 0.1, 0.2, 0.0), theory.plan_success(k, m, 0.1, 0.2)
    )
    want = (
        correlated_majority_success(m, 0.1, 0.3, "random")
        * correlated_majority_success(m, 0.2, 0.3, "random")
    ) ** k
    np.testing.assert_allclose(
        correlated_plan_success(k, m, 0.1, 0.2, 0.3, "random"), want, rtol=1e-14
    )
    np.testing.assert_allclose(correlated_plan_success(3, 9, 0.1, 0.2, 1.0), (0.9 * 0.8) ** 3)


def test_max_correlation_root_is_where_the_gain_crosses_one() -> None:
    result = max_correlation(4, 0.1, "pessimistic")
    assert result.status == "below"
    assert result.rho_min == 0.0
    assert correlated_gain(4, 0.1, result.rho_max, "pessimistic") == pytest.approx(1.0, abs=1e-12)
    assert correlated_gain(4, 0.1, result.rho_max - 1e-6, "pessimistic") > 1.0
    assert correlated_gain(4, 0.1, result.rho_max + 1e-6, "pessimistic") < 1.0
    assert result.gain_at_zero == pytest.approx(
        float(theory.fractional_gain(4, 0.1, "pessimistic"))
    )


def test_max_correlation_statuses() -> None:
    for m in (3, 5, 7, 11, 4, 10):
        for p in (0.01, 0.1, 0.3, 0.49):
            assert max_correlation(m, p, "random").status == "always"
            assert max_correlation(m, p, "optimistic").status == "always"
    assert max_correlation(1, 0.1).status == "never"
    assert math.isnan(max_correlation(2, 0.1, "random").rho_max)
    assert max_correlation(5, 0.5).status == "never"
    assert max_correlation(5, 0.7).status == "never"
    assert max_correlation(2, 0.1, "pessimistic").status == "never"
    assert max_correlation(4, 0.3, "pessimistic").status == "never"


def test_max_correlation_always_agrees_with_the_grid() -> None:
    # the theorem's answer is confirmed by the gain itself on [0, 1 - 1e-4]
    rho = np.linspace(0.0, 1.0 - 1e-4, 400)
    for m, p in [(3, 0.45), (9, 0.2), (6, 0.3)]:
        assert np.all(correlated_gain(m, p, rho, "random" if m % 2 == 0 else "optimistic") > 1.0)


def test_max_correlation_between_mirrors_pessimistic_below() -> None:
    # optimistic ties at p are pessimistic ties at 1 - p with success and error swapped
    for m, p in [(4, 0.1), (10, 0.1), (6, 0.2)]:
        below = max_correlation(m, p, "pessimistic")
        between = max_correlation(m, 1.0 - p, "optimistic")
        assert below.status == "below"
        assert between.status == "between"
        assert between.rho_max == 1.0
        assert between.rho_min == pytest.approx(below.rho_max, abs=1e-10)


def test_correlated_input_errors() -> None:
    with pytest.raises(InputError, match="rho must be a correlation in \\[0, 1\\]"):
        correlated_majority_error(3, 0.1, 1.5)
    with pytest.raises(InputError, match="rho"):
        correlated_majority_error(3, 0.1, float("nan"))
    with pytest.raises(InputError, match="tie must be one of"):
        correlated_majority_error(3, 0.1, 0.2, "coin")
    with pytest.raises(InputError, match="q must be a probability"):
        correlated_plan_success(1, 3, 0.1, 2.0, 0.2)
    with pytest.raises(InputError, match="single values"):
        max_correlation([3, 5], 0.1)  # type: ignore[arg-type]


# ========================================================================= unequal MAVs
def exact_poisson_binomial(p: list[float]) -> list[Fraction]:
    pmf = [Fraction(0)] * (len(p) + 1)
    for outcome in itertools.product((0, 1), repeat=len(p)):
        prob = Fraction(1)
        for wrong, pi in zip(outcome, p, strict=True):
            prob *= Fraction(pi) if wrong else 1 - Fraction(pi)
        pmf[sum(outcome)] += prob
    return pmf


def exact_weighted(p: list[float], tie: str) -> Fraction:
    """Weighted-vote error by enumerating outcomes: exact probabilities, float scores."""
    weights = [math.log((1 - pi) / pi) for pi in p]
    tol = 1e-9 * sum(abs(w) for w in weights)
    total = Fraction(0)
    for outcome in itertools.product((0, 1), repeat=len(p)):
        prob = Fraction(1)
        score = 0.0
        for wrong, pi, w in zip(outcome, p, weights, strict=True):
            prob *= Fraction(pi) if wrong else 1 - Fraction(pi)
            score += -w if wrong else w
        if abs(score) <= tol:
            total += prob * (1 - TIE_RIGHT[tie])
        elif score < 0:
            total += prob
    return total


P_VECTORS = [
    [0.1, 0.2, 0.3],
    [0.05, 0.4, 0.4, 0.2],
    [0.1, 0.25, 0.25],  # log 9 = 2 log 3: exact weighted ties
    [0.3, 0.3, 0.1, 0.45, 0.2, 0.15, 0.35],
    [0.6, 0.2, 0.7, 0.1, 0.45, 0.3],
    [0.01, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3],
]


@pytest.mark.parametrize("p", P_VECTORS)
def test_poisson_binomial_matches_exact_enumeration(p: list[float]) -> None:
    exact = exact_poisson_binomial(p)
    np.testing.assert_allclose(poisson_binomial_pmf(p), [float(x) for x in exact], rtol=1e-12)
    m = len(p)
    for tie in TIES:
        want = sum(exact[w] * vote_error_weight(m, w, tie) for w in range(m + 1))
        assert poisson_binomial_majority_error(p, tie) == pytest.approx(float(want), rel=1e-12)
        assert poisson_binomial_majority_success(p, tie) == pytest.approx(
            1.0 - float(want), rel=1e-12
        )


def test_equal_probabilities_give_the_binomial() -> None:
    for m in range(1, 16):
        for tie in TIES:
            for p in (0.0, 0.1, 0.5, 0.9):
                want = theory.majority_error(m, p, tie)
                assert poisson_binomial_majority_error([p] * m, tie) == pytest.approx(
                    want, rel=1e-12, abs=1e-300
                )
                if 0.0 < p < 0.5:  # above 1/2 the weighted vote reads the MAVs inverted
                    assert weighted_vote_error([p] * m, tie) == pytest.approx(
                        want, rel=1e-12, abs=1e-300
                    )
            # MAVs at p = 1/2 weigh nothing: the score is always a tie
            assert weighted_vote_error([0.5] * m, tie) == pytest.approx(
                1.0 - float(TIE_RIGHT[tie])
            )


def test_poisson_binomial_matches_mpmath_for_a_large_swarm() -> None:
    # 200 MAVs of spread accuracies: a tail of about 3e-33, by a 50-digit dynamic programme
    p = np.linspace(0.01, 0.3, 200)
    with mpmath.workdps(50):
        pmf = [mpmath.mpf(1)] + [mpmath.mpf(0)] * 200
        for pi in p:
            q = mpmath.mpf(float(pi))
            pmf = [(1 - q) * pmf[0]] + [(1 - q) * pmf[w] + q * pmf[w - 1] for w in range(1, 201)]
        want = mpmath.fsum(pmf[101:])
    got = poisson_binomial_majority_error(p)
    assert 1e-60 < got < 1e-20
    assert got == pytest.approx(float(want), rel=1e-12)


def test_poisson_binomial_is_vectorised_over_leading_axes() -> None:
    p = np.array([[[0.1, 0.2, 0.3], [0.1, 0.1, 0.1]]])
    got = poisson_binomial_majority_error(p)
    assert got.shape == (1, 2)
    assert got[0, 1] == pytest.approx(theory.majority_error(3, 0.1), rel=1e-13)
    assert poisson_binomial_majority_error(1e-3 * np.ones(201)) == pytest.approx(
        theory.majority_error(201, 1e-3), rel=1e-9
    )


@pytest.mark.parametrize("p", P_VECTORS)
@pytest.mark.parametrize("tie", TIES)
def test_weighted_matches_exact_enumeration(p: list[float], tie: str) -> None:
    assert weighted_vote_error(p, tie) == pytest.approx(float(exact_weighted(p, tie)), rel=1e-12)
    assert weighted_vote_error(p, tie) + weighted_vote_success(p, tie) == pytest.approx(1.0)


def test_weighted_finds_exact_ties_of_commensurate_weights() -> None:
    # MAV 0 weighs log 9, MAVs 1-2 log 3 each: a tie iff MAV 0 disagrees with both others
    tie_mass = 0.9 * 0.25**2 + 0.1 * 0.75**2
    p = [0.1, 0.25, 0.25]
    spread = weighted_vote_error(p, "pessimistic") - weighted_vote_error(p, "optimistic")
    assert spread == pytest.approx(tie_mass, rel=1e-12)


def test_weighted_beats_majority_when_accuracies_are_known() -> None:
    rng = np.random.default_rng(7)
    for m in range(1, 12):
        p = rng.uniform(0.01, 0.6, size=(40, m))
        weighted = weighted_vote_error(p, "random")
        plain = poisson_binomial_majority_error(p, "random")
        assert np.all(weighted <= plain + 1e-13)
    # strictly better when one MAV is much better than the others
    assert weighted_vote_error([0.01, 0.3, 0.3]) < poisson_binomial_majority_error(
        [0.01, 0.3, 0.3]
    )


def test_optimistic_ties_are_an_oracle_the_weighted_vote_cannot_match() -> None:
    # the documented counterexample: only the majority's ties know the truth
    assert poisson_binomial_majority_error([0.1, 0.3], "optimistic") == pytest.approx(0.03)
    assert weighted_vote_error([0.1, 0.3], "optimistic") == pytest.approx(0.1)


def test_weighted_reads_unreliable_mavs_inverted_and_trusts_perfect_ones() -> None:
    assert weighted_vote_error([0.9, 0.9, 0.9]) == pytest.approx(theory.majority_error(3, 0.1))
    assert weighted_vote_error([0.0, 0.4, 0.4]) == 0.0
    assert weighted_vote_error([1.0, 0.4]) == 0.0
    assert weighted_vote_error([0.5, 0.2, 0.5]) == pytest.approx(0.2)  # weight 0 MAVs are mute


def test_unequal_against_monte_carlo() -> None:
    p = np.array([0.05, 0.15, 0.3, 0.3, 0.4])
    rng = np.random.default_rng(4731)
    wrong = rng.random((DRAWS, p.size)) < p
    plain_hat = float(np.mean(2 * wrong.sum(axis=1) > p.size))
    w = np.log((1 - p) / p)
    score = np.where(wrong, -w, w).sum(axis=1)
    weighted_hat = float(np.mean(score < 0))  # no exact ties for these weights
    assert abs(plain_hat - poisson_binomial_majority_error(p)) < monte_carlo_tolerance(plain_hat)
    assert abs(weighted_hat - weighted_vote_error(p)) < monte_carlo_tolerance(weighted_hat)


def test_weighted_state_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(theory_beyond, "MAX_WEIGHTED_STATES", 64)
    # one accuracy class of 50 MAVs has 51 scores: within the limit however large m is
    assert weighted_vote_error([0.2] * 50) == pytest.approx(
        theory.majority_error(50, 0.2, "random")
    )
    with pytest.raises(InputError, match="distinct scores"):
        weighted_vote_error(np.linspace(0.05, 0.45, 7))


def test_unequal_input_errors() -> None:
    with pytest.raises(InputError, match="one error probability per MAV"):
        poisson_binomial_majority_error(0.1)
    with pytest.raises(InputError, match="one error probability per MAV"):
        weighted_vote_error([])
    with pytest.raises(InputError, match="p must be a probability"):
        weighted_vote_error([0.1, 1.2])


# ======================================================================= Byzantine MAVs
def exact_byzantine(m: int, f: int, p: float, tie: str) -> Fraction:
    """Enumerate the honest MAVs' outcomes; the f liars all vote the one wrong value."""
    pf = Fraction(p)
    total = Fraction(0)
    for outcome in itertools.product((0, 1), repeat=m - f):
        w = sum(outcome)
        prob = pf**w * (1 - pf) ** (m - f - w)
        total += prob * vote_error_weight(m, w + f, tie)
    return total


@pytest.mark.parametrize("tie", TIES)
@pytest.mark.parametrize("p", [0.0, 0.1, 0.35, 0.6])
def test_byzantine_matches_exact_enumeration(tie: str, p: float) -> None:
    for m in range(1, 10):
        for f in range(m + 1):
            want = float(exact_byzantine(m, f, p, tie))
            assert byzantine_majority_error(m, f, p, tie) == pytest.approx(
                want, rel=1e-12, abs=1e-300
            ), (m, f)
            assert byzantine_majority_success(m, f, p, tie) == pytest.approx(
                1.0 - want, rel=1e-12, abs=1e-15
            )


def test_byzantine_rule_of_honest_majority() -> None:
    # optimistic ties: correct iff at least ceil(m/2) of the m - f honest MAVs are correct
    for m in range(1, 30):
        for f in range(m + 1):
            honest_right_needed = math.ceil(m / 2)
            want = float(
                sum(
                    math.comb(m - f, c) * 0.8**c * 0.2 ** (m - f - c)
                    for c in range(honest_right_needed, m - f + 1)
                )
            )
            assert byzantine_majority_success(m, f, 0.2) == pytest.approx(
                want, rel=1e-11, abs=1e-300
            )


def test_byzantine_limits() -> None:
    m = np.arange(1, 80)
    for tie in TIES:
        np.testing.assert_array_equal(
            byzantine_majority_error(m, 0, 0.2, tie), theory.majority_error(m, 0.2, tie)
        )
    np.testing.assert_array_equal(byzantine_majority_error(m, m // 2 + 1, 0.01), 1.0)
    np.testing.assert_array_equal(byzantine_majority_error(m, m, 0.0), 1.0)


def test_byzantine_matches_mpmath_for_a_large_swarm() -> None:
    m, f, p = 1001, 100, 0.1
    with mpmath.workdps(60):
        pm = mpmath.mpf(p)
        # wrong iff W + f > 500, W ~ Binomial(901, p)
        want = mpmath.fsum(
            mpmath.binomial(m - f, w) * pm**w * (1 - pm) ** (m - f - w)
            for w in range(m // 2 + 1 - f, m - f + 1)
        )
    assert byzantine_majority_error(m, f, p) == pytest.approx(float(want), rel=1e-10)


def test_random_strategy_equals_collude_under_binary_alternatives() -> None:
    m, f = np.arange(1, 30), np.arange(1, 30) // 3
    for tie in TIES:
        np.testing.assert_array_equal(
            byzantine_majority_error(m, f, 0.15, tie, "random"),
            byzantine_majority_error(m, f, 0.15, tie, "collude"),
        )


@pytest.mark.parametrize("strategy", ["collude", "random"])
def test_byzantine_against_monte_carlo(strategy: str) -> None:
    m, f, p, n_options = 7, 2, 0.2, 2
    rng = np.random.default_rng(2021 + len(strategy))
    truth = 0
    honest_wrong = rng.random((DRAWS, m - f)) < p
    # an honest MAV that errs reads a uniformly random wrong option (only one of them here)
    honest = np.where(honest_wrong, rng.integers(1, n_options, size=honest_wrong.shape), truth)
    if strategy == "collude":
        liars = np.ones((DRAWS, f), dtype=np.int64)
    else:
        liars = rng.integers(1, n_options, size=(DRAWS, f))
    votes = np.concatenate([honest, liars], axis=1)
    right_votes = np.sum(votes == truth, axis=1)
    p_hat = float(np.mean(2 * right_votes < m))
    want = byzantine_majority_error(m, f, p, strategy=strategy)
    assert abs(p_hat - want) < monte_carlo_tolerance(p_hat)


def test_max_byzantine_is_the_largest_tolerated_f() -> None:
    for m in range(1, 40):
        for target in (1e-4, 0.01, 0.05, 0.2):
            f = max_byzantine(m, 0.1, target)
            errors = byzantine_majority_error(m, np.arange(m + 1), 0.1)
            assert np.all(np.diff(errors) >= 0)
            if f >= 0:
                assert errors[f] <= target
            if f < m:
                assert errors[f + 1] > target
    assert max_byzantine(3, 0.3, 0.01) == -1
    np.testing.assert_array_equal(max_byzantine([3, 11, 21], 0.1, 0.05), [0, 3, 7])


def test_byzantine_plan_success() -> None:
    assert byzantine_plan_success(5, 9, 0, 0.1, 0.2) == pytest.approx(
        theory.plan_success(5, 9, 0.1, 0.2), rel=1e-14
    )
    want = (byzantine_majority_success(9, 2, 0.1) * byzantine_majority_success(9, 2, 0.2)) ** 5
    assert byzantine_plan_success(5, 9, 2, 0.1, 0.2) == pytest.approx(want, rel=1e-14)


def test_byzantine_input_errors() -> None:
    with pytest.raises(InputError, match="f must be at most m"):
        byzantine_majority_error(3, 4, 0.1)
    with pytest.raises(InputError, match="f must be a whole number >= 0"):
        byzantine_majority_error(3, -1, 0.1)
    with pytest.raises(InputError, match="strategy must be one of collude, random"):
        byzantine_majority_error(3, 1, 0.1, strategy="lie")
    with pytest.raises(InputError, match="target must be a probability"):
        max_byzantine(3, 0.1, 1.5)


# ========================================================================= radio energy
def test_messages_per_decision_counts_every_broadcast_and_reception() -> None:
    for m in range(1, 12):
        sent = received = 0
        for sender in range(m):
            sent += 1
            received += sum(1 for receiver in range(m) if receiver != sender)
        counts = messages_per_decision(m)
        assert (counts.sent, counts.received) == (sent, received)
    arr = messages_per_decision(np.array([1, 2, 10]))
    np.testing.assert_array_equal(arr.received, [0, 2, 90])


def test_radio_energy_per_decision() -> None:
    m = np.arange(1, 50)
    total = radio_energy_per_decision_j(m, 2e-4, 1e-4)
    np.testing.assert_allclose(total, m * 2e-4 + m * (m - 1) * 1e-4)
    np.testing.assert_allclose(radio_energy_per_decision_j(m, 2e-4, 1e-4, per_mav=True) * m, total)
    assert radio_energy_per_decision_j(1, 2e-4, 1e-4) == pytest.approx(2e-4)
    with pytest.raises(InputError, match="receive_j must be a finite energy >= 0 J"):
        radio_energy_per_decision_j(3, 1e-4, -1.0)
    with pytest.raises(InputError, match="send_j"):
        radio_energy_per_decision_j(3, "x", 1.0)


# ============================================================ the tables of docs/theory.md
def doc_table(heading: str) -> list[list[str]]:
    """Rows (cells as strings) of the first markdown table after a line starting heading."""
    return markdown_table((Path(__file__).parents[2] / "docs" / "theory.md").read_text(), heading)


@pytest.mark.parametrize("p", [0.1, 0.3])
def test_documented_gain_table_matches_the_code(p: float) -> None:
    heading = f"| p = {p} | ρ = 0 |"
    rows = doc_table(heading)  # the heading is the table's own header row
    rhos = [0.0, 0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9]
    assert (
        f"{heading} 0.01 | 0.05 | 0.1 | 0.2 | 0.3 | 0.5 | 0.7 | 0.9 |"
        in (Path(__file__).parents[2] / "docs" / "theory.md").read_text()
    )
    assert len(rows) >= 4
    for row in rows:
        m = int(row[0].removeprefix("m = "))
        np.testing.assert_allclose(
            [float(c) for c in row[1:]], correlated_gain(m, p, np.array(rhos)), atol=5e-5
        )


def test_documented_rho_max_table_matches_the_code() -> None:
    header, *rows = doc_table("`rho_max` with pessimistic ties")
    ps = [0.05, 0.1, 0.2, 0.3]
    assert header[1:] == ["p = 0.05", "0.1", "0.2", "0.3"]
    for row in rows:
        for p, cell in zip(ps, row[1:], strict=True):
            result = max_correlation(int(row[0]), p, "pessimistic")
            if cell == "never":
                assert result.status == "never"
            else:
                assert result.status == "below"
                assert result.rho_max == pytest.approx(float(cell), abs=5e-5)


def test_documented_byzantine_table_matches_the_code() -> None:
    _, *rows = doc_table("Largest tolerated f")
    columns = [(0.1, 0.1), (0.1, 0.01), (0.1, 0.001), (0.2, 0.1), (0.2, 0.01), (0.2, 0.001)]
    assert len(rows) == 10
    for row in rows:
        m = int(row[0])
        assert [int(c) for c in row[1:]] == [max_byzantine(m, p, t) for p, t in columns]
