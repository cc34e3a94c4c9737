"""Byzantine MAVs (``swarm.byzantine``) in both engines against the exact binary theory.

With ``q = 0`` and one segment a replication succeeds iff its recognition vote is correct,
i.e. (optimistic ties) iff at least ``ceil(m/2)`` of the ``m - f`` honest MAVs are correct:
:func:`mavsim.theory_beyond.byzantine_majority_success`. Fixed seeds; the tolerance is
``Z`` standard errors of the theoretical binomial rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_within_se, grid_paper_scenario, success_majority_rate

from mavsim import theory
from mavsim.analysis import theory_for
from mavsim.cli import main
from mavsim.errors import EngineError
from mavsim.scenario import Scenario, replace_dotted
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.theory_beyond import byzantine_majority_success, byzantine_plan_success

Z = 4.5
N = {"des": 2500, "fast": 20000}


def byzantine(
    m: int, f: int, p: float, q: float, k: int, strategy: str = "collude", tie: str = "optimistic"
) -> Scenario:
    sc = grid_paper_scenario(m, p, q, k, seed=20261216, tie=tie)
    return replace_dotted(sc, {"swarm.byzantine": f, "byzantine.strategy": strategy})


def success_rate(sc: Scenario, engine: str) -> tuple[float, int]:
    return success_majority_rate(sc, engine, N[engine]), N[engine]


def within(observed: float, expected: float, n: int, what: str) -> None:
    assert_within_se(observed, expected, n, what, Z)


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize(
    ("m", "f", "p", "strategy", "tie"),
    [
        (5, 1, 0.15, "collude", "optimistic"),
        (6, 2, 0.15, "random", "random"),
        (7, 3, 0.05, "collude", "optimistic"),
    ],
)
def test_vote_matches_byzantine_theory(
    engine: str, m: int, f: int, p: float, strategy: str, tie: str
) -> None:
    sc = byzantine(m, f, p, 0.0, 1, strategy, tie)
    expected = float(byzantine_majority_success(m, f, p, tie))
    rate, n = success_rate(sc, engine)
    within(rate, expected, n, f"{engine} m={m} f={f} p={p}")
    # an honest swarm's theory would fail the same check: the liars are simulated
    honest = 1.0 - float(theory.majority_error(m, p, tie))
    assert abs(honest - expected) > Z * math.sqrt(expected * (1 - expected) / n)


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_plan_success_and_honest_readings(engine: str) -> None:
    m, f, p, q, k = 7, 2, 0.1, 0.1, 3
    sc = byzantine(m, f, p, q, k)
    res = simulate(sc, range(N[engine]), engine=engine, prepared=prepare(sc))
    rate = float(np.mean([r.success_majority for r in res.records]))
    within(rate, float(byzantine_plan_success(k, m, f, p, q)), len(res.records), "plan")
    # the reading counters are the honest MAVs': their error rate stays p
    wrong = sum(r.recognition_readings_wrong for r in res.records)
    total = sum(r.recognition_readings for r in res.records)
    assert total > 0
    # each honest reading errs independently of everything before it (a martingale)
    assert abs(wrong / total - p) <= Z * math.sqrt(p * (1 - p) / total)


def test_summary_theory_uses_byzantine() -> None:
    m, f, p, q, k = 7, 2, 0.1, 0.05, 4
    th = theory_for(byzantine(m, f, p, q, k))
    assert th["mission_success"] == pytest.approx(float(byzantine_plan_success(k, m, f, p, q)))
    assert th["mission_success"] < float(theory.plan_success(k, m, p, q)) - 0.02
    # with correlated errors too there is no closed form: no theory value is printed
    both = replace_dotted(byzantine(m, f, p, q, k), {"errors.correlation": 0.2})
    assert theory_for(both)["mission_success"] is None


def test_neighbours_run_in_des_and_fast_refuses() -> None:
    sc = replace_dotted(
        byzantine(5, 2, 0.1, 0.1, 2, "random"), {"errors.alternatives": "neighbours"}
    )
    res = simulate(sc, range(50), engine="des")
    assert len(res.records) == 50
    with pytest.raises(EngineError, match=r"swarm\.byzantine"):
        simulate(sc, range(5), engine="fast")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("swarm:\n  size: 3\n  byzantine: 4\n", "swarm.byzantine: 4 Byzantine MAVs in a swarm"),
        ("byzantine:\n  strategy: liar\n", "byzantine.strategy: 'liar' is not a valid choice"),
        (
            "model: mavsim-java\nswarm:\n  byzantine: 1\n",
            "swarm.byzantine: Byzantine MAVs are simulated by model paper only",
        ),
    ],
)
def test_bad_byzantine_is_exit_2(tmp_path, capsys, text: str, message: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert message in out
    assert "Traceback" not in out
