"""Record types and their writers (docs/model.md 3.7, docs/architecture.md "Record fields").

One record type per granularity: :class:`ReplicationRecord` (one row per replication,
filled by every engine) and :class:`DecisionRecord` (one row per swarm decision, with
``--trace``). They become pyarrow tables with a fixed, explicit schema
(:data:`REPLICATION_SCHEMA`, :data:`DECISION_SCHEMA`), so an empty table and the tables of
every engine have identical schemas.

Writers never leave a half-written file: :func:`write_parquet_atomic` and
:func:`write_json_atomic` write a temporary file in the target's folder, fsync it and
``os.replace`` it onto the target. :func:`write_run` writes a whole run folder
(``replications.parquet``, ``decisions.parquet`` with trace, ``manifest.json``,
``summary.json``); a new folder is first assembled under a temporary sibling name and
renamed into place, so the folder appears complete or not at all.

:class:`~mavsim.record_columns.RecordColumns` (its own module) holds the records of a
vectorised run as columns, so the writers and summaries never build the objects.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
import platform
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from mavsim._atomic import atomic_path
from mavsim.errors import InputError
from mavsim.models.registry import get_model

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: The record column of the headline mission success, the same in every command, plot and
#: replay (docs/metrics.md): at least ceil(m/2) of the m MAVs reached the target.
HEADLINE_SUCCESS = "success_majority"


@dataclass(slots=True)
class ReplicationRecord:
    """The outcome of one replication (docs/architecture.md "Record fields").

    Counts are totals over the replication. ``*_decisions``/``*_wrong`` count the MAVs'
    decisions (one per deciding MAV per decision point, after the vote; wrong when the MAV
    ends up on a wrong value), so a swarm whose radio reaches nobody has the error rate of
    a lone MAV; ``group_decisions`` counts the swarm decisions (one per deciding group per
    decision point); ``*_readings`` are the individual MAV readings before the vote. The
    ``mavsim-java`` swarm never splits, so there each decision is the whole swarm's move
    and is counted once. ``rounds``, ``rounds_correct`` and
    ``round_accuracy`` belong to the ``mavsim-java`` model (0, 0 and NaN for ``paper``).
    Energies are in joules, distance in metres (mean per MAV), times in seconds; the
    ``mavsim-java`` model's energy is in the original's unit, W·m
    (``energy_wm_per_mav``; its joule columns are NaN), and ``energy_wm_per_mav`` is NaN
    for ``paper``.

    ``advice_group_decisions`` and ``recognition_group_decisions`` split
    ``group_decisions`` by kind: the independent trials of the decision errors' intervals.
    ``segment_pairs`` counts the (MAV, segment) pairs started (a MAV starts a segment
    attempt with its advice decision), ``segment_pairs_wrong`` those flown wrong (advice
    or recognition wrong), ``segment_groups`` the group decisions that started them.
    ``energy_j_per_mav_theory`` is the closed form of ``energy_j_per_mav`` for this
    replication's plan (``mavsim.analysis.energy_theory_j``; NaN where it does not hold).
    ``energy_radio_j_per_mav`` is the part of ``energy_j_per_mav`` spent sending and
    receiving vote messages (``energy.radio``; 0 when it is off, NaN for ``mavsim-java``),
    ``energy_radio_j_per_mav_theory`` its closed form (0 when off).
    ``mavs_lost`` splits by reason into ``mavs_lost_wrong`` (a wrong decision under
    ``abort``), ``mavs_lost_retries`` (out of ``decision.max_retries``), ``mavs_lost_legs``
    (the leg bound), ``mavs_lost_separated`` (left alone by a split, out of radio range of
    every other MAV, when lost), ``mavs_battery_out`` and ``mavs_failed``. Every column is
    defined in docs/metrics.md.
    """

    replication: int
    seed: int
    swarm_size: int
    segments: int
    segments_correct: int
    success_all: bool
    success_any: bool
    success_majority: bool
    recognition_decisions: int
    recognition_wrong: int
    advice_decisions: int
    advice_wrong: int
    group_decisions: int
    advice_group_decisions: int
    recognition_group_decisions: int
    segment_pairs: int
    segment_pairs_wrong: int
    segment_groups: int
    recognition_readings: int
    recognition_readings_wrong: int
    advice_readings: int
    advice_readings_wrong: int
    rounds: int
    rounds_correct: int
    round_accuracy: float
    round_accuracy_theory: float
    energy_j_per_mav: float
    energy_j_per_mav_theory: float
    energy_j_swarm: float
    energy_wm_per_mav: float
    distance_m: float
    flight_time_s: float
    messages_sent: int
    messages_delivered: int
    messages_lost: int
    splits: int
    mavs_lost: int
    mavs_failed: int
    mavs_battery_out: int
    mavs_lost_wrong: int
    mavs_lost_retries: int
    mavs_lost_legs: int
    mavs_lost_separated: int
    events: int
    engine: str
    # last, with a default: added after the others, so records built without radio
    # energy (its default, off) keep their meaning
    energy_radio_j_per_mav: float = 0.0
    energy_radio_j_per_mav_theory: float = 0.0


@dataclass(slots=True)
class DecisionRecord:
    """One swarm decision (with ``--trace``).

    ``kind`` is ``"advice"``, ``"recognition"`` or ``"move"`` (a ``mavsim-java`` round);
    ``votes`` is the JSON object value -> count of the votes the group decided on;
    ``landmark`` is where the decision is taken.
    """

    replication: int
    time_s: float
    group: int
    landmark: str
    kind: str
    segment: int
    votes: str
    chosen: str
    correct_value: str
    correct: bool
    group_size: int


def encode_votes(counts: Mapping[Any, int]) -> str:
    """The canonical ``votes`` string of a :class:`DecisionRecord`.

    JSON of value -> count with string keys in sorted order and no spaces, so the same
    vote always gives the same bytes (and ``decisions.parquet`` stays reproducible).

    Examples
    --------
    >>> encode_votes({"n7": 3, "n2": 2})
    '{"n2":2,"n7":3}'
    """
    return json.dumps(
        {str(k): int(v) for k, v in counts.items()}, sort_keys=True, separators=(",", ":")
    )


_ARROW_TYPES: dict[Any, pa.DataType] = {
    int: pa.int64(),
    float: pa.float64(),
    bool: pa.bool_(),
    str: pa.string(),
    "int": pa.int64(),
    "float": pa.float64(),
    "bool": pa.bool_(),
    "str": pa.string(),
}


def _schema_of(cls: type) -> pa.Schema:
    # Annotations are strings under ``from __future__ import annotations``.
    fields = [
        pa.field(f.name, _ARROW_TYPES[f.type], nullable=False) for f in dataclasses.fields(cls)
    ]
    return pa.schema(fields)


#: The schema of ``replications.parquet`` (and of :func:`records_table`).
REPLICATION_SCHEMA: pa.Schema = _schema_of(ReplicationRecord)
#: The schema of ``decisions.parquet`` (and of :func:`decisions_table`).
DECISION_SCHEMA: pa.Schema = _schema_of(DecisionRecord)
#: Column names of a replication table, in order.
REPLICATION_FIELDS: tuple[str, ...] = tuple(REPLICATION_SCHEMA.names)
#: Column names of a decision table, in order.
DECISION_FIELDS: tuple[str, ...] = tuple(DECISION_SCHEMA.names)


def _table(rows: Iterable[Any], cls: type, schema: pa.Schema) -> pa.Table:
    rows = list(rows)
    for r in rows:
        if not isinstance(r, cls):
            raise TypeError(f"expected {cls.__name__}, got {type(r).__name__}")
    arrays = [
        pa.array([getattr(r, name) for r in rows], type=field.type)
        for name, field in zip(schema.names, schema, strict=True)
    ]
    return pa.Table.from_arrays(arrays, schema=schema)


def records_table(records: Iterable[ReplicationRecord]) -> pa.Table:
    """The replication records as a table with :data:`REPLICATION_SCHEMA`.

    Parameters
    ----------
    records : iterable of ReplicationRecord
        In the order they should appear (possibly empty).

    Returns
    -------
    pyarrow.Table
        One row per record; the schema never depends on the records.
    """
    from mavsim.record_columns import RecordColumns

    if isinstance(records, RecordColumns):  # straight from the columns: no records built
        return records.table()
    return _table(records, ReplicationRecord, REPLICATION_SCHEMA)


def decisions_table(decisions: Iterable[DecisionRecord]) -> pa.Table:
    """The decision records as a table with :data:`DECISION_SCHEMA`."""
    return _table(decisions, DecisionRecord, DECISION_SCHEMA)


def records_from_table(table: pa.Table) -> list[ReplicationRecord]:
    """Turn a replication table (e.g. from :func:`read_records`) back into records.

    Extra columns (such as the grid keys of a sweep shard) are ignored.
    """
    _require_columns(table, REPLICATION_FIELDS, "replication table")
    cols = [table.column(name).to_pylist() for name in REPLICATION_FIELDS]
    return [ReplicationRecord(*row) for row in zip(*cols, strict=True)]


def _require_columns(table: pa.Table, names: Sequence[str], what: str) -> None:
    missing = [n for n in names if n not in table.column_names]
    if missing:
        raise InputError(f"{what}: missing columns {', '.join(missing)}")


# -- atomic writers -----------------------------------------------------------------------


def _write_atomic(path: Path, write: Any) -> Path:
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        write(fh)
    return Path(path)


def write_parquet_atomic(table: pa.Table, path: str | os.PathLike[str]) -> Path:
    """Write `table` to the Parquet file `path` atomically.

    The table goes to a temporary file in the same folder, which is fsynced and then
    renamed onto `path` (``os.replace``), so readers see the old file or the complete new
    one, never a partial file. The same table always gives a byte-identical file (no
    timestamps, fixed compression and row-group layout). Missing parent folders are
    created.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return _write_atomic(
        Path(path),
        lambda fh: pq.write_table(
            table, fh, compression="zstd", row_group_size=1 << 20, write_statistics=True
        ),
    )


def _jsonable(obj: Any) -> Any:
    """Plain JSON types: NaN and infinities become null, numpy scalars Python numbers."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def write_json_atomic(obj: Any, path: str | os.PathLike[str]) -> Path:
    """Write `obj` as indented UTF-8 JSON to `path` atomically.

    NaN and infinite floats are written as ``null`` (strict JSON has no NaN); numpy
    scalars and arrays become plain numbers and lists. Key order is kept.
    """
    text = json.dumps(_jsonable(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    data = text.encode("utf-8")
    return _write_atomic(Path(path), lambda fh: fh.write(data))


def read_records(path: str | os.PathLike[str]) -> pa.Table:
    """Read a replication table from a Parquet file or a run folder.

    Parameters
    ----------
    path : path-like
        A ``.parquet`` file, or a folder written by :func:`write_run` (its
        ``replications.parquet`` is read).

    Raises
    ------
    InputError
        If the file is missing, not Parquet, or lacks the record columns.
    """
    p = Path(path)
    if p.is_dir():
        p = p / REPLICATIONS_FILE
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        table = pq.read_table(p)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{p}: not a readable Parquet file ({exc})") from None
    _require_columns(table, REPLICATION_FIELDS, str(p))
    return table


# -- run folders --------------------------------------------------------------------------

REPLICATIONS_FILE = "replications.parquet"
DECISIONS_FILE = "decisions.parquet"
MANIFEST_FILE = "manifest.json"
SUMMARY_FILE = "summary.json"


class RunResultLike(Protocol):
    """What :func:`write_run` needs of ``mavsim.sim.RunResult``."""

    @property
    def records(self) -> Sequence[ReplicationRecord]: ...
    @property
    def decisions(self) -> Sequence[DecisionRecord]: ...
    @property
    def engine(self) -> str: ...


_VERSIONED = ("mavsim", "numpy", "scipy", "simpy", "networkx", "osmnx", "pyarrow")


def package_versions() -> dict[str, str | None]:
    """Versions of Python and the packages that determine results (None if absent).

    Read from package metadata, so nothing heavy (e.g. osmnx) is imported.
    """
    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def utc_timestamp() -> str:
    """The current UTC time as ISO 8601 with a ``Z`` suffix, to the second."""
    now = _dt.datetime.now(_dt.UTC).replace(microsecond=0)
    return now.isoformat().replace("+00:00", "Z")


def tie_break_origin(scenario: Scenario) -> str:
    """Where the scenario's ``decision.tie_break`` comes from, for summaries and manifests.

    ``"scenario"`` (the file or ``--set``), ``"mavsim-java preset, legacy map"`` or
    ``"mavsim-java preset"`` (``legacy_hash`` on legacy folders, ``random`` elsewhere:
    docs/compat.md), or ``"default"``.
    """
    if "decision.tie_break" in scenario.locations:
        return "scenario"
    if get_model(scenario.model).preset:
        legacy = scenario.terrain.kind == "legacy"
        return f"{scenario.model} preset, legacy map" if legacy else f"{scenario.model} preset"
    return "default"


def make_manifest(
    result: RunResultLike,
    scenario: Scenario,
    *,
    trace: bool,
    terrain_hash: str | None = None,
) -> dict[str, Any]:
    """The manifest of a run: resolved scenario, hashes, seed, engine, versions, time."""
    from mavsim.record_columns import replication_indices
    from mavsim.scenario import scenario_hash, scenario_to_dict

    reps = replication_indices(result.records)
    files = [REPLICATIONS_FILE, MANIFEST_FILE, SUMMARY_FILE]
    if trace:
        files.insert(1, DECISIONS_FILE)
    return {
        "kind": "mavsim-run",
        "scenario_name": scenario.name,
        "scenario_hash": scenario_hash(scenario),
        "terrain_hash": terrain_hash,
        "seed": scenario.run.seed,
        "replications": int(reps.size),
        "replication_first": int(reps.min()) if reps.size else None,
        "replication_last": int(reps.max()) if reps.size else None,
        "engine": result.engine,
        "events": getattr(result, "events", None),
        "wall_s": getattr(result, "wall_s", None),
        "trace": bool(trace),
        "tie_break": {
            "value": scenario.decision.tie_break,
            "origin": tie_break_origin(scenario),
        },
        "files": files,
        "created_utc": utc_timestamp(),
        "versions": package_versions(),
        "scenario": scenario_to_dict(scenario),
    }


def _write_run_files(
    folder: Path,
    result: RunResultLike,
    scenario: Scenario,
    summary: Mapping[str, Any],
    trace: bool,
    terrain_hash: str | None,
) -> None:
    # Sorted by replication so that the file does not depend on execution order.
    from mavsim.record_columns import sorted_by_replication

    records = sorted_by_replication(result.records)
    write_parquet_atomic(records_table(records), folder / REPLICATIONS_FILE)
    if trace:
        decisions = sorted(result.decisions, key=lambda d: (d.replication, d.time_s))
        write_parquet_atomic(decisions_table(decisions), folder / DECISIONS_FILE)
    write_json_atomic(
        make_manifest(result, scenario, trace=trace, terrain_hash=terrain_hash),
        folder / MANIFEST_FILE,
    )
    write_json_atomic(summary, folder / SUMMARY_FILE)


#: The files a run folder is made of: never carried over from an older run.
_RUN_FILES = frozenset({REPLICATIONS_FILE, DECISIONS_FILE, MANIFEST_FILE, SUMMARY_FILE})


def write_run(
    out_dir: str | os.PathLike[str],
    result: RunResultLike,
    scenario: Scenario,
    summary: Mapping[str, Any],
    *,
    trace: bool = False,
    terrain_hash: str | None = None,
) -> Path:
    """Write a run folder: records, decisions (trace), manifest and summary.

    Parameters
    ----------
    out_dir : path-like
        The run folder. Its files are assembled in a temporary sibling folder that then
        takes the place of `out_dir` as a whole (an existing run folder is replaced, not
        updated file by file), so a failure or a kill at any point leaves the old folder
        intact, or no folder, and never one whose files come from two runs. Files that
        are not run files (e.g. the user's notes) are carried over; a
        ``decisions.parquet`` of an earlier traced run is not.
    result : RunResult
        ``records``, ``decisions`` and ``engine`` (``events`` and ``wall_s`` if present).
    scenario : Scenario
        The resolved scenario (stored in the manifest with its hash).
    summary : mapping
        The summary of :func:`mavsim.analysis.summarize` (plus run metadata).
    trace : bool
        Also write ``decisions.parquet``.
    terrain_hash : str, optional
        Stored in the manifest.

    Returns
    -------
    pathlib.Path
        The run folder.

    Raises
    ------
    InputError
        If `out_dir` is a file, or cannot be written.
    OutputError
        If the disk is full (the old folder, if any, is kept).
    """
    from mavsim._atomic import output_error, replace_folder

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {out}: exists and is not a folder")
    try:
        return replace_folder(
            out,
            lambda tmp: _write_run_files(tmp, result, scenario, summary, trace, terrain_hash),
            keep=lambda name: name not in _RUN_FILES and not name.startswith("."),
        )
    except OSError as exc:
        raise output_error(exc, "output folder", out) from None


__all__ = [
    "DECISIONS_FILE",
    "DECISION_FIELDS",
    "DECISION_SCHEMA",
    "MANIFEST_FILE",
    "REPLICATIONS_FILE",
    "REPLICATION_FIELDS",
    "REPLICATION_SCHEMA",
    "SUMMARY_FILE",
    "DecisionRecord",
    "ReplicationRecord",
    "decisions_table",
    "encode_votes",
    "make_manifest",
    "package_versions",
    "read_records",
    "records_from_table",
    "records_table",
    "utc_timestamp",
    "write_json_atomic",
    "write_parquet_atomic",
    "write_run",
]
