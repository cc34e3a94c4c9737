"""GraphML terrains: graphs written by mavsim (:func:`save_graphml`) or by osmnx.

A mavsim file carries the graph attribute ``mavsim_terrain`` and stores the terrain as is
(node ``x``, ``y`` in metres, ``tags`` and ``line`` when present, edge ``length_m``, the
terrain's name, source, notes and landmark flags), so that ``load_graphml(save_graphml(t))``
gives the same terrain (same :func:`~mavsim.terrain.terrain_hash`).

An osmnx file (``osmnx.save_graphml``) is read with ``osmnx.load_graphml``; an unprojected
(lat/lon) graph is projected to its UTM zone, then converted like a downloaded network
(largest component, undirected, lengths in metres). It is not consolidated again. That
takes seconds for a city, so the result is kept by :mod:`mavsim.terrain.cache`, like an
OSM XML file's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.etree.ElementTree import ParseError

from mavsim.errors import TerrainError
from mavsim.terrain import Terrain, regular_file
from mavsim.terrain.source import TerrainSource, check_file_keys

if TYPE_CHECKING:
    import networkx as nx

    from mavsim.scenario import TerrainSpec

__all__ = ["SOURCE", "load_graphml", "save_graphml"]

FORMAT_VERSION = 1


def save_graphml(terrain: Terrain, path: str | Path) -> None:
    """Write ``terrain`` to ``path`` as GraphML (atomically: temporary file, then rename).

    Parameters
    ----------
    terrain : Terrain
    path : str or Path
    """
    import networkx as nx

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


def _json_attr(text: Any, path: Path, what: str, kind: type) -> Any:
    """A JSON-encoded attribute of the expected ``kind`` (dict or list), or a clear error."""
    try:
        value = json.loads(text)
    except (TypeError, ValueError):
        value = None
    if not isinstance(value, kind):
        shown = str(text)[:60]
        raise TerrainError(
            f"terrain.file: {path}: {what} is not a JSON {kind.__name__}: {shown!r}"
        )
    return value


def _number(value: Any, path: Path, what: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError):
        raise TerrainError(f"terrain.file: {path}: {what} is not a number: {value!r}") from None
    if not math.isfinite(out):
        raise TerrainError(f"terrain.file: {path}: {what} is {value!r}; give a finite number")
    return out


def _from_mavsim(g: nx.Graph, path: Path) -> Terrain:
    import networkx as nx

    t = nx.Graph()
    if g.graph.get("crs"):
        t.graph["crs"] = g.graph["crs"]
    for n, d in g.nodes(data=True):
        if "x" not in d or "y" not in d:
            raise TerrainError(f"terrain.file: {path}: node {n!r} has no x/y position")
        attrs: dict[str, Any] = {
            "x": _number(d["x"], path, f"node {n!r} x"),
            "y": _number(d["y"], path, f"node {n!r} y"),
        }
        tags = d.get("tags")
        attrs["tags"] = _json_attr(tags, path, f"node {n!r} tags", dict) if tags else {}
        if "line" in d:
            line = _number(d["line"], path, f"node {n!r} line")
            if not (line >= 0 and line.is_integer()):
                raise TerrainError(f"terrain.file: {path}: node {n!r} line must be >= 0")
            attrs["line"] = int(line)
        t.add_node(str(n), **attrs)
    for u, v, d in g.edges(data=True):
        if "length_m" not in d:
            raise TerrainError(f"terrain.file: {path}: edge {u!r}-{v!r} has no length_m")
        length = _number(d["length_m"], path, f"edge {u!r}-{v!r} length_m")
        if not length > 0:
            raise TerrainError(
                f"terrain.file: {path}: edge {u!r}-{v!r} has length_m {length:g}; lengths "
                "must be positive metres"
            )
        t.add_edge(str(u), str(v), length_m=length)
    notes = (
        *tuple(str(x) for x in _json_attr(g.graph.get("notes", "[]"), path, "notes", list)),
        f"read mavsim GraphML {path}",
    )
    flags = _json_attr(g.graph.get("landmark_flags", "[]"), path, "landmark_flags", list)
    return Terrain(
        name=str(g.graph.get("name") or path.stem),
        graph=t,
        landmark_flags=frozenset(str(f) for f in flags),
        source=str(g.graph.get("source") or path),
        notes=notes,
    )


def _from_osmnx(path: Path) -> Terrain:
    import networkx as nx
    import osmnx as ox

    from mavsim.terrain.osm import graph_to_terrain

    try:
        g = ox.load_graphml(path)
    except (ValueError, KeyError, TypeError, SyntaxError) as exc:
        raise TerrainError(
            f"{path}: not a GraphML file written by osmnx or mavsim ({type(exc).__name__}: {exc})"
        ) from None
    notes = [f"read osmnx GraphML {path.name}"]
    for n, d in g.nodes(data=True):
        if "x" not in d or "y" not in d:
            raise TerrainError(f"terrain.file: {path}: node {n!r} has no x/y position")
        _number(d["x"], path, f"node {n!r} x")
        _number(d["y"], path, f"node {n!r} y")
    for u, v, d in g.edges(data=True):
        if "length" in d and not _number(d["length"], path, f"edge {u!r}-{v!r} length") > 0:
            raise TerrainError(
                f"terrain.file: {path}: edge {u!r}-{v!r} has length {d['length']!r}; lengths "
                "must be positive metres"
            )
    try:
        projected = ox.projection.is_projected(g.graph.get("crs", "epsg:4326"))
    except Exception as exc:  # pyproj's CRSError: an unknown crs string
        raise TerrainError(
            f"terrain.file: {path}: unknown crs {g.graph.get('crs')!r} ({type(exc).__name__})"
        ) from None
    if not projected:
        from mavsim.terrain.osm import check_lat_lon

        check_lat_lon(g, str(path))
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
    import networkx as nx

    p = Path(path)
    regular_file(p, "GraphML file")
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


#: How far into a file mavsim's GraphML declares its ``mavsim_terrain`` key (networkx
#: writes the key declarations first).
_SNIFF_BYTES = 1 << 16


def _written_by_mavsim(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            return b'attr.name="mavsim_terrain"' in fh.read(_SNIFF_BYTES)
    except OSError:
        return False  # the loader says why


def _load(spec: TerrainSpec) -> Terrain:
    """Read ``spec.file``; an osmnx file's terrain through :mod:`mavsim.terrain.cache`.

    An osmnx file costs osmnx's loader, a projection and the conversion (3.7 s for a
    5,900-node city, 1 s of it importing osmnx); a mavsim file is the terrain itself and
    reads as fast as a cache entry (0.36 s), so it is not cached.
    """
    if not spec.file:
        raise TerrainError("terrain.kind is graphml but terrain.file is not set")
    path = Path(spec.file)
    regular_file(path, "GraphML file")
    if _written_by_mavsim(path):
        return load_graphml(path)
    from mavsim.terrain import check_terrain
    from mavsim.terrain.cache import cached_terrain

    return cached_terrain(spec, lambda: check_terrain(load_graphml(path)))


#: ``terrain.kind: graphml``: a GraphML file written by mavsim or osmnx.
SOURCE = TerrainSource(
    name="graphml",
    load=_load,
    is_local=lambda spec: True,
    check_keys=check_file_keys("graphml", "a .graphml file"),
    path_kind="file",
    suffixes=(".graphml",),
    path_text="a .graphml file",
    marks_landmarks=True,
)
