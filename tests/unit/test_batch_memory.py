"""The sweep parent's memory does not grow with the number of replications.

Workers stream records to shards and the parent keeps a few counters per cell; the
chunks still to run are planned as they are handed out, not listed up front. The worker
here is replaced by one that reports a chunk without simulating it: the claim is about
the parent's own bookkeeping, which is then all that runs (scheduler, executor loop,
progress, manifest and summary), so thousands of chunks take a second.
"""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

from mavsim import batch
from mavsim.analysis import RateSums
from mavsim.scenario import scenario_from_dict

SCENARIO = {
    "name": "batch-memory",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 4, "cols": 4, "spacing_m": 100.0},
    "landmarks": {"select": "all"},
    "mission": {"kind": "path", "segments": 2},
    "swarm": {"size": 1},
    "run": {"seed": 3},
}


def _reported_not_run(task: batch.ChunkTask) -> batch.ChunkOutcome:
    """A chunk's report as a worker sends it, without the simulation (or a shard)."""
    return batch.ChunkOutcome(task.chunk, task.chunk.size, RateSums(), 0.0)


def _peak_bytes(out: Path, replications: int, grid: dict[str, tuple[int, ...]]) -> int:
    scenario = scenario_from_dict(json.loads(json.dumps(SCENARIO)))
    tracemalloc.start()
    try:
        result = batch.run_sweep(
            scenario,
            grid,
            replications=replications,
            chunk_size=1,  # one chunk per replication: the most the parent could list
            out_dir=out,
            workers=1,
            _chunk_fn=_reported_not_run,
        )
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert result.chunks_run == replications * max(len(grid.get("swarm.size", ())), 1)
    return peak


def test_parent_memory_is_flat_in_replications(tmp_path: Path) -> None:
    grid = {"swarm.size": (1, 2)}
    _peak_bytes(tmp_path / "warm", 50, grid)  # first-call imports and caches
    small = _peak_bytes(tmp_path / "small", 1_000, grid)
    large = _peak_bytes(tmp_path / "large", 5_000, grid)
    # 8,000 more chunks: a task listed per chunk (the fault this guards: 1.2 MB -> 5.8 MB
    # on 471afa7) adds about 600 bytes each; flat bookkeeping adds nothing but noise.
    assert large - small < 1_000_000, (small, large)


def test_parent_memory_is_flat_in_replications_with_a_target(tmp_path: Path) -> None:
    # With target_ci the parent keeps each cell's sums, never its rows; the cap decides.
    def peak(out: Path, cap: int) -> int:
        scenario = scenario_from_dict(json.loads(json.dumps(SCENARIO)))
        tracemalloc.start()
        try:
            result = batch.run_sweep(
                scenario,
                {},
                replications=100,
                target_ci=0.01,  # never reached: no rates are reported, so cap stops it
                max_replications=cap,
                chunk_size=1,
                out_dir=out,
                workers=1,
                _chunk_fn=_reported_not_run,
            )
            _, top = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        assert result.chunks_run == cap
        assert list(result.summary["stopped"]) == ["incomplete"]  # no shard was written
        return top

    peak(tmp_path / "warm", 200)
    small = peak(tmp_path / "small", 1_000)
    # 19,000 more chunks: the fault of listing each batch's tasks up front added 3 MB here
    large = peak(tmp_path / "large", 20_000)
    assert large - small < 1_000_000, (small, large)
