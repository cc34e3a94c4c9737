"""Radio energy with errors: the fast engine agrees with the DES, both with the closed form.

Under ``abort`` a swarm that errs stops, so the number of vote windows a MAV takes part in
is random; with the ideal radio each window costs it ``send_j + (m - 1) receive_j``. The
closed form is the expected number of windows (``mavsim.analysis.energy_theory_j`` with
zero legs) times that cost. Seeds are fixed; tolerances are z standard errors of the
sample means, z = 4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from mavsim.analysis import decision_errors, energy_theory_j
from mavsim.scenario import replace_dotted
from mavsim.sim import simulate
from tests.conftest import grid_paper_scenario

M, K, N = 5, 5, 400
SEND_J, RECEIVE_J = 1.0, 0.5
Z = 4.0


@pytest.fixture(scope="module")
def runs() -> dict[str, np.ndarray]:
    """Per engine, the swarm's radio energy of each replication (J)."""
    sc = replace_dotted(
        grid_paper_scenario(M, 0.2, 0.2, K, seed=515),
        {"energy.radio.send_j": SEND_J, "energy.radio.receive_j": RECEIVE_J},
    )
    out: dict[str, np.ndarray] = {}
    for engine in ("des", "fast"):
        res = simulate(sc, range(N), engine=engine)
        assert res.engine == engine
        out[engine] = np.array([r.energy_radio_j_per_mav * M for r in res.records])
        theory = {r.energy_radio_j_per_mav_theory for r in res.records}
        out[f"{engine}-theory"] = np.array(sorted(theory))
    return out


def expected_per_mav_j() -> float:
    sc = grid_paper_scenario(M, 0.2, 0.2, K)
    errs = decision_errors(sc)
    assert errs is not None
    return energy_theory_j([0.0] * K, SEND_J + (M - 1) * RECEIVE_J, *errs)


def test_each_engine_matches_the_closed_form(runs: dict[str, np.ndarray]) -> None:
    theory = expected_per_mav_j()
    for engine in ("des", "fast"):
        per_mav = runs[engine] / M
        se = per_mav.std(ddof=1) / math.sqrt(N)
        assert se > 0  # errors make the count random: the test can fail
        assert abs(per_mav.mean() - theory) <= Z * se, (engine, per_mav.mean(), theory, se)
        # the record's theory column is that closed form, for every replication
        assert runs[f"{engine}-theory"] == pytest.approx([theory])


def test_fast_and_des_agree_in_distribution(runs: dict[str, np.ndarray]) -> None:
    des, fast = runs["des"], runs["fast"]
    se = math.sqrt(des.var(ddof=1) / N + fast.var(ddof=1) / N)
    assert abs(des.mean() - fast.mean()) <= Z * se
    # the whole distribution: each value is a whole number of windows of the swarm
    window_j = M * SEND_J + M * (M - 1) * RECEIVE_J
    for values in (des, fast):
        assert np.allclose(values / window_j, np.round(values / window_j))
    cats = sorted(set(np.round(des / window_j)) | set(np.round(fast / window_j)))
    table = np.array(
        [[int(np.sum(np.round(v / window_j) == c)) for c in cats] for v in (des, fast)]
    )
    table = table[:, table.sum(axis=0) >= 5]  # chi-square needs populated cells
    assert table.shape[1] >= 2
    _, p_value, _, _ = stats.chi2_contingency(table)
    assert p_value > 1e-3, (table, p_value)
