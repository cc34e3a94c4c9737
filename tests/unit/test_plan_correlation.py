"""``mavsim plan`` with correlated errors: beta-binomial votes, checked by brute force.

With ``errors.correlation`` rho > 0 each decision's number of wrong MAVs is beta-binomial
(docs/theory.md); the planner's success must be that closed form, its answer must grow
with rho, a target above what odd swarms can reach must be called so, and ``--verify``
must simulate the same thing. The planner's messages print numbers through mavsim.fmt.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import SCENARIOS, assert_within_se

from mavsim import plan as planner
from mavsim import theory
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.fmt import format_number
from mavsim.scenario import load_scenario

TIE_RIGHT = {"optimistic": 1.0, "random": 0.5, "pessimistic": 0.0}


def brute_vote_success(m: int, p: float, rho: float, tie: str) -> float:
    """P[the majority of m is right], summing the beta-binomial pmf in its Beta form.

    P[W = w] = C(m, w) B(w + a, m - w + b) / B(a, b), a = p t, b = (1 - p) t, t = 1/rho - 1:
    the textbook form, not the library's product form.
    """
    t = 1.0 / rho - 1.0
    a, b = p * t, (1.0 - p) * t

    def log_beta(x: float, y: float) -> float:
        return math.lgamma(x) + math.lgamma(y) - math.lgamma(x + y)

    total = 0.0
    for w in range(m + 1):  # w wrong MAVs
        pmf = math.comb(m, w) * math.exp(log_beta(w + a, m - w + b) - log_beta(a, b))
        if 2 * w < m:
            total += pmf
        elif 2 * w == m:
            total += TIE_RIGHT[tie] * pmf
    return total


def brute_plan_success(
    m: int, k: int, p: float, q: float, rho: float, tie: str, scope: str = "per_mav"
) -> float:
    """((1 - p_m)(1 - q_m))^k from :func:`brute_vote_success` (q_m = q for shared advice)."""
    s_p = brute_vote_success(m, p, rho, tie)
    s_q = 1.0 - q if scope == "shared" else brute_vote_success(m, q, rho, tie)
    return float((s_p * s_q) ** k)


def _brute(m: int, inputs: planner.PlanInputs) -> float:
    return brute_plan_success(
        m, inputs.k, inputs.p, inputs.q, inputs.correlation, inputs.tie, inputs.advice_scope
    )


def _inputs(rho: float, **kw: object) -> planner.PlanInputs:
    base: dict[str, object] = {"p": 0.1, "q": 0.15, "k": 10, "length_m": 1000.0}
    if rho:
        base["correlation"] = rho
    return planner.PlanInputs(**(base | kw))  # type: ignore[arg-type]


@pytest.mark.parametrize("tie", ["optimistic", "random", "pessimistic"])
@pytest.mark.parametrize("scope", ["per_mav", "shared"])
@pytest.mark.parametrize("rho", [0.02, 0.3, 0.9])
def test_plan_success_is_the_beta_binomial_closed_form(tie: str, scope: str, rho: float) -> None:
    inputs = _inputs(rho, tie=tie, advice_scope=scope)
    table = planner.plan_table(inputs, 14)
    brute = [_brute(m, inputs) for m in range(1, 15)]
    np.testing.assert_allclose([r.success for r in table], brute, rtol=1e-10, atol=0)
    # and it is not the independent form: correlation costs odd swarms (p, q < 1/2)
    independent = planner.plan_table(replace(inputs, correlation=0.0), 14)
    for m in range(3, 15, 2):
        assert table[m - 1].success < independent[m - 1].success


def test_the_chosen_size_rises_with_the_correlation(capsys: pytest.CaptureFixture[str]) -> None:
    """mavsim plan --set errors.correlation=rho: the smallest m that reaches the target."""
    argv = ["plan", "--p", "0.1", "--q", "0.1", "--k", "10", "--target", "0.9"]
    chosen = []
    for rho in [0.0, 0.01, 0.02, 0.05, 0.1]:
        assert main([*argv, "--set", f"errors.correlation={rho}", "--format", "json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["feasible"]
        m = data["m"]
        if rho > 0:  # the smallest size that reaches the target, by brute force
            assert brute_plan_success(m, 10, 0.1, 0.1, rho, "optimistic") >= 0.9
            assert all(
                brute_plan_success(n, 10, 0.1, 0.1, rho, "optimistic") < 0.9 for n in range(1, m)
            )
            assert any("beta-binomial" in note for note in data["notes"])
        chosen.append(m)
    assert chosen == sorted(chosen)
    assert chosen == [4, 4, 6, 8, 28]


def test_a_target_above_the_correlation_floor_is_out_of_reach_for_odd_swarms() -> None:
    inputs = _inputs(0.2, q=0.1)
    limit = planner.odd_success_limit(inputs)
    # odd swarms rise toward the limit from below
    odd = [float(planner._success(inputs, m)) for m in (1, 11, 101, 1001, 20001)]
    assert odd == sorted(odd)
    assert odd[-1] < limit
    assert limit - odd[-1] < 1e-3
    result = planner.plan(inputs, 0.9)
    assert not result.feasible
    best = max(result.table, key=lambda r: (r.success, -r.m))
    assert result.reason == (
        "with errors.correlation = 0.2 every vote still errs with the floor P[pi > 1/2]: "
        f"odd swarms, however large, succeed less often than {format_number(limit)}; the "
        f"best success is {format_number(best.success)} at m = {best.m}, below the target 0.9"
    )
    assert planner.smallest_odd_reaching(inputs, 0.9) is None
    # a target below the limit is reachable by a large enough odd swarm
    needed = planner.smallest_odd_reaching(inputs, limit - 0.01)
    assert needed is not None
    assert float(planner._success(inputs, needed)) >= limit - 0.01
    assert float(planner._success(inputs, needed - 2)) < limit - 0.01


def test_byzantine_mavs_keep_the_independent_form_and_say_so() -> None:
    inputs = _inputs(0.3, byzantine=1)
    result = planner.plan(inputs, 0.5)
    no_rho = planner.plan(replace(inputs, correlation=0.0), 0.5)
    assert [r.success for r in result.table] == [r.success for r in no_rho.table]
    assert any("no joint closed form" in n for n in result.notes)


def test_a_correlation_outside_0_1_is_refused() -> None:
    with pytest.raises(InputError, match=r"errors\.correlation: 1\.5 is not a correlation"):
        _inputs(1.5)


# ------------------------------------------------------------------ the messages' numbers
def test_the_battery_message_prints_numbers_as_every_text_output_does() -> None:
    inputs = _inputs(0.0, battery_j=1000.0)
    flight, hover = planner.mission_energy_j(inputs)
    result = planner.plan(inputs, 0.9)
    assert result.reason == (
        f"each MAV needs {format_number(flight + hover, 'quantity')} J for the whole mission "
        f"(flight {format_number(flight, 'quantity')} J + hover "
        f"{format_number(hover, 'quantity')} J), more than swarm.battery_j = 1,000 J; no "
        "swarm size can fly it"
    )
    assert "46,554 J for the whole mission (flight 42,128 J + hover 4,426 J)" in result.reason


def test_the_too_small_max_m_message_prints_the_success_as_a_rate() -> None:
    inputs = _inputs(0.0, q=0.1)
    result = planner.plan(inputs, 0.95, max_m=3)
    best = result.row(2).success  # optimistic ties: m = 2 beats m = 3
    assert format_number(best) == "0.8179"
    assert result.reason == (
        "no swarm of up to 3 MAVs reaches the target: the best success is 0.8179 at m = 2, "
        "below the target 0.95; an odd swarm of m = 9 reaches it (raise max_m)"
    )


# ------------------------------------------------------------------ from a scenario, verify
def test_from_a_scenario_the_plan_takes_the_correlation_and_agrees_with_the_summaries() -> None:
    from mavsim.analysis import theory_for
    from mavsim.scenario import replace_dotted

    scn = load_scenario(SCENARIOS / "grid10.yaml", ["errors.correlation=0.3"])
    inputs = planner.inputs_from_scenario(scn)
    assert inputs.correlation == 0.3
    assert not any("not in the planner's closed forms" in n for n in inputs.notes)
    result = planner.plan(inputs, 0.5)
    for m in (1, 3, 4, 7):
        cell = replace_dotted(scn, {"swarm.size": m})
        assert result.row(m).success == pytest.approx(
            theory_for(cell)["mission_success"], rel=1e-12
        )


def test_verify_simulates_the_correlated_plan() -> None:
    """Simulated success lies within 4 standard errors of the correlated closed form, and
    the independent one (what the planner used before) is far outside."""
    reps = 2000
    overrides = ["errors.correlation=0.3", "decision.tie_break=random"]
    scn = load_scenario(SCENARIOS / "grid10.yaml", overrides)
    result = planner.plan(planner.inputs_from_scenario(scn), 0.5)
    assert result.m == 5  # independent errors: m = 3 would do (0.7528)
    out = planner.verify(result, scn, reps, engine="fast")
    assert [row["m"] for row in out["rows"]] == [5, 3]
    for row in out["rows"]:
        m = row["m"]
        assert row["theory"] == pytest.approx(brute_plan_success(m, 5, 0.1, 0.1, 0.3, "random"))
        assert_within_se(row["success"], row["theory"], reps, f"m = {m}", z=4.0)
        wrong = float(theory.plan_success(5, m, 0.1, 0.1, "random"))
        se = math.sqrt(wrong * (1.0 - wrong) / reps)
        assert abs(row["success"] - wrong) > 10 * se


def test_verify_refuses_a_scenario_with_another_correlation() -> None:
    scn = load_scenario(SCENARIOS / "grid10.yaml", ["errors.correlation=0.3"])
    result = planner.plan(planner.inputs_from_scenario(scn), 0.45)
    other = load_scenario(SCENARIOS / "grid10.yaml")
    with pytest.raises(InputError, match=r"errors\.correlation = 0\.3 but the scenario"):
        planner.verify(result, other, 10, engine="fast")


def test_the_cli_plans_with_correlation_set(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--p", "0.1", "--q", "0.1", "--k", "10", "--target", "0.9"]
    assert main([*argv, "--set", "errors.correlation=0.05", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["m"] == 8
    assert data["inputs"]["correlation"] == 0.05
    assert main([*argv, "--set", "errors.correlation=0.05"]) == 0
    text = capsys.readouterr().out
    assert "ties optimistic, correlation rho = 0.05" in text
    assert "answer: m = 8 " in text
