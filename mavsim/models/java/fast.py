"""The ``mavsim-java`` model's vectorised code (docs/model.md 3.4).

Lockstep walks on the street graph. At a landmark the ``m`` votes of every replication
there are drawn and counted with one ``bincount``; the vote-free stretches between
landmarks are flown in one step each (pointer-jumping tables per target), exactly as
round by round; every tie policy of the DES, ``legacy_hash`` included (the original's
HashMap order on legacy maps). Next hops toward each target are the Prepared's (one
Dijkstra tree per target, never a V x V matrix), reused across replications. The tours
and landmark sets are the DES's own.

Memory: every table kept across calls lives in an LRU cache bounded by bytes
(:mod:`mavsim.models.java.streets`: the local next-hop and jump rows; the Prepared's
``int32`` tables are searched for these rows, not kept), and the replications are walked in
batches whose per-target tables stay under :data:`WALK_TABLE_BYTES`, so a run's peak
does not grow with its replications (a landmark set drawn per replication brings new
targets with every replication).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError
from mavsim.models.java.checks import check_java_scenario
from mavsim.models.java.streets import _street_tables, _StreetTables
from mavsim.models.java.theory import plurality_theory
from mavsim.record_columns import RecordColumns
from mavsim.sim.context import _records, _RunContext
from mavsim.sim.rules import get_tie_policy, require
from mavsim.sim.streams import Streams, streams_for
from mavsim.sim.vector import settle_groups, vote_counts

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["java_fast_problems"]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Landmark rounds of uniforms drawn per replication at a time (mavsim-java model).
_JAVA_BLOCK = 64

#: Bytes of the per-target tables of one batch of walks (its local next-hop rows, 2 bytes
#: per node and target, and with a fixed landmark set its jump rows, 24 more): the
#: replications are walked in batches of at most this many table bytes (at least one
#: replication), so the peak is flat in the replications. 64 MiB take 163 tours of 20
#: stops on a 100 x 100 grid, where a lockstep pass over more walks saves little.
WALK_TABLE_BYTES = 64 * 2**20

#: Plans drawn at once (:meth:`~mavsim.sim.prepare.Prepared.plans`): a landmark graph
#: drawn per replication (0.4 MB on a 100 x 100 grid) lives only until its tour is read.
_PLANS_AT_ONCE = 16


def java_fast_problems(scenario: Scenario) -> list[str]:
    """What the mavsim-java model's vectorised code does not cover in `scenario`."""
    reasons = []
    try:
        check_java_scenario(scenario)  # the DES's own limits
    except EngineError as exc:
        reasons.append(str(exc))
    if scenario.mission.kind != "tour":
        reasons.append(f"mission.kind is {scenario.mission.kind!r} (fast needs 'tour')")
    return reasons


# --------------------------------------------------------------- java: the walk
@dataclass
class _JavaOutcome:
    rounds: IntArray
    rounds_correct: IntArray
    landmark_rounds: IntArray
    landmark_wrong: IntArray
    readings: IntArray
    votes_off_hop: IntArray
    battery_out: BoolArray
    distance_m: FloatArray
    legs_done: IntArray
    legs_correct: IntArray
    finished: BoolArray
    steps: int
    #: Landmark rounds and wrong moves at landmarks of each degree, summed over the batch.
    by_degree_rounds: IntArray
    by_degree_wrong: IntArray
    #: Expected wrong landmark rounds per replication (``round_accuracy_theory``).
    theory_miss: FloatArray


@dataclass(frozen=True)
class _JavaSwarm:
    """The swarm every walk of a batch flies (docs/model.md 3.4).

    Attributes
    ----------
    size : int
        MAVs ``m``.
    recognition_error, advice_error : float
        ``p`` and ``q``.
    tie_break : str
        The tie policy's name.
    energy_j_per_m : float
        Flight energy per metre of every MAV.
    battery_j : float or None
        Each MAV's battery (None: unlimited).
    hash_rank : ndarray of int, shape (V,), optional
        ``legacy_hash`` ties: each node's bucket in the original's HashMap (its
        ``vertices.txt`` line mod 16), see :func:`_legacy_hash_order`.
    """

    size: int
    recognition_error: float
    advice_error: float
    tie_break: str
    energy_j_per_m: float = 1.0
    battery_j: float | None = None
    hash_rank: IntArray | None = None

    @property
    def range_m(self) -> float:
        """The distance after which the (equal) battery of every MAV is spent."""
        return math.inf if self.battery_j is None else self.battery_j / self.energy_j_per_m


class _BlockDraws:
    """Per-replication uniforms drawn in fixed blocks from that replication's stream."""

    def __init__(self, gens: list[np.random.Generator], shape: tuple[int, ...], block: int):
        self.gens = gens
        self.shape = shape
        self.block = block
        self.buf = np.empty((len(gens), block, *shape), dtype=np.float64)
        self.ptr = np.full(len(gens), block, dtype=np.int64)

    def take(self, rows: IntArray) -> FloatArray:
        """The next draw of each replication in `rows` (each row at most once)."""
        empty = rows[self.ptr[rows] >= self.block]
        for r in empty.tolist():
            self.buf[r] = self.gens[r].random((self.block, *self.shape))
            self.ptr[r] = 0
        out = self.buf[rows, self.ptr[rows]]
        self.ptr[rows] += 1
        return out


def _take_rows(draws: _BlockDraws, reps: IntArray, rows: IntArray) -> FloatArray:
    return draws.take(reps[rows])


@dataclass(eq=False)
class _Walk:
    """Where each replication's swarm is on its tour, and what it has counted so far.

    Arrays have one entry per replication (``by_degree`` ones: per degree); ``active``
    holds the replications still flying.
    """

    tours: IntArray
    cap: int  # the DES's bound: a tour that needs more rounds than this is abandoned
    range_m: float
    cur: IntArray
    stop: IntArray  # index in the tour of the stop flown to
    tgt: IntArray
    rounds: IntArray
    rounds_ok: IntArray
    lm_rounds: IntArray
    lm_wrong: IntArray
    readings: IntArray
    off_hop: IntArray
    legs_ok: IntArray
    clean: BoolArray  # no wrong move since the start of the tour
    dist: FloatArray
    finished: BoolArray
    battery_out: BoolArray
    theory_miss: FloatArray
    deg_rounds: IntArray
    deg_wrong: IntArray
    active: IntArray
    steps: int = 0

    @classmethod
    def start(cls, tours: IntArray, n_nodes: int, range_m: float, d_max: int) -> _Walk:
        """Every swarm at the first stop of its tour, flying to the second."""
        n_rep, n_stop = tours.shape
        zeros_i = np.zeros(n_rep, dtype=np.int64)
        return cls(
            tours=tours,
            cap=1000 * n_nodes + 100 * n_stop,
            range_m=range_m,
            cur=tours[:, 0].copy(),
            stop=np.ones(n_rep, dtype=np.int64),
            tgt=tours[:, 1].copy(),
            rounds=zeros_i.copy(),
            rounds_ok=zeros_i.copy(),
            lm_rounds=zeros_i.copy(),
            lm_wrong=zeros_i.copy(),
            readings=zeros_i.copy(),
            off_hop=zeros_i.copy(),
            legs_ok=zeros_i.copy(),
            clean=np.ones(n_rep, dtype=bool),
            dist=np.zeros(n_rep, dtype=np.float64),
            finished=np.zeros(n_rep, dtype=bool),
            battery_out=np.zeros(n_rep, dtype=bool),
            theory_miss=np.zeros(n_rep, dtype=np.float64),
            deg_rounds=np.zeros(d_max + 1, dtype=np.int64),
            deg_wrong=np.zeros(d_max + 1, dtype=np.int64),
            active=np.arange(n_rep, dtype=np.int64),
        )

    def arrive(self, ar: IntArray) -> None:
        """The swarms `ar` reached their stop: on to the next one, or done."""
        self.legs_ok[ar] += self.clean[ar]
        self.stop[ar] += 1
        done = self.stop[ar] >= self.tours.shape[1]
        self.finished[ar[done]] = True
        going = ar[~done]
        self.tgt[going] = self.tours[going, self.stop[going]]
        self.active = self.active[~self.finished[self.active]]

    def within_cap(self) -> bool:
        """Drop the swarms at the round cap (the DES stops at exactly it); any left?"""
        self.active = self.active[self.rounds[self.active] < self.cap]
        return bool(self.active.size)

    def outcome(self) -> _JavaOutcome:
        """The counts of the walks, as the records read them."""
        return _JavaOutcome(
            rounds=self.rounds,
            rounds_correct=self.rounds_ok,
            landmark_rounds=self.lm_rounds,
            landmark_wrong=self.lm_wrong,
            readings=self.readings,
            votes_off_hop=self.off_hop,
            battery_out=self.battery_out,
            distance_m=self.dist,
            legs_done=self.stop - 1,
            legs_correct=self.legs_ok,
            finished=self.finished,
            steps=self.steps,
            by_degree_rounds=self.deg_rounds,
            by_degree_wrong=self.deg_wrong,
            theory_miss=self.theory_miss,
        )


@dataclass(eq=False)
class _Route:
    """The street tables a batch walks on: next hops toward its targets, its landmarks."""

    st: _StreetTables
    is_landmark: BoolArray  # (R, V)
    row_of: IntArray  # node -> row of its target tables (-1: not a target)
    nhl: NDArray[np.int16]  # (T, V) next hops, :meth:`_StreetTables.next_hop_local`
    #: ``(node, hops, length_m)`` of :meth:`_StreetTables.jumps` when the landmarks are
    #: the same for all replications, else None
    jumps: tuple[IntArray, IntArray, FloatArray] | None = None

    def next_hop(self, tgt: IntArray, cur: IntArray) -> NDArray[np.int16]:
        """The local index of the exact next hop from each `cur` toward `tgt`."""
        return self.nhl[self.row_of[tgt], cur]


def _fly_jumps(walk: _Walk, route: _Route) -> None:
    """Fly the swarms off a landmark along exact next hops to their next stop at once.

    A swarm that the round cap or its battery would stop on the way is left to the
    vote round, which ends it exactly.
    """
    assert route.jumps is not None
    j_node, j_hops, j_len = route.jumps
    off = walk.active[~route.is_landmark[walk.active, walk.cur[walk.active]]]
    if not off.size:
        return
    tr = route.row_of[walk.tgt[off]]
    h = j_hops[tr, walk.cur[off]]
    ln = j_len[tr, walk.cur[off]]
    ok = (walk.rounds[off] + h <= walk.cap) & (walk.dist[off] + ln <= walk.range_m)
    off, tr, h, ln = off[ok], tr[ok], h[ok], ln[ok]
    walk.rounds[off] += h
    walk.rounds_ok[off] += h
    walk.dist[off] += ln
    walk.cur[off] = j_node[tr, walk.cur[off]]
    reached = off[walk.cur[off] == walk.tgt[off]]
    if reached.size:
        walk.arrive(reached)


def _fly_edges(walk: _Walk, route: _Route) -> None:
    """Fly the swarms off a landmark along exact next hops, an edge per pass.

    Landmarks differ per replication, so there are no jump tables; targets are
    landmarks, so every walk stops at one. A swarm that the round cap or its battery
    would stop is left to the vote round, which ends it exactly.
    """
    st = route.st
    off = walk.active[~route.is_landmark[walk.active, walk.cur[walk.active]]]
    while off.size:
        c = walk.cur[off]
        edge = st.indptr[c] + route.next_hop(walk.tgt[off], c)
        nd = walk.dist[off] + st.length_m[edge]
        ok = (nd <= walk.range_m) & (walk.rounds[off] < walk.cap)
        if not ok.all():
            off, edge, nd = off[ok], edge[ok], nd[ok]
        nxt = st.indices[edge]
        walk.rounds[off] += 1
        walk.rounds_ok[off] += 1
        walk.dist[off] = nd
        walk.cur[off] = nxt
        reached = off[nxt == walk.tgt[off]]
        if reached.size:
            walk.arrive(reached)
        off = off[~route.is_landmark[off, nxt]]


class _Voter:
    """The swarm's plurality vote at a landmark, for many replications at once."""

    def __init__(self, st: _StreetTables, swarm: _JavaSwarm, streams: list[Streams]):
        self.st = st
        self.m = swarm.size
        self.d_max = int(st.degree.max())
        self.hash_rank = swarm.hash_rank
        self.adv = _BlockDraws([s.get("advice") for s in streams], (self.m,), _JAVA_BLOCK)
        self.ties = _BlockDraws([s.get("ties") for s in streams], (), _JAVA_BLOCK)
        # the mavsim-java swarm moves by plurality (check_java_scenario)
        self.plurality, self.policy = require("plurality", swarm.tie_break, vectorised=True)
        p, q = swarm.recognition_error, swarm.advice_error
        # single-vote accuracy by degree - 1 (mavsim.theory.single_vote_accuracy); 1 at d = 1
        dm1 = np.arange(self.d_max, dtype=np.float64)
        self.acc_by_dm1 = np.where(dm1 > 0, (1 - p) * (1 - q) + p * q / np.maximum(dm1, 1), 1.0)
        # the swarm's exact plurality accuracy by degree - 1 (NaN without a closed form)
        self.miss_by_dm1 = np.array(
            [
                1.0 - plurality_theory(self.m, d + 1, p, q, swarm.tie_break)
                for d in range(self.d_max)
            ]
        )

    def votes(self, reps: IntArray, dm1: IntArray, nhl: IntArray) -> IntArray:
        """Each MAV's vote (local neighbour index) at its landmark, shape (n, m).

        A vote is the designated hop with probability a = (1-p)(1-q) + pq/(d-1) and each
        other neighbour with (1-a)/(d-1) (DES: advice read with error q, then followed or
        not with error p); the DES records only the votes, so one uniform per MAV draws
        the vote itself from that distribution.
        """
        u = self.adv.take(reps)
        acc = self.acc_by_dm1[dm1]  # (n, 1)
        right = u < acc
        # uniform on [0, 1) if wrong; 0 for right votes, whose j is unused (with p = q = 0,
        # (u - 1) / 1e-300 * dm1 overflows to -inf, which has no integer)
        frac = np.where(right, 0.0, (u - acc) / np.maximum(1.0 - acc, 1e-300))
        j = np.minimum((frac * dm1).astype(np.int64), dm1 - 1)
        return np.where(right, nhl[:, None], j + (j >= nhl[:, None]))

    def decide(self, walk: _Walk, reps: IntArray, cv: IntArray, nhl: IntArray) -> IntArray:
        """The move the swarms `reps` vote at landmarks `cv`; counts it in `walk`.

        `nhl` is the designated (correct) next hop of each; returns the local index of
        the neighbour each swarm moves to.
        """
        dm1 = (self.st.degree[cv] - 1)[:, None]
        vote = self.votes(reps, dm1, nhl)
        counts = vote_counts(vote, self.d_max)
        order = None
        if self.policy.needs_legacy_terrain:
            if self.hash_rank is None:
                raise EngineError("legacy_hash ties need the vertex lines of a legacy map")
            order = _legacy_hash_order(self.st, cv, vote, self.hash_rank, self.d_max)
        qualify = self.plurality.qualify_many(counts, counts.sum(axis=1))
        tie_fn = functools.partial(_take_rows, self.ties, reps)
        chosen, _ = settle_groups(qualify, counts, self.policy, tie_fn, nhl, order)
        self._count(walk, reps, dm1[:, 0], chosen == nhl, counts[np.arange(reps.size), nhl])
        return chosen

    def _count(
        self, walk: _Walk, reps: IntArray, dm1: IntArray, ok: BoolArray, on_hop: IntArray
    ) -> None:
        """Count one landmark round of each of `reps` (distinct) in `walk`."""
        walk.lm_rounds[reps] += 1
        walk.theory_miss[reps] += self.miss_by_dm1[dm1]
        walk.lm_wrong[reps] += ~ok
        walk.off_hop[reps] += self.m - on_hop
        walk.readings[reps] += self.m
        walk.clean[reps] &= ok
        n_deg = self.d_max + 1
        walk.deg_rounds += np.bincount(dm1 + 1, minlength=n_deg)
        walk.deg_wrong += np.bincount(dm1 + 1, weights=~ok, minlength=n_deg).astype(np.int64)


def _vote_round(walk: _Walk, route: _Route, voter: _Voter) -> None:
    """One round of every active swarm: a vote where it is at a landmark, then one edge."""
    walk.steps += 1
    st = route.st
    active = walk.active
    c = walk.cur[active]
    t = walk.tgt[active]
    nh = route.next_hop(t, c).astype(np.int64)
    move = nh.copy()
    li = np.flatnonzero(route.is_landmark[active, c])
    if li.size:
        move[li] = voter.decide(walk, active[li], c[li], nh[li])
    edge = st.indptr[c] + move
    nxt = st.indices[edge]
    walk.rounds[active] += 1
    walk.rounds_ok[active] += move == nh
    new_dist = walk.dist[active] + st.length_m[edge]
    dry = new_dist > walk.range_m
    if dry.any():  # every MAV runs dry on this edge at the same moment
        out_r = active[dry]
        walk.battery_out[out_r] = True
        walk.dist[out_r] = walk.range_m
        keep = ~dry
        active, nxt, t, new_dist = active[keep], nxt[keep], t[keep], new_dist[keep]
        walk.active = active
    walk.dist[active] = new_dist
    walk.cur[active] = nxt
    arrived = nxt == t
    if arrived.any():
        walk.arrive(active[arrived])


def _java_walk(
    st: _StreetTables,
    tours: IntArray,
    is_landmark: BoolArray,
    swarm: _JavaSwarm,
    streams: list[Streams],
    streets: Any = None,
    fixed_landmarks: bool = False,
) -> _JavaOutcome:
    """Lockstep walks of ``R`` swarms along their tours (docs/model.md 3.4).

    Each pass flies the vote-free stretches of every swarm off a landmark, then one
    round of every swarm: a plurality vote where it is at a landmark, and one edge.

    Parameters
    ----------
    st : _StreetTables
    tours : ndarray of int, shape (R, n)
        Node indices of each replication's tour; the swarm starts at ``tours[r, 0]``.
    is_landmark : ndarray of bool, shape (R, V)
        The landmarks of each replication.
    swarm : _JavaSwarm
        Size, error rates, tie policy and energy of the swarms.
    streams : list of Streams
        One per replication.
    streets : StreetIndex, optional
        The Prepared's street index, whose cached next-hop tables are reused.
    fixed_landmarks : bool
        Every replication has the same landmarks (``is_landmark`` rows equal): the
        vote-free stretches are then flown in one step each (:meth:`_StreetTables.jumps`).
    """
    targets = np.unique(tours[:, 1:])
    row_of = np.full(len(st.nodes), -1, dtype=np.int64)
    row_of[targets] = np.arange(targets.size)
    route = _Route(st, is_landmark, row_of, st.next_hop_local(targets, streets))
    fly = _fly_edges
    if fixed_landmarks and tours.shape[0] > 0:
        route.jumps = st.jumps(targets, route.nhl, is_landmark[0])
        fly = _fly_jumps
    voter = _Voter(st, swarm, streams)
    walk = _Walk.start(tours, len(st.nodes), swarm.range_m, voter.d_max)
    while walk.within_cap():
        fly(walk, route)
        if not walk.within_cap():  # a stretch may have used up the round cap
            break
        _vote_round(walk, route, voter)
    return walk.outcome()


def _legacy_hash_order(
    st: _StreetTables, nodes: IntArray, vote: IntArray, hash_rank: IntArray, d_max: int
) -> IntArray:
    """The rank of each neighbour in the original's vote HashMap (``legacy_hash`` ties).

    The DES (:mod:`mavsim.models.java.des`) takes, among the tied vertices, the smallest
    ``line mod 16`` (the HashMap bucket), then the first voted (insertion order within a
    bucket); MAV ``i``'s vote is column ``i`` here, as voters vote in id order there.

    Parameters
    ----------
    st : _StreetTables
    nodes : ndarray of int, shape (n,)
        The landmark each row votes at.
    vote : ndarray of int, shape (n, m)
        Local neighbour index of every vote.
    hash_rank : ndarray of int, shape (V,)
        Bucket of every node.
    d_max : int
        Columns of the result (the largest degree).

    Returns
    -------
    ndarray of int, shape (n, d_max)
        ``bucket * (m + 1) + first voter`` of each local neighbour (columns beyond a
        node's degree get no votes, so their rank is never read).
    """
    n, m = vote.shape
    slots = st.indptr[nodes][:, None] + np.arange(d_max)
    nbr = st.indices[np.minimum(slots, st.indices.size - 1)]
    first = np.full((n, d_max), m, dtype=np.int64)
    np.minimum.at(first, (np.repeat(np.arange(n), m), vote.ravel()), np.tile(np.arange(m), n))
    return np.asarray(hash_rank[nbr] * (m + 1) + first, dtype=np.int64)


def _java_tours(
    ctx: _RunContext, scenario: Scenario, st: _StreetTables, streams: list[Streams]
) -> tuple[IntArray, BoolArray]:
    """Each replication's tour (node indices) and landmark mask, as the DES flies them.

    Landmark sets and tours come from :meth:`mavsim.sim.prepare.Prepared.plans`, the
    owner the DES asks too; `streams` name the replications.
    """
    n_rep = len(streams)
    v = len(st.nodes)
    tours: list[IntArray] = []
    masks = np.zeros((n_rep, v), dtype=bool)
    reps = [s.replication for s in streams]
    for lo in range(0, n_rep, _PLANS_AT_ONCE):
        # a few plans at a time: a landmark graph drawn per replication is read here once
        plans = ctx.prepared.plans(reps[lo : lo + _PLANS_AT_ONCE], scenario)
        for i, plan in enumerate(plans, start=lo):
            marks = plan.lgraph.landmarks
            idx = np.fromiter((st.index[n] for n in marks), dtype=np.int64, count=len(marks))
            masks[i, idx] = True
            waypoints = plan.mission.waypoints
            tours.append(
                np.fromiter((st.index[w] for w in waypoints), dtype=np.int64, count=len(waypoints))
            )
    return np.stack(tours), masks


def _java_outcome(
    ctx: _RunContext, scenario: Scenario, reps: Sequence[int]
) -> tuple[_JavaOutcome, IntArray]:
    """Walk the replications `reps`; return the outcome and the tours."""
    st = _street_tables(ctx.terrain, ctx.terrain_hash)
    streams = [streams_for(scenario, int(r)) for r in reps]
    tours, masks = _java_tours(ctx, scenario, st, streams)
    m = int(scenario.swarm.size)
    err = scenario.errors
    hash_rank = None
    if get_tie_policy(scenario.decision.tie_break).needs_legacy_terrain:
        graph = ctx.terrain.graph
        try:
            hash_rank = np.array([int(graph.nodes[n]["line"]) % 16 for n in st.nodes])
        except KeyError:
            raise EngineError(
                "decision.tie_break legacy_hash needs a legacy map (vertices.txt line "
                "numbers); use tie_break: random on other terrains"
            ) from None
    swarm = _JavaSwarm(
        size=m,
        recognition_error=float(err.recognition),
        advice_error=float(err.advice),
        tie_break=scenario.decision.tie_break,
        energy_j_per_m=float(ctx.power.flight_energy_j(1.0, float(scenario.swarm.speed_mps))),
        battery_j=scenario.swarm.battery_j,
        hash_rank=hash_rank,
    )
    fixed = ctx.prepared.landmarks is not None  # a fixed landmark set
    out = _java_walk(st, tours, masks, swarm, streams, ctx.streets, fixed)
    return out, tours


def _walk_batch(ctx: _RunContext, scenario: Scenario) -> int:
    """Replications per batch of walks: their per-target tables within
    :data:`WALK_TABLE_BYTES` (at least one replication).

    A replication adds its landmark mask (1 byte per node) and up to one target per
    leg of its tour (2 bytes per node for its next-hop row, 24 more for its jump row with
    a fixed landmark set). A fixed landmark set whose tables all fit in half the budget
    bounds the targets of any number of tours, which then add only their masks.
    """
    n_nodes = max(ctx.terrain.graph.number_of_nodes(), 1)
    fixed = ctx.prepared.landmarks
    row_bytes = 2 + (24 if fixed is not None else 0)
    legs = scenario.mission.segments
    if legs is None:  # a tour of every landmark
        legs = len(fixed) if fixed is not None else n_nodes
    if fixed is not None and len(fixed) * n_nodes * row_bytes <= WALK_TABLE_BYTES // 2:
        legs = 0
    return max(1, WALK_TABLE_BYTES // (n_nodes * (1 + int(legs) * row_bytes)))


def _run_java(ctx: _RunContext, scenario: Scenario, reps: Sequence[int]) -> RecordColumns:
    step = _walk_batch(ctx, scenario)
    # a replication's draws come from its own streams: the batch does not change them
    parts = [
        _java_records(ctx, scenario, reps[lo : lo + step]) for lo in range(0, len(reps), step)
    ]
    return RecordColumns.concat(parts)


def _java_records(ctx: _RunContext, scenario: Scenario, reps: Sequence[int]) -> RecordColumns:
    """The records of one batch of walks."""
    out, tours = _java_outcome(ctx, scenario, reps)
    m = int(scenario.swarm.size)
    speed = float(scenario.swarm.speed_mps)
    # no vote windows and no hover energy in the original: only the edges flown cost
    per_mav = np.asarray(ctx.power.flight_energy_j(out.distance_m, speed), dtype=np.float64)
    n_lm = out.landmark_rounds
    ok = out.finished
    rounds = out.rounds
    with np.errstate(invalid="ignore", divide="ignore"):
        accuracy = np.where(rounds > 0, out.rounds_correct / np.maximum(rounds, 1), math.nan)
        theory_acc = np.where(rounds > 0, 1.0 - out.theory_miss / np.maximum(rounds, 1), math.nan)
    pairs = n_lm * m * (m - 1)  # every voter broadcasts to the others at each landmark
    cols: dict[str, Any] = {
        "replication": [int(r) for r in reps],
        "seed": int(scenario.run.seed),
        "swarm_size": m,
        "segments": int(tours.shape[1] - 1),
        "segments_correct": out.legs_correct,
        "success_all": ok,
        "success_any": ok,
        "success_majority": ok,
        # the DES counts each landmark vote once, as an advice decision (mavsim.models.java.des)
        "recognition_decisions": 0,
        "recognition_wrong": 0,
        "advice_decisions": n_lm,
        "advice_wrong": out.landmark_wrong,
        "group_decisions": n_lm,
        "advice_group_decisions": n_lm,
        "recognition_group_decisions": 0,
        "segment_pairs": 0,
        "segment_pairs_wrong": 0,
        "segment_groups": 0,
        "recognition_readings": 0,
        "recognition_readings_wrong": 0,
        "advice_readings": out.readings,
        "advice_readings_wrong": out.votes_off_hop,
        "rounds": rounds,
        "rounds_correct": out.rounds_correct,
        "round_accuracy": accuracy,
        "round_accuracy_theory": theory_acc,
        # the original's d (0.95 s^2 - 20.4 s + 130) is W·m, not joules
        "energy_j_per_mav": math.nan,
        "energy_j_per_mav_theory": math.nan,
        "energy_j_swarm": math.nan,
        "energy_radio_j_per_mav": math.nan,  # refused by the scenario checks
        "energy_radio_j_per_mav_theory": math.nan,
        "energy_wm_per_mav": per_mav,
        "distance_m": out.distance_m,
        "flight_time_s": out.distance_m / speed,
        "messages_sent": pairs,
        "messages_delivered": pairs,
        "messages_lost": 0,
        "splits": 0,
        "mavs_lost": np.where(ok, 0, m),
        "mavs_failed": 0,
        "mavs_battery_out": np.where(out.battery_out, m, 0),
        "mavs_lost_wrong": 0,
        "mavs_lost_retries": 0,
        "mavs_lost_legs": np.where(ok | out.battery_out, 0, m),
        "mavs_lost_separated": 0,
        "events": rounds,
        "engine": "fast",
    }
    return _records(cols, len(reps))
