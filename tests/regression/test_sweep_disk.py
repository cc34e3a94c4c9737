"""Output that fails: a full disk, an unwritable ``--out``, a write that fails half-way.

A full disk is a real one: a small tmpfs mounted for the test (skipped with the reason
where mounting is not permitted). Expected, as a researcher would see it: one clear line
(exit 1 for a full disk, 2 for an unwritable ``--out``), never a traceback, every failed
chunk listed, every finished shard kept and readable, and ``--out`` checked before any
simulation, by ``run`` too. A run folder is replaced as a whole.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import REPO

from mavsim import batch, records
from mavsim.cli import main
from mavsim.errors import OutputError

SCENARIO = """\
name: disk
model: paper
terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}
mission: {kind: path, segments: 3}
swarm: {size: 3}
errors: {recognition: 0.2, advice: 0.1}
run: {replications: 12, seed: 77, engine: des}
"""
GRID = ["--grid", "swarm.size=1,3", "--grid", "errors.recognition=0.1,0.3"]


def mavsim(*args: object, cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mavsim", *map(str, args)],
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _mount_tmpfs(where: Path, options: str) -> Iterator[Path]:
    where.mkdir()
    try:
        done = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
            capture_output=True,
            text=True,
        )
    except FileNotFoundError:
        pytest.skip(reason="no mount command: cannot make a small disk for this test")
    if done.returncode != 0:
        pytest.skip(reason=f"mounting a tmpfs is not permitted here: {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 192 KiB file system: room for the manifest and a dozen shards, not 48."""
    yield from _mount_tmpfs(tmp_path / "disk", "size=192k")


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    yield from _mount_tmpfs(tmp_path / "ro", "ro,size=64k")


@pytest.fixture
def scenario_file(tmp_path: Path) -> Path:
    path = tmp_path / "disk.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


def test_a_full_disk_lists_every_failed_chunk_and_keeps_every_shard(
    small_disk, scenario_file, tmp_path
):
    out = small_disk / "sweep"
    done = mavsim(
        "sweep", scenario_file, *GRID, "--chunk-size", 1, "--workers", 1, "--out", out,
        "--quiet", cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    failed = [ln for ln in lines if "chunk failed" in ln]
    kept = sorted(p.name for p in (out / "shards").glob("chunk-*.parquet"))
    assert kept, "no shard fitted: the disk is too small for the test"
    assert len(failed) + len(kept) == 4 * 12  # every chunk is written or listed
    assert all("No space left on device" in ln for ln in failed)
    assert "the disk is full" in lines[-1]
    assert f"{len(kept)} finished chunks are kept" in lines[-1]
    assert "--resume" in lines[-1]
    # what was kept is whole and is this sweep's
    scan = batch.scan_shards(out, verify=True)
    assert scan.damaged == []
    assert sum(len(v) for v in scan.by_cell.values()) == len(kept)
    assert not list((out / "shards").glob(".chunk-*"))  # no temporary file left


def test_an_unwritable_out_is_refused_before_any_simulation(read_only, scenario_file, tmp_path):
    # 100,000 replications would take minutes: the refusal must come before them.
    for command in (
        ("sweep", scenario_file, *GRID, "-r", 100_000, "--out", read_only / "sweep"),
        ("run", scenario_file, "-r", 100_000, "--engine", "des", "--out", read_only / "run"),
    ):
        t0 = time.monotonic()
        done = mavsim(*command, "--quiet", cwd=tmp_path, timeout=60)
        assert time.monotonic() - t0 < 20
        assert done.returncode == 2, done.stderr
        lines = done.stderr.splitlines()
        assert len(lines) == 1, done.stderr
        assert "--out" in lines[0]
        assert "Read-only file system" in lines[0]
    assert list(read_only.iterdir()) == []


def test_an_out_below_a_file_is_refused_before_any_simulation(scenario_file, tmp_path, capsys):
    """In process (the command's code; the real command is the test above)."""
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for command in (
        ("sweep", scenario_file, *GRID, "-r", 100_000, "--out", blocker / "sweep"),
        ("run", scenario_file, "-r", 100_000, "--engine", "des", "--out", blocker / "run"),
    ):
        t0 = time.monotonic()
        capsys.readouterr()
        code = main([str(a) for a in (*command, "--quiet")])
        err = capsys.readouterr().err
        assert time.monotonic() - t0 < 20
        assert code == 2, err
        lines = err.splitlines()
        assert len(lines) == 1, err
        assert "is not a folder" in lines[0]
        assert "Traceback" not in err
    assert blocker.read_text() == "x"


def test_a_run_folder_is_replaced_as_a_whole(scenario_file, tmp_path, monkeypatch):
    """A failure between two files of a run must leave the old folder, not a mix."""
    out = tmp_path / "run"
    assert main(["run", str(scenario_file), "-r", "3", "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    from mavsim.scenario import load_scenario
    from mavsim.sim import simulate

    scn = load_scenario(scenario_file, ["run.replications=5"])
    result = simulate(scn, engine="des")
    real = records.write_json_atomic

    def disk_full_on_summary(obj, path):
        if Path(path).name == records.SUMMARY_FILE:  # the last file of the folder
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(obj, path)

    monkeypatch.setattr(records, "write_json_atomic", disk_full_on_summary)
    with pytest.raises(OutputError, match="the disk is full"):
        records.write_run(out, result, scn, {"replications": 5})
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".run.")] == []
