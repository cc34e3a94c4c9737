"""Figures of mavsim: theory, sweep results and maps (docs/model.md 1, 5, 7).

(Over 800 lines on purpose: one function per figure kind, sharing the sweep readers and
the style; the connectivity kind and the maps live in their own modules.)

Every figure function returns a :class:`matplotlib.figure.Figure` built without pyplot
(no global figure registry, no GUI backend) inside :func:`plot_style`, the one style of
every mavsim figure; :func:`save_figure` writes it as PNG, PDF or SVG (by the file's
extension) atomically. :func:`plot_results` is what ``mavsim plot`` calls.

Kinds (:data:`KINDS`):

``error-vs-m``
    a decision error (recognition, advice, segment, or the original's round error)
    against swarm size, one curve per other grid cell (usually p), with 95% bands and the
    closed form dashed beside each curve;
``energy-vs-m``
    energy per MAV, for the whole swarm, and per successful mission against m;
``success-vs-k``
    mission success against plan length k, simulated and theory;
``gain``
    the fractional gain (1 - p_m)/(1 - p) against p, odd and even m in two panels (the
    paper's Figure 3), optimum marked; needs no results;
``map``
    a scenario's terrain, landmarks, flight plan and, optionally, the routes flown in one
    replication, each group (split) in its own colour;
``radio``
    a decision error against ``radio.range_m`` or ``radio.loss``.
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
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from mavsim._atomic import atomic_path
from mavsim.errors import InputError
from mavsim.style import AXIS_LABELS, PALETTE, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

    from mavsim.scenario import Scenario

__all__ = [
    "ENERGY_QUANTITIES",
    "FORMATS",
    "KINDS",
    "METRICS",
    "PALETTE",
    "draw_energy_vs_m",
    "draw_error_vs_m",
    "energy_vs_m_figure",
    "error_vs_m_figure",
    "gain_figure",
    "load_summary",
    "map_figure",
    "new_figure",
    "plot_results",
    "plot_style",
    "radio_figure",
    "save_figure",
    "success_vs_k_figure",
]

#: Plot kinds of ``mavsim plot``.
KINDS: tuple[str, ...] = (
    "error-vs-m",
    "energy-vs-m",
    "success-vs-k",
    "gain",
    "map",
    "radio",
    "connectivity",
)

#: Output formats, by file extension.
FORMATS: tuple[str, ...] = (".png", ".pdf", ".svg")

#: ``--metric`` name -> (summary column, axis label, transform). ``round-error`` is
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


# ----------------------------------------------------------------------------- style
def save_figure(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` (PNG, PDF or SVG by extension), atomically.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : path-like
        Output file; its folder is created if needed.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        The extension is not one of :data:`FORMATS`.
    """
    out = Path(path)
    ext = out.suffix.lower()
    if ext not in FORMATS:
        raise InputError(
            f"{out}: cannot tell the image format from {ext or 'no extension'!r}; "
            f"use one of {', '.join(FORMATS)}"
        )
    with atomic_path(out, suffix=ext) as tmp, plot_style():
        fig.savefig(tmp, format=ext[1:])
    return out


# ------------------------------------------------------------------------------ gain
def gain_figure(
    m_values: Sequence[int] = (2, 3, 4, 5, 6, 7),
    tie: str = "optimistic",
    p_max: float = 0.5,
) -> Figure:
    """Fractional gain ``(1 - p_m)/(1 - p)`` against ``p`` (the paper's Figure 3).

    Odd and even swarm sizes go to two panels; each curve's maximum (found by root
    finding, :func:`mavsim.theory.optimal_error`) is marked and annotated.

    Parameters
    ----------
    m_values : sequence of int
        Swarm sizes (>= 2; m = 1 has gain 1 everywhere).
    tie : str
        Tie policy of :func:`mavsim.theory.majority_error`.
    p_max : float
        Right end of the p axis, in (0, 1].

    Returns
    -------
    Figure
    """
    from mavsim import theory

    ms = sorted({int(m) for m in m_values})
    if not ms or ms[0] < 2:
        raise InputError(f"gain: swarm sizes must be >= 2, got {list(m_values)}")
    if not 0.0 < p_max <= 1.0:
        raise InputError(f"gain: p_max must be in (0, 1], got {p_max}")
    p = np.linspace(0.0, p_max, 401)
    odd = [m for m in ms if m % 2 == 1]
    even = [m for m in ms if m % 2 == 0]
    panels = [(name, group) for name, group in (("odd m", odd), ("even m", even)) if group]
    with plot_style():
        fig = new_figure(3.4 * len(panels), 2.8)
        axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
        for ax, (name, group) in zip(axes, panels, strict=True):
            for i, m in enumerate(group):
                colour = PALETTE[i % len(PALETTE)]
                ax.plot(p, theory.fractional_gain(m, p, tie=tie), color=colour, label=f"m = {m}")
                opt = theory.optimal_error(m, tie=tie)
                if 0.0 < opt.p_opt <= p_max and opt.gain_opt > 1.0:
                    ax.plot(
                        opt.p_opt,
                        opt.gain_opt,
                        "o",
                        color=colour,
                        ms=4.5,
                        mec="white",
                        mew=0.6,
                        zorder=3,
                    )
                    ax.annotate(
                        f"{opt.gain_opt:.4f}",
                        (opt.p_opt, opt.gain_opt),
                        textcoords="offset points",
                        xytext=(0, 4),
                        ha="center",
                        fontsize=6.5,
                        color=colour,
                        annotation_clip=False,
                        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 0.3},
                    )
            ax.axhline(1.0, color="0.4", lw=0.8, ls=":")
            ax.set_xlim(0.0, p_max)
            ax.set_xlabel("error probability of one MAV, $p$")
            ax.set_title(f"{name} (ties: {tie})")
            ax.legend(loc="upper left")
        axes[0].set_ylabel("fractional gain $(1-p_m)/(1-p)$")
    return fig


# ----------------------------------------------------------------------- sweep input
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


# ------------------------------------------------------------------------ error-vs-m
def draw_error_vs_m(
    ax: Axes, df: pd.DataFrame, metric: str = "segment", *, log_y: bool = False
) -> None:
    """Draw a decision error against swarm size on ``ax`` (see :func:`error_vs_m_figure`)."""
    kind = "error-vs-m"
    _require(df, ["swarm_size"], kind)
    x = _x_column(df, ["swarm_size", "swarm.size"], kind, "the swarm size (swarm.size)")
    column, label, flip = _metric(df, metric, kind)
    any_theory = _draw_metric(ax, _curves(df, x), x, column, flip)
    ax.set_xlabel(AXIS_LABELS["swarm_size"])
    ax.set_ylabel(label)
    _x_ticks(ax, df[x].to_numpy(dtype=float))
    if log_y:
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0.0)
    _legend(ax, any_theory, loc="best")


def error_vs_m_figure(
    df: pd.DataFrame, metric: str = "segment", *, log_y: bool = False, title: str | None = None
) -> Figure:
    """A decision error against swarm size, one curve per other grid cell.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``swarm.size``.
    metric : str
        A key of :data:`METRICS`.
    log_y : bool
        Logarithmic error axis (errors fall geometrically with m).
    title : str, optional
        Axes title.

    Returns
    -------
    Figure
    """
    with plot_style():
        fig = new_figure(4.4, 3.1)
        ax = fig.add_subplot()
        draw_error_vs_m(ax, df, metric, log_y=log_y)
        if title:
            ax.set_title(title)
    return fig


# ----------------------------------------------------------------------- energy-vs-m
def _energy_unit(values: np.ndarray, base: str = "J") -> tuple[float, str]:
    top = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0
    if top >= 1e6:
        return 1e6, f"M{base}"
    if top >= 1e4:
        return 1e3, f"k{base}"
    return 1.0, base


#: Energy quantities of :func:`draw_energy_vs_m`: name -> axis label.
ENERGY_QUANTITIES: dict[str, str] = {
    "energy_j_per_mav": "energy per MAV",
    "energy_j_swarm": "energy of the swarm",
    "per_success": "energy per successful mission",
    "energy_wm_per_mav": "d·P(s) per MAV, not joules",
}
#: The unit of each energy quantity (the mavsim-java model's is the original's W·m).
_ENERGY_BASE_UNITS: dict[str, str] = {"energy_wm_per_mav": "W·m"}


def draw_energy_vs_m(
    ax: Axes, df: pd.DataFrame, quantity: str = "energy_j_per_mav", *, legend: bool = True
) -> tuple[float, str]:
    """Draw one energy quantity of :data:`ENERGY_QUANTITIES` against swarm size on ``ax``.

    ``per_success`` is the swarm's mean energy divided by the mission success rate: what
    a planner pays, on average, for one mission that arrives (failed attempts repeated).
    Its band combines the two intervals conservatively (``E_lo / S_hi`` to ``E_hi / S_lo``).
    Returns the scale and unit of the y axis, e.g. ``(1e3, "kJ")``.
    """
    kind = "energy-vs-m"
    if quantity not in ENERGY_QUANTITIES:
        raise InputError(
            f"{kind}: unknown quantity {quantity!r}; allowed: {', '.join(ENERGY_QUANTITIES)}"
        )
    _require(df, ["swarm_size", quantity if quantity != "per_success" else "energy_j_swarm"], kind)
    if quantity == "per_success":
        _require(df, ["mission_success"], kind)
    x = _x_column(df, ["swarm_size", "swarm.size"], kind, "the swarm size (swarm.size)")
    curves = _curves(df, x)
    series = []
    for curve in curves:
        r = curve.rows
        if quantity == "per_success":
            e, elo, ehi, _ = _series(r, "energy_j_swarm", False)
            s, slo, shi, _ = _series(r, "mission_success", False)
            with np.errstate(divide="ignore", invalid="ignore"):
                v = np.where(s > 0, e / s, np.nan)
                lo = np.where(shi > 0, elo / shi, np.nan)
                hi = np.where(slo > 0, ehi / slo, np.nan)
            th = np.full(len(v), np.nan)  # a ratio of two estimates: no closed form kept
        else:
            v, lo, hi, th = _series(r, quantity, False)
        series.append((r[x].to_numpy(dtype=float), v, lo, hi, th))
    base = _ENERGY_BASE_UNITS.get(quantity, "J")
    scale, unit = _energy_unit(np.concatenate([s[1] for s in series]), base)
    for i, (curve, (xs, v, lo, hi, th)) in enumerate(zip(curves, series, strict=True)):
        colour = PALETTE[i % len(PALETTE)]
        ax.fill_between(xs, lo / scale, hi / scale, color=colour, alpha=0.18, lw=0)
        ax.plot(xs, v / scale, "o-", color=colour, label=curve.label)
        if np.isfinite(th).any():  # the closed form, dashed as for the errors
            ax.plot(xs, th / scale, "--", color=colour, lw=1.0)
    ax.set_xlabel(AXIS_LABELS["swarm_size"])
    ax.set_ylabel(f"{ENERGY_QUANTITIES[quantity]} ({unit})")
    ax.set_ylim(bottom=0.0)
    _x_ticks(ax, df[x].to_numpy(dtype=float))
    if legend:
        _legend(ax, False, loc="best")
    return scale, unit


def _only_wm(df: pd.DataFrame) -> bool:
    """The summary has energy in W·m only (a ``mavsim-java`` sweep)."""
    return (
        "energy_wm_per_mav" in df.columns
        and bool(df["energy_wm_per_mav"].notna().any())
        and ("energy_j_per_mav" not in df.columns or bool(df["energy_j_per_mav"].isna().all()))
    )


#: Why energy per MAV moves with m and p under each ``decision.on_error`` (docs/metrics.md).
ON_ERROR_NOTES: dict[str, str] = {
    "abort": "lost groups stop flying: energy per MAV rises with m, falls with p",
    "backtrack": "wrong turns are flown back: errors add energy",
    "reroute": "wrong turns add detours: errors add energy",
}


def energy_vs_m_figure(
    df: pd.DataFrame,
    *,
    per_success: bool = True,
    title: str | None = None,
    on_error: str | None = None,
) -> Figure:
    """Energy per MAV, for the swarm, and per successful mission against swarm size.

    The closed form (``M_theory``, where it holds) is dashed. The figure states the
    ``decision.on_error`` policy that produced it (a column of `df` when swept, else
    `on_error`), since under ``abort`` the energy per MAV falls with the error rate.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``swarm.size``.
    per_success : bool
        Add the third panel (energy per successful mission), when any mission succeeded.
    title : str, optional
        Figure title.
    on_error : str, optional
        The sweep's ``decision.on_error`` (from its manifest) when not a grid column.

    Returns
    -------
    Figure
    """
    quantities = ["energy_j_per_mav", "energy_j_swarm"]
    if _only_wm(df):  # the mavsim-java model: the original's W·m, no joules
        quantities = ["energy_wm_per_mav"]
    elif (
        per_success
        and "mission_success" in df.columns
        and bool((df["mission_success"].fillna(0) > 0).any())
    ):
        quantities.append("per_success")
    with plot_style():
        fig = new_figure(2.6 * len(quantities) + 0.4, 2.8)
        axes = fig.subplots(1, len(quantities), squeeze=False)[0]
        for i, (ax, quantity) in enumerate(zip(axes, quantities, strict=True)):
            draw_energy_vs_m(ax, df, quantity, legend=i == 0)
        note = _on_error_note(df, on_error)
        if title or note:
            fig.suptitle("\n".join(t for t in (title, note) if t), fontsize="medium")
    return fig


def _on_error_note(df: pd.DataFrame, on_error: str | None) -> str | None:
    """``decision.on_error: abort (why ...)``, or None when unknown."""
    if "decision.on_error" in df.columns:
        return "decision.on_error swept: " + ", ".join(
            str(v) for v in dict.fromkeys(df["decision.on_error"].tolist())
        )
    if on_error is None:
        return None
    why = ON_ERROR_NOTES.get(on_error)
    return f"decision.on_error: {on_error}" + (f" ({why})" if why else "")


# ---------------------------------------------------------------------- success-vs-k
def success_vs_k_figure(df: pd.DataFrame, *, title: str | None = None) -> Figure:
    """Mission success against plan length k, simulated (bands) and theory (dashed).

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``mission.segments``.
    title : str, optional
        Axes title.

    Returns
    -------
    Figure
    """
    kind = "success-vs-k"
    x = _x_column(df, ["mission.segments"], kind, "the plan length (mission.segments)")
    column, label, flip = _metric(df, "success", kind)
    curves = _curves(df, x)
    with plot_style():
        fig = new_figure(4.4, 3.1)
        ax = fig.add_subplot()
        any_theory = _draw_metric(ax, curves, x, column, flip)
        ax.set_xlabel(AXIS_LABELS["mission.segments"])
        ax.set_ylabel(label)
        ax.set_ylim(0.0, 1.02)
        _x_ticks(ax, df[x].to_numpy(dtype=float))
        if title:
            ax.set_title(title)
        _legend(ax, any_theory, loc="best")
    return fig


# ----------------------------------------------------------------------------- radio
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


def radio_figure(
    df: pd.DataFrame,
    metric: str = "segment",
    x_key: str | None = None,
    *,
    tie: str = "optimistic",
    segments: int | None = None,
    title: str | None = None,
) -> Figure:
    """A decision error (or mission success) against radio range or loss, per grid cell.

    The closed form of an ideal radio (majority of all m MAVs) is drawn dashed as the
    reference that a lossy or short-range radio loses amplification against, and a single
    MAV's error (p, or the segment error of one MAV) dotted.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``radio.range_m`` or ``radio.loss``.
    metric : str
        A key of :data:`METRICS` (not the round metrics).
    x_key : str, optional
        The radio key for the x axis; default the first of range, loss that varies.
    tie : str
        Tie policy of the ideal-radio reference (from the sweep's manifest if known).
    segments : int, optional
        Plan length k; with it the ``success`` metric gets its references too
        (``((1-p_m)(1-q_m))^k`` and one MAV's ``((1-p)(1-q))^k``).
    title : str, optional
        Axes title.

    Returns
    -------
    Figure
    """
    from mavsim import theory

    kind = "radio"
    candidates = [x_key] if x_key else ["radio.range_m", "radio.loss", "radio.latency_s"]
    x = _x_column(df, candidates, kind, "a radio key (radio.range_m or radio.loss)")
    column, label, flip = _metric(df, metric, kind)
    curves = _curves(df, x)
    with plot_style():
        fig = new_figure(4.4, 3.1)
        ax = fig.add_subplot()
        _draw_metric(ax, curves, x, column, flip, theory=False)
        reference = False
        singles: set[float] = set()
        wanted = ("recognition", "advice", "segment") + (("success",) if segments else ())
        if metric in wanted and tie in theory.TIE_POLICIES:
            for i, curve in enumerate(curves):
                r = curve.rows.iloc[0]
                m = int(r["swarm_size"])
                p, q = float(r["recognition_error"]), float(r["advice_error"])
                if metric == "recognition":
                    ideal, single = theory.majority_error(m, p, tie=tie), p
                elif metric == "advice":
                    ideal, single = theory.majority_error(m, q, tie=tie), q
                elif metric == "success":
                    ideal = theory.plan_success(int(segments or 0), m, p, q, tie=tie)
                    single = float(theory.plan_success(int(segments or 0), 1, p, q))
                else:
                    ideal = 1.0 - theory.majority_success(m, p, tie) * theory.majority_success(
                        m, q, tie
                    )
                    single = 1.0 - (1.0 - p) * (1.0 - q)
                colour = PALETTE[i % len(PALETTE)]
                ax.axhline(float(ideal), color=colour, ls="--", lw=1.0, alpha=0.9)
                singles.add(round(float(single), 12))
                reference = True
        for single in sorted(singles):  # the same for every m: one grey line per (p, q)
            ax.axhline(single, color="0.35", ls=":", lw=1.0)
        if metric == "success":
            ax.set_ylim(0.0, 1.02)
        elif singles:  # room above the single-MAV line for the legend
            ax.set_ylim(top=1.45 * max(max(singles), ax.get_ylim()[1] / 1.45))
        xs_all = df[x].to_numpy(dtype=float)
        if x == "radio.range_m" and xs_all.min() > 0 and xs_all.max() / xs_all.min() >= 20:
            ax.set_xscale("log")
        ax.set_xlabel(AXIS_LABELS.get(x, x))
        ax.set_ylabel(label)
        ax.set_ylim(bottom=0.0)
        if title:
            ax.set_title(title)
        handles, labels = ax.get_legend_handles_labels()
        handles.append(mpl.patches.Patch(color="0.5", alpha=0.25, lw=0))
        labels.append("95% interval")
        if reference:
            handles += [
                Line2D([], [], color="0.3", ls="--", lw=1.0),
                Line2D([], [], color="0.3", ls=":", lw=1.0),
            ]
            labels += ["ideal radio (closed form)", "one MAV alone"]
        ax.legend(handles, labels, loc="best")
    return fig


# ------------------------------------------------------------------------------- map
def map_figure(
    scenario: Scenario,
    *,
    replication: int | None = 0,
    routes: bool = True,
    title: str | None = None,
) -> Figure:
    """The terrain, its landmarks, the flight plan and the routes of one replication.

    Parameters
    ----------
    scenario : Scenario
        The scenario; its terrain is loaded and its mission drawn as the simulator draws
        it for ``replication``.
    replication : int or None
        Replication whose plan (and routes) to draw.
    routes : bool
        Simulate that replication with a trace and draw the route of every group, each
        (split) group in its own colour, wrong decisions marked with a cross.
    title : str, optional
        Axes title (default: the scenario's name and the replication).

    Returns
    -------
    Figure
    """
    from mavsim.flight import reconstruct
    from mavsim.mapdraw import draw_routes, draw_static_map, flight_view_m

    rep = 0 if replication is None else int(replication)
    flight = reconstruct(scenario, rep, simulate=routes)
    w_m, h_m = flight.extent_m
    aspect = h_m / w_m if w_m > 0 else 1.0
    # a close-up only helps when the flight covers a small part of the terrain
    (x0, x1), _ = flight_view_m(flight)
    close_up = routes and (x1 - x0) < 0.6 * max(w_m, h_m)
    with plot_style():
        if close_up:
            # the whole terrain beside a close-up of the flight, which is often a small
            # part of a street map
            fig = new_figure(7.4, min(max(3.6 * aspect, 2.8), 6.5) + 0.5)
            full, near = fig.subplots(1, 2)
            for ax, zoom in ((full, False), (near, True)):
                draw_static_map(ax, flight, zoom=zoom)
                draw_routes(ax, flight)
            x0, x1 = near.get_xlim()
            y0, y1 = near.get_ylim()
            full.add_patch(
                mpl.patches.Rectangle(
                    (x0, y0), x1 - x0, y1 - y0, fill=False, ec="0.2", lw=0.8, ls="--", zorder=9
                )
            )
            full.set_title("terrain", fontsize=8.5)
            near.set_title("the flight (dashed box)", fontsize=8.5)
            fig.suptitle(title or f"{scenario.name}: replication {rep}, seed {scenario.run.seed}")
            handles, labels = near.get_legend_handles_labels()
            fig.legend(handles, labels, loc="outside lower center", ncols=4)
        else:
            width = 5.0
            fig = new_figure(width, min(max(width * aspect, 2.5), 7.5) + 0.4)
            ax = fig.add_subplot()
            draw_static_map(ax, flight)
            if routes:
                draw_routes(ax, flight)
            ax.set_title(title or f"{scenario.name}: replication {rep}, seed {scenario.run.seed}")
            ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.0)
    return fig


# --------------------------------------------------------------------------- dispatch
def plot_results(
    results: str | os.PathLike[str] | None,
    kind: str,
    out: str | os.PathLike[str],
    *,
    metric: str | None = None,
    log_y: bool = False,
    m_values: Sequence[int] | None = None,
    tie: str | None = None,
    x_key: str | None = None,
    overrides: Sequence[str] = (),
    terrain: str | None = None,
    replication: int = 0,
    seed: int | None = None,
    routes: bool = True,
    title: str | None = None,
) -> Path:
    """Draw one figure of ``kind`` and write it to ``out`` (what ``mavsim plot`` does).

    Parameters
    ----------
    results : path-like or None
        A sweep folder or summary file; for ``map`` a scenario YAML; unused by ``gain``.
    kind : str
        One of :data:`KINDS`.
    out : path-like
        Output image (.png, .pdf or .svg).
    metric, log_y, m_values, tie, x_key, overrides, terrain, replication, seed, routes, title
        Options of the individual kinds (see their functions).

    Returns
    -------
    Path
        The written image.
    """
    if kind not in KINDS:
        raise InputError(f"unknown plot kind {kind!r}; allowed: {', '.join(KINDS)}")
    if Path(out).suffix.lower() not in FORMATS:
        raise InputError(f"{out}: use one of the extensions {', '.join(FORMATS)}")
    if kind == "gain":
        fig = gain_figure(m_values or (2, 3, 4, 5, 6, 7), tie=tie or "optimistic")
    elif kind == "map":
        if results is None:
            raise InputError("map: give a scenario file")
        from mavsim.scenario import load_scenario

        if not Path(results).is_file():
            raise InputError(f"map: {results}: no such scenario file")
        extra = list(overrides) + ([f"run.seed={seed}"] if seed is not None else [])
        scen = load_scenario(results, extra, terrain=terrain)
        fig = map_figure(scen, replication=replication, routes=routes, title=title)
    else:
        if results is None:
            raise InputError(f"{kind}: give a sweep results folder")
        df = load_summary(results)
        if kind == "error-vs-m":
            fig = error_vs_m_figure(df, metric or "segment", log_y=log_y, title=title)
        elif kind == "energy-vs-m":
            folder = Path(results) if Path(results).is_dir() else None
            policy = (_manifest_scenario(folder) or {}).get("decision", {}).get("on_error")
            fig = energy_vs_m_figure(df, title=title, on_error=policy)
        elif kind == "success-vs-k":
            fig = success_vs_k_figure(df, title=title)
        elif kind == "connectivity":
            from mavsim.plot_connectivity import connectivity_figure

            folder = Path(results) if Path(results).is_dir() else None
            resolved = _manifest_scenario(folder) or {}
            k = resolved.get("mission", {}).get("segments")
            fig = connectivity_figure(
                df,
                segments=int(k) if isinstance(k, int) else None,
                tie=tie or resolved.get("decision", {}).get("tie_break", "optimistic"),
                title=title,
            )
        else:
            folder = Path(results) if Path(results).is_dir() else None
            resolved = _manifest_scenario(folder) or {}
            tie_used = tie or resolved.get("decision", {}).get("tie_break", "optimistic")
            k = resolved.get("mission", {}).get("segments")
            fig = radio_figure(
                df,
                metric or "segment",
                x_key,
                tie=tie_used,
                segments=int(k) if isinstance(k, int) else None,
                title=title,
            )
    return save_figure(fig, out)
