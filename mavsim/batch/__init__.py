"""Sweeps at scale: grid expansion, seeded chunks, executors, Parquet shards, resume, CIs.

A sweep is a pure expansion of a scenario over a grid of dotted keys (docs/model.md 4, 8):

- **cells** are the cartesian product of the grid values, in a fixed order (keys in the
  order given, values in the order listed; the last key varies fastest);
- each cell gets its own root seed ``streams.cell_seed(root_seed, values)`` from the
  sweep's root seed and the canonical JSON of its resolved values (an empty grid has one
  cell whose seed is the root seed itself, so it reproduces ``mavsim run``); replication
  ``i`` of a cell depends only on (cell seed, i), never on workers, executors, execution
  order or chunking; its flight plan (the ``mission`` and ``landmarks`` streams) depends
  on (root seed, i) alone (``run.plan_seed``), so replication ``i`` of every cell flies
  the same plan: common random plans (docs/metrics.md; ``run.plan_seed: -1`` turns it off);
- **chunks** ``(cell, first, last)`` cut each cell's replications on a fixed grid of
  ``chunk_size`` replications, sized so that one chunk takes seconds by a cost model of
  the configuration (:func:`estimate_seconds_per_replication`; never by a wall-clock
  measurement, so the same command gives the same shard files; ``chunk_size`` overrides
  it);
- every chunk becomes one Parquet shard ``shards/chunk-<cell>-<first>-<last>.parquet``
  (``last`` inclusive), written atomically (temporary file + rename) by the worker, or by
  the parent for a remote Dask cluster that may not share the file system. The shard
  holds the :class:`~mavsim.records.ReplicationRecord` columns, one column per grid key
  (named by its dotted key) and ``cell``, and describes itself: its Parquet metadata
  (:func:`shard_identity`) holds the cell's values, the cell seed, the scenario hash and
  the terrain hash.

Before any worker starts, the parent builds (or downloads, into the cache) every distinct
terrain once and checks what would otherwise fail in every chunk (docs/model.md 9).

Chunks run on a ``concurrent.futures`` executor: in-process (one worker), a
``ProcessPoolExecutor`` (default: all cores) or Dask distributed
(``Client(address).get_executor()``, or a ``LocalCluster`` on loopback). A chunk whose
worker process dies is retried (the pool is recreated); a chunk that raises is reported
with its cell, seed and replications while the others go on.

``resume=True`` skips every chunk whose shard exists, after checking that the folder's
manifest describes the same sweep (the grid compared as sets, so the order of ``--grid``
options does not matter) on the same terrain (the loaded terrain's hash), so a sweep
killed by SIGINT or SIGKILL and resumed loses nothing and duplicates nothing. Shards are
matched to the manifest's cells **by value**, never by position: a shard whose hashes
differ from the manifest's is refused, naming the file; a damaged one (truncated,
unreadable, wrong schema) is set aside and run again. The folder is locked
(:func:`mavsim._atomic.lock_folder`) while a sweep writes it. A lost Dask scheduler (or a
cluster without workers for ``$MAVSIM_DASK_NO_WORKERS_S`` seconds, 10 by default) ends the
sweep with :class:`ClusterLostError`.

With ``target_ci=W`` a cell keeps receiving chunks until the 95% half-width of its
``target_metric`` (a rate of the summary, ``mission_success`` by default, with the
summary's interval on the effective trials, :func:`mavsim.analysis.rate_sums`) is below
``W``, or ``max_replications`` is reached. Each
decision is taken after a whole batch of chunks of that cell is in, so the replications a
cell ends with are themselves reproducible. The sequential stop makes the reported interval
slightly optimistic, as for any sequential design.

The parent never holds all rows: workers write shards (or, for a remote cluster, hand each
table to the parent, which writes it at once), the parent keeps a few counters per cell
and a bounded window of tasks in flight, and :func:`summarize_folder` reads the shards one
cell at a time.

The package, each module with one job (each imports only those above it):

- :mod:`~mavsim.batch.grid`: cells and seeds (the ``--grid`` parsing and merging with
  ``sweep:`` of :mod:`mavsim.scenario.grid`, re-exported);
- :mod:`~mavsim.batch.chunks`: chunks, the task a worker gets and what it reports;
- :mod:`~mavsim.batch.store`: the folder: shards, manifest, scan by value, resume;
- :mod:`~mavsim.batch.schedule`: the chunk grid, the cost model, the scheduler;
- :mod:`~mavsim.batch.worker`: one chunk in a worker;
- :mod:`~mavsim.batch.executors`: in-process, process pool, Dask; retries; cluster loss;
- :mod:`~mavsim.batch.summary`: the per-cell summary of a folder;
- :mod:`~mavsim.batch.driver`: :func:`run_sweep`.
"""

from __future__ import annotations

from mavsim.analysis import MEAN_METRICS, RATE_METRICS
from mavsim.batch.chunks import TARGET_METRIC, Chunk, ChunkFailure, ChunkOutcome, ChunkTask
from mavsim.batch.driver import SweepOptions, SweepResult, iter_failures, run_sweep
from mavsim.batch.executors import DASK_CONNECT_TIMEOUT_S, MAX_ATTEMPTS, ClusterLostError
from mavsim.batch.grid import (
    Cell,
    expand,
    grid_columns,
    merge_grid,
    parse_grid,
    parse_grid_item,
    tied_keys,
)
from mavsim.batch.schedule import (
    DEFAULT_CHUNK_S,
    choose_chunk_size,
    default_chunk_size,
    estimate_seconds_per_replication,
    iter_chunks,
    plan_chunks,
)
from mavsim.batch.store import (
    MANIFEST_FILE,
    SHARD_META_KEY,
    SHARDS_DIR,
    SUMMARY_CSV,
    SUMMARY_PARQUET,
    SWEEP_FORMAT,
    FolderShards,
    list_shards,
    read_manifest,
    read_rows,
    scan_shards,
    shard_identity,
)
from mavsim.batch.summary import SUMMARY_METRICS, summarize_folder, write_summary
from mavsim.batch.worker import run_chunk

__all__ = [
    "DASK_CONNECT_TIMEOUT_S",
    "DEFAULT_CHUNK_S",
    "MANIFEST_FILE",
    "MAX_ATTEMPTS",
    "MEAN_METRICS",
    "RATE_METRICS",
    "SHARDS_DIR",
    "SHARD_META_KEY",
    "SUMMARY_CSV",
    "SUMMARY_METRICS",
    "SUMMARY_PARQUET",
    "SWEEP_FORMAT",
    "TARGET_METRIC",
    "Cell",
    "Chunk",
    "ChunkFailure",
    "ChunkOutcome",
    "ChunkTask",
    "ClusterLostError",
    "FolderShards",
    "SweepOptions",
    "SweepResult",
    "choose_chunk_size",
    "default_chunk_size",
    "estimate_seconds_per_replication",
    "expand",
    "grid_columns",
    "iter_chunks",
    "iter_failures",
    "list_shards",
    "merge_grid",
    "parse_grid",
    "parse_grid_item",
    "plan_chunks",
    "read_manifest",
    "read_rows",
    "run_chunk",
    "run_sweep",
    "scan_shards",
    "shard_identity",
    "summarize_folder",
    "tied_keys",
    "write_summary",
]
