"""One replication of the ``paper`` model on SimPy (docs/model.md 3.3).

(Over 800 lines on purpose: the group's decision step and the replication's state are one
SimPy model; its messages, readings, recovery, correlation and unequal MAVs already live
in modules of their own.)

The swarm starts at the plan's first landmark v0 as one group. The plan is flown one
landmark-graph hop per segment: a tour's consecutive stops are joined by shortest landmark
paths, and the record's ``segments`` counts those hops. Every decision point of a
group runs the same steps, each MAV in its own process
(:func:`mavsim.models.paper.mav.mav_process`):

1. reading: advice at a landmark (which candidate leads on toward the next waypoint), or
   recognition on arrival (which landmark this is);
2. exchange: every member broadcasts its reading; the radio decides delivery per
   (sender, receiver) from the positions at send time; the members hover (hover power)
   for ``radio.vote_window_s``; a message counts if it arrives within the window;
3. vote (:func:`mavsim.sim.voting.decide`): majority with ``ceil(n/2)``, ``n`` the
   planned swarm size (``decision.quorum: planned``), the group's MAVs alive (``alive``)
   or the votes the MAV holds (``heard``), or plurality; ties per ``decision.tie_break``
   with a coin shared by the group;
4. consequence: members that adopted different values split into groups (``splits``);
   each group flies its leg in formation (time d/s, energy ``P(s) d / s``) or, after a
   recognition, carries on at the landmark.

Readings. Advice at physical landmark ``x`` toward the next waypoint ``w``: the correct
value ``c`` is ``w`` when adjacent, else the next landmark on a shortest landmark path to
``w``; a wrong reading is ``binary``: the one wrong candidate of the decision point
``(x, c)``, drawn once per replication from the other candidates; ``neighbours``: a
uniformly random other candidate per MAV. ``advice_scope: shared`` draws the sign of
``(x, c)`` once per replication (wrong with probability q) and every MAV reads it. If ``x``
has no other candidate a wrong advice is impossible and the reading is correct.
Recognition at ``x``: correct (``x``) with probability ``1 - p``, else a confusable
landmark, a neighbour of ``x``: ``binary`` one fixed per landmark, ``neighbours`` a random
one per MAV.

Consequences (``decision.on_error``), for a group that believes it is at waypoint
``plan[i]`` and flew toward ``e = plan[i+1]``, deciding it is at ``r``:

``abort``
    a group that adopts a wrong value (advice or recognition) is lost at once (it flies
    no further and spends nothing more); the MAVs on the correct value carry on.
``backtrack``, ``reroute``
    :mod:`mavsim.models.paper.recovery` (docs/model.md 3.8): backtrack flies back along a
    stack of confirmed landmarks, recognising each again; reroute replans toward the
    current stop and flies the rest of the plan in order.

A group that believes it reached the target stops; its MAVs succeed iff it truly is
there (on a tour, having flown to every stop in order). A group is also lost after
``20 (k + L)`` legs (k segments, L landmarks; a round that recognises in place, where a
false belief planned the group, counts as one), a bound that only a pathological error
rate reaches. With ``decision.merge`` a group joins an open exchange on the same
question at its landmark. The MAVs hover and fly in ``swarm.formation``
(:mod:`mavsim.physics.formation`).

Counting (docs/architecture.md "Record fields"): ``*_decisions``/``*_wrong`` count every
deciding MAV's decision (wrong when it ends on a wrong value); ``group_decisions`` one
swarm decision per deciding group per decision point (its trace row's ``correct`` is true
iff at least ``ceil(n/2)`` of its ``n`` MAVs end on the correct value);
``segments_correct`` is the number of leading plan segments that some group flew with
every decision correct; messages are counted per (sender, receiver).

Faults: each MAV fails at an exponential time (``faults`` stream); a MAV whose energy
reaches ``swarm.battery_j`` is lost at that moment (battery out). Both drop out of their
group before its next vote; blackouts are handled by the radio.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

import simpy

from mavsim.errors import EngineError
from mavsim.models.paper import exchange, recovery
from mavsim.models.paper.mav import FATE_ACTIVE, FATE_DONE, FATE_LOST, Mav, mav_process
from mavsim.models.paper.readings import Readings, own_error_probs
from mavsim.models.paper.recovery import ADVICE, RECHECK, RECOGNITION
from mavsim.models.paper.theory import ScenarioTheory
from mavsim.physics.formation import formation_offsets
from mavsim.physics.radio import make_radio
from mavsim.physics.radio_energy import radio_costs_j
from mavsim.records import DecisionRecord, ReplicationRecord, encode_votes
from mavsim.sim.des import Uniforms, run_until_empty
from mavsim.sim.rules import (
    NO_WEIGHT,
    Weight,
    add_weight,
    engine_problems,
    get_rule,
    model_problems,
    vote_weight,
)
from mavsim.sim.streams import streams_for
from mavsim.sim.voting import decide, group_correct, majority_threshold

if TYPE_CHECKING:
    from mavsim.mission import Mission
    from mavsim.scenario import Scenario
    from mavsim.sim.observe import Observer
    from mavsim.sim.prepare import Prepared
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = ["Group", "Replication", "run_replication"]

_KIND = ("advice", "recognition", "recognition")


class Group:
    """MAVs that fly together and take their decisions together.

    A new :class:`Group` object is made after every decision (a split makes several),
    carrying the navigation state on.
    """

    __slots__ = (
        "choices",
        "clean",
        "coin",
        "correct",
        "decide_at_s",
        "deciders",
        "err_prob",
        "id",
        "ideal",
        "idx",
        "leg_end",
        "legs",
        "members",
        "open",
        "pending",
        "phase",
        "plan",
        "readers",
        "rep",
        "replanned",
        "resolved",
        "retries",
        "stack",
        "stops",
        "tally",
        "vote_cache",
        "weights",
        "window_end",
        "x",
    )

    def __init__(self, rep: Replication, group_id: int, members: list[Mav], x: str) -> None:
        self.rep = rep
        self.id = group_id
        self.members = members
        self.x = x  # the landmark where the group physically is (or flies to)
        self.plan: tuple[str, ...] = rep.plan
        self.idx = 0  # the group believes it is at plan[idx]
        self.phase = ADVICE
        # backtrack: (believed plan index, landmark truly there) of each confirmation
        self.stack: tuple[tuple[int, str], ...] = ((0, x),)
        self.stops: tuple[int, ...] = rep.stops  # plan indices of the stops (reroute)
        self.retries = 0
        self.legs = 0
        self.clean = True  # every decision of this lineage was correct
        self.replanned = False
        self.open = False
        self.leg_end: Any = None

    def inherit(self, parent: Group) -> None:
        """Carry the navigation state of `parent` over."""
        self.plan = parent.plan
        self.idx = parent.idx
        self.phase = parent.phase
        self.stack = parent.stack
        self.stops = parent.stops
        self.retries = parent.retries
        self.legs = parent.legs
        self.clean = parent.clean
        self.replanned = parent.replanned

    # -- one decision -----------------------------------------------------------------
    def open_step(self) -> None:
        """Start a decision: positions, correct value, vote window, who will decide."""
        rep = self.rep
        env = rep.env
        now = env.now
        self.open = True
        x = self.x
        if self.phase == ADVICE:
            w = self.plan[self.idx + 1]
            if w == x:
                # a false belief put the group where it wanted to go: it only recognises
                self.phase = RECOGNITION
        if self.phase == ADVICE:
            self.correct = rep.advice_target(x, self.plan[self.idx + 1])
        else:
            self.correct = x
        if rep.merge and recovery.join_open_exchange(rep, self) is not None:
            return  # its MAVs joined another group's exchange on the same question
        members = self.members
        rep.place(members, x)
        for mav in members:
            mav.leg = None
            mav.clear_inbox()
        self.readers: list[Mav] = []
        self.coin = rep.u_ties()
        self.err_prob = rep.error_prob(self.phase)
        window = rep.window_s
        self.decide_at_s = now + window
        self.window_end = env.timeout(window)
        self.resolved = env.event()
        self.tally: dict[str, int] = {}
        self.weights: dict[str, Weight] = {}  # decision.rule weighted: per value
        self.choices: list[tuple[Mav, str]] = []
        self.vote_cache: dict[str, str] = {}
        radio = rep.radio
        self.ideal = rep.ideal_radio and not radio.in_blackout(now)
        deciders = 0
        for mav in members:
            rep.hover(mav, now, window)
            if mav.drop_at_s > self.decide_at_s:
                deciders += 1
        self.deciders = deciders
        self.pending = deciders

    def read(self, mav: Mav) -> None:
        """`mav` reads (advice or recognition) and broadcasts its reading."""
        rep = self.rep
        x = self.x
        correct = self.correct
        if mav.byzantine:  # a lie, not a reading: the reading counters are the honest ones
            reading = rep.lie(x, correct, self.phase)
        else:
            # unequal MAVs: each reads with its own probability (none: the decision's)
            prob = self.err_prob if rep.mav_probs is None else rep.own_prob(mav.id, self.phase)
            if self.phase == ADVICE:
                reading = rep.read_advice(x, correct, prob)
                rep.advice_readings += 1
                if reading != correct:
                    rep.advice_readings_wrong += 1
            else:
                reading = rep.read_recognition(x, prob)
                rep.recognition_readings += 1
                if reading != correct:
                    rep.recognition_readings_wrong += 1
        mav.reading = reading
        self.readers.append(mav)
        self.tally[reading] = self.tally.get(reading, 0) + 1
        if rep.weighted:
            mav.weight = vote_weight(rep.own_prob(mav.id, self.phase))
            self.weights[reading] = add_weight(self.weights.get(reading, NO_WEIGHT), mav.weight)
        exchange.send_reading(rep, self, mav)

    def vote(self, mav: Mav) -> bool:
        """`mav` votes; returns True if it must wait for the others, False if it closed."""
        rep = self.rep
        own = mav.reading
        quorum = rep.quorum
        if quorum == "planned":
            n = rep.planned_size
        elif quorum == "alive":
            n = self.deciders
        else:  # heard: the votes this MAV holds, its own included
            n = sum(self.tally.values()) if self.ideal else sum(mav.inbox.values()) + 1
        if self.ideal:
            choice = self.vote_cache.get(own)
            if choice is None:
                choice = decide(
                    self.tally,
                    own,
                    n,
                    rule=rep.rule,
                    tie_break=rep.tie_break,
                    correct=self.correct,
                    coin=self.coin,
                    weights=self.weights,
                )
                self.vote_cache[own] = choice
        else:
            counts = mav.inbox
            counts[own] = counts.get(own, 0) + 1
            held = mav.inbox_w
            held[own] = add_weight(held.get(own, NO_WEIGHT), mav.weight)
            choice = decide(
                counts,
                own,
                n,
                rule=rep.rule,
                tie_break=rep.tie_break,
                correct=self.correct,
                coin=self.coin,
                weights=held,
            )
        self.choices.append((mav, choice))
        self.pending -= 1
        if self.pending > 0:
            return True
        self.resolve()
        return False

    def resolve(self) -> None:
        """Everyone voted: count the decision, split, and send each part on its way."""
        rep = self.rep
        now = rep.env.now
        correct = self.correct
        values = [c for _, c in self.choices]
        ok = group_correct(values, correct)
        n_wrong = sum(1 for v in values if v != correct)
        phase = self.phase
        rep.group_decisions += 1
        if phase == ADVICE:
            rep.advice_decisions += len(values)
            rep.advice_wrong += n_wrong
            rep.advice_group_decisions += 1
        else:
            rep.recognition_decisions += len(values)
            rep.recognition_wrong += n_wrong
            rep.recognition_group_decisions += 1
        if phase != RECHECK:  # a recognition on the way back starts no segment
            rep.count_segment_pairs(self.choices, correct, phase == ADVICE)
        parts: dict[str, list[Mav]] = {}
        for mav, value in self.choices:
            parts.setdefault(value, []).append(mav)
        observer = rep.observer
        if rep.trace is not None or observer is not None:
            votes: dict[str, int] = {}
            for mav, _ in self.choices:
                votes[mav.reading] = votes.get(mav.reading, 0) + 1
            chosen = max(sorted(parts), key=lambda v: len(parts[v]))
            decision = DecisionRecord(
                replication=rep.replication,
                time_s=float(now),
                group=self.id,
                landmark=self.x,
                kind=_KIND[phase],
                segment=self.idx,
                votes=encode_votes(votes),
                chosen=chosen,
                correct_value=correct,
                correct=ok,
                group_size=len(values),
            )
            if rep.trace is not None:
                rep.trace.append(decision)
            if observer is not None:
                observer.on_vote(decision)
        split = len(parts) > 1
        if split:
            rep.splits += len(parts) - 1
        for value in sorted(parts):
            mavs = sorted(parts[value], key=lambda m: m.id)
            sub = Group(rep, rep.new_group_id() if split else self.id, mavs, self.x)
            if split and observer is not None:
                observer.on_split(float(now), self.id, sub.id, self.x)
            sub.inherit(self)
            for mav in mavs:
                mav.group = sub
            if phase == ADVICE:
                self._after_advice(sub, value)
            elif phase == RECOGNITION:
                self._after_recognition(sub, value)
            else:
                sub.clean = self.clean and value == self.correct
                recovery.after_recheck(rep, sub, value)
        self.resolved.succeed()

    def _after_advice(self, sub: Group, value: str) -> None:
        rep = self.rep
        right = value == self.correct
        if not right and rep.on_error == "abort":
            rep.lose_group(sub, "wrong")
            return
        sub.clean = self.clean and right
        sub.phase = RECOGNITION
        rep.fly(sub, value)

    def _after_recognition(self, sub: Group, r: str) -> None:
        rep = self.rep
        x = self.x
        right = r == x
        plan = sub.plan
        expected = plan[sub.idx + 1]
        mode = rep.on_error
        if not right and mode == "abort":
            rep.lose_group(sub, "wrong")
            return
        sub.clean = self.clean and right
        sub.phase = ADVICE
        if mode == "backtrack":
            if not recovery.backtrack_after_recognition(rep, sub, x, r):
                return
        elif r == expected:
            sub.idx += 1
        else:
            recovery.reroute(rep, sub, r)
        if r == expected and sub.clean and not sub.replanned:
            rep.segments_correct = max(rep.segments_correct, sub.idx)
        if sub.idx == len(sub.plan) - 1:
            rep.finish_group(sub)
        elif sub.plan[sub.idx + 1] == x:
            # A false belief plans the group to where it already is: its next round
            # recognises in place (open_step) and flies no leg. It counts as a leg, or an
            # error rate near 1 would recognise wrongly in place for ever under reroute.
            sub.legs += 1
            if sub.legs > rep.max_legs:
                rep.lose_group(sub, "legs")


class Replication(Readings):
    """The state of one replication of the ``paper`` model (plain attributes)."""

    def __init__(
        self,
        prepared: Prepared,
        scenario: Scenario,
        replication: int,
        *,
        trace: bool = False,
        observer: Observer | None = None,
    ) -> None:
        s = scenario
        self.replication = replication
        self.scenario = s
        self.prepared = prepared
        self.streams = streams = streams_for(s, replication)
        plan = prepared.plan(replication, s)  # the one owner of what replication r flies
        self.lgraph: LandmarkGraph = plan.lgraph
        self.mission: Mission = plan.mission
        self.target = self.mission.waypoints[-1]
        # The plan the swarm flies, one landmark-graph hop per segment. Path and explicit
        # missions are hops already; a tour's consecutive landmarks need not be adjacent,
        # so each leg of it becomes a shortest landmark path (lowest ids first).
        wp = self.mission.waypoints
        hops = [wp[0]]
        stops = []
        for w in wp[1:]:
            hops.extend(self.shortest_plan(hops[-1], w)[1:])
            stops.append(len(hops) - 1)
        self.plan: tuple[str, ...] = tuple(hops)
        # what reroute returns to: a tour's every waypoint, a path's target alone
        self.stops = tuple(stops) if self.mission.kind == "tour" else (len(hops) - 1,)
        self.stop_landmarks = tuple(self.plan[i] for i in self.stops)
        self.env = simpy.Environment()
        self.pos = prepared.positions
        self.power = prepared.power
        self.speed_mps = float(s.swarm.speed_mps)
        self.spacing_m = float(s.swarm.formation_spacing_m)
        self.formation = str(s.swarm.formation)
        # formation offsets by group size: a group hovers at every decision
        self._offsets: dict[int, list[list[float]]] = {}
        self.battery_j = math.inf if s.swarm.battery_j is None else float(s.swarm.battery_j)
        self.window_s = float(s.radio.vote_window_s)
        self.hover_w, self.energy_per_m = prepared.power_rates(self.speed_mps)
        self.hover_window_j = self.hover_w * self.window_s
        self.planned_size = int(s.swarm.size)
        self.quorum = str(s.decision.quorum)
        self.merge = bool(s.decision.merge)
        # merge: the open exchange of each question (landmark, phase, correct value)
        self.open_exchanges: dict[tuple[str, int, str], Group] = {}
        self.rule = s.decision.rule
        self.tie_break = s.decision.tie_break
        # refuse a rule or policy this engine cannot run before anything is flown
        problems = engine_problems(self.rule, self.tie_break, vectorised=False)
        problems += model_problems("paper", self.rule, self.tie_break)
        if problems:
            raise EngineError("; ".join(problems))
        self.on_error = s.decision.on_error
        self.max_retries = int(s.decision.max_retries)
        self.p = float(s.errors.recognition)
        self.q = float(s.errors.advice)
        self.weighted = get_rule(self.rule).weighted
        # unequal MAVs: (advice, recognition) probability of each MAV, from their own stream
        self.mav_probs = own_error_probs(s.errors, self.planned_size, streams)
        self.binary = s.errors.alternatives == "binary"
        self.shared_advice = s.errors.advice_scope == "shared"
        self.u_advice = Uniforms(streams.get("advice"))
        self.u_recog = Uniforms(streams.get("recognition"))
        self.u_ties = Uniforms(streams.get("ties"))
        # correlated errors: one common error probability per decision (rho = 0 draws none)
        self.rho = float(s.errors.correlation)
        self.u_corr = Uniforms(streams.get("correlation")) if self.rho > 0 else None
        radio_spec = s.radio
        self.radio = make_radio(radio_spec, streams.get("radio"), s.faults.blackouts)
        self.ideal_radio = (
            radio_spec.model == "ideal"
            and radio_spec.loss == 0
            and radio_spec.latency_s <= radio_spec.vote_window_s
        )
        self.latency_ok = radio_spec.latency_s <= radio_spec.vote_window_s
        self.trace: list[DecisionRecord] | None = [] if trace else None
        self.observer = observer
        # per-replication signs and confusions (drawn once per decision point)
        self._wrong_advice: dict[tuple[str, str], str] = {}
        self._signs: dict[tuple[str, str], str] = {}
        self._confusion: dict[str, str] = {}
        self.max_legs = 20 * (len(self.plan) - 1 + len(self.lgraph.landmarks))
        self._gid = 0
        # counters
        self.advice_decisions = self.advice_wrong = self.group_decisions = 0
        self.recognition_decisions = self.recognition_wrong = 0
        self.advice_readings = self.advice_readings_wrong = 0
        self.recognition_readings = self.recognition_readings_wrong = 0
        self.messages_sent = self.messages_delivered = self.messages_lost = 0
        # radio energy: one send per broadcast, one reception per delivered copy
        self.send_j, self.receive_j = radio_costs_j(s.energy.radio)
        self.splits = self.merges = 0
        self.segments_correct = 0
        self.advice_group_decisions = self.recognition_group_decisions = 0
        self.segment_pairs = self.segment_pairs_wrong = self.segment_groups = 0
        rate = float(s.faults.failure_rate_per_s)
        m = self.planned_size
        if rate > 0:
            fails = streams.get("faults").exponential(1.0 / rate, size=m).tolist()
        else:
            fails = [math.inf] * m
        root = Group(self, 0, [], self.mission.waypoints[0])
        self.mavs = [Mav(i, root, float(fails[i])) for i in range(m)]
        self.byzantine_random = s.byzantine.strategy == "random"
        n_byz = int(s.swarm.byzantine)
        self.u_byz: Uniforms | None = None
        if n_byz > 0:  # who lies: drawn from its own stream, so nothing else moves
            byz_rng = streams.get("byzantine")
            for i in byz_rng.choice(m, size=n_byz, replace=False).tolist():
                self.mavs[i].byzantine = True
            self.u_byz = Uniforms(byz_rng)
        root.members = list(self.mavs)

    # -- helpers used by groups ---------------------------------------------------------
    def new_group_id(self) -> int:
        """A fresh group id."""
        self._gid += 1
        return self._gid

    def advice_target(self, x: str, w: str) -> str:
        """The correct advice at `x` toward waypoint `w`: `w` if adjacent, else a next hop."""
        if self.lgraph.graph.has_edge(x, w):
            return w
        return self.prepared.landmark_next_hop(self.lgraph, x, w)

    def shortest_plan(self, source: str, target: str) -> tuple[str, ...]:
        """A shortest landmark path from `source` to `target` (next hops, lowest id first)."""
        plan = [source]
        while plan[-1] != target:
            plan.append(self.prepared.landmark_next_hop(self.lgraph, plan[-1], target))
        return tuple(plan)

    def hover(self, mav: Mav, now: float, duration_s: float) -> None:
        """Charge hover energy for a window; set the MAV's drop time if it ends in it."""
        self._spend(mav, now, duration_s, self.hover_w * duration_s, 0.0)
        if self.observer is not None:
            self.observer.on_hover(mav.id, mav.group.id, now, duration_s, mav.x, mav.y)

    def _spend(
        self, mav: Mav, now: float, duration_s: float, energy_j: float, distance_m: float
    ) -> None:
        end = now + duration_s
        drop = mav.fail_at_s
        room = self.battery_j - mav.energy_j - mav.radio_j
        if energy_j > room:
            frac = max(room, 0.0) / energy_j
            drop = min(drop, now + frac * duration_s)
        if drop <= end and duration_s >= 0:
            frac = 0.0 if duration_s == 0 else (drop - now) / duration_s
            mav.energy_j += frac * energy_j
            mav.distance_m += frac * distance_m
            mav.drop_at_s = drop
        else:
            mav.energy_j += energy_j
            mav.distance_m += distance_m
            mav.drop_at_s = math.inf

    def leg_m(self, a: str, b: str) -> float:
        """Length of a flight from landmark `a` to `b` (m)."""
        g = self.lgraph.graph
        if g.has_edge(a, b):
            return float(g.edges[a, b]["length_m"])
        if self.lgraph.flight == "streets":
            return self.lgraph.street_distance_m(a, b)
        (xa, ya), (xb, yb) = self.pos[a], self.pos[b]
        return math.hypot(xb - xa, yb - ya)

    def fly(self, sub: Group, dest: str) -> None:
        """Send group `sub` from its landmark to `dest` in formation."""
        env = self.env
        now = env.now
        sub.legs += 1
        if sub.legs > self.max_legs:
            self.lose_group(sub, "legs")
            return
        d = self.leg_m(sub.x, dest)
        duration = d / self.speed_mps
        energy = d * self.energy_per_m  # E = P(s) d / s is linear in d
        t1 = now + duration
        sub.leg_end = env.timeout(duration)
        flying = []
        ends = self.positions(len(sub.members), dest)
        observer = self.observer
        for mav, (x1, y1) in zip(sub.members, ends, strict=True):
            mav.leg = (now, t1, mav.x, mav.y, x1, y1)
            if observer is not None:
                observer.on_leg(mav.id, sub.id, now, t1, (mav.x, mav.y), (x1, y1))
            mav.x, mav.y = x1, y1
            self._spend(mav, now, duration, energy, d)
            if mav.drop_at_s >= t1:
                flying.append(mav)
        sub.members = flying
        sub.x = dest
        stops = self.stop_landmarks
        for mav in flying:
            if mav.stops_visited < len(stops) and stops[mav.stops_visited] == dest:
                mav.stops_visited += 1

    def positions(self, n: int, landmark: str) -> list[tuple[float, float]]:
        """Where the `n` MAVs of a group hover at `landmark`, rank by rank (m)."""
        cx, cy = self.pos[landmark]
        offsets = self._offsets.get(n)
        if offsets is None:
            offsets = formation_offsets(self.formation, n, self.spacing_m).tolist()
            self._offsets[n] = offsets
        return [(cx + dx, cy + dy) for dx, dy in offsets]

    def place(self, members: list[Mav], landmark: str) -> None:
        """Put `members` in formation at `landmark` (ascending rank = list order)."""
        for mav, (x, y) in zip(members, self.positions(len(members), landmark), strict=True):
            mav.x, mav.y = x, y

    def drop(self, mav: Mav) -> None:
        """`mav` failed or ran out of battery now."""
        self._report_end([mav], "failed")  # also after its end: only the first counts
        if mav.fate != FATE_ACTIVE:
            return
        mav.fate = FATE_LOST
        if mav.fail_at_s <= mav.drop_at_s:
            mav.failed = True
        else:
            mav.battery_out = True

    def _report_end(self, mavs: list[Mav], kind: str) -> None:
        observer = self.observer
        if observer is None:
            return
        now = float(self.env.now)
        for mav in mavs:
            x, y = mav.position(now)
            observer.on_end(mav.id, now, kind, x, y)

    def lose_group(self, sub: Group, reason: str) -> None:
        """The group is lost (aborted or gave up) for `reason`.

        A MAV alone after a split, out of radio range of every other MAV still flying or
        arrived, is lost as ``"separated"`` whatever its last decision: it had no one to
        vote with.
        """
        if len(sub.members) == 1 and self.splits and self._out_of_range(sub.members[0]):
            reason = "separated"
        self._report_end(sub.members, "lost")
        for mav in sub.members:
            mav.fate = FATE_LOST
            mav.lost_reason = reason
        sub.members = []

    def _out_of_range(self, mav: Mav) -> bool:
        reach = self.radio.range_m
        if not math.isfinite(reach):
            return False
        others = [o for o in self.mavs if o is not mav and o.fate != FATE_LOST]
        return all(math.hypot(o.x - mav.x, o.y - mav.y) > reach for o in others)

    def count_segment_pairs(
        self, choices: list[tuple[Mav, str]], correct: str, advice: bool
    ) -> None:
        """Count the (MAV, segment) pairs of one group decision (``segment_pairs*``).

        An advice decision starts a pair per deciding MAV; the pair is wrong if that
        advice or the recognition that ends it is wrong, counted once. A recognition with
        no open pair (a false belief put the group at its next waypoint) starts its own.
        """
        started = False
        for mav, value in choices:
            wrong = value != correct
            if advice or not mav.seg_open:
                self.segment_pairs += 1
                started = True
                mav.seg_wrong = False
            if wrong and not mav.seg_wrong:
                self.segment_pairs_wrong += 1
                mav.seg_wrong = True
            mav.seg_open = advice
        if started:
            self.segment_groups += 1

    def finish_group(self, sub: Group) -> None:
        """The group believes it reached the target; it succeeds iff it is there.

        On a tour a MAV also needs to have flown to every stop, in order: a stop it only
        believed it reached (a misrecognition taken for it) is missed.
        """
        there = sub.x == self.target
        n_stops = len(self.stop_landmarks)
        done = [m for m in sub.members if there and m.stops_visited == n_stops]
        missed = [m for m in sub.members if not (there and m.stops_visited == n_stops)]
        self._report_end(done, "success")
        self._report_end(missed, "wrong")
        for mav in sub.members:
            mav.fate = FATE_DONE
        for mav in done:
            mav.success = True
        sub.members = []

    def energy_theory_j(self) -> float:
        """The closed form of this plan's energy per MAV (NaN where it does not hold)."""
        from mavsim.analysis import energy_theory_j

        errs = ScenarioTheory.of(self.scenario).decision_errors
        if errs is None:
            return math.nan
        plan = self.plan
        legs_j = [self.leg_m(a, b) * self.energy_per_m for a, b in itertools.pairwise(plan)]
        return energy_theory_j(legs_j, self.hover_window_j, *errs)

    # -- run ----------------------------------------------------------------------------
    def run(self) -> ReplicationRecord:
        """Simulate the replication and return its record."""
        env = self.env
        for mav in self.mavs:
            env.process(mav_process(self, mav))
        events = run_until_empty(env)
        m = self.planned_size
        ok = sum(1 for mav in self.mavs if mav.success)
        energy = [mav.energy_j for mav in self.mavs]
        lost = sum(1 for mav in self.mavs if mav.fate == FATE_LOST)
        reasons = dict.fromkeys(("wrong", "retries", "legs", "separated"), 0)
        for mav in self.mavs:
            if mav.lost_reason:
                reasons[mav.lost_reason] += 1
        radio_j = float(sum(mav.radio_j for mav in self.mavs))
        swarm_j = float(sum(energy)) + radio_j  # + 0.0 without energy.radio: unchanged
        radio_theory_j = ScenarioTheory.of(self.scenario).radio_j(len(self.plan) - 1)
        energy_theory_j = self.energy_theory_j()
        if radio_theory_j != 0.0:  # off, the value (a NaN too) stays the very same object
            energy_theory_j += radio_theory_j
        return ReplicationRecord(
            replication=self.replication,
            seed=int(self.scenario.run.seed),
            swarm_size=m,
            segments=len(self.plan) - 1,
            segments_correct=int(self.segments_correct),
            success_all=ok == m,
            success_any=ok > 0,
            success_majority=ok >= majority_threshold(m),
            recognition_decisions=self.recognition_decisions,
            recognition_wrong=self.recognition_wrong,
            advice_decisions=self.advice_decisions,
            advice_wrong=self.advice_wrong,
            group_decisions=self.group_decisions,
            advice_group_decisions=self.advice_group_decisions,
            recognition_group_decisions=self.recognition_group_decisions,
            segment_pairs=self.segment_pairs,
            segment_pairs_wrong=self.segment_pairs_wrong,
            segment_groups=self.segment_groups,
            recognition_readings=self.recognition_readings,
            recognition_readings_wrong=self.recognition_readings_wrong,
            advice_readings=self.advice_readings,
            advice_readings_wrong=self.advice_readings_wrong,
            rounds=0,
            rounds_correct=0,
            round_accuracy=math.nan,
            round_accuracy_theory=math.nan,
            energy_j_per_mav=swarm_j / m,
            energy_j_per_mav_theory=energy_theory_j,
            energy_j_swarm=swarm_j,
            energy_radio_j_per_mav=radio_j / m,
            energy_radio_j_per_mav_theory=radio_theory_j,
            energy_wm_per_mav=math.nan,
            distance_m=float(sum(mav.distance_m for mav in self.mavs)) / m,
            flight_time_s=float(env.now),
            messages_sent=self.messages_sent,
            messages_delivered=self.messages_delivered,
            messages_lost=self.messages_lost,
            splits=self.splits,
            mavs_lost=lost,
            mavs_failed=sum(1 for mav in self.mavs if mav.failed),
            mavs_battery_out=sum(1 for mav in self.mavs if mav.battery_out),
            mavs_lost_wrong=reasons["wrong"],
            mavs_lost_retries=reasons["retries"],
            mavs_lost_legs=reasons["legs"],
            mavs_lost_separated=reasons["separated"],
            events=events,
            engine="des",
        )


def run_replication(
    prepared: Prepared, scenario: Scenario, replication: int, *, trace: bool = False
) -> tuple[ReplicationRecord, list[DecisionRecord]]:
    """Simulate replication `replication` of the ``paper`` model.

    Parameters
    ----------
    prepared : Prepared
        Terrain, landmarks and power model of the scenario.
    scenario : Scenario
        The scenario (its ``paper`` semantics).
    replication : int
        The replication index; with ``run.seed`` it determines every draw.
    trace : bool
        Also return the decision records.

    Returns
    -------
    (ReplicationRecord, list of DecisionRecord)
    """
    rep = Replication(prepared, scenario, replication, trace=trace)
    record = rep.run()
    return record, rep.trace or []
