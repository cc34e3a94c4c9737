"""Reading a sweep's summary and drawing its curves: what the sweep kinds share.

The per-cell summary of a sweep folder (:func:`load_summary`), the metrics that
``--metric`` names (:data:`METRICS`), the split of a summary into one curve per grid cell,
and the drawing of a metric with its 95% band and its closed form. The underscored helpers
are private to :mod:`mavsim.plot`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import numpy as np
from matplotlib.lines import Line2D

from mavsim.errors import InputError
from mavsim.style import PALETTE

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = ["METRICS", "load_summary"]

#: 1 - round accuracy: the original program's metric turned into an error rate.
METRICS: dict[str, tuple[str, str]] = {
    "recognition": ("recognition_decision_error", "recognition decision error"),
    "advice": ("advice_decision_error", "advice decision error"),
    "segment": ("segment_error", "segment error (advice or recognition)"),
    "success": ("mission_success", "mission success"),
    "round-error": ("round_accuracy", "round error (1 - round accuracy)"),
    "round-accuracy": ("round_accuracy", "round accuracy"),
}

#: Short symbols of well-known grid keys, for legends.
_SYMBOLS: dict[str, str] = {
    "errors.recognition": "p",
    "errors.advice": "q",
    "swarm.size": "m",
    "mission.segments": "k",
    "radio.range_m": "range",
    "radio.loss": "loss",
    "swarm.speed_mps": "s",
    "decision.tie_break": "ties",
    "decision.rule": "rule",
    "model": "model",
}


def load_summary(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The per-cell summary of a sweep folder (or of a summary file).

    Parameters
    ----------
    path : path-like
        A sweep folder (``summary.parquet``, else its shards through
        :func:`mavsim.batch.summarize_folder`), or a ``.parquet``/``.csv`` summary file.

    Returns
    -------
    pandas.DataFrame
        One row per cell, in the "Sweep output" contract of docs/architecture.md.

    Raises
    ------
    InputError
        The path is missing, or holds no summary and no shards.
    """
    import pandas as pd

    src = Path(path)
    if not src.exists():
        raise InputError(f"{src}: no such results folder or file")
    if src.is_file():
        if src.suffix == ".parquet":
            df = pd.read_parquet(src)
        elif src.suffix == ".csv":
            df = pd.read_csv(src)
        else:
            raise InputError(
                f"{src}: not a summary file; give a sweep folder, summary.parquet or summary.csv"
            )
    elif (src / "summary.parquet").is_file():
        df = pd.read_parquet(src / "summary.parquet")
    elif (src / "shards").is_dir() and any((src / "shards").glob("*.parquet")):
        from mavsim import batch

        df = batch.summarize_folder(src)
    else:
        raise InputError(
            f"{src}: no summary.parquet and no shards/*.parquet; is this a "
            "folder written by 'mavsim sweep'?"
        )
    if len(df) == 0:
        raise InputError(f"{src}: the summary has no rows")
    return df


def _grid_keys(df: pd.DataFrame) -> list[str]:
    """Grid-key columns: dotted scenario keys (metric columns have no dots)."""
    return [c for c in df.columns if "." in c or c == "model"]


def _require(df: pd.DataFrame, columns: Sequence[str], kind: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(
            f"{kind}: the summary lacks column(s) {', '.join(missing)}; "
            f"it has {', '.join(map(str, df.columns))}"
        )


def _x_column(df: pd.DataFrame, candidates: Sequence[str], kind: str, hint: str) -> str:
    """The first candidate column that varies in the sweep, else an InputError."""
    for c in candidates:
        if c in df.columns and df[c].nunique(dropna=True) > 1:
            return c
    raise InputError(
        f"{kind}: the sweep does not vary {hint}; sweep it, e.g. over {candidates[0]}"
    )


def _fmt(v: Any) -> str:
    if isinstance(v, float | np.floating):
        return f"{float(v):g}"
    return str(v)


@dataclass(frozen=True)
class _Curve:
    label: str
    rows: pd.DataFrame


def _curves(df: pd.DataFrame, x: str, exclude: Sequence[str] = ()) -> list[_Curve]:
    """Split the summary into curves: one per combination of the other grid keys."""
    drop = {x, *exclude}
    if x == "swarm_size":
        drop.add("swarm.size")
    keys = [k for k in _grid_keys(df) if k not in drop and df[k].nunique(dropna=False) > 1]
    if not keys:
        first = df.iloc[0]
        parts = []
        if "recognition_error" in df.columns:
            pe, qe = first["recognition_error"], first.get("advice_error", math.nan)
            parts.append(f"p = q = {_fmt(pe)}" if pe == qe else f"p = {_fmt(pe)}, q = {_fmt(qe)}")
        return [_Curve(", ".join(parts) or "simulated", df.sort_values(x))]
    out = []
    for values, rows in df.groupby(keys, sort=True, dropna=False):
        vals = values if isinstance(values, tuple) else (values,)
        named = dict(zip(keys, vals, strict=True))
        p, q = named.get("errors.recognition"), named.get("errors.advice")
        parts = []
        if p is not None and q is not None and p == q:
            parts.append(f"p = q = {_fmt(p)}")
            named.pop("errors.recognition")
            named.pop("errors.advice")
        parts += [f"{_SYMBOLS.get(k, k.rsplit('.', 1)[-1])} = {_fmt(v)}" for k, v in named.items()]
        out.append(_Curve(", ".join(parts), rows.sort_values(x)))
    return out


def _metric(df: pd.DataFrame, metric: str, kind: str) -> tuple[str, str, bool]:
    """(column, label, flip) for ``metric``; flip means plot 1 - value."""
    if metric not in METRICS:
        raise InputError(f"{kind}: unknown metric {metric!r}; allowed: {', '.join(METRICS)}")
    column, label = METRICS[metric]
    _require(df, [column], kind)
    if df[column].isna().all():
        raise InputError(
            f"{kind}: the sweep has no values of {column} (metric {metric!r}); "
            "e.g. round metrics exist only for the mavsim-java model"
        )
    return column, label, metric == "round-error"


def _series(rows: pd.DataFrame, column: str, flip: bool) -> tuple[np.ndarray, ...]:
    """(value, lo, hi, theory) arrays of one metric, flipped to 1 - x if asked."""

    def col(name: str) -> np.ndarray:
        if name in rows.columns:
            return rows[name].to_numpy(dtype=float)
        return np.full(len(rows), np.nan)

    v, lo, hi, th = col(column), col(f"{column}_lo"), col(f"{column}_hi"), col(f"{column}_theory")
    if flip:
        return 1.0 - v, 1.0 - hi, 1.0 - lo, 1.0 - th
    return v, lo, hi, th


def _draw_metric(
    ax: Axes, curves: Sequence[_Curve], x: str, column: str, flip: bool, *, theory: bool = True
) -> bool:
    """Simulated points with 95% bands and the closed form dashed; True if any theory."""
    any_theory = False
    for i, curve in enumerate(curves):
        colour = PALETTE[i % len(PALETTE)]
        xs = curve.rows[x].to_numpy(dtype=float)
        v, lo, hi, th = _series(curve.rows, column, flip)
        ax.fill_between(xs, lo, hi, color=colour, alpha=0.18, lw=0)
        ax.plot(xs, v, "o-", color=colour, label=curve.label)
        if theory and np.isfinite(th).any():
            any_theory = True
            ax.plot(xs, th, "--", color=colour, lw=1.1, alpha=0.9)
    return any_theory


def _legend(ax: Axes, any_theory: bool, *, band: bool = True, **kwargs: Any) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if band:
        handles.append(mpl.patches.Patch(color="0.5", alpha=0.25, lw=0))
        labels.append("95% interval")
    if any_theory:
        handles.append(Line2D([], [], color="0.3", ls="--", lw=1.1))
        labels.append("closed form")
    ax.legend(handles, labels, **kwargs)


def _x_ticks(ax: Axes, xs: np.ndarray) -> None:
    """Integer ticks at the swept values when there are few of them."""
    vals = np.unique(xs[np.isfinite(xs)])
    if 1 < len(vals) <= 12 and np.all(vals == np.round(vals)):
        ax.set_xticks(vals)


def _manifest_scenario(folder: Path | None) -> dict[str, Any] | None:
    """The resolved scenario in a sweep folder's manifest, if it can be read."""
    if folder is None or not (folder / "manifest.json").is_file():
        return None
    try:
        data = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    scen = data.get("scenario") if isinstance(data, Mapping) else None
    return scen if isinstance(scen, dict) else None
