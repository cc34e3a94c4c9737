"""Closed forms for partial connectivity and for recovery (docs/theory.md, "Connectivity").

Quorum rules under partial connectivity
    A MAV of a group of ``m`` decides from the ``h + 1`` votes it holds: its own and the
    ``h`` it heard. With binary alternatives each vote is correct with probability
    ``1 - p``, independently, so the correct votes it holds are ``C ~ Bin(h + 1, 1 - p)``
    and its own vote is correct with probability ``c / (h + 1)`` given ``C = c``. Its
    quorum base is ``N = m`` (``planned``; also ``alive`` while no MAV has dropped out)
    or ``N = h + 1`` (``heard``) and the threshold ``t = ceil(N / 2)``:

    - ``C >= t > W`` (``W = h + 1 - C``): it adopts the correct value;
    - ``W >= t > C``: the wrong value;
    - both reach ``t`` (only ``C = W``): a tie, settled by the tie policy;
    - neither: it keeps its own reading (never under ``heard``, where one of the two
      always reaches ``ceil((h + 1)/2)``).

    :func:`heard_vote_success` is this probability for a fixed ``h`` (a formation whose
    geometry fixes who hears whom); under independent loss ``loss`` per message,
    ``h ~ Bin(m - 1, 1 - loss)`` and :func:`quorum_vote_success` is the binomial mixture
    ``sum_h C(m-1, h) (1-loss)^h loss^(m-1-h) heard_vote_success(h, ...)``. With everyone
    heard (``h = m - 1``) every rule gives the paper's ``1 - p_m``.
Backtrack
    :func:`backtrack_success`: the probability that a group following the ``backtrack``
    policy of docs/model.md (a stack of confirmed landmarks, re-recognition on the way
    back, ``max_retries`` detected mistakes per confirmation) reaches the
    target of a ``k``-segment plan, when its decisions err independently with ``p``
    (recognition) and ``q`` (advice), alternatives are binary and the landmark graph has
    no triangle, so a wrong reading never looks like the expected landmark (a mistake is
    always detected at the next recognition). For a swarm of odd ``m`` with an ideal
    radio and the planned quorum the group never splits and ``p``, ``q`` are ``p_m``,
    ``q_m``. Special cases: ``max_retries = 0`` is abort, ``((1-p)(1-q))^k``; ``p = 0``
    gives ``(1 - q^(R+1))^k``.

The functions accept Python numbers or :class:`fractions.Fraction` (the result is then
exact) and raise :class:`mavsim.errors.InputError` on out-of-range input.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any, TypeVar

import numpy as np

from mavsim.errors import InputError
from mavsim.names import QUORUM_RULES

__all__ = ["QUORUM_RULES", "backtrack_success", "heard_vote_success", "quorum_vote_success"]

#: Share (numerator, denominator) of a tie that goes to the correct value, per tie policy
#: (``own``: the MAV's own reading, correct in half of the tied cases as C = W).
_TIE_RIGHT: dict[str, tuple[int, int]] = {
    "optimistic": (1, 1),
    "random": (1, 2),
    "own": (1, 2),
    "pessimistic": (0, 1),
}

Num = TypeVar("Num", float, Fraction)


def _prob(x: Any, name: str) -> Any:
    if not (0 <= x <= 1):
        raise InputError(f"{name} must be a probability in [0, 1], got {x!r}")
    return x


def _whole(x: int, name: str, lo: int) -> int:
    if isinstance(x, bool) or int(x) != x or x < lo:
        raise InputError(f"{name} must be a whole number >= {lo}, got {x!r}")
    return int(x)


def heard_vote_success(
    h: int, m: int, p: Num, quorum: str = "heard", tie: str = "optimistic"
) -> Num:
    """Probability that a MAV holding its own and `h` heard votes adopts the correct value.

    Parameters
    ----------
    h : int
        Votes heard from the other MAVs, ``0 <= h <= m - 1``.
    m : int
        The group's planned size (the quorum base of ``planned`` and ``alive``).
    p : float or Fraction
        Probability that one reading is wrong (binary alternatives).
    quorum : {"planned", "alive", "heard"}
        ``alive`` is ``planned`` here: no MAV of the group has dropped out.
    tie : {"optimistic", "random", "own", "pessimistic"}
        How an exact tie is settled.

    Returns
    -------
    float or Fraction

    Examples
    --------
    >>> heard_vote_success(0, 5, Fraction(1, 5), "planned")  # alone: its own reading
    Fraction(4, 5)
    >>> heard_vote_success(1, 5, Fraction(1, 5), "heard")  # 2 votes, a tie is optimistic
    Fraction(24, 25)
    """
    m = _whole(m, "m", 1)
    h = _whole(h, "h", 0)
    if h > m - 1:
        raise InputError(f"h must be at most m - 1 = {m - 1}, got {h}")
    p = _prob(p, "p")
    if quorum not in QUORUM_RULES:
        raise InputError(f"quorum must be one of {', '.join(QUORUM_RULES)}; got {quorum!r}")
    if tie not in _TIE_RIGHT:
        raise InputError(f"tie must be one of {', '.join(_TIE_RIGHT)}; got {tie!r}")
    n = h + 1
    base = n if quorum == "heard" else m
    need = (base + 1) // 2
    right = 1 - p
    tie_num, tie_den = _TIE_RIGHT[tie]
    total = p * 0  # a zero of the input's type
    for c in range(n + 1):
        w = n - c
        pmf = math.comb(n, c) * right**c * p**w
        if c >= need and w >= need:
            total += pmf * tie_num / tie_den
        elif c >= need:
            total += pmf
        elif w < need:  # nobody reached the quorum: its own reading, correct in c of n
            total += pmf * c / n  # exact for a Fraction: int products and quotients
    return total


def quorum_vote_success(
    m: int, p: Num, loss: Num, quorum: str = "planned", tie: str = "optimistic"
) -> Num:
    """Per-MAV probability of a correct decision when each message is lost with `loss`.

    The binomial mixture ``sum_h Bin(h; m - 1, 1 - loss) heard_vote_success(h, m, p)``.

    Parameters
    ----------
    m : int
        Group size.
    p : float or Fraction
        Probability that one reading is wrong (binary alternatives).
    loss : float or Fraction
        Independent loss probability of each (sender, receiver) message.
    quorum, tie
        As in :func:`heard_vote_success`.

    Returns
    -------
    float or Fraction

    Examples
    --------
    >>> quorum_vote_success(3, Fraction(1, 10), Fraction(0))  # everyone heard: 1 - p_3
    Fraction(243, 250)
    """
    m = _whole(m, "m", 1)
    loss = _prob(loss, "loss")
    got = 1 - loss
    total = p * 0
    for h in range(m):
        weight = math.comb(m - 1, h) * got**h * loss ** (m - 1 - h)
        if weight:
            total += weight * heard_vote_success(h, m, p, quorum, tie)
    return total


def backtrack_success(
    k: int, p: float | Fraction, q: float | Fraction, max_retries: int
) -> float | Fraction:
    """Probability that ``backtrack`` reaches the target of a `k`-segment plan.

    The exact absorption probability of the policy's Markov chain (module docstring).
    ``A(j, r)``: success from plan landmark ``j`` (the top of the stack; the group truly
    is there) with ``r`` retries spent since its last confirmation; ``V(j, r)``: success
    after a detected mistake, flying back to ``j``. With ``s = (1-p)(1-q)``::

        A(j, r) = s A(j+1, 0) + (1 - s) V(j, r+1)      (A(k, .) = 1, V(., R+1) = 0)
        V(j, r) = (1 - p) A(j, r) + p V(j-1, r)        (V(0, r) = A(0, r))

    Every ``A(., r)`` is affine in the vector ``a = A(., 0)`` (from ``r = R`` down), and
    ``a`` solves the resulting ``k x k`` linear system (a confirmation after a pop makes
    the chain cyclic, so there is no closed recursion).

    Parameters
    ----------
    k : int
        Segments, >= 1.
    p, q : float or Fraction
        Error probability of a recognition and of an advice decision of the group.
    max_retries : int
        ``decision.max_retries``, >= 0.

    Returns
    -------
    float or Fraction
        Exact (a Fraction) when `p` and `q` are Fractions.

    Examples
    --------
    >>> backtrack_success(2, Fraction(0), Fraction(1, 2), 1)  # (1 - q^2)^k
    Fraction(9, 16)
    >>> backtrack_success(1, Fraction(1, 5), Fraction(1, 5), 2)  # 1 - (1 - s)^3
    Fraction(14896, 15625)
    """
    k = _whole(k, "k", 1)
    retries = _whole(max_retries, "max_retries", 0)
    _prob(p, "p")
    _prob(q, "q")
    exact = isinstance(p, Fraction) or isinstance(q, Fraction)
    # Fractions all through for an exact result, else floats
    p, q = (Fraction(p), Fraction(q)) if exact else (float(p), float(q))
    dtype: Any = object if exact else np.float64
    one: Any = Fraction(1) if exact else 1.0
    s = (one - p) * (one - q)
    # shift: A(j, .) gains s A(j+1, 0) (a constant s at the last landmark)
    shift = np.zeros((k, k), dtype=dtype)
    for j in range(k - 1):
        shift[j, j + 1] = s
    const = np.zeros(k, dtype=dtype)
    const[k - 1] = s
    # back[j, i]: weight of A(i, r) in V(j, r): the walk back passes j, j-1, ..., i
    back = np.zeros((k, k), dtype=dtype)
    for j in range(k):
        for i in range(1, j + 1):
            back[j, i] = p ** (j - i) * (one - p)
        back[j, 0] = p**j
    mat, vec = shift.copy(), const.copy()  # A(., R) = mat a + vec
    for _ in range(retries):  # A(., r) = shift a + const + (1 - s) back A(., r + 1)
        mat = shift + (one - s) * (back @ mat)
        vec = const + (one - s) * (back @ vec)
    system = np.eye(k, dtype=dtype) - mat
    if exact:
        return _solve_exact(system, vec)[0]
    return float(np.linalg.solve(system.astype(float), vec.astype(float))[0])


def _solve_exact(a: np.ndarray, b: np.ndarray) -> list[Fraction]:
    """Solve ``a x = b`` in exact rationals (Gauss-Jordan; `a` is non-singular here)."""
    n = len(b)
    rows = [[Fraction(v) for v in a[i]] + [Fraction(b[i])] for i in range(n)]
    for col in range(n):
        pivot = next(r for r in range(col, n) if rows[r][col] != 0)
        rows[col], rows[pivot] = rows[pivot], rows[col]
        lead = rows[col][col]
        rows[col] = [v / lead for v in rows[col]]
        for r in range(n):
            if r != col and rows[r][col] != 0:
                f = rows[r][col]
                rows[r] = [v - f * w for v, w in zip(rows[r], rows[col], strict=True)]
    return [rows[i][n] for i in range(n)]
