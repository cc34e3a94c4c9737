"""Sweeps at scale: grid expansion, seeded chunks, executors, Parquet shards, resume, CIs.

A sweep is a pure expansion of a scenario over a grid of dotted keys (docs/model.md 4, 8):

- **cells** are the cartesian product of the grid values, in a fixed order (keys in the
  order given, values in the order listed; the last key varies fastest);
- each cell gets its own root seed ``streams.cell_seed(root_seed, values)`` from the
  sweep's root seed and the canonical JSON of its resolved values (an empty grid has one
  cell whose seed is the root seed itself, so it reproduces ``mavsim run``); replication
  ``i`` of a cell depends only on (cell seed, i), never on workers, executors, execution
  order or chunking;
- **chunks** ``(cell, first, last)`` cut each cell's replications on a fixed grid of
  ``chunk_size`` replications, sized so that one chunk takes seconds (a pilot run in the
  parent measures the cost of a replication; ``chunk_size`` overrides it);
- every chunk becomes one Parquet shard ``shards/chunk-<cell>-<first>-<last>.parquet``
  (``last`` inclusive), written atomically (temporary file + rename) by the worker, or by
  the parent for a remote Dask cluster that may not share the file system. The shard
  holds the :class:`~mavsim.records.ReplicationRecord` columns, one column per grid key
  (named by its dotted key) and ``cell``.

Chunks run on a ``concurrent.futures`` executor: in-process (one worker), a
``ProcessPoolExecutor`` (default: all cores) or Dask distributed
(``Client(address).get_executor()``, or a ``LocalCluster`` on loopback). A chunk whose
worker process dies is retried (the pool is recreated); a chunk that raises is reported
with its cell, seed and replications while the others go on.

``resume=True`` skips every chunk whose shard exists, after checking that the folder's
manifest describes the same sweep, so a sweep killed by SIGINT or SIGKILL and resumed loses
nothing and duplicates nothing (shard names are deterministic and writes atomic).

With ``target_ci=W`` a cell keeps receiving chunks until the 95% half-width of its
**recognition decision error rate** (the MAVs' ``recognition_wrong /
recognition_decisions`` pooled over the cell's replications, the summary's
``recognition_decision_error``, with its replication-clustered Wilson interval,
:class:`mavsim.analysis.RateSums`) is below ``W``, or ``max_replications`` is reached. Each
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
import yaml

from mavsim._atomic import write_text_atomic
from mavsim.analysis import MEAN_METRICS, RATE_METRICS, RateSums
from mavsim.errors import InputError, MavsimError
from mavsim.limits import MAX_VALUES, check_count, check_grid_cells
from mavsim.progress import Progress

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
    "SweepResult",
    "choose_chunk_size",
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
    "summarize_folder",
    "tied_keys",
]

MANIFEST_FILE = "manifest.json"
SHARDS_DIR = "shards"
SUMMARY_PARQUET = "summary.parquet"
SUMMARY_CSV = "summary.csv"
#: Shard file names; temporary files (``.chunk-...tmp``) never match.
SHARD_RE = re.compile(r"^chunk-(\d+)-(\d+)-(\d+)\.parquet$")

#: The run summary's metrics, each with ``M``, ``M_lo``, ``M_hi``, ``M_theory`` columns.
SUMMARY_METRICS: tuple[str, ...] = RATE_METRICS + MEAN_METRICS
_SUMMARY_COLUMNS = tuple(
    f"{m}{suffix}" for m in SUMMARY_METRICS for suffix in ("", "_lo", "_hi", "_theory")
)
#: The metric whose interval ``target_ci`` drives.
TARGET_METRIC = "recognition_decision_error"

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

_INT = r"[+-]?\d+"
_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_INT_RANGE = re.compile(rf"{_INT}-{_INT}(?::\d+)?")
_NUM_RANGE = re.compile(rf"{_NUM}-{_NUM}(?::{_NUM})?")


def _yaml_scalar(text: str) -> Any:
    """A YAML scalar, as ``--set`` reads it; ``5e4`` (a string to YAML 1.1) is a number."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str) and re.fullmatch(_NUM, value.strip()):
        return float(value)
    return value


def parse_grid_item(text: str) -> tuple[str, tuple[Any, ...]]:
    """Parse one ``--grid KEY=V1,V2,...`` argument.

    Parameters
    ----------
    text : str
        ``"swarm.size=1,3,5"``, ``"swarm.size=1-21:2"`` (inclusive range with a step),
        ``"errors.recognition=0.1-0.3:0.1"`` or ``"decision.tie_break=random,own"``.
        Numeric ranges go through :func:`mavsim.cli._common.parse_number_list`; other
        items are read as YAML scalars (``7`` is an int, ``0.1`` a float, ``null`` None).
        Keys joined by ``+`` are tied: ``"errors.recognition+errors.advice=0.1,0.2"``
        sweeps p = q (each value goes to every key; one grid dimension).

    Returns
    -------
    (str, tuple)
        The dotted key (tied keys joined by ``+``) and its values, in order.

    Raises
    ------
    InputError
        For a missing ``=``, an empty list, an unreadable range or a repeated value.
    """
    from mavsim.cli._common import parse_number_list

    key, sep, rest = text.partition("=")
    key = "+".join(k.strip() for k in key.split("+"))
    if not sep or not key or not rest.strip() or "" in key.split("+"):
        raise InputError(
            f"--grid {text!r}: expected KEY=V1,V2,... (e.g. swarm.size=1,3,5 or swarm.size=1-21:2)"
        )
    values: list[Any] = []
    for part in (p.strip() for p in rest.split(",")):
        if not part:
            continue
        # the bound counts the values already listed, so "1-9000,1-9000" is refused too
        room = max(MAX_VALUES - len(values), 0)
        if _INT_RANGE.fullmatch(part):
            values.extend(
                parse_number_list(part, integer=True, what=f"--grid {key}", max_values=room)
            )
        elif _NUM_RANGE.fullmatch(part):
            values.extend(
                parse_number_list(part, integer=False, what=f"--grid {key}", max_values=room)
            )
        else:
            values.append(_yaml_scalar(part))
        check_count(len(values), MAX_VALUES, f"--grid {key}", "list fewer values")
    if not values:
        raise InputError(f"--grid {key}: empty list of values")
    _check_unique(key, values)
    return key, tuple(values)


def _check_unique(key: str, values: Sequence[Any]) -> None:
    seen: set[str] = set()  # a set: a list made this quadratic in the number of values
    for v in values:
        canon = json.dumps(v, sort_keys=True, default=str)
        if canon in seen:
            raise InputError(f"grid {key}: value {v!r} is listed twice (cells would repeat)")
        seen.add(canon)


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
                raise InputError(f"--grid {k} is given twice; list all its values once")
        grid[key] = values
    return grid


def tied_keys(grid_key: str) -> tuple[str, ...]:
    """The scenario keys of one grid entry: ``"a+b"`` -> ``("a", "b")``."""
    return tuple(grid_key.split("+"))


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
    """

    index: int
    values: dict[str, Any]
    key: str
    seed: int
    scenario: Scenario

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
    from mavsim.scenario import replace_dotted, scenario_to_dict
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
                    f"grid {k}: cannot be swept; use --replications / --engine instead"
                )
        if not values:
            raise InputError(f"grid {key}: empty list of values")
        _check_unique(key, values)
        for v in values:
            try:
                replace_dotted(scenario, dict.fromkeys(tied_keys(key), v))
            except InputError as exc:
                raise InputError(f"--grid {key}={v!r}: {_reason(exc)}") from None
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
        cell_scn = replace_dotted(resolved, {"run.seed": seed})
        cells.append(Cell(index, cell_values, _canonical(cell_values), seed, cell_scn))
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
    attempt: int = 0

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

    data = scenario_to_dict(scenario)
    lm, mission = scenario.landmarks, scenario.mission
    seeded = (lm.select == "random" and not lm.per_replication) or not mission.per_replication
    key = {k: data[k] for k in ("model", "terrain", "landmarks", "mission", "energy")}
    key["seed"] = scenario.run.seed if seeded else None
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


def shard_table(records: Sequence[Any], task: ChunkTask) -> pa.Table:
    """The shard of a chunk: record columns, one column per grid key, then ``cell``."""
    from mavsim.records import records_table

    table = records_table(records)
    n = table.num_rows
    types = dict(task.grid_types)
    for key, value in task.values:
        table = table.append_column(key, _grid_column(value, types[key], n))
    return table.append_column("cell", pa.array([task.chunk.cell] * n, type=pa.int64()))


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
    result = simulate(
        task.scenario,
        replications=range(c.first, c.last + 1),
        engine=task.engine,
        prepared=_prepared_for(task.scenario),
    )
    records = sorted(result.records, key=lambda r: r.replication)
    got = [r.replication for r in records]
    if got != list(range(c.first, c.last + 1)):
        raise MavsimError(f"engine returned replications {got[:3]}... for {c.first}-{c.last}")
    table = shard_table(records, task)
    rec = RateSums.of(
        [r.recognition_wrong for r in records], [r.recognition_decisions for r in records]
    )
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


class _DaskExecutor(_Executor):
    kind = "dask"

    def __init__(self, address: str, workers: int | None) -> None:
        super().__init__()
        try:
            import distributed
        except ImportError:
            raise InputError(
                "--dask needs Dask distributed, an optional extra: pip install 'mavsim[dask]'"
            ) from None
        self.address = address
        self._cluster: Any = None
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
            raise InputError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        # A remote cluster may not see our disk: workers return tables, the parent writes.
        self.workers_write = address == "local"
        self.capacity = max(sum(self._client.nthreads().values()), 1)
        # Tasks of a worker that dies are rescheduled by the scheduler itself.
        self._executor = self._client.get_executor(pure=False)

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        return self._executor.submit(fn, task)

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            if getattr(self, "_client", None) is not None:
                self._client.close()
        with contextlib.suppress(Exception):
            if self._cluster is not None:
                self._cluster.close()

    def shutdown(self, *, cancel: bool) -> None:
        with contextlib.suppress(Exception):
            self._executor.shutdown(wait=not cancel)
        self._close()

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "address": self.address, "workers": self.capacity}


def _make_executor(workers: int | None, dask: str | None) -> _Executor:
    if workers is not None and workers < 1:
        raise InputError(f"--workers {workers}: give at least 1")
    if dask is not None:
        if workers is not None and dask != "local":
            raise InputError(
                "--workers applies to the local pool or --dask local, not "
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
    """

    out_dir: Path
    manifest: dict[str, Any]
    summary: pd.DataFrame
    failures: list[ChunkFailure] = field(default_factory=list)
    chunks_run: int = 0
    chunks_skipped: int = 0
    replications_run: int = 0
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        """True when no chunk failed."""
        return not self.failures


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
        grid_types: Mapping[str, str],
        existing: set[str],
        progress: Progress,
    ) -> None:
        self.cells = cells
        self.shards = out_dir / SHARDS_DIR
        self.replications = replications
        self.chunk_size = chunk_size
        self.target_ci = target_ci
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
            if chunk.shard_name in self.existing:
                self.chunks_skipped += 1
                self._absorb(st, chunk, *self._counts_on_disk(chunk))
            else:
                self.progress.total += chunk.size
                self.queue.append(self._task(st.cell, chunk))

    def _counts_on_disk(self, chunk: Chunk) -> tuple[int, RateSums]:
        if self.target_ci is None:
            return chunk.size, RateSums()
        t = pq.read_table(
            self.shards / chunk.shard_name, columns=["recognition_wrong", "recognition_decisions"]
        )
        return t.num_rows, RateSums.of(
            t["recognition_wrong"].to_numpy(), t["recognition_decisions"].to_numpy()
        )

    def _task(self, cell: Cell, chunk: Chunk) -> ChunkTask:
        return ChunkTask(
            chunk=chunk,
            seed=cell.seed,
            values=tuple(cell.values.items()),
            grid_types=self.grid_types,
            scenario=cell.scenario,
            engine=self.engine,
            shard_path=str(self.shards / chunk.shard_name),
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

    def failed(self, task: ChunkTask, error: str) -> None:
        cell = self.cells[task.chunk.cell]
        failure = ChunkFailure(task.chunk, cell.seed, dict(cell.values), error)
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


def _drive(
    sched: _Scheduler,
    executor: _Executor,
    fn: Callable[[ChunkTask], ChunkOutcome],
) -> None:
    """Run the scheduler's queue on the executor until every cell has stopped."""
    inflight: dict[cf.Future[Any], ChunkTask] = {}
    # A bounded window keeps the workers fed without queueing the whole sweep at once.
    limit = 1 if executor.kind == "inline" else 2 * executor.capacity
    while sched.queue or inflight:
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
            if suspect:
                break
        if not broken and inflight:
            finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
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
    try:
        outcome = fut.result()
    except BrokenProcessPool:
        _worker_died(sched, task)
        return True
    except Exception as exc:
        sched.failed(task, f"{type(exc).__name__}: {exc}")
        return False
    sched.done(task, outcome)
    return False


# -- manifest ------------------------------------------------------------------------------


def _identity(manifest: Mapping[str, Any]) -> dict[str, Any]:
    return {k: manifest.get(k) for k in _IDENTITY_KEYS}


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
        If `path` is not such a folder.
    """
    folder = Path(path)
    mpath = folder / MANIFEST_FILE
    if not mpath.is_file():
        raise InputError(f"{folder}: not a sweep folder (no {MANIFEST_FILE})")
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{mpath}: unreadable manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("kind") not in kinds:
        what = "a sweep" if tuple(kinds) == ("mavsim-sweep",) else "a sweep or a run"
        raise InputError(f"{mpath}: not the manifest of {what}")
    return manifest


def _jsonable_grid(grid: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    return json.loads(json.dumps({k: list(v) for k, v in grid.items()}, default=str))


def _terrain_hash(scenario: Scenario) -> str | None:
    """The terrain hash of a cell (None if its terrain cannot be prepared here)."""
    try:
        return str(_prepared_for(scenario).terrain_hash)
    except Exception:  # informative only: never fail a sweep over it
        return None


# -- the pilot -----------------------------------------------------------------------------


def _pilot_seconds_per_replication(
    cells: Sequence[Cell], engine: str, replications: int, budget_s: float = 0.4
) -> float:
    """Time a few replications of the first and last cells (the pilot, in the parent).

    Returns the *marginal* cost of a replication: a call of the vectorised engine has a
    fixed cost (plans, stream seeding) that a lone replication would otherwise be charged
    with, which cut fast sweeps into chunks of a handful of replications. At least two
    batch sizes are timed, and the slope between the last two is the estimate.
    """
    from mavsim.sim import simulate

    costs = []
    picks = [cells[0]] if len(cells) == 1 else [cells[0], cells[-1]]
    for cell in picks:
        try:
            prepared = _prepared_for(cell.scenario)
            n, spent = 1, 0.0
            share_s = budget_s / len(picks)
            timed: list[tuple[int, float]] = []
            while True:
                t0 = time.perf_counter()
                simulate(cell.scenario, replications=range(n), engine=engine, prepared=prepared)
                elapsed = time.perf_counter() - t0
                spent += elapsed
                timed.append((n, elapsed))
                # Stop before a step that would overrun this cell's share of the budget.
                if n >= replications or (len(timed) > 1 and spent + 4 * elapsed > share_s):
                    break
                n = min(n * 4, replications)
        except Exception as exc:  # the cell's chunks will report it with cell and seed
            _log.debug("pilot of cell %d failed: %s", cell.index, exc)
            continue
        per_rep = timed[-1][1] / timed[-1][0]
        if len(timed) > 1:
            (n0, t0_s), (n1, t1_s) = timed[-2], timed[-1]
            slope = (t1_s - t0_s) / (n1 - n0)
            # timing noise can make the slope tiny or negative; keep it within reason
            per_rep = min(per_rep, max(slope, per_rep / 100.0))
        costs.append(per_rep)
    if not costs:
        return DEFAULT_CHUNK_S / 100.0
    return float(np.mean(costs))


# -- the sweep -----------------------------------------------------------------------------


def _check_fast(cells: Sequence[Cell]) -> None:
    """``engine="fast"``: every cell must be one the vectorised engine can simulate."""
    from mavsim.errors import EngineError
    from mavsim.sim import fast_available

    if not fast_available():
        raise EngineError("--engine fast: the fast engine (mavsim.sim.fast) is not available")
    from mavsim.sim.fast import fast_applicable

    for cell in cells:
        ok, reason = fast_applicable(cell.scenario)
        if not ok:
            raise EngineError(
                f"--engine fast cannot simulate cell {cell.index} ({cell.describe()}): "
                f"{reason}; use --engine auto or des"
            )


def write_summary(summary: pd.DataFrame, out_dir: str | os.PathLike[str]) -> None:
    """Write ``summary.parquet`` and ``summary.csv`` into a sweep folder, atomically."""
    from mavsim.records import write_parquet_atomic

    folder = Path(out_dir)
    write_parquet_atomic(
        pa.Table.from_pandas(summary, preserve_index=False), folder / SUMMARY_PARQUET
    )
    write_text_atomic(summary.to_csv(index=False), folder / SUMMARY_CSV)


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
        The sweep folder; must not already hold a sweep unless `resume`.
    workers : int or None
        Local worker processes (default: all cores; 1 runs in-process), or the number of
        workers of ``dask="local"``.
    dask : str or None
        ``"tcp://host:port"`` of a Dask scheduler, or ``"local"`` for a LocalCluster on
        loopback.
    resume : bool
        Continue the sweep in `out_dir`: chunks whose shard exists are skipped.
    target_ci : float or None
        Stop adding chunks to a cell once the 95% half-width of its recognition decision
        error rate is below this.
    max_replications : int or None
        Cap per cell with `target_ci` (default ``10 * replications``).
    chunk_size : int or None
        Replications per chunk (default: from a pilot run, about 2 s per chunk).
    quiet : bool
        No progress bar (it is drawn only on a terminal anyway).
    engine : str or None
        ``des``, ``fast`` or ``auto``; default ``scenario.run.engine``.

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        For a bad grid, options, a folder holding another sweep, or Dask missing.
    """
    from mavsim.records import package_versions, utc_timestamp, write_json_atomic
    from mavsim.scenario import scenario_hash, scenario_to_dict

    t0 = time.perf_counter()
    grid = dict(scenario.sweep) if grid is None else {k: tuple(v) for k, v in grid.items()}
    reps = int(scenario.run.replications if replications is None else replications)
    if reps < 1:
        raise InputError(f"--replications {reps}: give at least 1")
    engine = engine or scenario.run.engine
    if target_ci is not None:
        if not 0 < target_ci < 0.5:
            raise InputError(f"--target-ci {target_ci}: give a half-width in (0, 0.5)")
        cap = int(max_replications) if max_replications is not None else 10 * reps
        if cap < reps:
            raise InputError(f"--max-replications {cap}: must be at least --replications {reps}")
    else:
        if max_replications is not None:
            raise InputError("--max-replications applies only with --target-ci")
        cap = reps
    if chunk_size is not None and chunk_size < 1:
        raise InputError(f"--chunk-size {chunk_size}: give at least 1")
    cells = expand(scenario, grid)  # validates everything before anything is written
    if engine == "fast":
        _check_fast(cells)
    grid_types = {k: _grid_type([c.values[k] for c in cells]) for k in grid_columns(grid)}

    # Created before anything is written: a missing or unreachable Dask is bad input.
    executor = _make_executor(workers, dask)
    try:
        folder = Path(out_dir)
        request = {
            "kind": "mavsim-sweep",
            "format": 1,
            "scenario_name": scenario.name,
            "scenario_hash": scenario_hash(scenario),
            "root_seed": int(scenario.run.seed),
            "grid": _jsonable_grid(grid),
            "replications": reps,
            "target_ci": target_ci,
            "target_metric": TARGET_METRIC if target_ci is not None else None,
            "max_replications": cap if target_ci is not None else None,
            "engine": engine,
        }
        existing: set[str] = set()
        if resume:
            old = read_manifest(folder)
            diffs = [k for k in _IDENTITY_KEYS if old.get(k) != request[k]]
            if diffs:
                detail = "; ".join(
                    f"{k}: folder has {old.get(k)!r}, asked {request[k]!r}" for k in diffs
                )
                raise InputError(
                    f"{folder}: --resume of a different sweep ({detail}); "
                    "repeat the original command or choose another --out"
                )
            if chunk_size is not None and chunk_size != old["chunk_size"]:
                raise InputError(
                    f"--chunk-size {chunk_size}: the sweep in {folder} uses "
                    f"{old['chunk_size']}; resume with it (or omit --chunk-size)"
                )
            chunk_size = int(old["chunk_size"])
            manifest = old
            shard_files = (folder / SHARDS_DIR).glob("chunk-*.parquet")
            existing = {p.name for p in shard_files if SHARD_RE.match(p.name)}
            for tmp in (folder / SHARDS_DIR).glob(".chunk-*.tmp"):
                tmp.unlink(missing_ok=True)  # left by a killed writer
        else:
            if (folder / MANIFEST_FILE).exists() or any((folder / SHARDS_DIR).glob("*")):
                raise InputError(
                    f"{folder} already holds a sweep; pass --resume to continue "
                    "it, or choose another --out"
                )
            if chunk_size is None:
                per_rep = _pilot_seconds_per_replication(cells, engine, reps)
                chunk_size = choose_chunk_size(per_rep, reps, len(cells), executor.capacity)
            manifest = {
                **request,
                "chunk_size": int(chunk_size),
                "grid_types": grid_types,
                "cells": [
                    {
                        "cell": c.index,
                        "values": c.values,
                        "key": c.key,
                        "seed": c.seed,
                        "scenario_hash": scenario_hash(c.scenario),
                    }
                    for c in cells
                ],
                "seeds": "cell seed = streams.cell_seed(root_seed, canonical JSON of the "
                "cell's values) (root_seed itself without a grid); replication i of a cell "
                "uses (cell seed, i)",
                "terrain_hash": _terrain_hash(cells[0].scenario),
                "executor": executor.describe(),
                "created_utc": utc_timestamp(),
                "versions": package_versions(),
                "scenario": scenario_to_dict(scenario),
            }
            (folder / SHARDS_DIR).mkdir(parents=True, exist_ok=True)
            write_json_atomic(manifest, folder / MANIFEST_FILE)

        progress = Progress(0, "replications", enabled=None if not quiet else False)
        sched = _Scheduler(
            cells,
            out_dir=folder,
            replications=reps,
            chunk_size=int(chunk_size),
            target_ci=target_ci,
            cap=cap,
            engine=engine,
            grid_types=grid_types,
            existing=existing,
            progress=progress,
        )
        sched.start()
        try:
            _drive(sched, executor, _chunk_fn or run_chunk)
        finally:
            progress.close()
    except BaseException:
        executor.shutdown(cancel=True)
        raise
    executor.shutdown(cancel=False)
    summary = summarize_folder(folder)
    write_summary(summary, folder)
    return SweepResult(
        out_dir=folder,
        manifest=manifest,
        summary=summary,
        failures=sched.failures,
        chunks_run=sched.chunks_run,
        chunks_skipped=sched.chunks_skipped,
        replications_run=sched.replications_run,
        wall_s=time.perf_counter() - t0,
    )


# -- reading a sweep folder ----------------------------------------------------------------


def list_shards(path: str | os.PathLike[str]) -> dict[int, list[tuple[Chunk, Path]]]:
    """The finished shards of a sweep folder, per cell, sorted by first replication.

    Temporary files of writers still at work are ignored.

    Raises
    ------
    MavsimError
        If two shards of a cell overlap (never written by :func:`run_sweep`).
    """
    out: dict[int, list[tuple[Chunk, Path]]] = {}
    folder = Path(path) / SHARDS_DIR
    if not folder.is_dir():
        return out
    for p in folder.iterdir():
        m = SHARD_RE.match(p.name)
        if m:
            chunk = Chunk(int(m[1]), int(m[2]), int(m[3]))
            out.setdefault(chunk.cell, []).append((chunk, p))
    for cell, items in out.items():
        items.sort(key=lambda cp: cp[0].first)
        for (a, _), (b, _) in itertools.pairwise(items):
            if b.first <= a.last:
                raise MavsimError(
                    f"{folder}: shards {a.shard_name} and {b.shard_name} of cell {cell} overlap"
                )
    return out


def _read_cell(shards: Sequence[tuple[Chunk, Path]], columns: Sequence[str] | None) -> pa.Table:
    tables = [pq.read_table(p, columns=list(columns) if columns else None) for _, p in shards]
    return pa.concat_tables(tables) if tables else pa.table({})


def read_rows(path: str | os.PathLike[str], columns: Sequence[str] | None = None) -> pd.DataFrame:
    """All per-replication rows of a sweep folder, sorted by (cell, replication).

    Parameters
    ----------
    path : path-like
        A sweep folder.
    columns : sequence of str, optional
        Only these columns (the default is all: records, grid keys, ``cell``).

    Notes
    -----
    Loads every shard: meant for small sweeps, tests and figures; prefer
    :func:`summarize_folder` for large ones.
    """
    import pandas as pd

    order = ["cell", "replication"]
    wanted = list(columns) if columns is not None else None
    read = None if wanted is None else [*wanted, *(c for c in order if c not in wanted)]
    shards = list_shards(path)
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
    lo, hi = row[f"{TARGET_METRIC}_lo"], row[f"{TARGET_METRIC}_hi"]
    if n > 0 and math.isfinite(lo) and math.isfinite(hi) and (hi - lo) / 2 < target:
        return "target"
    return "cap" if n >= int(manifest["max_replications"]) else "incomplete"


def summarize_folder(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The summary table of a sweep folder (also of one still being written).

    Reads the shards one cell at a time and applies :func:`mavsim.analysis.summarize`
    to each cell, so the numbers match ``mavsim run --json``.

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
        row, cell 0, without grid keys).
    """
    import pandas as pd

    from mavsim.analysis import summarize, summary_row
    from mavsim.records import REPLICATION_FIELDS
    from mavsim.scenario import replace_dotted, scenario_from_dict

    manifest = read_manifest(path, kinds=("mavsim-sweep", "mavsim-run"))
    base = scenario_from_dict(manifest["scenario"], source=str(Path(path) / MANIFEST_FILE))
    if manifest["kind"] == "mavsim-run":
        return _summarize_run_folder(Path(path), base)
    shards = list_shards(path)
    keys = grid_columns(manifest["grid"])
    rows = []
    for entry in manifest["cells"]:
        index = int(entry["cell"])
        values = entry["values"]
        cell_scn = replace_dotted(base, {**values, "run.seed": int(entry["seed"])})
        table = _read_cell(shards.get(index, []), REPLICATION_FIELDS)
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
