"""Correlated errors (``errors.correlation``) in both engines against the beta-binomial theory.

With ``q = 0`` and one segment a replication succeeds iff its one recognition vote is
correct, so the success rate estimates ``1 - p_m(rho)``
(:func:`mavsim.theory_beyond.correlated_majority_success`) directly; with ``q > 0`` and
several segments it estimates :func:`mavsim.theory_beyond.correlated_plan_success`. Fixed
seeds; the tolerance is ``Z`` standard errors of the theoretical binomial rate, so a
correct engine fails about once in 150,000 comparisons.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_within_se, grid_paper_scenario, success_majority_rate

from mavsim import theory
from mavsim.analysis import theory_for
from mavsim.cli import main
from mavsim.models.paper.correlation import common_error_prob
from mavsim.scenario import Scenario, replace_dotted
from mavsim.theory_beyond import correlated_majority_success, correlated_plan_success

Z = 4.5
N = {"des": 2500, "fast": 20000}


def correlated(m: int, p: float, q: float, k: int, rho: float, tie: str = "random") -> Scenario:
    sc = grid_paper_scenario(m, p, q, k, seed=20261215, tie=tie)
    return replace_dotted(sc, {"errors.correlation": rho})


def success_rate(sc: Scenario, engine: str) -> tuple[float, int]:
    return success_majority_rate(sc, engine, N[engine]), N[engine]


def within(observed: float, expected: float, n: int, what: str) -> None:
    assert_within_se(observed, expected, n, what, Z)


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize(
    ("m", "p", "rho"), [(5, 0.2, 0.3), (4, 0.3, 0.25), (7, 0.1, 0.6), (3, 0.2, 1.0)]
)
def test_majority_vote_matches_beta_binomial(engine: str, m: int, p: float, rho: float) -> None:
    sc = correlated(m, p, 0.0, 1, rho)
    expected = float(correlated_majority_success(m, p, rho, "random"))
    rate, n = success_rate(sc, engine)
    within(rate, expected, n, f"{engine} m={m} p={p} rho={rho}")
    # the independent binomial would fail the same check: the test tells the two apart
    independent = 1.0 - float(theory.majority_error(m, p, "random"))
    assert abs(independent - expected) > Z * math.sqrt(expected * (1 - expected) / n)


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_plan_success_matches_theory(engine: str) -> None:
    m, p, q, k, rho = 5, 0.15, 0.1, 3, 0.25
    sc = correlated(m, p, q, k, rho, tie="optimistic")
    expected = float(correlated_plan_success(k, m, p, q, rho, "optimistic"))
    rate, n = success_rate(sc, engine)
    within(rate, expected, n, f"{engine} plan k={k}")


def test_summary_theory_uses_rho() -> None:
    """The theory printed beside the simulated numbers is the correlated closed form."""
    m, p, q, k, rho = 5, 0.2, 0.1, 4, 0.3
    th = theory_for(correlated(m, p, q, k, rho, tie="optimistic"))
    assert th["recognition_decision_error"] == pytest.approx(
        float(theory.majority_error(m, p, "optimistic", rho=rho)), rel=1e-12
    )
    assert th["advice_decision_error"] == pytest.approx(
        float(theory.majority_error(m, q, "optimistic", rho=rho)), rel=1e-12
    )
    assert th["mission_success"] == pytest.approx(
        float(correlated_plan_success(k, m, p, q, rho, "optimistic")), rel=1e-12
    )
    # rho = 0 is the independent theory, unchanged
    th0 = theory_for(correlated(m, p, q, k, 0.0, tie="optimistic"))
    assert th0["mission_success"] == pytest.approx(
        float(theory.plan_success(k, m, p, q, "optimistic")), rel=1e-12
    )
    assert th["mission_success"] < th0["mission_success"] - 0.05


@pytest.mark.parametrize(("mean", "rho"), [(0.1, 0.05), (0.3, 0.5), (0.02, 0.9)])
def test_common_error_prob_has_the_beta_moments(mean: float, rho: float) -> None:
    """pi has mean p and E[pi^2] = p^2 + rho p (1 - p): two MAVs' errors correlate by rho."""
    u = (np.arange(200_000) + 0.5) / 200_000  # midpoint rule over the quantile function
    pi = common_error_prob(mean, rho, u)
    assert pi.mean() == pytest.approx(mean, rel=2e-3)
    assert (pi**2).mean() == pytest.approx(mean**2 + rho * mean * (1 - mean), rel=5e-3)


def test_common_error_prob_limits() -> None:
    u = np.array([0.0, 0.2, 0.5, 0.99])
    assert common_error_prob(0.3, 1.0, u).tolist() == [1.0, 1.0, 0.0, 0.0]
    assert common_error_prob(0.0, 0.4, u).tolist() == [0.0] * 4
    assert common_error_prob(1.0, 0.4, u).tolist() == [1.0] * 4


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("errors:\n  correlation: 1.5\n", "errors.correlation: 1.5 is out of range"),
        (
            "model: mavsim-java\nerrors:\n  correlation: 0.3\n",
            "errors.correlation: correlated errors are simulated by model paper only",
        ),
    ],
)
def test_bad_correlation_is_exit_2(tmp_path, capsys, text: str, message: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert message in out
    assert "Traceback" not in out
