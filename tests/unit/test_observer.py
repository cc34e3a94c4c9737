"""The DES's observer events: what replays read instead of subclassing the engine.

An observer only reads: the record is the one of a plain run. Its events add up to the
record's counts (decisions, splits, ends by kind, distance flown).
"""

from __future__ import annotations

import ast
from collections import Counter
from dataclasses import asdict
from pathlib import Path

import pytest
from conftest import SCENARIOS

from mavsim.models.paper.des import Replication
from mavsim.records import DecisionRecord
from mavsim.scenario import load_scenario
from mavsim.sim import simulate
from mavsim.sim.observe import END_KINDS, Observer
from mavsim.sim.prepare import prepare
from mavsim.sim.voting import majority_threshold

REPLAY = Path(__file__).resolve().parents[2] / "mavsim" / "replay.py"
#: Splits, failures, battery outs and lost groups, all in a few replications.
ROUGH = [
    "errors.recognition=0.25",
    "errors.advice=0.25",
    "errors.alternatives=neighbours",
    "decision.on_error=reroute",
    "faults.failure_rate_per_s=0.001",
    "swarm.battery_j=40000",
    "swarm.size=6",
]


class Tally(Observer):
    def __init__(self) -> None:
        self.votes: list[DecisionRecord] = []
        self.hovers = 0
        self.leg_s: dict[int, float] = {}
        self.children: dict[tuple[float, int], list[int]] = {}
        self.ends: dict[int, str] = {}

    def on_vote(self, decision: DecisionRecord) -> None:
        self.votes.append(decision)

    def on_hover(
        self, mav: int, group: int, start_s: float, duration_s: float, x_m: float, y_m: float
    ) -> None:
        assert duration_s > 0
        self.hovers += 1

    def on_leg(
        self,
        mav: int,
        group: int,
        start_s: float,
        end_s: float,
        from_xy_m: tuple[float, float],
        to_xy_m: tuple[float, float],
    ) -> None:
        assert end_s >= start_s
        self.leg_s[mav] = self.leg_s.get(mav, 0.0) + (end_s - start_s)

    def on_split(self, time_s: float, parent: int, child: int, landmark: str) -> None:
        assert child != parent
        self.children.setdefault((time_s, parent), []).append(child)

    def on_end(self, mav: int, time_s: float, kind: str, x_m: float, y_m: float) -> None:
        assert kind in END_KINDS
        self.ends.setdefault(mav, kind)


def test_replay_subclasses_no_engine() -> None:
    tree = ast.parse(REPLAY.read_text())
    classes = [node for node in ast.walk(tree) if isinstance(node, ast.ClassDef)]
    bases = [ast.unparse(b) for node in classes for b in node.bases]
    assert not [b for b in bases if "Replication" in b], bases


@pytest.mark.parametrize("rep", range(8))
def test_events_add_up_to_the_record(rep: int) -> None:
    scn = load_scenario(SCENARIOS / "grid10.yaml", ROUGH)
    tally = Tally()
    record = Replication(prepare(scn), scn, rep, observer=tally).run()
    plain = simulate(scn, [rep], engine="des", trace=True)
    assert asdict(record) == asdict(plain.records[0])  # observing changes nothing
    assert [asdict(d) for d in tally.votes] == [asdict(d) for d in plain.decisions]
    assert len(tally.votes) == record.group_decisions
    assert sum(len(kids) - 1 for kids in tally.children.values()) == record.splits
    ends = Counter(tally.ends.values())
    assert len(tally.ends) == record.swarm_size  # every MAV ends
    m = record.swarm_size
    assert (ends["success"] == m) == record.success_all
    assert (ends["success"] > 0) == record.success_any
    assert (ends["success"] >= majority_threshold(m)) == record.success_majority
    assert ends["failed"] == record.mavs_failed + record.mavs_battery_out
    assert ends["lost"] + ends["failed"] == record.mavs_lost
    assert tally.hovers >= record.group_decisions


def test_legs_flown_are_the_records_distance_without_drops() -> None:
    scn = load_scenario(SCENARIOS / "grid10.yaml", ROUGH[:4])  # no failures, no battery
    for rep in range(4):
        tally = Tally()
        record = Replication(prepare(scn), scn, rep, observer=tally).run()
        # every MAV flies each leg of its group at the swarm's speed
        flown_m = sum(tally.leg_s.values()) * scn.swarm.speed_mps / record.swarm_size
        assert flown_m == pytest.approx(record.distance_m, rel=1e-9)
