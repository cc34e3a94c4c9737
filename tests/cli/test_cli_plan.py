"""Tests of `mavsim plan` through the real entry point."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, SCENARIOS

from mavsim import theory
from mavsim.cli import main

JSON_KEYS = {
    "target",
    "objective",
    "feasible",
    "m",
    "success",
    "energy_j_per_mav",
    "energy_j_swarm",
    "energy_j_per_success",
    "table",
    "verify",
}
ROW_KEYS = [
    "m",
    "success",
    "energy_j_per_mav",
    "energy_j_swarm",
    "energy_j_per_success",
    "feasible",
]


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["plan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_without_scenario_text(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(
        capsys, "--p", "0.1", "--q", "0.1", "--k", "10", "--target", "0.95", "--tie", "random"
    )
    assert code == 0, err
    assert "answer: m = 9" in out
    assert "odd" in out
    assert "min-m" in out


def test_json_schema_and_values(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys,
        "--p",
        "0.1",
        "--q",
        "0.2",
        "--k",
        "6",
        "--target",
        "0.9",
        "--max-m",
        "40",
        "--format",
        "json",
    )
    assert code == 0
    data = json.loads(out)
    assert set(data) >= JSON_KEYS
    assert data["feasible"] is True
    assert len(data["table"]) == 40
    assert all(list(r) == ROW_KEYS for r in data["table"])
    m = data["m"]
    expect = theory.plan_success(6, m, 0.1, 0.2)
    assert data["success"] == pytest.approx(expect, rel=1e-12)
    assert theory.plan_success(6, m - 1, 0.1, 0.2) < 0.9 <= data["success"]
    assert data["energy_j_swarm"] == pytest.approx(m * data["energy_j_per_mav"], rel=1e-12)
    assert data["verify"] is None


def test_infeasible_is_an_answer_with_exit_0(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "--p", "0.6", "--q", "0.1", "--k", "3", "--target", "0.9", "--format", "json"
    )
    assert code == 0
    data = json.loads(out)
    assert data["feasible"] is False
    assert data["m"] is None
    assert "Theorem 1" in data["reason"]
    code, out, _ = run_cli(capsys, "--p", "0.6", "--q", "0.1", "--k", "3", "--target", "0.9")
    assert code == 0
    assert "infeasible" in out


def test_battery_from_set_makes_it_infeasible(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys,
        str(SCENARIOS / "grid10.yaml"),
        "--target",
        "0.9",
        "--set",
        "swarm.battery_j=5000",
        "--format",
        "json",
    )
    assert code == 0
    data = json.loads(out)
    assert data["feasible"] is False
    assert "battery" in data["reason"]


def test_scenario_csv_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys,
        str(SCENARIOS / "grid10.yaml"),
        "--target",
        "0.99",
        "--k",
        "8",
        "--max-m",
        "15",
        "--format",
        "csv",
    )
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    assert [int(r["m"]) for r in rows] == list(range(1, 16))
    assert list(rows[0]) == ROW_KEYS
    per_mav = {float(r["energy_j_per_mav"]) for r in rows}
    assert len(per_mav) == 1  # every MAV flies the whole 8 x 100 m plan


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--p", "1.5", "--q", "0.1", "--k", "3", "--target", "0.9"], "--p"),
        (["--p", "0.1", "--q", "0.1", "--k", "0", "--target", "0.9"], "--k"),
        (["--p", "0.1", "--q", "0.1", "--k", "3", "--target", "1.0"], "--target"),
        (["--p", "0.1", "--q", "0.1", "--k", "3", "--target", "0"], "--target"),
        (["--p", "0.1", "--k", "3", "--target", "0.9"], "--q"),
        (["--p", "0.1", "--q", "0.1", "--k", "3", "--target", "0.9", "--max-m", "0"], "--max-m"),
        (["--p", "0.1", "--q", "0.1", "--k", "3", "--target", "0.9", "--plot", "x.bmp"], "--plot"),
        (["no-such-file.yaml", "--target", "0.9"], "no such file"),
    ],
)
def test_bad_input_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert out == ""
    assert needle in err
    assert "Traceback" not in err


def test_plot_writes_a_figure(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    target = tmp_path / "plan.png"
    code, _, err = run_cli(
        capsys, "--p", "0.1", "--q", "0.1", "--k", "10", "--target", "0.95", "--plot", str(target)
    )
    assert code == 0, err
    data = target.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 5000


def test_verify_on_ideal_radio(capsys: pytest.CaptureFixture[str]) -> None:
    reps = 300
    code, out, err = run_cli(
        capsys,
        str(SCENARIOS / "grid10.yaml"),
        "--target",
        "0.8",
        "--tie",
        "random",
        "--verify",
        str(reps),
        "--engine",
        "des",
        "--format",
        "json",
    )
    assert code == 0, err
    data = json.loads(out)
    v = data["verify"]
    assert v["replications"] == reps
    assert [r["m"] for r in v["rows"]] == [data["m"], data["m"] - 2]
    for row in v["rows"]:
        s = row["theory"]
        assert abs(row["success"] - s) < 4.5 * math.sqrt(s * (1 - s) / reps)


def test_subprocess_entry_point() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "mavsim",
            "plan",
            "--p",
            "0.2",
            "--q",
            "0.2",
            "--k",
            "5",
            "--target",
            "0.9",
            "--tie",
            "random",
            "--format",
            "json",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["m"] % 2 == 1
    assert data["success"] >= 0.9
