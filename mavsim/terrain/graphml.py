"""GraphML terrains: graphs written by mavsim (:func:`save_graphml`) or by osmnx.

A mavsim file carries the graph attribute ``mavsim_terrain`` and stores the terrain as is
(node ``x``, ``y`` in metres, ``tags`` and ``line`` when present, edge ``length_m``, the
terrain's name, source, notes and landmark flags), so that ``load_graphml(save_graphml(t))``
gives the same terrain (same :func:`~mavsim.terrain.terrain_hash`).

An osmnx file (``osmnx.save_graphml``) is read with ``osmnx.load_graphml``; an unprojected
(lat/lon) graph is projected to its UTM zone, then converted like a downloaded network
(largest component, undirected, lengths in metres). It is not consolidated again.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import ParseError

import networkx as nx

from mavsim.errors import TerrainError
from mavsim.terrain import Terrain

__all__ = ["load_graphml", "save_graphml"]

FORMAT_VERSION = 1


def save_graphml(terrain: Terrain, path: str | Path) -> None:
    """Write ``terrain`` to ``path`` as GraphML (atomically: temporary file, then rename).

    Parameters
    ----------
    terrain : Terrain
    path : str or Path
    """
    out = nx.Graph()
    out.graph.update(
        mavsim_terrain=FORMAT_VERSION,
        name=terrain.name,
        source=terrain.source,
        notes=json.dumps(list(terrain.notes)),
        landmark_flags=json.dumps(sorted(terrain.landmark_flags)),
    )
    if terrain.graph.graph.get("crs"):
        out.graph["crs"] = str(terrain.graph.graph["crs"])
    for n, d in terrain.graph.nodes(data=True):
        attrs: dict[str, Any] = {"x": float(d["x"]), "y": float(d["y"])}
        if d.get("tags"):
            attrs["tags"] = json.dumps(d["tags"], sort_keys=True)
        if "line" in d:
            attrs["line"] = int(d["line"])
        out.add_node(str(n), **attrs)
    for u, v, d in terrain.graph.edges(data=True):
        out.add_edge(str(u), str(v), length_m=float(d["length_m"]))
    target = Path(path)
    tmp = target.with_name(target.name + ".tmp")
    try:
        nx.write_graphml(out, tmp)
        tmp.replace(target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise TerrainError(f"cannot write {target}: {exc.strerror or exc}") from None


def _from_mavsim(g: nx.Graph, path: Path) -> Terrain:
    t = nx.Graph()
    if g.graph.get("crs"):
        t.graph["crs"] = g.graph["crs"]
    for n, d in g.nodes(data=True):
        try:
            attrs: dict[str, Any] = {"x": float(d["x"]), "y": float(d["y"])}
        except KeyError:
            raise TerrainError(f"{path}: node {n!r} has no x/y position") from None
        attrs["tags"] = json.loads(d["tags"]) if d.get("tags") else {}
        if "line" in d:
            attrs["line"] = int(d["line"])
        t.add_node(str(n), **attrs)
    for u, v, d in g.edges(data=True):
        if "length_m" not in d:
            raise TerrainError(f"{path}: edge {u!r}-{v!r} has no length_m")
        t.add_edge(str(u), str(v), length_m=float(d["length_m"]))
    notes = (*tuple(json.loads(g.graph.get("notes", "[]"))), f"read mavsim GraphML {path}")
    return Terrain(
        name=str(g.graph.get("name") or path.stem),
        graph=t,
        landmark_flags=frozenset(json.loads(g.graph.get("landmark_flags", "[]"))),
        source=str(g.graph.get("source") or path),
        notes=notes,
    )


def _from_osmnx(path: Path) -> Terrain:
    import osmnx as ox

    from mavsim.terrain.osm import graph_to_terrain

    try:
        g = ox.load_graphml(path)
    except (ValueError, KeyError, TypeError) as exc:
        raise TerrainError(
            f"{path}: not a GraphML file written by osmnx or mavsim ({type(exc).__name__}: {exc})"
        ) from None
    notes = [f"read osmnx GraphML {path.name}"]
    if not ox.projection.is_projected(g.graph.get("crs", "epsg:4326")):
        g = ox.project_graph(g)
        notes.append(f"projected to {g.graph['crs']}")
    comps = sorted(nx.weakly_connected_components(g), key=len, reverse=True)
    if len(comps) > 1:
        g.remove_nodes_from([n for c in comps[1:] for n in c])
        notes.append(
            f"dropped {sum(len(c) for c in comps[1:])} nodes outside the largest component"
        )
    return graph_to_terrain(g, name=path.stem, source=str(path), notes=notes)


def load_graphml(path: str | Path) -> Terrain:
    """Read a GraphML terrain written by :func:`save_graphml` or by osmnx.

    Raises
    ------
    TerrainError
        Missing or malformed file, or a graph from another tool.
    """
    p = Path(path)
    if not p.is_file():
        raise TerrainError(f"terrain.file: GraphML file {p} not found")
    try:
        g = nx.read_graphml(p)
    except (ParseError, nx.NetworkXError, OSError, ValueError, KeyError) as exc:
        raise TerrainError(f"terrain.file: cannot read GraphML {p}: {exc}") from None
    if "mavsim_terrain" in g.graph:
        return _from_mavsim(g, p)
    if "crs" in g.graph:
        return _from_osmnx(p)
    raise TerrainError(
        f"terrain.file: {p} was not written by osmnx (no crs) or by mavsim; "
        "save terrains with mavsim.terrain.save_graphml or osmnx.save_graphml"
    )
