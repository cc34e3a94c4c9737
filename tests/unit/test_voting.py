"""Algorithms 1-2 and the tie policies (mavsim.sim.voting), checked exhaustively.

The decision of a swarm that hears every vote is enumerated over every pattern of correct
and wrong readings; the exact probability of a wrong group decision must equal the closed
form of mavsim.theory for each tie policy.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import pytest

from mavsim import theory
from mavsim.sim.voting import (
    break_tie,
    decide,
    group_correct,
    majority_threshold,
    tally,
)


def test_threshold_is_ceil_half() -> None:
    assert [majority_threshold(n) for n in range(1, 9)] == [1, 1, 2, 2, 3, 3, 4, 4]
    with pytest.raises(ValueError, match="quorum"):
        majority_threshold(0)


def test_tally_counts_in_first_seen_order() -> None:
    assert tally(["b", "a", "b", "c", "b"]) == {"b": 3, "a": 1, "c": 1}
    assert list(tally(["b", "a", "b"])) == ["b", "a"]
    assert tally([]) == {}


def test_majority_adopts_value_reaching_threshold() -> None:
    assert decide({"N": 3, "S": 2}, "S", 5) == "N"
    assert decide({"N": 2, "S": 3}, "N", 5) == "S"
    # fewer votes heard than the planned size: threshold stays ceil(5/2) = 3
    assert decide({"N": 2}, "N", 5) == "N"  # own reading (no value reaches 3)
    assert decide({"N": 2, "S": 1}, "S", 5) == "S"


def test_majority_without_winner_follows_own_reading() -> None:
    counts = {"a": 2, "b": 2, "c": 1}
    assert decide(counts, "c", 5) == "c"
    assert decide(counts, "a", 5) == "a"


def test_plurality_adopts_most_voted() -> None:
    counts = {"a": 2, "b": 1, "c": 1, "d": 1}
    assert decide(counts, "d", 5, rule="plurality") == "a"
    # no majority of ceil(5/2) = 3, but plurality still moves everyone to "a"
    assert decide(counts, "d", 5, rule="majority") == "d"


@pytest.mark.parametrize(
    ("policy", "own", "coin", "expected"),
    [
        ("optimistic", "S", 0.9, "N"),  # the correct value wins the tie
        ("lowest_id", "S", 0.9, "N"),  # "N" < "S"
        ("own", "S", 0.0, "S"),
        ("own", "N", 0.9, "N"),
        ("random", "S", 0.0, "N"),  # coin < 1/2 -> first in sorted order
        ("random", "S", 0.49, "N"),
        ("random", "S", 0.5, "S"),
        ("random", "N", 0.99, "S"),
    ],
)
def test_tie_policies(policy: str, own: str, coin: float, expected: str) -> None:
    counts = {"S": 2, "N": 2}
    assert decide(counts, own, 4, tie_break=policy, correct="N", coin=coin) == expected


def test_optimistic_tie_among_wrong_values_uses_the_coin() -> None:
    tied = ["b", "c"]
    assert break_tie(tied, tie_break="optimistic", own="b", correct="a", coin=0.2) == "b"
    assert break_tie(tied, tie_break="optimistic", own="b", correct="a", coin=0.7) == "c"


def test_own_tie_when_own_not_tied_uses_the_coin() -> None:
    tied = ["b", "c", "d"]
    assert break_tie(tied, tie_break="own", own="a", correct=None, coin=0.99) == "d"


def test_unknown_rule_and_policy_raise() -> None:
    with pytest.raises(ValueError, match="rule"):
        decide({"a": 1}, "a", 1, rule="borda")
    with pytest.raises(ValueError, match="tie policy"):
        break_tie(["a", "b"], tie_break="coinflip", own="a", correct="a", coin=0.0)


def test_group_correct_is_ceil_half_of_deciders() -> None:
    assert group_correct(["N"] * 3 + ["S"] * 2, "N")
    assert not group_correct(["N"] * 2 + ["S"] * 3, "N")
    assert group_correct(["N", "N", "S", "S"], "N")  # 2 >= ceil(4/2)
    assert not group_correct(["N", "S", "S", "S"], "N")
    with pytest.raises(ValueError, match="at least one"):
        group_correct([], "N")


def _exact_group_error(m: int, p: Fraction, tie: str) -> Fraction:
    """P[wrong group decision] over all 2^m reading patterns, both coin outcomes."""
    total = Fraction(0)
    for pattern in itertools.product((0, 1), repeat=m):  # 1 = wrong reading
        wrong = sum(pattern)
        prob = p**wrong * (1 - p) ** (m - wrong)
        readings = ["S" if w else "N" for w in pattern]
        counts = tally(readings)
        for coin, weight in ((0.25, Fraction(1, 2)), (0.75, Fraction(1, 2))):
            chosen = [
                decide(counts, r, m, tie_break=tie, correct="N", coin=coin) for r in readings
            ]
            if not group_correct(chosen, "N"):
                total += prob * weight
    return total


@pytest.mark.parametrize("m", range(1, 9))
@pytest.mark.parametrize("tie", ["optimistic", "random"])
def test_enumeration_matches_majority_error(m: int, tie: str) -> None:
    for p in (Fraction(1, 10), Fraction(3, 10), Fraction(1, 2)):
        exact = _exact_group_error(m, p, tie)
        assert float(exact) == pytest.approx(
            theory.majority_error(m, float(p), tie), rel=1e-12, abs=1e-15
        )


def test_random_ties_make_even_m_equal_odd_m_minus_one() -> None:
    p = Fraction(1, 5)
    for m in (2, 4, 6):
        assert _exact_group_error(m, p, "random") == _exact_group_error(m - 1, p, "optimistic")


def test_own_ties_count_as_correct_at_group_level() -> None:
    # Under "own" each MAV keeps its reading; half the group on the correct value is a
    # correct group decision (ceil(n/2) of n), so even m behaves like optimistic.
    p = Fraction(3, 10)
    for m in (2, 4):
        assert _exact_group_error(m, p, "own") == _exact_group_error(m, p, "optimistic")
