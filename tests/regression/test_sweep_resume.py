"""Kill a running ``mavsim sweep`` (SIGINT, SIGKILL), resume it, lose and duplicate nothing.

The sweep runs as a real subprocess on a process pool; once at least one shard exists it
is killed mid-run, then the same command with ``--resume`` finishes it (after SIGKILL as
a subprocess too; after SIGINT in process, on a real pool). The final table
must equal the rows of an uninterrupted run (done in-process, with another chunk size),
and every shard present at the kill must be kept, not rewritten.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import REPO

from mavsim import batch
from mavsim.cli import main
from mavsim.scenario import load_scenario

SCENARIO = """\
name: resume
model: paper
terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}
mission: {kind: path, segments: 3}
swarm: {size: 3}
errors: {recognition: 0.2, advice: 0.1}
run: {replications: 40, seed: 4731, engine: des}
"""
GRID_ARGS = ["--grid", "swarm.size=1,3", "--grid", "errors.recognition=0.1,0.3"]
# 40 shards of 4 replications: a second or two of work on two workers, so the kill,
# sent within 10 ms of the first shard, lands mid-run (checked below)
REPS = 40
CHUNK = 4
TOTAL_SHARDS = 4 * (REPS // CHUNK)


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scn") / "resume.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def reference(scenario_file, tmp_path_factory) -> pd.DataFrame:
    """The rows of the same sweep, uninterrupted, in-process, with other chunks."""
    scn = load_scenario(scenario_file)
    grid = batch.parse_grid(GRID_ARGS[1::2])
    out = tmp_path_factory.mktemp("reference")
    result = batch.run_sweep(scn, grid, replications=REPS, out_dir=out, workers=1, chunk_size=20)
    assert result.ok
    return batch.read_rows(out)


def _command(scenario_file: Path, out: Path, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "mavsim",
        "sweep",
        str(scenario_file),
        *GRID_ARGS,
        "--replications",
        str(REPS),
        "--chunk-size",
        str(CHUNK),
        "--workers",
        "2",
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def _shards(out: Path) -> dict[str, int]:
    folder = out / "shards"
    if not folder.is_dir():
        return {}
    return {p.name: p.stat().st_mtime_ns for p in folder.glob("chunk-*.parquet")}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_killed_sweep_resumes_without_loss_or_duplicates(
    sig, scenario_file, reference, tmp_path, capsys
):
    out = tmp_path / "sweep"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        _command(scenario_file, out),
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not _shards(out):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no shard written within 60 s"
            time.sleep(0.01)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert "--resume" in err
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    at_kill = _shards(out)
    assert 1 <= len(at_kill) < TOTAL_SHARDS, "the kill did not land mid-run"

    command = _command(scenario_file, out, "--resume")
    if sig == signal.SIGKILL:
        # the real command, whose stderr includes its workers' (nothing at all)
        resumed = subprocess.run(
            command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
        )
        assert resumed.returncode == 0, resumed.stderr
        assert resumed.stderr == ""
    else:
        # the same command in this process (no second interpreter to start; its pool is
        # a real one): the kill above is what needs a process of its own
        capsys.readouterr()
        code = main([str(a) for a in command[3:]])
        assert code == 0, capsys.readouterr().err
        assert capsys.readouterr().err == ""
    final = _shards(out)
    assert len(final) == TOTAL_SHARDS
    # Shards finished before the kill were kept as they were, not written again.
    assert {name: final[name] for name in at_kill} == at_kill
    rows = batch.read_rows(out)
    assert not rows.duplicated(["cell", "replication"]).any()
    pd.testing.assert_frame_equal(rows, reference)
    summary = pd.read_parquet(out / "summary.parquet")
    assert summary["replications"].tolist() == [REPS] * 4
    assert (summary["stopped"] == "fixed").all()
