"""The ``paper`` model's k-hop path plans for the fast engine, drawn many at a time.

:class:`_PathSampler` draws plans with the distribution of
:func:`mavsim.mission.make_mission` (docs/model.md 3.2) and builds every plan of a batch
that was not met before in one vectorised pass (:func:`_plan_arrays`): bounded
breadth-first searches from all their sources at once, the landmarks on some k-hop path
of each pair, and the layered least-length dynamic programme of
:func:`mavsim.mission.make_mission` across all pairs, layer by layer, on the landmark
graph's CSR arrays. A plan is a row of integer arrays (waypoint ranks, leg lengths,
candidate counts); the :class:`_Plan` of strings that the ``lowest_id`` tie policy reads
is built only when asked for.

A search state is ``pair * L + landmark`` (L landmarks): a chunk of pairs is one array
per layer, marked in two dense scratch arrays of the chunk's states (hops from the
source, position in a layer) that are reset entry by entry, so no step sorts or
allocates per plan and none runs in Python per plan or per landmark.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, overload

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError, InputError

if TYPE_CHECKING:
    from mavsim.terrain.landmarks import LandmarkGraph

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

#: Search states (pair, landmark) of the pairs whose plans are built together: each
#: state has an entry in two scratch arrays (12 bytes), so 2 Mi states are 24 MiB.
_STATES_MAX = 2**21


@dataclass(frozen=True)
class _Plan:
    """One flight plan as the arrays the paper kernel reads (k segments).

    ``adv_values[i]`` lists the advice values at waypoint i (the correct next landmark
    first, then the other candidates, sorted); ``rec_values[i]`` the recognition values
    on arrival at waypoint i+1 (the true landmark first, then its neighbours, the
    confusable landmarks). With ``binary`` alternatives one of the others is the single
    wrong option of that decision point (drawn per replication, as the DES does).
    """

    waypoints: tuple[str, ...]
    leg_m: FloatArray
    adv_values: tuple[tuple[str, ...], ...]
    rec_values: tuple[tuple[str, ...], ...]
    n_adv: IntArray  # number of other candidates at each decision point
    n_rec: IntArray


def _make_plan(lgraph: LandmarkGraph, waypoints: Sequence[str]) -> _Plan:
    legs = np.array(
        [lgraph.length_m(a, b) for a, b in itertools.pairwise(waypoints)], dtype=np.float64
    )
    adv: list[tuple[str, ...]] = []
    rec: list[tuple[str, ...]] = []
    for a, b in itertools.pairwise(waypoints):
        wrong_a = [c for c in lgraph.candidates(a) if c != b]
        wrong_b = [c for c in lgraph.candidates(b) if c != b]
        adv.append((b, *wrong_a))
        rec.append((b, *wrong_b))
    n_adv = np.array([len(v) - 1 for v in adv], dtype=np.int64)
    n_rec = np.array([len(v) - 1 for v in rec], dtype=np.int64)
    return _Plan(tuple(waypoints), legs, tuple(adv), tuple(rec), n_adv, n_rec)


# ------------------------------------------------------------------- batched searches
def _expand(
    indptr: NDArray[Any], indices: NDArray[Any], states: IntArray, n: int
) -> tuple[IntArray, IntArray, IntArray]:
    """Every edge out of `states`: (state index, CSR entry, the neighbour's state)."""
    plan, node = np.divmod(states, n)
    start = indptr[node].astype(np.int64)
    count = indptr[node + 1].astype(np.int64) - start
    rep = np.repeat(np.arange(states.size), count)
    # the CSR entries of each state's row, laid end to end
    shift = np.cumsum(count) - count - start
    entry = np.arange(int(count.sum()), dtype=np.int64) - np.repeat(shift, count)
    return rep, entry, plan[rep] * n + indices[entry]


def _distinct(states: IntArray, stamp: NDArray[np.int64]) -> IntArray:
    """`states` without repeats (in first-kept order), by one scatter into `stamp`.

    Whichever write of a repeated state lands, exactly one of its copies finds its own
    position there. `stamp` entries written here are left for the caller to reset.
    """
    at = np.arange(states.size, dtype=np.int64)
    stamp[states] = at
    return states[stamp[states] == at]


@dataclass
class _Layers:
    """The landmarks on some k-hop path of each pair of a chunk, layer by layer.

    ``layers[l]``: the states (``pair * L + landmark``) of the landmarks ``v`` with
    ``hops(s, v) == l`` and ``hops(v, t) == k - l``, the set
    :func:`mavsim.mission.make_mission` restricts its programme to; ``layers[0]`` and
    ``layers[k]`` hold s and t in the pairs' order. ``slot[state]`` is a state's
    position in its layer (-1 off the layers); ``level[state]`` its hops from s (-1
    beyond k hops).
    """

    layers: list[IntArray]
    level: NDArray[np.int32]
    slot: NDArray[np.int64]


def _on_path_layers(
    hops: Any, src: IntArray, dst: IntArray, k: int, scratch: tuple[Any, Any]
) -> tuple[_Layers, IntArray]:
    """The :class:`_Layers` of pairs ``(src[i], dst[i])``, and every state it marked.

    Forward: the landmarks exactly l hops from s, breadth first, bounded by k hops.
    Backward from t: a landmark l hops from s next to one of the set's layer l + 1 is
    ``k - l`` hops from t (no fewer, since ``hops(s, t) == k``), and every landmark of
    the set has such a neighbour (the next one on its way to t). `scratch` is the
    ``(level, slot)`` pair of arrays, all -1, of at least ``len(src) * L`` entries.
    """
    n = hops.shape[0]
    level, slot = scratch
    plans = np.arange(src.size, dtype=np.int64) * n
    front = plans + src
    level[front] = 0
    seen = [front]
    for hop in range(1, k + 1):
        near = _expand(hops.indptr, hops.indices, front, n)[2]
        front = _distinct(near[level[near] < 0], slot)
        level[front] = hop
        seen.append(front)
    reached = np.concatenate(seen)
    slot[reached] = -1  # the stamps of _distinct
    layers = [plans + dst]
    for hop in range(k - 1, -1, -1):
        near = _expand(hops.indptr, hops.indices, layers[-1], n)[2]
        layers.append(_distinct(near[level[near] == hop], slot))
    layers.reverse()
    for layer in layers:
        slot[layer] = np.arange(layer.size)
    return _Layers(layers, level, slot), reached


def _least_paths(weights: Any, got: _Layers) -> tuple[IntArray, FloatArray]:
    """Each pair's least-length path through its layers: (ranks (P, k + 1), legs (P, k)).

    The programme of :func:`mavsim.mission.make_mission` on all pairs at once: a landmark
    of layer l keeps, among its neighbours in layer l - 1, the one of least summed length
    (the same float sums, edge by edge from s), ties to the lexicographically smallest
    path so far. A layer's paths are ranked in that order within each pair (by the rank
    of the path they extend, then by the landmark's id), so comparing two paths is
    comparing two ranks.
    """
    n = weights.shape[0]
    layers = got.layers
    size = layers[0].size
    cost = np.zeros(size)
    rank = np.arange(size, dtype=np.int64)  # layer 0: the pairs in order
    preds: list[IntArray] = []
    legs_of: list[FloatArray] = []
    for hop, (previous, layer) in enumerate(itertools.pairwise(layers), start=1):
        rep, entry, near = _expand(weights.indptr, weights.indices, previous, n)
        hit = np.flatnonzero((got.level[near] == hop) & (got.slot[near] >= 0))
        rep, entry, slot = rep[hit], entry[hit], got.slot[near[hit]]
        total = cost[rep] + weights.data[entry]
        order = np.lexsort((rank[rep], total, slot))  # by landmark, then length, then path
        first = order[np.r_[True, slot[order][1:] != slot[order][:-1]]]
        if first.size != layer.size:  # the hop and length matrices hold the same edges
            raise EngineError("a landmark on a k-hop path has no predecessor in its layer")
        at = slot[first]
        cost = np.empty(layer.size)
        cost[at] = total[first]
        pred = np.empty(layer.size, dtype=np.int64)
        pred[at] = rep[first]
        preds.append(pred)
        leg = np.empty(layer.size)
        leg[at] = weights.data[entry[first]]
        legs_of.append(leg)
        # a path's rank: that of the path it extends, then its landmark; the pairs stay
        # in order (layer 0 ranks them so), so ranks compare paths within each pair
        rank_next = np.empty(layer.size, dtype=np.int64)
        rank_next[np.lexsort((layer % n, rank[pred]))] = np.arange(layer.size)
        rank = rank_next
    k = len(preds)
    ranks = np.empty((size, k + 1), dtype=np.int64)
    legs = np.empty((size, k), dtype=np.float64)
    at = np.arange(size, dtype=np.int64)  # layer k: one target per pair, in order
    for hop in range(k, 0, -1):
        ranks[:, hop] = layers[hop][at] % n
        legs[:, hop - 1] = legs_of[hop - 1][at]
        at = preds[hop - 1][at]
    ranks[:, 0] = layers[0][at] % n
    return ranks, legs


def _plan_arrays(
    lgraph: LandmarkGraph, src: IntArray, dst: IntArray, k: int
) -> tuple[IntArray, FloatArray, IntArray, IntArray]:
    """The plans of endpoint pairs ``(src[i], dst[i])`` (ranks, ``dst[i]`` k hops away).

    Returns
    -------
    ranks : numpy.ndarray of int, shape (P, k + 1)
        The waypoints' ranks (their positions in ``lgraph.landmarks``).
    leg_m, n_adv, n_rec : numpy.ndarray, shape (P, k)
        As :func:`_make_plan` makes them: the legs' ``length_m``, the candidates at each
        waypoint but the next one, the candidates at the next waypoint but itself.
    """
    hops, weights = lgraph.hop_matrix(), lgraph.weight_matrix()
    n = hops.shape[0]
    degree = np.diff(hops.indptr).astype(np.int64)
    # a landmark among its own candidates (a loop) is no wrong option on arrival there
    owner = np.repeat(np.arange(n), degree)
    loops = np.bincount(owner[hops.indices == owner], minlength=n).astype(np.int64)
    # pairs searched together: their states fit in one scratch pair, reset after each
    step = max(1, min(src.size, _STATES_MAX // n))
    scratch = (np.full(step * n, -1, dtype=np.int32), np.full(step * n, -1, dtype=np.int64))
    ranks = np.empty((src.size, k + 1), dtype=np.int64)
    legs = np.empty((src.size, k), dtype=np.float64)
    for lo in range(0, src.size, step):
        hi = min(src.size, lo + step)
        got, reached = _on_path_layers(hops, src[lo:hi], dst[lo:hi], k, scratch)
        ranks[lo:hi], legs[lo:hi] = _least_paths(weights, got)
        scratch[0][reached] = -1
        for layer in got.layers:
            scratch[1][layer] = -1
    n_adv = degree[ranks[:, :-1]] - 1
    n_rec = degree[ranks[:, 1:]] - loops[ranks[:, 1:]]
    return ranks, legs, n_adv, n_rec


# ------------------------------------------------------------------- the sampler
class _Plans(Sequence[_Plan]):
    """The plans of some plan ids of a sampler, each built when first read."""

    def __init__(self, sampler: _PathSampler, ids: IntArray) -> None:
        self._sampler = sampler
        self._ids = ids

    def __len__(self) -> int:
        return int(self._ids.size)

    @overload
    def __getitem__(self, i: int) -> _Plan: ...

    @overload
    def __getitem__(self, i: slice) -> list[_Plan]: ...

    def __getitem__(self, i: int | slice) -> _Plan | list[_Plan]:
        if isinstance(i, slice):
            return [self._sampler.plan(int(j)) for j in self._ids[i]]
        return self._sampler.plan(int(self._ids[i]))

    def __iter__(self) -> Iterator[_Plan]:
        return (self._sampler.plan(int(j)) for j in self._ids)


class _PathSampler:
    """Draws k-hop path plans with the distribution of :func:`mavsim.mission.make_mission`.

    ``make_mission`` takes sources in a random order and keeps the first with a
    landmark exactly k hops away: a uniform source among those that have one; then a
    uniform target among them; then the least-length k-hop path (ties: the
    lexicographically smallest prefix, layer by layer). The sampler draws the same
    source and target distribution with two uniforms from the ``mission`` stream and
    keeps every plan met, so a batch whose endpoints were all met costs no Python work
    per replication, and the plans of the pairs not met yet are built together
    (:func:`_plan_arrays`).

    Nothing here is all-pairs: the k-hop target lists come from local searches
    (:func:`mavsim.terrain.csgraph.nodes_at_hops`), the plans from searches bounded by
    k hops around their endpoints, and the plan ids of the endpoint pairs met so far sit
    in a sorted key array. Any landmark graph size is served.

    Attributes
    ----------
    lgraph : LandmarkGraph
    k : int
        Segments of a plan.
    sources : tuple of int
        Ranks of the landmarks with some landmark exactly k hops away.
    targets : list of numpy.ndarray of int
        For each rank, the ranks exactly k hops away (sorted).
    """

    def __init__(self, lgraph: LandmarkGraph, k: int, targets: list[IntArray]) -> None:
        self.lgraph = lgraph
        self.k = k
        self.targets = targets
        self.sources = tuple(i for i, t in enumerate(targets) if t.size)
        tcnt = np.array([t.size for t in targets], dtype=np.int64)
        self._tcnt = tcnt
        self._tpad = np.zeros((len(targets), max(1, int(tcnt.max(initial=0)))), np.int32)
        for i in self.sources:
            self._tpad[i, : tcnt[i]] = targets[i]
        self._src = np.array(self.sources, dtype=np.int64)
        empty = np.zeros(0, dtype=np.int64)
        self._keys, self._kid = empty, empty  # source * L + target of each plan, sorted
        # per plan id: waypoint ranks and the kernel's arrays (grown by doubling)
        self._count = 0
        self._ranks = np.zeros((0, k + 1), dtype=np.int64)
        self._legs = np.zeros((0, k))
        self._n_adv = np.zeros((0, k), dtype=np.int64)
        self._n_rec = np.zeros((0, k), dtype=np.int64)
        self._built: dict[int, _Plan] = {}

    @classmethod
    def build(cls, lgraph: LandmarkGraph, k: int) -> _PathSampler:
        """The sampler of k-hop plans on `lgraph`.

        Raises
        ------
        InputError
            No landmark has another exactly k hops away (the message gives the diameter).
        """
        from mavsim.terrain.csgraph import nodes_at_hops

        targets = nodes_at_hops(lgraph.hop_matrix(), k)
        if not any(t.size for t in targets):
            raise InputError(
                f"mission.segments: {k} segments asked, but the landmark graph allows at "
                f"most {_diameter(lgraph, k)} (its diameter in hops, "
                f"{len(lgraph.landmarks)} landmarks); lower mission.segments or choose "
                "more landmarks"
            )
        return cls(lgraph, k, targets)

    @property
    def _list(self) -> _Plans:
        """Every plan met so far, in the order first met."""
        return _Plans(self, np.arange(self._count, dtype=np.int64))

    def plan(self, pid: int) -> _Plan:
        """The :class:`_Plan` of plan id `pid` (built on first use)."""
        got = self._built.get(pid)
        if got is None:
            marks = self.lgraph.landmarks
            names = tuple(marks[int(i)] for i in self._ranks[pid])
            got = self._built[pid] = _make_plan(self.lgraph, names)
        return got

    def _path(self, s: int, t: int) -> tuple[str, ...]:
        """The least-length k-hop path from rank s to rank t, ties to the smallest prefix."""
        ranks = _plan_arrays(self.lgraph, np.array([s]), np.array([t]), self.k)[0][0]
        return tuple(self.lgraph.landmarks[int(i)] for i in ranks)

    def _ids(self, keys: IntArray) -> IntArray:
        """Plan ids of endpoint keys, -1 for pairs not met yet."""
        if not self._keys.size:
            return np.full(keys.shape, -1, dtype=np.int64)
        pos = np.minimum(np.searchsorted(self._keys, keys), self._keys.size - 1)
        return np.where(self._keys[pos] == keys, self._kid[pos], -1)

    def _add(self, keys: IntArray) -> None:
        """Build the plans of the endpoint keys not met yet (unique, sorted)."""
        n = len(self.lgraph.landmarks)
        ranks, legs, n_adv, n_rec = _plan_arrays(self.lgraph, keys // n, keys % n, self.k)
        lo, hi = self._count, self._count + keys.size
        if hi > self._ranks.shape[0]:
            cap = max(hi, 2 * self._ranks.shape[0], 64)
            self._ranks, self._legs, self._n_adv, self._n_rec = (
                np.concatenate([a[:lo], np.zeros((cap - lo, a.shape[1]), a.dtype)])
                for a in (self._ranks, self._legs, self._n_adv, self._n_rec)
            )
        self._ranks[lo:hi], self._legs[lo:hi] = ranks, legs
        self._n_adv[lo:hi], self._n_rec[lo:hi] = n_adv, n_rec
        self._count = hi
        all_keys = np.concatenate([self._keys, keys])
        order = np.argsort(all_keys, kind="stable")
        self._keys = all_keys[order]
        self._kid = np.concatenate([self._kid, np.arange(lo, hi, dtype=np.int64)])[order]

    def draw_many(self, u: FloatArray) -> tuple[_Plans, tuple[FloatArray, IntArray, IntArray]]:
        """Plans for uniforms ``u`` (shape (R, 2)): a source, then a target among its own.

        Returns the plans (built only when read) and their stacked ``(leg_m, n_adv,
        n_rec)`` arrays, gathered from the per-plan tables.
        """
        ns = self._src.size
        n = len(self.lgraph.landmarks)
        s = self._src[np.minimum((u[:, 0] * ns).astype(np.int64), ns - 1)]
        cnt = self._tcnt[s]
        t = self._tpad[s, np.minimum((u[:, 1] * cnt).astype(np.int64), cnt - 1)].astype(np.int64)
        keys = s * n + t
        ids = self._ids(keys)
        if (ids < 0).any():
            self._add(np.unique(keys[ids < 0]))
            ids = self._ids(keys)
        return _Plans(self, ids), (self._legs[ids], self._n_adv[ids], self._n_rec[ids])

    def draw(self, rng: np.random.Generator) -> _Plan:
        """One plan from two uniforms of `rng`."""
        return self.draw_many(rng.random(2)[None, :])[0][0]


def _diameter(lgraph: LandmarkGraph, k: int) -> int:
    """The hop diameter of a landmark graph whose eccentricities are all below `k`.

    Bounded searches (k hops) in batches of at most 4 Mi entries: exact here, since no
    landmark has another k hops away, and never an L x L table.
    """
    from mavsim.terrain.csgraph import hop_rows

    n = len(lgraph.landmarks)
    step = max(1, 2**22 // n)
    most = 0
    for lo in range(0, n, step):
        rows = hop_rows(lgraph.hop_matrix(), list(range(lo, min(lo + step, n))), k)
        finite = rows[np.isfinite(rows)]
        most = max(most, int(finite.max()) if finite.size else 0)
    return most
