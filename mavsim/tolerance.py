"""The tables of ``mavsim theory --table``: Byzantine, correlated and unequal MAVs.

``byzantine``: one row per swarm size m and honest error probability p, the largest number
f of colluding liars (:func:`mavsim.theory_beyond.max_byzantine`) whose majority error
stays within a target, with the error at that f and at f + 1.

``correlation``: one row per m and p, the range of the error correlation rho over which m
MAVs still beat one (:func:`mavsim.theory_beyond.max_correlation`) and how fast the gain
goes: the rho at which half of it is gone (:func:`half_gain_correlation`). See
docs/theory.md, "How fast does correlation kill amplification".

``unequal`` (:func:`unequal_table`): one swarm whose MAV i errs with its own p_i, the plain
majority's error (Poisson-binomial) beside the log-odds weighted vote's (docs/theory.md).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mavsim.errors import InputError

__all__ = [
    "BYZANTINE_COLUMNS",
    "CORRELATION_COLUMNS",
    "MAX_CORRELATION_M",
    "UNEQUAL_COLUMNS",
    "byzantine_table",
    "correlation_table",
    "half_gain_correlation",
    "unequal_table",
]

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


# --------------------------------------------------------------------------- correlation
#: The columns of :func:`correlation_table`, in order.
CORRELATION_COLUMNS: tuple[str, ...] = (
    "m",
    "p",
    "status",
    "rho_min",
    "rho_max",
    "gain_at_zero",
    "rho_half_gain",
)

#: Largest swarm size of :func:`correlation_table`: each probe of rho sums m + 1 terms, and
#: a limit search probes some 400 values of rho.
MAX_CORRELATION_M = 10_000

#: Where :func:`half_gain_correlation` looks for the first crossing: rho = 0 and a grid
#: dense near 0, where large swarms lose their gain first.
_HALF_GAIN_GRID = np.concatenate([[0.0], np.geomspace(1e-6, 1.0, 241)])


def half_gain_correlation(m: int, p: float, tie: str = "optimistic") -> float | None:
    """The smallest error correlation at which m MAVs have lost half their gain.

    The rho where ``g(rho) - 1 = (g(0) - 1) / 2``, with ``g`` the fractional gain
    :func:`mavsim.theory_beyond.correlated_gain`: how fast correlation takes the
    advantage of voting away. ``g(1) = 1``, so a gain ``g(0) > 1`` is always halved
    somewhere in (0, 1); the first sign change on a grid dense near 0 is refined by
    :func:`scipy.optimize.brentq` to about ``1e-12``.

    Parameters
    ----------
    m : int
        Swarm size, >= 1.
    p : float
        Mean error probability of one MAV, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy.

    Returns
    -------
    float or None
        The rho; None when the swarm has no gain to lose (``g(0) <= 1``).

    Examples
    --------
    >>> round(half_gain_correlation(5, 0.1), 4)
    0.2359
    """
    from scipy import optimize

    from mavsim.theory_beyond import correlated_gain

    g0 = float(correlated_gain(m, p, 0.0, tie))
    if not g0 > 1.0:
        return None
    half = 1.0 + (g0 - 1.0) / 2.0
    excess = np.asarray(correlated_gain(m, p, _HALF_GAIN_GRID, tie)) - half
    i = int(np.argmax(excess <= 0.0))  # excess[0] > 0 and excess[-1] = -(g0 - 1)/2 < 0
    lo, hi = float(_HALF_GAIN_GRID[i - 1]), float(_HALF_GAIN_GRID[i])
    return float(
        optimize.brentq(lambda r: float(correlated_gain(m, p, r, tie)) - half, lo, hi, xtol=1e-12)
    )


def correlation_table(
    ms: Sequence[int], ps: Sequence[float], tie: str = "optimistic"
) -> list[dict[str, Any]]:
    """How much error correlation a swarm tolerates, per (m, p).

    Parameters
    ----------
    ms : sequence of int
        Swarm sizes, from 1 to :data:`MAX_CORRELATION_M`.
    ps : sequence of float
        Mean error probabilities of one MAV, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of the vote.

    Returns
    -------
    list of dict
        Rows with the keys of :data:`CORRELATION_COLUMNS`: the
        :class:`~mavsim.theory_beyond.CorrelationTolerance` of the pair (``status``
        ``always``, ``below``, ``between`` or ``never``; ``rho_min`` and ``rho_max`` None
        for ``never``) and :func:`half_gain_correlation`.

    Raises
    ------
    InputError
        A swarm size outside 1..:data:`MAX_CORRELATION_M`.

    Examples
    --------
    >>> row = correlation_table([4], [0.1], "pessimistic")[0]
    >>> row["status"], round(row["rho_max"], 4)
    ('below', 0.2493)
    """
    from mavsim.theory_beyond import max_correlation

    bad = [m for m in ms if not 1 <= m <= MAX_CORRELATION_M]
    if bad:
        raise InputError(
            f"m: {bad[0]} is not a swarm size of the correlation table; give whole numbers "
            f"from 1 to {MAX_CORRELATION_M:,}"
        )
    rows = []
    for m, p in itertools.product(ms, ps):
        t = max_correlation(int(m), float(p), tie)
        rows.append(
            {
                "m": int(m),
                "p": float(p),
                "status": t.status,
                "rho_min": None if math.isnan(t.rho_min) else t.rho_min,
                "rho_max": None if math.isnan(t.rho_max) else t.rho_max,
                "gain_at_zero": t.gain_at_zero,
                "rho_half_gain": half_gain_correlation(int(m), float(p), tie),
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
