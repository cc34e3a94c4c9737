"""docs/theory.md, "How fast does correlation kill amplification": the tables are the code's.

Both tables are regenerated here from the library (``max_correlation`` and
``half_gain_correlation``) and compared with the docs cell by cell, so they cannot drift;
``mavsim theory --table correlation`` prints the same numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import markdown_table

from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.theory_beyond import correlated_gain, max_correlation
from mavsim.tolerance import (
    CORRELATION_COLUMNS,
    MAX_CORRELATION_M,
    correlation_table,
    half_gain_correlation,
)

ROOT = Path(__file__).resolve().parents[2]
SECTION = "### How fast does correlation kill amplification"
TIES = ("optimistic", "random", "pessimistic")
PS = (0.1, 0.2, 0.3)


def _section() -> str:
    text = (ROOT / "docs" / "theory.md").read_text()
    assert SECTION in text
    return text.split(SECTION)[1].split("\n### ")[0]


def _table(after: str) -> list[list[str]]:
    """Cells of the markdown table that follows the line ``after`` in the section."""
    return markdown_table(_section(), after)


def _limit_cell(m: int, p: float, tie: str) -> str:
    t = max_correlation(m, p, tie)
    return {"always": "< 1", "never": "none"}.get(t.status, f"{t.rho_max:.4f}")


def test_the_largest_useful_rho_table_is_max_correlation() -> None:
    header, *rows = _table("Largest ρ at which m MAVs still beat one")
    assert header == [
        "m",
        *(f"{tie}, p = 0.1" if i == 0 else str(p) for tie in TIES for i, p in enumerate(PS)),
    ]
    assert len(rows) >= 10
    assert {int(r[0]) for r in rows} >= {2, 3, 4, 5, 6, 8, 10, 20, 50, 51}
    for row in rows:
        m = int(row[0])
        assert row[1:] == [_limit_cell(m, p, tie) for tie in TIES for p in PS], f"m = {m}"


def test_the_half_gain_table_is_half_gain_correlation() -> None:
    header, *rows = _table("ρ at which half the gain is gone")
    assert header == ["m", "p = 0.1", "0.2", "0.3"]
    assert len(rows) >= 6
    for row in rows:
        m = int(row[0])
        documented = [float(c) for c in row[1:]]
        computed = [half_gain_correlation(m, p) for p in PS]
        np.testing.assert_allclose(documented, computed, atol=5e-5, err_msg=f"m = {m}")


HALF_GAIN_CASES = [(5, 0.1, "optimistic"), (51, 0.3, "random"), (6, 0.2, "pessimistic")]


@pytest.mark.parametrize(("m", "p", "tie"), [*HALF_GAIN_CASES, (101, 0.05, "optimistic")])
def test_half_gain_correlation_is_where_half_the_gain_is_gone(m: int, p: float, tie: str) -> None:
    rho = half_gain_correlation(m, p, tie)
    assert rho is not None
    assert 0.0 < rho < 1.0
    g0 = float(correlated_gain(m, p, 0.0, tie))
    assert float(correlated_gain(m, p, rho, tie)) - 1.0 == pytest.approx((g0 - 1.0) / 2, abs=1e-10)
    # the first such rho: the gain keeps more than half of its excess on all of [0, rho)
    before = np.linspace(0.0, rho, 400, endpoint=False)
    assert bool(np.all(np.asarray(correlated_gain(m, p, before, tie)) - 1.0 > (g0 - 1.0) / 2))


def test_three_mavs_lose_half_their_gain_at_the_same_rho_for_every_p() -> None:
    """m = 3: the excess gain is (g(0) - 1)(1 - rho)^2/(1 + rho), so rho = (5 - sqrt 17)/4."""
    rho = np.linspace(0.0, 1.0, 101)
    for p in (0.05, 0.1, 0.3, 0.45):
        g0 = float(correlated_gain(3, p, 0.0))
        excess = np.asarray(correlated_gain(3, p, rho)) - 1.0
        np.testing.assert_allclose(excess, (g0 - 1.0) * (1 - rho) ** 2 / (1 + rho), atol=1e-14)
        assert half_gain_correlation(3, p) == pytest.approx((5 - math.sqrt(17)) / 4, abs=1e-11)


def test_no_gain_no_half_gain() -> None:
    assert half_gain_correlation(1, 0.1) is None
    assert half_gain_correlation(2, 0.1, "random") is None
    assert half_gain_correlation(5, 0.6) is None  # p > 1/2: voting makes it worse


def test_the_table_and_the_command_agree(capsys: pytest.CaptureFixture[str]) -> None:
    rows = correlation_table([2, 4, 5], [0.1, 0.3], "pessimistic")
    assert [tuple(r) for r in rows] == [CORRELATION_COLUMNS] * 6
    by_key = {(r["m"], r["p"]): r for r in rows}
    assert by_key[(4, 0.1)]["status"] == "below"
    assert by_key[(4, 0.1)]["rho_max"] == max_correlation(4, 0.1, "pessimistic").rho_max
    assert by_key[(4, 0.3)]["status"] == "never"
    assert by_key[(4, 0.3)]["rho_max"] is None
    assert by_key[(5, 0.3)]["rho_half_gain"] == half_gain_correlation(5, 0.3, "pessimistic")
    argv = ["theory", "--table", "correlation", "--m", "2,4,5", "--p", "0.1,0.3"]
    assert main([*argv, "--tie", "pessimistic", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out) == rows


def test_bad_sizes_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(InputError, match=r"m: 10001 is not a swarm size of the correlation"):
        correlation_table([3, MAX_CORRELATION_M + 1], [0.1])
    assert main(["theory", "--table", "correlation", "--m", "20000"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == (
        "mavsim theory: error: --m: 20000 is too large for --table correlation; give sizes "
        "up to 10,000"
    )
    assert main(["theory", "--table", "correlation", "--k", "3"]) == 2
    assert "--k applies only to --table errors" in capsys.readouterr().err


def test_the_section_gives_the_figure_and_its_command() -> None:
    section = _section()
    assert "mavsim plot --kind correlation" in section
    assert "](figures/correlation.png)" in section
    assert (ROOT / "docs" / "figures" / "correlation.png").is_file()
    assert "python docs/figures/correlation.py" in section
