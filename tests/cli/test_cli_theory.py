"""Tests of `mavsim theory` through the real entry point."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys

import pytest
from conftest import REPO

from mavsim import theory
from mavsim.cli import main


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["theory", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_default_table_is_m1_to_7_by_three_p(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(capsys)
    assert code == 0
    assert err == ""
    lines = out.strip().splitlines()
    assert lines[0].split() == ["m", "p", "majority_error", "fractional_gain"]
    assert len(lines) == 1 + 7 * 3
    # m = 3, p = 0.1: p_3 = 0.028, gain 1.08
    assert lines[7].split() == ["3", "0.1", "0.028", "1.08"]


def test_json_rows_have_exactly_the_columns(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "--m", "1-21:2", "--p", "0.2,0.3", "--k", "10", "--format", "json"
    )
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 11 * 2
    for row in rows:
        assert list(row) == ["m", "p", "majority_error", "fractional_gain", "plan_success"]
        m, p = row["m"], row["p"]
        assert m % 2 == 1
        assert row["majority_error"] == pytest.approx(theory.majority_error(m, p), rel=1e-12)
        assert row["plan_success"] == pytest.approx(theory.plan_success(10, m, p, p), rel=1e-12)


def test_q_adds_a_column_and_crosses_rows(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys,
        "--m",
        "3,4",
        "--p",
        "0.2",
        "--q",
        "0.1,0.3",
        "--k",
        "5",
        "--tie",
        "random",
        "--format",
        "json",
    )
    assert code == 0
    rows = json.loads(out)
    assert [(r["m"], r["q"]) for r in rows] == [(3, 0.1), (3, 0.3), (4, 0.1), (4, 0.3)]
    for r in rows:
        expect = theory.plan_success(5, r["m"], 0.2, r["q"], "random")
        assert r["plan_success"] == pytest.approx(expect, rel=1e-12)
    # random ties: an even swarm is no better than the odd one below it
    assert rows[0]["plan_success"] == pytest.approx(rows[2]["plan_success"], rel=1e-12)


def test_optimum_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "--table", "optimum", "--m", "1-5", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert [r["m"] for r in rows] == [1, 2, 3, 4, 5]
    assert list(rows[0]) == ["m", "p_opt", "gain_opt", "majority_error_at_opt"]
    assert rows[0]["p_opt"] is None  # m = 1: the gain is constant
    assert rows[2]["p_opt"] == pytest.approx(0.25, abs=1e-9)
    assert rows[3]["p_opt"] == pytest.approx((1 + math.sqrt(10)) / 9, abs=1e-9)
    assert rows[4]["gain_opt"] == pytest.approx(1.1978, abs=5e-5)


def test_clt_table_csv(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "--table", "clt", "--m", "5,51", "--p", "0.3", "--format", "csv"
    )
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    assert list(rows[0]) == [
        "m",
        "p",
        "majority_error",
        "clt_majority_error",
        "abs_error",
        "rel_error",
    ]
    for r in rows:
        exact, approx = float(r["majority_error"]), float(r["clt_majority_error"])
        assert exact == pytest.approx(theory.majority_error(int(r["m"]), 0.3), rel=1e-12)
        assert float(r["abs_error"]) == pytest.approx(abs(approx - exact), rel=1e-12)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--p", "1.5"], "--p"),
        (["--p", "-0.1"], "--p"),
        (["--m", "0"], "--m"),
        (["--m", "x"], "--m"),
        (["--k", "0"], "--k"),
        (["--q", "0.1"], "--k"),
        (["--k", "3", "--q", "2"], "--q"),
        (["--table", "clt", "--tie", "random"], "optimistic"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert needle in err
    assert "Traceback" not in err


def test_help_shows_an_example(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["theory", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "mavsim theory --m 1-7" in out
    assert "--table" in out


def test_python_dash_m_subprocess() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mavsim", "theory", "--m", "5", "--p", "0.1", "--format", "json"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert rows == [
        {
            "m": 5,
            "p": 0.1,
            "majority_error": pytest.approx(0.00856, rel=1e-12),
            "fractional_gain": pytest.approx(0.99144 / 0.9, rel=1e-12),
        }
    ]
    bad = subprocess.run(
        [sys.executable, "-m", "mavsim", "theory", "--p", "2"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr
