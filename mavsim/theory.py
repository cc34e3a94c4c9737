"""Closed forms of majority voting in a swarm of MAVs (docs/model.md 5).

Pure functions of the model of Barbeau et al., Sensors 21(14):4731, 2021. One MAV makes a
decision error (recognition or advice) with probability ``p``; a swarm of ``m`` MAVs votes
and adopts a value backed by at least ``ceil(m/2)`` of them (Algorithms 1-2). The number
of wrong votes is ``W ~ Binomial(m, p)``; the swarm errs with probability

    p_m = 1 - sum_{i=ceil(m/2)}^{m} C(m, i) (1-p)^i p^(m-i) = P[W > m - ceil(m/2)]

when an exact tie (possible for even m) counts as correct, as in the paper.

Every probability here is computed as the *small* tail it is, from the regularised
incomplete beta function (``scipy.stats.binom.sf``/``cdf``, Boost), never as ``1 - x``:
``majority_error(1001, 0.1)`` is about ``8.03e-225`` and comes out to 12 significant
digits. Both the error and the success probability of a vote are such direct tails, so
neither suffers from cancellation, for ``m`` in the tens of thousands.

Tie policies for even ``m`` (a vote of ``m/2`` against ``m/2``):

``optimistic``
    the tie counts as the correct value (the paper's formula);
``random``
    a fair coin decides the tie; then ``p_{2d} = p_{2d-1}`` exactly, so an even swarm
    never beats the odd swarm one MAV smaller;
``pessimistic``
    the tie counts as wrong.

Functions accept scalars or numpy arrays (broadcast together) and return a ``float`` for
scalar input, else an ``ndarray``. Out-of-range arguments raise
:class:`mavsim.errors.InputError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy import optimize, special, stats

from mavsim._binomial import (
    TIE_POLICIES,
    _as_m,
    _as_prob,
    _binom_pmf,
    _check_tie,
    _out,
    _tails,
    fractional_gain,
)
from mavsim.errors import InputError
from mavsim.theory_beyond import correlated_majority_error

__all__ = [
    "TIE_POLICIES",
    "OptimalError",
    "clt_majority_error",
    "fractional_gain",
    "majority_error",
    "majority_success",
    "optimal_error",
    "plan_success",
    "plurality_accuracy",
    "single_vote_accuracy",
]

#: Tie policies of :func:`plurality_accuracy`.
PLURALITY_TIE_POLICIES: tuple[str, ...] = ("random", "optimistic", "pessimistic")


def majority_error(
    m: Any, p: Any, tie: str = "optimistic", *, rho: Any = None
) -> float | np.ndarray:
    """Probability ``p_m`` that a majority vote of ``m`` MAVs is wrong.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    p : float or array_like
        Error probability of one MAV's reading, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        How an exact tie (even ``m``) is settled; ``optimistic`` is the paper's formula.
    rho : float or array_like, optional
        Intra-class correlation of the MAVs' errors, in [0, 1]; when given, the
        beta-binomial error of :func:`mavsim.theory_beyond.correlated_majority_error`.

    Returns
    -------
    float or ndarray
        ``p_m``; ``m = 1`` gives ``p``.

    Examples
    --------
    >>> round(majority_error(3, 0.1), 6)
    0.028
    >>> majority_error(4, 0.5, tie="random") == majority_error(3, 0.5)
    True
    """
    if rho is not None:
        return correlated_majority_error(m, p, rho, tie)
    _check_tie(tie)
    return _out(_tails(_as_m(m), _as_prob(p, "p"), tie)[0])


def majority_success(m: Any, p: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Probability ``1 - p_m`` that a majority vote is correct, as a direct tail.

    Same parameters as :func:`majority_error`. Use this instead of
    ``1 - majority_error(...)`` when ``p_m`` is close to 1 (``p > 1/2``, large ``m``).
    """
    _check_tie(tie)
    return _out(_tails(_as_m(m), _as_prob(p, "p"), tie)[1])


# ------------------------------------------------------------------------- optimum
@dataclass(frozen=True)
class OptimalError:
    """The error probability at which voting helps most, for one swarm size.

    Attributes
    ----------
    m : int
        Swarm size.
    tie : str
        Tie policy.
    p_opt : float
        The ``p`` in (0, 1/2] maximising :func:`fractional_gain`; NaN when the gain is
        the constant 1 (``m = 1``, and ``m = 2`` with random ties), where every ``p`` is a
        maximiser; 0 for ``m = 2`` with pessimistic ties, whose gain ``1 - p`` decreases
        (its supremum 1 is approached as ``p -> 0``).
    gain_opt : float
        The maximum gain.
    majority_error_at_opt : float
        ``p_m`` at ``p_opt`` (NaN when ``p_opt`` is).
    """

    m: int
    tie: str
    p_opt: float
    gain_opt: float
    majority_error_at_opt: float


def _weights(m: int, tie: str) -> np.ndarray:
    """``c_w``: probability that a vote with ``w`` wrong readings is correct, w=0..m."""
    w = np.arange(m + 1)
    c = np.where(2 * w < m, 1.0, 0.0)
    if m % 2 == 0:
        c[m // 2] = {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}[tie]
    return c


def _gain_slope_sign(p: np.ndarray, m: int, tie: str) -> np.ndarray:
    """``(1-p)^2 g'(p) = S'(p)(1-p) + S(p)`` where ``g = S/(1-p)``, ``S = 1 - p_m``.

    With ``S = sum_w c_w P[W = w]`` and non-increasing ``c``, Abel summation gives
    ``S = sum_k (c_k - c_{k+1}) P[W <= k]`` and ``d/dp P[W <= k] = -m P[W' = k]`` with
    ``W' ~ Binomial(m-1, p)``; so the slope is exact, with no numerical differentiation.
    """
    c = _weights(m, tie)
    steps = c - np.append(c[1:], 0.0)  # c_k - c_{k+1} >= 0
    ks = np.nonzero(steps[:-1])[0]  # k = m has no W' term (P[W <= m] = 1)
    p = np.asarray(p, dtype=float)
    success = _tails(np.full(p.shape, m), p, tie)[1]
    slope = np.zeros_like(p)
    for k in ks:
        slope -= m * steps[k] * _binom_pmf(k, m - 1, p)
    return slope * (1.0 - p) + success


@lru_cache(maxsize=4096)
def _optimal_error(m: int, tie: str) -> OptimalError:
    nan = math.nan
    if m == 1 or (m == 2 and tie == "random"):
        return OptimalError(m, tie, nan, 1.0, nan)
    if m == 2 and tie == "pessimistic":
        return OptimalError(m, tie, 0.0, 1.0, 0.0)

    def h(x: float) -> float:
        return float(_gain_slope_sign(np.asarray(x), m, tie))

    # The slope is positive near 0; find where it turns negative. The optimum approaches
    # 1/2 like 1/sqrt(m), so the grid is dense next to 1/2 as well as uniform.
    grid = np.unique(
        np.concatenate(
            [
                np.linspace(1e-6, 0.5, 257),
                0.5 - np.geomspace(1e-7, 0.25, 200),
            ]
        )
    )
    slopes = _gain_slope_sign(grid, m, tie)
    neg = np.nonzero(slopes < 0)[0]
    if neg.size == 0:
        p_opt = 0.5  # gain still rising at 1/2: boundary maximum (m = 2 optimistic)
    else:
        i = int(neg[0])
        if i == 0:  # cannot happen for m >= 3 (slope(0) = 1); be explicit if it did
            raise ArithmeticError(f"gain slope negative at p={grid[0]} for m={m}")
        p_opt = optimize.brentq(
            h, grid[i - 1], grid[i], xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=200
        )
    gain = float(fractional_gain(m, p_opt, tie))
    return OptimalError(m, tie, float(p_opt), gain, float(majority_error(m, p_opt, tie)))


def optimal_error(m: int, tie: str = "optimistic") -> OptimalError:
    """The error probability ``p`` in (0, 1/2] at which voting gains most.

    The fractional gain ``g(p) = (1 - p_m)/(1 - p)`` is 1 at ``p = 0``; its maximum is
    found as the root of the exact derivative by :func:`scipy.optimize.brentq` (to about
    1e-14 in ``p``), bracketed by the first sign change on a fine grid.

    Parameters
    ----------
    m : int
        Swarm size, >= 1.
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy.

    Returns
    -------
    OptimalError
        ``m``, ``tie``, ``p_opt``, ``gain_opt``, ``majority_error_at_opt``. See
        :class:`OptimalError` for the degenerate sizes (``m = 1``; ``m = 2`` with random or
        pessimistic ties). ``m = 2`` with optimistic ties has gain ``1 + p``, maximal at
        the boundary ``p = 1/2`` (gain 1.5).

    Notes
    -----
    Known values (optimistic ties): m=3: p=1/4, gain 9/8; m=4: p=(1+sqrt(10))/9=0.46248,
    gain 1.3796; m=5: p=0.275978, gain 1.19775; m=7: p=0.29356, gain 1.24870. The paper
    prints 1.1917 for m=5; evaluating its own formula at its own p gives 1.1978, so the
    printed value is an arithmetic slip.

    Examples
    --------
    >>> r = optimal_error(3)
    >>> round(r.p_opt, 9), round(r.gain_opt, 9)
    (0.25, 1.125)
    """
    _check_tie(tie)
    m_int = _as_m(m)
    if m_int.ndim != 0:
        raise InputError(f"m must be a single whole number >= 1, got {m!r}")
    return _optimal_error(int(m_int), tie)


# ----------------------------------------------------------------- normal approximation
def clt_majority_error(m: Any, p: Any, continuity: bool = True) -> float | np.ndarray:
    """Central-limit (normal) approximation of ``p_m`` (optimistic ties).

    ``W ~ Binomial(m, p)`` is replaced by ``N(mp, mp(1-p))``; the vote errs when
    ``W > m - ceil(m/2)``, so

        p_m ~= 1 - Phi((m - ceil(m/2) + 1/2 - m p) / sqrt(m p (1-p)))

    with the continuity correction ``+1/2`` (``continuity=True``, the default: it halves
    the error for small m) or without it. ``p = 0`` and ``p = 1`` give 0 and 1 exactly.
    docs/theory.md tabulates the error against :func:`majority_error`.

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    p : float or array_like
        Error probability of one MAV, in [0, 1].
    continuity : bool
        Apply the continuity correction.

    Returns
    -------
    float or ndarray
        The approximate ``p_m``.
    """
    m_arr, p_arr = np.broadcast_arrays(_as_m(m), _as_prob(p, "p"))
    threshold = m_arr - (m_arr + 1) // 2 + (0.5 if continuity else 0.0)
    mean = m_arr * p_arr
    sd = np.sqrt(m_arr * p_arr * (1.0 - p_arr))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (threshold - mean) / sd
    approx = special.ndtr(-z)  # upper tail computed directly
    # degenerate variance: W is exactly 0 (p = 0) or m (p = 1)
    approx = np.where(sd == 0.0, np.where(p_arr >= 1.0, 1.0, 0.0), approx)
    return _out(approx)


# ------------------------------------------------------------------------ flight plan
def plan_success(k: Any, m: Any, p: Any, q: Any, tie: str = "optimistic") -> float | np.ndarray:
    """Probability that a swarm flies a k-segment plan without a wrong decision.

    ``((1 - p_m)(1 - q_m))^k``: each segment needs a correct advice vote and a correct
    recognition vote (docs/model.md 3.3, ``abort`` mode). ``m = 1`` gives the single MAV's
    ``(1 - p)^k (1 - q)^k``.

    Parameters
    ----------
    k : int or array_like of int
        Number of segments, >= 0.
    m : int or array_like of int
        Swarm size, >= 1.
    p, q : float or array_like
        Recognition and advice error probabilities of one MAV, in [0, 1].
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of both votes.

    Returns
    -------
    float or ndarray
        The success probability.
    """
    _check_tie(tie)
    k_arr = np.asarray(k)
    if (
        k_arr.dtype == bool
        or not np.issubdtype(k_arr.dtype, np.number)
        or np.any(k_arr != np.floor(k_arr))
        or np.any(k_arr < 0)
    ):
        raise InputError(f"k must be a whole number >= 0, got {k!r}")
    m_arr = _as_m(m)
    s_p = _tails(m_arr, _as_prob(p, "p"), tie)[1]
    s_q = _tails(m_arr, _as_prob(q, "q"), tie)[1]
    with np.errstate(divide="ignore"):
        return _out(np.power(s_p * s_q, k_arr.astype(float)))


# ---------------------------------------------------------------- plurality (mavsim-java)
def single_vote_accuracy(d: Any, p: Any, q: Any) -> float | np.ndarray:
    """Probability that one MAV votes for the correct next hop (``mavsim-java``).

    At a landmark with ``d`` neighbours the MAV reads the advice, correct with probability
    ``1 - q``, else a uniformly random other neighbour; it follows the advice with
    probability ``1 - p``, else a uniformly random neighbour other than the advised one
    (docs/model.md 3.4). The correct hop is voted if the advice was right and followed, or
    wrong and the random deviation hit the correct hop:

        a = (1 - p)(1 - q) + p q / (d - 1),   d >= 2;   a = 1 for d = 1.

    By symmetry each wrong neighbour gets ``(1 - a)/(d - 1)``.

    Parameters
    ----------
    d : int or array_like of int
        Degree of the landmark, >= 1.
    p, q : float or array_like
        Recognition and advice error probabilities, in [0, 1].

    Returns
    -------
    float or ndarray
        ``a``.
    """
    d_arr = _as_m(d, "d")
    p_arr, q_arr = _as_prob(p, "p"), _as_prob(q, "q")
    d_arr, p_arr, q_arr = np.broadcast_arrays(d_arr, p_arr, q_arr)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (1.0 - p_arr) * (1.0 - q_arr) + p_arr * q_arr / (d_arr - 1)
    return _out(np.where(d_arr == 1, 1.0, a))


@lru_cache(maxsize=1024)
def _plurality_win_given_correct(m: int, d: int, tie: str) -> np.ndarray:
    """``W[c]``: probability that the correct hop wins when it has ``c`` of ``m`` votes.

    The other ``n = m - c`` votes fall uniformly on the ``r = d - 1`` wrong neighbours,
    independently of ``a``. The correct hop wins if no wrong neighbour has more than ``c``
    votes; if ``j`` of them have exactly ``c`` it wins the tie with probability
    ``1/(j+1)`` (random), 1 (optimistic) or 0 (pessimistic). The counts are drawn bin by
    bin (bin i gets ``Binomial(remaining, 1/(bins left))``), tracking the remaining votes
    and the number of bins at ``c``: a dynamic programme of probabilities, with no
    factorials to overflow.
    """
    r = d - 1
    out = np.zeros(m + 1)
    # split[b][R, t]: probability that a bin, with b bins left, gets t of R remaining votes
    counts = np.arange(m + 1)
    split = {
        b: stats.binom.pmf(counts[None, :], counts[:, None], 1.0 / b) for b in range(1, r + 1)
    }
    for c in range(1, m + 1):  # c = 0 never wins for m >= 1
        n = m - c
        # state[R, j]: R votes still to place, j wrong bins with exactly c votes so far
        state = np.zeros((n + 1, r + 1))
        state[n, 0] = 1.0
        for bins_left in range(r, 0, -1):
            new = np.zeros_like(state)
            table = split[bins_left]
            for take in range(min(c, n) + 1):
                src = state[take:, :] * table[take : n + 1, take, None]
                if take == c:
                    new[: n + 1 - take, 1:] += src[:, :-1]
                else:
                    new[: n + 1 - take, :] += src
            state = new
        at_c = state[0, :]  # every vote placed
        j = np.arange(r + 1)
        if tie == "random":
            weight = 1.0 / (j + 1)
        elif tie == "optimistic":
            weight = np.ones(r + 1)
        else:
            weight = (j == 0).astype(float)
        out[c] = float(np.dot(at_c, weight))
    return out


def plurality_accuracy(m: Any, d: Any, p: Any, q: Any, tie: str = "random") -> float | np.ndarray:
    """Probability that a plurality vote of ``m`` MAVs picks the correct next hop.

    The ``mavsim-java`` rule (docs/model.md 3.4): every MAV votes independently, for the
    correct hop with probability ``a`` (:func:`single_vote_accuracy`) and for each of the
    ``d - 1`` wrong neighbours with ``(1 - a)/(d - 1)``; the swarm moves to the most voted
    neighbour. Exact: ``sum_c Binomial(c; m, a) W[c]`` with ``W`` from a dynamic
    programme over the wrong neighbours' vote counts (cached per ``(m, d, tie)``).

    Parameters
    ----------
    m : int or array_like of int
        Swarm size, >= 1.
    d : int or array_like of int
        Degree of the landmark (number of candidate next hops), >= 1. ``d = 1``: 1.
    p, q : float or array_like
        Recognition and advice error probabilities, in [0, 1].
    tie : {"random", "optimistic", "pessimistic"}
        Ties among the top-voted neighbours: a fair draw among them (the preset's
        default), the correct hop wins any tie it is in, or it loses them all.

    Returns
    -------
    float or ndarray
        The accuracy. For ``d = 2`` it equals ``majority_success(m, p + q - 2 p q, tie)``:
        two candidates make plurality a binary majority with per-MAV error ``1 - a``.

    Examples
    --------
    >>> round(plurality_accuracy(1, 4, 0.1, 0.2), 6)  # = (0.9)(0.8) + 0.02/3
    0.726667
    """
    _check_tie(tie, PLURALITY_TIE_POLICIES)
    m_arr, d_arr = _as_m(m), _as_m(d, "d")
    a = np.asarray(single_vote_accuracy(d_arr, p, q), dtype=float)
    m_arr, d_arr, a = np.broadcast_arrays(m_arr, d_arr, a)
    result = np.empty(a.shape, dtype=float)
    for mi, di in {(int(x), int(y)) for x, y in zip(m_arr.ravel(), d_arr.ravel(), strict=True)}:
        mask = (m_arr == mi) & (d_arr == di)
        if di == 1:
            result[mask] = 1.0
            continue
        win = _plurality_win_given_correct(mi, di, tie)
        c = np.arange(mi + 1)
        pmf = _binom_pmf(c[None, :], mi, a[mask][:, None])
        result[mask] = np.clip(pmf @ win, 0.0, 1.0)
    return _out(result)
