"""Replays: one replication (``paper`` or ``mavsim-java`` model), reconstructed and animated.

:func:`reconstruct` runs one replication on the discrete-event engine
(:class:`mavsim.sim.engine.Replication`) with a thin observer subclass that logs every leg
flown, every hover window and every MAV lost or arrived, without changing a single draw
or event of the model: the record it returns is the one ``mavsim run`` gives for that
replication. From that log a :class:`Flight` answers where every MAV is at any time, which
group (lineage: a new group id at every split) it flies with, and how much energy the
swarm has spent so far. The decision records (``trace``) give the votes.

:func:`animate` draws the static map once (terrain, landmarks, the plan) and, per frame,
only the moving artists (MAVs coloured by group, group sizes, decision markers, clock,
energy counter, the latest votes), then writes a GIF through Pillow (an adaptive palette
shared by all frames keeps it small) or an MP4 through ffmpeg; ``.html`` goes to the
interactive browser viewer (:mod:`mavsim.viewer`).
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


def draw_static_map(ax: Axes, flight: Flight, *, zoom: bool = False) -> None:
    """Terrain streets, landmarks and the flight plan (what does not move).

    Parameters
    ----------
    ax : Axes
    flight : Flight
    zoom : bool
        Limit the view to the plan and the routes flown (with a margin), not the terrain.
    """
    from matplotlib.collections import LineCollection

    pos = flight.terrain.positions()
    g = flight.terrain.graph
    segs = [(pos[u], pos[v]) for u, v in g.edges()]
    ax.add_collection(LineCollection(segs, colors="0.82", linewidths=0.5, zorder=1))
    lm = np.array([pos[n] for n in flight.lgraph.landmarks]).reshape(-1, 2)
    size = 6 if len(lm) > 300 else 10
    ax.scatter(
        lm[:, 0],
        lm[:, 1],
        s=size,
        c="0.55",
        marker="s",
        lw=0,
        zorder=2,
        label=f"landmarks ({len(lm)})",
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
            lw=1.4,
            alpha=0.55,
            zorder=3,
            label=(
                f"tour order ({flight.mission.segments} legs)"
                if flight.mission.kind == "tour"
                else f"flight plan (k = {flight.mission.segments})"
            ),
        )
    ax.plot(wp[:, 0], wp[:, 1], "o", color="0.15", ms=3, zorder=3)
    ax.plot(*wp[0], marker="^", color="0.1", ms=8, ls="none", zorder=6, label="start s")
    ax.plot(*wp[-1], marker="*", color="0.1", ms=11, ls="none", zorder=6, label="target t")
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


def _spread(xy: np.ndarray, order: Sequence[Any], sep_m: float) -> np.ndarray:
    """Drawn positions that keep MAVs apart on screen.

    MAVs within a few marker widths of each other (a group in formation, MAVs lost where
    it voted) are laid out on hexagonal rings `sep_m` apart around their centre, in the
    order of `order` (flying groups first), unless they already stand apart.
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
        ring, slot = 0, 0
        for j in members:
            n = max(1, 6 * ring)
            a = 2 * math.pi * slot / n
            out[j] = centre + ring * sep_m * np.array([math.cos(a), math.sin(a)])
            slot += 1
            if slot >= n:
                ring, slot = ring + 1, 0
    return out


def animate(
    flight: Flight,
    out: str | os.PathLike[str],
    *,
    fps: float = 10.0,
    max_frames: int = 150,
    dpi: int = 100,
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

    Returns
    -------
    Path
        The written file.
    """
    from matplotlib import animation

    from mavsim.plot import new_figure, plot_style

    path = Path(out)
    ext = path.suffix.lower()
    if ext not in ANIMATION_FORMATS:
        raise InputError(
            f"{path}: unknown animation format {ext or '(none)'!r}; use one of "
            f"{', '.join(ANIMATION_FORMATS)}"
        )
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
        raise InputError(f"--fps must be > 0, got {fps}")
    if max_frames < 2:
        raise InputError(f"--max-frames must be >= 2, got {max_frames}")
    n = int(max_frames)
    total = max(flight.duration_s, 1e-9)
    times = np.linspace(0.0, total, n)
    step = total / (n - 1)
    # enough decimals that consecutive clocks differ (identical GIF frames get merged)
    decimals = max(0, min(6, math.ceil(-math.log10(step)) + 1)) if step < 1 else 0
    tfmt = f".{decimals}f"
    energy = np.asarray(flight.energy_j(times))
    m = flight.swarm_size
    pos = flight.terrain.positions()
    fade_s = max(3.0 * step, 1e-9)

    with plot_style():
        fig = new_figure(7.2, 4.8)
        fig.set_layout_engine("none")
        ax = fig.add_axes((0.1, 0.09, 0.53, 0.84))
        info = fig.add_axes((0.65, 0.02, 0.34, 0.96))
        info.axis("off")
        draw_static_map(ax, flight, zoom=True)
        scn = flight.scenario
        ax.set_title(
            f"{scn.name}: replication {flight.replication} (seed {scn.run.seed})", fontsize=10
        )
        ax.tick_params(labelsize=8)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)
        ax.legend(loc="lower left", fontsize=7.5, framealpha=0.8, frameon=True)
        from mavsim.viewer.export import flight_events, landmark_names

        names = landmark_names(flight)
        # markers of one group drawn at least a marker apart (MAVs fly 3 m apart)
        px_per_m = ax.get_window_extent().width / float(np.ptp(ax.get_xlim()))
        sep_m = 1.15 * math.sqrt(22.0) * fig.dpi / 72.0 / px_per_m
        # moving artists
        dots = ax.scatter(
            np.zeros(m), np.zeros(m), s=22, zorder=9, edgecolors="black", linewidths=0.4
        )
        ends = ax.scatter([], [], s=34, zorder=8, marker="X", linewidths=0.4, edgecolors="white")
        rings = ax.scatter([], [], s=160, zorder=7, facecolors="none", linewidths=1.8)
        n_bad = sum(not d.correct for d in flight.decisions)
        wrong = ax.scatter(
            [],
            [],
            s=70 if n_bad < 40 else 25,
            zorder=7,
            marker="x",
            c=_BAD,
            linewidths=2.0 if n_bad < 40 else 1.2,
        )
        labels = [
            ax.text(0, 0, "", fontsize=8, zorder=10, fontweight="bold", visible=False)
            for _ in range(m)
        ]
        # a short trail behind every group shows where it comes from
        trail_s = 6.0 * step
        trails = [ax.plot([], [], "-", lw=1.6, alpha=0.7, zorder=8)[0] for _ in range(m)]
        header = info.text(
            0.0,
            0.99,
            "",
            va="top",
            ha="left",
            fontsize=8.5,
            family="monospace",
            transform=info.transAxes,
        )
        # static: rasterised once with the map, not redrawn per frame
        info.text(
            0.0,
            0.79,
            _setup_text(flight),
            va="top",
            ha="left",
            fontsize=8.5,
            family="monospace",
            transform=info.transAxes,
        )
        log = info.text(
            0.0,
            0.63,
            "",
            va="top",
            ha="left",
            fontsize=7.5,
            family="monospace",
            transform=info.transAxes,
        )
        # the legend of the groups flying: a coloured line per group with its size
        legend_rows = [
            info.text(
                0.0,
                0.36 - 0.05 * r,
                "",
                va="top",
                ha="left",
                fontsize=8.5,
                fontweight="bold",
                family="monospace",
                transform=info.transAxes,
            )
            for r in range(5)
        ]
        why = info.text(
            0.0,
            0.0,
            "",
            va="bottom",
            ha="left",
            fontsize=7.5,
            family="monospace",
            color=_BAD,
            transform=info.transAxes,
        )
        losses = [
            e
            for e in flight_events(flight, names)
            if e["kind"] in ("lost", "failed", "wrong_landmark")
        ]
        dec_t = np.array([d.time_s for d in flight.decisions])
        dec_xy = np.array([pos[d.landmark] for d in flight.decisions]).reshape(-1, 2)
        dec_ok = np.array([d.correct for d in flight.decisions], dtype=bool)
        end_colour = {"lost": _LOST, "failed": _LOST, "success": _OK, "wrong": _BAD}
        record = flight.record
        assert record is not None
        # the original's d P(s), without / s
        energy_unit = "kW·m" if scn.energy.model == "legacy_quadratic" else "kJ"

        def update(i: int) -> list[Any]:
            t = float(times[i])
            xy = flight.positions(t)
            gids = flight.groups(t)
            kinds = [flight.end_kind(j, t) for j in range(m)]
            active = np.array([k == "active" for k in kinds])
            order = [(k != "active", int(g)) for k, g in zip(kinds, gids, strict=True)]
            shown = _spread(xy, order, sep_m)
            dots.set_offsets(shown[active] if active.any() else np.zeros((0, 2)))
            dots.set_facecolor([_group_colour(int(g)) for g in gids[active]])
            done = ~active
            ends.set_offsets(shown[done] if done.any() else np.zeros((0, 2)))
            ends.set_facecolor([end_colour[k] for k in kinds if k != "active"])
            recent = (dec_t <= t) & (dec_t > t - fade_s)
            recent[: max(0, int(np.searchsorted(dec_t, t, side="right")) - 4)] = False
            rings.set_offsets(dec_xy[recent] if recent.any() else np.zeros((0, 2)))
            rings.set_edgecolor([_OK if ok else _BAD for ok in dec_ok[recent]])
            past_bad = (dec_t <= t) & ~dec_ok
            wrong.set_offsets(dec_xy[past_bad] if past_bad.any() else np.zeros((0, 2)))
            groups_now: dict[int, list[int]] = {}
            for j in np.flatnonzero(active):
                groups_now.setdefault(int(gids[j]), []).append(int(j))
            for lab, trail in zip(labels, trails, strict=True):
                lab.set_visible(False)
                trail.set_visible(False)
            for lab, trail, (gid, members) in zip(
                labels, trails, sorted(groups_now.items()), strict=False
            ):
                cx, cy = xy[members].mean(axis=0)
                lab.set_position((cx, cy))
                lab.set_text(f"  {len(members)}")
                lab.set_color(_group_colour(gid))
                lab.set_visible(True)
                key = flight.keys[members[0]]
                sel = (key[:, 0] > t - trail_s) & (key[:, 0] < t)
                pts = np.vstack([key[sel, 1:3], xy[members[0]]])
                trail.set_data(pts[:, 0], pts[:, 1])
                trail.set_color(_group_colour(gid))
                trail.set_visible(True)
            past = flight.decisions[: int(np.searchsorted(dec_t, t, side="right"))]
            header.set_text(
                _header_text(flight, t, total, tfmt, f"{energy[i] / 1e3:.2f} {energy_unit}")
            )
            log.set_text(
                "latest votes:\n" + "\n".join(_vote_text(d, tfmt, names) for d in past[-4:])
            )
            ranked = sorted(groups_now.items(), key=lambda kv: (-len(kv[1]), kv[0]))
            for r, row in enumerate(legend_rows):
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
            gone = [e for e in losses if e["t"] <= t]
            why.set_text(
                ""
                if not gone
                else _fit(f"{gone[-1]['t']:{tfmt}} s: {gone[-1]['text']}")
                + "\n"
                + "\n".join(
                    _fit(line) for line in textwrap.wrap(gone[-1]["reason"], _PANEL_CHARS)[:3]
                )
            )
            return [dots, ends, rings, wrong, header, log, why, *labels, *trails, *legend_rows]

        with atomic_path(path, suffix=ext) as tmp:
            if ext == ".gif":
                _write_gif(_render_frames(fig, update, n, dpi), fps, tmp)
            else:
                writer = animation.FFMpegWriter(fps=max(1, round(fps)))
                with writer.saving(fig, str(tmp), dpi):
                    for i in range(n):
                        update(i)
                        writer.grab_frame()
    return path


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


def _render_frames(fig: Any, update: Any, n: int, dpi: int) -> list[Any]:
    """Render `n` frames with blitting, as palette images sharing one palette.

    The static map is rasterised once; each frame restores it and redraws only the
    artists that `update` returns.
    """
    from PIL import Image

    fig.set_dpi(dpi)
    canvas = fig.canvas
    artists = sorted(update(0), key=lambda a: a.get_zorder())
    for a in artists:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames: list[Any] = []
    palette: Any = None
    for i in range(n):
        artists = sorted(update(i), key=lambda a: a.get_zorder())
        canvas.restore_region(background)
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
) -> tuple[Path, Flight]:
    """Reconstruct replication `replication` of `scenario` and animate it into `out`."""
    flight = reconstruct(scenario, replication)
    return animate(flight, out, fps=fps, max_frames=max_frames, dpi=dpi), flight
