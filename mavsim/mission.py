"""Flight plans from a landmark graph and a seed (docs/model.md 3.2).

Three kinds, from ``MissionSpec.kind``:

``path``
    A shortest landmark path (in hops) with exactly ``k = segments`` hops between seeded
    endpoints s and t: s is drawn at random, t at random among the landmarks exactly k
    hops from s (another s is tried if there is none). Among the k-hop paths from s to t
    the plan takes the one of least length (ties: the lexicographically smallest).
``explicit``
    The listed landmarks, in order; consecutive ones must be adjacent.
``tour``
    ``segments`` landmarks (all when null) in seeded random order: the original tool's
    mission. Its length is the sum of the street shortest-path lengths between
    consecutive targets.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mavsim.errors import InputError

if TYPE_CHECKING:
    from mavsim.scenario import MissionSpec
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = ["Mission", "make_mission"]

#: Sources per batch of breadth-first searches while looking for a k-hop pair.
_BATCH = 128


@dataclass(frozen=True)
class Mission:
    """A flight plan.

    Attributes
    ----------
    kind : str
        ``"path"``, ``"explicit"`` or ``"tour"``.
    waypoints : tuple of str
        Landmark ids v0..vk (the start is v0, the target vk).
    segments : int
        Number of segments k (``len(waypoints) - 1``).
    length_m : float
        Sum of landmark-graph edge lengths (path, explicit) or of street shortest-path
        lengths between consecutive waypoints (tour), in metres.
    """

    kind: str
    waypoints: tuple[str, ...]
    segments: int
    length_m: float

    @property
    def start(self) -> str:
        """The first landmark s."""
        return self.waypoints[0]

    @property
    def target(self) -> str:
        """The last landmark t."""
        return self.waypoints[-1]


def _plan_between(lgraph: LandmarkGraph, s: str, t: str, hops: np.ndarray) -> list[str]:
    """The least-length path from s to t among those with ``hops[t]`` hops.

    Only landmarks on some hop-shortest s-t path can be on it: those with
    ``hops_s(v) + hops_t(v) == k``; a dynamic programme over their layers picks the one
    of least length (ties: the smallest sequence of ids).
    """
    order = lgraph.landmarks
    index = lgraph._rank_index()  # built once per landmark graph, not per plan
    k = int(hops[index[t]])
    back = lgraph.hop_distances([t], max_hops=k)[0]
    layers: list[list[str]] = [[] for _ in range(k + 1)]
    for i in np.flatnonzero(hops + back == k):
        layers[int(hops[i])].append(order[int(i)])
    best: dict[str, tuple[float, tuple[str, ...]]] = {s: (0.0, (s,))}
    g = lgraph.graph
    for level in range(1, k + 1):
        previous = {u: best[u] for u in layers[level - 1] if u in best}
        for v in layers[level]:
            adj = g.adj[v]
            options = [
                (cost + float(adj[u]["length_m"]), (*path, v))
                for u, (cost, path) in previous.items()
                if u in adj
            ]
            if options:
                best[v] = min(options)
    return list(best[t][1])


def _path_mission(lgraph: LandmarkGraph, k: int, rng: np.random.Generator) -> Mission:
    order = lgraph.landmarks
    perm = rng.permutation(len(order))  # the draw; ids are looked up lazily (big graphs)
    diameter = 0
    # a small first batch: on most graphs the first source already has k-hop targets
    bounds = [0, min(8, len(perm)), *range(8 + _BATCH, len(perm) + _BATCH, _BATCH)]
    for lo, hi in itertools.pairwise(bounds):
        batch = [order[int(i)] for i in perm[lo:hi]]
        # bounded at k hops: if no source has a landmark k hops away, every row is whole
        # (eccentricity < k), so `diameter` below is exact
        hops = lgraph.hop_distances(batch, max_hops=k)
        for s, row in zip(batch, hops, strict=True):
            finite = row[np.isfinite(row)]
            diameter = max(diameter, int(finite.max()))
            targets = np.flatnonzero(row == k)
            if targets.size:
                t = order[int(targets[int(rng.integers(targets.size))])]
                waypoints = _plan_between(lgraph, s, t, row)
                length = sum(lgraph.length_m(a, b) for a, b in itertools.pairwise(waypoints))
                return Mission("path", tuple(waypoints), k, float(length))
    raise InputError(
        f"mission.segments: {k} segments asked, but the landmark graph of "
        f"terrain {lgraph.terrain.name!r} allows at most {diameter} (its "
        f"diameter in hops, {len(order)} landmarks); lower mission.segments "
        "or choose more landmarks"
    )


def _explicit_mission(lgraph: LandmarkGraph, names: tuple[str, ...]) -> Mission:
    waypoints = tuple(str(n) for n in names)
    if len(waypoints) < 2:
        raise InputError(
            "mission.landmarks: an explicit mission needs at least 2 "
            f"landmarks; got {len(waypoints)}"
        )
    unknown = [n for n in waypoints if n not in lgraph.graph]
    if unknown:
        raise InputError(
            "mission.landmarks: not a landmark of the landmark graph: "
            + ", ".join(repr(n) for n in dict.fromkeys(unknown))
        )
    length = 0.0
    for i, (a, b) in enumerate(itertools.pairwise(waypoints)):
        if not lgraph.graph.has_edge(a, b):
            raise InputError(
                f"mission.landmarks: {a!r} -> {b!r} (segment {i + 1}) are not "
                f"adjacent in the landmark graph; candidates at {a!r}: "
                + ", ".join(lgraph.candidates(a))
            )
        length += lgraph.length_m(a, b)
    return Mission("explicit", waypoints, len(waypoints) - 1, length)


def _tour_mission(lgraph: LandmarkGraph, count: int | None, rng: np.random.Generator) -> Mission:
    order = lgraph.landmarks
    n = len(order) if count is None else int(count)
    if n < 2 or n > len(order):
        raise InputError(
            f"mission.segments: a tour visits between 2 and {len(order)} "
            f"landmarks on this terrain; got {n}"
        )
    picks = rng.permutation(len(order))[:n]
    waypoints = tuple(order[int(i)] for i in picks)
    length = 0.0
    legs = list(itertools.pairwise(waypoints))
    # one search of the streets per stop, not a landmark x node table per replication
    for (a, b), d in zip(legs, lgraph.street_distances_m(legs), strict=True):
        if not math.isfinite(d):
            raise InputError(f"mission: no street path from {a!r} to {b!r}")
        length += d
    return Mission("tour", waypoints, n - 1, length)


def make_mission(
    terrain: Terrain, lgraph: LandmarkGraph, spec: MissionSpec, rng: np.random.Generator
) -> Mission:
    """Draw the flight plan that ``spec`` asks for.

    Parameters
    ----------
    terrain : Terrain
        The street graph (used through ``lgraph``; kept for the contract's signature).
    lgraph : LandmarkGraph
        The landmark graph built on ``terrain``.
    spec : MissionSpec
    rng : numpy.random.Generator
        The ``mission`` stream.

    Returns
    -------
    Mission

    Raises
    ------
    InputError
        No path of exactly ``segments`` hops (the message gives the maximum), landmarks
        not adjacent in an explicit plan, a tour larger than the landmark set.
    """
    if lgraph.terrain is not terrain and lgraph.terrain.graph is not terrain.graph:
        raise InputError("make_mission: the landmark graph was built on another terrain")
    if spec.kind == "path":
        if spec.segments is None or spec.segments < 1:
            raise InputError(
                f"mission.segments: a path mission needs segments >= 1; got {spec.segments}"
            )
        return _path_mission(lgraph, int(spec.segments), rng)
    if spec.kind == "explicit":
        return _explicit_mission(lgraph, spec.landmarks)
    if spec.kind == "tour":
        return _tour_mission(lgraph, spec.segments, rng)
    raise InputError(f"mission.kind: unknown value {spec.kind!r}; allowed: path, explicit, tour")
