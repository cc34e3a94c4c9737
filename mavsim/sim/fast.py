"""The vectorised ``fast`` engine (docs/model.md 3.3, 3.4, 6).

Many replications advance at once as numpy arrays, for the configurations that need no
geometry (:func:`fast_applicable` says which, and why not):

``paper`` model
    ideal radio (no loss, no blackouts, no failures, latency within the vote window),
    ``on_error: abort``, majority or plurality rule, binary or neighbour alternatives,
    every tie policy but ``legacy_hash``, per-MAV or shared advice, path or explicit
    plans, no battery limit. Under ``abort`` only the MAVs that keep to the plan matter:
    one group, whose size shrinks as MAVs decide wrongly, so a replication's state is
    which of its MAVs are still on the plan. Each of the ``2 k`` decisions is one
    vectorised step over all replications. k-hop plans are drawn with the distribution
    of :func:`mavsim.mission.make_mission` (:class:`_PathSampler`), the same plan for the
    same endpoints.
``mavsim-java`` model
    lockstep walks on the street graph. At a landmark the ``m`` votes of every
    replication there are drawn and counted with one ``bincount``; the vote-free
    stretches between landmarks are flown in one step each (pointer-jumping tables per
    target), exactly as round by round; every tie policy of the DES, ``legacy_hash``
    included (the original's HashMap order on legacy maps). Next hops toward each target
    are the Prepared's
    (one Dijkstra tree per target, never a V x V matrix), reused across replications.

Randomness
----------
Every draw of replication ``r`` comes from ``Streams(seed, r)``: ``advice`` and
``recognition`` for readings (``advice`` alone for the mavsim-java votes, each drawn
from its exact distribution with one uniform), ``ties`` for tie breaks, ``mission`` and
``landmarks`` for the plan. Each stream is drawn per replication, in blocks, so a record
never depends on which other replications share its batch; :class:`_BulkStreams` seeds
them in bulk, bit-identical to :class:`~mavsim.sim.streams.Streams`. The engine
reproduces the DES's distributions, not its draw-by-draw numbers (tested statistically
in tests/validation/test_validation_fast.py); the mavsim-java tours and landmark sets
are the DES's own.

The fast engine does not record per-decision traces; :func:`fast_applicable` says so
when ``trace`` is requested, so ``engine: auto`` then runs the DES.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError, InputError
from mavsim.sim.java import check_java_scenario, plurality_theory
from mavsim.sim.models import get_model
from mavsim.sim.rules import (
    TieGroups,
    TiePolicy,
    engine_problems,
    get_rule,
    get_tie_policy,
    model_problems,
    require,
    tie_policies_for,
)
from mavsim.sim.streams import Streams, plan_seed_of, streams_for

if TYPE_CHECKING:
    from mavsim.physics.energy import PowerModel
    from mavsim.scenario import Scenario
    from mavsim.sim.prepare import Prepared
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = [
    "FAST_TIE_POLICIES",
    "choose_values",
    "fast_applicable",
    "java_fast_problems",
    "paper_fast_problems",
    "run_fast",
    "settle_groups",
    "vote_counts",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Tie policies of the paper model that the fast engine implements (the registry,
#: :mod:`mavsim.sim.rules`, is the one list; ``legacy_hash`` is the mavsim-java model's).
FAST_TIE_POLICIES: tuple[str, ...] = tie_policies_for("paper", vectorised=True)

#: Landmark rounds of uniforms drawn per replication at a time (mavsim-java model).
_JAVA_BLOCK = 64


# ------------------------------------------------------------------ applicability
def fast_applicable(scenario: Scenario, trace: bool = False) -> tuple[bool, str]:
    """Whether the fast engine can simulate `scenario`, and why not.

    Parameters
    ----------
    scenario : Scenario
    trace : bool
        Per-decision records asked for (``--trace``): the fast engine does not make them.

    Returns
    -------
    (bool, str)
        ``(True, "")`` when it applies, else ``(False, reason)`` with a reason that names
        the scenario keys at fault.
    """
    reasons: list[str] = []
    if trace:
        reasons.append("it does not record decisions (a trace)")
    radio, faults = scenario.radio, scenario.faults
    if radio.model != "ideal":
        reasons.append(f"radio.model is {radio.model!r} (fast needs 'ideal')")
    if radio.loss > 0:
        reasons.append(f"radio.loss is {radio.loss:g} (fast needs 0)")
    if faults.blackouts:
        reasons.append("faults.blackouts are scheduled (fast needs none)")
    if faults.failure_rate_per_s > 0:
        reasons.append(
            f"faults.failure_rate_per_s is {faults.failure_rate_per_s:g} (fast needs 0)"
        )
    dec = scenario.decision
    reasons.extend(engine_problems(dec.rule, dec.tie_break, vectorised=True))
    try:
        reasons.extend(get_model(scenario.model).fast_problems(scenario))
    except EngineError as exc:
        reasons.append(str(exc))
    if reasons:
        return False, "; ".join(reasons)
    return True, ""


def paper_fast_problems(scenario: Scenario) -> list[str]:
    """What the paper model's vectorised code does not cover in `scenario`."""
    radio, dec = scenario.radio, scenario.decision
    reasons = model_problems("paper", dec.rule, dec.tie_break)
    if scenario.swarm.battery_j is not None:
        reasons.append("swarm.battery_j is set (fast needs no battery limit in the paper model)")
    if radio.latency_s > radio.vote_window_s:
        reasons.append("radio.latency_s exceeds radio.vote_window_s (votes arrive too late)")
    if dec.on_error != "abort":
        reasons.append(f"decision.on_error is {dec.on_error!r} (fast needs 'abort')")
    if scenario.mission.kind not in ("path", "explicit"):
        reasons.append(
            f"mission.kind is {scenario.mission.kind!r} (fast flies 'path' or 'explicit' "
            "plans in the paper model)"
        )
    return reasons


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


# ------------------------------------------------------------------- vote kernels
def vote_counts(values: IntArray, n_values: int, mask: BoolArray | None = None) -> IntArray:
    """Count the votes of every row.

    Parameters
    ----------
    values : ndarray of int, shape (G, m)
        Vote of MAV j of group g, in ``[0, n_values)``.
    n_values : int
        Number of distinct values.
    mask : ndarray of bool, shape (G, m), optional
        Which entries vote (MAVs outside the group do not).

    Returns
    -------
    ndarray of int, shape (G, n_values)
        ``counts[g, v]`` = number of voting MAVs of group g that voted ``v``.
    """
    g = values.shape[0]
    flat = values + (np.arange(g, dtype=np.int64) * n_values)[:, None]
    if mask is None:
        counts = np.bincount(flat.ravel(), minlength=g * n_values)
    else:
        counts = np.bincount(flat[mask], minlength=g * n_values)
    return counts.reshape(g, n_values)


def _small_counts(values: NDArray[Any], n_values: int, mask: BoolArray) -> IntArray:
    """:func:`vote_counts` by one comparison per value: faster for a few values."""
    if n_values > 4:
        return vote_counts(values.astype(np.int64), n_values, mask)
    return np.stack([((values == v) & mask).sum(axis=1) for v in range(n_values)], axis=1)


def choose_values(
    counts: IntArray,
    threshold: IntArray | None,
    tie: str,
    tie_draw: Callable[[IntArray], FloatArray],
    correct: IntArray,
    order: IntArray | None = None,
) -> tuple[IntArray, BoolArray]:
    """What each group decides (Algorithms 1-2 and the tie policies of mavsim.sim.voting).

    Parameters
    ----------
    counts : ndarray of int, shape (G, D)
        Votes per value (from :func:`vote_counts`).
    threshold : ndarray of int, shape (G,), or None
        Majority rule: a value needs at least this many votes (``ceil(n/2)`` of the
        quorum base). ``None``: plurality rule (the most voted value wins).
    tie : {"optimistic", "random", "lowest_id", "own"}
        Several values qualify (majority: two values with ``n/2`` votes each;
        plurality: equal top counts): the correct value if it is among them, else a
        uniform pick (``optimistic``); a uniform pick (``random``, a coin shared by the
        group); the value of lowest id (``lowest_id``, see `order`); each MAV keeps its
        own reading if it is among the tied values, the others take the uniform pick
        (``own``).
    tie_draw : callable
        ``tie_draw(rows)`` returns one uniform in [0, 1) for each tied group ``rows``
        (indices into `counts`); called only when a uniform pick is needed, so a
        replication's tie stream advances only at its own ties.
    correct : ndarray of int, shape (G,)
        The correct value of each group (for ``optimistic``).
    order : ndarray of int, shape (G, D), optional
        Rank of each value's id (``lowest_id``); default: the value itself.

    Returns
    -------
    chosen : ndarray of int, shape (G,)
        The value adopted by the group's MAVs that do not keep their own reading (-1
        where all of them keep it).
    keep_own : ndarray of bool, shape (G, D)
        ``keep_own[g, v]``: the MAVs of group g that read ``v`` keep it (every value
        under the majority rule when none qualifies; the tied values of an ``own`` tie).
        A MAV ends on ``v if keep_own[g, v] else chosen[g]``.
    """
    qualify = (
        get_rule("plurality").qualify_many(counts, counts.sum(axis=1))
        if threshold is None
        else (counts >= threshold[:, None]) & (counts > 0)
    )
    return settle_groups(qualify, counts, get_tie_policy(tie), tie_draw, correct, order)


def settle_groups(
    qualify: BoolArray,
    counts: IntArray,
    policy: TiePolicy,
    tie_draw: Callable[[IntArray], FloatArray],
    correct: IntArray,
    order: IntArray | None = None,
) -> tuple[IntArray, BoolArray]:
    """What each group decides once its rule has said which values qualify.

    Parameters
    ----------
    qualify : ndarray of bool, shape (G, D)
        The qualifying values (:meth:`mavsim.sim.rules.DecisionRule.qualify_many`).
    counts, tie_draw, correct, order
        As in :func:`choose_values`.
    policy : TiePolicy
        Settles the groups where several values qualify (its vectorised form).

    Returns
    -------
    chosen, keep_own
        As in :func:`choose_values`.
    """
    n_q = qualify.sum(axis=1)
    chosen = np.where(n_q >= 1, np.argmax(qualify, axis=1), -1).astype(np.int64)
    keep_own = np.zeros(counts.shape, dtype=bool)
    keep_own[n_q == 0] = True
    ti = np.flatnonzero(n_q >= 2)
    if ti.size == 0:
        return chosen, keep_own
    if not policy.vectorised:
        raise EngineError(
            f"decision.tie_break {policy.name} has no vectorised implementation (fast needs one)"
        )
    ties = TieGroups(
        qualify=qualify[ti],
        n_tied=n_q[ti],
        counts=counts[ti],
        correct=correct[ti],
        draw=lambda rows: tie_draw(ti[rows]),
        order=None if order is None else order[ti],
    )
    pick, keep_t = policy.settle_many(ties)
    chosen[ti] = pick
    if keep_t is not None:
        keep_own[ti] = keep_t
    return chosen, keep_own


def _wrong_value(u: FloatArray, prob: float, n_alt: IntArray) -> IntArray:
    """Map a uniform below `prob` to one of `n_alt` wrong values ``1..n_alt``.

    ``u / prob`` is uniform on [0, 1) given ``u < prob``, so one uniform decides both
    whether a reading is wrong and which wrong value it takes.
    """
    frac = u / prob if prob > 0 else np.zeros_like(u)
    return 1 + np.minimum((frac * n_alt).astype(np.int64), np.maximum(n_alt - 1, 0))


# ------------------------------------------------------------ seeding in bulk
_M32 = 0xFFFFFFFF
_M128 = (1 << 128) - 1
# SeedSequence's hash constants (numpy.random.bit_generator) and PCG64's multiplier
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341


def _uint32_words(x: int) -> list[int]:
    words = []
    while x:
        words.append(x & _M32)
        x >>= 32
    return words or [0]


def _pcg64_state_words_of(
    seed: int, reps: Sequence[int], stream_id: int
) -> tuple[NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64]]:
    """PCG64 state of ``SeedSequence(seed, spawn_key=(rep, stream_id))`` for every rep.

    Returns the low and high 64-bit words of the 128-bit state and increment.

    A vectorised transcription of numpy's SeedSequence pool mixing and
    ``generate_state(4, uint64)`` over all replications at once, then PCG64's seeding
    (``pcg_setseq_128_srandom_r``). Building one generator per replication and stream
    costs about 15 us in numpy; this costs about 2 us, and the draws are bit-identical
    (tests/unit/test_fast.py checks them against :class:`Streams`).
    """
    r = np.asarray(reps, dtype=np.uint64)
    n = r.size
    run = _uint32_words(int(seed))
    run += [0] * (4 - len(run))  # a spawn key pads the entropy to the pool size
    entropy = [np.full(n, w, dtype=np.uint64) for w in run]
    entropy += [r & np.uint64(_M32), np.full(n, stream_id, dtype=np.uint64)]
    mask = np.uint64(_M32)
    shift = np.uint64(16)
    hash_const = _INIT_A

    def hashmix(v: NDArray[np.uint64]) -> NDArray[np.uint64]:
        nonlocal hash_const
        v = (v ^ np.uint64(hash_const)) & mask
        hash_const = (hash_const * _MULT_A) & _M32
        v = (v * np.uint64(hash_const)) & mask
        return v ^ (v >> shift)

    def mix(x: NDArray[np.uint64], y: NDArray[np.uint64]) -> NDArray[np.uint64]:
        v = (np.uint64(_MIX_L) * x - np.uint64(_MIX_R) * y) & mask
        return v ^ (v >> shift)

    pool = [hashmix(entropy[i]) for i in range(4)]
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for src in range(4, len(entropy)):
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(entropy[src]))
    hash_b = _INIT_B
    words = []
    for i in range(8):
        v = pool[i % 4] ^ np.uint64(hash_b)
        hash_b = (hash_b * _MULT_B) & _M32
        v = (v * np.uint64(hash_b)) & mask
        words.append(v ^ (v >> shift))
    a, b, c, d = (words[2 * j] | (words[2 * j + 1] << np.uint64(32)) for j in range(4))
    # pcg_setseq_128_srandom_r: inc = (seq << 1) | 1; state = (inc + seed) * MULT + inc
    one = np.uint64(1)
    inc_hi = (c << one) | (d >> np.uint64(63))
    inc_lo = (d << one) | one
    s_lo = inc_lo + b
    s_hi = inc_hi + a + (s_lo < inc_lo).astype(np.uint64)
    m_lo, m_hi = np.uint64(_PCG_MULT & _M64), np.uint64(_PCG_MULT >> 64)
    p_lo = s_lo * m_lo
    p_hi = _mulhi64(s_lo, m_lo) + s_hi * m_lo + s_lo * m_hi
    st_lo = p_lo + inc_lo
    st_hi = p_hi + inc_hi + (st_lo < p_lo).astype(np.uint64)
    return st_lo, st_hi, inc_lo, inc_hi


def _mulhi64(x: NDArray[np.uint64], y: np.uint64) -> NDArray[np.uint64]:
    """High 64 bits of the 128-bit products ``x * y`` (uint64, elementwise)."""
    m32, s32 = np.uint64(_M32), np.uint64(32)
    x0, x1 = x & m32, x >> s32
    y0, y1 = y & m32, y >> s32
    p00, p01, p10, p11 = x0 * y0, x0 * y1, x1 * y0, x1 * y1
    mid = (p00 >> s32) + (p01 & m32) + (p10 & m32)
    return p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32)


def _pcg64_states(seed: int, reps: Sequence[int], stream_id: int) -> list[tuple[int, int]]:
    """``(state, inc)`` as Python ints (see :func:`_pcg64_state_words_of`)."""
    lo, hi, ilo, ihi = (w.tolist() for w in _pcg64_state_words_of(seed, reps, stream_id))
    return [
        ((h << 64) | low, (ih << 64) | il) for low, h, il, ih in zip(lo, hi, ilo, ihi, strict=True)
    ]


_M64 = (1 << 64) - 1


def _pcg64_state_words(bits: np.random.PCG64) -> tuple[Any, Any] | None:
    """Writable views of a PCG64's 128-bit state and increment, if the layout is known.

    Setting ``bits.state`` through its dict costs about 2 us; writing the four 64-bit
    words in place costs a fraction of that. The layout (``pcg64_state`` pointing to two
    little-endian ``__uint128_t``, then ``has_uint32`` and ``uinteger``) is checked here
    against the dict interface on a test state; on any mismatch None is returned and the
    dict is used.
    """
    import ctypes

    try:
        addr = bits.ctypes.state_address
        ptr = ctypes.c_void_p.from_address(addr).value
        if not ptr:
            return None
        words = (ctypes.c_uint64 * 4).from_address(ptr)
        flags = (ctypes.c_uint32 * 2).from_address(addr + ctypes.sizeof(ctypes.c_void_p))
        state, inc = (0x0123456789ABCDEF << 64) | 0x0FEDCBA987654321, (7 << 64) | 0xABC | 1
        words[0], words[1], words[2], words[3] = state & _M64, state >> 64, inc & _M64, inc >> 64
        flags[0] = flags[1] = 0
        got = bits.state
        ok = got["state"] == {"state": state, "inc": inc} and got["has_uint32"] == 0
    except (AttributeError, TypeError, ValueError, KeyError):
        return None
    return (words, flags) if ok else None


class _BulkStreams:
    """The named streams of many replications, through one reusable generator.

    :meth:`each` yields, for every replication in turn, a generator whose draws are
    exactly those of ``Streams(seed, rep).get(name)`` from its start; it is the same
    object re-seeded, so use it before asking for the next.
    """

    def __init__(self, seed: int, reps: Sequence[int]) -> None:
        self.seed = int(seed)
        self.reps = [int(r) for r in reps]
        self._bits = np.random.PCG64(0)
        self._gen = np.random.Generator(self._bits)
        self._words = _pcg64_state_words(self._bits)

    def _set(self, state: int, inc: int) -> None:
        words = self._words
        if words is None:
            self._bits.state = {
                "bit_generator": "PCG64",
                "state": {"state": state, "inc": inc},
                "has_uint32": 0,
                "uinteger": 0,
            }
            return
        state_words, flags = words
        state_words[0] = state & _M64
        state_words[1] = state >> 64
        state_words[2] = inc & _M64
        state_words[3] = inc >> 64
        flags[0] = 0  # has_uint32
        flags[1] = 0  # uinteger

    def each(self, name: str) -> Any:
        from mavsim.sim.streams import STREAM_ID

        gen = self._gen
        for state, inc in _pcg64_states(self.seed, self.reps, STREAM_ID[name]):
            self._set(state, inc)
            yield gen

    def uniforms(self, name: str, shape: tuple[int, ...]) -> FloatArray:
        """``Streams(seed, rep).get(name).random(shape)`` for every replication, stacked."""
        from mavsim.sim.streams import STREAM_ID

        out = np.empty((len(self.reps), *shape), dtype=np.float64)
        draw = self._gen.random
        if self._words is None:
            for i, (state, inc) in enumerate(_pcg64_states(self.seed, self.reps, STREAM_ID[name])):
                self._set(state, inc)
                draw(out=out[i])
            return out
        words, flags = self._words
        lo, hi, ilo, ihi = (
            w.tolist() for w in _pcg64_state_words_of(self.seed, self.reps, STREAM_ID[name])
        )
        for row, w0, w1, w2, w3 in zip(out, lo, hi, ilo, ihi, strict=True):  # _set, inlined
            words[0], words[1], words[2], words[3] = w0, w1, w2, w3
            flags[0] = flags[1] = 0
            draw(out=row)
        return out


# --------------------------------------------------------------- shared structures
@dataclass
class _RunContext:
    """What the fast engine takes from a prepared scenario."""

    prepared: Prepared  # the one owner of each replication's landmarks and mission
    terrain: Terrain
    lgraph: LandmarkGraph | None
    power: PowerModel
    streets: Any = None  # mavsim.sim.prepare.StreetIndex, for its cached next hops
    terrain_hash: str | None = None


def _context(prepared: Prepared | None, scenario: Scenario) -> _RunContext:
    """Terrain, landmark graph and power model, from `prepared` or built here."""
    from mavsim.sim.prepare import prepare

    if prepared is None or not prepared.compatible(scenario):
        prepared = prepare(scenario)
    return _RunContext(
        prepared=prepared,
        terrain=prepared.terrain,
        lgraph=prepared.lgraph,
        power=prepared.power,
        streets=prepared.streets,
        terrain_hash=prepared.terrain_hash if get_model(scenario.model).street_tables else None,
    )


def _fixed_lgraph(ctx: _RunContext) -> LandmarkGraph:
    """The landmark graph shared by all replications (landmarks not per replication)."""
    lgraph = ctx.prepared.lgraph
    if lgraph is None:
        raise EngineError("the landmark set is drawn per replication: no fixed landmark graph")
    return lgraph


def _records(columns: dict[str, Any], n: int) -> list[Any]:
    """ReplicationRecords from columns (arrays or lists of length n, or scalars)."""
    from mavsim.records import REPLICATION_FIELDS, ReplicationRecord

    cols = []
    for name in REPLICATION_FIELDS:
        v = columns[name]
        if isinstance(v, np.ndarray):
            cols.append(v.tolist())
        elif isinstance(v, list):
            cols.append(v)
        else:
            cols.append([v] * n)
    return [ReplicationRecord(*row) for row in zip(*cols, strict=True)]


class _LazyTies:
    """The ``ties`` stream of each replication, created on its first tie only."""

    def __init__(self, seed: int, reps: Sequence[int]) -> None:
        self.seed = int(seed)
        self.reps = [int(r) for r in reps]
        self._gens: dict[int, np.random.Generator] = {}

    def draw(self, rows: IntArray) -> FloatArray:
        out = np.empty(len(rows), dtype=np.float64)
        for j, i in enumerate(rows.tolist()):
            gen = self._gens.get(i)
            if gen is None:
                gen = self._gens[i] = Streams(self.seed, self.reps[i]).get("ties")
            out[j] = gen.random()
        return out


# ----------------------------------------------------------- street graph (java)
@dataclass(eq=False)
class _StreetTables:
    """The street graph as CSR arrays, nodes in sorted-id order."""

    nodes: tuple[str, ...]
    index: dict[str, int]
    indptr: IntArray
    indices: IntArray
    length_m: FloatArray
    degree: IntArray
    keys: IntArray  # row * V + column of every CSR entry, sorted
    _nhl: dict[int, NDArray[np.int16]]
    _jumps: dict[str, dict[int, tuple[IntArray, IntArray, FloatArray]]]

    @classmethod
    def build(cls, terrain: Terrain) -> _StreetTables:
        import networkx as nx

        nodes = tuple(sorted(terrain.graph.nodes))
        mat = nx.to_scipy_sparse_array(
            terrain.graph, nodelist=list(nodes), weight="length_m", format="csr"
        )
        mat.sort_indices()
        indptr = mat.indptr.astype(np.int64)
        indices = mat.indices.astype(np.int64)
        v = len(nodes)
        rows = np.repeat(np.arange(v, dtype=np.int64), np.diff(indptr))
        return cls(
            nodes=nodes,
            index={n: i for i, n in enumerate(nodes)},
            indptr=indptr,
            indices=indices,
            length_m=np.asarray(mat.data, dtype=np.float64),
            degree=np.diff(indptr),
            keys=rows * v + indices,
            _nhl={},
            _jumps={},
        )

    def next_hop_local(self, targets: IntArray, streets: Any = None) -> NDArray[np.int16]:
        """Rows: for each target, the local index (in v's neighbour list) of v's next hop.

        The next hop of v toward t is v's predecessor in a shortest-path tree rooted at t
        (undirected graph): from ``streets.next_hops`` (the Prepared's cached tables, the
        same designated hops as the DES) when given, else one Dijkstra tree per target
        here. Rows are cached per target; -1 at the target itself.
        """
        v = len(self.nodes)
        missing = [int(t) for t in np.unique(targets) if int(t) not in self._nhl]
        if missing:
            if streets is not None and list(streets.ids) == list(self.nodes):
                preds = [np.asarray(streets.next_hops(t), dtype=np.int64) for t in missing]
            else:
                from scipy.sparse import csr_array
                from scipy.sparse.csgraph import dijkstra

                mat = csr_array((self.length_m, self.indices, self.indptr), shape=(v, v))
                _, pred = dijkstra(mat, directed=False, indices=missing, return_predecessors=True)
                preds = [row.astype(np.int64) for row in pred]
            cols = np.arange(v, dtype=np.int64)
            for t, row in zip(missing, preds, strict=True):
                local = np.full(v, -1, dtype=np.int16)
                ok = (row >= 0) & (cols != t)
                pos = np.searchsorted(self.keys, cols[ok] * v + row[ok])
                local[ok] = (pos - self.indptr[cols[ok]]).astype(np.int16)
                self._nhl[t] = local
        return np.stack([self._nhl[int(t)] for t in targets])

    def jumps(
        self, targets: IntArray, nhl: NDArray[np.int16], stops: BoolArray
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """Where the deterministic next-hop walk from each node toward each target stops.

        From a node that is not a stop (a landmark, or the target itself) the swarm
        moves along exact next hops without a vote, so those rounds can be taken in one
        step. Returns ``(node, hops, length_m)`` arrays of shape (T, V): the first stop
        reached from each node, after how many edges and metres (0 at a stop). Built by
        pointer jumping (O(log depth) passes) and cached per landmark set and target.

        Parameters
        ----------
        targets : ndarray of int, shape (T,)
            Target nodes; `nhl` holds their rows of :meth:`next_hop_local`.
        nhl : ndarray of int16, shape (T, V)
        stops : ndarray of bool, shape (V,)
            The landmarks.
        """
        key = hashlib.sha1(np.packbits(stops).tobytes()).hexdigest()
        cache = self._jumps.setdefault(key, {})
        missing = [i for i, t in enumerate(targets.tolist()) if t not in cache]
        if missing:
            v = len(self.nodes)
            rows = np.asarray(missing)
            tg = targets[rows]
            local = nhl[rows].astype(np.int64)
            nodes = np.arange(v, dtype=np.int64)
            at_stop = stops[None, :] | (nodes[None, :] == tg[:, None])
            edge = self.indptr[None, :-1] + np.maximum(local, 0)
            base = (np.arange(rows.size, dtype=np.int64) * v)[:, None]
            jump = np.where(at_stop, nodes[None, :], self.indices[edge]) + base
            hops = np.where(at_stop, 0, 1).astype(np.int64)
            length = np.where(at_stop, 0.0, self.length_m[edge])
            jump, hops, length = jump.ravel(), hops.ravel(), length.ravel()
            stop_flat = at_stop.ravel()
            while True:
                going = ~stop_flat[jump]
                if not going.any():
                    break
                hops = np.where(going, hops + hops[jump], hops)
                length = np.where(going, length + length[jump], length)
                jump = np.where(going, jump[jump], jump)
            jump = jump.reshape(rows.size, v) - base
            hops = hops.reshape(rows.size, v)
            length = length.reshape(rows.size, v)
            for j, t in enumerate(tg.tolist()):
                cache[t] = (jump[j], hops[j], length[j])
        got = [cache[t] for t in targets.tolist()]
        return (
            np.stack([g[0] for g in got]),
            np.stack([g[1] for g in got]),
            np.stack([g[2] for g in got]),
        )


_STREET_CACHE: weakref.WeakKeyDictionary[Any, _StreetTables] = weakref.WeakKeyDictionary()
#: Tables by terrain content hash: a sweep prepares each cell anew (a new terrain object
#: with the same streets), and the next-hop and jump tables take about a second to build
#: on a map like carleton, so a worker keeps the tables of its last few terrains.
_STREET_BY_HASH: dict[str, _StreetTables] = {}
_STREET_BY_HASH_MAX = 4


def _street_tables(terrain: Terrain, terrain_hash: str | None = None) -> _StreetTables:
    """CSR tables of the terrain's street graph, cached per graph object and content."""
    tables = _STREET_CACHE.get(terrain.graph)
    if tables is None and terrain_hash is not None:
        tables = _STREET_BY_HASH.get(terrain_hash)
    if tables is None:
        tables = _StreetTables.build(terrain)
    _STREET_CACHE[terrain.graph] = tables
    if terrain_hash is not None and terrain_hash not in _STREET_BY_HASH:
        while len(_STREET_BY_HASH) >= _STREET_BY_HASH_MAX:
            _STREET_BY_HASH.pop(next(iter(_STREET_BY_HASH)))
        _STREET_BY_HASH[terrain_hash] = tables
    return tables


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


def _java_walk(
    st: _StreetTables,
    tours: IntArray,
    is_landmark: BoolArray,
    m: int,
    p: float,
    q: float,
    tie: str,
    streams: list[Streams],
    streets: Any = None,
    energy_per_m: float = 1.0,
    battery_j: float | None = None,
    fixed_landmarks: bool = False,
    hash_rank: IntArray | None = None,
) -> _JavaOutcome:
    """Lockstep walks of ``R`` swarms along their tours (docs/model.md 3.4).

    Parameters
    ----------
    st : _StreetTables
    tours : ndarray of int, shape (R, n)
        Node indices of each replication's tour; the swarm starts at ``tours[r, 0]``.
    is_landmark : ndarray of bool, shape (R, V)
        The landmarks of each replication.
    m, p, q, tie
        Swarm size, recognition and advice error, tie policy.
    streams : list of Streams
        One per replication.
    streets : StreetIndex, optional
        The Prepared's street index, whose cached next-hop tables are reused.
    energy_per_m, battery_j : float
        Flight energy per metre of every MAV, and its battery (None: unlimited).
    fixed_landmarks : bool
        Every replication has the same landmarks (``is_landmark`` rows equal): the
        vote-free stretches are then flown in one step each (:meth:`_StreetTables.jumps`).
    hash_rank : ndarray of int, shape (V,), optional
        ``legacy_hash`` ties: each node's bucket in the original's HashMap (its
        ``vertices.txt`` line mod 16), see :func:`_legacy_hash_order`.
    """
    n_rep, n_stop = tours.shape
    targets = np.unique(tours[:, 1:])
    row_of = np.full(len(st.nodes), -1, dtype=np.int64)
    row_of[targets] = np.arange(targets.size)
    nhl_table = st.next_hop_local(targets, streets)  # (T, V) int16
    d_max = int(st.degree.max())
    adv = _BlockDraws([s.get("advice") for s in streams], (m,), _JAVA_BLOCK)
    ties = _BlockDraws([s.get("ties") for s in streams], (), _JAVA_BLOCK)
    # the mavsim-java swarm moves by plurality (check_java_scenario)
    plurality, policy = require("plurality", tie, vectorised=True)
    # single-vote accuracy by degree - 1 (mavsim.theory.single_vote_accuracy); 1 at d = 1
    dm1_all = np.arange(d_max, dtype=np.float64)
    acc_by_dm1 = np.where(dm1_all > 0, (1 - p) * (1 - q) + p * q / np.maximum(dm1_all, 1), 1.0)
    # the swarm's exact plurality accuracy by degree - 1 (NaN without a closed form)
    miss_by_dm1 = np.array([1.0 - plurality_theory(m, d + 1, p, q, tie) for d in range(d_max)])
    theory_miss = np.zeros(n_rep, dtype=np.float64)

    cur = tours[:, 0].copy()
    stop = np.ones(n_rep, dtype=np.int64)
    tgt = tours[:, 1].copy()
    zeros_i = np.zeros(n_rep, dtype=np.int64)
    rounds, rounds_ok = zeros_i.copy(), zeros_i.copy()
    lm_rounds, lm_wrong = zeros_i.copy(), zeros_i.copy()
    readings = zeros_i.copy()
    off_hop = zeros_i.copy()
    legs_ok = zeros_i.copy()
    clean = np.ones(n_rep, dtype=bool)  # no wrong move since the start of the tour
    dist = np.zeros(n_rep, dtype=np.float64)
    finished = np.zeros(n_rep, dtype=bool)
    battery_out = np.zeros(n_rep, dtype=bool)
    # the distance after which the (equal) battery of every MAV is spent
    range_m = math.inf if battery_j is None else battery_j / energy_per_m
    active = np.arange(n_rep, dtype=np.int64)
    # the DES's bound: a tour that needs more rounds than this is abandoned
    cap = 1000 * len(st.nodes) + 100 * n_stop
    deg_rounds = np.zeros(d_max + 1, dtype=np.int64)
    deg_wrong = np.zeros(d_max + 1, dtype=np.int64)
    # one landmark set for all: the vote-free stretches between stops are taken at once
    fixed_marks = fixed_landmarks and n_rep > 0
    if fixed_marks:
        j_node, j_hops, j_len = st.jumps(targets, nhl_table, is_landmark[0])

    def arrive(ar: IntArray) -> None:
        nonlocal active
        legs_ok[ar] += clean[ar]
        stop[ar] += 1
        done = stop[ar] >= n_stop
        finished[ar[done]] = True
        going = ar[~done]
        tgt[going] = tours[going, stop[going]]
        active = active[~finished[active]]

    steps = 0
    while active.size:
        active = active[rounds[active] < cap]
        if not active.size:
            break
        if fixed_marks:
            # off a landmark (after a vote): fly the exact next hops to the next stop,
            # unless the round cap or the battery would end the flight on the way
            off = active[~is_landmark[active, cur[active]]]
            if off.size:
                tr = row_of[tgt[off]]
                h = j_hops[tr, cur[off]]
                ln = j_len[tr, cur[off]]
                ok_j = (rounds[off] + h <= cap) & (dist[off] + ln <= range_m)
                off, tr, h, ln = off[ok_j], tr[ok_j], h[ok_j], ln[ok_j]
                rounds[off] += h
                rounds_ok[off] += h
                dist[off] += ln
                cur[off] = j_node[tr, cur[off]]
                reached = off[cur[off] == tgt[off]]
                if reached.size:
                    arrive(reached)
                if not active.size:
                    break
        else:
            # landmarks differ per replication: step the vote-free rounds in a lean inner
            # loop (targets are landmarks, so every walk stops at one)
            off = active[~is_landmark[active, cur[active]]]
            while off.size:
                c = cur[off]
                edge = st.indptr[c] + nhl_table[row_of[tgt[off]], c]
                nd = dist[off] + st.length_m[edge]
                ok_s = (nd <= range_m) & (rounds[off] < cap)
                if not ok_s.all():  # left to the main loop, which ends them exactly
                    off, edge, nd = off[ok_s], edge[ok_s], nd[ok_s]
                nxt = st.indices[edge]
                rounds[off] += 1
                rounds_ok[off] += 1
                dist[off] = nd
                cur[off] = nxt
                reached = off[nxt == tgt[off]]
                if reached.size:
                    arrive(reached)
                off = off[~is_landmark[off, nxt]]
        # a stretch may have used up the round cap: the DES stops at exactly the cap
        active = active[rounds[active] < cap]
        if not active.size:
            break
        steps += 1
        c = cur[active]
        t = tgt[active]
        nh = nhl_table[row_of[t], c].astype(np.int64)
        move = nh.copy()
        lmk = is_landmark[active, c]
        li = np.flatnonzero(lmk)
        if li.size:
            reps = active[li]
            cv = c[li]
            nhl = nh[li]
            dm1 = (st.degree[cv] - 1)[:, None]
            # A vote is the designated hop with probability a = (1-p)(1-q) + pq/(d-1)
            # and each other neighbour with (1-a)/(d-1) (DES: advice read with error q,
            # then followed or not with error p); the DES records only the votes, so
            # one uniform per MAV draws the vote itself from that distribution.
            u = adv.take(reps)
            acc = acc_by_dm1[dm1]  # (n, 1)
            right = u < acc
            frac = (u - acc) / np.maximum(1.0 - acc, 1e-300)  # uniform on [0, 1) if wrong
            j = np.minimum((frac * dm1).astype(np.int64), dm1 - 1)
            vote = np.where(right, nhl[:, None], j + (j >= nhl[:, None]))
            counts = vote_counts(vote, d_max)
            tie_fn = functools.partial(_take_rows, ties, reps)
            order = None
            if policy.needs_legacy_terrain:
                if hash_rank is None:
                    raise EngineError("legacy_hash ties need the vertex lines of a legacy map")
                order = _legacy_hash_order(st, cv, vote, hash_rank, d_max)
            qualify = plurality.qualify_many(counts, counts.sum(axis=1))
            chosen, _ = settle_groups(qualify, counts, policy, tie_fn, nhl, order)
            move[li] = chosen
            ok = chosen == nhl
            lm_rounds[reps] += 1  # reps are distinct
            theory_miss[reps] += miss_by_dm1[dm1[:, 0]]
            lm_wrong[reps] += ~ok
            off_hop[reps] += m - counts[np.arange(reps.size), nhl]
            readings[reps] += m
            clean[reps] &= ok
            deg_rounds += np.bincount(dm1[:, 0] + 1, minlength=d_max + 1)
            deg_wrong += np.bincount(dm1[:, 0] + 1, weights=~ok, minlength=d_max + 1).astype(
                np.int64
            )
        edge = st.indptr[c] + move
        nxt = st.indices[edge]
        rounds[active] += 1
        rounds_ok[active] += move == nh
        new_dist = dist[active] + st.length_m[edge]
        dry = new_dist > range_m
        if dry.any():  # every MAV runs dry on this edge at the same moment
            out_r = active[dry]
            battery_out[out_r] = True
            dist[out_r] = range_m
            keep = ~dry
            active, nxt, t, new_dist = active[keep], nxt[keep], t[keep], new_dist[keep]
        dist[active] = new_dist
        cur[active] = nxt
        arrived = nxt == t
        if arrived.any():
            arrive(active[arrived])
    return _JavaOutcome(
        rounds=rounds,
        rounds_correct=rounds_ok,
        landmark_rounds=lm_rounds,
        landmark_wrong=lm_wrong,
        readings=readings,
        votes_off_hop=off_hop,
        battery_out=battery_out,
        distance_m=dist,
        legs_done=stop - 1,
        legs_correct=legs_ok,
        finished=finished,
        steps=steps,
        by_degree_rounds=deg_rounds,
        by_degree_wrong=deg_wrong,
        theory_miss=theory_miss,
    )


def _legacy_hash_order(
    st: _StreetTables, nodes: IntArray, vote: IntArray, hash_rank: IntArray, d_max: int
) -> IntArray:
    """The rank of each neighbour in the original's vote HashMap (``legacy_hash`` ties).

    The DES (:mod:`mavsim.sim.java`) takes, among the tied vertices, the smallest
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
    plans = ctx.prepared.plans([s.replication for s in streams], scenario)
    for i, plan in enumerate(plans):
        marks = plan.lgraph.landmarks
        idx = np.fromiter((st.index[n] for n in marks), dtype=np.int64, count=len(marks))
        masks[i, idx] = True
        tours.append(
            np.fromiter(
                (st.index[w] for w in plan.mission.waypoints),
                dtype=np.int64,
                count=len(plan.mission.waypoints),
            )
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
    out = _java_walk(
        st,
        tours,
        masks,
        m,
        float(err.recognition),
        float(err.advice),
        scenario.decision.tie_break,
        streams,
        ctx.streets,
        float(ctx.power.flight_energy_j(1.0, float(scenario.swarm.speed_mps))),
        scenario.swarm.battery_j,
        ctx.prepared.landmarks is not None,  # a fixed landmark set
        hash_rank,
    )
    return out, tours


def _run_java(ctx: _RunContext, scenario: Scenario, reps: Sequence[int]) -> list[Any]:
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
        # the DES counts each landmark vote once, as an advice decision (mavsim.sim.java)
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


# ------------------------------------------------------------------- paper: plans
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


@dataclass(eq=False)
class _PathSampler:
    """Draws k-hop path plans with the distribution of :func:`mavsim.mission.make_mission`.

    ``make_mission`` takes sources in a random order and keeps the first with a
    landmark exactly k hops away: a uniform source among those that have one; then a
    uniform target among them; then the least-length k-hop path (ties: the
    lexicographically smallest prefix, layer by layer). The sampler draws the same
    source and target distribution with two integers from the ``mission`` stream and
    caches each source's layered least-length paths, so a plan costs microseconds.
    """

    lgraph: LandmarkGraph
    k: int
    sources: tuple[int, ...]
    targets: dict[int, IntArray]
    hops: FloatArray
    index: dict[str, int]
    _plans: dict[tuple[int, int], _Plan]
    # vectorised draws: sources, padded target lists, plan ids and per-plan arrays
    _src: IntArray
    _tpad: IntArray
    _tcnt: IntArray
    _pid: NDArray[np.int32]
    _list: list[_Plan]
    _tables: tuple[FloatArray, IntArray, IntArray] | None = None

    @classmethod
    def build(cls, lgraph: LandmarkGraph, k: int) -> _PathSampler:
        marks = lgraph.landmarks
        hops = np.asarray(lgraph.hop_distances(list(marks)), dtype=np.float64)
        targets = {i: np.flatnonzero(hops[i] == k) for i in range(len(marks))}
        sources = tuple(i for i in range(len(marks)) if targets[i].size)
        if not sources:
            finite = hops[np.isfinite(hops)]
            raise InputError(
                f"mission.segments: {k} segments asked, but the landmark graph allows at "
                f"most {int(finite.max()) if finite.size else 0} (its diameter in hops, "
                f"{len(marks)} landmarks); lower mission.segments or choose more landmarks"
            )
        index = {n: i for i, n in enumerate(marks)}
        n = len(marks)
        tcnt = np.array([targets[i].size for i in range(n)], dtype=np.int64)
        tpad = np.zeros((n, max(1, int(tcnt.max()))), dtype=np.int64)
        for i in range(n):
            tpad[i, : tcnt[i]] = targets[i]
        src = np.array(sources, dtype=np.int64)
        pid = np.full((n, n), -1, dtype=np.int32)
        return cls(lgraph, k, sources, targets, hops, index, {}, src, tpad, tcnt, pid, [])

    def _path(self, s: int, t: int) -> tuple[str, ...]:
        """The least-length k-hop path from s to t, ties to the smallest prefix.

        The layered dynamic programme of :func:`mavsim.mission.make_mission`, restricted to
        the landmarks on some k-hop path from s to t (``hops[s, v] + hops[v, t] == k``):
        every predecessor chain of t lies among them, so ``best[t]`` is the same.
        """
        marks = self.lgraph.landmarks
        g = self.lgraph.graph
        row = self.hops[s]
        on_path = (row + self.hops[t]) == self.k
        best: dict[str, tuple[float, tuple[str, ...]]] = {marks[s]: (0.0, (marks[s],))}
        for level in range(1, self.k + 1):
            for j in np.flatnonzero(on_path & (row == level)):
                v = marks[int(j)]
                options = [
                    (best[u][0] + float(g.edges[u, v]["length_m"]), (*best[u][1], v))
                    for u in g.adj[v]
                    if u in best and row[self.index[u]] == level - 1
                ]
                if options:
                    best[v] = min(options)
        return best[marks[t]][1]

    def draw_many(
        self, u: FloatArray
    ) -> tuple[list[_Plan], tuple[FloatArray, IntArray, IntArray]]:
        """Plans for uniforms ``u`` (shape (R, 2)): a source, then a target among its own.

        Returns the plans and their stacked ``(leg_m, n_adv, n_rec)`` arrays, gathered
        from per-plan tables, so a batch costs no Python work per replication once its
        endpoints have been seen.
        """
        ns = self._src.size
        s = self._src[np.minimum((u[:, 0] * ns).astype(np.int64), ns - 1)]
        cnt = self._tcnt[s]
        t = self._tpad[s, np.minimum((u[:, 1] * cnt).astype(np.int64), cnt - 1)]
        ids = self._pid[s, t]
        missing = np.flatnonzero(ids < 0)
        if missing.size:
            for a, b in sorted(set(zip(s[missing].tolist(), t[missing].tolist(), strict=True))):
                plan = self._plans.get((a, b))
                if plan is None:
                    plan = self._plans[(a, b)] = _make_plan(self.lgraph, self._path(a, b))
                self._pid[a, b] = len(self._list)
                self._list.append(plan)
            self._tables = None
            ids = self._pid[s, t]
        if self._tables is None:
            self._tables = (
                np.stack([pl.leg_m for pl in self._list]),
                np.stack([pl.n_adv for pl in self._list]),
                np.stack([pl.n_rec for pl in self._list]),
            )
        legs, n_adv, n_rec = self._tables
        plans = [self._list[i] for i in ids.tolist()]
        return plans, (legs[ids], n_adv[ids], n_rec[ids])

    def draw(self, rng: np.random.Generator) -> _Plan:
        u_s, u_t = rng.random(2).tolist()  # one call: integers() costs more than it draws
        s = self.sources[min(int(u_s * len(self.sources)), len(self.sources) - 1)]
        cand = self.targets[s]
        t = int(cand[min(int(u_t * cand.size), cand.size - 1)])
        plan = self._plans.get((s, t))
        if plan is None:
            plan = self._plans[(s, t)] = _make_plan(self.lgraph, self._path(s, t))
        return plan


_SAMPLERS: weakref.WeakKeyDictionary[Any, dict[int, _PathSampler]] = weakref.WeakKeyDictionary()

#: Above this many landmarks the all-pairs hop matrix is not worth it; plans then come
#: from :func:`mavsim.mission.make_mission` one by one.
_SAMPLER_MAX_LANDMARKS = 2500


def _paper_plans(
    ctx: _RunContext, scenario: Scenario, reps: list[int], bulk: _BulkStreams
) -> tuple[list[_Plan], tuple[FloatArray, IntArray, IntArray] | None]:
    """The flight plan of each replication, and their stacked arrays when at hand."""
    from mavsim.mission import make_mission
    from mavsim.sim.prepare import landmarks_per_replication

    spec = scenario.mission
    if landmarks_per_replication(scenario) or spec.kind != "path" or not spec.per_replication:
        # the DES's own plans (Prepared.plans); k-hop plans per replication over a fixed
        # landmark set are drawn by the sampler below instead
        made: dict[tuple[int, tuple[str, ...]], _Plan] = {}  # one per distinct plan
        plans = []
        for p in ctx.prepared.plans(reps, scenario):
            key = (id(p.lgraph), p.mission.waypoints)
            if key not in made:
                made[key] = _make_plan(p.lgraph, p.mission.waypoints)
            plans.append(made[key])
        return plans, None
    lgraph = _fixed_lgraph(ctx)
    if len(lgraph.landmarks) > _SAMPLER_MAX_LANDMARKS:
        return [
            _make_plan(lgraph, make_mission(ctx.terrain, lgraph, spec, gen).waypoints)
            for gen in bulk.each("mission")
        ], None
    per_graph = _SAMPLERS.setdefault(lgraph, {})
    k = int(spec.segments or 0)
    sampler = per_graph.get(k)
    if sampler is None:
        sampler = _PathSampler.build(lgraph, k)
        per_graph[k] = sampler
    return sampler.draw_many(bulk.uniforms("mission", (2,)))


# ------------------------------------------------------------------- paper: kernel
@dataclass
class _PaperOutcome:
    on_plan: IntArray
    segments_correct: IntArray
    decisions: dict[str, IntArray]
    wrong: dict[str, IntArray]
    readings: dict[str, IntArray]
    readings_wrong: dict[str, IntArray]
    messages_sent: IntArray
    messages_delivered: IntArray
    splits: IntArray
    energy_j_swarm: FloatArray
    distance_m_total: FloatArray
    flight_time_s: FloatArray
    steps: IntArray
    group_steps: dict[str, IntArray]
    energy_theory_j: FloatArray
    segment_pairs: IntArray
    segment_pairs_wrong: IntArray


def _value_ranks(
    values: Sequence[tuple[str, ...]], width: int, binary_u: FloatArray | None
) -> IntArray:
    """Rank of each value's id among the values of its decision point (``lowest_id``).

    Column 0 is the correct value. With `binary_u` (one uniform per decision point), the
    single wrong option (column 1) is drawn uniformly among the other candidates, as the
    DES draws it; its id decides whether the correct value is the lower one.
    """
    out = np.full((len(values), width), width, dtype=np.int64)
    for i, vals in enumerate(values):
        if binary_u is not None:
            if len(vals) > 1:
                pick = vals[1 + min(int(binary_u[i] * (len(vals) - 1)), len(vals) - 2)]
                vals = (vals[0], pick)
            else:
                vals = vals[:1]
        order = sorted(range(len(vals)), key=lambda j: vals[j])
        out[i, order] = np.arange(len(vals))
    return out


def _paper_kernel(
    plans: list[_Plan],
    scenario: Scenario,
    reps: list[int],
    power: PowerModel,
    tables: tuple[FloatArray, IntArray, IntArray] | None = None,
) -> _PaperOutcome:
    """All replications of the paper model with abort, one decision at a time."""
    n_rep = len(plans)
    m = int(scenario.swarm.size)
    k = len(plans[0].leg_m)
    if tables is None:
        if any(len(p.leg_m) != k for p in plans):
            raise EngineError("the fast engine needs plans of equal length in one batch")
        tables = (
            np.stack([pl.leg_m for pl in plans]),
            np.stack([pl.n_adv for pl in plans]),
            np.stack([pl.n_rec for pl in plans]),
        )
    err, dec = scenario.errors, scenario.decision
    rule, policy = require(dec.rule, dec.tie_break, vectorised=True)
    p, q = float(err.recognition), float(err.advice)
    shared = err.advice_scope == "shared"
    speed = float(scenario.swarm.speed_mps)
    window = float(scenario.radio.vote_window_s)
    hover_j = float(power.hover_power_w) * window
    legs, n_adv, n_rec = tables  # (R, k) each
    leg_j = np.asarray(power.flight_energy_j(legs, speed))
    binary = err.alternatives == "binary"
    if binary:  # one wrong option per decision point; none at a dead end
        n_adv, n_rec = np.minimum(n_adv, 1), np.minimum(n_rec, 1)
    width = int(max(n_adv.max(), n_rec.max())) + 1
    ranks: dict[str, IntArray] = {}
    # every uniform of a replication, drawn in one block from its own streams; with
    # lowest_id ties on binary alternatives one more column picks each wrong option
    extra = 1 if policy.ordered and binary else 0
    bulk = _BulkStreams(scenario.run.seed, reps)
    adv_cols = 1 if shared else m
    u_adv_all = bulk.uniforms("advice", (k, adv_cols + extra))
    u_rec_all = bulk.uniforms("recognition", (k, m + extra))
    u_adv, u_rec = u_adv_all[:, :, :adv_cols], u_rec_all[:, :, :m]
    if policy.ordered:
        ranks["advice"] = np.stack(
            [
                _value_ranks(pl.adv_values, width, u_adv_all[j, :, -1] if extra else None)
                for j, pl in enumerate(plans)
            ]
        )
        ranks["recognition"] = np.stack(
            [
                _value_ranks(pl.rec_values, width, u_rec_all[j, :, -1] if extra else None)
                for j, pl in enumerate(plans)
            ]
        )

    ties = _LazyTies(scenario.run.seed, reps)

    def tie_draw(rows: IntArray, live: IntArray) -> FloatArray:
        return ties.draw(live[rows])

    on = np.ones((n_rep, m), dtype=bool)
    zeros = np.zeros(n_rep, dtype=np.int64)
    decisions = {"advice": zeros.copy(), "recognition": zeros.copy()}
    wrong = {"advice": zeros.copy(), "recognition": zeros.copy()}
    readings = {"advice": zeros.copy(), "recognition": zeros.copy()}
    readings_wrong = {"advice": zeros.copy(), "recognition": zeros.copy()}
    sent, delivered, splits, seg_ok, steps = (zeros.copy() for _ in range(5))
    group_steps = {"advice": zeros.copy(), "recognition": zeros.copy()}
    # (MAV, segment) pairs: started by the advice decision; under abort a MAV that
    # decides wrong leaves the plan, so each wrong pair is counted once
    seg_pairs, seg_wrong = zeros.copy(), zeros.copy()
    e_on = np.zeros(n_rep)  # energy of one MAV still on the plan
    d_on = np.zeros(n_rep)
    t_on = np.zeros(n_rep)
    e_lost = np.zeros(n_rep)  # summed over the MAVs already lost
    d_lost = np.zeros(n_rep)

    all_rows = np.arange(n_rep)
    zero_correct = np.zeros(n_rep, np.int64)
    planned_n = np.full(n_rep, m)

    def decide(kind: str, i: int, u: FloatArray, prob: float, n_alt: IntArray) -> None:
        # rows whose group is gone take part with no voter: every update below is zero
        o = on
        n = o.sum(axis=1)
        alive = n > 0
        if not alive.any():
            return
        wrong_read = u < prob
        if binary:
            if n_alt.min() <= 0:  # a dead end has no wrong option
                wrong_read &= (n_alt > 0)[:, None]
            value = wrong_read.view(np.int8)  # the single wrong option is value 1
        else:
            wrong_read = wrong_read & (n_alt > 0)[:, None]
            alt = _wrong_value(u, prob, np.broadcast_to(n_alt[:, None], u.shape))
            value = np.where(wrong_read, alt, 0)
        if value.shape[1] == 1:  # shared advice: one reading for everyone
            wrong_read = np.broadcast_to(wrong_read, o.shape)
            value = np.broadcast_to(value, o.shape)
        n_wrong = (wrong_read & o).sum(axis=1)
        if width == 2:  # two values: the counts are n - w and w
            counts = np.stack([n - n_wrong, n_wrong], axis=1)
        else:
            counts = _small_counts(value, width, o)
        qualify = rule.qualify_many(counts, planned_n if dec.quorum == "planned" else n)
        order = ranks[kind][:, i] if kind in ranks else None
        chosen, keep = settle_groups(
            qualify, counts, policy, lambda rows: tie_draw(rows, all_rows), zero_correct, order
        )
        if width == 2:
            # where the MAVs holding value 0 and value 1 end up
            end0 = np.where(keep[:, 0], 0, chosen)
            end1 = np.where(keep[:, 1], 1, chosen)
            # with two values, value 1 is exactly a wrong reading
            stay = o & np.where(wrong_read, (end1 == 0)[:, None], (end0 == 0)[:, None])
            n_new = np.where(end0 == 0, counts[:, 0], 0) + np.where(end1 == 0, n_wrong, 0)
            parts = 1 + ((counts[:, 0] > 0) & (n_wrong > 0) & (end0 != end1))
        else:
            kept = np.take_along_axis(keep, value.astype(np.intp), axis=1)
            final = np.where(kept, value, chosen[:, None])
            stay = o & (final == 0)
            n_new = stay.sum(axis=1)
            # the group parts into one group per value its MAVs end on
            parts = (_small_counts(np.maximum(final, 0), width, o) > 0).sum(axis=1)
        lost = n - n_new
        splits[:] += np.where(alive, parts - 1, 0)
        # one decision per deciding MAV; the MAVs that leave the plan decided wrong
        decisions[kind] += n
        wrong[kind] += np.where(alive, lost, 0)
        readings[kind] += n
        readings_wrong[kind] += n_wrong
        pairs = n * (n - 1)  # ideal radio: every reading reaches every other member
        sent[:] += pairs
        delivered[:] += pairs
        steps[:] += alive
        group_steps[kind] += alive
        if kind == "advice":
            seg_pairs[:] += n
        seg_wrong[:] += np.where(alive, lost, 0)
        # the vote window is hovered by every MAV of the group; the lost ones stop here
        e_on[alive] += hover_j
        t_on[alive] += window
        e_lost[:] += lost * e_on
        d_lost[:] += lost * d_on
        on[:] = stay

    for i in range(k):
        decide("advice", i, u_adv[:, i, :], q, n_adv[:, i])
        flying = on.any(axis=1)
        e_on[flying] += leg_j[flying, i]
        d_on[flying] += legs[flying, i]
        t_on[flying] += legs[flying, i] / speed
        decide("recognition", i, u_rec[:, i, :], p, n_rec[:, i])
        # the DES counts leading segments that some group flew with every decision
        # correct; under abort the MAVs still on the plan are such a group
        seg_ok += on.any(axis=1)
    n_final = on.sum(axis=1)
    return _PaperOutcome(
        on_plan=n_final,
        segments_correct=seg_ok,
        decisions=decisions,
        wrong=wrong,
        readings=readings,
        readings_wrong=readings_wrong,
        messages_sent=sent,
        messages_delivered=delivered,
        splits=splits,
        energy_j_swarm=e_lost + n_final * e_on,
        distance_m_total=d_lost + n_final * d_on,
        flight_time_s=t_on,
        steps=steps,
        group_steps=group_steps,
        energy_theory_j=_energy_theory(scenario, leg_j, hover_j),
        segment_pairs=seg_pairs,
        segment_pairs_wrong=seg_wrong,
    )


def _energy_theory(scenario: Scenario, leg_j: FloatArray, hover_j: float) -> FloatArray:
    """Per replication, ``mavsim.analysis.energy_theory_j`` of its plan (NaN if none)."""
    from mavsim.analysis import decision_errors

    errs = decision_errors(scenario)
    if errs is None:
        return np.full(leg_j.shape[0], math.nan)
    p_m, q_m = errs
    reach = ((1.0 - p_m) * (1.0 - q_m)) ** np.arange(leg_j.shape[1])
    return (reach * (hover_j + (1.0 - q_m) * (leg_j + hover_j))).sum(axis=1)


def _run_paper(ctx: _RunContext, scenario: Scenario, reps: Sequence[int]) -> list[Any]:
    reps = [int(r) for r in reps]
    seed = int(scenario.run.seed)
    plans, tables = _paper_plans(ctx, scenario, reps, _BulkStreams(plan_seed_of(scenario), reps))
    # plans of one batch may differ in length only with per-replication landmark sets
    by_len: dict[int, list[int]] = {}
    if tables is not None:  # sampled k-hop plans: one length
        by_len[len(plans[0].leg_m)] = list(range(len(plans)))
    else:
        for i, pl in enumerate(plans):
            by_len.setdefault(len(pl.leg_m), []).append(i)
    m = int(scenario.swarm.size)
    half_m = (m + 1) // 2
    records: list[Any] = [None] * len(reps)
    for idx in by_len.values():
        sub = [reps[i] for i in idx]
        out = _paper_kernel(
            plans if tables is not None else [plans[i] for i in idx],
            scenario,
            sub,
            ctx.power,
            tables,
        )
        n = len(idx)
        n_fin = out.on_plan
        cols: dict[str, Any] = {
            "replication": sub,
            "seed": seed,
            "swarm_size": m,
            "segments": len(plans[idx[0]].leg_m),
            "segments_correct": out.segments_correct,
            "success_all": n_fin == m,
            "success_any": n_fin > 0,
            "success_majority": n_fin >= half_m,
            "recognition_decisions": out.decisions["recognition"],
            "recognition_wrong": out.wrong["recognition"],
            "advice_decisions": out.decisions["advice"],
            "advice_wrong": out.wrong["advice"],
            "group_decisions": out.steps,
            "advice_group_decisions": out.group_steps["advice"],
            "recognition_group_decisions": out.group_steps["recognition"],
            "segment_pairs": out.segment_pairs,
            "segment_pairs_wrong": out.segment_pairs_wrong,
            "segment_groups": out.group_steps["advice"],
            "recognition_readings": out.readings["recognition"],
            "recognition_readings_wrong": out.readings_wrong["recognition"],
            "advice_readings": out.readings["advice"],
            "advice_readings_wrong": out.readings_wrong["advice"],
            "rounds": 0,
            "rounds_correct": 0,
            "round_accuracy": math.nan,
            "round_accuracy_theory": math.nan,
            "energy_j_per_mav": out.energy_j_swarm / m,
            "energy_j_per_mav_theory": out.energy_theory_j,
            "energy_j_swarm": out.energy_j_swarm,
            "energy_wm_per_mav": math.nan,
            "distance_m": out.distance_m_total / m,
            "flight_time_s": out.flight_time_s,
            "messages_sent": out.messages_sent,
            "messages_delivered": out.messages_delivered,
            "messages_lost": 0,
            "splits": out.splits,
            "mavs_lost": m - n_fin,
            "mavs_failed": 0,
            "mavs_battery_out": 0,
            "mavs_lost_wrong": m - n_fin,  # abort: a wrong decision is the only loss
            "mavs_lost_retries": 0,
            "mavs_lost_legs": 0,
            "mavs_lost_separated": 0,
            "events": out.steps,
            "engine": "fast",
        }
        for i, rec in zip(idx, _records(cols, n), strict=True):
            records[i] = rec
    return records


# ------------------------------------------------------------------ the entry point
def run_fast(
    prepared: Any, scenario: Scenario, replications: Sequence[int], trace: bool = False
) -> Any:
    """Simulate `replications` of `scenario` with the vectorised engine.

    Parameters
    ----------
    prepared : Prepared or None
        From :func:`mavsim.sim.prepare.prepare`: the terrain, landmark graph and power
        model are taken from it (built here when it is None).
    scenario : Scenario
    replications : sequence of int
        Replication indices; record ``i`` depends only on ``(run.seed, i)``.
    trace : bool
        Must be False: the fast engine records no decisions.

    Returns
    -------
    RunResult
        ``engine == "fast"``; ``events`` is the number of vectorised steps.

    Raises
    ------
    EngineError
        When :func:`fast_applicable` says the scenario needs the DES.
    """
    from mavsim.sim import RunResult

    ok, why = fast_applicable(scenario, trace)
    if not ok:
        raise EngineError(f"the fast engine cannot simulate this scenario: {why}")
    t0 = time.perf_counter()
    reps = [int(r) for r in replications]
    ctx = _context(prepared, scenario)
    if not reps:
        records: list[Any] = []
    else:
        records = get_model(scenario.model).fast_runner()(ctx, scenario, reps)
    events = int(sum(r.events for r in records))
    return RunResult(
        records=records,
        decisions=[],
        engine="fast",
        events=events,
        wall_s=time.perf_counter() - t0,
    )
