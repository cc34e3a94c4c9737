"""Vectorised vote kernels shared by the models' fast engines (docs/model.md 3.3).

Counting the votes of many groups at once (:func:`vote_counts`), what each group decides
once its rule and tie policy have spoken (:func:`choose_values`, :func:`settle_groups`),
and mapping one uniform to a wrong reading (:func:`_wrong_value`). Pure numpy; the
scalar forms are :mod:`mavsim.sim.voting` and :mod:`mavsim.sim.rules`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError
from mavsim.sim.rules import TieGroups, TiePolicy, get_rule, get_tie_policy

__all__ = [
    "BoolArray",
    "FloatArray",
    "IntArray",
    "choose_values",
    "row_counts",
    "settle_groups",
    "vote_counts",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def vote_counts(values: IntArray, n_values: int, mask: BoolArray | None = None) -> IntArray:
    """Count the votes of every row.

    Parameters
    ----------
    values : ndarray of int, shape (G, m)
        Vote of MAV j of group g, in ``[0, n_values)``.
    n_values : int
        Number of distinct values.
    mask : ndarray of bool, shape (G, m), optional
        Which entries vote (MAVs outside the group do not).

    Returns
    -------
    ndarray of int, shape (G, n_values)
        ``counts[g, v]`` = number of voting MAVs of group g that voted ``v``.
    """
    g = values.shape[0]
    flat = values + (np.arange(g, dtype=np.int64) * n_values)[:, None]
    if mask is None:
        counts = np.bincount(flat.ravel(), minlength=g * n_values)
    else:
        counts = np.bincount(flat[mask], minlength=g * n_values)
    return counts.reshape(g, n_values)


def row_counts(x: BoolArray) -> IntArray:
    """``x.sum(axis=1)`` of a 2-D bool array, as int64.

    Summed as bytes by ``einsum`` where a row cannot overflow one (fewer than 256
    columns): four times faster than numpy's bool sum, which casts every entry first.
    """
    if x.ndim == 2 and x.shape[1] < 256:
        return np.einsum("ij->i", x.view(np.uint8)).astype(np.int64)
    return np.asarray(x.sum(axis=1), dtype=np.int64)


def _small_counts(values: NDArray[Any], n_values: int, mask: BoolArray) -> IntArray:
    """:func:`vote_counts` by one comparison per value: faster for a few values."""
    if n_values > 4:
        return vote_counts(values.astype(np.int64), n_values, mask)
    return np.stack([row_counts((values == v) & mask) for v in range(n_values)], axis=1)


def choose_values(
    counts: IntArray,
    threshold: IntArray | None,
    tie: str,
    tie_draw: Callable[[IntArray], FloatArray],
    correct: IntArray,
    order: IntArray | None = None,
) -> tuple[IntArray, BoolArray]:
    """What each group decides (Algorithms 1-2 and the tie policies of mavsim.sim.voting).

    Parameters
    ----------
    counts : ndarray of int, shape (G, D)
        Votes per value (from :func:`vote_counts`).
    threshold : ndarray of int, shape (G,), or None
        Majority rule: a value needs at least this many votes (``ceil(n/2)`` of the
        quorum base). ``None``: plurality rule (the most voted value wins).
    tie : {"optimistic", "random", "lowest_id", "own"}
        Several values qualify (majority: two values with ``n/2`` votes each;
        plurality: equal top counts): the correct value if it is among them, else a
        uniform pick (``optimistic``); a uniform pick (``random``, a coin shared by the
        group); the value of lowest id (``lowest_id``, see `order`); each MAV keeps its
        own reading if it is among the tied values, the others take the uniform pick
        (``own``).
    tie_draw : callable
        ``tie_draw(rows)`` returns one uniform in [0, 1) for each tied group ``rows``
        (indices into `counts`); called only when a uniform pick is needed, so a
        replication's tie stream advances only at its own ties.
    correct : ndarray of int, shape (G,)
        The correct value of each group (for ``optimistic``).
    order : ndarray of int, shape (G, D), optional
        Rank of each value's id (``lowest_id``); default: the value itself.

    Returns
    -------
    chosen : ndarray of int, shape (G,)
        The value adopted by the group's MAVs that do not keep their own reading (-1
        where all of them keep it).
    keep_own : ndarray of bool, shape (G, D)
        ``keep_own[g, v]``: the MAVs of group g that read ``v`` keep it (every value
        under the majority rule when none qualifies; the tied values of an ``own`` tie).
        A MAV ends on ``v if keep_own[g, v] else chosen[g]``.
    """
    qualify = (
        get_rule("plurality").qualify_many(counts, counts.sum(axis=1))
        if threshold is None
        else (counts >= threshold[:, None]) & (counts > 0)
    )
    return settle_groups(qualify, counts, get_tie_policy(tie), tie_draw, correct, order)


def settle_groups(
    qualify: BoolArray,
    counts: IntArray,
    policy: TiePolicy,
    tie_draw: Callable[[IntArray], FloatArray],
    correct: IntArray,
    order: IntArray | None = None,
) -> tuple[IntArray, BoolArray]:
    """What each group decides once its rule has said which values qualify.

    Parameters
    ----------
    qualify : ndarray of bool, shape (G, D)
        The qualifying values (:meth:`mavsim.sim.rules.DecisionRule.qualify_many`).
    counts, tie_draw, correct, order
        As in :func:`choose_values`.
    policy : TiePolicy
        Settles the groups where several values qualify (its vectorised form).

    Returns
    -------
    chosen, keep_own
        As in :func:`choose_values`.
    """
    n_q = row_counts(qualify)
    chosen = np.where(n_q >= 1, np.argmax(qualify, axis=1), -1).astype(np.int64)
    keep_own = np.zeros(counts.shape, dtype=bool)
    keep_own[n_q == 0] = True
    ti = np.flatnonzero(n_q >= 2)
    if ti.size == 0:
        return chosen, keep_own
    if not policy.vectorised:
        raise EngineError(
            f"decision.tie_break {policy.name} has no vectorised implementation (fast needs one)"
        )
    ties = TieGroups(
        qualify=qualify[ti],
        n_tied=n_q[ti],
        counts=counts[ti],
        correct=correct[ti],
        draw=lambda rows: tie_draw(ti[rows]),
        order=None if order is None else order[ti],
    )
    pick, keep_t = policy.settle_many(ties)
    chosen[ti] = pick
    if keep_t is not None:
        keep_own[ti] = keep_t
    return chosen, keep_own


def _wrong_value(u: FloatArray, prob: float | FloatArray, n_alt: IntArray) -> IntArray:
    """Map a uniform below `prob` to one of `n_alt` wrong values ``1..n_alt``.

    ``u / prob`` is uniform on [0, 1) given ``u < prob``, so one uniform decides both
    whether a reading is wrong and which wrong value it takes. `prob` may be an array
    broadcast against `u` (one error probability per decision, correlated errors).
    """
    if np.ndim(prob) == 0:
        frac = u / prob if prob > 0 else np.zeros_like(u)
    else:
        prob_a = np.asarray(prob)
        frac = np.divide(u, prob_a, out=np.zeros_like(u), where=prob_a > 0)
    return 1 + np.minimum((frac * n_alt).astype(np.int64), np.maximum(n_alt - 1, 0))
