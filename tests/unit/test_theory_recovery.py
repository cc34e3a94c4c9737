"""Unit tests of mavsim.theory_recovery against brute-force enumeration in exact rationals."""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction

import pytest

from mavsim import theory
from mavsim.errors import InputError
from mavsim.sim.voting import decide
from mavsim.theory_recovery import backtrack_success, heard_vote_success, quorum_vote_success

F = Fraction


def _enumerate_vote(m: int, p: F, loss: F, quorum: str, tie: str) -> F:
    """P[MAV 0 adopts the correct value], over every reading and delivery pattern.

    Each pattern is decided by the engine's own scalar rule (:func:`decide`); a fair tie
    averages the two halves of the shared coin.
    """
    total = F(0)
    for readings in itertools.product((True, False), repeat=m):
        p_read = F(1)
        for ok in readings:
            p_read *= (1 - p) if ok else p
        for heard in itertools.product((True, False), repeat=m - 1):
            p_heard = F(1)
            for got in heard:
                p_heard *= (1 - loss) if got else loss
            weight = p_read * p_heard
            if weight == 0:
                continue
            values = ["c" if ok else "w" for ok in readings]
            counts: dict[str, int] = {values[0]: 1}
            for got, v in zip(heard, values[1:], strict=True):
                if got:
                    counts[v] = counts.get(v, 0) + 1
            n = sum(counts.values()) if quorum == "heard" else m
            coins = (0.25, 0.75) if tie == "random" else (0.0,)
            for coin in coins:
                chosen = decide(counts, values[0], n, tie_break=tie, correct="c", coin=coin)
                if chosen == "c":
                    total += weight / len(coins)
    return total


@pytest.mark.parametrize("m", [1, 2, 3, 4, 5, 6])
@pytest.mark.parametrize("quorum", ["planned", "alive", "heard"])
@pytest.mark.parametrize("tie", ["optimistic", "random", "own"])
def test_quorum_mixture_equals_enumeration(m: int, quorum: str, tie: str) -> None:
    p, loss = F(1, 5), F(2, 7)
    assert quorum_vote_success(m, p, loss, quorum, tie) == _enumerate_vote(m, p, loss, quorum, tie)


@pytest.mark.parametrize("m", [1, 3, 4, 7])
@pytest.mark.parametrize("quorum", ["planned", "heard"])
def test_everyone_heard_is_the_paper(m: int, quorum: str) -> None:
    p = 0.3
    got = quorum_vote_success(m, p, 0.0, quorum)
    assert got == pytest.approx(theory.majority_success(m, p), abs=1e-15)


def test_nobody_heard_planned_keeps_own_heard_too() -> None:
    """With every message lost each MAV is alone: its own reading under every quorum."""
    for quorum in ("planned", "heard"):
        assert quorum_vote_success(5, F(1, 4), F(1), quorum) == F(3, 4)


def test_heard_repairs_what_planned_loses() -> None:
    """m = 5, p = 0.45, loss 0.5, fair ties: planned falls toward a lone MAV, heard less.

    (With optimistic ties a MAV hearing one vote wins every 1-1 tie, so ``heard`` can
    even beat the full vote; fair ties show the loss itself.)
    """
    planned = quorum_vote_success(5, 0.45, 0.5, "planned", "random")
    heard = quorum_vote_success(5, 0.45, 0.5, "heard", "random")
    assert 0.55 < planned < heard < theory.majority_success(5, 0.45, "random")


def test_float_and_fraction_agree() -> None:
    exact = quorum_vote_success(6, F(3, 10), F(1, 10), "heard", "random")
    assert float(exact) == pytest.approx(quorum_vote_success(6, 0.3, 0.1, "heard", "random"))


# ---------------------------------------------------------------- backtrack
def _enumerate_backtrack(k: int, p: F, q: F, max_retries: int, steps: int) -> tuple[F, F]:
    """The backtrack policy played out with an explicit stack, branching on every draw.

    The group (which truly is where it believes, the graph having no triangle) holds the
    stack of confirmed plan indices and its retries since its last confirmation. Paths
    are followed for at most `steps` decisions; returns ``(success, unresolved)``: the
    exact mass of the paths that reached the target, and of those still flying, so the
    true probability lies in ``[success, success + unresolved]``.
    """

    @functools.cache
    def attempt(stack: tuple[int, ...], retries: int, left: int) -> tuple[F, F]:
        if left == 0:
            return F(0), F(1)
        j = stack[-1]
        win, open_ = F(0), F(0)
        for advice_ok, recog_ok in itertools.product((True, False), repeat=2):
            w = ((1 - q) if advice_ok else q) * ((1 - p) if recog_ok else p)
            if w == 0:
                continue
            if advice_ok and recog_ok:
                if j + 1 == k:
                    win += w
                    continue
                a, u = attempt((*stack, j + 1), 0, left - 2)
            elif retries + 1 <= max_retries:
                a, u = walk_back(stack, retries + 1, left - 2)
            else:
                continue
            win, open_ = win + w * a, open_ + w * u
        return win, open_

    @functools.cache
    def walk_back(stack: tuple[int, ...], retries: int, left: int) -> tuple[F, F]:
        if len(stack) == 1:  # the start: no recognition needed
            return attempt(stack, retries, left)
        if left <= 0:
            return F(0), F(1)
        a1, u1 = attempt(stack, retries, left - 1)
        a2, u2 = walk_back(stack[:-1], retries, left - 1)
        return (1 - p) * a1 + p * a2, (1 - p) * u1 + p * u2

    return attempt((0,), 0, steps)


@pytest.mark.parametrize(("k", "retries"), [(1, 0), (1, 2), (2, 1), (3, 2), (2, 3)])
def test_backtrack_within_the_bounds_of_stack_enumeration(k: int, retries: int) -> None:
    """Exact enumeration of 64 decisions brackets the closed form, within 1e-5."""
    p, q = F(1, 5), F(1, 3)
    exact = backtrack_success(k, p, q, retries)
    low, unresolved = _enumerate_backtrack(k, p, q, retries, steps=64)
    assert low <= exact <= low + unresolved
    assert unresolved < F(1, 10**5)


def test_backtrack_one_segment() -> None:
    """k = 1: the retries alone, 1 - (1 - s)^(R + 1)."""
    p, q = F(1, 5), F(2, 7)
    s = (1 - p) * (1 - q)
    assert backtrack_success(1, p, q, 3) == 1 - (1 - s) ** 4


@pytest.mark.parametrize("k", [1, 2, 5])
def test_backtrack_special_cases(k: int) -> None:
    p, q = F(1, 5), F(2, 5)
    assert backtrack_success(k, p, q, 0) == ((1 - p) * (1 - q)) ** k  # abort
    assert backtrack_success(k, F(0), q, 3) == (1 - q**4) ** k  # no pops: per segment


def test_backtrack_grows_with_retries_and_beats_abort() -> None:
    values = [backtrack_success(6, 0.2, 0.2, r) for r in range(6)]
    assert all(b > a for a, b in itertools.pairwise(values))
    assert values[0] == pytest.approx(0.64**6)


def test_backtrack_long_plans_do_not_recurse() -> None:
    assert 0.0 < backtrack_success(150, 0.01, 0.01, 4) < 1.0


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: heard_vote_success(5, 5, 0.1), "h must be at most"),
        (lambda: heard_vote_success(1, 5, 1.5), "p must be a probability"),
        (lambda: heard_vote_success(1, 5, 0.1, "some"), "quorum must be one of"),
        (lambda: heard_vote_success(1, 5, 0.1, tie="coin"), "tie must be one of"),
        (lambda: quorum_vote_success(0, 0.1, 0.1), "m must be a whole number"),
        (lambda: backtrack_success(0, 0.1, 0.1, 1), "k must be a whole number"),
        (lambda: backtrack_success(2, 0.1, 0.1, -1), "max_retries must be"),
    ],
)
def test_bad_input(call: object, needle: str) -> None:
    with pytest.raises(InputError, match=needle):
        call()  # type: ignore[operator]
