"""The ``map`` figure: a scenario's terrain, landmarks, plan and the routes of one replication."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib as mpl
from matplotlib.figure import Figure

from mavsim.style import new_figure, plot_style

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["map_figure"]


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
