"""The ``paper`` model's vectorised code (docs/model.md 3.3, 6).

Ideal radio (no loss, no blackouts, no failures, latency within the vote window),
``on_error: abort``, majority or plurality rule, binary or neighbour alternatives, every
tie policy but ``legacy_hash``, per-MAV or shared advice, path or explicit plans, no
battery limit (:func:`paper_fast_problems` says what is not covered). Under ``abort``
only the MAVs that keep to the plan matter: one group, whose size shrinks as MAVs decide
wrongly, so a replication's state is which of its MAVs are still on the plan. Each of
the ``2 k`` decisions is one vectorised step over all replications. k-hop plans are
drawn with the distribution of :func:`mavsim.mission.make_mission`, the same plan for the
same endpoints (:class:`~mavsim.models.paper.plans._PathSampler`, which builds the plans
of a batch's new endpoints together).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import EngineError
from mavsim.models.paper.correlation import common_error_prob
from mavsim.models.paper.plans import _make_plan, _PathSampler, _Plan
from mavsim.models.paper.unequal import ROWS, draws_needed, is_per_mav, is_unequal, mav_probs
from mavsim.physics.radio_energy import radio_costs_j
from mavsim.record_columns import RecordColumns
from mavsim.sim.bulk import _BulkStreams, _LazyTies
from mavsim.sim.context import _fixed_lgraph, _records, _RunContext
from mavsim.sim.rules import model_problems, require, vote_weights
from mavsim.sim.streams import plan_seed_of
from mavsim.sim.vector import _small_counts, _wrong_value, row_counts, settle_groups

if TYPE_CHECKING:
    from mavsim.physics.energy import PowerModel
    from mavsim.scenario import Scenario

__all__ = ["paper_fast_problems"]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def paper_fast_problems(scenario: Scenario) -> list[str]:
    """What the paper model's vectorised code does not cover in `scenario`.

    ``swarm.formation``, every ``decision.quorum`` and ``decision.merge`` are covered: the
    ideal radio it needs ignores positions and makes ``heard`` the group's size (as
    ``alive``), and under ``abort`` only one group is ever left to merge with.
    """
    radio, dec = scenario.radio, scenario.decision
    reasons = model_problems("paper", dec.rule, dec.tie_break)
    if scenario.swarm.battery_j is not None:
        reasons.append("swarm.battery_j is set (fast needs no battery limit in the paper model)")
    if radio.latency_s > radio.vote_window_s:
        reasons.append("radio.latency_s exceeds radio.vote_window_s (votes arrive too late)")
    if dec.on_error != "abort":
        reasons.append(f"decision.on_error is {dec.on_error!r} (fast needs 'abort')")
    if scenario.swarm.byzantine > 0 and scenario.errors.alternatives != "binary":
        reasons.append(
            "swarm.byzantine with errors.alternatives neighbours (fast has Byzantine MAVs "
            "under binary alternatives only)"
        )
    if scenario.mission.kind not in ("path", "explicit"):
        reasons.append(
            f"mission.kind is {scenario.mission.kind!r} (fast flies 'path' or 'explicit' "
            "plans in the paper model)"
        )
    return reasons


# ------------------------------------------------------------------- paper: plans
_SAMPLERS: weakref.WeakKeyDictionary[Any, dict[int, _PathSampler]] = weakref.WeakKeyDictionary()


def _paper_plans(
    ctx: _RunContext, scenario: Scenario, reps: list[int], bulk: _BulkStreams
) -> tuple[Sequence[_Plan], tuple[FloatArray, IntArray, IntArray] | None]:
    """The flight plan of each replication, and their stacked arrays when at hand.

    Sampled k-hop plans come as a sequence that builds each :class:`_Plan` only when
    read (the ``lowest_id`` ranks read them; the kernel reads the arrays alone).
    """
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


def _decision_probs(
    bulk: _BulkStreams, k: int, q: float, p: float, rho: float, shared: bool
) -> tuple[list[float | FloatArray], list[float | FloatArray]]:
    """Each decision's error probability: per segment, advice and recognition.

    q and p themselves when ``rho = 0`` (no draw); else (R, 1) arrays of the common error
    probabilities of :func:`~mavsim.models.paper.correlation.common_error_prob`, from the
    ``correlation`` stream in the order the DES opens the decisions (advice of segment i,
    then its recognition).
    """
    if rho <= 0.0:
        return [q] * k, [p] * k
    u = bulk.uniforms("correlation", (k, 2))
    q_all = common_error_prob(q, rho, u[:, :, 0:1])
    p_all = common_error_prob(p, rho, u[:, :, 1:2])
    # a shared sign is wrong with probability q whatever the decision's error probability
    q_at: list[float | FloatArray] = [q] * k if shared else [q_all[:, i] for i in range(k)]
    return q_at, [p_all[:, i] for i in range(k)]


def _read_values(
    u: FloatArray,
    prob: float | FloatArray,
    n_alt: IntArray,
    binary: bool,
    shape: tuple[int, ...],
) -> tuple[BoolArray, Any]:
    """The MAVs' readings of one decision: (wrong or not, value index), of `shape`.

    Value 0 is the correct one; a dead end (``n_alt = 0``) has no wrong option. One
    column (shared advice) is one reading for everyone.
    """
    wrong_read = u < prob
    if binary:
        if n_alt.min() <= 0:  # a dead end has no wrong option
            wrong_read &= (n_alt > 0)[:, None]
        value: Any = wrong_read.view(np.int8)  # the single wrong option is value 1
    else:
        wrong_read = wrong_read & (n_alt > 0)[:, None]
        alt = _wrong_value(u, prob, np.broadcast_to(n_alt[:, None], u.shape))
        value = np.where(wrong_read, alt, 0)
    if value.shape[1] == 1:  # shared advice: one reading for everyone
        wrong_read = np.broadcast_to(wrong_read, shape)
        value = np.broadcast_to(value, shape)
    return wrong_read, value


def _unequal_probs(
    bulk: _BulkStreams, scenario: Scenario, m: int
) -> tuple[FloatArray, FloatArray] | None:
    """Each MAV's (advice, recognition) error probabilities; None when all share p and q.

    Shapes ``(m,)`` (a number or a list) or ``(R, m)`` (a distribution: the ``unequal``
    block the DES draws, :func:`mavsim.models.paper.readings.own_error_probs`).
    """
    err = scenario.errors
    if not is_unequal(err):
        return None
    u = bulk.uniforms("unequal", (ROWS, m)) if draws_needed(err) else None
    p_i = mav_probs(err.recognition, m, None if u is None else u[:, 0, :])
    q_i = mav_probs(err.advice, m, None if u is None else u[:, 1, :])
    return q_i, p_i


def _unequal_decisions(
    bulk: _BulkStreams,
    scenario: Scenario,
    q_at: list[float | FloatArray],
    p_at: list[float | FloatArray],
    weighted: bool,
) -> tuple[
    list[float | FloatArray], list[float | FloatArray], dict[str, tuple[IntArray, FloatArray]]
]:
    """Each decision's error probabilities with unequal MAVs, and the MAVs' vote weights.

    Column j is MAV j with its own probabilities (:func:`_unequal_probs`; correlated
    errors never come with them). The weights (weighted rule only, else empty) are
    :func:`mavsim.sim.rules.vote_weights` of each MAV's own probability per kind.
    """
    err = scenario.errors
    m, k = int(scenario.swarm.size), len(q_at)
    own = _unequal_probs(bulk, scenario, m)
    if own is not None:
        if is_per_mav(err.advice):
            q_at = [own[0]] * k
        if is_per_mav(err.recognition):
            p_at = [own[1]] * k
    if not weighted:
        return q_at, p_at, {}
    q_own = float(err.advice) if own is None else own[0]
    p_own = float(err.recognition) if own is None else own[1]
    return q_at, p_at, {"advice": vote_weights(q_own), "recognition": vote_weights(p_own)}


def _value_weights(
    value: Any, width: int, on: BoolArray, weights: tuple[IntArray, FloatArray]
) -> tuple[IntArray, FloatArray]:
    """The summed vote weights of each value of every group, (certain, log-odds) (R, D)."""
    certain = np.broadcast_to(weights[0], on.shape)
    log_odds = np.broadcast_to(weights[1], on.shape)
    sel = [(value == v) & on for v in range(width)]
    # row-major before the float sums: numpy adds a row's floats pairwise in that layout
    # and one by one in the other, and the last bits may decide a near tie
    return (
        np.stack([np.where(x, certain, 0).sum(axis=1) for x in sel], axis=1),
        np.stack(
            [np.ascontiguousarray(np.where(x, log_odds, 0.0)).sum(axis=1) for x in sel], axis=1
        ),
    )


def _with_liars(
    wrong_read: BoolArray, on: BoolArray, liar: BoolArray, n_alt: IntArray
) -> tuple[BoolArray, BoolArray, IntArray]:
    """Binary readings with the Byzantine MAVs' lies: (wrong sent, honest wrong, honest n).

    A liar sends the one wrong option wherever there is one (not at a dead end); the
    reading counters keep the honest MAVs only, as the DES counts them.
    """
    honest_wrong = wrong_read & on & ~liar
    n_read = row_counts(on & ~liar)
    sent_wrong = wrong_read | (liar[None, :] & (n_alt > 0)[:, None])
    return sent_wrong, honest_wrong, n_read


def _paper_kernel(
    plans: Sequence[_Plan],
    scenario: Scenario,
    reps: list[int],
    power: PowerModel,
    tables: tuple[FloatArray, IntArray, IntArray] | None = None,
) -> _PaperOutcome:
    """All replications of the paper model with abort, one decision at a time."""
    n_rep = len(plans)
    m = int(scenario.swarm.size)
    k = len(plans[0].leg_m) if tables is None else int(tables[0].shape[1])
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
    q_at, p_at = _decision_probs(bulk, k, q, p, float(err.correlation), shared)
    q_at, p_at, weights_of = _unequal_decisions(bulk, scenario, q_at, p_at, rule.weighted)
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

    # (R, m) with the replications fastest in memory, as the uniforms come: a sum over
    # the MAVs of every replication then adds m contiguous rows
    on = np.ones((m, n_rep), dtype=bool).T
    n_on = np.full(n_rep, m, dtype=np.int64)  # MAVs still on the plan
    # Byzantine MAVs: with the ideal radio fast needs, the MAVs are exchangeable, so the
    # liars may be the first f columns; under binary both strategies send the one wrong option
    liar = np.arange(m) < int(scenario.swarm.byzantine)
    has_liars = bool(liar.any())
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

    def decide(
        kind: str, i: int, u: FloatArray, prob: float | FloatArray, n_alt: IntArray
    ) -> None:
        # rows whose group is gone take part with no voter: every update below is zero
        nonlocal n_on
        o, n = on, n_on
        alive = n > 0
        if not alive.any():
            return
        wrong_read, value = _read_values(u, prob, n_alt, binary, o.shape)
        n_wrong = row_counts(wrong_read & o)
        n_honest_wrong, n_read = n_wrong, n
        if has_liars:  # binary only (paper_fast_problems): a lie is the wrong option 1
            wrong_read, honest_wrong, n_read = _with_liars(wrong_read, o, liar, n_alt)
            value = wrong_read.view(np.int8)
            n_wrong = row_counts(wrong_read & o)
            n_honest_wrong = row_counts(honest_wrong)
        if width == 2:  # two values: the counts are n - w and w
            counts = np.stack([n - n_wrong, n_wrong], axis=1)
        else:
            counts = _small_counts(value, width, o)
        # alive and heard are both the group's size here: no MAV drops out and, with the
        # ideal radio fast needs, every MAV hears its whole group
        base = planned_n if dec.quorum == "planned" else n
        qualify = (
            rule.qualify_many(counts, base, _value_weights(value, width, o, weights_of[kind]))
            if weights_of
            else rule.qualify_many(counts, base)
        )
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
            n_new = row_counts(stay)
            # the group parts into one group per value its MAVs end on
            parts = row_counts(_small_counts(np.maximum(final, 0), width, o) > 0)
        lost = n - n_new
        splits[:] += np.where(alive, parts - 1, 0)
        # one decision per deciding MAV; the MAVs that leave the plan decided wrong
        decisions[kind] += n
        wrong[kind] += np.where(alive, lost, 0)
        readings[kind] += n_read  # honest readings only, as the DES counts them
        readings_wrong[kind] += n_honest_wrong
        pairs = n * (n - 1)  # ideal radio: every reading reaches every other member
        sent[:] += pairs
        delivered[:] += pairs
        steps[:] += alive
        group_steps[kind] += alive
        if kind == "advice":
            seg_pairs[:] += n
        seg_wrong[:] += np.where(alive, lost, 0)
        # the vote window is hovered by every MAV of the group; the lost ones stop here
        np.add(e_on, hover_j, out=e_on, where=alive)
        np.add(t_on, window, out=t_on, where=alive)
        e_lost[:] += lost * e_on
        d_lost[:] += lost * d_on
        on[:] = stay
        n_on = n_new

    for i in range(k):
        decide("advice", i, u_adv[:, i, :], q_at[i], n_adv[:, i])
        flying = n_on > 0
        np.add(e_on, leg_j[:, i], out=e_on, where=flying)
        np.add(d_on, legs[:, i], out=d_on, where=flying)
        np.add(t_on, legs[:, i] / speed, out=t_on, where=flying)
        decide("recognition", i, u_rec[:, i, :], p_at[i], n_rec[:, i])
        # the DES counts leading segments that some group flew with every decision
        # correct; under abort the MAVs still on the plan are such a group
        seg_ok += n_on > 0
    n_final = n_on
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


def _radio_energy(scenario: Scenario, out: _PaperOutcome, k: int) -> tuple[FloatArray, float]:
    """The swarm's radio energy per replication and its closed form per MAV (J).

    The ideal radio fast needs delivers every message: each deciding MAV sends one and
    receives the ``n - 1`` of the others of its group (``messages_delivered``). Without
    ``energy.radio`` both are exactly 0, so the energy columns keep their values.
    """
    from mavsim.analysis import radio_energy_theory_j

    send_j, receive_j = radio_costs_j(scenario.energy.radio)
    sends = out.decisions["advice"] + out.decisions["recognition"]
    swarm_j = sends * send_j + out.messages_delivered * receive_j
    return swarm_j.astype(float), radio_energy_theory_j(scenario, k)


#: Replications per kernel call. The kernel's arrays (the 2 k (m + 1) uniforms of each
#: replication and the MAVs' masks) then stay near 30 MB at the paper's m = 11, k = 10
#: however many replications a run asks for; 8,192 to 65,536 run equally fast per
#: replication on the benchmark machine, one call of 160,000 7 % slower.
BATCH_REPLICATIONS = 16384


def _run_paper(ctx: _RunContext, scenario: Scenario, reps: Sequence[int]) -> RecordColumns:
    reps = [int(r) for r in reps]
    # a replication's draws come from its own streams: the batches do not change them
    return RecordColumns.concat(
        [
            _run_paper_batch(ctx, scenario, reps[lo : lo + BATCH_REPLICATIONS])
            for lo in range(0, len(reps), BATCH_REPLICATIONS)
        ]
    )


def _run_paper_batch(ctx: _RunContext, scenario: Scenario, reps: list[int]) -> RecordColumns:
    seed = int(scenario.run.seed)
    plans, tables = _paper_plans(ctx, scenario, reps, _BulkStreams(plan_seed_of(scenario), reps))
    # plans of one batch may differ in length only with per-replication landmark sets
    by_len: dict[int, list[int]] = {}
    if tables is not None:  # sampled k-hop plans: one length
        by_len[int(tables[0].shape[1])] = list(range(len(plans)))
    else:
        for i, pl in enumerate(plans):
            by_len.setdefault(len(pl.leg_m), []).append(i)
    m = int(scenario.swarm.size)
    half_m = (m + 1) // 2
    parts: list[RecordColumns] = []
    for k, idx in by_len.items():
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
        radio_j, radio_theory = _radio_energy(scenario, out, k)
        cols: dict[str, Any] = {
            "replication": sub,
            "seed": seed,
            "swarm_size": m,
            "segments": k,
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
            "energy_j_per_mav": (out.energy_j_swarm + radio_j) / m,
            "energy_j_per_mav_theory": out.energy_theory_j + radio_theory,
            "energy_j_swarm": out.energy_j_swarm + radio_j,
            "energy_radio_j_per_mav": radio_j / m,
            "energy_radio_j_per_mav_theory": radio_theory,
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
        parts.append(_records(cols, n))
    if len(parts) == 1:  # one plan length: the rows are already in the order asked for
        return parts[0]
    # row j of the concatenation is replication position order[j]: invert that
    order = np.concatenate([np.asarray(idx, dtype=np.intp) for idx in by_len.values()])
    return RecordColumns.concat(parts).take(np.argsort(order, kind="stable"))
