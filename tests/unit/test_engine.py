"""The SimPy engines (paper and mavsim-java models), prepare and simulate: exact checks.

Every expected number here is computed independently of the engine: from the power
model, the mission's length, the counting rules of docs/architecture.md, or networkx.
"""

from __future__ import annotations

import json
import math
import pickle
from typing import Any

import networkx as nx
import pytest
from conftest import SCENARIOS

from mavsim.errors import EngineError
from mavsim.models.java.des import JavaReplication
from mavsim.models.paper.des import Replication
from mavsim.models.paper.mav import Mav
from mavsim.physics.energy import get_power_model
from mavsim.scenario import Scenario, replace_dotted, scenario_from_dict
from mavsim.sim import RunResult, simulate
from mavsim.sim.prepare import prepare
from mavsim.sim.streams import Streams


def paper(**over: Any) -> Scenario:
    """A small paper-model scenario on a 6 x 6 grid, with dotted overrides."""
    base = scenario_from_dict(
        {
            "name": "unit",
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100},
            "mission": {"kind": "path", "segments": 4},
            "swarm": {"size": 3, "speed_mps": 5.0, "formation_spacing_m": 2.0},
            "errors": {"recognition": 0.1, "advice": 0.1},
            "run": {"replications": 20, "seed": 4242},
        }
    )
    return replace_dotted(base, over) if over else base


def java(**over: Any) -> Scenario:
    """A small mavsim-java scenario on a 6 x 6 grid."""
    base = scenario_from_dict(
        {
            "name": "unit-java",
            "model": "mavsim-java",
            "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100},
            "swarm": {"size": 3},
            "errors": {"recognition": 0.2, "advice": 0.2},
            "run": {"replications": 10, "seed": 99},
        }
    )
    return replace_dotted(base, over) if over else base


def des(s: Scenario, reps: Any = None, **kw: Any) -> RunResult:
    return simulate(s, reps, engine="des", **kw)


# ----------------------------------------------------------------------------- paper


def test_error_free_run_accounts_energy_time_distance_and_messages_exactly() -> None:
    s = paper(**{"errors.recognition": 0.0, "errors.advice": 0.0, "swarm.size": 4})
    prepared = prepare(s)
    power = get_power_model("difranco2016")
    res = des(s, range(5), prepared=prepared)
    k, m, window = 4, 4, s.radio.vote_window_s
    for rec in res.records:
        mission = prepared.mission_for(Streams(s.run.seed, rec.replication), prepared.lgraph)
        assert mission.segments == k
        length = mission.length_m
        assert rec.success_all
        assert rec.segments_correct == k
        # one decision per MAV per decision point; 2k swarm decisions
        assert rec.advice_decisions == rec.recognition_decisions == k * m
        assert rec.group_decisions == 2 * k
        assert rec.advice_wrong == rec.recognition_wrong == 0
        assert rec.distance_m == pytest.approx(length, rel=1e-12)
        expected_j = power.flight_energy_j(length, 5.0) + 2 * k * power.hover_energy_j(window)
        assert rec.energy_j_per_mav == pytest.approx(expected_j, rel=1e-12)
        assert rec.energy_j_swarm == pytest.approx(m * expected_j, rel=1e-12)
        assert rec.flight_time_s == pytest.approx(length / 5.0 + 2 * k * window, rel=1e-12)
        # every MAV sends to the 3 others at each of the 2k decisions
        assert rec.messages_sent == rec.messages_delivered == 2 * k * m * (m - 1)
        assert rec.messages_lost == 0
        assert rec.splits == 0
        assert rec.mavs_lost == 0
        assert rec.advice_readings == rec.recognition_readings == k * m
        assert math.isnan(rec.round_accuracy)
        assert rec.rounds == 0
        assert rec.events > 0
        assert rec.engine == "des"


def test_same_seed_same_records_other_replication_differs() -> None:
    s = paper(**{"errors.recognition": 0.3, "errors.advice": 0.3, "swarm.size": 4})
    a = des(s, range(6)).records
    b = des(s, range(6)).records
    assert a == b
    c = des(s, [2]).records[0]
    assert c == a[2]  # replication i depends only on (seed, i)
    assert any(x != a[0] for x in a[1:])


def test_swarm_size_does_not_change_the_mission() -> None:
    # With no errors the landmarks where decisions are taken are the plan: they must not
    # depend on m (the mission stream is independent of the number of MAVs and of the radio).
    base = paper(**{"errors.recognition": 0.0, "errors.advice": 0.0})

    def plans(m: int, **over: Any) -> list[list[str]]:
        res = des(replace_dotted(base, {"swarm.size": m, **over}), range(6), trace=True)
        return [
            [d.landmark for d in res.decisions if d.replication == i and d.kind == "advice"]
            for i in range(6)
        ]

    p1 = plans(1)
    assert p1 == plans(7)
    assert p1 == plans(3, **{"radio.model": "disk", "radio.range_m": 50.0, "radio.loss": 0.5})
    assert len({tuple(p) for p in p1}) > 1  # and the missions differ between replications


def test_trace_records_every_decision_with_votes() -> None:
    s = paper(**{"errors.recognition": 0.3, "errors.advice": 0.3, "swarm.size": 5})
    res = des(s, range(8), trace=True)
    recs = {r.replication: r for r in res.records}
    for rep, rec in recs.items():
        mine = [d for d in res.decisions if d.replication == rep]
        adv = [d for d in mine if d.kind == "advice"]
        rcg = [d for d in mine if d.kind == "recognition"]
        # a trace row is a group decision; the record counts each member's decision
        assert len(adv) + len(rcg) == rec.group_decisions
        assert sum(d.group_size for d in adv) == rec.advice_decisions
        assert sum(d.group_size for d in rcg) == rec.recognition_decisions
        for d in mine:
            votes = json.loads(d.votes)
            assert sum(votes.values()) == d.group_size
            # binary alternatives: at most the correct value and one wrong one
            assert len(votes) <= 2
            assert d.correct == (votes.get(d.correct_value, 0) * 2 >= d.group_size)


def test_disk_radio_shorter_than_spacing_delivers_nothing() -> None:
    s = paper(**{"radio.model": "disk", "radio.range_m": 1.0, "swarm.size": 5})
    for rec in des(s, range(5)).records:
        assert rec.messages_delivered == 0
        assert rec.messages_lost == rec.messages_sent > 0


def test_disk_radio_reaches_only_neighbours_in_formation() -> None:
    # Line formation 2 m apart, range 2.5 m: each MAV hears its one or two neighbours.
    s = paper(
        **{
            "radio.model": "disk",
            "radio.range_m": 2.5,
            "swarm.size": 4,
            "swarm.formation": "line",
            "errors.recognition": 0.0,
            "errors.advice": 0.0,
        }
    )
    rec = des(s, [0]).records[0]
    # per decision: pairs at distance 2 m: 3 adjacent pairs, both directions = 6 of 12
    assert rec.messages_sent == 2 * 4 * 12
    assert rec.messages_delivered == 2 * 4 * 6


def test_blackout_blocks_delivery_in_its_window() -> None:
    s = paper(**{"errors.recognition": 0.0, "errors.advice": 0.0, "swarm.size": 3})
    s = replace_dotted(s, {"faults.blackouts": [{"start_s": 0.0, "end_s": 1e9}]})
    rec = des(s, [0]).records[0]
    assert rec.messages_delivered == 0
    assert rec.messages_lost == rec.messages_sent > 0
    # no votes heard: with m = 3 nobody reaches ceil(3/2) = 2, all follow their own reading
    assert rec.success_all


def test_failures_drop_mavs() -> None:
    s = paper(**{"faults.failure_rate_per_s": 1.0, "swarm.size": 4})
    for rec in des(s, range(5)).records:
        assert rec.mavs_failed == 4
        assert rec.mavs_lost == 4
        assert not rec.success_any


def test_battery_limit_loses_mavs_at_capacity() -> None:
    s = paper(**{"swarm.battery_j": 5000.0, "errors.recognition": 0.0, "errors.advice": 0.0})
    for rec in des(s, range(3)).records:
        assert rec.mavs_battery_out == 3
        assert rec.mavs_lost == 3
        assert rec.energy_j_per_mav == pytest.approx(5000.0, rel=1e-12)
        assert not rec.success_any


def test_abort_loses_the_group_on_a_wrong_decision() -> None:
    s = paper(**{"errors.advice": 1.0, "errors.recognition": 0.0, "swarm.size": 3})
    for rec in des(s, range(3)).records:
        assert rec.group_decisions == 1
        assert rec.advice_decisions == rec.advice_wrong == 3  # all three MAVs misread
        assert rec.recognition_decisions == 0
        assert rec.mavs_lost == 3
        assert rec.segments_correct == 0
        assert not rec.success_any


def test_backtrack_retries_then_gives_up() -> None:
    # Every advice is wrong, recognition perfect: each try reveals the mistake and the
    # group flies back; the (1 + max_retries)-th revealed mistake makes it give up where
    # it is: 3 legs out, 2 back, one edge (100 m) each.
    s = paper(
        **{
            "errors.advice": 1.0,
            "errors.recognition": 0.0,
            "decision.on_error": "backtrack",
            "decision.max_retries": 2,
            "swarm.size": 1,
        }
    )
    power = get_power_model("difranco2016")
    for rec in des(s, range(3)).records:
        assert rec.advice_decisions == 3
        assert rec.recognition_decisions == 3
        assert rec.mavs_lost == 1
        assert not rec.success_any
        assert rec.distance_m == pytest.approx(500.0)
        hover = 6 * power.hover_energy_j(1.0)
        assert rec.energy_j_per_mav == pytest.approx(power.flight_energy_j(500.0, 5.0) + hover)


def test_reroute_always_arrives_with_perfect_recognition() -> None:
    s = paper(
        **{
            "errors.advice": 0.4,
            "errors.recognition": 0.0,
            "errors.alternatives": "neighbours",
            "decision.on_error": "reroute",
            "swarm.size": 1,
        }
    )
    recs = des(s, range(20)).records
    assert all(r.success_all for r in recs)
    assert any(r.advice_wrong > 0 for r in recs)  # detours happened
    for r in recs:
        # a grid path between two nodes has the parity of their hop distance: detours
        # come in pairs of 100 m edges, and none without a wrong advice
        assert r.distance_m >= 400.0
        assert r.distance_m % 200.0 == 0.0
        if r.advice_wrong == 0:
            assert r.distance_m == 400.0


def test_shared_advice_moves_everyone_the_same_way() -> None:
    s = paper(**{"errors.advice_scope": "shared", "errors.advice": 0.5, "swarm.size": 6})
    res = des(s, range(10), trace=True)
    for d in res.decisions:
        if d.kind == "advice":
            assert len(json.loads(d.votes)) == 1  # one sign for everyone


def test_neighbours_alternatives_can_split_the_swarm() -> None:
    s = paper(
        **{
            "errors.alternatives": "neighbours",
            "errors.advice": 0.6,
            "decision.on_error": "reroute",
            "swarm.size": 5,
        }
    )
    recs = des(s, range(20)).records
    assert sum(r.splits for r in recs) > 0


def test_mav_position_along_a_leg() -> None:
    s = paper()
    rep = Replication(prepare(s), s, 0)
    mav = Mav(0, rep.mavs[0].group, math.inf)
    mav.leg = (10.0, 30.0, 0.0, 0.0, 100.0, 50.0)
    mav.x, mav.y = 100.0, 50.0
    assert mav.position(10.0) == (0.0, 0.0)
    assert mav.position(20.0) == (50.0, 25.0)
    assert mav.position(40.0) == (100.0, 50.0)


# ----------------------------------------------------------------------------- prepare


def test_next_hops_follow_shortest_paths() -> None:
    s = paper()
    p = prepare(s)
    st = p.streets
    g = p.terrain.graph
    for target in (0, 7, len(st.ids) - 1):
        hops = st.next_hops(target)
        dist = nx.single_source_dijkstra_path_length(g, st.ids[target], weight="length_m")
        for v, h in enumerate(hops.tolist()):
            assert hops[target] == target
            if v == target:
                continue
            edge = g.edges[st.ids[v], st.ids[h]]["length_m"]
            assert dist[st.ids[v]] == pytest.approx(edge + dist[st.ids[h]])


def test_prepared_pickles_without_its_caches() -> None:
    p = prepare(java())
    p.streets.next_hops(3)
    p.hop_array(3)
    q = pickle.loads(pickle.dumps(p))
    assert len(q.streets._next) == 0
    assert len(q._hop_arrays) == 0
    assert list(q.hop_array(3)) == p.streets.next_hops(3).tolist()


# ----------------------------------------------------------------------------- mavsim-java


def test_java_error_free_tour_flies_shortest_paths() -> None:
    s = java(**{"errors.recognition": 0.0, "errors.advice": 0.0})
    p = prepare(s)
    per_m = 0.95 * 25 - 20.4 * 5 + 130
    for rec in des(s, range(5), prepared=p).records:
        st = Streams(s.run.seed, rec.replication)
        lg = p.landmark_graph(st)
        mission = p.mission_for(st, lg)
        assert rec.distance_m == pytest.approx(mission.length_m)
        assert rec.round_accuracy == 1.0
        assert rec.rounds == rec.rounds_correct
        assert rec.rounds == round(mission.length_m / 100.0)
        # the original's d (0.95 s^2 - 20.4 s + 130): W·m, not joules
        assert rec.energy_wm_per_mav == pytest.approx(mission.length_m * per_m, rel=1e-12)
        assert math.isnan(rec.energy_j_per_mav)
        assert rec.flight_time_s == pytest.approx(mission.length_m / 5.0)
        assert rec.success_all
        assert rec.segments_correct == rec.segments


def test_java_off_landmark_rounds_are_correct_and_energy_per_edge() -> None:
    s = java(**{"swarm.size": 3})
    res = des(s, range(10), trace=True)
    per_m = 0.95 * 25 - 20.4 * 5 + 130
    for rec in res.records:
        moves = [d for d in res.decisions if d.replication == rec.replication]
        assert len(moves) == rec.advice_decisions
        wrong = sum(not d.correct for d in moves)
        assert wrong == rec.advice_wrong
        assert rec.rounds_correct == rec.rounds - wrong  # no error off landmarks
        assert rec.round_accuracy == pytest.approx(rec.rounds_correct / rec.rounds)
        # every edge of the grid is 100 m
        assert rec.distance_m == pytest.approx(100.0 * rec.rounds)
        assert rec.energy_wm_per_mav == pytest.approx(100.0 * rec.rounds * per_m)
        assert math.isnan(rec.energy_j_swarm)


def test_java_same_seed_same_records() -> None:
    s = java()
    assert des(s, range(4)).records == des(s, range(4)).records


def test_java_rejects_settings_it_does_not_model() -> None:
    with pytest.raises(EngineError, match="plurality"):
        des(java(**{"decision.rule": "majority"}), [0])
    with pytest.raises(EngineError, match="legacy"):
        des(java(**{"decision.tie_break": "legacy_hash"}), [0])
    with pytest.raises(EngineError, match="radio"):
        des(java(**{"radio.model": "disk"}), [0])


def test_java_failures_and_battery() -> None:
    recs = des(java(**{"faults.failure_rate_per_s": 10.0}), range(3)).records
    assert all(r.mavs_failed == 3 and not r.success_any for r in recs)
    s = java(**{"swarm.battery_j": 20000.0})
    for r in des(s, range(3)).records:
        assert r.mavs_battery_out == 3
        assert not r.success_any
        assert r.energy_wm_per_mav == pytest.approx(20000.0)


def test_java_replication_object_uses_prepared_landmarks() -> None:
    s = java()
    p = prepare(s)
    rep = JavaReplication(p, s, 0)
    n_lm = sum(rep.is_landmark)
    assert n_lm == round(0.25 * 36)  # 25% of the grid nodes
    assert len(rep.waypoints) == n_lm  # a tour of all of them


# ----------------------------------------------------------------------------- simulate


def test_simulate_engine_choice() -> None:
    s = paper()
    with pytest.raises(EngineError, match="unknown engine"):
        simulate(s, [0], engine="warp")
    with pytest.raises(EngineError, match="trace"):
        simulate(s, [0], engine="fast", trace=True)
    res = simulate(s, [0, 1], engine="auto", trace=True)  # trace -> des
    assert res.engine == "des"
    assert len(res.records) == 2
    assert res.decisions
    assert res.events == sum(r.events for r in res.records)
    assert res.wall_s > 0


def test_simulate_reports_progress() -> None:
    seen: list[tuple[int, int]] = []
    simulate(paper(), range(3), engine="des", progress=lambda d, t: seen.append((d, t)))
    assert seen == [(1, 3), (2, 3), (3, 3)]


def test_prepared_serves_only_compatible_scenarios() -> None:
    s = paper()
    p = prepare(s)
    # other mission length and swarm size: the same Prepared serves it
    s3 = replace_dotted(s, {"mission.segments": 3, "swarm.size": 5})
    assert p.compatible(s3)
    assert all(r.segments == 3 for r in des(s3, range(3), prepared=p).records)
    # another terrain: simulate rebuilds rather than fly on the wrong map
    big = replace_dotted(s, {"terrain.rows": 9, "terrain.cols": 9, "mission.segments": 12})
    assert not p.compatible(big)
    assert all(r.segments == 12 for r in des(big, range(2), prepared=p).records)
    # a fixed plan belongs to its seed
    fixed = replace_dotted(s, {"mission.per_replication": False})
    pf = prepare(fixed)
    assert pf.mission is not None
    assert not pf.compatible(replace_dotted(fixed, {"run.seed": 1}))
    assert not p.compatible(fixed)


def test_votes_arriving_after_the_window_do_not_count() -> None:
    noisy = {"errors.recognition": 0.3, "errors.advice": 0.3, "swarm.size": 5}
    late = des(paper(**noisy, **{"radio.latency_s": 2.0}), range(10)).records
    timely = des(paper(**noisy, **{"radio.latency_s": 0.5}), range(10)).records
    # binary alternatives with every vote heard: the swarm always agrees, never splits
    assert all(r.splits == 0 for r in timely)
    # votes too late: everyone follows its own reading, and readings differ
    assert sum(r.splits for r in late) > 0
    assert all(r.messages_delivered == r.messages_sent for r in late)


@pytest.mark.parametrize("tie", ["optimistic", "random", "lowest_id", "own"])
@pytest.mark.parametrize("rule", ["majority", "plurality"])
def test_every_rule_and_tie_policy_runs_and_counts(rule: str, tie: str) -> None:
    s = paper(
        **{
            "swarm.size": 4,
            "errors.recognition": 0.4,
            "errors.advice": 0.4,
            "errors.alternatives": "neighbours",
            "decision.rule": rule,
            "decision.tie_break": tie,
            "decision.on_error": "reroute",
            "decision.quorum": "alive",
        }
    )
    res = des(s, range(6), trace=True)
    for r in res.records:
        mine = [d for d in res.decisions if d.replication == r.replication]
        assert len(mine) == r.group_decisions
        assert sum(d.group_size for d in mine) == r.advice_decisions + r.recognition_decisions
        if r.success_all:
            assert r.mavs_lost == 0
    for d in res.decisions:
        votes = json.loads(d.votes)
        top = max(votes.values())
        leaders = [v for v, c in votes.items() if c == top]
        if rule == "plurality" and tie != "own":
            # ideal radio: everyone adopts the most voted value (ties: the shared coin)
            assert d.chosen in leaders
        if rule == "majority" and top * 2 > d.group_size:
            # a strict majority (quorum alive, ideal radio) carries the whole group
            assert d.chosen == leaders[0]


def test_paper_tour_on_landmarks_drawn_per_replication() -> None:
    """Paper-model advice follows the landmark graph, even when tours redraw landmarks."""
    from mavsim.scenario import load_scenario

    s = load_scenario(
        SCENARIOS / "grid10.yaml",
        [
            "mission.kind=tour",
            "mission.segments=4",
            "landmarks.select=random",
            "landmarks.per_replication=true",
            "errors.recognition=0",
            "errors.advice=0",
        ],
    )
    for rec in des(s, range(10)).records:
        assert rec.success_all  # no errors: every tour is flown to its end
        assert rec.group_decisions >= 2 * rec.segments
