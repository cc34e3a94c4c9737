"""The ``success-vs-k`` figure: mission success against plan length k."""

from __future__ import annotations

from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from mavsim.plot.summary import _curves, _draw_metric, _legend, _metric, _x_column, _x_ticks
from mavsim.style import AXIS_LABELS, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["success_vs_k_figure"]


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
