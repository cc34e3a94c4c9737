"""Statistical validation of the ``paper`` model (DES engine) against exact theory.

Every test uses fixed seeds and compares a simulated rate with its closed form within
4.5 standard errors of the theoretical binomial rate (``Z`` below), so a correct engine
fails about once in 150,000 comparisons and an engine off by a few standard errors fails
reliably. Sample sizes are chosen so that the default tier stays short; the exhaustive grid
(more swarm sizes, a second pair of error rates, more replications) is ``slow``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SCENARIOS, effective_counts
from scipy import stats

from mavsim import theory
from mavsim.records import REPLICATIONS_FILE, write_run
from mavsim.scenario import Scenario, load_scenario, replace_dotted
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare

Z = 4.5
SIZES = (1, 2, 3, 4, 5, 7, 10)


def base(**over: Any) -> Scenario:
    """grid10 (ideal radio, binary, per-MAV advice, optimistic ties, abort), overridden."""
    s = load_scenario(SCENARIOS / "grid10.yaml")
    return replace_dotted(s, over) if over else s


def run(s: Scenario, reps: int) -> list[Any]:
    return simulate(s, range(reps), engine="des").records


def assert_rate(k: int, n: int, expected: float, what: str) -> None:
    """Observed k/n within Z binomial standard errors of `expected`."""
    assert n > 0, f"{what}: no trials"
    se = math.sqrt(max(expected * (1.0 - expected), 1e-12) / n)
    observed = k / n
    assert abs(observed - expected) <= Z * se + 1e-12, (
        f"{what}: observed {observed:.5f} ({k}/{n}), theory {expected:.5f}, "
        f"{abs(observed - expected) / se:.1f} standard errors"
    )


def decision_rates(records: list[Any]) -> tuple[float, float, float, float]:
    """Recognition and advice (wrong, trials), in effective independent trials."""
    rw, rn = effective_counts(records, "recognition_wrong", "recognition_decisions")
    aw, an = effective_counts(records, "advice_wrong", "advice_decisions")
    return rw, rn, aw, an


def check_decision_errors(m: int, p: float, q: float, reps: int, tie: str = "optimistic") -> None:
    s = base(
        **{
            "swarm.size": m,
            "errors.recognition": p,
            "errors.advice": q,
            "decision.tie_break": tie,
            # one plan for all replications: decisions stay independent Bernoulli trials
            # and the run skips re-planning (the per-replication plans are tested below)
            "mission.per_replication": False,
        }
    )
    records = run(s, reps)
    rw, rn, aw, an = decision_rates(records)
    assert_rate(rw, rn, theory.majority_error(m, p, tie), f"recognition m={m} p={p} {tie}")
    assert_rate(aw, an, theory.majority_error(m, q, tie), f"advice m={m} q={q} {tie}")
    # individual readings are wrong at the raw rates
    assert_rate(
        sum(r.recognition_readings_wrong for r in records),
        sum(r.recognition_readings for r in records),
        p,
        "recognition readings",
    )
    assert_rate(
        sum(r.advice_readings_wrong for r in records),
        sum(r.advice_readings for r in records),
        q,
        "advice readings",
    )


@pytest.mark.parametrize("m", SIZES)
def test_decision_errors_equal_pm_qm(m: int) -> None:
    check_decision_errors(m, 0.2, 0.1, reps=1200)


@pytest.mark.slow
@pytest.mark.parametrize("m", [*SIZES, 6, 9, 15, 21])
@pytest.mark.parametrize(("p", "q"), [(0.2, 0.1), (0.35, 0.25)])
def test_decision_errors_equal_pm_qm_exhaustive(m: int, p: float, q: float) -> None:
    check_decision_errors(m, p, q, reps=6000)


@pytest.mark.parametrize("m", [1, 3, 4, 5])
def test_mission_success_equals_plan_success(m: int) -> None:
    # per-replication plans from the mission stream, k = 5 segments
    p, q = 0.15, 0.1
    s = base(**{"swarm.size": m, "errors.recognition": p, "errors.advice": q})
    records = run(s, 1000)
    assert all(r.segments == 5 for r in records)
    for r in records:  # binary, ideal radio: the swarm never splits
        assert r.success_all == r.success_any == r.success_majority
        assert r.splits == 0
    ok = sum(r.success_majority for r in records)
    assert_rate(ok, len(records), theory.plan_success(5, m, p, q), f"mission m={m}")


@pytest.mark.parametrize("m", [2, 4])
def test_random_ties_make_even_m_behave_like_m_minus_1(m: int) -> None:
    p, q = 0.3, 0.2
    check_decision_errors(m, p, q, reps=1500, tie="random")
    # the same numbers as the odd swarm one smaller, and not the optimistic ones
    assert theory.majority_error(m, p, "random") == pytest.approx(theory.majority_error(m - 1, p))
    assert theory.majority_error(m, p, "optimistic") < theory.majority_error(m - 1, p) - 0.05


def _alone_probabilities(m: int, s: float) -> dict[str, float]:
    """Success rates of m MAVs that each succeed independently with probability s."""
    need = (m + 1) // 2
    return {
        "success_all": s**m,
        "success_any": 1.0 - (1.0 - s) ** m,
        "success_majority": float(stats.binom.sf(need - 1, m, s)),
    }


@pytest.mark.parametrize(
    "radio",
    [
        {"radio.model": "disk", "radio.range_m": 1.0},  # shorter than the 2 m spacing
        {"radio.loss": 1.0},
    ],
    ids=["disk-range-below-spacing", "loss-1"],
)
def test_isolated_mavs_decide_alone(radio: dict[str, Any]) -> None:
    # No vote is heard: every MAV follows its own readings (error p, q each), so each
    # flies the k-segment plan correctly with s = ((1-p)(1-q))^k, independently.
    m, p, q, k = 5, 0.2, 0.1, 2
    s = base(
        **{
            "swarm.size": m,
            "errors.recognition": p,
            "errors.advice": q,
            "mission.segments": k,
            "mission.per_replication": False,
            **radio,
        }
    )
    records = run(s, 2000)
    assert all(r.messages_delivered == 0 for r in records)
    single = ((1 - p) * (1 - q)) ** k
    for key, expected in _alone_probabilities(m, single).items():
        assert_rate(sum(getattr(r, key) for r in records), len(records), expected, key)
    # The decision error rates are a lone MAV's: p and q (docs/model.md 3.5 validation).
    rw, rn, aw, an = decision_rates(records)
    assert_rate(rw, rn, p, "recognition decision error, MAVs alone")
    assert_rate(aw, an, q, "advice decision error, MAVs alone")
    # far below what voting achieves with the same errors
    assert single**m < theory.plan_success(k, m, p, q) - 0.5


def test_error_rises_monotonically_with_loss() -> None:
    # The fraction of MAVs lost (abort: each wrong decision loses its MAVs) goes from the
    # voting swarm's 1 - plan_success at loss 0 to the lone MAV's 1 - s at loss 1.
    m, p, q, k = 5, 0.2, 0.2, 2
    reps = 2000
    losses = (0.0, 0.2, 0.4, 1.0)
    means, ses = [], []
    for loss in losses:
        s = base(
            **{
                "swarm.size": m,
                "errors.recognition": p,
                "errors.advice": q,
                "mission.segments": k,
                "mission.per_replication": False,
                "radio.loss": loss,
            }
        )
        lost = np.array([r.mavs_lost / m for r in run(s, reps)])
        means.append(float(lost.mean()))
        ses.append(float(lost.std(ddof=1)) / math.sqrt(reps))
    ends = (1.0 - theory.plan_success(k, m, p, q), 1.0 - ((1 - p) * (1 - q)) ** k)
    assert abs(means[0] - ends[0]) <= Z * ses[0]
    assert abs(means[-1] - ends[1]) <= Z * ses[-1]
    for i in range(len(losses) - 1):
        gap = means[i + 1] - means[i]
        se = math.hypot(ses[i], ses[i + 1])
        assert gap > 3.0 * se, (
            f"MAVs lost {means[i]:.3f} at loss {losses[i]} vs {means[i + 1]:.3f} at "
            f"loss {losses[i + 1]}"
        )


@pytest.mark.parametrize("m", [1, 5, 10])
def test_shared_advice_error_stays_q(m: int) -> None:
    p, q = 0.1, 0.2
    s = base(
        **{
            "swarm.size": m,
            "errors.recognition": p,
            "errors.advice": q,
            "errors.advice_scope": "shared",
            "mission.per_replication": False,
        }
    )
    records = run(s, 1200)
    rw, rn, aw, an = decision_rates(records)
    assert_rate(aw, an, q, f"shared advice m={m}")
    assert_rate(rw, rn, theory.majority_error(m, p), f"recognition m={m}")


@pytest.mark.parametrize(("m", "q", "retries"), [(1, 0.3, 2), (3, 0.4, 1)])
def test_backtrack_success_is_exact(m: int, q: float, retries: int) -> None:
    # Perfect recognition reveals every wrong advice; a segment fails only after
    # 1 + max_retries wrong advice votes in a row: success = (1 - q_m^(R+1))^k.
    k = 3
    s = base(
        **{
            "swarm.size": m,
            "errors.recognition": 0.0,
            "errors.advice": q,
            "mission.segments": k,
            "mission.per_replication": False,
            "decision.on_error": "backtrack",
            "decision.max_retries": retries,
        }
    )
    records = run(s, 2000)
    q_m = theory.majority_error(m, q)
    expected = (1.0 - q_m ** (retries + 1)) ** k
    assert_rate(sum(r.success_all for r in records), len(records), expected, "backtrack")
    assert expected > theory.plan_success(k, m, 0.0, q) + 0.2  # backtracking pays


def _write(tmp: Path, name: str, s: Scenario) -> bytes:
    res = simulate(s, range(40), engine="des")
    from mavsim.analysis import summarize

    out = write_run(tmp / name, res, s, summarize(res.records, s))
    return (out / REPLICATIONS_FILE).read_bytes()


def test_same_seed_gives_byte_identical_replications(tmp_path: Path) -> None:
    s = base(**{"errors.recognition": 0.3, "errors.advice": 0.3, "radio.loss": 0.2})
    assert _write(tmp_path, "a", s) == _write(tmp_path, "b", s)
    other = replace_dotted(s, {"run.seed": s.run.seed + 1})
    assert _write(tmp_path, "c", other) != _write(tmp_path, "a", s)


def test_prepared_reuse_does_not_change_results() -> None:
    s = base(**{"errors.recognition": 0.3})
    p = prepare(s)
    assert simulate(s, range(10), engine="des", prepared=p).records == run(s, 10)
