"""Tests of the swarm-size planner (mavsim.plan) against brute force over m."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from conftest import SCENARIOS

from mavsim.errors import InputError
from mavsim.plan import (
    PlanInputs,
    comparison_size,
    inputs_from_scenario,
    mission_energy_j,
    plan,
    plan_table,
    smallest_odd_reaching,
    verify,
)
from mavsim.scenario import load_scenario, replace_dotted

TIE_RIGHT = {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}


def vote_success(m: int, p: float, tie: str) -> float:
    """P[majority of m is right], summed term by term (independent of mavsim.theory)."""
    total = 0.0
    for w in range(m + 1):  # w wrong readings
        term = math.comb(m, w) * p**w * (1 - p) ** (m - w)
        if 2 * w < m:
            total += term
        elif 2 * w == m:
            total += TIE_RIGHT[tie] * term
    return total


def brute_success(m: int, p: float, q: float, k: int, tie: str) -> float:
    return (vote_success(m, p, tie) * vote_success(m, q, tie)) ** k


def difranco_w(s: float) -> float:
    return (
        3.68380646e-3 * s**4
        + 2.25408188e-2 * s**3
        - 6.96241157e-1 * s**2
        + 3.29818812e-1 * s
        + 221.278607
    )


CASES = [
    # p, q, k, target
    (0.1, 0.1, 10, 0.95),
    (0.2, 0.1, 5, 0.9),
    (0.3, 0.3, 5, 0.9),
    (0.05, 0.2, 20, 0.99),
    (0.25, 0.25, 8, 0.5),
]


@pytest.mark.parametrize("tie", ["optimistic", "random", "pessimistic"])
@pytest.mark.parametrize(("p", "q", "k", "target"), CASES)
def test_answers_match_brute_force(p: float, q: float, k: int, target: float, tie: str) -> None:
    inputs = PlanInputs(p=p, q=q, k=k, length_m=100.0 * k, tie=tie)
    result = plan(inputs, target, max_m=61)
    succ = {m: brute_success(m, p, q, k, tie) for m in range(1, 62)}
    reaching = [m for m in range(1, 62) if succ[m] >= target]
    assert reaching, "every case is feasible within 61 MAVs"
    assert result.feasible
    assert result.min_m == reaching[0]
    assert result.m == reaching[0]
    per_mav = sum(mission_energy_j(inputs))
    best = min(reaching, key=lambda m: (m * per_mav / succ[m], m))
    assert result.min_energy_m == best
    for m in (1, reaching[0], 61):
        row = result.row(m)
        assert row.success == pytest.approx(succ[m], rel=1e-10)
        assert row.energy_j_swarm == pytest.approx(m * per_mav, rel=1e-12)
        assert row.energy_j_per_success == pytest.approx(m * per_mav / succ[m], rel=1e-10)
    if tie == "random":
        assert result.min_m % 2 == 1
        assert result.min_energy_m % 2 == 1
    assert result.to_json()["m"] == result.m


def test_optimistic_ties_can_make_an_even_answer() -> None:
    inputs = PlanInputs(p=0.1, q=0.1, k=10, length_m=1000.0)
    result = plan(inputs, 0.95)
    assert result.m == 6  # m = 5 gives 0.842, m = 6 gives 0.975 (ties count as correct)
    assert any("even" in n and "m = 5" in n for n in result.notes)
    fair = plan(replace(inputs, tie="random"), 0.95)
    assert fair.m == 9
    assert any("odd" in n for n in fair.notes)


def test_min_energy_can_differ_from_min_m() -> None:
    # p = q = 0.3, k = 5: one MAV succeeds w.p. 0.7^10 = 0.0282 and reaches a target of
    # 0.02, but costs 1/0.0282 = 35.4 mission energies per success; m = 2 (optimistic
    # ties) succeeds w.p. 0.91^10 = 0.389: 2/0.389 = 5.1
    inputs = PlanInputs(p=0.3, q=0.3, k=5, length_m=500.0)
    r = plan(inputs, 0.02, max_m=60, objective="min-energy")
    assert r.min_m == 1
    assert r.min_energy_m != 1
    assert r.m == r.min_energy_m
    assert r.row(r.m).energy_j_per_success < r.row(1).energy_j_per_success / 5
    assert plan(inputs, 0.02, max_m=60).m == 1  # min-m keeps the smallest


def test_energy_per_mav_is_flight_plus_hover() -> None:
    inputs = PlanInputs(p=0.1, q=0.1, k=4, length_m=1234.0, speed_mps=7.0, vote_window_s=2.5)
    flight, hover = mission_energy_j(inputs)
    assert flight == pytest.approx(difranco_w(7.0) * 1234.0 / 7.0, rel=1e-12)
    assert hover == pytest.approx(221.278607 * 2 * 4 * 2.5, rel=1e-12)
    legacy = replace(inputs, energy_model="legacy_quadratic")
    lf, lh = mission_energy_j(legacy)
    assert lf == pytest.approx(1234.0 * (0.95 * 49 - 20.4 * 7 + 130), rel=1e-12)
    assert lh == 0.0
    rows = plan_table(inputs, 5)
    assert all(r.energy_j_per_mav == pytest.approx(flight + hover) for r in rows)


def test_perfect_mavs_need_one() -> None:
    result = plan(PlanInputs(p=0.0, q=0.0, k=10, length_m=1000.0), 0.999)
    assert result.m == 1
    assert result.row(1).success == 1.0
    one_sided = plan(PlanInputs(p=0.0, q=0.1, k=3, length_m=300.0, tie="random"), 0.99)
    assert one_sided.m == min(
        m for m in range(1, 102) if brute_success(m, 0.0, 0.1, 3, "random") >= 0.99
    )


@pytest.mark.parametrize(("p", "q"), [(0.6, 0.1), (0.5, 0.1), (0.1, 0.5), (0.7, 0.7)])
def test_errors_of_one_half_or_more_are_answered_infeasible(p: float, q: float) -> None:
    result = plan(PlanInputs(p=p, q=q, k=5, length_m=500.0, tie="random"), 0.9)
    assert not result.feasible
    assert result.m is None
    assert "Theorem 1" in result.reason
    js = result.to_json()
    assert js["feasible"] is False
    assert js["reason"] == result.reason
    assert js["success"] is None
    assert len(js["table"]) == 101


def test_too_small_max_m_says_which_odd_m_would_do() -> None:
    inputs = PlanInputs(p=0.1, q=0.1, k=10, length_m=1000.0)
    result = plan(inputs, 0.999, max_m=5)
    assert not result.feasible
    needed = min(
        m for m in range(1, 200, 2) if brute_success(m, 0.1, 0.1, 10, "optimistic") >= 0.999
    )
    assert f"m = {needed} reaches it" in result.reason
    assert "max_m" in result.reason


def test_smallest_odd_reaching_matches_brute_force() -> None:
    for p, q, k, target in [
        (0.1, 0.1, 10, 0.999),
        (0.3, 0.2, 7, 0.95),
        (0.45, 0.4, 3, 0.9),
        (0.01, 0.01, 1, 0.5),
    ]:
        inputs = PlanInputs(p=p, q=q, k=k, length_m=1.0)
        expect = next(
            m for m in range(1, 5001, 2) if brute_success(m, p, q, k, "optimistic") >= target
        )
        assert smallest_odd_reaching(inputs, target) == expect
    assert smallest_odd_reaching(PlanInputs(p=0.5, q=0.1, k=1, length_m=1.0), 0.6) is None
    assert (
        smallest_odd_reaching(PlanInputs(p=0.45, q=0.45, k=100, length_m=1.0), 0.99, limit=101)
        is None
    )


def test_battery_too_small_is_infeasible_and_says_so() -> None:
    inputs = PlanInputs(p=0.1, q=0.1, k=3, length_m=300.0, battery_j=1000.0)
    result = plan(inputs, 0.5)
    assert not result.feasible
    assert "battery" in result.reason
    assert all(not r.feasible for r in result.table)
    enough = plan(replace(inputs, battery_j=1e6), 0.5)
    assert enough.feasible


def test_shared_advice_caps_success() -> None:
    inputs = PlanInputs(p=0.05, q=0.1, k=5, length_m=500.0, advice_scope="shared")
    result = plan(inputs, 0.9)
    assert not result.feasible
    assert "(1 - q)^k" in result.reason
    ok = plan(inputs, 0.5)
    assert ok.feasible
    assert ok.row(ok.m).success == pytest.approx(
        (vote_success(ok.m, 0.05, "optimistic") * 0.9) ** 5, rel=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "target"),
    [
        ({"p": 1.5}, 0.9),
        ({"q": -0.1}, 0.9),
        ({"k": 0}, 0.9),
        ({}, 1.0),
        ({}, 0.0),
        ({}, 1.5),
        ({"tie": "own"}, 0.9),
        ({"length_m": -1.0}, 0.9),
    ],
)
def test_bad_input_raises(kwargs: dict[str, object], target: float) -> None:
    base = {"p": 0.1, "q": 0.1, "k": 5, "length_m": 500.0}
    base.update(kwargs)
    with pytest.raises(InputError):
        plan(PlanInputs(**base), target)  # type: ignore[arg-type]


def test_bad_max_m_and_objective() -> None:
    inputs = PlanInputs(p=0.1, q=0.1, k=5, length_m=500.0)
    with pytest.raises(InputError):
        plan(inputs, 0.9, max_m=0)
    with pytest.raises(InputError):
        plan(inputs, 0.9, objective="cheapest")


def test_comparison_size() -> None:
    assert comparison_size(5, "random") == 3
    assert comparison_size(5, "optimistic") == 4
    assert comparison_size(6, "optimistic") == 5
    assert comparison_size(1, "optimistic") is None
    assert comparison_size(2, "random") == 1


# ------------------------------------------------------------------- from a scenario
def test_inputs_from_grid_scenario() -> None:
    scenario = load_scenario(SCENARIOS / "grid10.yaml")
    inputs = inputs_from_scenario(scenario)
    assert (inputs.p, inputs.q) == (scenario.errors.recognition, scenario.errors.advice)
    assert inputs.k == scenario.mission.segments
    # every node a landmark, 100 m apart: a k-hop shortest path is k legs of 100 m
    assert inputs.length_m == pytest.approx(100.0 * inputs.k)
    assert inputs.tie == scenario.decision.tie_break
    assert inputs.speed_mps == scenario.swarm.speed_mps
    longer = inputs_from_scenario(replace_dotted(scenario, {"mission.segments": 9}))
    assert (longer.k, longer.length_m) == (9, pytest.approx(900.0))


def test_java_model_and_tie_policies_without_closed_form_are_refused() -> None:
    java = load_scenario(SCENARIOS / "java-grid10.yaml")
    with pytest.raises(InputError, match="paper"):
        inputs_from_scenario(java, length_m=1.0)
    own = replace_dotted(load_scenario(SCENARIOS / "grid10.yaml"), {"decision.tie_break": "own"})
    with pytest.raises(InputError, match="tie"):
        inputs_from_scenario(own)
    assert inputs_from_scenario(own, tie="random").tie == "random"


def test_verify_agrees_with_theory_on_ideal_radio() -> None:
    scenario = replace_dotted(
        load_scenario(SCENARIOS / "grid10.yaml"),
        {"decision.tie_break": "random", "errors.recognition": 0.15, "errors.advice": 0.15},
    )
    inputs = inputs_from_scenario(scenario)
    result = plan(inputs, 0.8)
    assert result.m is not None
    reps = 400
    out = verify(result, scenario, reps, engine="des")
    assert result.verify is out
    assert [r["m"] for r in out["rows"]] == [result.m, result.m - 2]
    assert out["conditions"] == []
    for row in out["rows"]:
        s = row["theory"]
        sigma = math.sqrt(s * (1 - s) / reps)
        assert abs(row["gap"]) < 4.5 * sigma, row
        assert row["ci95"][0] <= row["success"] <= row["ci95"][1]


def test_verify_refuses_mismatched_ties() -> None:
    scenario = load_scenario(SCENARIOS / "grid10.yaml")  # optimistic
    result = plan(inputs_from_scenario(scenario, tie="pessimistic"), 0.8)
    with pytest.raises(InputError, match="ties"):
        verify(result, scenario, 10)
