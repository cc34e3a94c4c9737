"""Terrains: undirected street graphs with node positions and edge lengths in metres.

A :class:`Terrain` comes from one of four sources (docs/model.md 3.1), chosen by
``TerrainSpec.kind``:

``grid``
    ``rows x cols`` nodes ``spacing_m`` apart (:mod:`mavsim.terrain.grid`).
``osm``
    An OpenStreetMap street network through osmnx (:mod:`mavsim.terrain.osm`).
``graphml``
    A graph written by osmnx or by :func:`save_graphml` (:mod:`mavsim.terrain.graphml`).
``legacy``
    The Java MAVSIM ``vertices.txt``/``edges.txt`` pair (:mod:`mavsim.terrain.legacy`).

Landmark selection and the landmark graph live in :mod:`mavsim.terrain.landmarks`.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import networkx as nx

from mavsim.errors import TerrainError

if TYPE_CHECKING:
    from pathlib import Path

    from mavsim.scenario import TerrainSpec

__all__ = [
    "Terrain",
    "load_terrain",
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


def load_terrain(spec: TerrainSpec) -> Terrain:
    """Build the terrain that ``spec`` describes.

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
        The source cannot be read, is empty, or (for downloads) the network failed.
    """
    kind = spec.kind
    if kind == "grid":
        from mavsim.terrain.grid import grid_terrain

        return grid_terrain(spec.rows, spec.cols, spec.spacing_m)
    if kind == "osm":
        from mavsim.terrain.osm import osm_terrain

        return osm_terrain(spec)
    if kind == "graphml":
        from mavsim.terrain.graphml import load_graphml

        if not spec.file:
            raise TerrainError("terrain.kind is graphml but terrain.file is not set")
        return load_graphml(spec.file)
    if kind == "legacy":
        from mavsim.terrain.legacy import load_legacy

        if not spec.file:
            raise TerrainError(
                "terrain.kind is legacy but terrain.file (a folder with "
                "vertices.txt and edges.txt) is not set"
            )
        return load_legacy(spec.file)
    raise TerrainError(f"terrain.kind: unknown kind {kind!r}; allowed: grid, osm, graphml, legacy")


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
