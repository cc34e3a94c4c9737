"""The ``error-vs-m`` figure: a decision error against swarm size, per grid cell."""

from __future__ import annotations

from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from mavsim.plot.summary import (
    _curves,
    _draw_metric,
    _legend,
    _metric,
    _require,
    _x_column,
    _x_ticks,
)
from mavsim.style import AXIS_LABELS, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = ["draw_error_vs_m", "error_vs_m_figure"]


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
