"""Replays: one replication (``paper`` or ``mavsim-java`` model), reconstructed and animated.

:func:`reconstruct` runs one replication on the discrete-event engine
(:class:`mavsim.sim.engine.Replication`) with a thin observer subclass that logs every leg
flown, every hover window and every MAV lost or arrived, without changing a single draw
or event of the model: the record it returns is the one ``mavsim run`` gives for that
replication. From that log a :class:`Flight` answers where every MAV is at any time, which
group (lineage: a new group id at every split) it flies with, and how much energy the
swarm has spent so far. The decision records (``trace``) give the votes.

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

import itertools
import json
import math
import os
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim._atomic import atomic_path
from mavsim.errors import InputError
from mavsim.records import HEADLINE_SUCCESS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from mavsim.mission import Mission
    from mavsim.records import DecisionRecord, ReplicationRecord
    from mavsim.scenario import Scenario
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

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

#: How a MAV ended: still flying, arrived at the true target, arrived (it believes) at a
#: wrong landmark, lost (a wrong swarm decision under ``abort``, gave up), failed.
END_KINDS: tuple[str, ...] = ("active", "success", "wrong", "lost", "failed")

#: Colours of ends and decisions.
_OK, _BAD, _LOST = "#009E73", "#D55E00", "0.45"


@dataclass
class Flight:
    """One replication, reconstructed.

    Attributes
    ----------
    scenario : Scenario
    replication : int
    terrain : Terrain
    lgraph : LandmarkGraph
        The landmark graph of this replication.
    mission : Mission
        Its flight plan.
    record : ReplicationRecord or None
        The replication's record (None when not simulated).
    decisions : list of DecisionRecord
        Every swarm decision, in time order.
    keys : list of numpy.ndarray
        Per MAV, its position keyframes: an array of rows ``(time_s, x_m, y_m, group)``
        in time order; the MAV moves linearly between consecutive keyframes.
    ends : dict
        MAV index -> ``(time_s, kind, x_m, y_m)`` with kind in :data:`END_KINDS`.
    energy_pieces : numpy.ndarray
        Rows ``(t0_s, t1_s, energy_j)``: energy spent uniformly over [t0, t1] by one MAV
        (legs and hover windows); their sum is the swarm's energy.
    simulated : bool
        False when only the plan was drawn (no flight).
    energy_mav : numpy.ndarray
        Per row of `energy_pieces`, the MAV that spent it (-1: the whole swarm evenly).
    splits : list of tuple
        Every split, ``(time_s, parent_group, child_groups, landmark)``; a split into c
        parts counts c - 1 splits, as the record's ``splits`` does.
    """

    scenario: Scenario
    replication: int
    terrain: Terrain
    lgraph: LandmarkGraph
    mission: Mission
    record: ReplicationRecord | None = None
    decisions: list[DecisionRecord] = field(default_factory=list)
    keys: list[np.ndarray] = field(default_factory=list)
    ends: dict[int, tuple[float, str, float, float]] = field(default_factory=dict)
    energy_pieces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    simulated: bool = False
    energy_mav: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    splits: list[tuple[float, int, tuple[int, ...], str]] = field(default_factory=list)

    @property
    def split_times_s(self) -> np.ndarray:
        """Time of every split counted by the record (one entry per extra part, s)."""
        return np.sort([t for t, _, kids, _ in self.splits for _ in range(len(kids) - 1)])

    @property
    def duration_s(self) -> float:
        """Simulated time until the last group finished (s)."""
        return float(self.record.flight_time_s) if self.record is not None else 0.0

    @property
    def swarm_size(self) -> int:
        """Number of MAVs launched."""
        return int(self.scenario.swarm.size)

    @property
    def extent_m(self) -> tuple[float, float]:
        """Width and height of the terrain (m)."""
        return self.terrain.extent_m()

    def positions(self, time_s: float) -> np.ndarray:
        """``(m, 2)`` positions of the MAVs at `time_s` (m)."""
        out = np.zeros((len(self.keys), 2))
        for i, k in enumerate(self.keys):
            out[i, 0] = np.interp(time_s, k[:, 0], k[:, 1])
            out[i, 1] = np.interp(time_s, k[:, 0], k[:, 2])
        return out

    def groups(self, time_s: float) -> np.ndarray:
        """``(m,)`` group id of every MAV at `time_s`."""
        out = np.zeros(len(self.keys), dtype=int)
        for i, k in enumerate(self.keys):
            j = int(np.searchsorted(k[:, 0], time_s, side="right")) - 1
            out[i] = int(k[max(j, 0), 3])
        return out

    def end_kind(self, mav: int, time_s: float) -> str:
        """How MAV `mav` stands at `time_s`: ``active`` until its end, then its end."""
        end = self.ends.get(mav)
        if end is None or time_s < end[0]:
            return "active"
        return end[1]

    def energy_j(self, time_s: float | np.ndarray) -> float | np.ndarray:
        """Energy spent by the whole swarm up to `time_s` (J)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))[:, None]
        p = self.energy_pieces
        if len(p) == 0:
            out = np.zeros(t.shape[0])
        else:
            span = np.maximum(p[:, 1] - p[:, 0], 1e-12)
            frac = np.clip((t - p[:, 0]) / span, 0.0, 1.0)
            out = (frac * p[:, 2]).sum(axis=1)
        return float(out[0]) if np.ndim(time_s) == 0 else out

    def route_segments(self) -> dict[int, list[tuple[float, float, float, float]]]:
        """Group id -> the legs its MAVs flew, ``(x0, y0, x1, y1)`` between landmarks."""
        routes: dict[int, list[tuple[float, float, float, float]]] = {}
        seen: set[tuple[int, float]] = set()
        for k in self.keys:
            for a, b in itertools.pairwise(k):
                if b[0] > a[0] and (a[1] != b[1] or a[2] != b[2]):
                    key = (int(a[3]), float(a[0]))
                    if key in seen:
                        continue  # one line per group and leg, not one per MAV
                    seen.add(key)
                    routes.setdefault(int(a[3]), []).append(
                        (float(a[1]), float(a[2]), float(b[1]), float(b[2]))
                    )
        return routes


def _observed_replication(prepared: Any, scenario: Scenario, replication: int) -> Any:
    """A :class:`~mavsim.sim.engine.Replication` that logs legs, hovers and ends."""
    from mavsim.sim.engine import Replication

    class Observed(Replication):
        # Every override calls the model first and only reads its state afterwards, so
        # the replication draws and schedules exactly what the plain one does.
        def __init__(self) -> None:
            super().__init__(prepared, scenario, replication, trace=True)
            self.obs_keys: list[list[tuple[float, float, float, int]]] = [[] for _ in self.mavs]
            self.obs_energy: list[tuple[float, float, float]] = []
            self.obs_energy_mav: list[int] = []
            self.obs_ends: dict[int, tuple[float, str, float, float]] = {}
            self.obs_splits: dict[tuple[float, int], tuple[str, list[int]]] = {}

        def hover(self, mav: Any, now: float, duration_s: float) -> None:
            super().hover(mav, now, duration_s)
            gid = mav.group.id
            keys = self.obs_keys[mav.id]
            keys.append((now, mav.x, mav.y, gid))
            keys.append((now + duration_s, mav.x, mav.y, gid))
            self.obs_energy.append((now, now + duration_s, self.hover_w * duration_s))
            self.obs_energy_mav.append(mav.id)

        def fly(self, sub: Any, dest: str) -> None:
            members = list(sub.members)
            super().fly(sub, dest)
            for mav in members:
                if mav.leg is None:
                    continue
                t0, t1, x0, y0, x1, y1 = mav.leg
                keys = self.obs_keys[mav.id]
                keys.append((t0, x0, y0, sub.id))
                keys.append((t1, x1, y1, sub.id))
                d = (t1 - t0) * self.speed_mps
                self.obs_energy.append((t0, t1, self.power.flight_energy_j(d, self.speed_mps)))
                self.obs_energy_mav.append(mav.id)

        def new_group_id(self) -> int:
            gid = super().new_group_id()
            # only a split makes new ids, while the splitting decision's record is the
            # latest in the trace (it is appended before the parts are made)
            d = self.trace[-1] if self.trace else None
            if d is not None:
                _, kids = self.obs_splits.setdefault(
                    (float(self.env.now), d.group), (d.landmark, [])
                )
                kids.append(gid)
            return gid

        def _end(self, mavs: Sequence[Any], kind: str) -> None:
            now = float(self.env.now)
            for mav in mavs:
                x, y = mav.position(now)
                self.obs_ends.setdefault(mav.id, (now, kind, x, y))

        def lose_group(self, sub: Any, reason: str) -> None:
            self._end(sub.members, "lost")
            super().lose_group(sub, reason)

        def finish_group(self, sub: Any) -> None:
            self._end(sub.members, "success" if sub.x == self.target else "wrong")
            super().finish_group(sub)

        def drop(self, mav: Any) -> None:
            super().drop(mav)
            self._end([mav], "failed")

    return Observed()


def reconstruct(scenario: Scenario, replication: int = 0, *, simulate: bool = True) -> Flight:
    """Simulate one replication and keep everything needed to draw it.

    Parameters
    ----------
    scenario : Scenario
        A ``paper`` or ``mavsim-java`` scenario (the latter's tour is rebuilt from its
        trace: the swarm moves as one, street edge by street edge).
    replication : int
        The replication index (with ``run.seed`` it determines every draw).
    simulate : bool
        False: only draw the landmarks and the plan of that replication.

    Returns
    -------
    Flight
    """
    from mavsim.sim.prepare import prepare

    if replication < 0:
        raise InputError(f"replication must be >= 0, got {replication}")
    prepared = prepare(scenario)
    if not simulate:
        plan = prepared.plan(replication)
        return Flight(scenario, replication, prepared.terrain, plan.lgraph, plan.mission)
    if scenario.model == "mavsim-java":
        return _reconstruct_java(prepared, scenario, replication)
    if scenario.model != "paper":
        raise InputError(f"replay: model {scenario.model!r} is not supported")
    rep = _observed_replication(prepared, scenario, replication)
    record = rep.run()
    keys = []
    for i, rows in enumerate(rep.obs_keys):
        if not rows:  # never hovered nor flew (cannot happen with m >= 1; be safe)
            x, y = prepared.positions[rep.mission.waypoints[0]]
            rows = [(0.0, x, y, 0)]
        end = rep.obs_ends.get(i)
        arr = np.array(rows, dtype=float)
        arr = arr[np.argsort(arr[:, 0], kind="stable")]
        if end is not None:
            # a lost MAV stops where it was lost
            arr = arr[arr[:, 0] <= end[0]]
            last_g = arr[-1, 3] if len(arr) else 0.0
            arr = np.vstack([arr, [end[0], end[2], end[3], last_g]])
        keys.append(arr)
    energy = np.array(rep.obs_energy, dtype=float).reshape(-1, 3)
    return Flight(
        scenario=scenario,
        replication=replication,
        terrain=prepared.terrain,
        lgraph=rep.lgraph,
        mission=rep.mission,
        record=record,
        decisions=sorted(rep.trace or [], key=lambda d: d.time_s),
        keys=keys,
        ends=dict(rep.obs_ends),
        energy_pieces=energy,
        simulated=True,
        energy_mav=np.array(rep.obs_energy_mav, dtype=int),
        splits=[(t, g, tuple(kids), lm) for (t, g), (lm, kids) in sorted(rep.obs_splits.items())],
    )


def _reconstruct_java(prepared: Any, scenario: Scenario, replication: int) -> Flight:
    """The ``mavsim-java`` tour, rebuilt round by round from its trace.

    The swarm moves as one along street edges. A landmark round is traced with the vertex
    it moved to; any other round takes the designated shortest-path next hop, which the
    prepared next-hop tables give, exactly as the engine does. The rebuilt walk is checked
    against the record (rounds, distance); the swarm never splits (one group).
    """
    from mavsim.sim.java import JavaReplication

    rep = JavaReplication(prepared, scenario, replication, trace=True)
    record = rep.run()
    trace = list(rep.trace or [])
    st = prepared.streets
    speed = float(scenario.swarm.speed_mps)
    e_per_m = float(prepared.power.flight_energy_j(1.0, speed))
    m = int(scenario.swarm.size)
    pos = prepared.positions
    v = st.index[rep.mission.waypoints[0]]
    t = 0.0
    rounds = 0
    path = [(0.0, v)]
    energy: list[tuple[float, float, float]] = []
    it = iter(trace)
    for w in rep.mission.waypoints[1:]:
        if rounds >= record.rounds:
            break
        target = st.index[w]
        table = prepared.hop_array(target)
        while v != target and rounds < record.rounds:
            if rep.is_landmark[v]:
                d_rec = next(it)
                move = st.index[d_rec.chosen]
            else:
                move = table[v]
            d = st.lengths_m[v][st.neighbours[v].index(move)]
            t0, t = t, t + d / speed
            energy.append((t0, t, d * e_per_m * m))
            v = move
            rounds += 1
            path.append((t, v))
    if rounds != record.rounds or next(it, None) is not None:
        raise InputError(
            f"replay: rebuilt {rounds} rounds of replication {replication}, the record has "
            f"{record.rounds}; faults and battery limits are not replayed for mavsim-java"
        )
    keys = []
    for i in range(m):
        dx = (i - 0.5 * (m - 1)) * float(scenario.swarm.formation_spacing_m)
        keys.append(
            np.array([(ti, pos[st.ids[vi]][0] + dx, pos[st.ids[vi]][1], 0.0) for ti, vi in path])
        )
    end_t = path[-1][0]
    kind = "success" if getattr(record, HEADLINE_SUCCESS) else "lost"
    ends = {i: (end_t, kind, float(keys[i][-1, 1]), float(keys[i][-1, 2])) for i in range(m)}
    return Flight(
        scenario=scenario,
        replication=replication,
        terrain=prepared.terrain,
        lgraph=prepared.plan(replication).lgraph,
        mission=rep.mission,
        record=record,
        decisions=trace,
        keys=keys,
        ends=ends,
        energy_pieces=np.array(energy, dtype=float).reshape(-1, 3),
        simulated=True,
        energy_mav=np.full(len(energy), -1, dtype=int),
    )


# ------------------------------------------------------------------------------ drawing
def _group_colour(gid: int) -> str:
    from mavsim.plot import PALETTE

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
            LineCollection(segs, colors=_group_colour(gid), linewidths=2.2, alpha=0.85, zorder=4)
        )
    if routes:
        # one legend entry for all groups: the colours only tell groups apart
        from matplotlib.lines import Line2D

        ax.add_line(
            Line2D(
                [],
                [],
                color=_group_colour(0),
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
            c=_BAD,
            lw=2,
            zorder=7,
            label="wrong swarm decision",
        )
    ends = list(flight.ends.values())
    for kind, marker, colour, label in (
        ("lost", "X", _LOST, "MAVs lost"),
        ("success", "o", _OK, "arrived at t"),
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

    from mavsim.plot import plot_style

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
        from mavsim.plot import new_figure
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
        self.dots.set_facecolor([_group_colour(int(g)) for g in gids[active]])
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
            lab.set_color(_group_colour(gid))
            lab.set_visible(True)
            key = self.flight.keys[members[0]]
            sel = (key[:, 0] > t - self.trail_s) & (key[:, 0] < t)
            pts = np.vstack([key[sel, 1:3], xy[members[0]]])
            trail.set_data(pts[:, 0], pts[:, 1])
            trail.set_color(_group_colour(gid))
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
                row.set_color(_group_colour(gid))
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
        f"m = {flight.swarm_size}, p = {scn.errors.recognition:g}, q = {scn.errors.advice:g}",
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

    from mavsim.plot import PALETTE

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
