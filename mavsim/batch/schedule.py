"""Which chunks run: the chunk grid, the cost model that sizes chunks, the scheduler."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow.parquet as pq

from mavsim.analysis import RateSums, rate_sums, rate_sums_columns
from mavsim.batch.chunks import TARGET_METRIC, Chunk, ChunkFailure, ChunkOutcome, ChunkTask
from mavsim.batch.grid import Cell
from mavsim.batch.store import SHARDS_DIR
from mavsim.progress import Progress

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: A chunk should take about this long (s): long enough to amortise task overhead.
DEFAULT_CHUNK_S = 2.0
#: ... and, when cut finer to balance the workers, at least this long (s).
MIN_CHUNK_S = 0.5
#: Chunks per worker aimed at when the sweep is long enough (load balance).
CHUNKS_PER_WORKER = 4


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
