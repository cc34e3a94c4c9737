"""The sweep folder: shards, manifest, scanning shards by value, resume, reading rows."""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyarrow as pa
import pyarrow.parquet as pq

from mavsim.batch.chunks import Chunk, ChunkTask
from mavsim.batch.grid import Cell, _grid_column, _normal_grid, grid_columns
from mavsim.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario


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


@dataclass
class FolderClaim:
    """What a sweep finds in its (locked) folder: nothing yet, or the sweep to resume.

    Attributes
    ----------
    cells : list of Cell
        The cells, numbered as the folder's manifest numbers them on resume.
    manifest : dict or None
        The folder's manifest on resume; None for a new sweep (not written yet).
    chunk_size : int or None
        The folder's on resume, else the one asked for (None: the cost model's).
    grid_types : dict
        The Arrow type of each grid column (the folder's on resume).
    existing : set of Chunk
        Chunks whose shards are on disk and belong to this sweep.
    notes : list of str
        What was done that the user should hear of (a damaged shard set aside).
    """

    cells: list[Cell]
    manifest: dict[str, Any] | None
    chunk_size: int | None
    grid_types: dict[str, str]
    existing: set[Chunk] = field(default_factory=set)
    notes: list[str] = field(default_factory=list)


def claim_folder(
    folder: Path,
    request: Mapping[str, Any],
    cells: Sequence[Cell],
    grid_types: Mapping[str, str],
    *,
    resume: bool,
    chunk_size: int | None,
) -> FolderClaim:
    """Check that the sweep may write `folder` (the caller holds its lock).

    A new sweep needs a folder without one; ``resume`` needs the same sweep there
    (:func:`_resume_cells`) and its chunk size, and sets damaged shards aside.

    Raises
    ------
    InputError
        For a folder holding a sweep (without `resume`), another sweep, or another chunk
        size (one line each).
    """
    if not resume:
        if _holds_sweep(folder):
            raise InputError(
                f"resume: {folder} already holds a sweep; resume it to continue, "
                "or choose another folder"
            )
        return FolderClaim(list(cells), None, chunk_size, dict(grid_types))
    manifest = read_manifest(folder)
    renumbered = _resume_cells(folder, manifest, request, cells)
    if chunk_size is not None and chunk_size != manifest["chunk_size"]:
        raise InputError(
            f"chunk_size: {chunk_size}; the sweep in {folder} uses "
            f"{manifest['chunk_size']}; resume with it (or leave it unset)"
        )
    notes: list[str] = []
    existing = _existing_shards(folder, manifest, notes)
    types = dict(manifest.get("grid_types") or grid_types)
    return FolderClaim(renumbered, manifest, int(manifest["chunk_size"]), types, existing, notes)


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
    executor: Mapping[str, Any],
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
        "executor": dict(executor),  # what ran it (kind, address, workers)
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


def _write_manifest(manifest: Mapping[str, Any], folder: Path) -> None:
    from mavsim._atomic import output_error
    from mavsim.records import write_json_atomic

    try:
        (folder / SHARDS_DIR).mkdir(parents=True, exist_ok=True)
        write_json_atomic(manifest, folder / MANIFEST_FILE)
    except OSError as exc:
        raise output_error(exc, "output folder", folder) from None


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
