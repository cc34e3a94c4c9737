"""Every number means one thing (docs/metrics.md): the definitions that every engine,
summary and command share, checked on real simulations."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mavsim.analysis import radio_energy_theory_j, summarize, theory_conditions, wilson_interval
from mavsim.cli import main
from mavsim.scenario import Scenario, load_scenario
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.theory import majority_error
from tests.conftest import SCENARIOS

GRID10 = SCENARIOS / "grid10.yaml"


def _grid10(*overrides: str) -> Scenario:
    return load_scenario(GRID10, list(overrides))


# -- intervals at zero events -----------------------------------------------------------


def test_zero_errors_interval_counts_group_decisions_not_mav_decisions() -> None:
    """m = 9 deciding alike: 0 wrong of 9000 MAV decisions is 0 of 1000 trials.

    The 9 MAVs of the swarm hear each other and adopt the same value, so each advice
    decision of the swarm is one trial; the upper bound is Wilson's at 0 of the number
    of swarm decisions, not of MAV decisions (9 times too narrow).
    """
    sc = _grid10(
        "swarm.size=9",
        "errors.recognition=0.02",
        "errors.advice=0.02",
        "decision.on_error=backtrack",
    )
    recs = simulate(sc, range(200), engine="des").records
    s = summarize(recs, sc)["advice_decision_error"]
    assert s["rate"] == 0.0
    assert sum(r.splits for r in recs) == 0  # one group: a swarm decision is 9 MAVs'
    mav_decisions = sum(r.advice_decisions for r in recs)
    swarm_decisions = mav_decisions // 9
    assert s["ci95"] == pytest.approx(list(wilson_interval(0, swarm_decisions)), rel=1e-12)
    assert s["ci95"][1] > 8 * wilson_interval(0, mav_decisions)[1]


# -- one headline success ---------------------------------------------------------------


def test_replay_reports_the_headline_success(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """grid10, neighbours, p = q = 0.3, reroute, replication 3: a majority arrives, not all.

    ``run`` and ``sweep`` count it a success (``success_majority``); so must ``replay``.
    """
    sets = [
        "errors.alternatives=neighbours",
        "errors.recognition=0.3",
        "errors.advice=0.3",
        "decision.on_error=reroute",
    ]
    rec = simulate(_grid10(*sets), [3], engine="des").records[0]
    assert rec.success_majority
    assert not rec.success_all
    args = ["replay", str(GRID10), "--replication", "3", "--max-frames", "4", "--dpi", "40"]
    for kv in sets:
        args += ["--set", kv]
    assert main([*args, "-o", str(tmp_path / "r.gif")]) == 0
    assert "success yes" in capsys.readouterr().out


# -- segment error ----------------------------------------------------------------------


def test_segment_error_counts_every_mav_so_splitting_cannot_improve_it() -> None:
    """Radio range (100 m) below the formation spacing (150 m): every MAV votes alone.

    Each MAV then decides with its own readings, wrong with p (recognition) and q
    (advice), so the share of (MAV, segment) pairs flown wrong is 1 - (1-p)(1-q) =
    0.6975, whatever the groups do; the best sub-group's progress would say ~0.
    """
    p = q = 0.45
    sc = _grid10(
        "swarm.size=21",
        f"errors.recognition={p}",
        f"errors.advice={q}",
        "radio.model=disk",
        "radio.range_m=100",
        "swarm.formation_spacing_m=150",
    )
    recs = simulate(sc, range(100), engine="des").records
    s = summarize(recs, sc)
    assert s["mission_success"]["rate"] == 0.0
    seg = s["segment_error"]
    lo, hi = seg["ci95"]
    assert lo <= 1 - (1 - p) * (1 - q) <= hi
    assert seg["rate"] > s["recognition_decision_error"]["rate"]
    assert seg["rate"] > s["advice_decision_error"]["rate"]
    # per replication: a pair per MAV and advice decision, wrong if its advice was
    for r in recs:
        assert r.segment_pairs == r.advice_decisions
        assert r.advice_wrong <= r.segment_pairs_wrong <= r.segment_pairs


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_segment_error_is_its_closed_form_under_the_theorys_conditions(engine: str) -> None:
    """Ideal radio, abort, binary, optimistic ties: 1 - (1-p_m)(1-q_m) within 3 SE."""
    m, p, q = 5, 0.25, 0.2
    sc = _grid10(f"swarm.size={m}", f"errors.recognition={p}", f"errors.advice={q}")
    assert theory_conditions(sc) == []
    recs = simulate(sc, range(600), engine=engine).records
    s = summarize(recs, sc)["segment_error"]
    theory = 1 - (1 - float(majority_error(m, p))) * (1 - float(majority_error(m, q)))
    assert s["theory"] == pytest.approx(theory, rel=1e-12)
    # the swarm never splits: every pair of a replication's segment is decided alike,
    # so the trials are the swarm's segments
    segments = sum(r.segment_groups for r in recs)
    se = math.sqrt(theory * (1 - theory) / segments)
    assert abs(s["rate"] - theory) < 3 * se


# -- a vote at exactly the window's end -------------------------------------------------


def test_latency_equal_to_the_window_counts_and_keeps_the_theory() -> None:
    """Votes arriving exactly when the window closes count: the engines agree with the
    summary, which keeps the closed forms (docs/metrics.md "Theory conditions")."""
    base = _grid10("radio.vote_window_s=1.0")
    late = _grid10("radio.vote_window_s=1.0", "radio.latency_s=1.0")
    assert theory_conditions(late) == []
    for engine in ("des", "fast"):
        a = simulate(base, range(30), engine=engine).records
        b = simulate(late, range(30), engine=engine).records
        assert a == b  # the same votes count: nothing changes
    s = summarize(simulate(late, range(30), engine="des").records, late)
    assert s["mission_success"]["theory"] is not None
    assert s["segment_error"]["theory"] is not None
    later = _grid10("radio.vote_window_s=1.0", "radio.latency_s=1.25")
    assert theory_conditions(later)


# -- why MAVs are lost ------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides",
    [
        ["decision.on_error=abort", "errors.recognition=0.3"],
        ["decision.on_error=backtrack", "decision.max_retries=0", "errors.recognition=0.3"],
        ["faults.failure_rate_per_s=0.002", "swarm.battery_j=15000"],
        ["radio.model=disk", "radio.range_m=1", "errors.recognition=0.3", "errors.advice=0.3"],
    ],
)
def test_every_lost_mav_has_one_reason(overrides: list[str]) -> None:
    sc = _grid10(*overrides)
    recs = simulate(sc, range(40), engine="des").records
    for r in recs:
        reasons = (
            r.mavs_lost_wrong,
            r.mavs_lost_retries,
            r.mavs_lost_legs,
            r.mavs_lost_separated,
            r.mavs_battery_out,
            r.mavs_failed,
        )
        assert sum(reasons) == r.mavs_lost
    lost_by = summarize(recs, sc)["mavs_lost_by"]
    assert sum(lost_by.values()) == sum(r.mavs_lost for r in recs) > 0
    if "decision.on_error=abort" in overrides:
        assert lost_by["wrong"] == sum(r.mavs_lost for r in recs)
    if "decision.max_retries=0" in overrides:
        assert lost_by["retries"] > 0
    if "faults.failure_rate_per_s=0.002" in overrides:
        assert lost_by["failure"] > 0
        assert lost_by["battery"] > 0
    if "radio.range_m=1" in overrides:
        assert lost_by["separated"] > 0


def test_fast_abort_losses_are_wrong_decisions() -> None:
    sc = _grid10("errors.recognition=0.3")
    recs = simulate(sc, range(50), engine="fast").records
    assert sum(r.mavs_lost for r in recs) > 0
    assert all(r.mavs_lost_wrong == r.mavs_lost for r in recs)


# -- energy closed forms ----------------------------------------------------------------


def test_energy_without_errors_is_the_planned_route_plus_hover() -> None:
    """p = q = 0 (any on_error): every MAV flies the plan and hovers two windows per
    segment, so each replication's energy is its closed form exactly."""
    sc = _grid10("errors.recognition=0", "errors.advice=0", "decision.on_error=backtrack")
    recs = simulate(sc, range(10), engine="des").records
    for r in recs:
        assert r.energy_j_per_mav == pytest.approx(r.energy_j_per_mav_theory, rel=1e-12)
    s = summarize(recs, sc)
    assert s["energy_j_per_mav"]["theory"] == pytest.approx(s["energy_j_per_mav"]["mean"])
    assert s["energy_j_swarm"]["theory"] == pytest.approx(5 * s["energy_j_per_mav"]["mean"])


def test_each_record_carries_its_own_scenarios_energy_closed_form() -> None:
    """The DES computes a scenario's closed forms once and reuses them: scenarios flown in
    turn (a new object with other error rates, and equal values in another object) each
    carry their own, those the fast engine computes for the same plans."""
    radio = ("energy.radio.send_j=0.5", "energy.radio.receive_j=0.25")
    a = _grid10("errors.recognition=0.3", "errors.advice=0.1", *radio)
    b = _grid10("errors.recognition=0.05", "errors.advice=0.2", *radio)
    a_again = _grid10("errors.recognition=0.3", "errors.advice=0.1", *radio)
    prepared = prepare(a)
    fast = {
        id(sc): simulate(sc, range(3), engine="fast", prepared=prepared).records for sc in (a, b)
    }
    fast[id(a_again)] = fast[id(a)]
    for sc in (a, b, a, a_again, b):
        des = simulate(sc, range(3), engine="des", prepared=prepared).records
        for d, f in zip(des, fast[id(sc)], strict=True):
            assert d.energy_j_per_mav_theory == pytest.approx(f.energy_j_per_mav_theory, rel=1e-9)
            assert d.energy_radio_j_per_mav_theory == pytest.approx(
                f.energy_radio_j_per_mav_theory, rel=1e-9
            )
    (ra,) = simulate(a, [0], engine="des", prepared=prepared).records
    (rb,) = simulate(b, [0], engine="des", prepared=prepared).records
    assert ra.energy_j_per_mav_theory != pytest.approx(rb.energy_j_per_mav_theory, rel=1e-3)
    # a tour's plans differ in length: each record's radio closed form is its own plan's
    tour = _grid10("mission.kind=tour", "mission.segments=3", *radio)
    recs = simulate(tour, range(6), engine="des").records
    assert len({r.segments for r in recs}) > 1
    for r in recs:
        assert r.energy_radio_j_per_mav_theory == radio_energy_theory_j(tour, r.segments)


def test_the_des_computes_a_scenarios_decision_errors_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The closed forms under the energy column cost more than a replication (the weighted
    vote's tails): 200 replications of a scenario compute them once, not 200 times."""
    import mavsim.analysis

    calls = []
    real = mavsim.analysis.decision_errors

    def counted(scenario: Scenario) -> tuple[float, float] | None:
        calls.append(scenario)
        return real(scenario)

    monkeypatch.setattr(mavsim.analysis, "decision_errors", counted)
    sc = _grid10("errors.recognition=[0.05, 0.3, 0.2, 0.35, 0.1]", "decision.rule=weighted")
    recs = simulate(sc, range(200), engine="des").records
    assert len(calls) == 1
    assert math.isfinite(recs[0].energy_j_per_mav_theory)  # and the column is filled


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_energy_under_abort_matches_its_closed_form(engine: str) -> None:
    """E = sum_i S^i (h + (1 - q_m)(L_i + h)), S = (1-p_m)(1-q_m): within 3 SE."""
    sc = _grid10("errors.recognition=0.3", "errors.advice=0.3", "mission.segments=8")
    recs = simulate(sc, range(400), engine=engine).records
    s = summarize(recs, sc)["energy_j_per_mav"]
    assert s["theory"] is not None
    e = np.array([r.energy_j_per_mav for r in recs])
    assert abs(e.mean() - s["theory"]) < 3 * e.std(ddof=1) / math.sqrt(e.size)
    # it is no closed form where groups split and carry on
    split = _grid10("errors.recognition=0.3", "decision.on_error=backtrack")
    assert (
        summarize(simulate(split, range(5)).records, split)["energy_j_per_mav"]["theory"] is None
    )


# -- mavsim-java: energy unit and round-accuracy theory ---------------------------------


def test_java_round_accuracy_theory_weights_plurality_accuracy_by_landmark_rounds() -> None:
    """One MAV: the plurality accuracy at a landmark of degree d is the single vote's,
    (1-p)(1-q) + pq/(d-1) (docs/model.md 3.4); off-landmark rounds are correct."""
    p = q = 0.2
    sc = load_scenario(
        SCENARIOS / "java-grid10.yaml",
        ["swarm.size=1", f"errors.recognition={p}", f"errors.advice={q}"],
    )
    prepared = prepare(sc)
    res = simulate(sc, range(6), engine="des", trace=True, prepared=prepared)
    graph = prepared.terrain.graph
    for rec in res.records:
        moves = [d for d in res.decisions if d.replication == rec.replication]
        miss = 0.0
        for d in moves:
            deg = graph.degree(d.landmark)
            if deg > 1:
                miss += 1 - ((1 - p) * (1 - q) + p * q / (deg - 1))
        assert rec.round_accuracy_theory == pytest.approx(1 - miss / rec.rounds, rel=1e-12)
        assert math.isnan(rec.energy_j_per_mav)
        assert rec.energy_wm_per_mav > 0


def test_java_round_accuracy_matches_its_theory() -> None:
    """m = 5, p = q = 0.3, fair ties: mean round accuracy within 3 SE of its closed form."""
    sc = load_scenario(
        SCENARIOS / "java-grid10.yaml", ["errors.recognition=0.3", "errors.advice=0.3"]
    )
    recs = simulate(sc, range(200), engine="fast").records
    s = summarize(recs, sc)["round_accuracy"]
    acc = np.array([r.round_accuracy for r in recs])
    assert s["theory"] == pytest.approx(np.mean([r.round_accuracy_theory for r in recs]))
    assert abs(acc.mean() - s["theory"]) < 3 * acc.std(ddof=1) / math.sqrt(acc.size)
