"""The sweep driver: :func:`run_sweep` ties grid, store, scheduler and executor together."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict, Unpack

from mavsim.analysis import RATE_METRICS
from mavsim.batch.chunks import TARGET_METRIC, ChunkFailure, ChunkOutcome, ChunkTask
from mavsim.batch.executors import ClusterLostError, _drive, _Executor, _LostError, _make_executor
from mavsim.batch.grid import Cell, _grid_type, _jsonable_grid, expand, grid_columns
from mavsim.batch.schedule import Schedule, _Scheduler, default_chunk_size
from mavsim.batch.store import (
    SHARDS_DIR,
    SWEEP_FORMAT,
    _count_shards,
    _new_manifest,
    _remove_empty,
    _write_manifest,
    claim_folder,
)
from mavsim.batch.summary import summarize_folder, write_summary
from mavsim.batch.worker import _prepare_key, _prepared_for, run_chunk
from mavsim.errors import InputError, MavsimError, OutputError
from mavsim.progress import Progress

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario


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


class SweepKwargs(TypedDict, total=False):
    """The options of :func:`run_sweep`, by keyword (the fields of :class:`SweepOptions`)."""

    replications: int | None
    workers: int | None
    dask: str | None
    resume: bool
    target_ci: float | None
    target_metric: str | None
    max_replications: int | None
    chunk_size: int | None
    quiet: bool
    engine: str | None


@dataclass(frozen=True)
class SweepOptions:
    """The options of a sweep, as given (see :func:`run_sweep` for their meaning).

    :meth:`check` checks them against the scenario.
    """

    replications: int | None = None
    workers: int | None = None
    dask: str | None = None
    resume: bool = False
    target_ci: float | None = None
    target_metric: str | None = None
    max_replications: int | None = None
    chunk_size: int | None = None
    quiet: bool = True
    engine: str | None = None

    def check(self, scenario: Scenario) -> tuple[int, int]:
        """Replications per cell and the cap per cell.

        Raises
        ------
        InputError
            For a bad count, half-width, metric or chunk size, or an option that applies
            only with ``target_ci``.
        """
        reps = int(scenario.run.replications if self.replications is None else self.replications)
        if reps < 1:
            raise InputError(f"replications: {reps}; give at least 1")
        if self.chunk_size is not None and self.chunk_size < 1:
            raise InputError(f"chunk_size: {self.chunk_size}; give at least 1")
        if self.target_ci is None:
            if self.max_replications is not None:
                raise InputError("max_replications: applies only with a target_ci")
            if self.target_metric is not None:
                raise InputError("target_metric: applies only with a target_ci")
            return reps, reps
        if not 0 < self.target_ci < 0.5:
            raise InputError(f"target_ci: {self.target_ci}; give a half-width in (0, 0.5)")
        cap = int(self.max_replications) if self.max_replications is not None else 10 * reps
        if (self.target_metric or TARGET_METRIC) not in RATE_METRICS:
            raise InputError(
                f"target_metric: {self.target_metric}; allowed: {', '.join(RATE_METRICS)}"
            )
        if cap < reps:
            raise InputError(f"max_replications: {cap}; must be at least the replications, {reps}")
        return reps, cap


@dataclass(frozen=True)
class _Sweep:
    """A sweep checked and expanded, before anything is written."""

    scenario: Scenario
    cells: list[Cell]
    grid_types: dict[str, str]
    request: dict[str, Any]  # the manifest fields that identify the sweep (resume)
    replications: int
    cap: int
    engine: str

    def schedule(self, chunk_size: int) -> Schedule:
        """The scheduler's view of the sweep, once the chunk size is known."""
        target_ci = self.request["target_ci"]
        return Schedule(
            replications=self.replications,
            cap=self.cap,
            chunk_size=int(chunk_size),
            engine=self.engine,
            target_ci=target_ci,
            target_metric=self.request["target_metric"] or TARGET_METRIC,
        )


def run_sweep(
    scenario: Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    *,
    out_dir: str | os.PathLike[str],
    _chunk_fn: Callable[[ChunkTask], ChunkOutcome] | None = None,
    **options: Unpack[SweepKwargs],
) -> SweepResult:
    """Run a sweep and write its folder (manifest, shards, summary).

    The options are keywords, gathered into one :class:`SweepOptions`.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; ``run.seed`` is the root seed.
    grid : mapping or None
        Dotted key -> values; None uses the scenario's ``sweep:`` section. Combine a YAML
        section with command-line keys through :func:`merge_grid` first.
    out_dir : path-like
        The sweep folder; must not already hold a sweep unless `resume`. It is locked
        while the sweep runs.
    replications : int or None
        Replications per cell (the initial number with `target_ci`); default
        ``scenario.run.replications``.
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

    t0 = time.perf_counter()
    opts = SweepOptions(**options)
    sweep = _plan_sweep(scenario, grid, opts)  # validates everything before anything is written
    folder = Path(out_dir)
    check_writable(folder)
    created = not folder.exists()
    try:
        with lock_folder(folder):
            result = _run_in_folder(sweep, folder, opts, _chunk_fn or run_chunk)
    except BaseException:
        if created:
            _remove_empty(folder)  # only if nothing but the lock was written
        raise
    result.wall_s = time.perf_counter() - t0
    return result


def _plan_sweep(
    scenario: Scenario, grid: Mapping[str, Sequence[Any]] | None, opts: SweepOptions
) -> _Sweep:
    """Check the options, expand the grid and build every terrain once; write nothing."""
    from mavsim.scenario import scenario_hash

    grid = dict(scenario.sweep) if grid is None else {k: tuple(v) for k, v in grid.items()}
    reps, cap = opts.check(scenario)
    target_metric = opts.target_metric
    if opts.target_ci is not None:
        target_metric = target_metric or TARGET_METRIC
    engine = opts.engine or scenario.run.engine
    cells = expand(scenario, grid)
    if engine == "fast":
        _check_fast(cells)
    cells = _prepare_cells(cells)  # the terrain: built or downloaded once, here
    grid_types = {k: _grid_type([c.values[k] for c in cells]) for k in grid_columns(grid)}
    request = {
        "kind": "mavsim-sweep",
        "format": SWEEP_FORMAT,
        "scenario_name": scenario.name,
        "scenario_hash": scenario_hash(scenario),
        "root_seed": int(scenario.run.seed),
        "grid": _jsonable_grid(grid),
        "replications": reps,
        "target_ci": opts.target_ci,
        "target_metric": target_metric,
        "max_replications": cap if opts.target_ci is not None else None,
        "engine": engine,
    }
    return _Sweep(scenario, cells, grid_types, request, reps, cap, engine)


def _run_in_folder(
    sweep: _Sweep, folder: Path, opts: SweepOptions, fn: Callable[[ChunkTask], ChunkOutcome]
) -> SweepResult:
    """Claim the (locked) folder, run every chunk and write the summary."""
    claim = claim_folder(
        folder,
        sweep.request,
        sweep.cells,
        sweep.grid_types,
        resume=opts.resume,
        chunk_size=opts.chunk_size,
    )
    # Made before anything is written: a missing or unreachable Dask is bad input.
    executor = _make_executor(opts.workers, opts.dask)
    try:
        manifest = claim.manifest
        chunk_size = claim.chunk_size
        if manifest is None:
            if chunk_size is None:
                chunk_size = default_chunk_size(
                    claim.cells, sweep.engine, sweep.replications, executor.capacity
                )
            manifest = _new_manifest(
                sweep.request,
                sweep.scenario,
                claim.cells,
                chunk_size,
                claim.grid_types,
                executor.describe(),
            )
            _write_manifest(manifest, folder)
        assert chunk_size is not None  # a resumed folder gives its own
        sched = _Scheduler(
            claim.cells,
            sweep.schedule(chunk_size),
            shards=folder / SHARDS_DIR,
            grid_types=claim.grid_types,
            existing=claim.existing,
            progress=Progress(0, "replications", enabled=False if opts.quiet else None),
        )
        _run_chunks(sched, executor, fn, folder)
    except BaseException:
        executor.shutdown(cancel=True)
        raise
    executor.shutdown(cancel=False)
    summary, write_error = _finish_folder(folder, sched)
    return SweepResult(
        out_dir=folder,
        manifest=manifest,
        summary=summary,
        failures=sched.failures,
        chunks_run=sched.chunks_run,
        chunks_skipped=sched.chunks_skipped,
        replications_run=sched.replications_run,
        notes=claim.notes,
        write_error=write_error,
    )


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


def iter_failures(result: SweepResult) -> Iterator[str]:
    """One line per failed chunk, for printing."""
    for f in result.failures:
        yield str(f)
