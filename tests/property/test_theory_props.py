"""Property tests of the structure of the closed forms (Theorem 1 and its companions)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from mavsim import theory
from mavsim.theory import (
    fractional_gain,
    majority_error,
    majority_success,
    plan_success,
    plurality_accuracy,
)

odd_m = st.integers(min_value=1, max_value=2000).map(lambda d: 2 * d + 1)  # >= 3
any_m = st.integers(min_value=1, max_value=3000)
prob = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
below_half = st.floats(min_value=1e-6, max_value=0.5 - 1e-9, allow_nan=False)
ties = st.sampled_from(theory.TIE_POLICIES)

SETTINGS = settings(max_examples=150, deadline=None)


@SETTINGS
@given(m=odd_m, p=below_half)
def test_theorem1_voting_reduces_error_below_half(m: int, p: float) -> None:
    assert majority_error(m, p) < p


@SETTINGS
@given(m=odd_m, p=st.floats(min_value=0.5 + 1e-9, max_value=1.0 - 1e-6))
def test_theorem1_voting_amplifies_error_above_half(m: int, p: float) -> None:
    assert majority_error(m, p) > p


@SETTINGS
@given(d=st.integers(min_value=1, max_value=5000))
def test_odd_swarm_at_one_half_is_a_fair_coin(d: int) -> None:
    assert abs(majority_error(2 * d - 1, 0.5) - 0.5) < 1e-12


@SETTINGS
@given(m=any_m, p1=prob, p2=prob, tie=ties)
def test_monotone_non_decreasing_in_p(m: int, p1: float, p2: float, tie: str) -> None:
    lo, hi = sorted((p1, p2))
    assert majority_error(m, lo, tie) <= majority_error(m, hi, tie) + 1e-15


@SETTINGS
@given(d=st.integers(min_value=1, max_value=2000), p=prob)
def test_random_ties_make_even_equal_to_odd(d: int, p: float) -> None:
    even = majority_error(2 * d, p, "random")
    odd = majority_error(2 * d - 1, p)
    assert abs(even - odd) <= 1e-12 * max(odd, 1e-300) + 1e-300


@SETTINGS
@given(d=st.integers(min_value=1, max_value=500), p=prob)
def test_tie_policies_are_ordered(d: int, p: float) -> None:
    m = 2 * d
    opt, rnd, pes = (majority_error(m, p, t) for t in ("optimistic", "random", "pessimistic"))
    assert opt <= rnd + 1e-15
    assert rnd <= pes + 1e-15
    assert abs(rnd - (opt + pes) / 2) <= 1e-12


@SETTINGS
@given(m=any_m, p=prob, tie=ties)
def test_results_are_probabilities_and_complementary(m: int, p: float, tie: str) -> None:
    err, ok = majority_error(m, p, tie), majority_success(m, p, tie)
    assert 0.0 <= err <= 1.0
    assert 0.0 <= ok <= 1.0
    assert abs(err + ok - 1.0) < 1e-12
    assert fractional_gain(m, p, tie) >= 0.0


@SETTINGS
@given(
    m=st.integers(min_value=1, max_value=200),
    p=prob,
    q=prob,
    k=st.integers(min_value=0, max_value=50),
    tie=ties,
)
def test_plan_success_is_a_probability_decreasing_in_k(
    m: int, p: float, q: float, k: int, tie: str
) -> None:
    s_k, s_k1 = plan_success(k, m, p, q, tie), plan_success(k + 1, m, p, q, tie)
    assert 0.0 <= s_k1 <= s_k <= 1.0


@settings(max_examples=60, deadline=None)
@given(
    m=st.integers(min_value=1, max_value=40),
    p=prob,
    q=prob,
    tie=st.sampled_from(theory.PLURALITY_TIE_POLICIES),
)
def test_plurality_with_two_candidates_is_binary_majority(
    m: int, p: float, q: float, tie: str
) -> None:
    # with d = 2 a MAV errs w.p. 1 - a = p + q - 2pq and plurality is a binary majority
    e = p + q - 2 * p * q
    assert abs(plurality_accuracy(m, 2, p, q, tie) - majority_success(m, e, tie)) < 1e-12


@settings(max_examples=60, deadline=None)
@given(
    m=st.integers(min_value=1, max_value=25),
    d=st.integers(min_value=1, max_value=6),
    p=prob,
    q=prob,
)
def test_plurality_is_a_probability_and_ties_are_ordered(
    m: int, d: int, p: float, q: float
) -> None:
    opt = plurality_accuracy(m, d, p, q, "optimistic")
    rnd = plurality_accuracy(m, d, p, q, "random")
    pes = plurality_accuracy(m, d, p, q, "pessimistic")
    assert 0.0 <= pes <= rnd + 1e-12
    assert rnd <= opt + 1e-12
    assert opt <= 1.0
