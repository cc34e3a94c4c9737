"""The public Python API: load a scenario, run it, sweep it, read a sweep folder.

These are the functions the command line runs (``mavsim run``, ``mavsim sweep``,
``mavsim report``), so a script gets the same records and summaries for the same seed.
They are re-exported by :mod:`mavsim` (``mavsim.run``, ``mavsim.sweep``, ...); docs/api.md
shows each with an example.

Errors a caller can cause raise :class:`mavsim.errors.InputError` naming the dotted
scenario key (``run.seed``, ``swarm.size``) or the argument at fault.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from importlib.resources import files
from pathlib import Path
from typing import Any, TypeAlias

import pandas as pd

from mavsim._yaml import parse
from mavsim.analysis import summarize
from mavsim.batch import merge_grid, parse_grid, read_manifest, read_rows, run_sweep
from mavsim.batch import summarize_folder as _summarize_folder
from mavsim.errors import InputError, MavsimError, MavsimWarning
from mavsim.physics.energy import PowerModel, get_power_model
from mavsim.record_columns import sorted_by_replication
from mavsim.records import decisions_table, records_table, tie_break_origin, write_run
from mavsim.scenario import Scenario, replace_dotted
from mavsim.scenario import load_scenario as _load_file
from mavsim.sim import RunResult, simulate
from mavsim.sim.prepare import Prepared, prepare

__all__ = [
    "RunOutput",
    "SweepOutput",
    "bundled_scenarios",
    "load_scenario",
    "power_model",
    "report",
    "run",
    "run_summary",
    "scenario_path",
    "simulate_scenario",
    "sweep",
]

#: Dotted overrides: ``"KEY=VALUE"`` strings (as ``--set``) or a mapping key -> value.
Overrides: TypeAlias = Sequence[str] | Mapping[str, Any] | None
ScenarioLike: TypeAlias = Scenario | str | os.PathLike[str]


# ------------------------------------------------------------------ bundled scenarios


def _scenarios_dir() -> Path:
    # Package data in a wheel; in a source tree or an editable install mavsim/scenarios
    # is a link to the repository's scenarios/ folder, so both resolve here.
    return Path(str(files("mavsim") / "scenarios"))


def bundled_scenarios() -> dict[str, Path]:
    """The scenarios shipped with mavsim, by name.

    Returns
    -------
    dict of str to pathlib.Path
        Name (the file name without ``.yaml``) -> the YAML file, sorted by name.
    """
    folder = _scenarios_dir()
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def scenario_path(name: str) -> Path:
    """The file of a bundled scenario.

    Parameters
    ----------
    name : str
        ``"grid10"`` or ``"grid10.yaml"`` (see :func:`bundled_scenarios`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        For a name that is not bundled (the message lists those that are).
    """
    stem = name[: -len(".yaml")] if name.endswith(".yaml") else name
    found = bundled_scenarios()
    if stem not in found:
        allowed = ", ".join(found) or "none (the package data is missing)"
        raise InputError(f"scenario {name!r} is not bundled with mavsim; bundled: {allowed}")
    return found[stem]


# ------------------------------------------------------------------ scenarios


def _override_strings(overrides: Overrides) -> list[str]:
    if overrides is None:
        return []
    if isinstance(overrides, str):
        raise InputError(
            f"overrides: expected a list of KEY=VALUE or a mapping, got {overrides!r}"
        )
    if isinstance(overrides, Mapping):
        # JSON is a subset of the YAML flow syntax the override parser reads
        return [f"{k}={json.dumps(v)}" for k, v in overrides.items()]
    return [str(o) for o in overrides]


def _override_mapping(overrides: Overrides) -> dict[str, Any]:
    if isinstance(overrides, Mapping):
        return dict(overrides)
    mapping: dict[str, Any] = {}
    for text in _override_strings(overrides):
        key, sep, raw = text.partition("=")
        located = parse(raw)
        if not sep or not key.strip() or located.problems:
            raise InputError(f"overrides: expected KEY=VALUE with a YAML value, got {text!r}")
        mapping[key.strip()] = located.data
    return mapping


def load_scenario(
    path: str | os.PathLike[str],
    overrides: Overrides = None,
    terrain: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Read, validate and resolve a scenario file.

    Parameters
    ----------
    path : path-like
        The YAML file (:func:`scenario_path` finds the bundled ones).
    overrides : sequence of str or mapping, optional
        ``["swarm.size=7"]`` or ``{"swarm.size": 7}``: dotted keys that win over the file.
    terrain : path-like, optional
        Where the terrain comes from instead (an OSM XML, GraphML or legacy folder); the
        kind is inferred from the path.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Every problem at once, each with file, line and dotted key.
    """
    return _load_file(path, _override_strings(overrides), terrain=terrain)


def _resolve(
    scenario: ScenarioLike,
    overrides: Overrides,
    terrain: str | os.PathLike[str] | None,
    run_keys: Mapping[str, Any],
) -> Scenario:
    """A validated scenario from a file or a Scenario, with overrides and run keys."""
    extra = {k: v for k, v in run_keys.items() if v is not None}
    if isinstance(scenario, Scenario):
        if terrain is not None:
            raise InputError("terrain: applies to a scenario file, not to a loaded Scenario")
        changes = {**_override_mapping(overrides), **extra}
        return replace_dotted(scenario, changes) if changes else scenario
    if not isinstance(scenario, str | os.PathLike):
        raise InputError(
            f"scenario: expected a Scenario or the path of a YAML file, got "
            f"{type(scenario).__name__}"
        )
    strings = _override_strings(overrides) + _override_strings(extra)
    return _load_file(scenario, strings, terrain=terrain)


# ------------------------------------------------------------------ one run


@dataclass(frozen=True)
class RunOutput:
    """The outcome of :func:`run`.

    Attributes
    ----------
    scenario : Scenario
        The resolved scenario that ran (with the seed and replication count used).
    engine : str
        The engine that ran: ``"des"`` or ``"fast"``.
    summary : dict
        The numbers ``mavsim run --json`` prints (docs/metrics.md).
    result : RunResult
        The raw engine output (records as ReplicationRecord objects, or the fast
        engine's RecordColumns; decisions, events, wall time).
    terrain_hash : str or None
        The hash of the terrain stored in the manifest.
    trace : bool
        Whether every swarm decision was recorded (:attr:`decisions`).
    """

    scenario: Scenario
    engine: str
    summary: dict[str, Any]
    result: RunResult = field(repr=False)
    terrain_hash: str | None = None
    trace: bool = False

    @cached_property
    def records(self) -> pd.DataFrame:
        """One row per replication, sorted by replication: the columns and types of
        ``replications.parquet``."""
        return records_table(sorted_by_replication(self.result.records)).to_pandas()

    @cached_property
    def decisions(self) -> pd.DataFrame:
        """One row per swarm decision (``decisions.parquet``); empty without ``trace``."""
        ordered = sorted(self.result.decisions, key=lambda d: (d.replication, d.time_s))
        return decisions_table(ordered).to_pandas()

    def write(self, out_dir: str | os.PathLike[str]) -> Path:
        """Write the run folder ``mavsim run --out`` writes (records, manifest, summary).

        Parameters
        ----------
        out_dir : path-like
            The folder; an existing run folder there is replaced as a whole.

        Returns
        -------
        pathlib.Path
        """
        return write_run(
            out_dir,
            self.result,
            self.scenario,
            self.summary,
            trace=self.trace,
            terrain_hash=self.terrain_hash,
        )


def run_summary(result: RunResult, scenario: Scenario) -> dict[str, Any]:
    """The summary of a run as ``mavsim run --json`` prints it: results, then metadata."""
    summary = dict(summarize(result.records, scenario))
    summary.update(
        engine=result.engine,
        events=int(result.events),
        events_per_s=result.events / result.wall_s if result.wall_s > 0 else None,
        wall_s=result.wall_s,
        seed=scenario.run.seed,
        tie_break=scenario.decision.tie_break,
        tie_break_origin=tie_break_origin(scenario),
    )
    return summary


def simulate_scenario(
    scenario: Scenario,
    *,
    engine: str | None = None,
    trace: bool = False,
    prepared: Prepared | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunOutput:
    """Run every replication of a loaded scenario (what :func:`run` and ``mavsim run`` do).

    Parameters
    ----------
    scenario : Scenario
        Validated; ``run.seed`` and ``run.replications`` say what runs.
    engine : {"auto", "des", "fast"}, optional
        Default ``run.engine``.
    trace : bool
        Also record every swarm decision (runs the discrete-event engine).
    prepared : Prepared, optional
        The terrain, landmarks and plan, if already built (:func:`mavsim.sim.prepare.prepare`).
    progress : callable, optional
        ``progress(done, total)`` after each replication.

    Returns
    -------
    RunOutput
    """
    prepared = prepare(scenario) if prepared is None else prepared
    result = simulate(scenario, engine=engine, trace=trace, prepared=prepared, progress=progress)
    return RunOutput(
        scenario=scenario,
        engine=result.engine,
        summary=run_summary(result, scenario),
        result=result,
        terrain_hash=prepared.terrain_hash,
        trace=trace,
    )


def run(
    scenario_or_path: ScenarioLike,
    *,
    replications: int | None = None,
    seed: int | None = None,
    engine: str | None = None,
    overrides: Overrides = None,
    terrain: str | os.PathLike[str] | None = None,
    trace: bool = False,
) -> RunOutput:
    """Simulate the replications of one scenario, as ``mavsim run`` does.

    Parameters
    ----------
    scenario_or_path : Scenario or path-like
        A loaded scenario or its YAML file.
    replications : int, optional
        Number of replications (``run.replications``; default the scenario's).
    seed : int, optional
        Root seed (``run.seed``; default the scenario's). Replication ``i`` depends only
        on ``(seed, i)``.
    engine : {"auto", "des", "fast"}, optional
        Default ``run.engine``.
    overrides : sequence of str or mapping, optional
        Dotted keys to change first, e.g. ``{"swarm.size": 7}``.
    terrain : path-like, optional
        Another terrain source (only with a path).
    trace : bool
        Also record every swarm decision (:attr:`RunOutput.decisions`).

    Returns
    -------
    RunOutput
        ``.records`` (one row per replication), ``.summary``, ``.scenario``, ``.engine``
        and ``.write(out_dir)``.

    Raises
    ------
    InputError
        For a bad scenario, override, seed, replication count or engine.
    """
    scenario = _resolve(
        scenario_or_path,
        overrides,
        terrain,
        {"run.seed": seed, "run.replications": replications},
    )
    return simulate_scenario(scenario, engine=engine, trace=trace)


# ------------------------------------------------------------------ sweeps


@dataclass(frozen=True)
class SweepOutput:
    """The outcome of :func:`sweep`.

    Attributes
    ----------
    summary : pandas.DataFrame
        One row per cell (``summary.parquet``; ``mavsim report`` prints it).
    folder : pathlib.Path
        The sweep folder (manifest, one Parquet shard per chunk, summary).
    manifest : dict
        Its manifest: scenario, grid, cells and their seeds.
    """

    summary: pd.DataFrame
    folder: Path
    manifest: dict[str, Any] = field(repr=False)

    @cached_property
    def records(self) -> pd.DataFrame:
        """Every replication row of every cell, with the grid keys and ``cell`` (loads
        every shard: meant for small sweeps)."""
        return read_rows(self.folder)


def _grid(grid: Mapping[str, Sequence[Any]] | Sequence[str] | None) -> dict[str, Any]:
    if grid is None:
        return {}
    if isinstance(grid, str):
        raise InputError(f"grid: expected a mapping or a list of KEY=V1,V2,..., got {grid!r}")
    if isinstance(grid, Mapping):
        return {str(k): tuple(v) for k, v in grid.items()}
    return parse_grid(grid)


# one keyword per `mavsim sweep` option, as notebooks and docs/api.md call it (PLR0913)
def sweep(  # noqa: PLR0913
    scenario_or_path: ScenarioLike,
    grid: Mapping[str, Sequence[Any]] | Sequence[str] | None = None,
    *,
    out_dir: str | os.PathLike[str],
    replications: int | None = None,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    target_ci: float | None = None,
    target_metric: str | None = None,
    max_replications: int | None = None,
    chunk_size: int | None = None,
    engine: str | None = None,
    overrides: Overrides = None,
    terrain: str | os.PathLike[str] | None = None,
    seed: int | None = None,
) -> SweepOutput:
    """Run a scenario over a grid of keys, as ``mavsim sweep`` does.

    Parameters
    ----------
    scenario_or_path : Scenario or path-like
        The base scenario or its YAML file.
    grid : mapping or sequence of str, optional
        Dotted key -> values (``{"swarm.size": (1, 3, 5)}``) or ``--grid`` strings
        (``["swarm.size=1-9:2"]``); they win, key by key, over the scenario's ``sweep:``
        section, which alone is used when `grid` is None.
    out_dir : path-like
        The sweep folder; it must not hold another sweep unless `resume`.
    replications : int, optional
        Replications per cell (default ``run.replications``).
    workers : int, optional
        Local worker processes (default all cores; 1 runs in this process), or the
        workers of ``dask="local"``.
    dask : str, optional
        ``"tcp://host:port"`` of a Dask scheduler, or ``"local"``.
    resume : bool
        Continue the sweep in `out_dir`, keeping its finished chunks.
    target_ci, target_metric, max_replications : optional
        Add chunks to a cell until the 95% half-width of `target_metric` (default
        ``mission_success``) is below `target_ci`, up to `max_replications`.
    chunk_size : int, optional
        Replications per chunk (default from a cost model, about 2 s each).
    engine : {"auto", "des", "fast"}, optional
        Default ``run.engine``.
    overrides : sequence of str or mapping, optional
        Dotted keys to change in the base scenario first.
    terrain : path-like, optional
        Another terrain source (only with a path).
    seed : int, optional
        Root seed (``run.seed``); each cell's seed derives from it and the cell's values.

    Returns
    -------
    SweepOutput
        ``.summary`` (one row per cell), ``.folder``, ``.manifest``, ``.records``.

    Raises
    ------
    InputError
        For a bad scenario, grid or option.
    MavsimError
        If chunks failed or the folder could not be written; finished chunks are kept
        and ``resume=True`` continues.
    """
    scenario = _resolve(scenario_or_path, overrides, terrain, {"run.seed": seed})
    result = run_sweep(
        scenario,
        merge_grid(scenario.sweep, _grid(grid)),
        replications=replications,
        out_dir=out_dir,
        workers=workers,
        dask=dask,
        resume=resume,
        target_ci=target_ci,
        target_metric=target_metric,
        max_replications=max_replications,
        chunk_size=chunk_size,
        engine=engine,
    )
    for note in result.notes:
        warnings.warn(note, MavsimWarning, stacklevel=2)
    if result.write_error is not None:
        raise result.write_error
    if result.failures:
        raise MavsimError(
            f"{len(result.failures)} chunks failed (first: {result.failures[0]}); finished "
            f"chunks are kept in {result.out_dir}: fix the cause and sweep again with "
            "resume=True"
        )
    return SweepOutput(summary=result.summary, folder=result.out_dir, manifest=result.manifest)


def report(folder: str | os.PathLike[str]) -> pd.DataFrame:
    """The summary table of a sweep folder, or the one row of a run folder.

    What ``mavsim report`` prints; works on a sweep still running or interrupted (cells
    not finished have ``stopped == "incomplete"``). A damaged shard is left out with a
    :class:`~mavsim.errors.MavsimWarning`.

    Parameters
    ----------
    folder : path-like
        Written by :func:`sweep`, ``mavsim sweep``, :meth:`RunOutput.write` or
        ``mavsim run``.

    Returns
    -------
    pandas.DataFrame
        One row per cell (columns in docs/metrics.md).
    """
    read_manifest(folder, kinds=("mavsim-sweep", "mavsim-run"))
    damaged: list[tuple[Path, str]] = []
    summary = _summarize_folder(folder, damaged=damaged)
    for path, reason in damaged:
        warnings.warn(f"damaged shard {path}: {reason} (not counted)", MavsimWarning, stacklevel=2)
    return summary


# ------------------------------------------------------------------ models


def power_model(name: str) -> PowerModel:
    """A MAV power model by its ``energy.model`` name (``difranco2016``, ``zeng2019``).

    Returns
    -------
    PowerModel
        With ``power_w(speed_mps)``.
    """
    return get_power_model(name)
