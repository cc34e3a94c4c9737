"""Byzantine MAVs in the planner and the theory tables (``mavsim plan --byzantine``,
``mavsim theory --table byzantine``), checked against brute-force enumeration."""

from __future__ import annotations

import json
import math

import pytest

from mavsim.cli import main
from mavsim.plan import PlanInputs, plan_table
from mavsim.tolerance import BYZANTINE_COLUMNS, byzantine_table


def brute_error(m: int, f: int, p: float) -> float:
    """Optimistic-tie binary majority error with f liars, by enumerating honest errors."""
    n = m - f
    err = 0.0
    for w in range(n + 1):
        wrong_votes = w + f
        if wrong_votes > m - wrong_votes:  # a strict wrong majority (ties count as right)
            err += math.comb(n, w) * p**w * (1 - p) ** (n - w)
    return err


@pytest.mark.parametrize("tie", ["optimistic"])
def test_table_matches_enumeration(tie: str) -> None:
    target = 0.02
    rows = byzantine_table(range(1, 12), [0.03, 0.1, 0.2], target, tie)
    assert len(rows) == 33
    for row in rows:
        assert list(row) == list(BYZANTINE_COLUMNS)
        m, p = row["m"], row["p"]
        errors = [brute_error(m, f, p) for f in range(m + 1)]
        ok = [f for f in range(m + 1) if errors[f] <= target]
        expected = max(ok) if ok else None
        assert row["max_byzantine"] == expected, row
        if expected is not None:
            assert row["majority_error_at_max"] == pytest.approx(errors[expected], abs=1e-12)
        nxt = (expected + 1) if expected is not None else 0
        if nxt <= m:
            assert row["majority_error_one_more"] == pytest.approx(errors[nxt], abs=1e-12)
            assert row["majority_error_one_more"] > target


def test_plan_table_with_liars_matches_enumeration() -> None:
    p, q, k, f = 0.1, 0.05, 4, 2
    rows = plan_table(PlanInputs(p=p, q=q, k=k, length_m=400.0, byzantine=f), 9)
    for row in rows:
        m = row.m
        if m <= f:
            assert row.success == 0.0
            continue
        expected = ((1 - brute_error(m, f, p)) * (1 - brute_error(m, f, q))) ** k
        assert row.success == pytest.approx(expected, rel=1e-12)
    honest = plan_table(PlanInputs(p=p, q=q, k=k, length_m=400.0), 9)
    assert all(a.success < b.success for a, b in zip(rows[f:], honest[f:], strict=True))


def test_plan_cli_byzantine(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--p", "0.1", "--q", "0.1", "--k", "5", "--target", "0.9", "--format"]
    assert main([*argv, "json", "--byzantine", "2"]) == 0
    liars = json.loads(capsys.readouterr().out)
    assert main([*argv, "json"]) == 0
    honest = json.loads(capsys.readouterr().out)
    assert liars["inputs"]["byzantine"] == 2
    assert liars["m"] > honest["m"]
    m = liars["m"]
    expected = ((1 - brute_error(m, 2, 0.1)) ** 2) ** 5
    assert liars["success"] == pytest.approx(expected, rel=1e-12)


def test_plan_cli_bad_byzantine_is_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        ["plan", "--p", "0.1", "--q", "0.1", "--k", "5", "--target", "0.9", "--byzantine", "-1"]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert "--byzantine -1: give a whole number" in err
    assert "Traceback" not in err


def test_theory_cli_byzantine_table(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["theory", "--table", "byzantine", "--m", "3-11:2", "--p", "0.05", "--target"]
    assert main([*argv, "0.01", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["max_byzantine"] for r in rows] == byzantine_table_f([3, 5, 7, 9, 11], 0.05, 0.01)
    assert main([*argv, "1.5"]) == 2
    assert "--target: 1.5 is not a probability" in capsys.readouterr().err
    # the default target is 0.01, and --target belongs to the byzantine table alone
    assert main([*argv[:-1], "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out) == rows
    assert main(["theory", "--table", "errors", "--target", "0.1"]) == 2
    assert "--target applies only to --table byzantine" in capsys.readouterr().err


def byzantine_table_f(ms: list[int], p: float, target: float) -> list[int | None]:
    out: list[int | None] = []
    for m in ms:
        ok = [f for f in range(m + 1) if brute_error(m, f, p) <= target]
        out.append(max(ok) if ok else None)
    return out
