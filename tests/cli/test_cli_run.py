"""``mavsim run``: summary text, --json object, run folder, bad input, the real entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO, SCENARIOS, refusals_loading

from mavsim import theory
from mavsim.cli import main
from mavsim.records import REPLICATION_FIELDS

GRID10 = str(SCENARIOS / "grid10.yaml")
JAVA10 = str(SCENARIOS / "java-grid10.yaml")

SUMMARY_KEYS = (
    "scenario", "model", "replications", "swarm_size", "recognition_error", "advice_error",
    "mission_success", "recognition_decision_error", "advice_decision_error",
    "segment_error", "round_accuracy", "energy_j_per_mav", "energy_j_swarm", "distance_m",
    "flight_time_s", "messages", "decisions", "rounds", "splits", "mavs_lost",
    "engine", "events", "events_per_s", "wall_s", "seed",
)  # fmt: skip


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["run", *args, "--json", "--quiet"]) == 0
    out = capsys.readouterr().out
    return json.loads(out)  # exactly one JSON document on stdout


def test_json_summary_has_every_key_and_theory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    s = run_json(capsys, GRID10, "-r", "60", "--engine", "des", "--out", str(out), "--seed", "7")
    for key in SUMMARY_KEYS:
        assert key in s, key
    assert s["engine"] == "des"
    assert s["seed"] == 7
    assert s["replications"] == 60
    assert s["events"] > 0
    assert s["events_per_s"] > 0
    assert s["rounds"] is None  # paper model
    p_m = theory.majority_error(5, 0.1)
    assert s["recognition_decision_error"]["theory"] == pytest.approx(p_m)
    assert s["mission_success"]["theory"] == pytest.approx(theory.plan_success(5, 5, 0.1, 0.1))
    lo, hi = s["mission_success"]["ci95"]
    assert lo <= s["mission_success"]["rate"] <= hi
    # the run folder
    table = pq.read_table(out / "replications.parquet")
    assert table.num_rows == 60
    assert tuple(table.column_names) == REPLICATION_FIELDS
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 7
    assert manifest["terrain_hash"]
    assert json.loads((out / "summary.json").read_text())["events"] == s["events"]
    assert not (out / "decisions.parquet").exists()


def test_text_summary_names_every_metric(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "text"
    assert main(["run", GRID10, "-r", "30", "--quiet", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for label in (
        "mission success", "recognition decision error", "advice decision error",
        "95% CI", "theory", "energy per MAV (J)", "energy swarm (J)", "distance per MAV",
        "flight time", "messages:", "events/s", f"written to {out}",
    ):  # fmt: skip
        assert label in text, label
    assert f"{theory.majority_error(5, 0.1):.4g}" in text


def test_trace_writes_decisions_and_runs_des(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "traced"
    s = run_json(capsys, JAVA10, "-r", "5", "--trace", "--out", str(out))
    assert s["engine"] == "des"
    assert s["model"] == "mavsim-java"
    assert s["rounds"] > 0
    assert 0.9 < s["round_accuracy"]["mean"] <= 1.0
    decisions = pq.read_table(out / "decisions.parquet")
    assert decisions.num_rows == s["decisions"]
    assert set(decisions.column("kind").to_pylist()) == {"move"}


def test_same_seed_same_replications_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("a", "b"):
        run_json(capsys, GRID10, "-r", "25", "--engine", "des", "--out", str(tmp_path / name))
    a = (tmp_path / "a" / "replications.parquet").read_bytes()
    b = (tmp_path / "b" / "replications.parquet").read_bytes()
    assert a == b


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "swarm.size=0"], "swarm.size"),
        (["--set", "swarm.colour=red"], "colour"),
        (["--replications", "0"], "--replications"),
        (["--seed", "-3"], "--seed"),
        (["--engine", "fast", "--trace"], "fast"),
        (["--terrain", "/nonexistent/map.osm"], "map.osm"),
    ],
)
def test_bad_input_is_one_message_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    code = main(["run", GRID10, "--quiet", "--out", str(tmp_path / "x"), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_a_bad_terrain_file_is_refused_before_the_simulator_loads(tmp_path: Path) -> None:
    """The terrain is checked before the simulator and the run folder's writers load."""
    import networkx as nx

    graph = nx.Graph(mavsim_terrain=1, notes="[]", landmark_flags="[]")
    graph.add_node("a", x=0.0, y=0.0)
    graph.add_node("b", x=1.0, y=0.0)
    graph.add_edge("a", "b", length_m=-5.0)
    terrain = tmp_path / "bad.graphml"
    nx.write_graphml(graph, terrain)
    argv = ["run", GRID10, "--terrain", str(terrain), "--out", str(tmp_path / "x")]
    heavy = ("mavsim.api", "mavsim.batch", "pandas", "pyarrow", "simpy")
    ((code, err, loaded),) = refusals_loading([argv], heavy, tmp_path)
    assert code == 2, err
    assert "length_m -5" in err
    assert loaded == []
    assert not (tmp_path / "x").exists()


def test_missing_scenario_file_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "no-such-scenario.yaml"]) == 2
    assert "no-such-scenario.yaml" in capsys.readouterr().err


def test_entry_point_runs_grid10_offline_in_seconds(tmp_path: Path) -> None:
    # The real command, in a fresh process, with the scenario's default replications;
    # the default output folder is runs/<scenario>-<UTC time>/ under the working folder.
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    start = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "mavsim", "run", GRID10],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    elapsed = time.monotonic() - start
    assert proc.returncode == 0, proc.stderr
    assert "mission success" in proc.stdout
    assert elapsed < 30
    runs = list((tmp_path / "runs").glob("grid10-*"))
    assert len(runs) == 1
    assert (runs[0] / "replications.parquet").is_file()
