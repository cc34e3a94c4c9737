"""The ``mavsim-java`` model on SimPy: the original program's synchronous rounds (model.md 3.4).

The whole swarm sits on one street-graph vertex and moves one edge per round; it never
splits. A round coordinator process drives the rounds; each MAV is a process that votes
when the swarm is at a landmark:

- off landmarks the swarm takes the exact shortest-path next hop toward the current target
  landmark (no error, no vote);
- at a landmark of degree ``d`` each MAV reads the advice: the correct next hop with
  probability ``1 - q``, else a uniformly random other neighbour (``advice`` stream); it
  follows the advice with probability ``1 - p``, else a uniformly random neighbour other
  than the advised one (``recognition`` stream); at degree 1 it always takes the only hop;
- the swarm moves to the plurality of the votes; ties per ``decision.tie_break``:
  ``random`` a fair draw among the tied vertices (``ties`` stream, the preset),
  ``optimistic`` the correct hop if tied, ``lowest_id`` the smallest vertex id,
  ``legacy_hash`` the original's Java HashMap order: smallest ``line mod 16`` (the
  vertex's 0-based line in ``vertices.txt``), then the first voter (legacy maps only);
- after any move the correct next hop is recomputed from the new vertex toward the same
  target; on reaching it the next landmark of the tour becomes the target.

The mission is a tour of the landmarks in seeded random order (``mission`` stream); grids
draw their landmarks per replication (``landmarks`` stream). The designated next hop is
the predecessor in scipy's Dijkstra tree from the target (:mod:`mavsim.sim.prepare`);
with fair vote ties the round accuracy does not depend on which shortest path it is.

A round along an edge of length ``d`` takes ``d / s`` seconds and costs every MAV the power
model's flight energy (``legacy_quadratic``: ``d (0.95 s^2 - 20.4 s + 130)``); there are
no vote windows and no hover energy, as in the original.

Records: ``rounds``, ``rounds_correct`` (moves equal to the designated next hop; rounds
off landmarks count as correct) and ``round_accuracy``. The votes at landmarks are counted
as advice decisions (``advice_decisions``, ``advice_wrong``: landmark rounds whose move is
not the designated hop) and their individual votes as advice readings; recognition counts
are 0. ``segments`` is the number of tour legs and ``segments_correct`` the number of
leading legs flown without a wrong move. Success: the tour is completed by all, any, or a
majority of the MAVs (MAVs drop out by ``faults.failure_rate_per_s``; a battery limit
ends the tour for all, since every MAV spends the same energy). Messages: every voter
broadcasts its vote to the others at each landmark round, over a perfect radio.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

import simpy

from mavsim.errors import EngineError
from mavsim.models.java.checks import check_java_scenario
from mavsim.models.java.theory import plurality_theory
from mavsim.records import DecisionRecord, ReplicationRecord, encode_votes
from mavsim.sim.des import Uniforms, run_until_empty
from mavsim.sim.rules import require
from mavsim.sim.streams import streams_for
from mavsim.sim.voting import majority_threshold

if TYPE_CHECKING:
    from mavsim.scenario import Scenario
    from mavsim.sim.observe import Observer
    from mavsim.sim.prepare import Prepared

__all__ = ["JavaReplication", "run_replication"]


class JavaReplication:
    """One replication of the ``mavsim-java`` model (plain attributes, lean loops)."""

    def __init__(
        self,
        prepared: Prepared,
        scenario: Scenario,
        replication: int,
        *,
        trace: bool = False,
        observer: Observer | None = None,
    ) -> None:
        check_java_scenario(scenario)
        s = scenario
        self.prepared = prepared
        self.scenario = s
        self.replication = replication
        streams = streams_for(s, replication)
        plan = prepared.plan(replication, s)  # the one owner of what replication r flies
        lgraph = plan.lgraph
        self.mission = plan.mission
        st = prepared.streets
        self.streets = st
        self.neighbours = st.neighbours
        self.lengths = st.lengths_m
        self.ids = st.ids
        is_lm = [False] * len(st.ids)
        for lm in lgraph.landmarks:
            is_lm[st.index[lm]] = True
        self.is_landmark = is_lm
        self.waypoints = [st.index[w] for w in self.mission.waypoints]
        self.m = int(s.swarm.size)
        self.p = float(s.errors.recognition)
        self.q = float(s.errors.advice)
        self.speed_mps = float(s.swarm.speed_mps)
        self.energy_per_m = float(prepared.power.flight_energy_j(1.0, self.speed_mps))
        self.battery_j = math.inf if s.swarm.battery_j is None else float(s.swarm.battery_j)
        self.tie_break = s.decision.tie_break
        _, self.tie_policy = require("plurality", self.tie_break, vectorised=False)
        self.line_mod16: list[int] | None = None
        if self.tie_policy.needs_legacy_terrain:
            g = prepared.terrain.graph
            try:
                self.line_mod16 = [int(g.nodes[n]["line"]) % 16 for n in st.ids]
            except KeyError:
                raise EngineError(
                    "decision.tie_break legacy_hash needs a legacy map (vertices.txt line "
                    "numbers); use tie_break: random on other terrains"
                ) from None
        self.rng_advice = streams.get("advice")
        self.rng_follow = streams.get("recognition")
        self.u_ties = Uniforms(streams.get("ties"))
        rate = float(s.faults.failure_rate_per_s)
        if rate > 0:
            self.fail_at = streams.get("faults").exponential(1.0 / rate, size=self.m).tolist()
        else:
            self.fail_at = [math.inf] * self.m
        self.faults = rate > 0
        self.failed = [False] * self.m
        self.trace: list[DecisionRecord] | None = [] if trace else None
        self.observer = observer
        self.env = simpy.Environment()
        # round state shared with the MAV processes
        self.go: Any = self.env.event()
        self.done: Any = None
        self.nbrs: list[int] = []
        self.hop = -1
        self.hop_pos = 0
        self.draw_advice: list[float] = []
        self.draw_follow: list[float] = []
        self.counts: dict[int, int] = {}
        self.pending = 0
        # results
        self.rounds = 0
        self.rounds_correct = 0
        self.decisions = 0
        self.decisions_wrong = 0
        self.theory_miss = 0.0  # expected wrong landmark rounds (round_accuracy_theory)
        self.readings = 0
        self.readings_wrong = 0
        self.messages = 0
        self.distance_m = 0.0
        self.energy_j = 0.0
        self.legs_done = 0
        self.clean_legs = 0
        self.battery_out = False
        self.max_rounds = 1000 * len(st.ids) + 100 * len(self.waypoints)

    # -- processes ----------------------------------------------------------------------
    def mav(self, i: int) -> Generator[Any, Any, None]:
        """MAV `i`: at every landmark round, read the advice, follow it or not, vote.

        Its two uniforms of the round (advice, following) are drawn by the coordinator in
        one block per stream; when a uniform ``u`` falls below the error probability,
        ``u / prob`` is again uniform and independent of the event, and picks which
        other neighbour (a standard way to spend one draw on both choices).
        """
        env = self.env
        p, q = self.p, self.q
        fail_at = self.fail_at[i]
        faults = self.faults
        while True:
            yield self.go
            if faults and fail_at <= env.now:
                self.failed[i] = True
                return
            nbrs = self.nbrs
            vote = self.hop
            pos = self.hop_pos
            last = len(nbrs) - 2  # largest index among the d - 1 "other" neighbours
            u = self.draw_advice[i]
            if u < q:  # a wrong advice: any other neighbour
                k = min(int(u / q * (last + 1)), last)
                pos = k + 1 if k >= pos else k
                vote = nbrs[pos]
            u = self.draw_follow[i]
            if u < p:  # does not follow it: any neighbour but the advised one
                k = min(int(u / p * (last + 1)), last)
                vote = nbrs[k + 1 if k >= pos else k]
            counts = self.counts
            counts[vote] = counts.get(vote, 0) + 1
            self.pending -= 1
            if self.pending == 0:
                self.done.succeed()

    def _alive(self, now: float) -> int:
        return sum(1 for t in self.fail_at if t > now)

    def _plurality(self, counts: dict[int, int], hop: int) -> int:
        top = max(counts.values())
        tied = [v for v, c in counts.items() if c == top]
        if len(tied) == 1:
            return tied[0]
        # node indices follow the sorted ids, so index order is id order; dict order is
        # first-voter order (legacy_hash keeps the first of equal ranks)
        lines = self.line_mod16
        return self.tie_policy.settle(
            tied,
            own=None,
            correct=hop,
            coin=self.u_ties,
            rank=None if lines is None else lines.__getitem__,
        )

    def coordinator(self) -> Generator[Any, Any, None]:
        """Drive the synchronous rounds along the tour."""
        env = self.env
        neighbours, lengths, is_lm = self.neighbours, self.lengths, self.is_landmark
        wps = self.waypoints
        speed = self.speed_mps
        e_per_m = self.energy_per_m
        trace = self.trace
        observer = self.observer
        m = self.m
        v = wps[0]
        rounds = correct = 0
        clean = True
        for leg in range(len(wps) - 1):
            target = wps[leg + 1]
            table = self.prepared.hop_array(target)
            while v != target:
                hop = table[v]
                if hop < 0:
                    raise EngineError(
                        f"no street path from {self.ids[v]!r} to landmark {self.ids[target]!r}"
                    )
                if rounds >= self.max_rounds:
                    self._finish(rounds, correct, completed=False)
                    return
                nbrs = neighbours[v]
                if is_lm[v]:
                    alive = self._alive(env.now) if self.faults else m
                    if alive == 0:
                        self._finish(rounds, correct, completed=False)
                        return
                    if len(nbrs) == 1:
                        counts = {hop: alive}
                        move = hop
                    else:
                        self.nbrs, self.hop, self.hop_pos = nbrs, hop, nbrs.index(hop)
                        # every MAV's uniforms of this round, one block per stream (the
                        # voters are the first `alive` MAVs still flying, in id order)
                        self.draw_advice = self.rng_advice.random(m).tolist()
                        self.draw_follow = self.rng_follow.random(m).tolist()
                        self.counts = counts = {}
                        self.pending = alive
                        self.done = env.event()
                        go, self.go = self.go, env.event()
                        go.succeed()
                        yield self.done
                        move = self._plurality(counts, hop)
                    self.decisions += 1
                    self.theory_miss += 1.0 - plurality_theory(
                        alive, len(nbrs), self.p, self.q, self.tie_break
                    )
                    self.readings += alive
                    self.readings_wrong += alive - counts.get(hop, 0)
                    self.messages += alive * (alive - 1)
                    if move != hop:
                        self.decisions_wrong += 1
                    if trace is not None or observer is not None:
                        self._report_vote(v, leg, counts, move, hop, alive)
                else:
                    move = hop
                rounds += 1
                if move == hop:
                    correct += 1
                else:
                    clean = False
                d = lengths[v][nbrs.index(move)]
                e = d * e_per_m
                if observer is not None:
                    now = env.now
                    observer.on_move(0, now, now + d / speed, self.ids[v], self.ids[move], d)
                if self.energy_j + e > self.battery_j:
                    # every MAV runs dry on this edge at the same moment
                    frac = max(self.battery_j - self.energy_j, 0.0) / e
                    self.energy_j = self.battery_j
                    self.distance_m += frac * d
                    self.battery_out = True
                    yield env.timeout(frac * d / speed)
                    self._finish(rounds, correct, completed=False)
                    return
                self.energy_j += e
                self.distance_m += d
                yield env.timeout(d / speed)
                v = move
            self.legs_done += 1
            if clean:
                self.clean_legs += 1
        self._finish(rounds, correct, completed=True)

    def _report_vote(
        self, v: int, leg: int, counts: dict[int, int], move: int, hop: int, alive: int
    ) -> None:
        """The round's vote at landmark `v` as a decision, to the trace and the observer."""
        decision = DecisionRecord(
            replication=self.replication,
            time_s=float(self.env.now),
            group=0,
            landmark=self.ids[v],
            kind="move",
            segment=leg,
            votes=encode_votes({self.ids[k]: c for k, c in counts.items()}),
            chosen=self.ids[move],
            correct_value=self.ids[hop],
            correct=move == hop,
            group_size=alive,
        )
        if self.trace is not None:
            self.trace.append(decision)
        if self.observer is not None:
            self.observer.on_vote(decision)

    def _finish(self, rounds: int, correct: int, *, completed: bool) -> None:
        self.rounds, self.rounds_correct = rounds, correct
        self.completed = completed
        now = self.env.now
        for i, t in enumerate(self.fail_at):
            if t <= now:
                self.failed[i] = True

    # -- run ----------------------------------------------------------------------------
    def run(self) -> ReplicationRecord:
        """Simulate the tour and return the replication record."""
        env = self.env
        self.completed = False
        for i in range(self.m):
            env.process(self.mav(i))
        env.process(self.coordinator())
        events = run_until_empty(env)
        m = self.m
        failed = sum(self.failed)
        lost = m if self.battery_out else failed
        if not self.completed:
            lost = m
        reached = m - lost
        rounds = self.rounds
        return ReplicationRecord(
            replication=self.replication,
            seed=int(self.scenario.run.seed),
            swarm_size=m,
            segments=int(self.mission.segments),
            segments_correct=int(self.clean_legs),
            success_all=reached == m,
            success_any=reached > 0,
            success_majority=reached >= majority_threshold(m),
            recognition_decisions=0,
            recognition_wrong=0,
            advice_decisions=self.decisions,
            advice_wrong=self.decisions_wrong,
            group_decisions=self.decisions,
            advice_group_decisions=self.decisions,
            recognition_group_decisions=0,
            segment_pairs=0,
            segment_pairs_wrong=0,
            segment_groups=0,
            recognition_readings=0,
            recognition_readings_wrong=0,
            advice_readings=self.readings,
            advice_readings_wrong=self.readings_wrong,
            rounds=rounds,
            rounds_correct=self.rounds_correct,
            round_accuracy=self.rounds_correct / rounds if rounds else math.nan,
            round_accuracy_theory=1.0 - self.theory_miss / rounds if rounds else math.nan,
            # the original's d (0.95 s^2 - 20.4 s + 130) is W·m, not joules
            energy_j_per_mav=math.nan,
            energy_j_per_mav_theory=math.nan,
            energy_j_swarm=math.nan,
            energy_radio_j_per_mav=math.nan,  # refused by the scenario checks
            energy_radio_j_per_mav_theory=math.nan,
            energy_wm_per_mav=self.energy_j,
            distance_m=self.distance_m,
            flight_time_s=float(env.now),
            messages_sent=self.messages,
            messages_delivered=self.messages,
            messages_lost=0,
            splits=0,
            mavs_lost=lost,
            mavs_failed=failed,
            mavs_battery_out=m if self.battery_out else 0,
            mavs_lost_wrong=0,
            mavs_lost_retries=0,
            mavs_lost_legs=lost - failed if not self.completed and not self.battery_out else 0,
            mavs_lost_separated=0,
            events=events,
            engine="des",
        )


def run_replication(
    prepared: Prepared, scenario: Scenario, replication: int, *, trace: bool = False
) -> tuple[ReplicationRecord, list[DecisionRecord]]:
    """Simulate replication `replication` of the ``mavsim-java`` model.

    Parameters
    ----------
    prepared : Prepared
        Terrain (street graph, next-hop tables), landmarks, power model.
    scenario : Scenario
        A ``mavsim-java`` scenario.
    replication : int
        Replication index.
    trace : bool
        Also return one ``"move"`` decision record per landmark round.

    Returns
    -------
    (ReplicationRecord, list of DecisionRecord)
    """
    rep = JavaReplication(prepared, scenario, replication, trace=trace)
    record = rep.run()
    return record, rep.trace or []
