"""Closed forms beyond independent, identical, honest MAVs (docs/theory.md, "Beyond").

(Over 800 lines on purpose: four families of closed forms that share their tails, checks
and tie rules; each family is one section.)

The paper's amplification assumes that the ``m`` MAVs err independently with one common
probability and that all of them are honest. This module drops each assumption in turn
and keeps the theory exact:

Correlated errors
    At each decision the group draws a common error probability ``pi ~ Beta(a, b)`` with
    mean ``p`` and intra-class correlation ``rho = 1/(a + b + 1)``; each MAV then errs
    independently with probability ``pi``. The number of wrong MAVs is beta-binomial.
    ``rho = 0`` is the binomial of :mod:`mavsim.theory`, ``rho = 1`` makes the whole swarm
    err together (the majority error is ``p``).
Unequal MAVs
    MAV ``i`` errs with its own ``p_i``: the number of wrong MAVs is Poisson-binomial
    (:func:`poisson_binomial_majority_error`). With known accuracies the optimal rule
    weighs each vote by its log-odds ``log((1-p_i)/p_i)`` (:func:`weighted_vote_error`).
Byzantine MAVs
    ``f`` of the ``m`` MAVs broadcast a wrong value (:func:`byzantine_majority_error`).
Radio energy
    Every MAV broadcasts its reading to the ``m - 1`` others at each decision
    (:func:`messages_per_decision`, :func:`radio_energy_per_decision_j`); the swarm
    size beyond which that m² outgrows what voting saves in failed missions
    (:func:`radio_crossover`).

The tie policies are those of :mod:`mavsim.theory` (``optimistic``, ``random``,
``pessimistic``). Every function is pure, accepts scalars or numpy arrays that broadcast
together (the per-MAV probabilities of the unequal-MAV functions run along the last
axis), returns a ``float`` for scalar input and raises :class:`mavsim.errors.InputError`
on out-of-range input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, special, stats

from mavsim._binomial import (
    _as_m,
    _as_prob,
    _binom_pmf,
    _check_tie,
    _out,
    _tails,
    fractional_gain,
)
from mavsim.errors import InputError

__all__ = [
    "BYZANTINE_STRATEGIES",
    "CorrelationTolerance",
    "RadioCrossover",
    "RadioMessages",
    "byzantine_majority_error",
    "byzantine_majority_success",
    "byzantine_plan_success",
    "correlated_error_floor",
    "correlated_gain",
    "correlated_majority_error",
    "correlated_majority_success",
    "correlated_plan_success",
    "energy_per_success_j",
    "max_byzantine",
    "max_correlation",
    "messages_per_decision",
    "poisson_binomial_majority_error",
    "poisson_binomial_majority_success",
    "poisson_binomial_pmf",
    "radio_crossover",
    "radio_energy_per_decision_j",
    "weighted_vote_error",
    "weighted_vote_success",
]

#: Strategies of Byzantine MAVs under binary alternatives.
BYZANTINE_STRATEGIES: tuple[str, ...] = ("collude", "random")

#: Weight of the correct value when a vote is tied, per tie policy.
_TIE_RIGHT: dict[str, float] = {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}


def _vote_weights(m: np.ndarray, w: np.ndarray, tie: str) -> tuple[np.ndarray, np.ndarray]:
    """(wrong, right) weight of a vote of ``m`` MAVs with ``w`` wrong readings."""
    t = _TIE_RIGHT[tie]
    tied = 2 * w == m
    right = np.where(2 * w < m, 1.0, np.where(tied, t, 0.0))
    wrong = np.where(2 * w > m, 1.0, np.where(tied, 1.0 - t, 0.0))
    valid = w <= m
    return np.where(valid, wrong, 0.0), np.where(valid, right, 0.0)


# ===================================================================== correlated errors
def _as_rho(rho: Any) -> np.ndarray:
    """Intra-class correlations as a float array; every value in [0, 1]."""
    try:
        arr = np.asarray(rho, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"rho must be a correlation in [0, 1], got {rho!r}") from None
    if np.any(np.isnan(arr)) or np.any(arr < 0.0) or np.any(arr > 1.0):
        raise InputError(f"rho must be a correlation in [0, 1], got {rho!r}")
    return arr


def _beta_binomial_logpmf(
    m: np.ndarray, p: np.ndarray, rho: np.ndarray, *, drop_first_right: bool = False
) -> np.ndarray:
    """``log P[W = w]`` for ``W ~ BetaBinomial(m, a, b)``, rows of 1-D inputs, w=0..max(m).

    With ``a + b = 1/rho - 1``, ``a = p (a + b)`` and ``r = rho/(1 - rho)``, dividing every
    rising-factorial factor by ``a + b`` gives

        P[W = w] = C(m, w) prod_{j<w} (p + j r) prod_{j<m-w} (1 - p + j r)
                   / prod_{j<m} (1 + j r),

    which is smooth at ``rho = 0`` (``r = 0``: the binomial) and has no ``Beta(a, b)`` of
    huge arguments to cancel. Each factor is split as ``(1 + j r)`` times
    ``1 + (p - 1)/(1 + j r)`` (resp. ``1 - p/(1 + j r)``), summed as ``log1p``; the
    ``p``-free part ``E(w) = log[C(m, w) R(w) R(m - w) / R(m)]`` with
    ``R(n) = prod_{j<n} (1 + j r)`` is built from ``E(0) = 0`` by the ratios
    ``E(w+1) - E(w) = log[(m - w)(1 + w r) / ((w + 1)(1 + (m - w - 1) r))]`` for
    ``w < m/2`` and by ``E(w) = E(m - w)`` beyond, so no sum of large logarithms cancels
    (for ``rho`` near 1, ``log R(m)`` is thousands). ``p = 0`` or ``1`` give
    ``log 0 = -inf`` factors, the exact degenerate law. ``rho = 1`` (``r = inf``) is left
    to the caller.

    ``drop_first_right`` omits the ``j = 0`` factor ``1 - p`` of the second product, which
    every ``w < m`` carries: the result is then ``log(P[W = w] / (1 - p))`` for ``w < m``
    (and meaningless at ``w = m``), finite at ``p = 1``.
    """
    size = int(m.max())
    j = np.arange(size, dtype=float)[None, :]
    r = (rho / (1.0 - rho))[:, None]
    pp = p[:, None]
    denom = 1.0 + j * r
    with np.errstate(divide="ignore"):
        log_a = np.log1p((pp - 1.0) / denom)
        log_b = np.log1p(-pp / denom)
    if drop_first_right:
        log_b[:, 0] = 0.0
    zero = np.zeros((m.size, 1))
    cum_a = np.concatenate([zero, np.cumsum(log_a, axis=1)], axis=1)  # index w
    cum_b = np.concatenate([zero, np.cumsum(log_b, axis=1)], axis=1)  # index m - w
    mm = m[:, None]
    step_ok = j < mm  # increments w -> w + 1 for w < m
    left = np.where(step_ok, mm - j, 1.0)
    ratio = left * (1.0 + j * r) / ((j + 1.0) * (1.0 + (left - 1.0) * r))
    cum_e = np.concatenate([zero, np.cumsum(np.where(step_ok, np.log(ratio), 0.0), axis=1)], 1)
    w = np.arange(size + 1)[None, :]
    inside = w <= mm
    k = np.where(inside, mm - w, 0)
    # E(w) = E(m - w): take the shorter sum, which makes E(m) = E(0) = 0 exactly
    log_e = np.take_along_axis(cum_e, np.minimum(w, k), axis=1)
    # -inf + inf cannot occur: every term is finite or -inf, never +inf
    logpmf = log_e + cum_a + np.take_along_axis(cum_b, k, axis=1)
    return np.where(inside, logpmf, -np.inf)


def _weighted_tail(logpmf: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``sum_w weights * exp(logpmf)`` per row, as a log-sum-exp of positive terms."""
    with np.errstate(divide="ignore", invalid="ignore"):
        log_total = special.logsumexp(np.where(weights > 0, logpmf, -np.inf), b=weights, axis=1)
    return np.exp(log_total)


def _correlated_tails(
    m: Any, p: Any, rho: Any, tie: str, *, name: str = "p"
) -> tuple[np.ndarray, np.ndarray]:
    """(error, success) of a majority vote with beta-binomial wrong votes, broadcast."""
    _check_tie(tie)
    m_arr, p_arr, rho_arr = np.broadcast_arrays(_as_m(m), _as_prob(p, name), _as_rho(rho))
    shape = m_arr.shape
    m1, p1, r1 = m_arr.ravel(), p_arr.ravel(), rho_arr.ravel()
    err, suc = _tails(m1, p1, tie)  # rho = 0: the binomial itself
    err, suc = err.copy(), suc.copy()
    full = r1 == 1.0  # one draw decides for all: W is 0 or m, never a tie
    err[full], suc[full] = p1[full], 1.0 - p1[full]
    mid = (r1 > 0.0) & ~full
    if np.any(mid):
        logpmf = _beta_binomial_logpmf(m1[mid], p1[mid], r1[mid])
        w = np.arange(logpmf.shape[1])[None, :]
        wrong, right = _vote_weights(m1[mid][:, None], w, tie)
        err[mid] = _weighted_tail(logpmf, wrong)
        suc[mid] = _weighted_tail(logpmf, right)
    return np.clip(err, 0.0, 1.0).reshape(shape), np.clip(suc, 0.0, 1.0).reshape(shape)


def correlated_majority_error(
    m: Any, p: Any, rho: Any, tie: str = "optimistic"
) -> float | np.ndarray:
    """Majority error of ``m`` MAVs whose errors have intra-class correlation ``rho``.

    The number of wrong readings is ``W ~ BetaBinomial(m, a, b)`` with ``a = p t``,
    ``b = (1 - p) t``, ``t = 1/rho - 1``; the error is ``P[W > m/2]`` plus the tie share of
    ``P[W = m/2]``, summed in log space term by term (every term positive, so small tails
    keep their relative precision).

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    p : float or array_like
        Mean error probability of one MAV, in [0, 1].
    rho : float or array_like
        Intra-class correlation of the errors, in [0, 1]. ``0`` gives
        :func:`mavsim.theory.majority_error` exactly, ``1`` gives ``p`` exactly.
    tie : {"optimistic", "random", "pessimistic"}
        How an exact tie (even ``m``) is settled.

    Returns
    -------
    float or ndarray
        The majority error.

    Examples
    --------
    >>> round(correlated_majority_error(3, 0.1, 0.0), 6)
    0.028
    >>> correlated_majority_error(5, 0.1, 1.0)
    0.1
    """
    return _out(_correlated_tails(m, p, rho, tie)[0])


def correlated_majority_success(
    m: Any, p: Any, rho: Any, tie: str = "optimistic"
) -> float | np.ndarray:
    """Probability that the correlated majority vote is correct, as a direct tail.

    Same parameters as :func:`correlated_majority_error`; use this rather than
    ``1 - correlated_majority_error(...)`` when the error is close to 1.
    """
    return _out(_correlated_tails(m, p, rho, tie)[1])


def correlated_plan_success(
    k: Any, m: Any, p: Any, q: Any, rho: Any, tie: str = "optimistic"
) -> float | np.ndarray:
    """Probability of flying a ``k``-segment plan with correlated errors and no wrong vote.

    ``((1 - p_m(rho)) (1 - q_m(rho)))^k``: each segment needs a correct recognition vote and
    a correct advice vote, and each of those decisions draws its own common error
    probability (independently across decisions).

    Parameters
    ----------
    k : int or array_like of int
        Number of segments, >= 0.
    m : int or array_like of int
        Swarm size, >= 1.
    p, q : float or array_like
        Mean recognition and advice error probabilities, in [0, 1].
    rho : float or array_like
        Intra-class correlation of both kinds of errors, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of both votes.

    Returns
    -------
    float or ndarray
        The success probability; ``rho = 0`` is :func:`mavsim.theory.plan_success`.
    """
    k_arr = _as_count(k, "k")
    s_p = _correlated_tails(m, p, rho, tie, name="p")[1]
    s_q = _correlated_tails(m, q, rho, tie, name="q")[1]
    with np.errstate(divide="ignore"):
        return _out(np.power(s_p * s_q, k_arr.astype(float)))


def correlated_gain(m: Any, p: Any, rho: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Fractional gain ``(1 - p_m(rho)) / (1 - p)`` of a correlated swarm over one MAV.

    The ratio is computed without dividing: every ``w < m`` term of the success carries
    the factor ``1 - p``, which is cancelled symbolically, so ``p = 1`` gives the limit
    ``p -> 1`` (as :func:`mavsim.theory.fractional_gain` does at ``rho = 0``). ``rho = 1``
    gives 1: a swarm that errs as one is no better than one MAV.

    Parameters
    ----------
    m, p, rho, tie
        As in :func:`correlated_majority_error`.

    Returns
    -------
    float or ndarray
        The gain; > 1 means voting still helps.
    """
    _check_tie(tie)
    m_arr, p_arr, rho_arr = np.broadcast_arrays(_as_m(m), _as_prob(p, "p"), _as_rho(rho))
    shape = m_arr.shape
    m1, p1, r1 = m_arr.ravel(), p_arr.ravel(), rho_arr.ravel()
    gain = np.asarray(fractional_gain(m1, p1, tie), dtype=float).reshape(-1).copy()
    gain[r1 == 1.0] = 1.0
    mid = (r1 > 0.0) & (r1 < 1.0)
    if np.any(mid):
        mm = m1[mid]
        logpmf = _beta_binomial_logpmf(mm, p1[mid], r1[mid], drop_first_right=True)
        w = np.arange(logpmf.shape[1])[None, :]
        right = _vote_weights(mm[:, None], w, tie)[1]
        right = np.where(w < mm[:, None], right, 0.0)  # w = m is never right for m >= 1
        gain[mid] = _weighted_tail(logpmf, right)
    return _out(gain.reshape(shape))


def correlated_error_floor(p: Any, rho: Any) -> float | np.ndarray:
    """The limit of the correlated majority error as the swarm grows, ``m -> inf``.

    Given the common draw ``pi``, the fraction of wrong votes tends to ``pi``, so the
    majority is wrong iff ``pi > 1/2``: the error tends to ``P[pi > 1/2]``, the upper tail
    of ``Beta(a, b)`` at 1/2 (``scipy.stats.beta.sf``), for every tie policy. No swarm,
    however large, errs less than this floor: with ``rho > 0`` amplification saturates.

    Parameters
    ----------
    p : float or array_like
        Mean error probability of one MAV, in [0, 1].
    rho : float or array_like
        Intra-class correlation, in [0, 1].

    Returns
    -------
    float or ndarray
        The floor: ``rho = 0`` gives 0, 1/2 or 1 for ``p`` below, at or above 1/2;
        ``rho = 1`` gives ``p``.

    Examples
    --------
    >>> round(correlated_error_floor(0.1, 0.1), 6)  # 51 MAVs err 0.0048, 10001 MAVs 0.0029
    0.00292
    """
    p_arr, rho_arr = np.broadcast_arrays(_as_prob(p, "p"), _as_rho(rho))
    t = np.divide(1.0 - rho_arr, rho_arr, out=np.full(rho_arr.shape, np.inf), where=rho_arr > 0)
    inner = (rho_arr > 0) & (rho_arr < 1) & (p_arr > 0) & (p_arr < 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        tail = stats.beta.sf(
            0.5, np.where(inner, p_arr * t, 1.0), np.where(inner, (1 - p_arr) * t, 1.0)
        )
    independent = np.select([p_arr < 0.5, p_arr > 0.5], [0.0, 1.0], default=0.5)
    floor = np.where(rho_arr == 1.0, p_arr, np.where(rho_arr == 0.0, independent, tail))
    floor = np.where((p_arr == 0.0) | (p_arr == 1.0), p_arr, floor)
    return _out(floor)


@dataclass(frozen=True)
class CorrelationTolerance:
    """For which error correlations a swarm of ``m`` beats one MAV.

    Attributes
    ----------
    m : int
        Swarm size.
    p : float
        Mean error probability of one MAV.
    tie : str
        Tie policy.
    status : str
        ``"always"``: the swarm beats one MAV for every ``rho`` in ``[0, 1)`` (``rho = 1``
        ties it); ``"below"``: for ``rho < rho_max`` only; ``"between"``: only for
        ``rho_min < rho < rho_max`` (it loses with independent errors: even ``m`` with
        optimistic ties at ``p >= 1/2``, where the tie is an oracle that correlation makes
        more frequent); ``"never"``: for no ``rho``.
    rho_min, rho_max : float
        The ends of the range of ``rho`` where voting helps; ``rho_max = 1.0`` means up to
        (not including) 1. Both NaN for ``never``.
    gain_at_zero : float
        The gain with independent errors (``rho = 0``).
    """

    m: int
    p: float
    tie: str
    status: str
    rho_min: float
    rho_max: float
    gain_at_zero: float


#: Largest rho probed by :func:`max_correlation`; nearer 1 the gain differs from 1 by
#: less than the rounding of the gain itself.
RHO_PROBE_MAX = 1.0 - 1e-4


def _gain_roots(m: int, p: float, tie: str) -> tuple[float, float] | None:
    """(rho_min, rho_max) where the gain exceeds 1, from a grid and brentq; None if nowhere."""
    grid = np.unique(
        np.concatenate([np.linspace(0.0, RHO_PROBE_MAX, 201), 1.0 - np.geomspace(1e-4, 0.5, 200)])
    )
    excess = np.asarray(correlated_gain(m, p, grid, tie)) - 1.0
    above = np.nonzero(excess > 0.0)[0]
    if above.size == 0:
        return None

    def h(x: float) -> float:
        return float(correlated_gain(m, p, x, tie)) - 1.0

    first, last = int(above[0]), int(above[-1])
    rho_min = 0.0 if first == 0 else optimize.brentq(h, grid[first - 1], grid[first], xtol=1e-13)
    rho_max = (
        1.0
        if last == grid.size - 1
        else optimize.brentq(h, grid[last], grid[last + 1], xtol=1e-13)
    )
    return float(rho_min), float(rho_max)


def max_correlation(m: int, p: float, tie: str = "optimistic") -> CorrelationTolerance:
    """The largest error correlation ``rho`` at which ``m`` MAVs still beat one.

    Where the symmetry theorem below does not settle the answer, the gain
    ``g(rho) = (1 - p_m(rho))/(1 - p)`` is evaluated on a grid of ``[0, 1)`` that is dense
    next to 1, up to ``1 - 1e-4`` (closer to 1, ``g - 1`` is of the order of the rounding
    of ``g``), and each sign change at the ends of the range where ``g > 1`` is refined by
    :func:`scipy.optimize.brentq` to about ``1e-13`` in ``rho``.

    Parameters
    ----------
    m : int
        Swarm size, >= 1.
    p : float
        Mean error probability of one MAV, in [0, 1] (``p = 0`` and ``p = 1`` make every
        swarm tie with one MAV: ``never``).
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy.

    Returns
    -------
    CorrelationTolerance
        ``status``, ``rho_min`` and ``rho_max``; see :class:`CorrelationTolerance`.

    Notes
    -----
    For odd ``m`` write ``h(x) = P_m(x) - x`` with ``P_m`` the binomial majority error:
    ``h(1 - x) = -h(x)`` and ``h < 0`` on ``(0, 1/2)``. With ``f`` the ``Beta(a, b)``
    density, ``p_m(rho) - p = E[h(pi)] = int_0^{1/2} h(x) (f(x) - f(1 - x)) dx``, and
    ``f(x)/f(1 - x) = ((1 - x)/x)^(b - a) > 1`` on ``(0, 1/2)`` when ``p < 1/2``
    (``a < b``). So for ``p < 1/2`` the swarm beats one MAV at every ``rho < 1``
    (correlation erodes the gain, never reverses it), and for ``p >= 1/2`` it never
    does. Random ties make an even ``m`` equal to ``m - 1``; optimistic ties err less than
    random ones. These cases are answered from the theorem; the grid and root search
    settle the rest (pessimistic ties with even ``m``, optimistic ties with ``p >= 1/2``).

    Examples
    --------
    >>> max_correlation(5, 0.1).status
    'always'
    >>> round(max_correlation(4, 0.1, tie="pessimistic").rho_max, 4)
    0.2493
    """
    _check_tie(tie)
    m_arr = _as_m(m)
    p_arr = _as_prob(p, "p")
    if m_arr.ndim != 0 or p_arr.ndim != 0:
        raise InputError(f"m and p must be single values, got m={m!r}, p={p!r}")
    m_int, p_f = int(m_arr), float(p_arr)
    g0 = float(fractional_gain(m_int, p_f, tie))
    nan = math.nan
    never = CorrelationTolerance(m_int, p_f, tie, "never", nan, nan, g0)
    always = CorrelationTolerance(m_int, p_f, tie, "always", 0.0, 1.0, g0)
    # identically 1 (one MAV, or two with a fair coin at ties) or a degenerate p
    if m_int == 1 or (m_int == 2 and tie == "random") or p_f in (0.0, 1.0):
        return never
    # the symmetry theorem (Notes) settles these exactly, even where g - 1 is below rounding
    symmetric = m_int % 2 == 1 or tie == "random"
    if p_f < 0.5 and (symmetric or tie == "optimistic"):
        return always
    if p_f >= 0.5 and symmetric:
        return never
    roots = _gain_roots(m_int, p_f, tie)
    if roots is None:
        return never
    rho_min, rho_max = roots
    status = ("always" if rho_max == 1.0 else "below") if rho_min == 0.0 else "between"
    return CorrelationTolerance(m_int, p_f, tie, status, rho_min, rho_max, g0)


# ========================================================================= unequal MAVs
def _as_prob_vector(p: Any, name: str = "p") -> np.ndarray:
    """Per-MAV probabilities, MAVs along the last axis (at least one MAV)."""
    arr = _as_prob(p, name)
    if arr.ndim == 0 or arr.shape[-1] < 1:
        raise InputError(
            f"{name} must list one error probability per MAV (at least one), got {p!r}"
        )
    return arr


def poisson_binomial_pmf(p: Any) -> np.ndarray:
    """Distribution of the number of wrong MAVs when MAV ``i`` errs with ``p_i``.

    A dynamic programme over the MAVs: after MAV ``i`` the law of the count is the
    convex combination ``(1 - p_i) P[.] + p_i P[. - 1]``, so every entry is a sum of
    non-negative terms (no cancellation) in ``O(m^2)`` operations.

    Parameters
    ----------
    p : array_like, shape (..., m)
        Error probabilities, one per MAV along the last axis, in [0, 1].

    Returns
    -------
    ndarray, shape (..., m + 1)
        ``P[W = w]`` for ``w = 0..m``.
    """
    arr = _as_prob_vector(p)
    m = arr.shape[-1]
    pmf = np.zeros((*arr.shape[:-1], m + 1))
    pmf[..., 0] = 1.0
    for i in range(m):
        pi = arr[..., i, None]
        shifted = np.zeros_like(pmf)
        shifted[..., 1:] = pmf[..., :-1]
        pmf = (1.0 - pi) * pmf + pi * shifted
    return pmf


def _poisson_binomial_tails(p: Any, tie: str) -> tuple[np.ndarray, np.ndarray]:
    """(error, success) of the plain majority of unequal MAVs, per leading index."""
    _check_tie(tie)
    pmf = poisson_binomial_pmf(p)
    m = pmf.shape[-1] - 1
    wrong, right = _vote_weights(np.asarray(m), np.arange(m + 1), tie)
    # pmf entries are non-negative; the sums are the small tails themselves
    return np.clip(pmf @ wrong, 0.0, 1.0), np.clip(pmf @ right, 0.0, 1.0)


def poisson_binomial_majority_error(p: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Majority error of MAVs with unequal error probabilities (Poisson-binomial tail).

    Parameters
    ----------
    p : array_like, shape (..., m)
        Error probability of each of the ``m`` MAVs (last axis), in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        How an exact tie (even ``m``) is settled.

    Returns
    -------
    float or ndarray, shape (...)
        ``P[W > m/2]`` plus the tie share of ``P[W = m/2]``; equal ``p_i = p`` give
        :func:`mavsim.theory.majority_error` ``(m, p)``.

    Examples
    --------
    >>> round(poisson_binomial_majority_error([0.1, 0.2, 0.3]), 6)
    0.098
    """
    return _out(_poisson_binomial_tails(p, tie)[0])


def poisson_binomial_majority_success(p: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Probability that the plain majority of unequal MAVs is correct, as a direct tail.

    Same parameters as :func:`poisson_binomial_majority_error`.
    """
    return _out(_poisson_binomial_tails(p, tie)[1])


#: Largest number of distinct weighted sums :func:`weighted_vote_error` tracks.
MAX_WEIGHTED_STATES = 1 << 22


def _weighted_row(p: np.ndarray, tie: str) -> tuple[float, float]:
    """(error, success) of the log-odds weighted vote for one vector of ``p_i``.

    MAVs with equal ``p_i`` form a group of ``n`` MAVs with weight ``w``; if ``k`` of them
    are correct the group adds ``(2k - n) w`` to the score ``S`` (correct votes minus wrong
    votes, weighted), with ``k ~ Binomial(n, 1 - p)``. The law of ``S`` is built group by
    group on the distinct achievable sums (sums within ``1e-9`` of the largest possible
    ``|S|`` are merged, so exact ties of commensurate weights are found). The vote is
    correct for ``S > 0``, wrong for ``S < 0`` and a tie for ``S = 0``.
    """
    if np.any((p == 0.0) | (p == 1.0)):
        # a MAV that is never right or never wrong: its (inverted) vote is the truth
        return 0.0, 1.0
    values, counts = np.unique(p, return_counts=True)
    w = np.log1p(-values) - np.log(values)  # log((1 - p)/p), negative for p > 1/2
    tol = 1e-9 * max(float(np.sum(np.abs(w) * counts)), 1e-300)
    sums = np.zeros(1)
    probs = np.ones(1)
    for value, n, weight in zip(values, counts, w, strict=True):
        k = np.arange(n + 1)
        pk = stats.binom.pmf(k, n, 1.0 - value)
        sums = (sums[:, None] + ((2 * k - n) * weight)[None, :]).ravel()
        probs = (probs[:, None] * pk[None, :]).ravel()
        order = np.argsort(sums, kind="stable")
        sums, probs = sums[order], probs[order]
        # merge runs of sums that differ by rounding only
        new_run = np.concatenate([[True], np.diff(sums) > tol])
        starts = np.nonzero(new_run)[0]
        probs = np.add.reduceat(probs, starts)
        sums = sums[starts]
        if sums.size > MAX_WEIGHTED_STATES:
            raise InputError(
                f"weighted vote of {p.size} MAVs with {values.size} distinct error "
                f"probabilities has over {MAX_WEIGHTED_STATES} distinct scores; group the "
                "MAVs into fewer accuracy classes"
            )
    t = _TIE_RIGHT[tie]
    tied = np.abs(sums) <= tol
    pos, neg = (sums > 0) & ~tied, (sums < 0) & ~tied
    tie_mass = float(probs[tied].sum())
    error = float(probs[neg].sum()) + (1.0 - t) * tie_mass
    success = float(probs[pos].sum()) + t * tie_mass
    return min(max(error, 0.0), 1.0), min(max(success, 0.0), 1.0)


def _weighted_tails(p: Any, tie: str) -> tuple[np.ndarray, np.ndarray]:
    """(error, success) of the log-odds weighted vote, one row of ``p_i`` at a time."""
    _check_tie(tie)
    arr = _as_prob_vector(p)
    rows = arr.reshape(-1, arr.shape[-1])
    out = np.array([_weighted_row(row, tie) for row in rows]).reshape(*arr.shape[:-1], 2)
    return out[..., 0], out[..., 1]


def weighted_vote_error(p: Any, tie: str = "random") -> float | np.ndarray:
    """Exact error of the log-odds weighted vote of MAVs with known ``p_i`` (binary).

    MAV ``i``'s vote counts ``log((1 - p_i)/p_i)``; the swarm adopts the value with the
    larger total. This is the maximum-likelihood (and, by symmetry, the Bayes) rule for
    known accuracies, so with a fair coin at ties (``random``, the default) no rule that
    does not know the truth errs less; in particular it never does worse than the plain
    majority with random ties. A MAV with ``p_i > 1/2`` gets a negative weight (its vote is
    read inverted); ``p_i = 1/2`` gets weight 0. Any ``p_i`` equal to 0 or 1 makes the vote
    certain (error 0).

    Parameters
    ----------
    p : array_like, shape (..., m)
        Error probability of each MAV (last axis), in [0, 1].
    tie : {"random", "optimistic", "pessimistic"}
        How a zero score is settled. ``optimistic`` ties are an oracle (they know the
        truth), so the majority with optimistic ties can beat the weighted vote: with
        ``p = (0.1, 0.3)`` the majority errs only when both err (0.03), while the weighted
        vote follows the better MAV (0.1).

    Returns
    -------
    float or ndarray, shape (...)
        The error probability. Equal ``p_i < 1/2`` give
        :func:`mavsim.theory.majority_error`; equal ``p_i > 1/2`` give it at ``1 - p_i``
        (every vote inverted); ``p_i = 1/2`` for all MAVs makes every score a tie.

    Notes
    -----
    The score's law is enumerated exactly over the groups of MAVs with equal ``p_i``: at
    most ``prod (n_g + 1)`` distinct sums, e.g. ``2^m`` for ``m`` distinct accuracies, which
    is fast up to ``m`` of about 20 distinct values and unlimited for few accuracy
    classes. Beyond ``MAX_WEIGHTED_STATES`` distinct scores it raises
    :class:`mavsim.errors.InputError`.

    Examples
    --------
    >>> round(weighted_vote_error([0.1, 0.3]), 6)  # the better MAV decides
    0.1
    """
    return _out(_weighted_tails(p, tie)[0])


def weighted_vote_success(p: Any, tie: str = "random") -> float | np.ndarray:
    """Probability that the log-odds weighted vote is correct, as a direct sum.

    Same parameters as :func:`weighted_vote_error`.
    """
    return _out(_weighted_tails(p, tie)[1])


# ======================================================================= Byzantine MAVs
def _as_count(x: Any, name: str) -> np.ndarray:
    """Whole numbers >= 0 as an integer array."""
    arr = np.asarray(x)
    if (
        arr.dtype == bool
        or not np.issubdtype(arr.dtype, np.number)
        or not np.all(np.isfinite(arr))
        or np.any(arr != np.floor(arr))
        or np.any(arr < 0)
    ):
        raise InputError(f"{name} must be a whole number >= 0, got {x!r}")
    return arr.astype(np.int64)


def _byzantine_tails(
    m: Any, f: Any, p: Any, tie: str, strategy: str
) -> tuple[np.ndarray, np.ndarray]:
    """(error, success) of a binary majority with ``f`` colluding Byzantine MAVs.

    The ``m - f`` honest MAVs err with ``W ~ Binomial(m - f, p)``; the ``f`` Byzantine
    votes are all wrong, so the vote has ``W + f`` wrong votes: correct for
    ``W + f < m/2``, a tie for ``W + f = m/2``, wrong otherwise.
    """
    _check_tie(tie)
    if strategy not in BYZANTINE_STRATEGIES:
        raise InputError(
            f"strategy must be one of {', '.join(BYZANTINE_STRATEGIES)}; got {strategy!r}"
        )
    # binary alternatives: the only wrong option is the one every liar (random or not) sends
    m_arr, f_arr, p_arr = np.broadcast_arrays(_as_m(m), _as_count(f, "f"), _as_prob(p, "p"))
    if np.any(f_arr > m_arr):
        raise InputError(f"f must be at most m (the swarm size); got f={f!r}, m={m!r}")
    n = m_arr - f_arr
    t = _TIE_RIGHT[tie]
    # W + f >= floor(m/2) + 1 is surely wrong; W + f <= ceil(m/2) - 1 is surely right
    wrong_from = m_arr // 2 + 1 - f_arr
    right_upto = (m_arr + 1) // 2 - 1 - f_arr
    sure_wrong = stats.binom.sf(wrong_from - 1, n, p_arr)
    sure_right = stats.binom.cdf(right_upto, n, p_arr)
    even = m_arr % 2 == 0
    tie_w = m_arr // 2 - f_arr
    tie_mass = np.where(
        even & (tie_w >= 0) & (tie_w <= n),
        _binom_pmf(np.clip(tie_w, 0, None), n, p_arr),
        0.0,
    )
    error = sure_wrong + (1.0 - t) * tie_mass
    success = sure_right + t * tie_mass
    return np.clip(error, 0.0, 1.0), np.clip(success, 0.0, 1.0)


def byzantine_majority_error(
    m: Any, f: Any, p: Any, tie: str = "optimistic", strategy: str = "collude"
) -> float | np.ndarray:
    """Majority error of ``m`` MAVs of which ``f`` broadcast a wrong value (binary).

    Honest MAVs do not know who lies. With the paper's optimistic ties the vote is
    correct iff at least ``ceil(m/2)`` of the ``m - f`` honest MAVs are correct.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    f : int or array_like of int
        Number of Byzantine MAVs, ``0 <= f <= m``. ``f = 0`` gives
        :func:`mavsim.theory.majority_error`.
    p : float or array_like
        Error probability of one honest MAV, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        How an exact tie (even ``m``) is settled.
    strategy : {"collude", "random"}
        ``collude``: every Byzantine MAV sends the same wrong option (the worst case);
        ``random``: each sends a uniformly random wrong option. Under binary alternatives
        there is one wrong option, so both give the same value.

    Returns
    -------
    float or ndarray
        The error probability; 1 once ``f > m/2`` (or ``f = m/2`` with a tie lost).

    Examples
    --------
    >>> round(byzantine_majority_error(5, 1, 0.1), 6)  # 2 of 4 honest wrong suffice
    0.0523
    """
    return _out(_byzantine_tails(m, f, p, tie, strategy)[0])


def byzantine_majority_success(
    m: Any, f: Any, p: Any, tie: str = "optimistic", strategy: str = "collude"
) -> float | np.ndarray:
    """Probability that the vote with ``f`` Byzantine MAVs is correct, as a direct tail.

    Same parameters as :func:`byzantine_majority_error`.
    """
    return _out(_byzantine_tails(m, f, p, tie, strategy)[1])


def byzantine_plan_success(
    k: Any, m: Any, f: Any, p: Any, q: Any, tie: str = "optimistic"
) -> float | np.ndarray:
    """Probability of flying ``k`` segments without a wrong vote, ``f`` liars in the swarm.

    ``((1 - p_{m,f}) (1 - q_{m,f}))^k`` with the colluding Byzantine error of
    :func:`byzantine_majority_error` for both the recognition (``p``) and the advice
    (``q``) vote.

    Parameters
    ----------
    k : int or array_like of int
        Number of segments, >= 0.
    m, f : int or array_like of int
        Swarm size (>= 1) and number of Byzantine MAVs (``0 <= f <= m``).
    p, q : float or array_like
        Recognition and advice error probabilities of one honest MAV, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of both votes.

    Returns
    -------
    float or ndarray
        The success probability.
    """
    k_arr = _as_count(k, "k")
    s_p = _byzantine_tails(m, f, p, tie, "collude")[1]
    s_q = _byzantine_tails(m, f, _as_prob(q, "q"), tie, "collude")[1]
    with np.errstate(divide="ignore"):
        return _out(np.power(s_p * s_q, k_arr.astype(float)))


def max_byzantine(m: Any, p: Any, target: Any, tie: str = "optimistic") -> int | np.ndarray:
    """Largest number ``f`` of colluding Byzantine MAVs a swarm of ``m`` tolerates.

    The error grows with ``f`` (each liar replaces an honest vote by a wrong one), so the
    answer is the number of ``f`` in ``0..m`` whose :func:`byzantine_majority_error` is at
    most ``target``, minus one.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    p : float or array_like
        Error probability of one honest MAV, in [0, 1].
    target : float or array_like
        Largest acceptable majority error, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy.

    Returns
    -------
    int or ndarray of int
        The largest tolerated ``f``; ``-1`` when even an honest swarm (``f = 0``) misses
        the target.

    Examples
    --------
    >>> max_byzantine(11, 0.1, 0.05)  # f = 3: P[Binomial(8, 0.1) >= 3] = 0.038
    3
    """
    _check_tie(tie)
    m_arr, p_arr, t_arr = np.broadcast_arrays(
        _as_m(m), _as_prob(p, "p"), _as_prob(target, "target")
    )
    shape = m_arr.shape
    m1, p1, t1 = m_arr.ravel(), p_arr.ravel(), t_arr.ravel()
    out = np.empty(m1.shape, dtype=np.int64)
    for i, (mi, pi, ti) in enumerate(zip(m1, p1, t1, strict=True)):
        f = np.arange(int(mi) + 1)
        err = _byzantine_tails(np.full(f.shape, mi), f, np.full(f.shape, pi), tie, "collude")[0]
        out[i] = int(np.count_nonzero(err <= ti)) - 1
    return int(out[0]) if shape == () else out.reshape(shape)


# ========================================================================= radio energy
@dataclass(frozen=True)
class RadioMessages:
    """Messages of one decision in a swarm of ``m`` (every MAV broadcasts to the others).

    Attributes
    ----------
    sent : int or ndarray
        Messages sent by the swarm: ``m`` (one broadcast per MAV).
    received : int or ndarray
        Messages received by the swarm: ``m (m - 1)`` (each broadcast reaches ``m - 1``).
    """

    sent: int | np.ndarray
    received: int | np.ndarray


def messages_per_decision(m: Any) -> RadioMessages:
    """Messages sent and received by a swarm of ``m`` MAVs at one decision.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.

    Returns
    -------
    RadioMessages
        ``sent = m``, ``received = m (m - 1)`` (ints for scalar ``m``).
    """
    m_arr = _as_m(m)
    received = m_arr * (m_arr - 1)
    if m_arr.ndim == 0:
        return RadioMessages(int(m_arr), int(received))
    return RadioMessages(m_arr, received)


def radio_energy_per_decision_j(
    m: Any, send_j: Any, receive_j: Any, per_mav: bool = False
) -> float | np.ndarray:
    """Radio energy of one decision: ``m send_j + m (m - 1) receive_j`` joules.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    send_j, receive_j : float or array_like
        Joules per message sent and per message received, >= 0.
    per_mav : bool
        Return the energy of one MAV, ``send_j + (m - 1) receive_j``, instead of the
        swarm's total.

    Returns
    -------
    float or ndarray
        Joules. The swarm total grows as ``m^2``.
    """
    m_arr = _as_m(m)
    energies = []
    for value, name in ((send_j, "send_j"), (receive_j, "receive_j")):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a finite energy >= 0 J, got {value!r}") from None
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise InputError(f"{name} must be a finite energy >= 0 J, got {value!r}")
        energies.append(arr)
    send, receive = energies
    per_mav_j = send + (m_arr - 1) * receive
    return _out(per_mav_j if per_mav else m_arr * per_mav_j)


@dataclass(frozen=True)
class RadioCrossover:
    """Where the radio's m² outgrows what voting saves (:func:`radio_crossover`).

    Attributes
    ----------
    m : int
        The crossover: the smallest m with the least expected swarm energy per successful
        mission, flight and radio; no larger swarm is cheaper per success.
    energy_j_per_success : float
        That least energy (J).
    m_without_radio : int
        The same size with the radio free (send_j = receive_j = 0).
    energy_j_per_success_without_radio : float
        Its energy per successful mission (J).
    """

    m: int
    energy_j_per_success: float
    m_without_radio: int
    energy_j_per_success_without_radio: float


def energy_per_success_j(
    m: Any,
    success: Any,
    mission_j: float,
    decisions: int,
    send_j: float,
    receive_j: float,
) -> float | np.ndarray:
    """Expected swarm energy per successful mission, flight and radio (J).

    ``J(m) = m (mission_j + decisions (send_j + (m - 1) receive_j)) / success``: every MAV
    launched is charged the complete mission (``mission_j``, flight and hover) and the
    radio of its ``decisions`` exchanges under the ideal radio (one send, ``m - 1``
    receptions each), and a success costs ``1 / success`` launches of the swarm.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    success : float or array_like
        The mission success at each m, in [0, 1] (0 gives ``inf``).
    mission_j : float
        Flight and hover energy of one MAV for the complete mission (J), >= 0.
    decisions : int
        Decisions (vote exchanges) of the complete mission, >= 0: 2k for k segments.
    send_j, receive_j : float
        Joules per message sent and received, >= 0.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> float(energy_per_success_j(3, 0.5, 100.0, 2, 1.0, 0.5))
    624.0
    """
    m_arr = _as_m(m)
    s = np.asarray(_as_prob(success, "success"), dtype=float)
    for value, name in ((mission_j, "mission_j"), (send_j, "send_j"), (receive_j, "receive_j")):
        if not math.isfinite(value) or value < 0:
            raise InputError(f"{name} must be a finite energy >= 0 J, got {value!r}")
    if decisions < 0:
        raise InputError(f"decisions must be >= 0, got {decisions!r}")
    swarm_j = m_arr * (mission_j + decisions * (send_j + (m_arr - 1) * receive_j))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(s > 0, swarm_j / np.where(s > 0, s, 1.0), math.inf)
    return _out(out)


def _least_per_success(
    success_of: Any,
    mission_j: float,
    decisions: int,
    send_j: float,
    receive_j: float,
    limit: int,
) -> tuple[int, float]:
    """The smallest minimiser of :func:`energy_per_success_j` over m >= 1, exactly.

    ``J(m) >= m (mission_j + decisions (send_j + (m - 1) receive_j))`` (success <= 1), a
    bound that grows with m: once it exceeds the best J found, no larger m can beat it.
    """
    best_m, best_j = 0, math.inf
    block = 256
    start = 1
    while start <= limit:
        ms = np.arange(start, min(start + block, limit + 1))
        js = np.asarray(
            energy_per_success_j(ms, success_of(ms), mission_j, decisions, send_j, receive_j),
            dtype=float,
        )
        i = int(np.argmin(js))
        if js[i] < best_j:  # strictly: the smallest minimiser stays
            best_m, best_j = int(ms[i]), float(js[i])
        nxt = float(ms[-1] + 1)
        bound = nxt * (mission_j + decisions * (send_j + (nxt - 1) * receive_j))
        if math.isfinite(best_j) and bound > best_j:
            return best_m, best_j
        if best_j == 0.0:
            return best_m, best_j  # nothing costs anything: the smallest swarm
        start += block
        block = min(block * 2, 1 << 16)
    raise InputError(
        f"the energy per successful mission still falls at m = {limit}; raise the limit"
        if math.isfinite(best_j)
        else f"no swarm of at most {limit} MAVs succeeds (success 0)"
    )


def radio_crossover(
    success: Any,
    k: int,
    mission_j: float,
    send_j: float,
    receive_j: float,
    *,
    limit: int = 10**7,
) -> RadioCrossover:
    """The swarm size beyond which adding MAVs raises the energy per successful mission.

    ``J(m)`` (:func:`energy_per_success_j`, ``2k`` decisions) falls while voting's gain in
    success pays for the extra MAVs and their messages, and rises once the radio's
    ``m (m - 1)`` receptions per decision (and the extra MAVs' flight) outgrow it. The
    crossover is the smallest m of least J(m) over all m >= 1: no larger swarm is cheaper
    per success. It is found exactly (a lower bound on J stops the search), beside the
    same size with the radio free, which the radio can only lower or keep.

    Parameters
    ----------
    success : callable
        ``success(m_array) -> success array``: the exact mission success at each m, e.g.
        ``lambda m: mavsim.theory.plan_success(k, m, p, q, tie)``.
    k : int
        Segments of the plan, >= 0 (2k decisions).
    mission_j : float
        Flight and hover energy of one MAV for the complete mission (J).
    send_j, receive_j : float
        Joules per message sent and received.
    limit : int
        Largest m searched.

    Returns
    -------
    RadioCrossover

    Raises
    ------
    InputError
        For bad inputs, or when no size up to `limit` succeeds or the minimum lies beyond.

    Examples
    --------
    >>> from mavsim.theory import plan_success
    >>> c = radio_crossover(
    ...     lambda m: plan_success(10, m, 0.3, 0.3, "random"), 10, 30_000.0, 100.0, 100.0
    ... )
    >>> (c.m, c.m_without_radio)
    (17, 23)
    """
    if int(k) < 0:
        raise InputError(f"k must be >= 0, got {k!r}")
    decisions = 2 * int(k)
    m_c, j_c = _least_per_success(success, mission_j, decisions, send_j, receive_j, limit)
    m_0, j_0 = _least_per_success(success, mission_j, decisions, 0.0, 0.0, limit)
    return RadioCrossover(m_c, j_c, m_0, j_0)
