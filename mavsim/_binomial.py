"""The binomial tails that every closed form of mavsim builds on (docs/model.md 5).

Argument checks, the stable binomial pmf and the two small tails of a vote (error and
success, never ``1 - x``), and the fractional gain of voting. :mod:`mavsim.theory` and
:mod:`mavsim.theory_beyond` both import from here, so neither imports the other's
internals.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import special, stats

from mavsim.errors import InputError

#: Tie policies understood by the binary-vote functions.
TIE_POLICIES: tuple[str, ...] = ("optimistic", "random", "pessimistic")


# ----------------------------------------------------------------------------- checks
def _as_m(m: Any, name: str = "m") -> np.ndarray:
    """Swarm sizes as an integer array; every value a whole number >= 1."""
    arr = np.asarray(m)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"{name} must be a whole number >= 1, got {m!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr != np.floor(arr)) or np.any(arr < 1):
        raise InputError(f"{name} must be a whole number >= 1, got {m!r}")
    return arr.astype(np.int64)


def _as_prob(p: Any, name: str) -> np.ndarray:
    """Probabilities as a float array; every value in [0, 1]."""
    try:
        arr = np.asarray(p, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a probability in [0, 1], got {p!r}") from None
    if np.any(np.isnan(arr)) or np.any(arr < 0.0) or np.any(arr > 1.0):
        raise InputError(f"{name} must be a probability in [0, 1], got {p!r}")
    return arr


def _check_tie(tie: str, allowed: tuple[str, ...] = TIE_POLICIES) -> None:
    if tie not in allowed:
        raise InputError(f"tie must be one of {', '.join(allowed)}; got {tie!r}")


def _out(x: np.ndarray) -> float | np.ndarray:
    """A float for 0-d results, else the array."""
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


# ------------------------------------------------------------------- binary majority
#: Below this p, Boost's binomial pmf (``ibeta_derivative``) overflows internally.
_TINY_P = 1e-200


def _binom_pmf(k: Any, n: Any, p: Any) -> np.ndarray:
    """``P[Binomial(n, p) = k]``, also for subnormal ``p``.

    scipy's pmf is accurate but raises ``OverflowError`` for ``p`` near the smallest
    floats; there the log form ``log C(n, k) + k log p + (n - k) log1p(-p)`` is exact
    enough (the value is below ``1e-200`` unless ``k = 0``, where it is ``(1-p)^n``).
    """
    k, n, p = np.broadcast_arrays(np.asarray(k), np.asarray(n), np.asarray(p, dtype=float))
    tiny = p < _TINY_P
    out = np.empty(p.shape, dtype=float)
    regular = ~tiny
    if np.any(regular):
        out[regular] = stats.binom.pmf(k[regular], n[regular], p[regular])
    if np.any(tiny):
        kt, nt, pt = k[tiny], n[tiny], p[tiny]
        log_c = special.gammaln(nt + 1) - special.gammaln(kt + 1) - special.gammaln(nt - kt + 1)
        logv = log_c + special.xlogy(kt, pt) + special.xlog1py(nt - kt, -pt)
        out[tiny] = np.where((kt >= 0) & (kt <= nt), np.exp(logv), 0.0)
    return out


#: Below this, Boost's incomplete beta (scipy's binomial sf and cdf) loses digits: about
#: 1e-4 relative at 1e-294 (m = 51, p = 1.4e-12), against 1e-15 above 1e-270.
_DEEP_TAIL = 1e-270


def _deep_tail(tail: np.ndarray, k: np.ndarray, n: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``tail`` = ``P[Binomial(n, p) >= k]``, recomputed where it is below :data:`_DEEP_TAIL`.

    There ``k`` lies far above the mean, so the tail is ``pmf(k)`` times a fast series:
    term ``i + 1`` is term ``i`` times ``(n - j) / (j + 1) * p / (1 - p)``, ``j = k + i``,
    a ratio below 1 that only falls. Each term is exact to rounding, so the sum is too.
    """
    # below _TINY_P only k = 1 leaves a float (p^2 underflows), which scipy gets right
    deep = (tail < _DEEP_TAIL) & (k <= n) & (p >= _TINY_P)
    if not np.any(deep):
        return tail
    kd, nd, pd = (np.asarray(a, dtype=float)[deep] for a in (k, n, p))
    odds = pd / (1.0 - pd)
    term, total, j = np.ones_like(pd), np.ones_like(pd), kd.copy()
    for _ in range(10_000):  # converges in tens of terms: the ratio is tiny this deep
        term = term * np.where(j < nd, (nd - j) / (j + 1.0), 0.0) * odds
        total += term
        j += 1.0
        if not np.any(term > 1e-17 * total):
            break
    out = np.array(tail, dtype=float, copy=True)
    out[deep] = _binom_pmf(kd, nd, pd) * total
    return out


def _tails(m: np.ndarray, p: np.ndarray, tie: str) -> tuple[np.ndarray, np.ndarray]:
    """(error, success) of a majority vote, each computed as a direct tail.

    ``W ~ Binomial(m, p)`` wrong votes. The vote is correct for ``W < m/2``, wrong for
    ``W > m/2``; ``W = m/2`` (even m) is settled by ``tie``.
    """
    m, p = np.broadcast_arrays(m, p)
    half = m // 2  # W = half is a tie iff m is even
    even = (m % 2) == 0
    # W <= lo: surely correct; W >= hi: surely wrong
    lo = np.where(even, half - 1, half)
    hi = half + 1
    sure_wrong = _deep_tail(stats.binom.sf(hi - 1, m, p), hi, m, p)  # P[W >= hi]
    # P[W <= lo] = P[Binomial(m, 1 - p) >= m - lo]
    sure_right = _deep_tail(stats.binom.cdf(lo, m, p), m - lo, m, 1.0 - p)
    tie_mass = np.where(even, _binom_pmf(half, m, p), 0.0)
    w_right = {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}[tie]
    error = sure_wrong + (1.0 - w_right) * tie_mass
    success = sure_right + w_right * tie_mass
    return np.clip(error, 0.0, 1.0), np.clip(success, 0.0, 1.0)


def fractional_gain(m: Any, p: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Fractional gain ``(1 - p_m) / (1 - p)`` of voting over a single MAV.

    Parameters
    ----------
    m, p, tie
        As in :func:`majority_error`.

    Returns
    -------
    float or ndarray
        The gain; > 1 means the swarm decides better than one MAV. At ``p = 1`` the value
        is the limit ``p -> 1``: ``m`` times the chance that a single correct vote out of
        ``m`` wins (1 for ``m = 1``; 2, 1 or 0 for ``m = 2`` under optimistic, random,
        pessimistic ties; 0 for ``m >= 3``).
    """
    _check_tie(tie)
    m_arr, p_arr = np.broadcast_arrays(_as_m(m), _as_prob(p, "p"))
    success = _tails(m_arr, p_arr, tie)[1]
    one_minus_p = 1.0 - p_arr
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = success / one_minus_p
    # p -> 1: success ~ m (1-p) * P[one correct vote of m wins]
    w_one = np.select(
        [m_arr == 1, m_arr == 2],
        [1.0, {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}[tie]],
        default=0.0,
    )
    gain = np.where(one_minus_p == 0.0, m_arr * w_one, gain)
    return _out(gain)
