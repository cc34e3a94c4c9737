"""Terrains: undirected street graphs with node positions and edge lengths in metres.

A :class:`Terrain` comes from one of the sources of :mod:`mavsim.terrain.sources`
(docs/model.md 3.1), chosen by ``TerrainSpec.kind``:

``grid``
    ``rows x cols`` nodes ``spacing_m`` apart (:mod:`mavsim.terrain.grid`).
``osm``
    An OpenStreetMap street network through osmnx (:mod:`mavsim.terrain.osm`).
``graphml``
    A graph written by osmnx or by :func:`save_graphml` (:mod:`mavsim.terrain.graphml`).
``legacy``
    The Java MAVSIM ``vertices.txt``/``edges.txt`` pair (:mod:`mavsim.terrain.legacy`).

Landmark selection and the landmark graph live in :mod:`mavsim.terrain.landmarks`.
Importing this package loads no graph library (networkx comes with the loaders), so the
scenario schema can read the source registry.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from mavsim.errors import MavsimError, TerrainError

if TYPE_CHECKING:
    from pathlib import Path

    import networkx as nx

    from mavsim.scenario import TerrainSpec

__all__ = [
    "Terrain",
    "check_terrain",
    "load_terrain",
    "regular_file",
    "save_graphml",
    "terrain_hash",
]


@dataclass(frozen=True, eq=False)
class Terrain:
    """An undirected street graph in metres.

    Attributes
    ----------
    name : str
        Short name (e.g. ``"grid10x10"``, the file's stem, the place).
    graph : networkx.Graph
        Undirected graph; node ids are ``str``; node attributes ``x``, ``y`` (metres,
        planar), optional ``tags`` (a dict, e.g. ``{"highway": "traffic_signals"}``) and,
        for legacy files, ``line`` (0-based line index in ``vertices.txt``); edge
        attribute ``length_m``.
    landmark_flags : frozenset of str
        Nodes that the source marks as landmarks (legacy ``l`` prefix); empty if none.
    source : str
        Where the terrain came from (a file path, a place, ``"grid"``).
    notes : tuple of str
        What the loader did, e.g. ``"dropped 12 nodes outside the largest component"``.
    """

    name: str
    graph: nx.Graph
    landmark_flags: frozenset[str] = frozenset()
    source: str = ""
    notes: tuple[str, ...] = field(default=())

    def positions(self) -> dict[str, tuple[float, float]]:
        """Node id -> ``(x, y)`` in metres."""
        return {n: (float(d["x"]), float(d["y"])) for n, d in self.graph.nodes(data=True)}

    def extent_m(self) -> tuple[float, float]:
        """Width and height of the bounding box of the nodes (m)."""
        if self.graph.number_of_nodes() == 0:
            return (0.0, 0.0)
        xs = [float(d["x"]) for _, d in self.graph.nodes(data=True)]
        ys = [float(d["y"]) for _, d in self.graph.nodes(data=True)]
        return (max(xs) - min(xs), max(ys) - min(ys))

    def distance_m(self, u: str, v: str) -> float:
        """Straight-line distance between two nodes (m)."""
        a, b = self.graph.nodes[u], self.graph.nodes[v]
        return math.hypot(float(a["x"]) - float(b["x"]), float(a["y"]) - float(b["y"]))


def regular_file(path: str | os.PathLike[str], what: str) -> None:
    """Refuse a path that is missing or not a regular file (a FIFO blocks, a device never
    ends), naming it.

    Parameters
    ----------
    path : path
    what : str
        The file's role in messages, e.g. ``"GraphML file"``.

    Raises
    ------
    TerrainError
    """
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise TerrainError(f"terrain.file: {what} {path} not found") from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise TerrainError(f"terrain.file: cannot read {what} {path} ({reason})") from None
    if stat.S_ISDIR(mode):
        raise TerrainError(f"terrain.file: {path} is a folder; give a {what}")
    if not stat.S_ISREG(mode):
        raise TerrainError(
            f"terrain.file: {path} is not a regular file (a device, FIFO or socket); give a {what}"
        )


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


#: Largest coordinate accepted (m from the terrain's origin): beyond the Earth's girth a
#: position is a unit error, and squared distances would overflow further on.
MAX_COORDINATE_M = 1e8


def check_terrain(terrain: Terrain) -> Terrain:
    """Check what a loader read: finite positions within range, positive finite lengths.

    Every loader's result goes through this, so that ``validate`` (which loads local
    terrains) accepts exactly what ``run`` can use.

    Raises
    ------
    TerrainError
        Naming the source, the node or edge and the bad value.
    """
    g = terrain.graph
    src = terrain.source or terrain.name
    if g.number_of_nodes() < 2:
        raise TerrainError(f"{src}: the terrain has {g.number_of_nodes()} node(s); at least 2")
    for n, d in g.nodes(data=True):
        x, y = d.get("x"), d.get("y")
        if not (_finite(x) and _finite(y)):
            raise TerrainError(
                f"{src}: node {n!r} has position ({x!r}, {y!r}); positions must be finite numbers"
            )
        if abs(x) > MAX_COORDINATE_M or abs(y) > MAX_COORDINATE_M:
            raise TerrainError(
                f"{src}: node {n!r} is at ({x:g}, {y:g}) m, farther than "
                f"{MAX_COORDINATE_M:g} m from the origin; coordinates must be in metres"
            )
    for u, v, d in g.edges(data=True):
        length = d.get("length_m")
        if not (_finite(length) and length > 0):
            raise TerrainError(
                f"{src}: edge {u!r}-{v!r} has length_m {length!r}; lengths must be positive "
                "finite metres"
            )
    if g.number_of_edges() == 0:
        raise TerrainError(f"{src}: the terrain has no edges")
    return terrain


def load_terrain(spec: TerrainSpec) -> Terrain:
    """Build the terrain that ``spec`` describes, and check it (:func:`check_terrain`).

    Parameters
    ----------
    spec : TerrainSpec
        The scenario's terrain section; ``spec.kind`` picks the loader.

    Returns
    -------
    Terrain

    Raises
    ------
    TerrainError
        The source cannot be read, is empty, holds bad values, or (for downloads) the
        network failed. A library error while reading a file is one of these too.
    """
    try:
        terrain = _load(spec)
    except MavsimError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, ArithmeticError, AttributeError) as exc:
        # a malformed file makes networkx, osmnx or pandas raise anything
        where = f"terrain.file: {spec.file}" if spec.file else f"terrain.kind: {spec.kind}"
        detail = " ".join(str(exc).split())[:200]
        raise TerrainError(f"{where}: cannot use it ({type(exc).__name__}: {detail})") from None
    return check_terrain(terrain)


def _load(spec: TerrainSpec) -> Terrain:
    from mavsim.terrain.sources import get_source

    try:
        source = get_source(spec.kind)
    except MavsimError as exc:
        raise TerrainError(str(exc)) from None
    return source.load(spec)


def save_graphml(terrain: Terrain, path: str | Path) -> None:
    """Write ``terrain`` as GraphML that :func:`load_terrain` reads back unchanged."""
    from mavsim.terrain.graphml import save_graphml as _save

    _save(terrain, path)


def _canonical(terrain: Terrain) -> dict[str, Any]:
    # Round to micrometres so that float noise from a file round trip does not change the
    # hash, while any real change of the geometry does.
    g = terrain.graph
    nodes = sorted(
        (str(n), round(float(d["x"]), 6), round(float(d["y"]), 6)) for n, d in g.nodes(data=True)
    )
    edges = sorted(
        (*sorted((str(u), str(v))), round(float(d["length_m"]), 6))
        for u, v, d in g.edges(data=True)
    )
    return {"nodes": nodes, "edges": edges, "landmark_flags": sorted(terrain.landmark_flags)}


def terrain_hash(terrain: Terrain) -> str:
    """SHA-256 of the terrain's geometry (node ids and positions, edges and lengths, flags).

    Names, sources, notes and tags do not enter the hash: two loads of the same network
    hash the same.
    """
    text = json.dumps(_canonical(terrain), separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
