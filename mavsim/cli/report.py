"""``mavsim report``: the summary table of a sweep folder (also of one still running)."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.cli._common import (
    HelpFormatter,
    Scope,
    add_format_argument,
    check_scope,
    dumps_json,
    render_rows,
)
from mavsim.fmt import TEXT_WIDTH

if TYPE_CHECKING:
    import pandas as pd

EPILOG = """\
columns (csv and json carry all of them; text shows the main ones, each with its 95%
interval (lo, hi: M_lo, M_hi) and its theory beside it, or every column with --all; tables
wrap into blocks of at most 100 columns that repeat the cell and grid keys, --wide puts
every column on one line):
  cell, the grid keys, replications, stopped (fixed | target | cap | incomplete), seed,
  swarm_size, recognition_error, advice_error, and for each metric M (mission_success,
  recognition_decision_error, advice_decision_error, segment_error, round_accuracy,
  energy_j_per_mav, energy_j_swarm, energy_radio_j_per_mav, energy_wm_per_mav, distance_m,
  flight_time_s): M,
  M_lo, M_hi (95% interval: Wilson on the effective trials for rates, normal for means)
  and M_theory (empty where no theory applies), and theory_in_ci (1: every closed form
  of the cell lies in its interval, 0: one does not; the text output counts those cells).
  Every column is defined in docs/metrics.md.

examples:
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5,7 --out sweeps/m
  mavsim report sweeps/m
  mavsim report sweeps/m --format csv > summary.csv
  mavsim report sweeps/m --all --wide
"""

#: Metrics of the text table and their short headers (csv and json use the full names).
_TEXT_METRICS = (
    ("mission_success", "success"),
    ("recognition_decision_error", "rec_err"),
    ("advice_decision_error", "adv_err"),
    ("round_accuracy", "round_acc"),
    ("energy_j_per_mav", "energy_j/mav"),
    ("flight_time_s", "time_s"),
)

#: The text layout options (csv and json carry every column, unwrapped).
SCOPES = (Scope("--all", "all", ("text",)), Scope("--wide", "wide", ("text",)))


def register(subparsers: Any) -> None:
    """Add the ``report`` command."""
    parser = subparsers.add_parser(
        "report",
        help="print the summary table of a sweep folder",
        description="Read the shards of a sweep folder written by 'mavsim sweep' and print\n"
        "one row per cell with rates, 95% intervals and the theory beside them. Works on\n"
        "a folder that is still being written or was interrupted (cells not finished are\n"
        "marked incomplete). A folder of 'mavsim run --out' gives its one row.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "folder", metavar="DIR", help="a sweep folder, or a run folder (with manifest.json)"
    )
    add_format_argument(parser)
    parser.add_argument("--all", action="store_true", help="text: show every column")
    parser.set_defaults(func=run)


def _clean(x: Any) -> Any:
    if hasattr(x, "item") and callable(x.item):  # numpy scalars
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def text_rows(
    summary: pd.DataFrame, grid_keys: list[str]
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows and columns of the compact text table: value, 95% interval, theory.

    A metric's columns are ``M``, ``M_lo``, ``M_hi`` and ``M_theory`` (:func:`groups`).
    """
    raw = summary.to_dict("records")
    rows = [{k: _clean(v) for k, v in r.items()} for r in raw]
    columns = ["cell", *grid_keys, "replications", "stopped"]
    for metric, short in _TEXT_METRICS:
        if metric not in summary or summary[metric].isna().all():
            continue
        parts = [(short, metric), (f"{short}_lo", f"{metric}_lo"), (f"{short}_hi", f"{metric}_hi")]
        theory = f"{metric}_theory"
        if theory in summary and not summary[theory].isna().all():
            parts.append((f"{short}_theory", theory))
        for column, source in parts:
            columns.append(column)
            for r, src in zip(rows, raw, strict=True):
                r[column] = _clean(src.get(source))
    if "theory_in_ci" in summary and not summary["theory_in_ci"].isna().all():
        columns.append("theory_in_ci")
        for r, src in zip(rows, raw, strict=True):
            t = _clean(src["theory_in_ci"])
            r["theory_in_ci"] = None if t is None else ("yes" if t else "NO")
    return rows, columns


def theory_outside_count(summary: pd.DataFrame) -> str | None:
    """The text summary's line counting the cells whose closed form lies outside its
    interval (``theory_in_ci == 0``), or None when there are none."""
    if "theory_in_ci" not in summary or not len(summary):
        return None
    flagged = summary["theory_in_ci"] == 0
    n = int(flagged.sum())
    if not n:
        return None
    checked = int(summary["theory_in_ci"].notna().sum())
    cells = ", ".join(str(c) for c in summary.loc[flagged, "cell"].tolist()[:20])
    text = (
        f"theory outside its 95% interval in {n} of {checked} cells with a closed form "
        f"(cells {cells}; theory_in_ci = 0)"
    )
    return "\n".join(textwrap.wrap(text, TEXT_WIDTH, subsequent_indent="  "))


def render_summary(
    summary: pd.DataFrame,
    grid_keys: list[str],
    fmt: str,
    *,
    all_columns: bool = False,
    wide: bool = False,
) -> str:
    """The summary table as ``text``, ``csv`` or ``json`` (NaN becomes empty / null).

    Text tables wrap into blocks of at most 100 columns (each repeats the cell and the
    grid keys) unless ``wide``.
    """
    if fmt == "json":
        return dumps_json(summary.to_dict("records"))
    keys = 1 + len(grid_keys)
    if fmt == "csv" or all_columns:
        rows = [{k: _clean(v) for k, v in r.items()} for r in summary.to_dict("records")]
        columns = list(summary.columns)
        if fmt == "text":  # the cell and its grid keys first: every block repeats them
            head = ["cell", *[k for k in grid_keys if k in columns]]
            columns = head + [c for c in columns if c not in head]
        return render_rows(rows, columns, fmt, wide=wide, keys=keys, groups=groups(columns))
    rows, columns = text_rows(summary, grid_keys)
    # beside its metric, an interval bound or the theory needs no more than lo, hi, theory
    short = {c: c.rsplit("_", 1)[1] for c in columns if c.endswith(("_lo", "_hi", "_theory"))}
    return render_rows(
        rows,
        columns,
        "text",
        wide=wide,
        keys=keys,
        left=("stopped",),
        groups=groups(columns),
        headers=short,
    )


def groups(columns: list[str]) -> list[list[str]]:
    """The columns of each metric (``M``, ``M_lo``, ``M_hi``, ``M_theory``): one block."""
    out = []
    for c in columns:
        if f"{c}_lo" in columns:
            out.append([x for x in (c, f"{c}_lo", f"{c}_hi", f"{c}_theory") if x in columns])
    return out


def run(args: argparse.Namespace) -> int:
    """Print the summary of a sweep folder."""
    from mavsim.batch import grid_columns, read_manifest, summarize_folder

    check_scope(args, SCOPES, "--format", args.format)
    manifest = read_manifest(args.folder, kinds=("mavsim-sweep", "mavsim-run"))
    damaged: list[tuple[Path, str]] = []
    summary = summarize_folder(args.folder, damaged=damaged)
    for path, reason in damaged:
        print(
            f"mavsim report: damaged shard {path}: {reason} (not counted; 'mavsim sweep "
            "... --resume' runs it again)",
            file=sys.stderr,
        )
    keys = grid_columns(manifest.get("grid", {}))
    print(render_summary(summary, keys, args.format, all_columns=args.all, wide=args.wide))
    outside = theory_outside_count(summary)
    if outside and args.format == "text":
        print(outside)
    incomplete = int((summary["stopped"] == "incomplete").sum()) if len(summary) else 0
    if incomplete:
        print(
            f"mavsim report: {incomplete} of {len(summary)} cells incomplete (the sweep is "
            "running, was interrupted or had failed chunks; 'mavsim sweep ... --resume' "
            "continues it)",
            file=sys.stderr,
        )
    return 0
