"""Replays: one replication (``paper`` or ``mavsim-java`` model), reconstructed and animated.

:func:`reconstruct` runs one replication on the discrete-event engine
(:class:`mavsim.models.paper.des.Replication`) with an observer
(:class:`mavsim.sim.observe.Observer`) that logs every decision, leg flown, hover window,
split and every MAV lost or arrived, without changing a single draw or event of the
model: the record it returns is the one ``mavsim run`` gives for that replication. From
that log a :class:`Flight` answers where every MAV is at any time, which group (lineage:
a new group id at every split) it flies with, and how much energy the swarm has spent so
far. The decision records (``trace``) give the votes.

:func:`animate` draws the static map (terrain, landmarks, the plan) and, per frame, the
moving artists (MAVs coloured by group, group sizes, decision markers, clock, energy
counter, the latest votes), then writes a GIF through Pillow (an adaptive palette shared
by all frames keeps it small) or an MP4 through ffmpeg; ``.html`` goes to the interactive
browser viewer (:mod:`mavsim.viewer`). Its default camera follows the swarm
(:mod:`mavsim.camera`), with an overview of the whole plan in a corner, and draws each
frame whole; ``camera="fixed"`` keeps one view, rasterises the map once and redraws
only the moving artists.
:func:`draw_static_map` and :func:`draw_routes` also serve the ``map`` plot kind.
"""

from __future__ import annotations

import json
import math
import os
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim._atomic import atomic_path
from mavsim.errors import InputError
from mavsim.flight import Flight, reconstruct
from mavsim.mapdraw import BAD_COLOUR as _BAD
from mavsim.mapdraw import LOST_COLOUR as _LOST
from mavsim.mapdraw import OK_COLOUR as _OK
from mavsim.mapdraw import draw_routes, draw_static_map, flight_view_m, group_colour
from mavsim.style import PALETTE, new_figure, plot_style

if TYPE_CHECKING:
    from mavsim.records import DecisionRecord
    from mavsim.scenario import Scenario

__all__ = [
    "ANIMATION_FORMATS",
    "Flight",
    "animate",
    "draw_routes",
    "draw_static_map",
    "flight_view_m",
    "reconstruct",
    "replay",
]

#: Output formats of :func:`animate`, by extension.
ANIMATION_FORMATS: tuple[str, ...] = (".gif", ".mp4", ".html")


#: Characters per line of the side panel of a frame (monospace), so nothing is clipped.
_PANEL_CHARS = 34


def _fit(text: str, width: int = _PANEL_CHARS) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


def _vote_text(d: DecisionRecord, time_fmt: str, names: dict[str, str] | None = None) -> str:
    """Two panel lines for decision `d`, landmarks by their readable names."""
    names = names or {}
    votes = json.loads(d.votes) if d.votes else {}
    ranked = sorted(votes.items(), key=lambda kv: -kv[1])
    tally = " ".join(f"{v}×{names.get(k, k)}" for k, v in ranked[:2]) + (
        " …" if len(ranked) > 2 else ""
    )
    mark = "ok" if d.correct else "WRONG"
    kind = "adv" if d.kind == "advice" else "rec" if d.kind == "recognition" else d.kind
    where = names.get(d.landmark, d.landmark)
    return (
        _fit(f"{d.time_s:{time_fmt}} s g{d.group} {kind} @{where}")
        + "\n"
        + _fit(f" {mark}: {tally} -> {names.get(d.chosen, d.chosen)}")
    )


def frame_counters(flight: Flight, time_s: float) -> dict[str, int]:
    """What a replay frame counts at `time_s`, from the replication's records.

    MAVs flying, arrived, lost (aborted, gave up or failed) and stopped at a wrong
    landmark; the swarm decisions taken and the wrong ones (the decision records); the
    splits (as the record counts them: a split into c parts counts c - 1, whenever its
    parts' votes close); the groups flying. At the end of the flight these equal the
    record's ``group_decisions``, ``splits`` and ``mavs_lost``.
    """
    m = flight.swarm_size
    kinds = [flight.end_kind(j, time_s) for j in range(m)]
    gids = flight.groups(time_s)
    past = [d for d in flight.decisions if d.time_s <= time_s]
    return {
        "flying": kinds.count("active"),
        "arrived": kinds.count("success"),
        "lost": kinds.count("lost") + kinds.count("failed"),
        "wrong_landmark": kinds.count("wrong"),
        "decisions": len(past),
        "wrong": sum(not d.correct for d in past),
        "splits": int((flight.split_times_s <= time_s).sum()),
        "groups": len({int(gids[j]) for j in range(m) if kinds[j] == "active"}),
    }


def _spread(
    xy: np.ndarray, order: Sequence[Any], sep_m: float, *, exact_when_apart: bool = False
) -> np.ndarray:
    """Drawn positions that keep MAVs apart on screen.

    MAVs within a few marker widths of each other (a group in formation, MAVs lost where
    it voted) are laid out on hexagonal rings `sep_m` apart around their centre, in the
    order of `order` (flying groups first), unless they already stand apart: spread wide,
    or (`exact_when_apart`, the follow camera's close views) every two `sep_m` apart.
    """
    out = xy.copy()
    clusters: list[tuple[np.ndarray, list[int]]] = []  # greedy: join the first near seed
    for j, p in enumerate(xy):
        for seed, members in clusters:
            if math.hypot(*(p - seed)) < 3 * sep_m:
                members.append(j)
                break
        else:
            clusters.append((p, [j]))
    for _, members in clusters:
        if len(members) < 2:
            continue
        members.sort(key=lambda j: (order[j], j))
        centre = xy[members].mean(axis=0)
        spread = float(np.max(np.hypot(*(xy[members] - centre).T)))
        if spread >= sep_m * len(members) / 2:
            continue  # far enough apart on screen already
        if exact_when_apart:
            d = xy[members][:, None, :] - xy[members][None, :, :]
            gaps = np.hypot(d[..., 0], d[..., 1])[np.triu_indices(len(members), 1)]
            if gaps.min() >= sep_m:
                continue  # a formation seen close enough to tell its MAVs apart
        ring, slot = 0, 0
        for j in members:
            n = max(1, 6 * ring)
            a = 2 * math.pi * slot / n
            out[j] = centre + ring * sep_m * np.array([math.cos(a), math.sin(a)])
            slot += 1
            if slot >= n:
                ring, slot = ring + 1, 0
    return out


#: Camera modes of :func:`animate`: a view that follows the swarm, or one fixed view.
CAMERAS: tuple[str, ...] = ("follow", "fixed")

#: Area of a flying MAV's marker (pt²).
_DOT_PT2 = 22.0


def animate(
    flight: Flight,
    out: str | os.PathLike[str],
    *,
    fps: float = 10.0,
    max_frames: int = 150,
    dpi: int = 100,
    camera: str = "follow",
) -> Path:
    """Write an animation of `flight` to `out` (.gif, .mp4 or .html).

    Parameters
    ----------
    flight : Flight
        A simulated replication (:func:`reconstruct`).
    out : path-like
        Output file; the extension picks the format (:data:`ANIMATION_FORMATS`).
    fps : float
        Frames per second of the output.
    max_frames : int
        Number of frames: the flight is shown as a time-lapse spread evenly over them
        (the last frame is held for a second).
    dpi : int
        Resolution (the figure is 7.2 x 4.8 inches).
    camera : {"follow", "fixed"}
        ``follow``: the view follows the swarm (:mod:`mavsim.camera`), with an overview
        of the whole plan in a corner; ``fixed``: one view of the plan and the routes.

    Returns
    -------
    Path
        The written file.
    """
    from matplotlib import animation

    path = Path(out)
    ext = path.suffix.lower()
    if ext not in ANIMATION_FORMATS:
        raise InputError(
            f"{path}: unknown animation format {ext or '(none)'!r}; use one of "
            f"{', '.join(ANIMATION_FORMATS)}"
        )
    if camera not in CAMERAS:
        raise InputError(f"camera: {camera!r} is not a camera; use one of {', '.join(CAMERAS)}")
    if ext == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise InputError(
            f"{path}: writing MP4 needs ffmpeg on the PATH; it is not "
            "installed here. Write a .gif (Pillow) or .html instead"
        )
    if not flight.simulated:
        raise InputError("animate: the flight was not simulated")
    if ext == ".html":  # the interactive viewer, not a film: fps and frames do not apply
        from mavsim.viewer import write_html

        return write_html(flight, path)
    if not fps > 0:
        raise InputError(f"fps: must be > 0, got {fps}")
    if max_frames < 2:
        raise InputError(f"max_frames: must be >= 2, got {max_frames}")
    n = int(max_frames)
    with plot_style():
        film = _Film(flight, n, camera)
        with atomic_path(path, suffix=ext) as tmp:
            if ext == ".gif":
                whole = [film.ax] if film.follow else []
                frames = _render_frames(film.fig, film.update, n, dpi, whole=whole)
                _write_gif(frames, fps, tmp)
            else:
                writer = animation.FFMpegWriter(fps=max(1, round(fps)))
                with writer.saving(film.fig, str(tmp), dpi):
                    for i in range(n):
                        film.update(i)
                        writer.grab_frame()
    return path


class _Film:
    """The figure of a film and what changes from frame to frame.

    The static map (streets, landmarks, plan) and the panel's fixed lines are drawn
    once; :meth:`update` moves the MAVs, the markers of decisions and ends, the counters
    and, with the follow camera, the view, its rectangle in the overview and the scale.
    """

    def __init__(self, flight: Flight, n: int, camera: str) -> None:
        from mavsim.viewer.export import flight_events, landmark_names

        self.flight = flight
        self.follow = camera == "follow"
        total = max(flight.duration_s, 1e-9)
        self.total = total
        self.times = np.linspace(0.0, total, n)
        step = total / (n - 1)
        # enough decimals that consecutive clocks differ (identical GIF frames get merged)
        decimals = max(0, min(6, math.ceil(-math.log10(step)) + 1)) if step < 1 else 0
        self.tfmt = f".{decimals}f"
        self.energy = np.asarray(flight.energy_j(self.times))
        self.m = flight.swarm_size
        self.fade_s = max(3.0 * step, 1e-9)
        self.trail_s = 6.0 * step
        self.names = landmark_names(flight)
        self.losses = [
            e
            for e in flight_events(flight, self.names)
            if e["kind"] in ("lost", "failed", "wrong_landmark")
        ]
        fig = new_figure(7.2, 4.8)
        fig.set_layout_engine("none")
        self.fig = fig
        scn = flight.scenario
        title = f"{scn.name}: replication {flight.replication} (seed {scn.run.seed})"
        if self.follow:
            self.ax = fig.add_axes((0.01, 0.1, 0.62, 0.83))
            self._draw_follow_map(title)
        else:
            self.ax = ax = fig.add_axes((0.1, 0.09, 0.53, 0.84))
            draw_static_map(ax, flight, zoom=True)
            ax.set_title(title, fontsize=10)
            ax.tick_params(labelsize=8)
            ax.xaxis.label.set_fontsize(8)
            ax.yaxis.label.set_fontsize(8)
            ax.legend(loc="lower left", fontsize=7.5, framealpha=0.8, frameon=True)
            self.views = np.tile([*ax.get_xlim(), *ax.get_ylim()], (n, 1))
        self._add_moving_artists()
        self._add_panel()

    # ------------------------------------------------------------------ the map
    def _draw_follow_map(self, title: str) -> None:
        """The map for the follow camera: the views planned, the overview, the scale."""
        from matplotlib.lines import Line2D
        from matplotlib.patches import Rectangle

        from mavsim.camera import CameraSpec, camera_views, follow_points

        flight, ax, fig = self.flight, self.ax, self.fig
        box = ax.get_window_extent()
        self.ax_width_px = float(box.width)
        inset_w = 0.25  # of the map's width; square on screen
        inset_h = inset_w * box.width / box.height
        spacing_m = max(float(flight.scenario.swarm.formation_spacing_m), 1e-3)
        # closest zoom: MAVs of a formation a marker and a half apart, no spreading needed
        dot_px = math.sqrt(_DOT_PT2) * fig.dpi / 72.0
        min_width_m = spacing_m * box.width / (1.5 * dot_px)
        spec = CameraSpec(
            aspect=float(box.width / box.height),
            min_height_m=max(min_width_m * box.height / box.width, 60.0),
            top_free_frac=inset_h + 0.02,
        )
        recent_s = 4.0 * self.total / max(len(self.times) - 1, 1)
        points = [follow_points(flight, float(t), recent_s) for t in self.times]
        self.views = camera_views(points, spec)
        lo = self.views[:, [0, 2]].min(axis=0)
        hi = self.views[:, [1, 3]].max(axis=0)
        draw_static_map(ax, flight, zoom=True, within=(lo, hi))
        ax.set_aspect("auto")  # the views have the axes' aspect already: keep them exact
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_title(title, fontsize=10)
        handles, labels = ax.get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="lower left",
            bbox_to_anchor=(0.005, 0.0),
            ncol=min(len(handles), 4),
            fontsize=7.5,
            frameon=False,
            handlelength=1.5,
            columnspacing=1.0,
        )
        # the overview: the whole plan and routes, the current view as a rectangle
        ov = ax.inset_axes((1 - inset_w - 0.005, 1 - inset_h - 0.005, inset_w, inset_h))
        ov.set_label("overview")
        draw_static_map(ov, flight, zoom=True, small=True)
        # a square holding the plan, the routes and every view of the film
        (px0, px1), (py0, py1) = flight_view_m(flight)
        lo = np.minimum(lo, [px0, py0])
        hi = np.maximum(hi, [px1, py1])
        half = 0.52 * float((hi - lo).max())
        cx, cy = (lo + hi) / 2
        ov.set_xlim(cx - half, cx + half)
        ov.set_ylim(cy - half, cy + half)
        ov.set_xticks([])
        ov.set_yticks([])
        ov.set_xlabel("")
        ov.set_ylabel("")
        ov.patch.set_alpha(0.92)
        self.overview = ov
        x0, x1, y0, y1 = self.views[0]
        self.view_box = Rectangle(
            (x0, y0), x1 - x0, y1 - y0, fill=False, ec=_BAD, lw=1.2, zorder=10
        )
        ov.add_patch(self.view_box)
        self.ov_dots = ov.scatter([], [], s=4, c="black", lw=0, zorder=9)
        # a scale bar replaces the ticks, which would change every frame
        self.scale_line = Line2D(
            [0.03, 0.2], [0.035, 0.035], transform=ax.transAxes, color="0.1", lw=2, zorder=11
        )
        ax.add_line(self.scale_line)
        self.scale_text = ax.text(
            0.03, 0.05, "", transform=ax.transAxes, fontsize=7.5, va="bottom", zorder=11
        )

    def _set_view(self, i: int) -> list[Any]:
        """Move the follow camera to frame `i`'s view; the artists that change with it."""
        from mavsim.camera import nice_length_m

        x0, x1, y0, y1 = (float(v) for v in self.views[i])
        self.ax.set_xlim(x0, x1)
        self.ax.set_ylim(y0, y1)
        self.view_box.set_bounds(x0, y0, x1 - x0, y1 - y0)
        bar_m = nice_length_m(0.25 * (x1 - x0))
        self.scale_line.set_xdata([0.03, 0.03 + bar_m / (x1 - x0)])
        self.scale_text.set_text(f"{bar_m:g} m")
        return [self.view_box, self.scale_line, self.scale_text]

    def _add_moving_artists(self) -> None:
        ax, flight, m = self.ax, self.flight, self.m
        self.dots = ax.scatter(
            np.zeros(m), np.zeros(m), s=_DOT_PT2, zorder=9, edgecolors="black", linewidths=0.4
        )
        self.end_dots = ax.scatter(
            [], [], s=34, zorder=8, marker="X", linewidths=0.4, edgecolors="white"
        )
        self.rings = ax.scatter([], [], s=160, zorder=7, facecolors="none", linewidths=1.8)
        n_bad = sum(not d.correct for d in flight.decisions)
        self.wrong = ax.scatter(
            [],
            [],
            s=70 if n_bad < 40 else 25,
            zorder=7,
            marker="x",
            c=_BAD,
            linewidths=2.0 if n_bad < 40 else 1.2,
        )
        self.labels = [
            ax.text(0, 0, "", fontsize=8, zorder=10, fontweight="bold", visible=False)
            for _ in range(m)
        ]
        # a short trail behind every group shows where it comes from
        self.trails = [ax.plot([], [], "-", lw=1.6, alpha=0.7, zorder=8)[0] for _ in range(m)]
        pos = flight.terrain.positions()
        self.dec_t = np.array([d.time_s for d in flight.decisions])
        self.dec_xy = np.array([pos[d.landmark] for d in flight.decisions]).reshape(-1, 2)
        self.dec_ok = np.array([d.correct for d in flight.decisions], dtype=bool)

    def _sep_m(self) -> float:
        """Markers of one group drawn at least a marker apart (MAVs fly 3 m apart)."""
        ax = self.ax
        px_per_m = ax.get_window_extent().width / float(np.ptp(ax.get_xlim()))
        return 1.15 * math.sqrt(_DOT_PT2) * self.fig.dpi / 72.0 / px_per_m

    # ------------------------------------------------------------------ the panel
    def _add_panel(self) -> None:
        info = self.fig.add_axes((0.65, 0.02, 0.34, 0.96))
        info.axis("off")

        def text(y: float, s: str = "", size: float = 8.5, **kw: Any) -> Any:
            return info.text(
                0.0,
                y,
                s,
                ha="left",
                fontsize=size,
                family="monospace",
                transform=info.transAxes,
                **{"va": "top", **kw},
            )

        self.header = text(0.99)
        text(0.79, _setup_text(self.flight))  # static: rasterised once with the map
        self.log = text(0.63, size=7.5)
        # the legend of the groups flying: a coloured line per group with its size
        self.legend_rows = [text(0.36 - 0.05 * r, fontweight="bold") for r in range(5)]
        self.why = text(0.0, size=7.5, va="bottom", color=_BAD)
        scn = self.flight.scenario
        # the original's d P(s), without / s
        self.energy_unit = "kW·m" if scn.energy.model == "legacy_quadratic" else "kJ"

    # ------------------------------------------------------------------ a frame
    def update(self, i: int) -> list[Any]:
        """Draw frame `i`; return the artists that changed."""
        flight, m = self.flight, self.m
        t = float(self.times[i])
        changed = self._set_view(i) if self.follow else []
        xy = flight.positions(t)
        gids = flight.groups(t)
        kinds = [flight.end_kind(j, t) for j in range(m)]
        active = np.array([k == "active" for k in kinds])
        order = [(k != "active", int(g)) for k, g in zip(kinds, gids, strict=True)]
        shown = _spread(xy, order, self._sep_m(), exact_when_apart=self.follow)
        self.dots.set_offsets(shown[active] if active.any() else np.zeros((0, 2)))
        self.dots.set_facecolor([group_colour(int(g)) for g in gids[active]])
        done = ~active
        self.end_dots.set_offsets(shown[done] if done.any() else np.zeros((0, 2)))
        self.end_dots.set_facecolor([_END_COLOUR[k] for k in kinds if k != "active"])
        if self.follow:
            self.ov_dots.set_offsets(xy[active] if active.any() else np.zeros((0, 2)))
            changed.append(self.ov_dots)
        dec_t = self.dec_t
        recent = (dec_t <= t) & (dec_t > t - self.fade_s)
        recent[: max(0, int(np.searchsorted(dec_t, t, side="right")) - 4)] = False
        self.rings.set_offsets(self.dec_xy[recent] if recent.any() else np.zeros((0, 2)))
        self.rings.set_edgecolor([_OK if ok else _BAD for ok in self.dec_ok[recent]])
        past_bad = (dec_t <= t) & ~self.dec_ok
        self.wrong.set_offsets(self.dec_xy[past_bad] if past_bad.any() else np.zeros((0, 2)))
        groups_now: dict[int, list[int]] = {}
        for j in np.flatnonzero(active):
            groups_now.setdefault(int(gids[j]), []).append(int(j))
        self._update_groups(t, xy, groups_now)
        self._update_panel(i, t, groups_now)
        return [
            self.dots,
            self.end_dots,
            self.rings,
            self.wrong,
            self.header,
            self.log,
            self.why,
            *self.labels,
            *self.trails,
            *self.legend_rows,
            *changed,
        ]

    def _update_groups(self, t: float, xy: np.ndarray, groups_now: dict[int, list[int]]) -> None:
        """The size beside every flying group and its trail."""
        for lab, trail in zip(self.labels, self.trails, strict=True):
            lab.set_visible(False)
            trail.set_visible(False)
        for lab, trail, (gid, members) in zip(
            self.labels, self.trails, sorted(groups_now.items()), strict=False
        ):
            cx, cy = xy[members].mean(axis=0)
            lab.set_position((cx, cy))
            lab.set_text(f"  {len(members)}")
            lab.set_color(group_colour(gid))
            lab.set_visible(True)
            key = self.flight.keys[members[0]]
            sel = (key[:, 0] > t - self.trail_s) & (key[:, 0] < t)
            pts = np.vstack([key[sel, 1:3], xy[members[0]]])
            trail.set_data(pts[:, 0], pts[:, 1])
            trail.set_color(group_colour(gid))
            trail.set_visible(True)

    def _update_panel(self, i: int, t: float, groups_now: dict[int, list[int]]) -> None:
        """Counters, the latest votes, the groups' legend and why MAVs were lost."""
        flight, tfmt = self.flight, self.tfmt
        past = flight.decisions[: int(np.searchsorted(self.dec_t, t, side="right"))]
        self.header.set_text(
            _header_text(
                flight, t, self.total, tfmt, f"{self.energy[i] / 1e3:.2f} {self.energy_unit}"
            )
        )
        self.log.set_text(
            "latest votes:\n" + "\n".join(_vote_text(d, tfmt, self.names) for d in past[-4:])
        )
        ranked = sorted(groups_now.items(), key=lambda kv: (-len(kv[1]), kv[0]))
        for r, row in enumerate(self.legend_rows):
            if r < len(ranked) and (r < 4 or len(ranked) == 5):
                gid, members = ranked[r]
                row.set_text(f"● group {gid}: {len(members)} MAV(s)")
                row.set_color(group_colour(gid))
            elif r == 4 and len(ranked) > 5:
                row.set_text(f"  + {len(ranked) - 4} more groups")
                row.set_color("0.3")
            else:
                row.set_text("no group flying" if r == 0 and not ranked else "")
                row.set_color("0.3")
        # why the latest MAVs were lost, in three lines
        gone = [e for e in self.losses if e["t"] <= t]
        self.why.set_text(
            ""
            if not gone
            else _fit(f"{gone[-1]['t']:{tfmt}} s: {gone[-1]['text']}")
            + "\n"
            + "\n".join(_fit(line) for line in textwrap.wrap(gone[-1]["reason"], _PANEL_CHARS)[:3])
        )


#: Marker colour of a MAV by how its flight ended.
_END_COLOUR = {"lost": _LOST, "failed": _LOST, "success": _OK, "wrong": _BAD}


def _header_text(flight: Flight, t: float, total: float, tfmt: str, energy: str) -> str:
    """The counters panel of a frame at `t` (:func:`frame_counters`), short lines."""
    c = frame_counters(flight, t)
    lines = [
        f"t = {t:{tfmt}} / {total:.0f} s",
        f"energy (swarm) {energy}",
        f"flying {c['flying']}  arrived {c['arrived']}",
        f"lost {c['lost']}  wrong landmark {c['wrong_landmark']}",
        f"decisions {c['decisions']}  wrong {c['wrong']}",
        f"splits {c['splits']}  groups {c['groups']}",
    ]
    return "\n".join(_fit(line) for line in lines)


def _setup_text(flight: Flight) -> str:
    """The scenario lines of the panel (the same in every frame: drawn once)."""
    scn = flight.scenario
    radio = scn.radio.model + (f" {scn.radio.range_m:g} m" if scn.radio.model == "disk" else "")
    lines = [
        # a per-MAV list or a distribution shows its mean
        f"m = {flight.swarm_size}, p = {float(scn.errors.recognition):g}, "
        f"q = {float(scn.errors.advice):g}",
        f"radio: {radio}" + (f", loss {scn.radio.loss:g}" if scn.radio.loss else ""),
    ]
    return "\n".join(_fit(line) for line in lines)


def _render_frames(
    fig: Any, update: Any, n: int, dpi: int, *, whole: Sequence[Any] = ()
) -> list[Any]:
    """Render `n` frames with blitting, as palette images sharing one palette.

    What does not change is rasterised once; each frame restores it and redraws the
    artists that `update` returns, and the axes of `whole` in full (a camera that moves
    the view moves the whole map, not only its markers).
    """
    from PIL import Image

    fig.set_dpi(dpi)
    canvas = fig.canvas
    redrawn = {*whole, *(c for ax in whole for c in ax.child_axes)}

    def blitted(artists: list[Any]) -> list[Any]:
        # the artists of an axes redrawn whole are drawn with it
        keep = [a for a in artists if a.axes not in redrawn]
        return sorted(keep, key=lambda a: a.get_zorder())

    for a in [*blitted(update(0)), *whole]:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames: list[Any] = []
    palette: Any = None
    for i in range(n):
        artists = blitted(update(i))
        canvas.restore_region(background)
        for ax in whole:
            fig.draw_artist(ax)
        for a in artists:
            a.axes.draw_artist(a)
        rgba = np.asarray(canvas.buffer_rgba())
        img = Image.fromarray(rgba[..., :3].copy())
        if palette is None:
            # One adaptive palette for the whole film (no flicker, small files), built
            # from the first frame plus swatches of every colour a later frame may use.
            palette = _palette(img, Image)
        frames.append(img.quantize(palette=palette, dither=Image.Dither.NONE))
    return frames


def _durations_ms(n: int, fps: float) -> list[int]:
    """Frame durations: 1/fps each, the last frame held for at least a second."""
    frame_ms = max(20, round(1000.0 / fps))
    durations = [frame_ms] * n
    durations[-1] = max(frame_ms, 1000)
    return durations


def _write_gif(frames: list[Any], fps: float, path: Path) -> None:
    """Write palette frames as one looping GIF through Pillow."""
    frames[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=_durations_ms(len(frames), fps),
        loop=0,
        disposal=1,
        optimize=False,
    )


def _palette(first: Any, image_mod: Any) -> Any:
    """A quantised palette image covering `first` and all of mavsim's marker colours."""
    from matplotlib.colors import to_rgb

    colours = [*PALETTE, _OK, _BAD, _LOST, "black", "white", "0.3", "0.6", "0.82"]
    w, h = first.size
    sheet = image_mod.new("RGB", (w, h + 24), "white")
    sheet.paste(first, (0, 0))
    block = max(1, w // len(colours))
    for i, c in enumerate(colours):
        rgb = tuple(round(255 * v) for v in to_rgb(c))
        sheet.paste(rgb, (i * block, h, (i + 1) * block, h + 24))
    return sheet.quantize(colors=128, method=image_mod.Quantize.MEDIANCUT)


def replay(
    scenario: Scenario,
    out: str | os.PathLike[str],
    *,
    replication: int = 0,
    fps: float = 10.0,
    max_frames: int = 150,
    dpi: int = 100,
    camera: str = "follow",
) -> tuple[Path, Flight]:
    """Reconstruct replication `replication` of `scenario` and animate it into `out`."""
    flight = reconstruct(scenario, replication)
    return animate(flight, out, fps=fps, max_frames=max_frames, dpi=dpi, camera=camera), flight
