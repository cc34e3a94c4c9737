"""Property tests of the closed forms beyond independent, identical, honest MAVs."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mavsim import theory, theory_beyond
from mavsim.theory_beyond import (
    byzantine_majority_error,
    correlated_gain,
    correlated_majority_error,
    correlated_majority_success,
    max_byzantine,
    poisson_binomial_majority_error,
    radio_energy_per_decision_j,
    weighted_vote_error,
)

odd_m = st.integers(min_value=1, max_value=150).map(lambda d: 2 * d + 1)  # >= 3
any_m = st.integers(min_value=1, max_value=300)
prob = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
open_prob = st.floats(min_value=1e-4, max_value=1.0 - 1e-4, allow_nan=False)
below_half = st.floats(min_value=1e-4, max_value=0.5 - 1e-6, allow_nan=False)
rho_st = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
# up to the probe limit of max_correlation: nearer 1, gain - 1 is below the gain's rounding
rho_probe = st.floats(min_value=1e-6, max_value=theory_beyond.RHO_PROBE_MAX, allow_nan=False)
ties = st.sampled_from(theory.TIE_POLICIES)
p_vectors = st.lists(
    st.floats(min_value=0.01, max_value=0.99, allow_nan=False), min_size=1, max_size=9
)

SETTINGS = settings(max_examples=120, deadline=None)


@SETTINGS
@given(m=odd_m, p=below_half, rho=rho_probe)
def test_correlated_odd_swarm_still_beats_one_mav(m: int, p: float, rho: float) -> None:
    # the symmetry theorem of max_correlation: p_m(rho) < p for p < 1/2, rho < 1
    assert correlated_majority_error(m, p, rho) < p
    assert correlated_gain(m, p, rho) > 1.0


@SETTINGS
@given(m=odd_m, p=below_half, r1=rho_st, r2=rho_st)
def test_correlated_error_grows_with_rho(m: int, p: float, r1: float, r2: float) -> None:
    lo, hi = sorted((r1, r2))
    assert (
        correlated_majority_error(m, p, lo)
        <= correlated_majority_error(m, p, hi) * (1 + 1e-9) + 1e-300
    )


@SETTINGS
@given(m=any_m, p=prob, rho=rho_st, tie=ties)
def test_correlated_error_and_success_are_probabilities_summing_to_one(
    m: int, p: float, rho: float, tie: str
) -> None:
    err = correlated_majority_error(m, p, rho, tie)
    suc = correlated_majority_success(m, p, rho, tie)
    assert 0.0 <= err <= 1.0
    assert 0.0 <= suc <= 1.0
    assert abs(err + suc - 1.0) < 1e-12


@SETTINGS
@given(m=odd_m, p=prob, rho=rho_st)
def test_correlated_odd_swarm_is_symmetric_in_p(m: int, p: float, rho: float) -> None:
    err = correlated_majority_error(m, p, rho)
    mirror = correlated_majority_error(m, 1.0 - p, rho)
    assert abs(err + mirror - 1.0) < 1e-12


@SETTINGS
@given(d=st.integers(min_value=1, max_value=100), p=prob, rho=rho_st)
def test_correlated_pessimistic_is_optimistic_mirrored(d: int, p: float, rho: float) -> None:
    m = 2 * d
    pess = correlated_majority_error(m, p, rho, "pessimistic")
    opt = correlated_majority_success(m, 1.0 - p, rho, "optimistic")
    assert abs(pess - opt) < 1e-12


@SETTINGS
@given(d=st.integers(min_value=1, max_value=100), p=prob, rho=rho_st)
def test_correlated_random_ties_equal_the_odd_swarm_below(d: int, p: float, rho: float) -> None:
    even = correlated_majority_error(2 * d, p, rho, "random")
    odd = correlated_majority_error(2 * d - 1, p, rho)
    assert abs(even - odd) <= 1e-12 * max(odd, 1e-300) + 1e-300 or abs(even - odd) < 1e-15


@SETTINGS
@given(p=p_vectors, i=st.integers(min_value=0, max_value=8), bump=open_prob, tie=ties)
def test_poisson_binomial_error_grows_with_any_p_i(
    p: list[float], i: int, bump: float, tie: str
) -> None:
    assume(i < len(p))
    worse = list(p)
    worse[i] = p[i] + (1.0 - p[i]) * bump
    assert (
        poisson_binomial_majority_error(worse, tie)
        >= poisson_binomial_majority_error(p, tie) - 1e-14
    )


@SETTINGS
@given(p=p_vectors, seed=st.integers(min_value=0, max_value=2**32 - 1), tie=ties)
def test_unequal_votes_ignore_the_order_of_the_mavs(p: list[float], seed: int, tie: str) -> None:
    shuffled = list(np.random.default_rng(seed).permutation(p))
    assert (
        abs(
            poisson_binomial_majority_error(p, tie)
            - poisson_binomial_majority_error(shuffled, tie)
        )
        < 1e-13
    )
    assert abs(weighted_vote_error(p, tie) - weighted_vote_error(shuffled, tie)) < 1e-12


@SETTINGS
@given(p=p_vectors)
def test_weighted_never_does_worse_than_the_majority(p: list[float]) -> None:
    # both rules without an oracle at ties (a fair coin): the log-odds rule is Bayes-optimal
    assert weighted_vote_error(p, "random") <= poisson_binomial_majority_error(p, "random") + 1e-13


@SETTINGS
@given(m=any_m, p=prob, tie=ties, data=st.data())
def test_byzantine_error_grows_with_f(m: int, p: float, tie: str, data: st.DataObject) -> None:
    f = data.draw(st.integers(min_value=0, max_value=m - 1))
    assert byzantine_majority_error(m, f + 1, p, tie) >= byzantine_majority_error(m, f, p, tie)


@SETTINGS
@given(m=any_m, p=prob, t1=prob, t2=prob)
def test_max_byzantine_grows_with_the_target(m: int, p: float, t1: float, t2: float) -> None:
    lo, hi = sorted((t1, t2))
    f_lo, f_hi = max_byzantine(m, p, lo), max_byzantine(m, p, hi)
    assert -1 <= f_lo <= f_hi <= m


@SETTINGS
@given(
    m=st.integers(min_value=1, max_value=10_000),
    send=st.floats(min_value=0.0, max_value=1.0),
    receive=st.floats(min_value=0.0, max_value=1.0),
)
def test_radio_energy_grows_quadratically(m: int, send: float, receive: float) -> None:
    total = radio_energy_per_decision_j(m, send, receive)
    per_mav = radio_energy_per_decision_j(m, send, receive, per_mav=True)
    assert abs(total - m * per_mav) <= 1e-12 * max(total, 1.0)
    assert radio_energy_per_decision_j(m + 1, send, receive) >= total
