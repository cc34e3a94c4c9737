"""Decision rules and tie policies: one registry, scalar and vectorised code side by side.

A :class:`DecisionRule` says which values qualify from the votes a MAV holds
(docs/model.md, Algorithms 1-2); a :class:`TiePolicy` settles the case where several
qualify. Each has a scalar implementation, used by the discrete-event engines on one
MAV's tally, and may have a vectorised one, used by the fast engine (:mod:`mavsim.sim.fast`)
on many groups at once. An engine asks :func:`engine_problems` (or :func:`require`) for
what it needs and refuses a rule or policy that lacks it, instead of running something
else. Adding a rule or a policy is one subclass here plus its name in :mod:`mavsim.names`;
the registries check at import time that the two agree.

Both implementations of a policy read the shared coin the same way: a fair pick takes the
``min(int(u t), t - 1)``-th of the ``t`` tied values in ascending order.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError, InputError
from mavsim.names import DECISION_RULES, MODELS, TIE_POLICIES

__all__ = [
    "MODELS",
    "NO_WEIGHT",
    "DecisionRule",
    "TieGroups",
    "TiePolicy",
    "Weight",
    "WeightArrays",
    "add_weight",
    "engine_problems",
    "get_rule",
    "get_tie_policy",
    "majority_threshold",
    "model_problems",
    "require",
    "tie_policies_for",
    "vote_weight",
    "vote_weights",
]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]
V = TypeVar("V", bound=Hashable)

#: Relative tolerance under which two weighted sums are a tie (that of the closed form,
#: :func:`mavsim.theory_beyond.weighted_vote_error`).
WEIGHT_TIE_RTOL = 1e-9

#: The weight of one vote: (1 if certain (p = 0) else 0, its finite log-odds).
Weight = tuple[int, float]

#: The weight of no vote.
NO_WEIGHT: Weight = (0, 0.0)

#: Per-value sums of weights of many groups: (certain counts, log-odds sums), (G, D) each.
WeightArrays = tuple[IntArray, FloatArray]


def majority_threshold(n: int) -> int:
    """Votes needed to adopt a value under the majority rule: ``ceil(n/2)``.

    Parameters
    ----------
    n : int
        The quorum base (planned swarm size or MAVs alive), >= 1.

    Examples
    --------
    >>> [majority_threshold(n) for n in (1, 2, 3, 4, 5)]
    [1, 1, 2, 2, 3]
    """
    if n < 1:
        raise ValueError(f"quorum base must be >= 1, got {n}")
    return (n + 1) // 2


def _overrides(obj: object, base: type, method: str) -> bool:
    """Whether `obj`'s class overrides `base`'s default `method`."""
    return getattr(type(obj), method) is not getattr(base, method)


# ------------------------------------------------------------------ decision rules
class DecisionRule(ABC):
    """Which values qualify for adoption from a tally of votes.

    Attributes
    ----------
    name : str
        The name used in scenarios (``decision.rule``).
    models : tuple of str
        The models that vote by this rule.
    """

    name: ClassVar[str]
    models: ClassVar[tuple[str, ...]] = MODELS

    #: The rule reads the voters' weights (:func:`vote_weight`); the engines tally them.
    weighted: ClassVar[bool] = False

    @abstractmethod
    def winners(
        self, counts: Mapping[V, int], n: int, weights: Mapping[V, Weight] | None = None
    ) -> list[V]:
        """The qualifying values of one tally (scalar; empty: the MAV keeps its reading).

        Parameters
        ----------
        counts : mapping of value to int
            Votes per value, the MAV's own included (at least one vote).
        n : int
            The quorum base (planned swarm size or MAVs alive).
        weights : mapping of value to (int, float), optional
            The summed :func:`vote_weight` of each value's voters (weighted rules only).
        """

    def qualify_many(
        self, counts: IntArray, n: IntArray, weights: WeightArrays | None = None
    ) -> BoolArray:
        """``qualify[g, v]``: value v qualifies in group g (vectorised).

        Parameters
        ----------
        counts : ndarray of int, shape (G, D)
            Votes per value of each group.
        n : ndarray of int, shape (G,)
            The quorum base of each group.
        weights : (ndarray of int, ndarray of float), each shape (G, D), optional
            The summed :func:`vote_weights` of each value's voters (weighted rules only).
        """
        raise EngineError(f"decision.rule {self.name}: has no vectorised form")

    @property
    def vectorised(self) -> bool:
        """Whether :meth:`qualify_many` is implemented."""
        return _overrides(self, DecisionRule, "qualify_many")


class Majority(DecisionRule):
    """Algorithms 1-2: a value with at least ``ceil(n/2)`` votes, else one's own reading."""

    name = "majority"
    models = ("paper",)

    def winners(
        self, counts: Mapping[V, int], n: int, weights: Mapping[V, Weight] | None = None
    ) -> list[V]:
        need = majority_threshold(n)
        return [v for v, c in counts.items() if c >= need]

    def qualify_many(
        self, counts: IntArray, n: IntArray, weights: WeightArrays | None = None
    ) -> BoolArray:
        need = (np.asarray(n, dtype=np.int64) + 1) // 2
        return np.asarray((counts >= need[:, None]) & (counts > 0))


class Plurality(DecisionRule):
    """The original Java rule: the most voted values (several are a tie)."""

    name = "plurality"

    def winners(
        self, counts: Mapping[V, int], n: int, weights: Mapping[V, Weight] | None = None
    ) -> list[V]:
        top = max(counts.values())
        return [v for v, c in counts.items() if c == top]

    def qualify_many(
        self, counts: IntArray, n: IntArray, weights: WeightArrays | None = None
    ) -> BoolArray:
        top = counts.max(axis=1)
        return np.asarray((counts == top[:, None]) & (top[:, None] > 0))


class Weighted(DecisionRule):
    """The log-odds weighted vote: the value whose voters weigh most (docs/model.md 3.3).

    A vote of a MAV with error probability ``p`` weighs ``log((1 - p)/p)``
    (:func:`vote_weight`), the maximum-likelihood rule for known accuracies
    (:func:`mavsim.theory_beyond.weighted_vote_error`). A vote with ``p = 0`` is certain:
    it outweighs every finite weight (the values with the most certain votes compete,
    then their finite sums). Sums within ``WEIGHT_TIE_RTOL`` times the total weight held
    are a tie, as the closed form merges them; the tie policy settles it. The value is
    chosen among those voted for, whatever the quorum base.
    """

    name = "weighted"
    models = ("paper",)
    weighted = True

    def winners(
        self, counts: Mapping[V, int], n: int, weights: Mapping[V, Weight] | None = None
    ) -> list[V]:
        if weights is None:
            raise EngineError("decision.rule weighted: the engine passed no vote weights")
        voted = [v for v, c in counts.items() if c > 0]
        top_certain = max(weights[v][0] for v in voted)
        best = [v for v in voted if weights[v][0] == top_certain]
        top = max(weights[v][1] for v in best)
        tol = WEIGHT_TIE_RTOL * sum(weights[v][1] for v in voted)
        return [v for v in best if weights[v][1] >= top - tol]

    def qualify_many(
        self, counts: IntArray, n: IntArray, weights: WeightArrays | None = None
    ) -> BoolArray:
        if weights is None:
            raise EngineError("decision.rule weighted: the engine passed no vote weights")
        certain, log_odds = weights
        voted = counts > 0
        top_certain = np.where(voted, certain, -1).max(axis=1)
        best = voted & (certain == top_certain[:, None])
        top = np.where(best, log_odds, -np.inf).max(axis=1)
        tol = WEIGHT_TIE_RTOL * np.where(voted, log_odds, 0.0).sum(axis=1)
        return np.asarray(best & (log_odds >= (top - tol)[:, None]))


def vote_weight(p: float) -> Weight:
    """The weight of a vote cast by a MAV that errs with probability `p` (scalar).

    ``log((1 - p)/p)`` for ``0 < p < 1/2``; a MAV that never errs (``p = 0``) casts a
    certain vote ``(1, 0)``; a MAV no better than a coin (``p >= 1/2``) weighs nothing.

    Examples
    --------
    >>> vote_weight(0.0), vote_weight(0.5)
    ((1, 0.0), (0, 0.0))
    >>> round(vote_weight(0.1)[1], 6)
    2.197225
    """
    if p <= 0.0:
        return (1, 0.0)
    if p >= 0.5:
        return (0, 0.0)
    return (0, math.log1p(-p) - math.log(p))


def vote_weights(p: Any) -> WeightArrays:
    """:func:`vote_weight` of every entry of `p` (vectorised, same shape)."""
    arr = np.asarray(p, dtype=np.float64)
    certain = (arr <= 0.0).astype(np.int64)
    inner = (arr > 0.0) & (arr < 0.5)
    safe = np.where(inner, arr, 0.25)
    return certain, np.where(inner, np.log1p(-safe) - np.log(safe), 0.0)


def add_weight(a: Weight, b: Weight) -> Weight:
    """The sum of two weights."""
    return (a[0] + b[0], a[1] + b[1])


# -------------------------------------------------------------------- tie policies
@dataclass(frozen=True)
class TieGroups:
    """The T tied groups of a vectorised decision, for :meth:`TiePolicy.settle_many`.

    Attributes
    ----------
    qualify : ndarray of bool, shape (T, D)
        The tied values of each group (at least two per row).
    n_tied : ndarray of int, shape (T,)
        ``qualify.sum(axis=1)``.
    counts : ndarray of int, shape (T, D)
        Votes per value.
    correct : ndarray of int, shape (T,)
        The correct value of each group.
    draw : callable
        ``draw(rows)``: one shared uniform in [0, 1) for each group ``rows`` (indices into
        these T groups); called only where a fair pick is needed.
    order : ndarray of int, shape (T, D), or None
        The rank of each value for ordered policies (default: the value itself).
    """

    qualify: BoolArray
    n_tied: IntArray
    counts: IntArray
    correct: IntArray
    draw: Callable[[IntArray], FloatArray]
    order: IntArray | None = None

    def fair_pick(self, rows: IntArray) -> IntArray:
        """A fair pick among the tied values of groups `rows`, one coin each."""
        if rows.size == 0:
            return np.zeros(0, dtype=np.int64)
        u = np.asarray(self.draw(rows), dtype=np.float64)
        n_tied = self.n_tied[rows]
        k = np.minimum((u * n_tied).astype(np.int64), n_tied - 1)
        q = self.qualify[rows]
        csum = np.cumsum(q, axis=1)
        return np.argmax(q & (csum == (k + 1)[:, None]), axis=1).astype(np.int64)

    def lowest(self) -> IntArray:
        """The tied value of lowest rank in each group."""
        rank = (
            np.broadcast_to(np.arange(self.qualify.shape[1]), self.qualify.shape)
            if self.order is None
            else self.order
        )
        masked = np.where(self.qualify, rank, np.iinfo(np.int64).max)
        return np.argmin(masked, axis=1).astype(np.int64)


def _fair(tied: Sequence[V], coin: Callable[[], float]) -> V:
    ordered = sorted(tied)  # type: ignore[type-var]  # values are str or int ids
    return ordered[min(int(coin() * len(ordered)), len(ordered) - 1)]


class TiePolicy(ABC):
    """How an exact tie among qualifying values is settled.

    Attributes
    ----------
    name : str
        The name used in scenarios (``decision.tie_break``).
    models : tuple of str
        The models that have this policy.
    needs_legacy_terrain : bool
        The policy reads the vertex line numbers of a legacy map.
    ordered : bool
        The policy ranks the tied values (the vectorised form reads ``TieGroups.order``).
    """

    name: ClassVar[str]
    models: ClassVar[tuple[str, ...]] = MODELS
    needs_legacy_terrain: ClassVar[bool] = False
    ordered: ClassVar[bool] = False

    @abstractmethod
    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        """The value chosen among `tied` (scalar).

        Parameters
        ----------
        tied : sequence
            The tied values (at least two), in the order the votes arrived.
        own : value or None
            The deciding MAV's own reading (None: the group decides as one).
        correct : value or None
            The correct value (the engine knows the truth, the MAV does not).
        coin : callable
            Returns the group's shared uniform in [0, 1); called only for a fair pick.
        rank : callable, optional
            Rank of a value for ordered policies (``legacy_hash``).
        """

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        """The value chosen in each tied group (vectorised).

        Returns
        -------
        pick : ndarray of int, shape (T,)
            The value adopted by the MAVs that do not keep their reading (-1: none).
        keep_own : ndarray of bool, shape (T, D), or None
            The values whose MAVs keep their own reading (None: nobody does).
        """
        raise EngineError(f"decision.tie_break {self.name}: has no vectorised form")

    @property
    def vectorised(self) -> bool:
        """Whether :meth:`settle_many` is implemented."""
        return _overrides(self, TiePolicy, "settle_many")


class Optimistic(TiePolicy):
    """A tie that includes the correct value goes to it (the paper's formula)."""

    name = "optimistic"

    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        if correct is not None and correct in tied:
            return correct
        return _fair(tied, coin)

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        t = ties.correct.size
        pick = ties.correct.copy()
        need = np.flatnonzero(~ties.qualify[np.arange(t), ties.correct])
        pick[need] = ties.fair_pick(need)
        return pick, None


class Random(TiePolicy):
    """A fair draw with a coin shared by the deciding group (the ``ties`` stream)."""

    name = "random"

    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        return _fair(tied, coin)

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        return ties.fair_pick(np.arange(ties.correct.size)), None


class LowestId(TiePolicy):
    """The tied value with the smallest id."""

    name = "lowest_id"
    ordered = True

    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        return sorted(tied)[0]  # type: ignore[type-var]

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        return ties.lowest(), None


class Own(TiePolicy):
    """Each MAV keeps its own reading if tied; the others take the shared coin's pick."""

    name = "own"
    models = ("paper",)  # a mavsim-java swarm never splits

    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        if own is not None and own in tied:
            return own
        return _fair(tied, coin)

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        pick = np.full(ties.correct.size, -1, dtype=np.int64)
        # the coin is only read when some voter's reading is outside the tie
        outside = (ties.counts > 0) & ~ties.qualify
        need = np.flatnonzero(outside.any(axis=1))
        pick[need] = ties.fair_pick(need)
        return pick, ties.qualify.copy()


class LegacyHash(TiePolicy):
    """The original's Java HashMap order: the smallest ``line mod 16``, first voter first."""

    name = "legacy_hash"
    models = ("mavsim-java",)
    needs_legacy_terrain = True
    ordered = True

    def settle(
        self,
        tied: Sequence[V],
        *,
        own: V | None,
        correct: V | None,
        coin: Callable[[], float],
        rank: Callable[[V], int] | None = None,
    ) -> V:
        if rank is None:
            raise EngineError("legacy_hash ties need the vertex lines of a legacy map")
        return min(tied, key=rank)  # min() keeps the first of equal keys

    def settle_many(self, ties: TieGroups) -> tuple[IntArray, BoolArray | None]:
        if ties.order is None:
            raise EngineError("legacy_hash ties need the vertex lines of a legacy map")
        return ties.lowest(), None


# ---------------------------------------------------------------------- registries
RuleOrPolicy = TypeVar("RuleOrPolicy", DecisionRule, TiePolicy)


def _registry(names: tuple[str, ...], items: Iterable[RuleOrPolicy]) -> dict[str, RuleOrPolicy]:
    """Map names to items, checking that the names are exactly `names`, in order."""
    reg = {it.name: it for it in items}
    if tuple(reg) != names:
        raise RuntimeError(f"registry keys {tuple(reg)} differ from mavsim.names {names}")
    return reg


_RULES: dict[str, DecisionRule] = _registry(DECISION_RULES, (Majority(), Plurality(), Weighted()))
_TIES: dict[str, TiePolicy] = _registry(
    TIE_POLICIES, (Optimistic(), Random(), LowestId(), Own(), LegacyHash())
)


def get_rule(name: str) -> DecisionRule:
    """The decision rule called `name`.

    Raises
    ------
    InputError
        For an unknown name, listing the allowed ones.
    """
    try:
        return _RULES[name]
    except KeyError:
        raise InputError(
            f"decision.rule: unknown rule {name!r}; allowed: {', '.join(_RULES)}"
        ) from None


def get_tie_policy(name: str) -> TiePolicy:
    """The tie policy called `name`.

    Raises
    ------
    InputError
        For an unknown name, listing the allowed ones.
    """
    try:
        return _TIES[name]
    except KeyError:
        raise InputError(
            f"decision.tie_break: unknown tie policy {name!r}; allowed: {', '.join(_TIES)}"
        ) from None


def tie_policies_for(model: str, *, vectorised: bool = False) -> tuple[str, ...]:
    """The tie policies of `model` (those with a vectorised form if `vectorised`)."""
    return tuple(
        n for n, t in _TIES.items() if model in t.models and (t.vectorised or not vectorised)
    )


def model_problems(model: str, rule: str, tie: str) -> list[str]:
    """What `model` lacks to decide by `rule` and settle ties by `tie` (empty: nothing)."""
    problems = []
    registries: tuple[tuple[str, str, Mapping[str, Any]], ...] = (
        ("decision.rule", rule, _RULES),
        ("decision.tie_break", tie, _TIES),
    )
    for key, name, reg in registries:
        allowed = [n for n, it in reg.items() if model in it.models]
        if name not in allowed:
            problems.append(f"{key} is {name}; the {model} model allows {', '.join(allowed)}")
    return problems


def engine_problems(rule: str, tie: str, *, vectorised: bool) -> list[str]:
    """What an engine lacks to run `rule` and `tie` (empty: nothing).

    Parameters
    ----------
    rule, tie : str
        ``decision.rule`` and ``decision.tie_break``.
    vectorised : bool
        The engine needs the vectorised implementations (the fast engine).
    """
    problems = []
    for key, name, lookup in (
        ("decision.rule", rule, get_rule),
        ("decision.tie_break", tie, get_tie_policy),
    ):
        try:
            item: Any = lookup(name)
        except InputError as exc:
            problems.append(str(exc))
            continue
        if vectorised and not item.vectorised:
            problems.append(f"{key} {name} has no vectorised implementation (fast needs one)")
    return problems


def require(rule: str, tie: str, *, vectorised: bool) -> tuple[DecisionRule, TiePolicy]:
    """The rule and the policy an engine runs, or :class:`EngineError` if it cannot.

    Raises
    ------
    EngineError
        Naming the scenario keys at fault (unknown names included).
    """
    problems = engine_problems(rule, tie, vectorised=vectorised)
    if problems:
        raise EngineError("; ".join(problems))
    return _RULES[rule], _TIES[tie]
