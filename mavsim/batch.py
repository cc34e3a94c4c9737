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
cluster without workers) ends the sweep with :class:`ClusterLostError`.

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
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import itertools
import json
import logging
import math
import multiprocessing
import os
import re
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from mavsim._atomic import is_disk_full
from mavsim.analysis import (
    MEAN_METRICS,
    RATE_METRICS,
    SUMMARY_COLUMNS,
    RateSums,
    rate_sums,
    rate_sums_columns,
)
from mavsim.errors import InputError, MavsimError, OutputError
from mavsim.limits import check_grid_cells
from mavsim.progress import Progress
from mavsim.scenario.grid import check_unique, parse_grid_item, tied_keys

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario

__all__ = [
    "MANIFEST_FILE",
    "MEAN_METRICS",
    "RATE_METRICS",
    "SHARDS_DIR",
    "SUMMARY_CSV",
    "SUMMARY_METRICS",
    "SUMMARY_PARQUET",
    "TARGET_METRIC",
    "Cell",
    "Chunk",
    "ChunkFailure",
    "ChunkOutcome",
    "ChunkTask",
    "ClusterLostError",
    "FolderShards",
    "SweepResult",
    "choose_chunk_size",
    "default_chunk_size",
    "estimate_seconds_per_replication",
    "expand",
    "grid_columns",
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
]

MANIFEST_FILE = "manifest.json"
SHARDS_DIR = "shards"
SUMMARY_PARQUET = "summary.parquet"
SUMMARY_CSV = "summary.csv"
#: Shard file names; temporary files (``.chunk-...tmp``) never match.
SHARD_RE = re.compile(r"^chunk-(\d+)-(\d+)-(\d+)\.parquet$")
#: The Parquet schema-metadata key of a shard's identity (:func:`shard_identity`).
SHARD_META_KEY = b"mavsim.shard"
#: Format of sweep folders whose shards describe themselves (format 1 did not).
SWEEP_FORMAT = 2
SHARD_FORMAT = 1

#: The run summary's metrics, each with ``M``, ``M_lo``, ``M_hi``, ``M_theory`` columns.
SUMMARY_METRICS: tuple[str, ...] = RATE_METRICS + MEAN_METRICS
_SUMMARY_COLUMNS = SUMMARY_COLUMNS
#: The default metric whose interval ``target_ci`` drives (``target_metric``).
TARGET_METRIC = "mission_success"

#: A chunk should take about this long (s): long enough to amortise task overhead.
DEFAULT_CHUNK_S = 2.0
#: ... and, when cut finer to balance the workers, at least this long (s).
MIN_CHUNK_S = 0.5
#: Chunks per worker aimed at when the sweep is long enough (load balance).
CHUNKS_PER_WORKER = 4
#: Attempts of a chunk whose worker process died before it is reported as failed.
MAX_ATTEMPTS = 3
#: How long to wait for a Dask scheduler before giving up (s).
DASK_CONNECT_TIMEOUT_S = 10.0
#: How long closing a Dask client may take (s), e.g. after its scheduler was lost.
DASK_CLOSE_TIMEOUT_S = 5.0
#: How often the parent checks that its executor can still run chunks (s).
CLUSTER_POLL_S = 1.0
#: A Dask cluster without any worker for this long is lost (s).
NO_WORKERS_GRACE_S = 10.0
#: Keys the command line controls; sweeping them would be ambiguous.
_RESERVED_KEYS = ("run.replications", "run.engine")
#: Manifest fields that must match for ``resume``.
_IDENTITY_KEYS = (
    "scenario_hash",
    "root_seed",
    "grid",
    "replications",
    "target_ci",
    "max_replications",
    "engine",
)

_log = logging.getLogger(__name__)


# -- grid parsing --------------------------------------------------------------------------


def parse_grid(items: Iterable[str]) -> dict[str, tuple[Any, ...]]:
    """Parse several ``--grid`` arguments into an ordered ``{key: values}`` mapping.

    Raises
    ------
    InputError
        For a malformed item or a key given twice.
    """
    grid: dict[str, tuple[Any, ...]] = {}
    for item in items:
        key, values = parse_grid_item(item)
        taken = {k for g in grid for k in tied_keys(g)}
        for k in tied_keys(key):
            if k in taken:
                raise InputError(f"{k} is given twice in the grid; list all its values once")
        grid[key] = values
    return grid


def grid_columns(grid: Iterable[str]) -> list[str]:
    """The grid-key columns of shards and summaries: every tied key on its own."""
    return [k for g in grid for k in tied_keys(g)]


def merge_grid(
    yaml_grid: Mapping[str, Sequence[Any]] | None, cli_grid: Mapping[str, Sequence[Any]]
) -> dict[str, tuple[Any, ...]]:
    """The grid of a sweep: the scenario's ``sweep:`` section, then ``--grid`` (which wins).

    A key given on the command line replaces the YAML values of that key and keeps its
    position; new keys are appended in command-line order. A tied entry (``a+b``) replaces
    every YAML entry that sets one of its keys.
    """
    grid = {k: tuple(v) for k, v in (yaml_grid or {}).items()}
    for k, v in cli_grid.items():
        mine = set(tied_keys(k))
        clashing = [g for g in grid if g != k and mine & set(tied_keys(g))]
        if clashing:
            # Rebuild so that the new entry takes the place of the first one it replaces.
            first = clashing[0]
            grid = {
                (k if g == first else g): (tuple(v) if g == first else vals)
                for g, vals in grid.items()
                if g == first or g not in clashing
            }
        else:
            grid[k] = tuple(v)
    check_grid_cells(grid)
    return grid


# -- expansion -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    """One point of the grid.

    Attributes
    ----------
    index : int
        Position in the expansion (0-based); the ``cell`` column.
    values : dict
        Dotted key -> resolved value (as the validated scenario holds it, plain types).
    key : str
        Canonical description: JSON of `values` with sorted keys.
    seed : int
        The cell's root seed (``run.seed`` of :attr:`scenario`).
    scenario : Scenario
        The validated scenario of the cell, with ``run.seed = seed``.
    scenario_hash : str
        :func:`mavsim.scenario.scenario_hash` of :attr:`scenario`.
    terrain_hash : str or None
        The hash of the cell's loaded terrain (set by :func:`run_sweep` once the terrain
        is built; None before).
    """

    index: int
    values: dict[str, Any]
    key: str
    seed: int
    scenario: Scenario
    scenario_hash: str = ""
    terrain_hash: str | None = None

    def describe(self) -> str:
        """``"swarm.size=5, errors.recognition=0.1"`` (or ``"(no grid)"``)."""
        if not self.values:
            return "(no grid)"
        return ", ".join(f"{k}={v}" for k, v in self.values.items())


def _dotted_get(data: Mapping[str, Any], key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _canonical(values: Mapping[str, Any]) -> str:
    return json.dumps(dict(values), sort_keys=True, separators=(",", ":"), default=str)


def _reason(exc: InputError) -> str:
    """The problems of a scenario error without the file name (the grid is not a file)."""
    problems = getattr(exc, "problems", None)
    if problems:
        return "; ".join(f"{p.key}: {p.message}" if p.key else p.message for p in problems)
    return str(exc)


def expand(scenario: Scenario, grid: Mapping[str, Sequence[Any]]) -> list[Cell]:
    """Expand a scenario over a grid into validated cells with their seeds.

    Every single value is first checked on its own with
    :func:`mavsim.scenario.replace_dotted` (so an error names the key and the value),
    then every combination. Nothing is written.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; ``run.seed`` is the sweep's root seed.
    grid : mapping
        Dotted key -> values, in the order of expansion.

    Returns
    -------
    list of Cell
        The cartesian product in a fixed order (last key fastest).

    Raises
    ------
    InputError
        For a reserved, unknown or invalid key or value.
    """
    from mavsim.scenario import replace_dotted, scenario_hash, scenario_to_dict
    from mavsim.sim.streams import cell_seed

    grid = {k: tuple(v) for k, v in grid.items()}
    columns = grid_columns(grid)
    repeated = sorted({k for k in columns if columns.count(k) > 1})
    if repeated:
        raise InputError(f"grid: {', '.join(repeated)} set by two grid entries")
    for key, values in grid.items():
        for k in tied_keys(key):
            if k in _RESERVED_KEYS:
                raise InputError(
                    f"grid {k}: cannot be swept; set the sweep's replications and engine instead"
                )
        if not values:
            raise InputError(f"grid {key}: empty list of values")
        check_unique(key, values)
        for v in values:
            try:
                replace_dotted(scenario, dict.fromkeys(tied_keys(key), v))
            except InputError as exc:
                raise InputError(f"grid: {key}={v!r}: {_reason(exc)}") from None
    root_seed = int(scenario.run.seed)
    keys = list(grid)
    cells: list[Cell] = []
    for index, combo in enumerate(itertools.product(*(grid[k] for k in keys))):
        raw = {k: v for key, v in zip(keys, combo, strict=True) for k in tied_keys(key)}
        try:
            resolved = replace_dotted(scenario, raw) if raw else scenario
        except InputError as exc:
            desc = ", ".join(f"{k}={v!r}" for k, v in raw.items())
            raise InputError(f"grid cell {index} ({desc}): {_reason(exc)}") from None
        plain = scenario_to_dict(resolved)
        cell_values = {k: _dotted_get(plain, k) for k in columns}
        seed = cell_seed(root_seed, cell_values) if cell_values else root_seed
        fixed = {"run.seed": seed}
        if resolved.run.plan_seed is None:  # common random plans (docs/metrics.md)
            fixed["run.plan_seed"] = root_seed
        cell_scn = replace_dotted(resolved, fixed)
        cells.append(
            Cell(
                index,
                cell_values,
                _canonical(cell_values),
                seed,
                cell_scn,
                scenario_hash(cell_scn),
            )
        )
    keys_seen = {c.key for c in cells}
    if len(keys_seen) != len(cells):
        raise InputError("grid: two cells resolve to the same values (e.g. 1 and 1.0)")
    return cells


def _grid_type(values: Sequence[Any]) -> str:
    """The Arrow type name of a grid column: one type for every shard of the sweep."""
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return "bool"
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return "int64"
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return "float64"
    if all(isinstance(v, str) for v in present):
        return "string"
    return "json"


def _grid_column(value: Any, type_name: str, n: int) -> pa.Array:
    if type_name == "json":
        return pa.array([json.dumps(value, default=str)] * n, type=pa.string())
    arrow = {
        "bool": pa.bool_(),
        "int64": pa.int64(),
        "float64": pa.float64(),
        "string": pa.string(),
    }[type_name]
    if value is not None and type_name == "float64":
        value = float(value)
    return pa.array([value] * n, type=arrow)


# -- chunks --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Chunk:
    """Replications ``first..last`` (inclusive) of one cell."""

    cell: int
    first: int
    last: int

    @property
    def size(self) -> int:
        """Number of replications."""
        return self.last - self.first + 1

    @property
    def shard_name(self) -> str:
        """File name of its shard."""
        return f"chunk-{self.cell}-{self.first}-{self.last}.parquet"


def plan_chunks(cell: int, start: int, stop: int, chunk_size: int, limit: int) -> list[Chunk]:
    """Chunks of one cell that cover replications ``[start, stop)``.

    Chunk ``j`` covers ``[j * chunk_size, min((j + 1) * chunk_size, limit) - 1]``: a fixed
    grid, so that the same replication always lands in the same shard. `start` must be on
    the grid; `stop` is rounded up to it.
    """
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    if start % chunk_size:
        raise ValueError("start must be a multiple of chunk_size")
    stop = min(stop, limit)
    return [
        Chunk(cell, first, min(first + chunk_size, limit) - 1)
        for first in range(start, stop, chunk_size)
    ]


def choose_chunk_size(
    seconds_per_replication: float,
    replications_per_cell: int,
    n_cells: int,
    workers: int,
    target_s: float = DEFAULT_CHUNK_S,
) -> int:
    """A chunk size that makes a chunk take about `target_s` seconds.

    Chunks are cut finer (down to :data:`MIN_CHUNK_S` of work) when that is needed to
    give every worker about :data:`CHUNKS_PER_WORKER` chunks, and never exceed a cell.
    """
    per_rep = max(float(seconds_per_replication), 1e-9)
    by_time = math.ceil(target_s / per_rep)
    by_balance = math.ceil(replications_per_cell * n_cells / (CHUNKS_PER_WORKER * workers))
    floor = math.ceil(MIN_CHUNK_S / per_rep)
    size = min(by_time, max(by_balance, floor))
    return max(1, min(size, replications_per_cell))


# -- running one chunk (in a worker) ---------------------------------------------------------


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs to run one chunk (picklable).

    ``shard_path`` None means: return the table to the parent, which writes it.
    """

    chunk: Chunk
    seed: int
    values: tuple[tuple[str, Any], ...]
    grid_types: tuple[tuple[str, str], ...]
    scenario: Scenario
    engine: str
    shard_path: str | None
    cell_key: str = ""
    scenario_hash: str = ""
    terrain_hash: str | None = None
    attempt: int = 0
    target_metric: str = TARGET_METRIC

    def describe(self) -> str:
        """Cell, values, seed and replications, for error messages."""
        vals = ", ".join(f"{k}={v}" for k, v in self.values) or "no grid"
        c = self.chunk
        return f"cell {c.cell} ({vals}), seed {self.seed}, replications {c.first}-{c.last}"


@dataclass(frozen=True)
class ChunkOutcome:
    """What a finished chunk reports to the parent: counters, never all rows."""

    chunk: Chunk
    rows: int
    recognition: RateSums  # the target-ci metric's sums over the chunk's replications
    wall_s: float
    table: pa.Table | None = None


@dataclass(frozen=True)
class ChunkFailure:
    """A chunk that raised (or whose worker kept dying)."""

    chunk: Chunk
    seed: int
    values: dict[str, Any]
    error: str
    disk_full: bool = False

    def __str__(self) -> str:
        vals = ", ".join(f"{k}={v}" for k, v in self.values.items()) or "no grid"
        c = self.chunk
        return (
            f"chunk failed: cell {c.cell} ({vals}), seed {self.seed}, "
            f"replications {c.first}-{c.last}: {self.error}"
        )


#: Per-process cache of prepared terrains (terrain, landmark graph, next hops): a worker
#: mostly receives consecutive chunks of one cell. Small, to keep memory flat.
_PREPARED: dict[str, Any] = {}
_PREPARED_MAX = 4


def _prepare_key(scenario: Scenario) -> str:
    """What :func:`mavsim.sim.prepare.prepare` depends on, as a hash.

    Terrain, landmarks, mission, energy and model; the root seed only when it draws a
    landmark set or a plan shared by all replications. Cells that differ elsewhere (e.g.
    ``swarm.size``, the errors) share one prepared terrain, as ``Prepared`` allows.
    """
    from mavsim.scenario import scenario_to_dict
    from mavsim.sim.streams import plan_seed_of

    data = scenario_to_dict(scenario)
    lm, mission = scenario.landmarks, scenario.mission
    seeded = (lm.select == "random" and not lm.per_replication) or not mission.per_replication
    key = {k: data[k] for k in ("model", "terrain", "landmarks", "mission", "energy")}
    key["seed"] = plan_seed_of(scenario) if seeded else None  # the plan streams' root
    text = json.dumps(key, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _prepared_for(scenario: Scenario) -> Any:
    from mavsim.sim.prepare import prepare

    key = _prepare_key(scenario)
    prepared = _PREPARED.pop(key, None)
    if prepared is None:
        while len(_PREPARED) >= _PREPARED_MAX:
            _PREPARED.pop(next(iter(_PREPARED)))  # least recently used first
        prepared = prepare(scenario)
    _PREPARED[key] = prepared  # (re)inserted last: the most recently used
    return prepared


def shard_identity(task: ChunkTask) -> dict[str, Any]:
    """What a shard says about itself (its Parquet metadata under :data:`SHARD_META_KEY`).

    The cell's values (canonical JSON, the key that matches it to a manifest cell), the
    cell seed, the cell scenario's hash, the terrain hash and the replications.
    """
    c = task.chunk
    return {
        "kind": "mavsim-shard",
        "format": SHARD_FORMAT,
        "cell": c.cell,
        "first": c.first,
        "last": c.last,
        "cell_key": task.cell_key,
        "seed": int(task.seed),
        "scenario_hash": task.scenario_hash,
        "terrain_hash": task.terrain_hash,
    }


def shard_table(records: Sequence[Any], task: ChunkTask) -> pa.Table:
    """The shard of a chunk: record columns, one column per grid key, then ``cell``.

    The schema metadata carries :func:`shard_identity`, so the file describes itself.
    """
    from mavsim.records import records_table

    table = records_table(records)
    n = table.num_rows
    types = dict(task.grid_types)
    for key, value in task.values:
        table = table.append_column(key, _grid_column(value, types[key], n))
    table = table.append_column("cell", pa.array([task.chunk.cell] * n, type=pa.int64()))
    meta = dict(table.schema.metadata or {})
    meta[SHARD_META_KEY] = json.dumps(shard_identity(task), sort_keys=True).encode()
    return table.replace_schema_metadata(meta)


def run_chunk(task: ChunkTask) -> ChunkOutcome:
    """Simulate one chunk and write (or return) its shard. Runs in a worker.

    Raises
    ------
    MavsimError
        If the engine does not return exactly the requested replications.
    """
    from mavsim.records import write_parquet_atomic
    from mavsim.sim import simulate

    t0 = time.perf_counter()
    c = task.chunk
    prepared = _prepared_for(task.scenario)
    if task.terrain_hash is not None and prepared.terrain_hash != task.terrain_hash:
        # e.g. the map file was edited while the sweep ran: never mix two maps in a cell
        raise MavsimError(
            f"the terrain changed during the sweep (hash {prepared.terrain_hash[:12]}, "
            f"the sweep's {task.terrain_hash[:12]})"
        )
    result = simulate(
        task.scenario,
        replications=range(c.first, c.last + 1),
        engine=task.engine,
        prepared=prepared,
    )
    records = sorted(result.records, key=lambda r: r.replication)
    got = [r.replication for r in records]
    if got != list(range(c.first, c.last + 1)):
        raise MavsimError(f"engine returned replications {got[:3]}... for {c.first}-{c.last}")
    table = shard_table(records, task)
    rec = rate_sums(table, task.target_metric)
    if task.shard_path is not None:
        write_parquet_atomic(table, task.shard_path)
        out_table = None
    else:
        out_table = table
    return ChunkOutcome(c, len(records), rec, time.perf_counter() - t0, out_table)


# -- executors -----------------------------------------------------------------------------


class _Executor:
    """A concurrent.futures executor that can be recreated after a worker died."""

    kind = "inline"

    def __init__(self) -> None:
        self.capacity = 1
        self.workers_write = True

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        future: cf.Future[Any] = cf.Future()
        try:
            future.set_result(fn(task))
        except Exception as exc:  # reported per chunk by the caller
            future.set_exception(exc)
        return future

    def restart(self) -> None:
        """Replace broken workers (nothing to do in-process)."""

    def lost(self) -> str | None:
        """What was lost if the executor can no longer run anything (else None)."""
        return None

    def shutdown(self, *, cancel: bool) -> None:
        """Release the workers; with `cancel`, stop outstanding work now."""

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": self.capacity}


def _worker_init(lifeline: Any) -> None:
    """Set up a pool worker: leave Ctrl-C to the parent, and die with it.

    A worker blocked on the task queue never notices that the parent was killed
    (SIGKILL), so a daemon thread waits on the read end of a pipe whose only writer is
    the parent; it reads EOF when the parent is gone and ends the worker. A chunk then
    stops mid-way and leaves at most a temporary file, which resume removes.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        with contextlib.suppress(EOFError, OSError):
            lifeline.recv()  # nothing is ever sent: this returns only at EOF
        os._exit(1)

    threading.Thread(target=watch, name="mavsim-lifeline", daemon=True).start()


#: Modules the fork server imports once, so that new workers start in milliseconds.
_PRELOAD = (
    "mavsim.batch",
    "mavsim.records",
    "mavsim.analysis",
    "mavsim.sim",
    "mavsim.sim.prepare",
    "mavsim.sim.engine",
    "mavsim.sim.fast",
)


class _ProcessExecutor(_Executor):
    kind = "process"

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.capacity = workers
        methods = multiprocessing.get_all_start_methods()
        # Never plain fork: the parent may run threads (e.g. a Dask client), and a forked
        # worker would inherit the write end of the lifeline pipe below.
        method = "forkserver" if "forkserver" in methods else "spawn"
        self._ctx = multiprocessing.get_context(method)
        if method == "forkserver":
            # Workers fork from a server that has imported the engines once.
            self._ctx.set_forkserver_preload(list(_PRELOAD))
        self._pool, self._lifeline = self._new()

    def _new(self) -> tuple[cf.ProcessPoolExecutor, Any]:
        # Only this process holds the write end: when it dies, even by SIGKILL, the
        # workers read EOF and exit instead of lingering.
        read_end, write_end = self._ctx.Pipe(duplex=False)
        pool = cf.ProcessPoolExecutor(
            max_workers=self.capacity,
            mp_context=self._ctx,
            initializer=_worker_init,
            initargs=(read_end,),
        )
        return pool, write_end

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        return self._pool.submit(fn, task)

    def restart(self) -> None:
        self._stop(cancel=True)
        self._pool, self._lifeline = self._new()

    def _stop(self, *, cancel: bool) -> None:
        if cancel:
            # Stop at once: a killed chunk leaves only a temporary file, which is ignored.
            procs = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                with contextlib.suppress(Exception):
                    p.terminate()
        else:
            self._pool.shutdown(wait=True)
        self._lifeline.close()

    def shutdown(self, *, cancel: bool) -> None:
        self._stop(cancel=cancel)


def _quiet_loggers(prefix: str) -> dict[str, int]:
    """Set `prefix` and its loggers that have a level of their own to CRITICAL.

    Returns their previous levels. (A child's own level, as Dask's logging configuration
    sets, wins over its parent's, so the parent alone is not enough.)
    """
    names = [prefix] + [
        n
        for n, lg in logging.root.manager.loggerDict.items()
        if n.startswith(prefix + ".") and isinstance(lg, logging.Logger) and lg.level
    ]
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL)
    return levels


class _DaskExecutor(_Executor):
    kind = "dask"

    def __init__(self, address: str, workers: int | None) -> None:
        super().__init__()
        try:
            import distributed
        except ImportError:
            raise InputError(
                "dask: needs Dask distributed, an optional extra: pip install 'mavsim[dask]'"
            ) from None
        self.address = address
        self._cluster: Any = None
        # The client logs every dropped connection with a traceback; a lost scheduler or
        # worker is reported by this module in one line instead (see lost()).
        # tornado and asyncio log the futures a lost connection cancels ("Exception in
        # callback ... FutureCancelledError"), which would add lines to the one we print.
        self._log_levels = {
            name: level
            for prefix in ("distributed", "tornado", "asyncio")
            for name, level in _quiet_loggers(prefix).items()
        }
        self._was_lost = False
        try:
            if address == "local":
                n = workers or os.cpu_count() or 1
                self._cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                self._client = distributed.Client(self._cluster)
            else:
                self._client = distributed.Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            self._close()
            raise InputError(f"dask: {address}: cannot reach the scheduler ({exc})") from None
        # A remote cluster may not see our disk: workers return tables, the parent writes.
        self.workers_write = address == "local"
        self.capacity = max(sum(self._client.nthreads().values()), 1)
        # Tasks of a worker that dies are rescheduled by the scheduler itself.
        self._executor = self._client.get_executor(pure=False)
        self._no_workers_since: float | None = None
        self._polled = 0.0

    def lost(self) -> str | None:
        what = self._check_lost()
        self._was_lost |= what is not None
        return what

    def _check_lost(self) -> str | None:
        # The client stops "running" as soon as its connection to the scheduler drops,
        # and cancels every future; nothing finishes after that (the command would hang).
        if self._client.status != "running":
            return f"lost the Dask scheduler at {self.address}"
        now = time.monotonic()
        if now - self._polled < CLUSTER_POLL_S:
            return None
        self._polled = now
        try:
            workers = self._client.scheduler_info(n_workers=-1).get("workers", {})
        except Exception:  # the scheduler went away between the two checks
            return f"lost the Dask scheduler at {self.address}"
        if workers:
            self._no_workers_since = None
            return None
        # A new worker may join soon (e.g. a restarted one); a cluster without workers
        # for a while, though, will never finish the sweep.
        if self._no_workers_since is None:
            self._no_workers_since = now
        if now - self._no_workers_since >= NO_WORKERS_GRACE_S:
            return f"lost every worker of the Dask cluster at {self.address}"
        return None

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        return self._executor.submit(fn, task)

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            if getattr(self, "_client", None) is not None:
                # bounded: closing a client whose scheduler is gone must not hang
                self._client.close(timeout=DASK_CLOSE_TIMEOUT_S)
        with contextlib.suppress(Exception):
            if self._cluster is not None:
                self._cluster.close()
        if not self._was_lost:
            # After a loss the client's own threads still log their reconnection attempts.
            for name, level in self._log_levels.items():
                logging.getLogger(name).setLevel(level)

    def shutdown(self, *, cancel: bool) -> None:
        with contextlib.suppress(Exception):
            self._executor.shutdown(wait=not cancel)
        self._close()

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "address": self.address, "workers": self.capacity}


def _make_executor(workers: int | None, dask: str | None) -> _Executor:
    if workers is not None and workers < 1:
        raise InputError(f"workers: {workers}; give at least 1")
    if dask is not None:
        if workers is not None and dask != "local":
            raise InputError(
                "workers: applies to the local pool or a local Dask cluster, not "
                f"to the cluster at {dask}"
            )
        return _DaskExecutor(dask, workers)
    n = workers if workers is not None else (os.cpu_count() or 1)
    return _Executor() if n == 1 else _ProcessExecutor(n)


# -- the scheduler -------------------------------------------------------------------------


@dataclass
class _CellState:
    cell: Cell
    limit: int  # replications of the chunk grid: R (fixed) or the cap (target)
    planned: int = 0  # replications [0, planned) are scheduled
    outstanding: int = 0  # chunks of the current batch not yet in
    rows: int = 0
    recognition: RateSums = field(default_factory=RateSums)
    failed: bool = False
    stopped: str | None = None


@dataclass
class SweepResult:
    """The outcome of :func:`run_sweep`.

    Attributes
    ----------
    out_dir : Path
        The sweep folder.
    manifest : dict
        Its manifest.
    summary : pandas.DataFrame
        One row per cell (see :func:`summarize_folder`).
    failures : list of ChunkFailure
        Chunks that raised; their cells are incomplete.
    chunks_run, chunks_skipped : int
        Chunks simulated now, and chunks found on disk (resume).
    replications_run : int
        Replications simulated now.
    wall_s : float
        Wall time of the run.
    notes : list of str
        Things done that the user should hear of (e.g. a damaged shard set aside).
    write_error : MavsimError or None
        Why shards or the summary could not be written (a full disk); finished shards
        are kept and ``--resume`` continues.
    """

    out_dir: Path
    manifest: dict[str, Any]
    summary: pd.DataFrame
    failures: list[ChunkFailure] = field(default_factory=list)
    chunks_run: int = 0
    chunks_skipped: int = 0
    replications_run: int = 0
    wall_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    write_error: MavsimError | None = None

    @property
    def ok(self) -> bool:
        """True when no chunk failed and everything was written."""
        return not self.failures and self.write_error is None


class _Scheduler:
    """Decides which chunks to run, per cell, in batches; drives the executor."""

    def __init__(
        self,
        cells: Sequence[Cell],
        *,
        out_dir: Path,
        replications: int,
        chunk_size: int,
        target_ci: float | None,
        cap: int,
        engine: str,
        target_metric: str = TARGET_METRIC,
        grid_types: Mapping[str, str],
        existing: set[Chunk],
        progress: Progress,
    ) -> None:
        self.cells = cells
        self.shards = out_dir / SHARDS_DIR
        self.replications = replications
        self.chunk_size = chunk_size
        self.target_ci = target_ci
        self.target_metric = target_metric
        self.engine = engine
        self.grid_types = tuple(grid_types.items())
        self.existing = existing
        self.progress = progress
        limit = cap if target_ci is not None else replications
        self.states = [_CellState(c, limit) for c in cells]
        self.queue: deque[ChunkTask] = deque()
        self.failures: list[ChunkFailure] = []
        self.chunks_run = 0
        self.chunks_skipped = 0
        self.replications_run = 0

    # batches -------------------------------------------------------------------------

    def start(self) -> None:
        for st in self.states:
            self._plan(st, min(self.replications, st.limit))

    def _plan(self, st: _CellState, stop: int) -> None:
        """Schedule the chunks of `st` up to replication `stop` (one batch)."""
        chunks = plan_chunks(st.cell.index, st.planned, stop, self.chunk_size, st.limit)
        if not chunks:
            self._finish(st)
            return
        st.planned = chunks[-1].last + 1
        st.outstanding = len(chunks)
        for chunk in chunks:
            if chunk in self.existing:
                self.chunks_skipped += 1
                self._absorb(st, chunk, *self._counts_on_disk(chunk))
            else:
                self.progress.total += chunk.size
                self.queue.append(self._task(st.cell, chunk))

    def _counts_on_disk(self, chunk: Chunk) -> tuple[int, RateSums]:
        if self.target_ci is None:
            return chunk.size, RateSums()
        columns = list(rate_sums_columns(self.target_metric))
        t = pq.read_table(self.shards / chunk.shard_name, columns=columns)
        return t.num_rows, rate_sums(t, self.target_metric)

    def _task(self, cell: Cell, chunk: Chunk) -> ChunkTask:
        return ChunkTask(
            chunk=chunk,
            seed=cell.seed,
            values=tuple(cell.values.items()),
            grid_types=self.grid_types,
            scenario=cell.scenario,
            engine=self.engine,
            shard_path=str(self.shards / chunk.shard_name),
            cell_key=cell.key,
            scenario_hash=cell.scenario_hash,
            terrain_hash=cell.terrain_hash,
            target_metric=self.target_metric,
        )

    def _absorb(self, st: _CellState, chunk: Chunk, rows: int, sums: RateSums) -> None:
        st.rows += rows
        st.recognition = st.recognition + sums
        st.outstanding -= 1
        if st.outstanding == 0:
            self._next_batch(st)

    def _next_batch(self, st: _CellState) -> None:
        if st.failed:
            st.stopped = "incomplete"
            return
        if self.target_ci is None or st.planned >= st.limit:
            self._finish(st)
            return
        half = _half_width(st.recognition)
        if half < self.target_ci:
            st.stopped = "target"
            return
        if st.recognition.n == 0 or not math.isfinite(half):
            want = 2 * st.planned
        else:
            # The half-width shrinks like 1/sqrt(n): aim a little past the estimate.
            want = math.ceil(st.planned * (half / self.target_ci) ** 2 * 1.05)
        self._plan(st, max(want, st.planned + 1))

    def _finish(self, st: _CellState) -> None:
        if st.failed:
            st.stopped = "incomplete"
        elif self.target_ci is None:
            st.stopped = "fixed"
        else:
            half = _half_width(st.recognition)
            st.stopped = "target" if half < self.target_ci else "cap"

    # results -------------------------------------------------------------------------

    def done(self, task: ChunkTask, outcome: ChunkOutcome) -> None:
        if outcome.table is not None:
            from mavsim.records import write_parquet_atomic

            write_parquet_atomic(outcome.table, self.shards / task.chunk.shard_name)
        self.chunks_run += 1
        self.replications_run += outcome.rows
        st = self.states[task.chunk.cell]
        self._absorb(st, task.chunk, outcome.rows, outcome.recognition)
        self._tick(outcome.rows)

    def failed(self, task: ChunkTask, error: str, *, disk_full: bool = False) -> None:
        cell = self.cells[task.chunk.cell]
        failure = ChunkFailure(task.chunk, cell.seed, dict(cell.values), error, disk_full)
        self.failures.append(failure)
        st = self.states[task.chunk.cell]
        st.failed = True
        st.outstanding -= 1
        if st.outstanding == 0:
            self._next_batch(st)
        self._tick(task.chunk.size)

    def _tick(self, n: int) -> None:
        finished = sum(1 for s in self.states if s.stopped is not None)
        self.progress.update(n, info=f"{finished}/{len(self.states)} cells")


def _half_width(sums: RateSums) -> float:
    if sums.n <= 0:
        return math.inf
    lo, hi = sums.interval()
    return (hi - lo) / 2.0


class ClusterLostError(OutputError):
    """The executor can no longer run chunks (Dask scheduler or every worker lost).

    Attributes
    ----------
    what : str
        What was lost.
    kept : int
        Finished shards in the sweep folder (``--resume`` keeps them).
    """

    def __init__(self, what: str, kept: int, folder: Path) -> None:
        self.what, self.kept, self.folder = what, kept, folder
        super().__init__(
            f"{what}; {kept} finished chunks are kept in {folder}; resume the sweep to "
            "finish (on another cluster or with other workers)"
        )


class _LostError(Exception):
    """Raised inside :func:`_drive` when the executor is lost (see ClusterLostError)."""


def _drive(
    sched: _Scheduler,
    executor: _Executor,
    fn: Callable[[ChunkTask], ChunkOutcome],
) -> None:
    """Run the scheduler's queue on the executor until every cell has stopped.

    Raises
    ------
    _LostError
        If the executor reports that it can no longer run anything.
    """
    inflight: dict[cf.Future[Any], ChunkTask] = {}
    # A bounded window keeps the workers fed without queueing the whole sweep at once.
    limit = 1 if executor.kind == "inline" else 2 * executor.capacity
    while sched.queue or inflight:
        lost = executor.lost()
        if lost:
            raise _LostError(lost)
        broken = False
        while sched.queue and len(inflight) < limit and not broken:
            # A chunk retried after a worker died runs alone, so that a chunk that kills
            # its worker every time uses up its own attempts and nobody else's.
            suspect = sched.queue[0].attempt > 0
            if suspect and inflight:
                break
            task = sched.queue.popleft()
            if not executor.workers_write:
                task = _replace_task(task, shard_path=None)
            try:
                inflight[executor.submit(fn, task)] = task
            except BrokenProcessPool:
                broken = True
                _worker_died(sched, task)
            except Exception:
                sched.queue.appendleft(task)
                lost = executor.lost()
                if lost:
                    raise _LostError(lost) from None
                raise
            if suspect:
                break
        if not broken and inflight:
            # A timeout, so that a lost cluster (futures that never finish) is noticed.
            finished, _ = cf.wait(
                list(inflight), timeout=CLUSTER_POLL_S, return_when=cf.FIRST_COMPLETED
            )
            for fut in finished:
                broken |= _collect(sched, fut, inflight.pop(fut))
        if broken:
            # Every outstanding future of a broken pool fails: collect them, then resubmit.
            for fut in cf.as_completed(list(inflight)):
                _collect(sched, fut, inflight.pop(fut))
            executor.restart()


def _replace_task(task: ChunkTask, **changes: Any) -> ChunkTask:
    from dataclasses import replace

    return replace(task, **changes)


def _worker_died(sched: _Scheduler, task: ChunkTask) -> None:
    """Retry a chunk whose worker process died, up to :data:`MAX_ATTEMPTS` attempts."""
    if task.attempt + 1 >= MAX_ATTEMPTS:
        hint = ""
        if sched.chunks_run == 0:
            # Typical cause: the workers re-import the main script and fail there.
            hint = (
                " before any chunk finished (does the calling script guard its entry point "
                "with `if __name__ == '__main__':`? A script read from stdin cannot start "
                "worker processes; use workers=1 there)"
            )
        sched.failed(task, f"its worker process died {MAX_ATTEMPTS} times{hint}")
    else:
        sched.queue.appendleft(_replace_task(task, attempt=task.attempt + 1))


def _collect(sched: _Scheduler, fut: cf.Future[Any], task: ChunkTask) -> bool:
    """Hand a finished future to the scheduler; True if its worker process died."""
    if fut.cancelled():
        # Only a lost Dask scheduler cancels our futures: run the chunk again later (the
        # drive loop notices the loss and stops first).
        sched.queue.appendleft(task)
        return False
    try:
        outcome = fut.result()
    except BrokenProcessPool:
        _worker_died(sched, task)
        return True
    except cf.CancelledError:
        sched.queue.appendleft(task)
        return False
    except Exception as exc:
        sched.failed(task, _describe_error(exc), disk_full=is_disk_full(exc))
        return False
    try:
        sched.done(task, outcome)
    except OSError as exc:  # the parent writes the shard of a remote worker
        sched.failed(task, _describe_error(exc), disk_full=is_disk_full(exc))
    return False


def _describe_error(exc: BaseException) -> str:
    """One line for a chunk's error (an OSError as its reason and file)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        return f"{exc.strerror}{where}"
    return f"{type(exc).__name__}: {exc}"


# -- manifest ------------------------------------------------------------------------------


def read_manifest(
    path: str | os.PathLike[str], kinds: Sequence[str] = ("mavsim-sweep",)
) -> dict[str, Any]:
    """Read the manifest of a sweep folder (or, with `kinds`, of a run folder).

    Parameters
    ----------
    path : path-like
        The folder.
    kinds : sequence of str
        Accepted ``kind`` fields: ``"mavsim-sweep"`` and/or ``"mavsim-run"``.

    Raises
    ------
    InputError
        If `path` is not such a folder, or its manifest is damaged (unreadable JSON, a
        missing or mistyped field); one line naming the file and the field.
    """
    folder = Path(path)
    mpath = folder / MANIFEST_FILE
    if not mpath.is_file():
        raise InputError(f"{folder}: not a sweep folder (no {MANIFEST_FILE})")
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{mpath}: damaged manifest, not readable JSON ({reason})") from None
    if not isinstance(manifest, dict) or manifest.get("kind") not in kinds:
        what = "a sweep" if tuple(kinds) == ("mavsim-sweep",) else "a sweep or a run"
        raise InputError(f"{mpath}: not the manifest of {what}")
    problem = _manifest_problem(manifest)
    if problem:
        raise InputError(f"{mpath}: damaged manifest: {problem}")
    return manifest


#: Fields every manifest needs, per kind, with their JSON types.
_MANIFEST_FIELDS: dict[str, tuple[tuple[str, type | tuple[type, ...]], ...]] = {
    "mavsim-run": (("scenario", dict),),
    "mavsim-sweep": (
        ("scenario", dict),
        ("grid", dict),
        ("cells", list),
        ("replications", int),
        ("chunk_size", int),
        ("scenario_hash", str),
    ),
}
_CELL_FIELDS: tuple[tuple[str, type | tuple[type, ...]], ...] = (
    ("cell", int),
    ("values", dict),
    ("key", str),
    ("seed", int),
)


def _manifest_problem(manifest: Mapping[str, Any]) -> str | None:
    """What is missing or mistyped in a manifest (None if it is usable)."""
    for name, kind in _MANIFEST_FIELDS[str(manifest["kind"])]:
        if not isinstance(manifest.get(name), kind):
            return f"field {name!r} is missing or not a {getattr(kind, '__name__', kind)}"
    if manifest["kind"] == "mavsim-run":
        return None
    if manifest["chunk_size"] < 1 or manifest["replications"] < 1:
        return "chunk_size and replications must be at least 1"
    for i, entry in enumerate(manifest["cells"]):
        if not isinstance(entry, dict):
            return f"cells[{i}] is not an object"
        for name, kind in _CELL_FIELDS:
            if not isinstance(entry.get(name), kind):
                return f"cells[{i}].{name} is missing or not a {getattr(kind, '__name__', kind)}"
        if entry["cell"] != i:
            return f"cells[{i}].cell is {entry['cell']}, expected {i}"
    return None


def _jsonable_grid(grid: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    return json.loads(json.dumps({k: list(v) for k, v in grid.items()}, default=str))


# -- the cost model ------------------------------------------------------------------------

#: Seconds per replication: (fixed, per MAV and mission segment), by engine; measured on
#: the 10 x 10 grid of the ``paper`` model. Only the order of magnitude matters.
_COST_S: dict[str, tuple[float, float]] = {"des": (5e-4, 2e-5), "fast": (3e-5, 1e-6)}
#: Extra cost factors: the ``mavsim-java`` model flies the streets round by round.
_MODEL_FACTOR: dict[str, float] = {"paper": 1.0, "mavsim-java": 4.0}


def estimate_seconds_per_replication(scenario: Scenario, engine: str) -> float:
    """A deterministic estimate of the cost of one replication (s), from the configuration.

    A cost model, not a measurement: the same command always gets the same chunks (and
    so the same shard files), whatever the load of the machine.
    """
    name = engine
    if engine == "auto":
        from mavsim.sim import fast_available

        name = "des"
        if fast_available():
            from mavsim.sim.fast import fast_applicable

            name = "fast" if fast_applicable(scenario)[0] else "des"
    fixed, per_unit = _COST_S.get(name, _COST_S["des"])
    segments = scenario.mission.segments or len(scenario.mission.landmarks) or 5
    units = max(int(scenario.swarm.size), 1) * max(int(segments), 1)
    return (fixed + per_unit * units) * _MODEL_FACTOR.get(scenario.model, 1.0)


def default_chunk_size(cells: Sequence[Cell], engine: str, replications: int, workers: int) -> int:
    """The chunk size of a sweep without ``chunk_size``: :func:`choose_chunk_size` of the
    cost model's mean over the first and last cells."""
    picks = [cells[0]] if len(cells) == 1 else [cells[0], cells[-1]]
    per_rep = float(np.mean([estimate_seconds_per_replication(c.scenario, engine) for c in picks]))
    return choose_chunk_size(per_rep, replications, len(cells), workers)


# -- checks made once, in the parent ------------------------------------------------------


def _prepare_cells(cells: Sequence[Cell]) -> list[Cell]:
    """Build (or download) every distinct terrain once, here, before any worker starts.

    What would fail in every chunk fails once, now: a terrain that cannot be loaded (an
    offline download, a missing file), too few landmarks, ``tie_break: legacy_hash`` on a
    map without line numbers. A download is cached, so workers read the cache.

    Returns
    -------
    list of Cell
        The cells with :attr:`Cell.terrain_hash` set.
    """
    from dataclasses import replace

    from mavsim.errors import EngineError

    hashes: dict[str, str] = {}
    out = []
    for cell in cells:
        key = _prepare_key(cell.scenario)
        if key not in hashes:
            prepared = _prepared_for(cell.scenario)  # a TerrainError names the terrain
            if cell.scenario.decision.tie_break == "legacy_hash":
                g = prepared.terrain.graph
                if not all("line" in d for _, d in g.nodes(data=True)):
                    raise EngineError(
                        f"cell {cell.index} ({cell.describe()}): decision.tie_break "
                        "legacy_hash needs a legacy map (vertices.txt line numbers); use "
                        "tie_break: random on other terrains"
                    )
            hashes[key] = str(prepared.terrain_hash)
        out.append(replace(cell, terrain_hash=hashes[key]))
    return out


# -- the sweep -----------------------------------------------------------------------------


def _check_fast(cells: Sequence[Cell]) -> None:
    """``engine="fast"``: every cell must be one the vectorised engine can simulate."""
    from mavsim.errors import EngineError
    from mavsim.sim import fast_available

    if not fast_available():
        raise EngineError("run.engine: the fast engine (mavsim.sim.fast) is not available")
    from mavsim.sim.fast import fast_applicable

    for cell in cells:
        ok, reason = fast_applicable(cell.scenario)
        if not ok:
            raise EngineError(
                f"run.engine: fast cannot simulate cell {cell.index} ({cell.describe()}): "
                f"{reason}; use engine auto or des"
            )


def write_summary(summary: pd.DataFrame, out_dir: str | os.PathLike[str]) -> None:
    """Write ``summary.parquet`` and ``summary.csv`` into a sweep folder, as a pair.

    Both files are written to temporary files first and renamed only when both are
    complete, so a failure (a full disk) leaves the old pair, never one new and one old.
    """
    from mavsim._atomic import atomic_path

    folder = Path(out_dir)
    table = pa.Table.from_pandas(summary, preserve_index=False)
    with contextlib.ExitStack() as stack:
        pq_tmp = stack.enter_context(atomic_path(folder / SUMMARY_PARQUET))
        csv_tmp = stack.enter_context(atomic_path(folder / SUMMARY_CSV))
        pq.write_table(table, pq_tmp, compression="zstd")
        csv_tmp.write_text(summary.to_csv(index=False), encoding="utf-8")
        # leaving the stack renames the CSV, then the Parquet file


def _normal_grid(grid: Mapping[str, Sequence[Any]]) -> dict[str, list[str]]:
    """A grid as a set of keys with sets of values.

    The order of keys and values does not change which cells a sweep has (and cells are
    matched by value), so it does not make another sweep.
    """
    jsonable = _jsonable_grid(grid)
    return {
        k: sorted(json.dumps(v, sort_keys=True) for v in jsonable[k]) for k in sorted(jsonable)
    }


def _check_options(
    scenario: Scenario,
    replications: int | None,
    target_ci: float | None,
    max_replications: int | None,
    chunk_size: int | None,
    target_metric: str | None = None,
) -> tuple[int, int]:
    """Replications per cell and the cap per cell; InputError for bad options."""
    reps = int(scenario.run.replications if replications is None else replications)
    if reps < 1:
        raise InputError(f"replications: {reps}; give at least 1")
    if target_ci is not None:
        if not 0 < target_ci < 0.5:
            raise InputError(f"target_ci: {target_ci}; give a half-width in (0, 0.5)")
        cap = int(max_replications) if max_replications is not None else 10 * reps
        if (target_metric or TARGET_METRIC) not in RATE_METRICS:
            raise InputError(f"target_metric: {target_metric}; allowed: {', '.join(RATE_METRICS)}")
        if cap < reps:
            raise InputError(f"max_replications: {cap}; must be at least the replications, {reps}")
    else:
        if max_replications is not None:
            raise InputError("max_replications: applies only with a target_ci")
        if target_metric is not None:
            raise InputError("target_metric: applies only with a target_ci")
        cap = reps
    if chunk_size is not None and chunk_size < 1:
        raise InputError(f"chunk_size: {chunk_size}; give at least 1")
    return reps, cap


def _resume_cells(
    folder: Path, old: Mapping[str, Any], request: Mapping[str, Any], cells: Sequence[Cell]
) -> list[Cell]:
    """Check that `old` (the folder's manifest) is the asked sweep; number cells as it does.

    Cells are matched by value, so the grid may be given in another order.

    Raises
    ------
    InputError
        For another sweep, an older folder format, or a changed terrain (one line each).
    """
    from dataclasses import replace

    if int(old.get("format", 1)) < SWEEP_FORMAT:
        raise InputError(
            f"{folder}: written by an older mavsim whose shards do not describe their "
            "cell, so it cannot be resumed safely; repeat the sweep into another folder"
        )
    diffs = [
        f"{k}: folder has {old.get(k)!r}, asked {request[k]!r}"
        for k in _IDENTITY_KEYS
        if k != "grid" and old.get(k) != request[k]
    ]
    if _normal_grid(old["grid"]) != _normal_grid(request["grid"]):
        diffs.append(f"grid: folder has {old['grid']!r}, asked {request['grid']!r}")
    entries = {str(e["key"]): e for e in old["cells"]}
    if not diffs and set(entries) != {c.key for c in cells}:
        diffs.append("cells: the grid resolves to other cells than the folder's")
    if diffs:
        raise InputError(
            f"{folder}: resuming a different sweep ({'; '.join(diffs)}); "
            "repeat the original command or choose another folder"
        )
    renumbered = []
    for cell in cells:
        entry = entries[cell.key]
        was = entry.get("terrain_hash")
        if was != cell.terrain_hash:
            raise InputError(
                f"{folder}: resuming with a changed terrain: cell {entry['cell']} "
                f"({cell.describe()}) has terrain hash {str(was)[:16]} in the folder, "
                f"{str(cell.terrain_hash)[:16]} now (the map file or its cached download "
                "changed); restore it, or repeat the sweep into another folder"
            )
        if int(entry["seed"]) != cell.seed or entry.get("scenario_hash") != cell.scenario_hash:
            raise InputError(
                f"{folder}: resuming a different sweep (cell {entry['cell']} "
                f"({cell.describe()}) has another seed or scenario hash)"
            )
        # the folder's numbering and column order, whatever order the grid came in
        values = {k: cell.values[k] for k in entry["values"]}
        renumbered.append(replace(cell, index=int(entry["cell"]), values=values))
    return sorted(renumbered, key=lambda c: c.index)


def _existing_shards(folder: Path, manifest: Mapping[str, Any], notes: list[str]) -> set[Chunk]:
    """The chunks already done (shards checked by value); damaged shards are set aside."""
    for tmp in (folder / SHARDS_DIR).glob(".chunk-*.tmp"):
        tmp.unlink(missing_ok=True)  # left by a killed writer
    scan = scan_shards(folder, manifest, verify=True)
    for p, reason in scan.damaged:
        aside = p.with_name(f".{p.name}.damaged")
        os.replace(p, aside)  # kept for inspection; hidden names are never read
        notes.append(f"damaged shard {p.name} ({reason}) set aside as {aside.name}; run again")
    return scan.chunks()


def _new_manifest(
    request: Mapping[str, Any],
    scenario: Scenario,
    cells: Sequence[Cell],
    chunk_size: int,
    grid_types: Mapping[str, str],
    executor: _Executor,
) -> dict[str, Any]:
    from mavsim.records import package_versions, utc_timestamp
    from mavsim.scenario import scenario_to_dict

    return {
        **request,
        "chunk_size": int(chunk_size),
        "grid_types": dict(grid_types),
        "cells": [
            {
                "cell": c.index,
                "values": c.values,
                "key": c.key,
                "seed": c.seed,
                "scenario_hash": c.scenario_hash,
                "terrain_hash": c.terrain_hash,
            }
            for c in cells
        ],
        "seeds": "cell seed = streams.cell_seed(root_seed, canonical JSON of the "
        "cell's values) (root_seed itself without a grid); replication i of a cell "
        "uses (cell seed, i)",
        "terrain_hash": cells[0].terrain_hash,
        "shards": "each shard's Parquet metadata 'mavsim.shard' holds its cell's key "
        "(canonical JSON of the values), seed, scenario and terrain hashes; shards "
        "are matched to cells by value",
        "executor": executor.describe(),
        "created_utc": utc_timestamp(),
        "versions": package_versions(),
        "scenario": scenario_to_dict(scenario),
    }


def _count_shards(folder: Path) -> int:
    shard_dir = folder / SHARDS_DIR
    if not shard_dir.is_dir():
        return 0
    return sum(1 for p in shard_dir.iterdir() if SHARD_RE.match(p.name))


def _holds_sweep(folder: Path) -> bool:
    return (folder / MANIFEST_FILE).exists() or any((folder / SHARDS_DIR).glob("*"))


def run_sweep(
    scenario: Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    *,
    replications: int | None = None,
    out_dir: str | os.PathLike[str],
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    target_ci: float | None = None,
    target_metric: str | None = None,
    max_replications: int | None = None,
    chunk_size: int | None = None,
    quiet: bool = True,
    engine: str | None = None,
    _chunk_fn: Callable[[ChunkTask], ChunkOutcome] | None = None,
) -> SweepResult:
    """Run a sweep and write its folder (manifest, shards, summary).

    Parameters
    ----------
    scenario : Scenario
        The base scenario; ``run.seed`` is the root seed.
    grid : mapping or None
        Dotted key -> values; None uses the scenario's ``sweep:`` section. Combine a YAML
        section with command-line keys through :func:`merge_grid` first.
    replications : int or None
        Replications per cell (the initial number with `target_ci`); default
        ``scenario.run.replications``.
    out_dir : path-like
        The sweep folder; must not already hold a sweep unless `resume`. It is locked
        while the sweep runs.
    workers : int or None
        Local worker processes (default: all cores; 1 runs in-process), or the number of
        workers of ``dask="local"``.
    dask : str or None
        ``"tcp://host:port"`` of a Dask scheduler, or ``"local"`` for a LocalCluster on
        loopback.
    resume : bool
        Continue the sweep in `out_dir`: chunks whose shard exists (matched by value,
        with the same hashes) are skipped; damaged shards are set aside and run again.
    target_ci : float or None
        Stop adding chunks to a cell once the 95% half-width of `target_metric` is below
        this.
    target_metric : str or None
        A rate metric of :data:`mavsim.analysis.RATE_METRICS` (default
        ``mission_success``); only with `target_ci`.
    max_replications : int or None
        Cap per cell with `target_ci` (default ``10 * replications``).
    chunk_size : int or None
        Replications per chunk (default: from a cost model of the configuration, about
        2 s per chunk; deterministic).
    quiet : bool
        No progress bar (it is drawn only on a terminal anyway).
    engine : str or None
        ``des``, ``fast`` or ``auto``; default ``scenario.run.engine``.

    Returns
    -------
    SweepResult
        With :attr:`SweepResult.write_error` set if shards or the summary could not be
        written (every finished shard is kept).

    Raises
    ------
    InputError
        For a bad grid, options or terrain, a folder holding another sweep (or locked by
        another process, or not writable), a changed terrain on resume, or Dask missing.
    ClusterLostError
        If the Dask scheduler or every worker is lost (finished shards are kept).
    """
    from mavsim._atomic import check_writable, lock_folder
    from mavsim.scenario import scenario_hash

    t0 = time.perf_counter()
    grid = dict(scenario.sweep) if grid is None else {k: tuple(v) for k, v in grid.items()}
    reps, cap = _check_options(
        scenario, replications, target_ci, max_replications, chunk_size, target_metric
    )
    if target_ci is not None:
        target_metric = target_metric or TARGET_METRIC
    engine = engine or scenario.run.engine
    cells = expand(scenario, grid)  # validates everything before anything is written
    if engine == "fast":
        _check_fast(cells)
    cells = _prepare_cells(cells)  # the terrain: built or downloaded once, here
    grid_types = {k: _grid_type([c.values[k] for c in cells]) for k in grid_columns(grid)}
    folder = Path(out_dir)
    check_writable(folder)
    request = {
        "kind": "mavsim-sweep",
        "format": SWEEP_FORMAT,
        "scenario_name": scenario.name,
        "scenario_hash": scenario_hash(scenario),
        "root_seed": int(scenario.run.seed),
        "grid": _jsonable_grid(grid),
        "replications": reps,
        "target_ci": target_ci,
        "target_metric": target_metric,
        "max_replications": cap if target_ci is not None else None,
        "engine": engine,
    }
    created = not folder.exists()
    notes: list[str] = []
    try:
        with lock_folder(folder):
            existing: set[Chunk] = set()
            manifest: dict[str, Any] = {}
            if resume:
                manifest = read_manifest(folder)
                cells = _resume_cells(folder, manifest, request, cells)
                if chunk_size is not None and chunk_size != manifest["chunk_size"]:
                    raise InputError(
                        f"chunk_size: {chunk_size}; the sweep in {folder} uses "
                        f"{manifest['chunk_size']}; resume with it (or leave it unset)"
                    )
                chunk_size = int(manifest["chunk_size"])
                grid_types = dict(manifest.get("grid_types") or grid_types)
                existing = _existing_shards(folder, manifest, notes)
            elif _holds_sweep(folder):
                raise InputError(
                    f"resume: {folder} already holds a sweep; resume it to continue, "
                    "or choose another folder"
                )
            # Made before anything is written: a missing or unreachable Dask is bad input.
            executor = _make_executor(workers, dask)
            try:
                if not resume:
                    if chunk_size is None:
                        chunk_size = default_chunk_size(cells, engine, reps, executor.capacity)
                    manifest = _new_manifest(
                        request, scenario, cells, chunk_size, grid_types, executor
                    )
                    _write_manifest(manifest, folder)
                    created = False  # from now on the folder holds the sweep
                assert chunk_size is not None
                sched = _Scheduler(
                    cells,
                    out_dir=folder,
                    replications=reps,
                    chunk_size=int(chunk_size),
                    target_ci=target_ci,
                    cap=cap,
                    engine=engine,
                    target_metric=target_metric or TARGET_METRIC,
                    grid_types=grid_types,
                    existing=existing,
                    progress=Progress(0, "replications", enabled=None if not quiet else False),
                )
                _run_chunks(sched, executor, _chunk_fn or run_chunk, folder)
            except BaseException:
                executor.shutdown(cancel=True)
                raise
            executor.shutdown(cancel=False)
            summary, write_error = _finish_folder(folder, sched)
    except BaseException:
        if created:
            _remove_empty(folder)
        raise
    return SweepResult(
        out_dir=folder,
        manifest=manifest,
        summary=summary,
        failures=sched.failures,
        chunks_run=sched.chunks_run,
        chunks_skipped=sched.chunks_skipped,
        replications_run=sched.replications_run,
        wall_s=time.perf_counter() - t0,
        notes=notes,
        write_error=write_error,
    )


def _write_manifest(manifest: Mapping[str, Any], folder: Path) -> None:
    from mavsim._atomic import output_error
    from mavsim.records import write_json_atomic

    try:
        (folder / SHARDS_DIR).mkdir(parents=True, exist_ok=True)
        write_json_atomic(manifest, folder / MANIFEST_FILE)
    except OSError as exc:
        raise output_error(exc, "output folder", folder) from None


def _run_chunks(
    sched: _Scheduler,
    executor: _Executor,
    fn: Callable[[ChunkTask], ChunkOutcome],
    folder: Path,
) -> None:
    """Schedule and run every chunk; ClusterLostError if the executor is lost."""
    sched.start()
    try:
        _drive(sched, executor, fn)
    except _LostError as exc:
        raise ClusterLostError(str(exc), _count_shards(folder), folder) from None
    finally:
        sched.progress.close()


def _finish_folder(folder: Path, sched: _Scheduler) -> tuple[pd.DataFrame, MavsimError | None]:
    """The summary (written as a pair), and the one error to report if writing failed."""
    from mavsim._atomic import output_error

    summary = summarize_folder(folder)
    full = [f for f in sched.failures if f.disk_full]
    if full:
        kept = _count_shards(folder)
        return summary, OutputError(
            f"output folder {folder}: the disk is full; {len(full)} chunks could not be written, "
            f"{kept} finished chunks are kept; free space, then resume the sweep"
        )
    try:
        write_summary(summary, folder)
    except OSError as exc:
        return summary, output_error(exc, "output folder", folder)
    return summary, None


def _remove_empty(folder: Path) -> None:
    """Remove a sweep folder this call created that holds nothing but its lock file."""
    from mavsim._atomic import LOCK_FILE

    with contextlib.suppress(OSError):
        leftovers = {p.name for p in folder.rglob("*")} - {LOCK_FILE, SHARDS_DIR}
        if not leftovers:
            (folder / LOCK_FILE).unlink(missing_ok=True)
            with contextlib.suppress(OSError):
                (folder / SHARDS_DIR).rmdir()
            folder.rmdir()


# -- reading a sweep folder ----------------------------------------------------------------


class _DamagedShardError(Exception):
    """A shard that cannot be used: unreadable, truncated, or not of this format."""


@dataclass
class FolderShards:
    """The shards of a sweep folder, matched to the manifest's cells by their values.

    Attributes
    ----------
    by_cell : dict
        Manifest cell index -> ``[(Chunk, path), ...]`` sorted by first replication.
    damaged : list of (Path, str)
        Shards that cannot be read (truncated, unreadable, wrong schema), with the reason.
    """

    by_cell: dict[int, list[tuple[Chunk, Path]]] = field(default_factory=dict)
    damaged: list[tuple[Path, str]] = field(default_factory=list)

    def chunks(self) -> set[Chunk]:
        """Every chunk with a usable shard."""
        return {c for items in self.by_cell.values() for c, _ in items}


def _shard_identity(path: Path, chunk: Chunk, columns: set[str], verify: bool) -> dict[str, Any]:
    """The identity a shard carries; :class:`_DamagedShardError` if the file cannot be used."""
    try:
        meta = pq.read_metadata(path)
        schema = meta.schema.to_arrow_schema()
        if verify:  # read every page too: a damaged page is not seen in the footer
            pq.read_table(path)
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise _DamagedShardError(f"unreadable ({exc})") from None
    raw = (schema.metadata or {}).get(SHARD_META_KEY)
    try:
        ident = json.loads(raw) if raw is not None else None
    except ValueError:
        ident = None
    if not isinstance(ident, dict) or ident.get("kind") != "mavsim-shard":
        raise _DamagedShardError("no shard identity in its Parquet metadata")
    missing = sorted(columns - set(schema.names))
    if missing:
        raise _DamagedShardError(f"wrong schema: missing columns {', '.join(missing[:5])}")
    if meta.num_rows != chunk.size:
        raise _DamagedShardError(
            f"{meta.num_rows} rows for replications {chunk.first}-{chunk.last}"
        )
    return ident


def _shard_differences(
    ident: Mapping[str, Any], entry: Mapping[str, Any], chunk: Chunk
) -> list[str]:
    diffs = [
        f"{name} {ident.get(name)!r} (the manifest's: {entry.get(name)!r})"
        for name in ("seed", "scenario_hash", "terrain_hash")
        if ident.get(name) != entry.get(name)
    ]
    if (ident.get("first"), ident.get("last")) != (chunk.first, chunk.last):
        diffs.append(f"replications {ident.get('first')}-{ident.get('last')}")
    if int(entry["cell"]) != chunk.cell:
        diffs.append(f"its values are those of cell {entry['cell']}, not {chunk.cell}")
    return diffs


def scan_shards(
    path: str | os.PathLike[str],
    manifest: Mapping[str, Any] | None = None,
    *,
    verify: bool = False,
) -> FolderShards:
    """Match the shards of a sweep folder to its manifest's cells **by value**.

    A shard names its cell by the canonical JSON of the cell's values (its Parquet
    metadata, :func:`shard_identity`), never by position alone: a shard is counted for
    the manifest cell with those values, and only if its seed, scenario hash and terrain
    hash are the manifest's. Temporary files of writers still at work are ignored.

    Parameters
    ----------
    path : path-like
        A sweep folder.
    manifest : mapping, optional
        Its manifest (read when not given).
    verify : bool
        Also read every shard's data (not only its footer) to find damaged pages.

    Returns
    -------
    FolderShards

    Raises
    ------
    InputError
        If a readable shard belongs to another sweep or cell (naming the file and what
        differs), or two shards of a cell overlap.
    """
    from mavsim.records import REPLICATION_FIELDS

    folder = Path(path)
    manifest = read_manifest(folder) if manifest is None else manifest
    legacy = int(manifest.get("format", 1)) < SWEEP_FORMAT
    entries = {str(e["key"]): e for e in manifest["cells"]}
    by_index = {int(e["cell"]) for e in manifest["cells"]}
    columns = {*REPLICATION_FIELDS, *grid_columns(manifest["grid"]), "cell"}
    out = FolderShards()
    shard_dir = folder / SHARDS_DIR
    names = sorted(p.name for p in shard_dir.iterdir()) if shard_dir.is_dir() else []
    for name in names:
        m = SHARD_RE.match(name)
        if not m:
            continue
        p = shard_dir / name
        chunk = Chunk(int(m[1]), int(m[2]), int(m[3]))
        if legacy:  # format 1 shards do not describe themselves: trust their names
            if chunk.cell in by_index:
                out.by_cell.setdefault(chunk.cell, []).append((chunk, p))
            continue
        try:
            ident = _shard_identity(p, chunk, columns, verify)
        except _DamagedShardError as exc:
            out.damaged.append((p, str(exc)))
            continue
        entry = entries.get(str(ident.get("cell_key")))
        if entry is None:
            raise InputError(
                f"{p}: a shard of another sweep: its cell {ident.get('cell_key')} is not "
                "in the manifest; move it away or choose another folder"
            )
        diffs = _shard_differences(ident, entry, chunk)
        if diffs:
            raise InputError(
                f"{p}: a shard of another sweep ({'; '.join(diffs)}); move it away or "
                "choose another folder"
            )
        out.by_cell.setdefault(chunk.cell, []).append((chunk, p))
    for cell, items in out.by_cell.items():
        items.sort(key=lambda cp: cp[0].first)
        for (a, _), (b, _) in itertools.pairwise(items):
            if b.first <= a.last:
                raise InputError(
                    f"{shard_dir}: shards {a.shard_name} and {b.shard_name} of cell {cell} overlap"
                )
    return out


def list_shards(path: str | os.PathLike[str]) -> dict[int, list[tuple[Chunk, Path]]]:
    """The usable shards of a sweep folder, per manifest cell (see :func:`scan_shards`)."""
    return scan_shards(path).by_cell


def _read_cell(
    shards: Sequence[tuple[Chunk, Path]],
    columns: Sequence[str] | None,
    damaged: list[tuple[Path, str]] | None = None,
) -> pa.Table:
    """The rows of one cell's shards; a shard that fails to read is listed in `damaged`."""
    tables = []
    for _, p in shards:
        try:
            tables.append(pq.read_table(p, columns=list(columns) if columns else None))
        except (OSError, ValueError, pa.ArrowException) as exc:
            if damaged is None:
                raise InputError(f"{p}: damaged shard ({exc})") from None
            damaged.append((p, f"unreadable ({exc})"))
    if not tables:
        return pa.table({})
    # Shards of one cell share their columns; only their identity metadata differs.
    names = tables[0].column_names
    return pa.concat_tables([t.select(names).replace_schema_metadata(None) for t in tables])


def read_rows(path: str | os.PathLike[str], columns: Sequence[str] | None = None) -> pd.DataFrame:
    """All per-replication rows of a sweep folder, sorted by (cell, replication).

    Parameters
    ----------
    path : path-like
        A sweep folder.
    columns : sequence of str, optional
        Only these columns (the default is all: records, grid keys, ``cell``).

    Raises
    ------
    InputError
        For a damaged shard or manifest, or a shard of another sweep.

    Notes
    -----
    Loads every shard: meant for small sweeps, tests and figures; prefer
    :func:`summarize_folder` for large ones.
    """
    import pandas as pd

    order = ["cell", "replication"]
    wanted = list(columns) if columns is not None else None
    read = None if wanted is None else [*wanted, *(c for c in order if c not in wanted)]
    scan = scan_shards(path)
    if scan.damaged:
        p, reason = scan.damaged[0]
        raise InputError(f"{p}: damaged shard: {reason}")
    shards = scan.by_cell
    frames = [_read_cell(shards[c], read).to_pandas() for c in sorted(shards)]
    if not frames:
        return pd.DataFrame(columns=wanted)
    df = pd.concat(frames, ignore_index=True)
    df = df.sort_values(order, kind="stable").reset_index(drop=True)
    return df if wanted is None else df[wanted]


def _stopped(manifest: Mapping[str, Any], n: int, row: Mapping[str, float]) -> str:
    target = manifest.get("target_ci")
    if target is None:
        return "fixed" if n >= int(manifest["replications"]) else "incomplete"
    metric = manifest.get("target_metric") or TARGET_METRIC
    lo, hi = row[f"{metric}_lo"], row[f"{metric}_hi"]
    if n > 0 and math.isfinite(lo) and math.isfinite(hi) and (hi - lo) / 2 < target:
        return "target"
    return "cap" if n >= int(manifest["max_replications"]) else "incomplete"


def summarize_folder(
    path: str | os.PathLike[str], damaged: list[tuple[Path, str]] | None = None
) -> pd.DataFrame:
    """The summary table of a sweep folder (also of one still being written).

    Reads the shards one cell at a time and applies :func:`mavsim.analysis.summarize`
    to each cell, so the numbers match ``mavsim run --json``. Shards are matched to the
    manifest's cells by value (:func:`scan_shards`).

    Parameters
    ----------
    path : path-like
        A sweep folder, or a ``mavsim run`` folder.
    damaged : list, optional
        Receives ``(path, reason)`` for every shard that cannot be read; their cells
        count without them (and show as incomplete). Without it a damaged shard raises.

    Returns
    -------
    pandas.DataFrame
        One row per cell: ``cell``, the grid-key columns, ``replications``, ``stopped``
        (``fixed``, ``target``, ``cap`` or ``incomplete``), ``seed``, ``swarm_size``,
        ``recognition_error``, ``advice_error``, and for each metric M of
        :data:`SUMMARY_METRICS` the columns ``M``, ``M_lo``, ``M_hi`` (95% interval) and
        ``M_theory`` (NaN where no theory applies).

    Raises
    ------
    InputError
        If `path` is neither a sweep folder nor a ``mavsim run`` folder (which gives one
        row, cell 0, without grid keys), its manifest is damaged, or a shard belongs to
        another sweep.
    """
    import pandas as pd

    from mavsim.analysis import summarize, summary_row
    from mavsim.records import REPLICATION_FIELDS
    from mavsim.scenario import replace_dotted, scenario_from_dict

    manifest = read_manifest(path, kinds=("mavsim-sweep", "mavsim-run"))
    mpath = Path(path) / MANIFEST_FILE
    try:
        base = scenario_from_dict(manifest["scenario"], source=str(mpath))
    except InputError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{mpath}: damaged manifest: its scenario is invalid ({first})") from None
    if manifest["kind"] == "mavsim-run":
        return _summarize_run_folder(Path(path), base)
    scan = scan_shards(path, manifest)
    if damaged is not None:
        damaged.extend(scan.damaged)
    elif scan.damaged:
        p, reason = scan.damaged[0]
        raise InputError(f"{p}: damaged shard: {reason}")
    shards = scan.by_cell
    keys = grid_columns(manifest["grid"])
    rows = []
    for entry in manifest["cells"]:
        index = int(entry["cell"])
        values = entry["values"]
        cell_scn = replace_dotted(base, {**values, "run.seed": int(entry["seed"])})
        table = _read_cell(shards.get(index, []), REPLICATION_FIELDS, damaged)
        n = table.num_rows
        if n:
            metrics = summary_row(summarize(table, cell_scn))
        else:
            metrics = dict.fromkeys(_SUMMARY_COLUMNS, math.nan)
        row: dict[str, Any] = {"cell": index}
        row.update({k: values.get(k) for k in keys})
        row["replications"] = n
        row["stopped"] = _stopped(manifest, n, metrics)
        row["seed"] = int(entry["seed"])
        row["swarm_size"] = int(cell_scn.swarm.size)
        row["recognition_error"] = float(cell_scn.errors.recognition)
        row["advice_error"] = float(cell_scn.errors.advice)
        row.update(metrics)
        rows.append(row)
    return pd.DataFrame(rows)


def _summarize_run_folder(folder: Path, scenario: Scenario) -> pd.DataFrame:
    """The one-row summary table of a ``mavsim run`` folder (a sweep without a grid)."""
    import pandas as pd

    from mavsim.analysis import summarize, summary_row
    from mavsim.records import read_records

    table = read_records(folder)
    row: dict[str, Any] = {"cell": 0, "replications": table.num_rows, "stopped": "fixed"}
    row["seed"] = int(scenario.run.seed)
    row["swarm_size"] = int(scenario.swarm.size)
    row["recognition_error"] = float(scenario.errors.recognition)
    row["advice_error"] = float(scenario.errors.advice)
    if table.num_rows:
        row.update(summary_row(summarize(table, scenario)))
    else:
        row.update(dict.fromkeys(_SUMMARY_COLUMNS, math.nan))
    return pd.DataFrame([row])


def iter_failures(result: SweepResult) -> Iterator[str]:
    """One line per failed chunk, for printing."""
    for f in result.failures:
        yield str(f)
