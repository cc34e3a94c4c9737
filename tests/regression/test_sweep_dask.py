"""Identity across executors: in-process, a process pool and a real Dask cluster on loopback.

The same sweep must give the same per-replication rows whatever runs it (docs/model.md 4).
Dask runs twice: through ``dask="local"`` (a LocalCluster that ``run_sweep`` starts, whose
workers write the shards) and through the scheduler address of a cluster started here
(the path of a remote cluster: workers return their tables and the parent writes them).
"""

from __future__ import annotations

import json
import logging

import pandas as pd
import pytest

from mavsim import batch
from mavsim.scenario import scenario_from_dict

distributed = pytest.importorskip("distributed")

SCENARIO = {
    "name": "dask-identity",
    "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
    "mission": {"kind": "path", "segments": 3},
    "swarm": {"size": 3},
    "errors": {"recognition": 0.2, "advice": 0.1},
    "run": {"replications": 10, "seed": 2021},
}
GRID = {"swarm.size": (1, 3), "errors.advice": (0.1, 0.3)}
KW = {"replications": 9, "engine": "des"}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The rows of the sweep run in-process, one chunk per cell."""
    scn = scenario_from_dict(SCENARIO)
    out = tmp_path_factory.mktemp("w1")
    result = batch.run_sweep(scn, GRID, out_dir=out, workers=1, chunk_size=9, **KW)
    assert result.ok
    return batch.read_rows(out)


def test_process_pool_gives_identical_rows(reference, tmp_path):
    scn = scenario_from_dict(SCENARIO)
    result = batch.run_sweep(scn, GRID, out_dir=tmp_path, workers=2, chunk_size=4, **KW)
    assert result.ok
    assert len(reference) == 4 * 9
    pd.testing.assert_frame_equal(batch.read_rows(tmp_path), reference)


def test_dask_local_cluster_gives_identical_rows(reference, tmp_path):
    scn = scenario_from_dict(SCENARIO)
    result = batch.run_sweep(
        scn, GRID, out_dir=tmp_path, dask="local", workers=2, chunk_size=2, **KW
    )
    assert result.ok
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["chunk_size"] == 2
    pd.testing.assert_frame_equal(batch.read_rows(tmp_path), reference)


def test_dask_scheduler_address_gives_identical_rows(reference, tmp_path):
    scn = scenario_from_dict(SCENARIO)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        result = batch.run_sweep(scn, GRID, out_dir=tmp_path, dask=address, chunk_size=3, **KW)
    assert result.ok
    assert result.chunks_run == 4 * 3
    pd.testing.assert_frame_equal(batch.read_rows(tmp_path), reference)
    pd.testing.assert_frame_equal(result.summary, batch.summarize_folder(tmp_path))


def test_local_cluster_workers_start_with_the_engines_imported():
    """A LocalCluster's workers fork from the fork server that preloaded the engines.

    Spawned (Dask's default), each worker is a fresh interpreter that imports NumPy,
    pandas and the engines again, seconds per worker; the method is restored after.
    """
    import dask

    from mavsim.batch.executors import _PRELOAD, _DaskExecutor

    method_key = "distributed.worker.multiprocessing-method"
    before = dask.config.get(method_key)
    executor = _DaskExecutor("local", 1)
    try:
        # a lambda travels by value: importing this test module would import more
        missing = executor._client.run(
            lambda names=_PRELOAD: [n for n in names if n not in __import__("sys").modules]
        )
    finally:
        executor.shutdown(cancel=False)
    assert len(missing) == 1
    assert list(missing.values()) == [[]]
    assert dask.config.get(method_key) == before


def kill_worker_once(task: batch.ChunkTask) -> batch.ChunkOutcome:
    """Kill the Dask worker process the first time chunk (1, 0..) runs."""
    import os
    from pathlib import Path

    assert task.shard_path is not None
    marker = Path(task.shard_path).with_suffix(".killed")
    if task.chunk.cell == 1 and task.chunk.first == 0 and not marker.exists():
        marker.write_text("x")
        os._exit(13)
    return batch.run_chunk(task)


def test_dask_reschedules_a_chunk_whose_worker_died(reference, tmp_path):
    scn = scenario_from_dict(SCENARIO)
    result = batch.run_sweep(
        scn,
        GRID,
        out_dir=tmp_path,
        dask="local",
        workers=2,
        chunk_size=3,
        _chunk_fn=kill_worker_once,
        **KW,
    )
    assert result.ok, result.failures
    assert (tmp_path / "shards" / "chunk-1-0-2.killed").exists()
    pd.testing.assert_frame_equal(batch.read_rows(tmp_path), reference)


def test_a_bad_no_workers_grace_is_one_line_before_any_cluster(tmp_path, capsys, monkeypatch):
    """$MAVSIM_DASK_NO_WORKERS_S that is not a positive number: exit 2, one line naming it,
    before the scheduler is contacted (nobody listens at the address) or a shard written."""
    from mavsim.batch.executors import NO_WORKERS_ENV
    from mavsim.cli import main

    monkeypatch.setenv(NO_WORKERS_ENV, "soon")
    scenario = tmp_path / "dask.yaml"
    scenario.write_text(json.dumps(SCENARIO), encoding="utf-8")  # JSON is YAML
    out = tmp_path / "out"
    argv = ["sweep", str(scenario), "--grid", "swarm.size=1,3", "-r", "2", "--quiet"]
    code = main([*argv, "--dask", "tcp://127.0.0.1:9", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert f"{NO_WORKERS_ENV} must be a positive number of seconds; got 'soon'" in lines[0]
    assert not out.exists()


def test_local_cluster_workers_see_the_sweeps_environment(monkeypatch):
    """Forked from the fork server, the workers get this process's environment, also after
    a restart; the server's own (from when it started) would miss a variable set since."""
    import os

    from mavsim.batch.executors import _DaskExecutor, _ProcessExecutor

    probe = "MAVSIM_TEST_PROBE"
    monkeypatch.delenv(probe, raising=False)
    pool = _ProcessExecutor(1)  # the fork server is running from here on
    pool.shutdown(cancel=False)
    monkeypatch.setenv(probe, "set after the server started")
    executor = _DaskExecutor("local", 1)
    try:
        first = executor.submit(os.getenv, probe).result(timeout=60)
        executor._client.restart()
        again = executor.submit(os.getenv, probe).result(timeout=60)
    finally:
        executor.shutdown(cancel=False)
    assert first == again == "set after the server started"
