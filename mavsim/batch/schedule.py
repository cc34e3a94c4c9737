"""Which chunks run: the chunk grid, the cost model that sizes chunks, the scheduler."""

from __future__ import annotations

import math
import os
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow.parquet as pq

from mavsim.analysis import RateSums, rate_sums, rate_sums_columns
from mavsim.batch.chunks import TARGET_METRIC, Chunk, ChunkFailure, ChunkOutcome, ChunkTask
from mavsim.batch.grid import Cell
from mavsim.progress import Progress

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: A chunk should take about this long (s): long enough to amortise task overhead.
DEFAULT_CHUNK_S = 2.0
#: ... and, when cut finer to balance the workers, at least this long (s).
MIN_CHUNK_S = 0.5
#: Chunks per worker aimed at when the sweep is long enough (load balance).
CHUNKS_PER_WORKER = 4


def iter_chunks(cell: int, start: int, stop: int, chunk_size: int, limit: int) -> Iterator[Chunk]:
    """Chunks of one cell that cover replications ``[start, stop)``, one at a time.

    Chunk ``j`` covers ``[j * chunk_size, min((j + 1) * chunk_size, limit) - 1]``: a fixed
    grid, so that the same replication always lands in the same shard. `start` must be on
    the grid; `stop` is rounded up to it.

    Raises
    ------
    ValueError
        For a chunk size below 1 or a `start` off the grid (at once, not when iterated).
    """
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    if start % chunk_size:
        raise ValueError("start must be a multiple of chunk_size")
    return (
        Chunk(cell, first, min(first + chunk_size, limit) - 1)
        for first in range(start, min(stop, limit), chunk_size)
    )


def plan_chunks(cell: int, start: int, stop: int, chunk_size: int, limit: int) -> list[Chunk]:
    """The chunks of :func:`iter_chunks`, as a list."""
    return list(iter_chunks(cell, start, stop, chunk_size, limit))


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


# -- the scheduler -------------------------------------------------------------------------


@dataclass(frozen=True)
class Schedule:
    """What decides a sweep's chunks: the checked options of :func:`run_sweep`.

    Attributes
    ----------
    replications : int
        Replications per cell (the first batch of each cell with `target_ci`).
    cap : int
        The most replications a cell may get (`replications` without `target_ci`).
    chunk_size : int
        Replications per chunk.
    engine : str
        The engine every chunk runs.
    target_ci : float or None
        The 95% half-width of `target_metric` at which a cell stops (None: fixed).
    target_metric : str
        A rate metric of the summary.
    """

    replications: int
    cap: int
    chunk_size: int
    engine: str
    target_ci: float | None = None
    target_metric: str = TARGET_METRIC

    @property
    def limit(self) -> int:
        """Replications of each cell's chunk grid: R (fixed) or the cap (target)."""
        return self.cap if self.target_ci is not None else self.replications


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


class _TaskQueue:
    """The chunks still to hand out, made one at a time as they are taken.

    Retried tasks come first, then each planned batch in the order it was planned. A
    batch is a lazy walk over its chunk grid, never a list: the parent's memory stays
    the same however many replications a cell has.
    """

    def __init__(self, make_task: Callable[[Cell, Chunk], ChunkTask]) -> None:
        self._make_task = make_task
        self._ready: deque[ChunkTask] = deque()  # retries, and a task peeked at
        self._batches: deque[tuple[Cell, Iterator[Chunk]]] = deque()

    def add_batch(self, cell: Cell, chunks: Iterator[Chunk]) -> None:
        """Queue the chunks of one batch of `cell`, behind everything queued before."""
        self._batches.append((cell, chunks))

    def _fill(self) -> bool:
        while not self._ready and self._batches:
            cell, chunks = self._batches[0]
            chunk = next(chunks, None)
            if chunk is None:
                self._batches.popleft()
            else:
                self._ready.append(self._make_task(cell, chunk))
        return bool(self._ready)

    def __bool__(self) -> bool:
        return self._fill()

    def peek(self) -> ChunkTask:
        """The next task, left in the queue; IndexError when there is none."""
        self._fill()
        return self._ready[0]

    def popleft(self) -> ChunkTask:
        """Take the next task; IndexError when there is none."""
        self._fill()
        return self._ready.popleft()

    def appendleft(self, task: ChunkTask) -> None:
        """Put a task back in front (a retry, or one the executor did not take)."""
        self._ready.appendleft(task)


class _Scheduler:
    """Decides which chunks to run, per cell, in batches; drives the executor.

    It keeps a few counters per cell (rows, the target metric's sums), never a row and
    never a list of the chunks to come (:class:`_TaskQueue`).
    """

    def __init__(
        self,
        cells: Sequence[Cell],
        schedule: Schedule,
        *,
        shards: Path,
        grid_types: Mapping[str, str],
        existing: set[Chunk],
        progress: Progress,
    ) -> None:
        self.cells = cells
        self.schedule = schedule
        # Shard paths are joined as strings: pathlib interns every file name it parses,
        # and the parent would keep one string per chunk of the sweep.
        self.shards = os.fspath(shards)
        self.grid_types = tuple(grid_types.items())
        self.existing = existing
        self.progress = progress
        self.states = [_CellState(c, schedule.limit) for c in cells]
        self.queue = _TaskQueue(self._task)
        self.failures: list[ChunkFailure] = []
        self.chunks_run = 0
        self.chunks_skipped = 0
        self.replications_run = 0
        self.finished = 0  # cells that have stopped

    # batches -------------------------------------------------------------------------

    def start(self) -> None:
        for st in self.states:
            self._plan(st, min(self.schedule.replications, st.limit))

    def _plan(self, st: _CellState, stop: int) -> None:
        """Schedule the chunks of `st` up to replication `stop` (one batch).

        Chunks whose shard exists count at once; the others are queued lazily.
        """
        size = self.schedule.chunk_size
        chunks = iter_chunks(st.cell.index, st.planned, stop, size, st.limit)
        firsts = range(st.planned, min(stop, st.limit), size)
        if not firsts:
            self._finish(st)
            return
        st.planned = min(firsts[-1] + size, st.limit)
        st.outstanding = 0
        for chunk in chunks:  # counts only: nothing is kept per chunk
            if chunk in self.existing:
                self.chunks_skipped += 1
                rows, sums = self._counts_on_disk(chunk)
                st.rows += rows
                st.recognition = st.recognition + sums
            else:
                self.progress.total += chunk.size
                st.outstanding += 1
        if st.outstanding == 0:
            self._next_batch(st)
            return
        todo = iter_chunks(st.cell.index, firsts[0], st.planned, size, st.limit)
        self.queue.add_batch(st.cell, (c for c in todo if c not in self.existing))

    def _counts_on_disk(self, chunk: Chunk) -> tuple[int, RateSums]:
        if self.schedule.target_ci is None:
            return chunk.size, RateSums()
        metric = self.schedule.target_metric
        path = os.path.join(self.shards, chunk.shard_name)
        t = pq.read_table(path, columns=list(rate_sums_columns(metric)))
        return t.num_rows, rate_sums(t, metric)

    def _task(self, cell: Cell, chunk: Chunk) -> ChunkTask:
        return ChunkTask(
            chunk=chunk,
            seed=cell.seed,
            values=tuple(cell.values.items()),
            grid_types=self.grid_types,
            scenario=cell.scenario,
            engine=self.schedule.engine,
            shard_path=os.path.join(self.shards, chunk.shard_name),
            cell_key=cell.key,
            scenario_hash=cell.scenario_hash,
            terrain_hash=cell.terrain_hash,
            target_metric=self.schedule.target_metric,
        )

    def _absorb(self, st: _CellState, rows: int, sums: RateSums) -> None:
        st.rows += rows
        st.recognition = st.recognition + sums
        st.outstanding -= 1
        if st.outstanding == 0:
            self._next_batch(st)

    def _next_batch(self, st: _CellState) -> None:
        target_ci = self.schedule.target_ci
        if st.failed:
            self._stop(st, "incomplete")
            return
        if target_ci is None or st.planned >= st.limit:
            self._finish(st)
            return
        half = _half_width(st.recognition)
        if half < target_ci:
            self._stop(st, "target")
            return
        if st.recognition.n == 0 or not math.isfinite(half):
            want = 2 * st.planned
        else:
            # The half-width shrinks like 1/sqrt(n): aim a little past the estimate.
            want = math.ceil(st.planned * (half / target_ci) ** 2 * 1.05)
        self._plan(st, max(want, st.planned + 1))

    def _finish(self, st: _CellState) -> None:
        target_ci = self.schedule.target_ci
        if st.failed:
            self._stop(st, "incomplete")
        elif target_ci is None:
            self._stop(st, "fixed")
        else:
            self._stop(st, "target" if _half_width(st.recognition) < target_ci else "cap")

    # results -------------------------------------------------------------------------

    def done(self, task: ChunkTask, outcome: ChunkOutcome) -> None:
        if outcome.table is not None:
            from mavsim.records import write_parquet_atomic

            write_parquet_atomic(outcome.table, os.path.join(self.shards, task.chunk.shard_name))
        self.chunks_run += 1
        self.replications_run += outcome.rows
        self._absorb(self.states[task.chunk.cell], outcome.rows, outcome.recognition)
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

    def _stop(self, st: _CellState, why: str) -> None:
        if st.stopped is None:
            self.finished += 1  # counted here: summing over every cell per chunk is slow
        st.stopped = why

    def _tick(self, n: int) -> None:
        self.progress.update(n, info=f"{self.finished}/{len(self.states)} cells")


def _half_width(sums: RateSums) -> float:
    if sums.n <= 0:
        return math.inf
    lo, hi = sums.interval()
    return (hi - lo) / 2.0
