"""The ``mavsim-java`` model's closed form: the exact accuracy of one plurality round."""

from __future__ import annotations

import functools
import math

__all__ = ["THEORY_TIES", "plurality_theory"]

#: Tie policies of the model with an exact plurality accuracy (mavsim.theory).
THEORY_TIES: tuple[str, ...] = ("random", "optimistic")


@functools.lru_cache(maxsize=4096)
def plurality_theory(m: int, degree: int, p: float, q: float, tie: str) -> float:
    """The exact accuracy of one landmark round (``mavsim.theory.plurality_accuracy``).

    Parameters
    ----------
    m : int
        Voting MAVs.
    degree : int
        Degree of the landmark (candidate next hops).
    p, q : float
        Recognition and advice error.
    tie : str
        The scenario's tie policy.

    Returns
    -------
    float
        The accuracy; NaN for tie policies without a closed form (``lowest_id``,
        ``legacy_hash``), 1 at degree 1.
    """
    if tie not in THEORY_TIES:
        return math.nan
    from mavsim.theory import plurality_accuracy

    return float(plurality_accuracy(m, degree, p, q, tie))
