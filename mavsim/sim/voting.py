"""Algorithms 1 and 2 of Barbeau et al. (2021) and the tie policies, as pure functions.

A MAV decides from the readings it holds (its own plus those it received over the radio):

``majority`` (Algorithms 1-2)
    a value backed by at least ``ceil(n/2)`` votes is adopted, where ``n`` is the quorum
    base (the planned swarm size, or the MAVs still alive); if no value reaches it, the
    MAV follows its own reading. Two values can both reach the threshold only for even
    ``n`` with ``n/2`` votes each: an exact tie, settled by the tie policy.
``plurality`` (the original Java rule)
    the most voted value is adopted; several values with the top count are a tie.
``weighted`` (known accuracies)
    the value whose voters' log-odds ``log((1 - p_i)/p_i)`` sum highest is adopted
    (:class:`mavsim.sim.rules.Weighted`); equal sums are a tie.

Tie policies (``decision.tie_break``):

``optimistic``
    a tie that includes the correct value goes to the correct value (what the paper's
    formula assumes); a tie among wrong values only is settled by the shared coin;
``random``
    a fair draw among the tied values with a coin ``u`` in [0, 1) shared by the deciding
    group (from the ``ties`` stream), so every MAV that sees the same tie picks the same
    value;
``lowest_id``
    the tied value with the smallest id (string order of landmark ids);
``own``
    the MAV keeps its own reading (if its reading is not among the tied values, the shared
    coin decides among them).

The functions never draw random numbers: the caller passes the coin. The rules and the
policies themselves live in the registry :mod:`mavsim.sim.rules`, next to their vectorised
forms; this module is their scalar face for the paper model's engine.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from mavsim.errors import InputError
from mavsim.names import DECISION_RULES
from mavsim.sim.rules import (
    Weight,
    get_rule,
    get_tie_policy,
    majority_threshold,
    tie_policies_for,
)

__all__ = [
    "RULES",
    "TIE_BREAKS",
    "break_tie",
    "decide",
    "group_correct",
    "majority_threshold",
    "tally",
]

#: Decision rules understood by :func:`decide`.
RULES: tuple[str, ...] = DECISION_RULES

#: Tie policies understood by :func:`break_tie`: those of the paper model
#: (``legacy_hash`` belongs to the ``mavsim-java`` model, :mod:`mavsim.models.java.des`).
TIE_BREAKS: tuple[str, ...] = tie_policies_for("paper")


def tally(readings: Iterable[str]) -> dict[str, int]:
    """Count the votes for each value.

    Examples
    --------
    >>> tally(["a", "b", "a"])
    {'a': 2, 'b': 1}
    """
    counts: dict[str, int] = {}
    for r in readings:
        counts[r] = counts.get(r, 0) + 1
    return counts


def break_tie(
    tied: Sequence[str], *, tie_break: str, own: str, correct: str | None, coin: float
) -> str:
    """Settle an exact tie among ``tied`` values.

    Parameters
    ----------
    tied : sequence of str
        The tied values (at least two), in any order.
    tie_break : {"optimistic", "random", "lowest_id", "own"}
        The policy (see the module docstring).
    own : str
        The deciding MAV's own reading.
    correct : str or None
        The correct value (used by ``optimistic`` only; the engine knows the truth, the
        MAV does not: this policy models the paper's accounting, not a MAV's behaviour).
    coin : float
        A uniform number in [0, 1) shared by the group, for a fair draw.

    Returns
    -------
    str
        The chosen value.
    """
    try:
        policy = get_tie_policy(tie_break)
    except InputError:
        raise ValueError(
            f"unknown tie policy {tie_break!r}; allowed: {', '.join(TIE_BREAKS)}"
        ) from None
    return policy.settle(tied, own=own, correct=correct, coin=lambda: coin)


def decide(
    counts: Mapping[str, int],
    own: str,
    n: int,
    *,
    rule: str = "majority",
    tie_break: str = "optimistic",
    correct: str | None = None,
    coin: float = 0.0,
    weights: Mapping[str, Weight] | None = None,
) -> str:
    """The value one MAV adopts from the votes it holds (Algorithms 1-2).

    Parameters
    ----------
    counts : mapping of str to int
        Votes per value that this MAV holds, its own reading included.
    own : str
        Its own reading.
    n : int
        Quorum base for the majority rule: the planned swarm size or the MAVs alive.
    rule : {"majority", "plurality", "weighted"}
        Decision rule.
    tie_break : str
        Tie policy, see :func:`break_tie`.
    correct : str or None
        The correct value (for the ``optimistic`` policy).
    coin : float
        Shared uniform coin in [0, 1) for fair draws.
    weights : mapping of str to (int, float), optional
        The summed :func:`mavsim.sim.rules.vote_weight` of each value's voters (the
        ``weighted`` rule needs them).

    Returns
    -------
    str
        The adopted value.

    Examples
    --------
    >>> decide({"N": 2, "S": 1}, "S", 3)
    'N'
    >>> decide({"N": 1, "S": 1, "E": 1}, "E", 3)  # no value reaches ceil(3/2) = 2
    'E'
    >>> decide({"N": 2, "S": 2}, "S", 4, correct="N")  # optimistic tie
    'N'
    """
    try:
        decision_rule = get_rule(rule)
    except InputError:
        raise ValueError(f"unknown decision rule {rule!r}; allowed: {', '.join(RULES)}") from None
    # only a weighted rule takes the weights (a rule of the registry may predate them)
    winners = (
        decision_rule.winners(counts, n, weights)
        if decision_rule.weighted
        else decision_rule.winners(counts, n)
    )
    if not winners:
        return own
    if len(winners) == 1:
        return winners[0]
    return break_tie(winners, tie_break=tie_break, own=own, correct=correct, coin=coin)


def group_correct(chosen: Iterable[str], correct: str) -> bool:
    """Whether a group decision counts as correct (the records' contract).

    A group decision of ``n`` deciding MAVs is correct iff at least ``ceil(n/2)`` of them
    end up on the correct value.

    Examples
    --------
    >>> group_correct(["N", "N", "S"], "N"), group_correct(["N", "S", "S"], "N")
    (True, False)
    >>> group_correct(["N", "S"], "N")  # 1 of 2 reaches ceil(2/2) = 1
    True
    """
    values = list(chosen)
    if not values:
        raise ValueError("a group decision needs at least one deciding MAV")
    return sum(1 for v in values if v == correct) >= majority_threshold(len(values))
