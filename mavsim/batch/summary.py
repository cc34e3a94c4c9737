"""The summary of a sweep folder: one row per cell, read one cell at a time."""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyarrow as pa
import pyarrow.parquet as pq

from mavsim.analysis import MEAN_METRICS, RATE_METRICS, SUMMARY_COLUMNS
from mavsim.batch.chunks import TARGET_METRIC
from mavsim.batch.grid import grid_columns
from mavsim.batch.store import (
    MANIFEST_FILE,
    SUMMARY_CSV,
    SUMMARY_PARQUET,
    _read_cell,
    read_manifest,
    scan_shards,
)
from mavsim.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario


#: The run summary's metrics, each with ``M``, ``M_lo``, ``M_hi``, ``M_theory`` columns.
SUMMARY_METRICS: tuple[str, ...] = RATE_METRICS + MEAN_METRICS
_SUMMARY_COLUMNS = SUMMARY_COLUMNS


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
