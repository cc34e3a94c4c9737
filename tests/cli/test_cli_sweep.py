"""``mavsim sweep`` and ``mavsim report`` from the command line: grids, output, errors."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import refusals_loading

from mavsim import batch
from mavsim.cli import COMMANDS, main

SCENARIO = """\
name: cli-sweep
model: paper
terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}
mission: {kind: path, segments: 3}
swarm: {size: 3}
errors: {recognition: 0.2, advice: 0.1}
run: {replications: 6, seed: 99}
sweep:
  swarm.size: [1, 3]
  errors.advice: [0.1]
"""


@pytest.fixture
def scenario_file(tmp_path: Path) -> Path:
    path = tmp_path / "scn.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


def sweep(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["sweep", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_sweep_and_report_are_registered():
    assert "sweep" in COMMANDS
    assert "report" in COMMANDS


def test_yaml_sweep_section_and_grid_merge_with_the_command_line_winning(
    capsys, scenario_file, tmp_path
):
    out_dir = tmp_path / "out"
    code, out, err = sweep(
        capsys,
        str(scenario_file),
        "--grid",
        "errors.advice=0.0,0.2",
        "--grid",
        "swarm.speed_mps=4-5",
        "-r",
        "4",
        "-j",
        "1",
        "--out",
        str(out_dir),
    )
    assert code == 0, err
    assert err == ""  # not a terminal: nothing but the summary, on stdout
    manifest = json.loads((out_dir / "manifest.json").read_text())
    assert manifest["grid"] == {
        "swarm.size": [1, 3],
        "errors.advice": [0.0, 0.2],
        "swarm.speed_mps": [4, 5],
    }
    summary = pd.read_csv(out_dir / "summary.csv")
    assert len(summary) == 8
    assert summary["replications"].tolist() == [4] * 8
    assert summary["advice_error"].tolist() == [0.0, 0.0, 0.2, 0.2] * 2
    lines = table_lines(out)
    assert lines[0].split()[:6] == [
        "cell",
        "swarm.size",
        "errors.advice",
        "swarm.speed_mps",
        "replications",
        "stopped",
    ]
    assert re.search(r"  success +lo +hi +theory\n", out)  # in a block of its own
    assert len(lines) == 9
    assert all(line.split()[5] == "fixed" for line in lines[1:])


def table_lines(out: str) -> list[str]:
    """The first block of the summary table, after checking the count line that may follow.

    The text table wraps into blocks of at most 100 columns (an empty line between them);
    the summary ends with a count of the cells whose closed form lies outside its
    interval (those marked NO in theory_in_ci), when there are any.
    """
    text, sep, count = out.partition("theory outside its 95% interval in ")
    blocks = [b.splitlines() for b in text.strip("\n").split("\n\n")]
    assert all(len(line) <= 100 for b in blocks for line in b)
    last = blocks[-1]
    flagged = 0
    if last[0].split()[-1] == "theory_in_ci":
        flagged = sum(1 for line in last[1:] if line.split()[-1] == "NO")
    if flagged:
        assert count.startswith(f"{flagged} of ")
    else:
        assert not sep
    return blocks[0]


def test_tied_keys_sweep_p_equal_q(capsys, scenario_file, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = sweep(
        capsys,
        str(scenario_file),
        "--grid",
        "errors.recognition+errors.advice=0.1,0.3",
        "-r",
        "3",
        "-j",
        "1",
        "--out",
        str(out_dir),
    )
    assert code == 0, err
    summary = pd.read_csv(out_dir / "summary.csv")
    assert list(summary.columns[:4]) == [
        "cell",
        "swarm.size",
        "errors.recognition",
        "errors.advice",
    ]
    assert summary["recognition_error"].tolist() == [0.1, 0.3, 0.1, 0.3]
    assert (summary["recognition_error"] == summary["advice_error"]).all()
    assert out.splitlines()[0].split()[:4] == [
        "cell",
        "swarm.size",
        "errors.recognition",
        "errors.advice",
    ]


def test_report_prints_text_csv_and_json(capsys, scenario_file, tmp_path):
    out_dir = tmp_path / "out"
    code, _, _ = sweep(capsys, str(scenario_file), "-r", "3", "-j", "1", "--out", str(out_dir))
    assert code == 0
    assert main(["report", str(out_dir), "--format", "csv"]) == 0
    csv_text, err = capsys.readouterr()
    assert err == ""
    header = csv_text.splitlines()[0].split(",")
    assert header[:5] == ["cell", "swarm.size", "errors.advice", "replications", "stopped"]
    for metric in batch.SUMMARY_METRICS:
        assert {metric, f"{metric}_lo", f"{metric}_hi", f"{metric}_theory"} <= set(header)
    assert main(["report", str(out_dir), "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr()[0])
    assert [r["swarm.size"] for r in rows] == [1, 3]
    assert rows[0]["round_accuracy"] is None  # NaN for the paper model becomes null
    assert rows[1]["recognition_decision_error_theory"] == pytest.approx(0.104)
    assert main(["report", str(out_dir)]) == 0
    text = capsys.readouterr()[0]
    assert re.search(r"  rec_err +lo +hi +theory\n", text)
    assert main(["report", str(out_dir), "--all"]) == 0
    assert "flight_time_s_hi" in capsys.readouterr()[0]


def test_report_on_a_folder_being_written_marks_missing_cells(capsys, scenario_file, tmp_path):
    out_dir = tmp_path / "out"
    sweep(
        capsys,
        str(scenario_file),
        "-r",
        "4",
        "-j",
        "1",
        "--out",
        str(out_dir),
        "--chunk-size",
        "2",
    )
    for shard in (out_dir / "shards").glob("chunk-1-*.parquet"):
        shard.unlink()
    (out_dir / "shards" / ".chunk-1-0-1.parquet.tmp123.tmp").write_bytes(b"partial")
    assert main(["report", str(out_dir), "--format", "json"]) == 0
    out, err = capsys.readouterr()
    assert [r["replications"] for r in json.loads(out)] == [4, 0]
    assert "1 of 2 cells incomplete" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--grid", "swarm.sise=1,3"], "swarm.sise: unknown key; did you mean swarm.size?"),
        (["--grid", "swarm.size=0,1"], "swarm.size=0: swarm.size: 0 is out of range"),
        (["--grid", "swarm.size"], "expected KEY=V1,V2"),
        (["--grid", "swarm.size=1", "--grid", "swarm.size=3"], "given twice"),
        (["--max-replications", "50"], "applies only to sweep with --target-ci W"),
        (["--target-ci", "0.7"], "half-width in (0, 0.5)"),
        (["--dask-workers", "2"], "applies only to sweep with --dask local"),
        (["--set", "swarm.size=-1"], "swarm.size"),
    ],
)
def test_bad_input_is_one_message_exit_2_and_nothing_written(
    capsys, scenario_file, tmp_path, argv, message
):
    out_dir = tmp_path / "out"
    code, out, err = sweep(capsys, str(scenario_file), "-r", "2", "--out", str(out_dir), *argv)
    assert code == 2
    assert out == ""
    assert message in err
    assert err.startswith("mavsim sweep: error: ")
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_a_folder_is_never_overwritten_and_resume_checks_the_sweep(
    capsys, scenario_file, tmp_path
):
    out_dir = tmp_path / "out"
    base = [str(scenario_file), "-j", "1", "--out", str(out_dir)]
    assert sweep(capsys, *base, "-r", "2")[0] == 0
    code, _, err = sweep(capsys, *base, "-r", "2")
    assert code == 2
    assert "already holds a sweep; resume it" in err
    assert err.rstrip().endswith("(--resume)")
    code, _, err = sweep(capsys, *base, "-r", "3", "--resume")
    assert code == 2
    assert "different sweep (replications: folder has 2, asked 3)" in err
    code, out, err = sweep(capsys, *base, "-r", "2", "--resume")
    assert code == 0, err
    assert len(table_lines(out)) == 3


def test_a_failing_cell_is_reported_exit_1_and_the_rest_is_summarised(
    capsys, scenario_file, tmp_path
):
    # A 3-segment path exists on the 6 x 6 grid, a 30-segment one does not: the cells of
    # mission.segments=30 fail inside the workers, the others finish.
    out_dir = tmp_path / "out"
    code, out, err = sweep(
        capsys,
        str(scenario_file),
        "--grid",
        "mission.segments=3,30",
        "-r",
        "2",
        "-j",
        "2",
        "--out",
        str(out_dir),
    )
    assert code == 1
    failed = [line for line in err.splitlines() if "chunk failed" in line]
    assert len(failed) == 2
    assert all("mission.segments=30" in line and "seed " in line for line in failed)
    assert "2 chunks failed" in err
    summary = pd.read_csv(out_dir / "summary.csv")
    assert summary["replications"].tolist() == [2, 0, 2, 0]
    assert summary["stopped"].tolist() == ["fixed", "incomplete", "fixed", "incomplete"]
    assert len(table_lines(out)) == 5


def test_dask_missing_says_how_to_install_it(capsys, monkeypatch, scenario_file, tmp_path):
    # Make "import distributed" fail as it does where the extra is not installed.
    monkeypatch.setitem(sys.modules, "distributed", None)
    out_dir = tmp_path / "o"
    code, out, err = sweep(
        capsys, str(scenario_file), "--dask", "local", "-r", "2", "--out", str(out_dir)
    )
    assert code == 2
    assert out == ""
    assert "pip install 'mavsim[dask]'" in err
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_unreachable_dask_scheduler_is_bad_input(capsys, monkeypatch, scenario_file, tmp_path):
    monkeypatch.setattr(batch.executors, "DASK_CONNECT_TIMEOUT_S", 1.0)
    out_dir = tmp_path / "o"
    code, _, err = sweep(
        capsys, str(scenario_file), "--dask", "tcp://127.0.0.1:9", "-r", "2", "--out", str(out_dir)
    )
    assert code == 2
    assert "cannot reach the scheduler" in err
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_report_of_a_run_folder_is_its_one_row(capsys, scenario_file, tmp_path):
    run_dir = tmp_path / "run"
    assert main(["run", str(scenario_file), "-r", "5", "--out", str(run_dir), "--json"]) == 0
    summary = json.loads(capsys.readouterr()[0])
    assert main(["report", str(run_dir), "--format", "json"]) == 0
    (row,) = json.loads(capsys.readouterr()[0])
    assert row["replications"] == 5
    for metric in ("mission_success", "recognition_decision_error", "energy_j_per_mav"):
        entry = summary[metric]
        assert row[metric] == entry.get("rate", entry.get("mean"))
        assert [row[f"{metric}_lo"], row[f"{metric}_hi"]] == entry["ci95"]


def test_report_of_a_folder_that_is_not_a_sweep(capsys, tmp_path):
    assert main(["report", str(tmp_path)]) == 2
    assert "not a sweep folder" in capsys.readouterr()[1]


#: Bad sweep input of every kind the command checks: each must be refused before the sweep
#: machinery is imported.
EARLY_REFUSALS = (
    ("--workers", "0"),
    ("--target-ci", "0.7"),
    ("--target-ci", "0.1", "--target-metric", "nope"),
    ("--grid", "swarm.size"),
    ("--grid", "swarm.size=0,1"),
    ("--grid", "swarm.sise=1,3"),
    ("--grid", "run.engine=des,fast"),
    ("--grid", "swarm.size=1-100", "--grid", "errors.recognition=0-1:0.001"),
    ("--out", "/proc/mavsim-sweep"),
)
#: What a refused sweep must not load: the sweep package, the engines, the summaries and
#: the libraries under them.
HEAVY = (
    "mavsim.analysis",
    "mavsim.batch",
    "mavsim.sim",
    "matplotlib",
    "networkx",
    "numpy",
    "osmnx",
    "pandas",
    "pyarrow",
    "scipy",
    "simpy",
)


def test_bad_sweep_input_is_refused_before_the_sweep_machinery_loads(scenario_file, tmp_path):
    """Every refusal of :data:`EARLY_REFUSALS` exits 2 with one line, having loaded none
    of :data:`HEAVY` (one interpreter for all of them: the first that loads one is named)."""
    argvs = [["sweep", str(scenario_file), "--out", "o", *extra] for extra in EARLY_REFUSALS]
    for argv, (code, err, heavy) in zip(
        argvs, refusals_loading(argvs, HEAVY, tmp_path), strict=True
    ):
        assert code == 2, (argv, err)
        assert err.startswith("mavsim sweep: error: "), (argv, err)
        assert err.count("\n") == 1, (argv, err)
        assert heavy == [], f"sweep {' '.join(argv[4:])} loaded {heavy} before refusing"
    assert not (tmp_path / "o").exists()


def test_the_target_metrics_of_the_command_are_the_summary_rates():
    from mavsim.cli import sweep as sweep_cli

    assert sweep_cli.TARGET_METRICS == batch.RATE_METRICS
