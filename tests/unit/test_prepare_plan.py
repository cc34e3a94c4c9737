"""Prepared.plan: the one owner of what a replication flies, asked by every user."""

from __future__ import annotations

from typing import Any

import pytest

from mavsim.errors import MavsimError
from mavsim.feasibility import check_mission_feasible
from mavsim.scenario import Scenario, scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.prepare import mission_shared, prepare


def _java(marks_per_rep: bool, mission_per_rep: bool) -> Scenario:
    data: dict[str, Any] = {
        "model": "mavsim-java",
        "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
        "landmarks": {"per_replication": marks_per_rep},
        "mission": {"per_replication": mission_per_rep, "segments": 5},
        "swarm": {"size": 3},
        # no errors: the swarm flies exactly its tour, so the distance is the tour's
        "errors": {"recognition": 0.0, "advice": 0.0},
        "run": {"seed": 7},
    }
    return scenario_from_dict(data, "<java>")


# p = q = 0 once cast -inf to an integer in the fast walk (a RuntimeWarning, the value unused)
@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize(("marks_per_rep", "mission_per_rep"), [(True, False), (True, True)])
def test_fast_java_flies_the_des_tours(marks_per_rep: bool, mission_per_rep: bool) -> None:
    """A landmark set per replication with ``mission.per_replication: false``: the fast
    engine once shared one permutation across the replications' different sets, while
    the DES drew each tour from its replication's stream."""
    sc = _java(marks_per_rep, mission_per_rep)
    reps = range(12)
    des = simulate(sc, reps, engine="des").records
    fast = simulate(sc, reps, engine="fast").records
    assert [r.distance_m for r in fast] == [r.distance_m for r in des]
    assert [r.rounds for r in fast] == [r.rounds for r in des]
    prepared = prepare(sc)
    for r, rec in zip(reps, des, strict=True):
        mission = prepared.plan(r).mission
        assert rec.segments == mission.segments
        assert rec.distance_m == pytest.approx(mission.length_m)
    assert len({prepared.plan(r).mission.waypoints for r in reps}) > 1


def test_plans_share_the_plan_only_over_a_fixed_landmark_set() -> None:
    shared = prepare(_java(False, False))
    assert mission_shared(shared.scenario)
    plans = shared.plans(range(5))
    assert all(p is plans[0] for p in plans)
    assert plans[0].mission == shared.mission == shared.plan(3).mission
    own = prepare(_java(True, False))
    assert not mission_shared(own.scenario)
    assert own.mission is None
    assert [p.mission for p in own.plans(range(4))] == [own.plan(r).mission for r in range(4)]


def _paper(seed: int, plan_seed: int) -> Scenario:
    data: dict[str, Any] = {
        "terrain": {"kind": "grid", "rows": 5, "cols": 5, "spacing_m": 100.0},
        "landmarks": {"select": "random", "fraction": 0.3, "per_replication": False},
        "mission": {"kind": "path", "segments": 3},
        "swarm": {"size": 1},
        "run": {"seed": seed, "plan_seed": plan_seed, "replications": 1},
    }
    return scenario_from_dict(data, "<paper>")


def test_validate_draws_from_the_plan_seed() -> None:
    """A sweep cell's plans come from ``run.plan_seed``: validation must draw them there
    too, not from ``run.seed``."""
    verdicts = []
    for plan_seed in range(60):
        sc = _paper(12345, plan_seed)
        try:
            simulate(sc, [0], engine="des")
            runs = True
        except MavsimError:
            runs = False
        assert (not check_mission_feasible(sc)) == runs, plan_seed
        verdicts.append(runs)
    assert 0 < sum(verdicts) < len(verdicts)  # the plan seed decides it
