"""``mavsim report``: the summary table of a sweep folder (also of one still running)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.cli._common import add_format_argument, dumps_json, render_rows

if TYPE_CHECKING:
    import pandas as pd

EPILOG = """\
columns (csv and json carry all of them; text shows the main ones as "value [95% CI]"
and their theory beside them, or every column with --all):
  cell, the grid keys, replications, stopped (fixed | target | cap | incomplete), seed,
  swarm_size, recognition_error, advice_error, and for each metric M (mission_success,
  recognition_decision_error, advice_decision_error, segment_error, round_accuracy,
  energy_j_per_mav, energy_j_swarm, energy_wm_per_mav, distance_m, flight_time_s): M,
  M_lo, M_hi (95% interval: Wilson on the effective trials for rates, normal for means)
  and M_theory (empty where no theory applies), and theory_in_ci (1: every closed form
  of the cell lies in its interval, 0: one does not; the text output counts those cells).
  Every column is defined in docs/metrics.md.

examples:
  mavsim report results/grid10-sweep
  mavsim report results/grid10-sweep --format csv > summary.csv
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
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "folder", metavar="DIR", help="a sweep folder, or a run folder (with manifest.json)"
    )
    add_format_argument(parser)
    parser.add_argument("--all", action="store_true", help="text format: show every column")
    parser.set_defaults(func=run)


def _clean(x: Any) -> Any:
    if hasattr(x, "item") and callable(x.item):  # numpy scalars
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _with_interval(value: Any, lo: Any, hi: Any) -> str | None:
    value, lo, hi = _clean(value), _clean(lo), _clean(hi)
    if value is None:
        return None
    if lo is None or hi is None:
        return f"{value:.4g}"
    return f"{value:.4g} [{lo:.3g}, {hi:.3g}]"


def text_rows(
    summary: pd.DataFrame, grid_keys: list[str]
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows and columns of the compact text table: value [95% interval], theory."""
    raw = summary.to_dict("records")
    rows = [{k: _clean(v) for k, v in r.items()} for r in raw]
    columns = ["cell", *grid_keys, "replications", "stopped"]
    for metric, short in _TEXT_METRICS:
        if metric not in summary or summary[metric].isna().all():
            continue
        columns.append(short)
        for r, src in zip(rows, raw, strict=True):
            r[short] = _with_interval(src[metric], src[f"{metric}_lo"], src[f"{metric}_hi"])
        theory = f"{metric}_theory"
        if theory in summary and not summary[theory].isna().all():
            columns.append(f"{short}_theory")
            for r, src in zip(rows, raw, strict=True):
                t = _clean(src[theory])
                r[f"{short}_theory"] = None if t is None else float(f"{t:.4g}")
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
    return (
        f"theory outside its 95% interval in {n} of {checked} cells with a closed form "
        f"(cells {cells}; theory_in_ci = 0)"
    )


def render_summary(
    summary: pd.DataFrame, grid_keys: list[str], fmt: str, *, all_columns: bool = False
) -> str:
    """The summary table as ``text``, ``csv`` or ``json`` (NaN becomes empty / null)."""
    if fmt == "json":
        return dumps_json(summary.to_dict("records"))
    if fmt == "csv" or all_columns:
        rows = [{k: _clean(v) for k, v in r.items()} for r in summary.to_dict("records")]
        return render_rows(rows, list(summary.columns), fmt)
    rows, columns = text_rows(summary, grid_keys)
    return render_rows(rows, columns, "text")


def run(args: argparse.Namespace) -> int:
    """Print the summary of a sweep folder."""
    from mavsim.batch import grid_columns, read_manifest, summarize_folder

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
    print(render_summary(summary, keys, args.format, all_columns=args.all))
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
