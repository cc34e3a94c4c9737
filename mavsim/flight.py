"""One replication's flight, rebuilt from the engine: where every MAV is, when, with whom.

:func:`reconstruct` runs one replication on the discrete-event engine with an observer
(:class:`mavsim.sim.observe.Observer`) that logs every decision, leg flown, hover window,
split and every MAV lost or arrived, without changing a single draw or event of the
model: the record it returns is the one ``mavsim run`` gives for that replication (a
``mavsim-java`` tour is rebuilt round by round from its trace). From that log a
:class:`Flight` answers where every MAV is at any time, which group (lineage: a new group
id at every split) it flies with, and how much energy the swarm has spent so far. The
decision records give the votes. No drawing here: :mod:`mavsim.mapdraw` draws maps,
:mod:`mavsim.replay` animates, :mod:`mavsim.viewer` exports.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.errors import InputError
from mavsim.models.registry import get_model
from mavsim.records import HEADLINE_SUCCESS
from mavsim.sim.observe import Observer

if TYPE_CHECKING:
    from mavsim.mission import Mission
    from mavsim.records import DecisionRecord, ReplicationRecord
    from mavsim.scenario import Scenario
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = ["END_KINDS", "Flight", "reconstruct"]

#: How a MAV ended: still flying, arrived at the true target, arrived (it believes) at a
#: wrong landmark, lost (a wrong swarm decision under ``abort``, gave up), failed.
END_KINDS: tuple[str, ...] = ("active", "success", "wrong", "lost", "failed")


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
        (legs and hover windows; vote messages at an instant, t0 = t1, with
        ``energy.radio``); their sum is the swarm's energy.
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


class _FlightLog(Observer):
    """What a replay keeps of a ``paper`` replication's events (:mod:`mavsim.sim.observe`)."""

    def __init__(self, mavs: int, speed_mps: float, hover_w: float, power: Any) -> None:
        self.speed_mps = speed_mps
        self.hover_w = hover_w
        self.power = power
        self.keys: list[list[tuple[float, float, float, int]]] = [[] for _ in range(mavs)]
        self.energy: list[tuple[float, float, float]] = []
        self.energy_mav: list[int] = []
        self.ends: dict[int, tuple[float, str, float, float]] = {}
        self.splits: dict[tuple[float, int], tuple[str, list[int]]] = {}
        self.decisions: list[DecisionRecord] = []

    def on_vote(self, decision: DecisionRecord) -> None:
        self.decisions.append(decision)

    def on_hover(
        self, mav: int, group: int, start_s: float, duration_s: float, x_m: float, y_m: float
    ) -> None:
        keys = self.keys[mav]
        keys.append((start_s, x_m, y_m, group))
        keys.append((start_s + duration_s, x_m, y_m, group))
        self.energy.append((start_s, start_s + duration_s, self.hover_w * duration_s))
        self.energy_mav.append(mav)

    def on_leg(
        self,
        mav: int,
        group: int,
        start_s: float,
        end_s: float,
        from_xy_m: tuple[float, float],
        to_xy_m: tuple[float, float],
    ) -> None:
        keys = self.keys[mav]
        keys.append((start_s, *from_xy_m, group))
        keys.append((end_s, *to_xy_m, group))
        d = (end_s - start_s) * self.speed_mps
        self.energy.append((start_s, end_s, self.power.flight_energy_j(d, self.speed_mps)))
        self.energy_mav.append(mav)

    def on_radio(self, mav: int, time_s: float, energy_j: float) -> None:
        self.energy.append((time_s, time_s, energy_j))  # an instant: a message
        self.energy_mav.append(mav)

    def on_split(self, time_s: float, parent: int, child: int, landmark: str) -> None:
        _, kids = self.splits.setdefault((time_s, parent), (landmark, []))
        kids.append(child)

    def on_end(self, mav: int, time_s: float, kind: str, x_m: float, y_m: float) -> None:
        self.ends.setdefault(mav, (time_s, kind, x_m, y_m))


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
    kind = get_model(scenario.model).replay
    if kind not in _RECONSTRUCT:
        raise InputError(f"replay: model {scenario.model!r} is not supported")
    return _RECONSTRUCT[kind](prepared, scenario, replication)


def _reconstruct_groups(prepared: Any, scenario: Scenario, replication: int) -> Flight:
    """A ``paper`` flight: per-MAV keyframes, ends, energy and splits from the DES's events."""
    from mavsim.models.paper.des import Replication

    power = prepared.power
    speed = float(scenario.swarm.speed_mps)
    log = _FlightLog(int(scenario.swarm.size), speed, float(power.hover_power_w), power)
    rep = Replication(prepared, scenario, replication, observer=log)
    record = rep.run()
    keys = []
    for i, rows in enumerate(log.keys):
        if not rows:  # never hovered nor flew (cannot happen with m >= 1; be safe)
            x, y = prepared.positions[rep.mission.waypoints[0]]
            rows = [(0.0, x, y, 0)]
        end = log.ends.get(i)
        arr = np.array(rows, dtype=float)
        arr = arr[np.argsort(arr[:, 0], kind="stable")]
        if end is not None:
            # a lost MAV stops where it was lost
            arr = arr[arr[:, 0] <= end[0]]
            last_g = arr[-1, 3] if len(arr) else 0.0
            arr = np.vstack([arr, [end[0], end[2], end[3], last_g]])
        keys.append(arr)
    energy = np.array(log.energy, dtype=float).reshape(-1, 3)
    return Flight(
        scenario=scenario,
        replication=replication,
        terrain=prepared.terrain,
        lgraph=rep.lgraph,
        mission=rep.mission,
        record=record,
        decisions=sorted(log.decisions, key=lambda d: d.time_s),
        keys=keys,
        ends=dict(log.ends),
        energy_pieces=energy,
        simulated=True,
        energy_mav=np.array(log.energy_mav, dtype=int),
        splits=[(t, g, tuple(kids), lm) for (t, g), (lm, kids) in sorted(log.splits.items())],
    )


class _WalkLog(Observer):
    """What a replay keeps of a ``mavsim-java`` replication: its decisions and its walk."""

    def __init__(self, start: str, energy_per_m: float, mavs: int) -> None:
        self.path: list[tuple[float, str]] = [(0.0, start)]
        self.energy: list[tuple[float, float, float]] = []
        self.decisions: list[DecisionRecord] = []
        self.energy_per_m = energy_per_m
        self.mavs = mavs

    def on_vote(self, decision: DecisionRecord) -> None:
        self.decisions.append(decision)

    def on_move(
        self,
        group: int,
        start_s: float,
        end_s: float,
        from_node: str,
        to_node: str,
        length_m: float,
    ) -> None:
        self.path.append((end_s, to_node))
        self.energy.append((start_s, end_s, length_m * self.energy_per_m * self.mavs))


def _reconstruct_rounds(prepared: Any, scenario: Scenario, replication: int) -> Flight:
    """The ``mavsim-java`` tour, from the street edges its swarm took (observer events).

    The swarm moves as one along street edges and never splits (one group); an edge on
    which the battery runs out is drawn whole. The walk is checked against the record
    (rounds).
    """
    from mavsim.models.java.des import JavaReplication

    speed = float(scenario.swarm.speed_mps)
    m = int(scenario.swarm.size)
    plan = prepared.plan(replication, scenario)
    log = _WalkLog(plan.mission.waypoints[0], float(prepared.power.flight_energy_j(1.0, speed)), m)
    rep = JavaReplication(prepared, scenario, replication, observer=log)
    record = rep.run()
    pos = prepared.positions
    path = log.path
    if len(path) - 1 != record.rounds:
        raise InputError(
            f"replay: rebuilt {len(path) - 1} rounds of replication {replication}, the record "
            f"has {record.rounds}; faults and battery limits are not replayed for mavsim-java"
        )
    energy = log.energy
    trace = log.decisions
    keys = []
    for i in range(m):
        dx = (i - 0.5 * (m - 1)) * float(scenario.swarm.formation_spacing_m)
        keys.append(np.array([(ti, pos[node][0] + dx, pos[node][1], 0.0) for ti, node in path]))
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


#: How a flight is rebuilt, by the model's ``replay`` (:class:`mavsim.models.registry.SimModel`).
_RECONSTRUCT: dict[str, Callable[[Any, Scenario, int], Flight]] = {
    "groups": _reconstruct_groups,
    "rounds": _reconstruct_rounds,
}
