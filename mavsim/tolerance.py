"""The tables of ``mavsim theory`` beyond the paper: Byzantine and unequal MAVs.

``--table byzantine`` (:func:`byzantine_table`): one row per swarm size m and honest error
probability p, the largest number f of colluding liars
(:func:`mavsim.theory_beyond.max_byzantine`) whose majority error stays within a target,
with the error at that f and at f + 1. ``--table unequal`` (:func:`unequal_table`): one
swarm whose MAV i errs with its own p_i, the plain majority's error (Poisson-binomial)
beside the log-odds weighted vote's (docs/theory.md).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

from mavsim.errors import InputError

__all__ = ["BYZANTINE_COLUMNS", "UNEQUAL_COLUMNS", "byzantine_table", "unequal_table"]

#: The columns of :func:`byzantine_table`, in order.
BYZANTINE_COLUMNS: tuple[str, ...] = (
    "m",
    "p",
    "target",
    "max_byzantine",
    "majority_error_at_max",
    "majority_error_one_more",
)


def byzantine_table(
    ms: Sequence[int], ps: Sequence[float], target: float, tie: str = "optimistic"
) -> list[dict[str, Any]]:
    """The largest tolerated number of Byzantine MAVs per (m, p).

    Parameters
    ----------
    ms : sequence of int
        Swarm sizes, >= 1.
    ps : sequence of float
        Error probabilities of one honest MAV, in [0, 1].
    target : float
        Largest acceptable majority error, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of the vote.

    Returns
    -------
    list of dict
        Rows with the keys of :data:`BYZANTINE_COLUMNS`. ``max_byzantine`` is None (and
        so is the error at it) when even an honest swarm misses the target;
        ``majority_error_one_more`` is None when f + 1 > m.

    Raises
    ------
    InputError
        A target outside [0, 1].

    Examples
    --------
    >>> row = byzantine_table([5], [0.1], 0.1)[0]
    >>> row["max_byzantine"], round(row["majority_error_at_max"], 4)
    (1, 0.0523)
    """
    from mavsim.theory_beyond import byzantine_majority_error, max_byzantine

    if not 0.0 <= target <= 1.0:
        raise InputError(f"target: {target:g} is not a probability; give a value in [0, 1]")
    rows = []
    for m, p in itertools.product(ms, ps):
        f = int(max_byzantine(m, p, target, tie))
        at = float(byzantine_majority_error(m, f, p, tie)) if f >= 0 else None
        nxt = float(byzantine_majority_error(m, f + 1, p, tie)) if f + 1 <= m else None
        rows.append(
            {
                "m": int(m),
                "p": float(p),
                "target": float(target),
                "max_byzantine": f if f >= 0 else None,
                "majority_error_at_max": at,
                "majority_error_one_more": nxt,
            }
        )
    return rows


#: The columns of :func:`unequal_table`, in order.
UNEQUAL_COLUMNS: tuple[str, ...] = (
    "m",
    "p_mean",
    "majority_error",
    "weighted_error",
    "equal_p_majority_error",
)


def unequal_table(p: Sequence[float], tie: str = "optimistic") -> list[dict[str, Any]]:
    """Majority against weighted vote for MAVs with known, unequal error probabilities.

    Parameters
    ----------
    p : sequence of float
        The error probability of each MAV, in [0, 1] (one per MAV).
    tie : {"optimistic", "random", "pessimistic"}
        How a tie (an even split, or equal weighted sums) is settled.

    Returns
    -------
    list of dict
        One row with the keys of :data:`UNEQUAL_COLUMNS`: the swarm size, the mean
        ``p_i``, the majority error (:func:`mavsim.theory_beyond.
        poisson_binomial_majority_error`), the weighted vote's
        (:func:`mavsim.theory_beyond.weighted_vote_error`) and, for contrast, the majority
        error of ``m`` MAVs that all err with the mean.

    Examples
    --------
    >>> row = unequal_table([0.1, 0.2, 0.3])[0]
    >>> round(row["majority_error"], 4), round(row["weighted_error"], 4)
    (0.098, 0.098)
    """
    from mavsim.theory import majority_error
    from mavsim.theory_beyond import poisson_binomial_majority_error, weighted_vote_error

    m = len(p)
    mean = sum(p) / m if m else 0.0
    return [
        {
            "m": m,
            "p_mean": mean,
            "majority_error": float(poisson_binomial_majority_error(list(p), tie)),
            "weighted_error": float(weighted_vote_error(list(p), tie)),
            "equal_p_majority_error": float(majority_error(m, mean, tie)),
        }
    ]
