"""Figures 5 and 6 of one map: the two models' sweeps, the original's published points."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.analysis import Z95
from mavsim.paper.maps import M_VALUES, P_VALUES, PAPER_SEGMENTS, PaperMap

if TYPE_CHECKING:
    from pathlib import Path

    import pandas as pd


def _draw_published(ax: Any, name: str, what: str, scale: float = 1.0) -> bool:
    """The published means of map `name` as points (95% error bars), coloured per p.

    Colours follow the simulated curves (one per p, in increasing p). Returns whether
    the map has published cells.
    """
    from mavsim import plot, published

    table = published.published_cells()
    drawn = False
    for i, p in enumerate(P_VALUES):
        cells = [(m, table.get((name, round(p, 6), m))) for m in M_VALUES]
        xs = [m for m, c in cells if c is not None]
        if not xs:
            continue
        stats = [c["accuracy" if what == "error" else "energy"] for _m, c in cells if c]
        ys = np.array([1.0 - st.mean if what == "error" else st.mean for st in stats]) / scale
        err = np.array([Z95 * st.se for st in stats]) / scale
        colour = plot.PALETTE[i % len(plot.PALETTE)]
        ax.errorbar(xs, ys, yerr=err, fmt="D", ms=4.5, mfc="white", color=colour, capsize=2)
        drawn = True
    if drawn:
        from matplotlib.lines import Line2D

        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], marker="D", ls="", mfc="white", color="0.3"))
        labels.append("published (original's runs)")
        ax.legend(handles, labels, loc="best", fontsize="small")
    return drawn


def figure5(java: pd.DataFrame, paper: pd.DataFrame, pmap: PaperMap, path: Path) -> Path:
    """Figure 5 of one map: mavsim-java round error with the published points | paper."""
    from mavsim import plot

    with plot.plot_style():
        fig = plot.new_figure(7.4, 3.0)
        axes = fig.subplots(1, 2)
        plot.draw_error_vs_m(axes[0], java, "round-error")
        _draw_published(axes[0], pmap.name, "error")
        axes[0].set_title(f"mavsim-java model (original), {pmap.name}")
        plot.draw_error_vs_m(axes[1], paper, "segment")
        axes[1].set_title(f"paper model (majority), {pmap.name}, k = {k_of(paper)}")
        fig.suptitle("Figure 5: decision error against swarm size, p = q")
    return plot.save_figure(fig, path)


def figure6(
    java: pd.DataFrame,
    paper: pd.DataFrame,
    reroute: pd.DataFrame,
    pmap: PaperMap,
    path: Path,
) -> Path:
    """Figure 6 of one map: mavsim-java energy with published points | paper abort, reroute."""
    from mavsim import plot

    with plot.plot_style():
        fig = plot.new_figure(10.5, 3.0)
        axes = fig.subplots(1, 3)
        scale, unit = plot.draw_energy_vs_m(axes[0], java, "energy_wm_per_mav", legend=False)
        axes[0].set_ylabel(f"energy per MAV, d·P(s) ({unit})")
        if not _draw_published(axes[0], pmap.name, "energy", scale):
            axes[0].legend(loc="best", fontsize="small")
        axes[0].set_title(f"mavsim-java model, {pmap.name}")
        k = k_of(paper)
        plot.draw_energy_vs_m(axes[1], paper, "energy_j_per_mav")
        axes[1].set_title(f"paper model, abort, k = {k}")
        plot.draw_energy_vs_m(axes[2], reroute, "energy_j_per_mav", legend=False)
        axes[2].set_title(f"paper model, reroute, k = {k}")
        fig.suptitle("Figure 6: energy per MAV against swarm size, p = q")
    return plot.save_figure(fig, path)


def k_of(paper: pd.DataFrame) -> int:
    """The plan length k of the ``paper`` model's sweep `paper`."""
    return int(paper["segments"].iloc[0]) if "segments" in paper.columns else PAPER_SEGMENTS
