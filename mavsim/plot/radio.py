"""The ``radio`` figure: a decision error against radio range or loss, ideal radio dashed."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib as mpl
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from mavsim.plot.summary import _curves, _draw_metric, _metric, _x_column
from mavsim.style import AXIS_LABELS, PALETTE, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["radio_figure"]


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
