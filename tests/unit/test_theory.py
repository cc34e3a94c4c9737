"""Unit tests of mavsim.theory against exact arithmetic and the known values."""

from __future__ import annotations

import itertools
import math
import time
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from mavsim import theory
from mavsim.errors import InputError
from mavsim.theory import (
    clt_majority_error,
    fractional_gain,
    majority_error,
    majority_success,
    optimal_error,
    plan_success,
    plurality_accuracy,
    single_vote_accuracy,
)

TIE_RIGHT = {"optimistic": Fraction(1), "random": Fraction(1, 2), "pessimistic": Fraction(0)}


def exact_error(m: int, p: float, tie: str = "optimistic") -> Fraction:
    """p_m as an exact rational sum over the number w of wrong votes (p taken exactly)."""
    pf = Fraction(p)
    total = Fraction(0)
    for w in range(m + 1):
        term = math.comb(m, w) * pf**w * (1 - pf) ** (m - w)
        if 2 * w > m:
            total += term
        elif 2 * w == m:
            total += (1 - TIE_RIGHT[tie]) * term
    return total


def mp_tail(m: int, p: float, lo: int) -> mpmath.mpf:
    """P[Binomial(m, p) >= lo] in 60-digit arithmetic."""
    with mpmath.workdps(60):
        pm = mpmath.mpf(p)
        return mpmath.fsum(
            mpmath.binomial(m, i) * pm**i * (1 - pm) ** (m - i) for i in range(lo, m + 1)
        )


# ------------------------------------------------------------------- majority_error
@pytest.mark.parametrize("tie", theory.TIE_POLICIES)
@pytest.mark.parametrize("m", range(1, 13))
@pytest.mark.parametrize("p", [0.0, 0.05, 0.1, 0.3, 0.5, 0.7, 1.0])
def test_majority_error_matches_exact_rationals(m: int, p: float, tie: str) -> None:
    exact = exact_error(m, p, tie)
    assert majority_error(m, p, tie) == pytest.approx(float(exact), rel=1e-12, abs=1e-300)
    assert majority_success(m, p, tie) == pytest.approx(float(1 - exact), rel=1e-12, abs=1e-300)


def test_paper_formula_small_cases() -> None:
    # p_3 = 3 p^2 (1-p) + p^3; p_2 (optimistic) = p^2
    p = 0.2
    assert majority_error(3, p) == pytest.approx(3 * p**2 * (1 - p) + p**3, rel=1e-14)
    assert majority_error(2, p) == pytest.approx(p**2, rel=1e-14)
    assert majority_error(2, p, "pessimistic") == pytest.approx(1 - (1 - p) ** 2, rel=1e-14)
    assert majority_error(2, p, "random") == pytest.approx(p, rel=1e-14)
    assert majority_error(1, p) == p


@pytest.mark.parametrize(
    ("m", "p"),
    [(1001, 0.1), (1001, 0.3), (10001, 0.45), (20000, 0.49), (3001, 0.35), (301, 0.4999)],
)
def test_majority_error_tiny_tails_against_mpmath(m: int, p: float) -> None:
    # optimistic: wrong iff more than m - ceil(m/2) wrong votes
    lo = m - (m + 1) // 2 + 1
    ref = mp_tail(m, p, lo)
    got = majority_error(m, p)
    assert got > 0
    assert got == pytest.approx(float(ref), rel=1e-10, abs=0)  # abs: approx's 1e-12 default


@pytest.mark.parametrize(
    ("m", "p", "tie"),
    [(51, 1.4e-12, "optimistic"), (52, 1.4e-12, "random"), (53, 1e-12, "pessimistic")],
)
def test_majority_error_keeps_its_digits_near_the_smallest_floats(
    m: int, p: float, tie: str
) -> None:
    """Tails near 1e-300: scipy's binomial sf lost the 4th digit there (1.56198e-294 for
    1.56210e-294 at m = 51, p = 1.4e-12), which a property test of ties found."""
    half = m // 2
    w = {"optimistic": 0.0, "random": 0.5, "pessimistic": 1.0}[tie] if m % 2 == 0 else 0.0
    ref = mp_tail(m, p, half + 1) + w * (mp_tail(m, p, half) - mp_tail(m, p, half + 1))
    assert majority_error(m, p, tie) == pytest.approx(float(ref), rel=1e-12, abs=0)
    # success is the same deep tail when the MAVs are mostly wrong: W ~ Bin(m, q), the
    # correct votes m - W ~ Bin(m, 1 - q), and 1 - q is exact in floats here
    q = 1.0 - p
    tie_ok = (1.0 - w) * (mp_tail(m, 1.0 - q, half) - mp_tail(m, 1.0 - q, half + 1))
    ref_ok = mp_tail(m, 1.0 - q, half + 1) + (tie_ok if m % 2 == 0 else 0)
    assert majority_success(m, q, tie) == pytest.approx(float(ref_ok), rel=1e-12, abs=0)


def test_majority_success_tiny_tail_for_p_above_half() -> None:
    m, p = 1001, 0.9
    # success iff at most 500 wrong votes: P[W <= 500] = P[correct >= 501], correct ~ Bin(m, 0.1)
    ref = mp_tail(m, 1 - p, 501)
    got = majority_success(m, p)
    assert float(ref) < 1e-200
    assert got == pytest.approx(float(ref), rel=1e-9, abs=0)
    # 1 - majority_error would have lost it entirely
    assert 1.0 - majority_error(m, p) == 0.0


def test_large_m_no_overflow() -> None:
    ms = np.array([10_000, 50_000, 100_001])
    got = majority_error(ms, 0.499)
    assert np.all(np.isfinite(got))
    assert np.all((got > 0) & (got < 0.5))
    assert np.all(np.diff(got) < 0)  # more MAVs, fewer errors


def test_vectorised_broadcasting_and_scalar_return() -> None:
    assert isinstance(majority_error(5, 0.2), float)
    ms = np.arange(1, 8)[:, None]
    ps = np.array([0.1, 0.2, 0.3])[None, :]
    table = majority_error(ms, ps, "random")
    assert table.shape == (7, 3)
    for i, j in itertools.product(range(7), range(3)):
        assert table[i, j] == majority_error(i + 1, float(ps[0, j]), "random")
    assert majority_error([3, 5], 0.1).shape == (2,)


@pytest.mark.parametrize(
    ("m", "p", "tie"),
    [
        (0, 0.1, "optimistic"),
        (2.5, 0.1, "optimistic"),
        (-1, 0.1, "optimistic"),
        (3, -0.01, "optimistic"),
        (3, 1.01, "optimistic"),
        (3, math.nan, "optimistic"),
        (3, "x", "optimistic"),
        (3, 0.1, "coin"),
        (True, 0.1, "optimistic"),
    ],
)
def test_bad_input_raises_input_error(m: object, p: object, tie: str) -> None:
    with pytest.raises(InputError):
        majority_error(m, p, tie)


# ------------------------------------------------------------------- fractional gain
def test_fractional_gain_definition_and_limits() -> None:
    m, p = 7, 0.3
    assert fractional_gain(m, p) == pytest.approx((1 - majority_error(m, p)) / (1 - p), rel=1e-14)
    # p = 1: the limit of the ratio, checked against p just below 1
    for m, tie in itertools.product(range(1, 6), theory.TIE_POLICIES):
        assert fractional_gain(m, 1.0, tie) == pytest.approx(
            float(fractional_gain(m, 1 - 1e-9, tie)), abs=1e-6
        )
    assert fractional_gain(2, 1.0, "optimistic") == 2.0
    assert fractional_gain(3, 1.0) == 0.0


# ------------------------------------------------------------------- optimal_error
@pytest.mark.parametrize(
    ("m", "p_opt", "p_tol", "gain_opt", "gain_tol"),
    [
        (2, 0.5, 1e-12, 1.5, 1e-12),
        (3, 0.25, 1e-9, 1.125, 1e-12),
        (4, (1 + math.sqrt(10)) / 9, 1e-9, 1.3796, 5e-5),
        (5, 0.275978, 1e-6, 1.1978, 5e-5),
        (7, 0.2936, 5e-5, 1.2487, 5e-5),
    ],
)
def test_optimal_error_known_values(
    m: int, p_opt: float, p_tol: float, gain_opt: float, gain_tol: float
) -> None:
    r = optimal_error(m)
    assert r.m == m
    assert r.p_opt == pytest.approx(p_opt, abs=p_tol)
    assert r.gain_opt == pytest.approx(gain_opt, abs=gain_tol)
    assert r.majority_error_at_opt == pytest.approx(majority_error(m, r.p_opt), rel=1e-12)


def test_paper_value_for_m5_is_a_slip() -> None:
    # the paper prints 1.1917 for m = 5; the formula gives 1.1978 at the same p
    r = optimal_error(5)
    assert abs(r.gain_opt - 1.1917) > 5e-3
    assert fractional_gain(5, 0.275978) == pytest.approx(1.19777, abs=1e-5)


def test_m3_closed_form() -> None:
    # gain(p) = (1 - p)(1 + 2p) = 1 + p - 2p^2: maximum 9/8 at 1/4
    for p in np.linspace(0, 1, 11):
        assert fractional_gain(3, p) == pytest.approx(1 + p - 2 * p * p, abs=1e-14)


@pytest.mark.parametrize("tie", theory.TIE_POLICIES)
@pytest.mark.parametrize("m", [3, 4, 5, 6, 8, 9, 15, 40, 101, 1000])
def test_optimum_is_a_maximum_over_a_fine_grid(m: int, tie: str) -> None:
    r = optimal_error(m, tie)
    grid = np.linspace(1e-6, 0.5, 20001)
    best = float(np.max(fractional_gain(m, grid, tie)))
    assert r.gain_opt >= best - 1e-12
    assert 0 < r.p_opt <= 0.5
    # a true interior stationary point: nudging p either way lowers the gain
    if r.p_opt < 0.5:
        for dp in (1e-5, -1e-5):
            assert fractional_gain(m, r.p_opt + dp, tie) < r.gain_opt


def test_random_ties_even_optimum_equals_odd_one_smaller() -> None:
    for d in range(2, 8):
        even, odd = optimal_error(2 * d, "random"), optimal_error(2 * d - 1, "random")
        assert even.p_opt == pytest.approx(odd.p_opt, abs=1e-9)
        assert even.gain_opt == pytest.approx(odd.gain_opt, abs=1e-12)


def test_degenerate_optima_are_documented_values() -> None:
    r1 = optimal_error(1)
    assert math.isnan(r1.p_opt)
    assert r1.gain_opt == 1.0
    assert math.isnan(optimal_error(2, "random").p_opt)
    r2p = optimal_error(2, "pessimistic")
    assert (r2p.p_opt, r2p.gain_opt) == (0.0, 1.0)
    with pytest.raises(InputError):
        optimal_error(0)
    with pytest.raises(InputError):
        optimal_error([3, 5])  # type: ignore[arg-type]


def test_optimum_tends_to_one_half_for_large_m() -> None:
    ps = [optimal_error(m).p_opt for m in (11, 101, 1001, 10001)]
    assert all(a < b for a, b in itertools.pairwise(ps))
    assert 0.48 < ps[-1] < 0.5


# ------------------------------------------------------------------- CLT
def test_clt_formula_matches_hand_computation() -> None:
    m, p = 9, 0.3
    z = (m - 5 + 0.5 - m * p) / math.sqrt(m * p * (1 - p))
    assert clt_majority_error(m, p) == pytest.approx(0.5 * math.erfc(z / math.sqrt(2)), rel=1e-13)
    z0 = (m - 5 - m * p) / math.sqrt(m * p * (1 - p))
    assert clt_majority_error(m, p, continuity=False) == pytest.approx(
        0.5 * math.erfc(z0 / math.sqrt(2)), rel=1e-13
    )


def test_clt_edges_and_convergence() -> None:
    assert clt_majority_error(7, 0.0) == 0.0
    assert clt_majority_error(7, 1.0) == 1.0
    # Berry-Esseen: the worst absolute error over p shrinks with m (like 1/m for odd m
    # with the continuity correction, by the symmetry of the binomial at p = 1/2)
    ps = np.linspace(0.0, 1.0, 2001)
    sup = [
        float(np.max(np.abs(clt_majority_error(m, ps) - majority_error(m, ps))))
        for m in (11, 101, 1001)
    ]
    assert sup[0] > sup[1] > sup[2]
    assert sup[2] < 1e-4
    # relative error at p = 1/2 - 1/sqrt(m), where p_m stays of order 1
    rel = [
        abs(clt_majority_error(m, 0.5 - m**-0.5) / majority_error(m, 0.5 - m**-0.5) - 1)
        for m in (101, 1001, 10001)
    ]
    assert rel[0] > rel[1] > rel[2]
    assert rel[2] < 1e-3
    # the continuity correction helps at small m
    m, p = 7, 0.3
    exact = majority_error(m, p)
    assert abs(clt_majority_error(m, p) - exact) < abs(
        clt_majority_error(m, p, continuity=False) - exact
    )


# ------------------------------------------------------------------- plan_success
def test_plan_success_single_mav_and_formula() -> None:
    p, q, k = 0.1, 0.2, 7
    assert plan_success(k, 1, p, q) == pytest.approx((1 - p) ** k * (1 - q) ** k, rel=1e-14)
    m = 5
    expect = ((1 - majority_error(m, p)) * (1 - majority_error(m, q))) ** k
    assert plan_success(k, m, p, q) == pytest.approx(expect, rel=1e-13)
    assert plan_success(0, m, p, q) == 1.0
    assert plan_success(k, [1, 3, 5], p, q).shape == (3,)
    assert plan_success(k, 4, p, q, "random") == pytest.approx(
        float(plan_success(k, 3, p, q)), rel=1e-13
    )
    for bad in (-1, 1.5):
        with pytest.raises(InputError):
            plan_success(bad, 3, p, q)
    with pytest.raises(InputError):
        plan_success(3, 3, p, 2.0)


# ------------------------------------------------------------------- plurality
def brute_plurality(m: int, d: int, a: float, tie: str) -> float:
    """Enumerate every vote vector: option 0 is correct (probability a), 1..d-1 wrong."""
    b = (1 - a) / (d - 1)
    total = 0.0
    for votes in itertools.product(range(d), repeat=m):
        prob = math.prod(a if v == 0 else b for v in votes)
        counts = np.bincount(votes, minlength=d)
        top = counts.max()
        winners = np.flatnonzero(counts == top)
        if 0 in winners:
            share = {
                "random": 1 / len(winners),
                "optimistic": 1.0,
                "pessimistic": 1.0 if len(winners) == 1 else 0.0,
            }[tie]
            total += prob * share
    return total


@pytest.mark.parametrize("tie", theory.PLURALITY_TIE_POLICIES)
@pytest.mark.parametrize(
    ("m", "d"), [(1, 3), (2, 3), (3, 3), (4, 4), (5, 3), (6, 4), (7, 3), (5, 5), (4, 6)]
)
def test_plurality_matches_brute_force(m: int, d: int, tie: str) -> None:
    p, q = 0.3, 0.2
    a = float(single_vote_accuracy(d, p, q))
    assert plurality_accuracy(m, d, p, q, tie) == pytest.approx(
        brute_plurality(m, d, a, tie), rel=1e-12
    )


def test_single_vote_accuracy_formula() -> None:
    assert single_vote_accuracy(4, 0.1, 0.2) == pytest.approx(0.9 * 0.8 + 0.02 / 3, rel=1e-14)
    assert single_vote_accuracy(1, 0.5, 0.5) == 1.0
    assert plurality_accuracy(1, 4, 0.1, 0.2) == pytest.approx(0.9 * 0.8 + 0.02 / 3, rel=1e-14)
    assert plurality_accuracy(9, 1, 0.4, 0.4) == 1.0


def test_per_mav_model_by_monte_carlo() -> None:
    """Simulate the literal docs/model.md 3.4 rule (advice, then follow or deviate) and vote."""
    rng = np.random.default_rng(20260114)
    m, d, p, q, n = 5, 4, 0.3, 0.25, 200_000
    correct = 0
    # advice: correct hop 0 w.p. 1-q, else uniform over 1..d-1
    advice_ok = rng.random((n, m)) >= q
    advice = np.where(advice_ok, 0, rng.integers(1, d, size=(n, m)))
    # follow w.p. 1-p, else uniform over the d-1 neighbours other than the advised one
    follow = rng.random((n, m)) >= p
    shift = rng.integers(1, d, size=(n, m))
    vote = np.where(follow, advice, (advice + shift) % d)
    counts = np.stack([(vote == v).sum(axis=1) for v in range(d)], axis=1)
    top = counts.max(axis=1, keepdims=True)
    at_top = counts == top
    # fair draw among the top-voted vertices
    pick_rank = (rng.random(n) * at_top.sum(axis=1)).astype(int)
    correct_rank = np.where(at_top[:, 0], 0, -1)  # vertex 0 is first among the tied
    correct = int(np.sum(correct_rank == pick_rank))
    single = float(np.mean(vote[:, 0] == 0))
    a = float(single_vote_accuracy(d, p, q))
    assert abs(single - a) < 5 * math.sqrt(a * (1 - a) / n)
    theory_acc = float(plurality_accuracy(m, d, p, q))
    rate = correct / n
    assert abs(rate - theory_acc) < 5 * math.sqrt(theory_acc * (1 - theory_acc) / n)


@pytest.mark.parametrize("tie", ["random", "optimistic", "pessimistic"])
@pytest.mark.parametrize("m", [1, 2, 3, 4, 7, 10, 30])
def test_plurality_binary_is_majority(m: int, tie: str) -> None:
    p, q = 0.2, 0.35
    e = p + q - 2 * p * q  # one MAV's error with two candidates
    assert plurality_accuracy(m, 2, p, q, tie) == pytest.approx(
        float(majority_success(m, e, tie)), rel=1e-12
    )


def test_plurality_is_fast_and_vectorised() -> None:
    theory._plurality_win_given_correct.cache_clear()
    start = time.perf_counter()
    value = plurality_accuracy(30, 6, 0.3, 0.3)
    assert time.perf_counter() - start < 1.0
    assert 0.9 < value < 1.0
    grid = plurality_accuracy(np.array([1, 3, 5])[:, None], 4, np.array([0.1, 0.2, 0.3]), 0.1)
    assert grid.shape == (3, 3)
    assert grid[1, 2] == plurality_accuracy(3, 4, 0.3, 0.1)
    with pytest.raises(InputError):
        plurality_accuracy(3, 0, 0.1, 0.1)
    with pytest.raises(InputError):
        plurality_accuracy(3, 3, 0.1, 0.1, tie="legacy_hash")


def test_subnormal_probabilities_do_not_raise() -> None:
    # scipy's binomial pmf overflows internally for p near the smallest floats
    for p in (5e-324, 1e-310, 2.2e-308, 1e-250):
        assert majority_success(4, p) == 1.0
        assert majority_error(1, p) == p
        assert 0.0 <= majority_error(4, p, "random") <= p  # 3 p^2, underflows to 0
        assert plurality_accuracy(5, 3, 1.0, p) <= 1e-200
