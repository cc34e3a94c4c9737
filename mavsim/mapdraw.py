"""Drawing a flight on its map: terrain, landmarks, the plan, and the routes flown.

Shared by the ``map`` plot kind (:func:`mavsim.plot.map_figure`) and the animations of
:mod:`mavsim.replay`, so neither imports the other.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mavsim.style import PALETTE

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from mavsim.flight import Flight

__all__ = [
    "BAD_COLOUR",
    "LOST_COLOUR",
    "OK_COLOUR",
    "draw_routes",
    "draw_static_map",
    "flight_view_m",
    "group_colour",
]

#: Colours of ends and decisions: right, wrong, lost.
OK_COLOUR, BAD_COLOUR, LOST_COLOUR = "#009E73", "#D55E00", "0.45"


def group_colour(gid: int) -> str:
    # PALETTE[6] (yellow) is too faint on white for a moving dot; skip it
    usable = [c for i, c in enumerate(PALETTE) if i != 6]
    return usable[gid % len(usable)]


def flight_view_m(flight: Flight) -> tuple[tuple[float, float], tuple[float, float]]:
    """A square view (x and y limits, m) around the plan and the routes, with a margin."""
    pos = flight.terrain.positions()
    pts = [np.array([pos[n] for n in flight.mission.waypoints])]
    pts += [k[:, 1:3] for k in flight.keys]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = 0.5 * max(float((hi - lo).max()), 200.0) * 1.25
    cx, cy = (lo + hi) / 2
    return (float(cx - half), float(cx + half)), (float(cy - half), float(cy + half))


def draw_static_map(
    ax: Axes,
    flight: Flight,
    *,
    zoom: bool = False,
    within: tuple[np.ndarray, np.ndarray] | None = None,
    small: bool = False,
) -> None:
    """Terrain streets, landmarks and the flight plan (what does not move).

    Parameters
    ----------
    ax : Axes
    flight : Flight
    zoom : bool
        Limit the view to the plan and the routes flown (with a margin), not the terrain.
    within : tuple of numpy.ndarray, optional
        Lower and upper corners (m): draw only the streets and landmarks that reach into
        this box (a film's camera never looks beyond it; fewer lines draw faster).
    small : bool
        An overview: thin streets, no landmarks, small markers.
    """
    from matplotlib.collections import LineCollection

    pos = flight.terrain.positions()
    g = flight.terrain.graph
    segs = np.array([(pos[u], pos[v]) for u, v in g.edges()], dtype=float).reshape(-1, 2, 2)
    lm = np.array([pos[n] for n in flight.lgraph.landmarks]).reshape(-1, 2)
    n_landmarks = len(lm)
    if within is not None:
        lo, hi = within
        keep = (segs.max(axis=1) >= lo).all(axis=1) & (segs.min(axis=1) <= hi).all(axis=1)
        segs = segs[keep]
        lm = lm[((lm >= lo) & (lm <= hi)).all(axis=1)]
    ax.add_collection(
        LineCollection(list(segs), colors="0.82", linewidths=0.3 if small else 0.5, zorder=1)
    )
    if not small:
        ax.scatter(
            lm[:, 0],
            lm[:, 1],
            s=6 if n_landmarks > 300 else 10,
            c="0.55",
            marker="s",
            lw=0,
            zorder=2,
            label=f"landmarks ({n_landmarks})",
        )
    wp = np.array([pos[n] for n in flight.mission.waypoints])
    long_tour = flight.mission.kind == "tour" and flight.mission.segments > 30
    if long_tour:
        # hundreds of straight lines between tour stops in random order only hide the map
        ax.plot([], [], "o", color="0.15", ms=3, label=f"tour stops ({flight.mission.segments})")
    else:
        ax.plot(
            wp[:, 0],
            wp[:, 1],
            "-",
            color="0.15",
            lw=0.8 if small else 1.4,
            alpha=0.55,
            zorder=3,
            label=(
                f"tour order ({flight.mission.segments} legs)"
                if flight.mission.kind == "tour"
                else f"flight plan (k = {flight.mission.segments})"
            ),
        )
    ms = 0.5 if small else 1.0
    ax.plot(wp[:, 0], wp[:, 1], "o", color="0.15", ms=3 * ms, zorder=3)
    ax.plot(*wp[0], marker="^", color="0.1", ms=8 * ms, ls="none", zorder=6, label="start s")
    ax.plot(*wp[-1], marker="*", color="0.1", ms=11 * ms, ls="none", zorder=6, label="target t")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(False)
    if zoom:
        (x0, x1), (y0, y1) = flight_view_m(flight)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    else:
        xy = np.array(list(pos.values()))
        pad = 0.03 * max(float(np.ptp(xy[:, 0])), float(np.ptp(xy[:, 1])), 1.0)
        ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
        ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)


def draw_routes(ax: Axes, flight: Flight) -> None:
    """The legs flown, one colour per group (a split starts a new colour), and the
    landmarks where a swarm decision was wrong."""
    from matplotlib.collections import LineCollection

    if not flight.simulated:
        return
    routes = sorted(flight.route_segments().items())
    for gid, legs in routes:
        segs = [((a, b), (c, d)) for a, b, c, d in legs]
        ax.add_collection(
            LineCollection(segs, colors=group_colour(gid), linewidths=2.2, alpha=0.85, zorder=4)
        )
    if routes:
        # one legend entry for all groups: the colours only tell groups apart
        from matplotlib.lines import Line2D

        ax.add_line(
            Line2D(
                [],
                [],
                color=group_colour(0),
                lw=2.2,
                label=f"routes flown ({len(routes)} group(s): a colour each)",
            )
        )
    pos = flight.terrain.positions()
    wrong = [pos[d.landmark] for d in flight.decisions if not d.correct]
    if wrong:
        w = np.array(wrong)
        ax.scatter(
            w[:, 0],
            w[:, 1],
            s=60,
            marker="x",
            c=BAD_COLOUR,
            lw=2,
            zorder=7,
            label="wrong swarm decision",
        )
    ends = list(flight.ends.values())
    for kind, marker, colour, label in (
        ("lost", "X", LOST_COLOUR, "MAVs lost"),
        ("success", "o", OK_COLOUR, "arrived at t"),
    ):
        pts = np.array([(x, y) for _, k, x, y in ends if k == kind]).reshape(-1, 2)
        if len(pts):
            ax.scatter(
                pts[:, 0],
                pts[:, 1],
                s=30,
                marker=marker,
                c=colour,
                zorder=8,
                edgecolors="white",
                linewidths=0.5,
                label=label,
            )
