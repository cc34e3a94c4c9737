"""A real Dask cluster on loopback that loses its scheduler, or a worker, mid-sweep.

The test starts ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (free
ports), runs ``mavsim sweep --dask tcp://...`` as a subprocess and kills a part of the
cluster with SIGKILL once the first shard is written:

- the scheduler: the command must end within 30 s, exit 1, with one line saying what was
  lost, how many chunks are kept and the ``--resume`` command; that resume, on a local
  pool, finishes with the rows of an uninterrupted in-process run;
- a worker (its nanny restarts it): the sweep finishes with exit 0 and the same rows;
- every worker (bare workers, without nannies to restart them): the sweep waits
  ``$MAVSIM_DASK_NO_WORKERS_S`` (lowered to 1 s here) for one to rejoin, then ends with
  exit 1 and the resume hint.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest
from conftest import REPO

from mavsim import batch
from mavsim.batch.executors import NO_WORKERS_ENV
from mavsim.scenario import load_scenario

distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed")
psutil = pytest.importorskip("psutil", reason="psutil (a Dask dependency) is not installed")

DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")

SCENARIO = """\
name: cluster
model: paper
terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}
mission: {kind: path, segments: 3}
swarm: {size: 3}
errors: {recognition: 0.2, advice: 0.1}
run: {replications: 10, seed: 99, engine: des}
"""
GRID = ["--grid", "swarm.size=1,3", "--grid", "errors.recognition=0.1,0.3"]
REPS = 300
CHUNK = 5
TOTAL = 4 * REPS // CHUNK

pytestmark = pytest.mark.skipif(DASK is None, reason="the dask command is not installed")


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen]

    def stop(self) -> None:
        """Kill every process of the cluster this test started (and their children)."""
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                with contextlib.suppress(psutil.Error):
                    for child in psutil.Process(proc.pid).children(recursive=True):
                        child.kill()
                proc.kill()
            proc.wait(timeout=30)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler and two workers, each under a nanny that restarts it."""
    yield from _start_cluster(tmp_path, nanny=True)


@pytest.fixture
def cluster_without_nannies(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler and two bare workers (one interpreter each, not two): nobody restarts
    a worker that dies."""
    yield from _start_cluster(tmp_path, nanny=False)


def _start_cluster(tmp_path: Path, *, nanny: bool) -> Iterator[Cluster]:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "dask-logs"
    logs.mkdir()
    scheduler = subprocess.Popen(
        [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=open(logs / "scheduler.log", "w"),  # noqa: SIM115 (closed with the process)
    )
    workers = [
        subprocess.Popen(
            [
                DASK,
                "worker",
                address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--host",
                "127.0.0.1",
                "--local-directory",
                str(tmp_path / f"worker{i}"),
                "--nanny" if nanny else "--no-nanny",
            ],
            env=_env(),
            stdout=subprocess.DEVNULL,
            stderr=open(logs / f"worker{i}.log", "w"),  # noqa: SIM115
        )
        for i in range(2)
    ]
    found = Cluster(address, scheduler, workers)
    try:
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield found
    finally:
        found.stop()


@pytest.fixture
def scenario_file(tmp_path: Path) -> Path:
    path = tmp_path / "cluster.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


@pytest.fixture
def reference(scenario_file: Path, tmp_path: Path) -> pd.DataFrame:
    """The rows of the same sweep, in-process, in one chunk per cell."""
    out = tmp_path / "reference"
    grid = batch.parse_grid(GRID[1::2])
    scn = load_scenario(scenario_file)
    result = batch.run_sweep(scn, grid, replications=REPS, out_dir=out, workers=1, chunk_size=REPS)
    assert result.ok
    return batch.read_rows(out)


def _sweep_args(scenario_file: Path, out: Path, *where: str) -> list[str]:
    return [
        sys.executable, "-m", "mavsim", "sweep", str(scenario_file), *GRID,
        "-r", str(REPS), "--chunk-size", str(CHUNK), "--out", str(out), "--quiet", *where,
    ]  # fmt: skip


def _shards(out: Path) -> int:
    return len(list((out / "shards").glob("chunk-*.parquet")))


def _start_and_wait_for_a_shard(
    args: list[str], out: Path, cwd: Path, env: dict[str, str] | None = None
) -> subprocess.Popen:
    proc = subprocess.Popen(
        args,
        cwd=cwd,
        env={**_env(), **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while _shards(out) == 0:
        if proc.poll() is not None:
            pytest.fail(f"the sweep ended before writing a shard: {proc.communicate()}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("no shard within 120 s")
        time.sleep(0.01)
    return proc


def test_losing_the_scheduler_ends_the_sweep_within_30_s_with_a_resume_hint(
    cluster: Cluster, scenario_file: Path, reference: pd.DataFrame, tmp_path: Path
) -> None:
    out = tmp_path / "sweep"
    proc = _start_and_wait_for_a_shard(
        _sweep_args(scenario_file, out, "--dask", cluster.address), out, tmp_path
    )
    try:
        cluster.scheduler.send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        try:
            _, err = proc.communicate(timeout=45)
        except subprocess.TimeoutExpired:
            pytest.fail("the sweep still runs 45 s after its scheduler was killed")
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert elapsed < 30, f"took {elapsed:.1f} s"
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    kept = _shards(out)
    assert 0 < kept < TOTAL, "the kill did not land mid-sweep"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    line = lines[0]
    assert f"lost the Dask scheduler at {cluster.address}" in line
    assert f"{kept} finished chunks are kept in {out}" in line
    assert "--resume" in line

    # The resume hint, on this machine: the same rows as an uninterrupted run.
    resumed = subprocess.run(
        _sweep_args(scenario_file, out, "--workers", "2", "--resume"),
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert _shards(out) == TOTAL
    pd.testing.assert_frame_equal(batch.read_rows(out), reference)


def test_a_worker_killed_mid_sweep_changes_no_row(
    cluster: Cluster, scenario_file: Path, reference: pd.DataFrame, tmp_path: Path
) -> None:
    out = tmp_path / "sweep"
    proc = _start_and_wait_for_a_shard(
        _sweep_args(scenario_file, out, "--dask", cluster.address), out, tmp_path
    )
    try:
        # the worker process itself (the nanny's child), not its nanny, which restarts it
        children = psutil.Process(cluster.workers[0].pid).children(recursive=True)
        assert children, "no worker process under the nanny"
        for child in children:
            child.send_signal(signal.SIGKILL)
        assert _shards(out) < TOTAL, "the kill did not land mid-sweep"
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert _shards(out) == TOTAL
    pd.testing.assert_frame_equal(batch.read_rows(out), reference)


def test_losing_every_worker_ends_the_sweep_with_a_resume_hint(
    cluster_without_nannies: Cluster, scenario_file: Path, tmp_path: Path
) -> None:
    cluster = cluster_without_nannies
    out = tmp_path / "sweep"
    # A grace of 1 s instead of the default 10 s (test_batch.py checks the default): the
    # sweep must still wait that long for a worker to rejoin, then give up.
    grace_s = 1.0
    proc = _start_and_wait_for_a_shard(
        _sweep_args(scenario_file, out, "--dask", cluster.address),
        out,
        tmp_path,
        env={NO_WORKERS_ENV: f"{grace_s:g}"},
    )
    try:
        for worker in cluster.workers:  # bare workers (and any child): nobody restarts them
            for child in psutil.Process(worker.pid).children(recursive=True):
                child.send_signal(signal.SIGKILL)
            worker.send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert grace_s <= elapsed < 30, f"took {elapsed:.1f} s"
    assert proc.returncode == 1, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert f"lost every worker of the Dask cluster at {cluster.address}" in lines[0]
    assert f"{_shards(out)} finished chunks are kept" in lines[0]
    assert "--resume" in lines[0]
