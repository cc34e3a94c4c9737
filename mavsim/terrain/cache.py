"""The cache of terrains built by osmnx from local files (docs/model.md 3.1).

Building a city's terrain from its ``.osm`` file (osmnx's parser, simplification,
projection, consolidation) takes tens of seconds and always gives the same result, so the
result is kept in ``cache_dir()/terrains`` (``$MAVSIM_CACHE_DIR``) and later loads of the
same file (another ``mavsim run``, a sweep's workers, ``show``, ``replay``) read it back.
GraphML written by osmnx is cached too (osmnx's loader, projection and conversion take
seconds); mavsim's own GraphML and legacy folders are read as fast as an entry and are not.
Downloads are not: osmnx caches their answers, and the pipeline after them runs again.

The key is content-addressed: the SHA-256 of the file's bytes (never its time or size)
together with the canonical JSON of the whole ``TerrainSpec``, the versions of mavsim and
of the libraries in :data:`LIBRARIES` (osmnx, networkx, ...), the source of the loaders
(:data:`CODE`) and :data:`FORMAT_VERSION`. An entry is gzipped JSON (no pickle: a
cache file cannot run code) holding the terrain as built: its name, source, notes and
graph attributes, the nodes in their order with their attributes, and the edges in an
order that rebuilds every node's adjacency in the same order, so a hit is the same
:class:`~mavsim.terrain.Terrain` as a fresh load (landmark selection and searches see
the same graph). An entry is written only when decoding it gives that same terrain back.

Entries are written atomically (two workers writing one key both write the same bytes);
a damaged, truncated or foreign entry is ignored and rebuilt; a folder that cannot be
read or written means no caching, never an error. The folder holds at most
:data:`MAX_BYTES`: after a write the least recently used entries go first (a hit
refreshes an entry's time). ``MAVSIM_TERRAIN_CACHE=off`` turns the cache off.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import gzip
import hashlib
import json
import os
import time
import zlib
from collections import deque
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.errors import InputError, TerrainError
from mavsim.terrain import Terrain, check_terrain

if TYPE_CHECKING:
    import networkx as nx

    from mavsim.scenario import TerrainSpec

__all__ = [
    "CACHE_ENV",
    "CACHE_MODES",
    "MAX_BYTES",
    "cache_enabled",
    "cache_key",
    "cached_terrain",
    "snapshot",
    "terrain_cache_dir",
]

#: The environment variable that turns the cache on or off.
CACHE_ENV = "MAVSIM_TERRAIN_CACHE"
#: Its values; the first is the default.
CACHE_MODES: tuple[str, ...] = ("on", "off")
#: The entry format; a new one makes older entries misses.
FORMAT = "mavsim-terrain-cache"
FORMAT_VERSION = 1
#: The libraries whose versions enter the key: osmnx and what its pipeline computes with
#: (graphs, projection, geometry of the consolidation).
LIBRARIES = ("osmnx", "networkx", "pyproj", "shapely", "geopandas")
#: The modules (in this package) whose source enters the key.
CODE = ("__init__.py", "osm.py", "graphml.py", "cache.py")
#: The bound of the folder (bytes). A 95,000-node city's entry is about 1 MB, so this
#: keeps hundreds of cities, while a folder left to grow over years of edited extracts
#: (each edit is a new key) cannot fill a disk.
MAX_BYTES = 256 * 2**20
#: The suffix of an entry.
SUFFIX = ".json.gz"
#: Temporary files older than this (s) are left by a killed writer and removed.
STALE_TMP_S = 3600.0

_CHUNK = 1 << 20
#: What reading a damaged, truncated or foreign entry raises.
_DAMAGED: tuple[type[Exception], ...] = (
    *(OSError, EOFError, zlib.error, UnicodeDecodeError, ValueError, TypeError, KeyError),
    *(IndexError, AttributeError, TerrainError),
)


def cache_enabled() -> bool:
    """Whether the cache is on (``$MAVSIM_TERRAIN_CACHE``, default ``on``).

    Raises
    ------
    InputError
        For a value other than ``on`` or ``off``.
    """
    mode = os.environ.get(CACHE_ENV, CACHE_MODES[0])
    if mode not in CACHE_MODES:
        raise InputError(f"{CACHE_ENV}: unknown value {mode!r}; allowed: {', '.join(CACHE_MODES)}")
    return mode == "on"


def terrain_cache_dir() -> Path:
    """The cache's folder: ``terrains`` in :func:`mavsim.terrain.osm.cache_dir`."""
    from mavsim.terrain.osm import cache_dir

    return cache_dir() / "terrains"


@functools.cache
def _code_hash() -> str:
    """SHA-256 of the loaders' source: an edited loader (same version, e.g. an editable
    install between two commits) is not served the terrains of the old one."""
    h = hashlib.sha256()
    for name in CODE:
        try:
            h.update((Path(__file__).parent / name).read_bytes())
        except OSError:
            h.update(name.encode())
    return h.hexdigest()


def _version(package: str) -> str:
    try:
        return version(package)
    except PackageNotFoundError:
        return "none"


def cache_key(spec: TerrainSpec) -> str | None:
    """The entry's key for ``spec`` (hex SHA-256), or ``None`` when the file cannot be read.

    Parameters
    ----------
    spec : TerrainSpec
        An osm terrain with ``file`` set.
    """
    from mavsim import __version__

    assert spec.file is not None
    head = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "mavsim": __version__,
        "code": _code_hash(),
        **{package: _version(package) for package in LIBRARIES},
        "spec": dataclasses.asdict(spec),
    }
    h = hashlib.sha256(json.dumps(head, sort_keys=True, default=str).encode())
    h.update(b"\0")
    try:
        with open(spec.file, "rb") as fh:
            while chunk := fh.read(_CHUNK):
                h.update(chunk)
    except OSError:
        return None
    return h.hexdigest()


def _insertion_order(g: nx.Graph) -> list[tuple[Any, Any]]:
    """The edges in an order whose insertion gives every node's adjacency in ``g``'s order.

    Each node's neighbours are in the order its edges were added, so the order wanted is a
    topological order of "precedes in some endpoint's adjacency" (Kahn's algorithm); the
    order in which ``g`` was built is one, so it exists.
    """
    adj = {u: list(g.adj[u]) for u in g}
    at = dict.fromkeys(g, 0)  # per node: how many of its edges are placed
    waiting: dict[frozenset[Any], int] = {}  # an edge: endpoints where it is not yet next
    for u, nbrs in adj.items():
        for i, v in enumerate(nbrs):
            if i:
                e = frozenset((u, v))
                waiting[e] = waiting.get(e, 0) + 1
    ready = deque(
        (u, nbrs[0]) for u, nbrs in adj.items() if nbrs and frozenset((u, nbrs[0])) not in waiting
    )
    done: set[frozenset[Any]] = set()
    order: list[tuple[Any, Any]] = []
    while ready:
        u, v = ready.popleft()
        e = frozenset((u, v))
        if e in done:
            continue
        done.add(e)
        order.append((u, v))
        for w in e:
            at[w] += 1
            if at[w] < len(adj[w]):
                nxt = frozenset((w, adj[w][at[w]]))
                waiting[nxt] -= 1
                if waiting[nxt] == 0:
                    ready.append((w, adj[w][at[w]]))
    return order


def _encode(terrain: Terrain, key: str) -> dict[str, Any]:
    g = terrain.graph
    index = {n: i for i, n in enumerate(g)}
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "key": key,
        "name": terrain.name,
        "source": terrain.source,
        "notes": list(terrain.notes),
        "landmark_flags": sorted(terrain.landmark_flags),
        "graph": dict(g.graph),
        "nodes": [[n, d] for n, d in g.nodes(data=True)],
        "edges": [[index[u], index[v], g.edges[u, v]] for u, v in _insertion_order(g)],
    }


def _decode(doc: Any, key: str) -> Terrain | None:
    """The terrain of an entry, or ``None`` for an entry of another key or format."""
    import networkx as nx

    if not (
        isinstance(doc, dict)
        and doc.get("format") == FORMAT
        and doc.get("format_version") == FORMAT_VERSION
        and doc.get("key") == key
    ):
        return None
    # the one tuple among the graph attributes (origin_xy) comes back from JSON as a list
    attrs = {k: tuple(v) if isinstance(v, list) else v for k, v in doc["graph"].items()}
    g = nx.Graph(**attrs)
    ids = [str(n) for n, _ in doc["nodes"]]
    g.add_nodes_from(zip(ids, (dict(d) for _, d in doc["nodes"]), strict=True))
    g.add_edges_from((ids[u], ids[v], dict(d)) for u, v, d in doc["edges"])
    if g.number_of_nodes() != len(ids) or g.number_of_edges() != len(doc["edges"]):
        return None
    return Terrain(
        name=str(doc["name"]),
        graph=g,
        landmark_flags=frozenset(str(f) for f in doc["landmark_flags"]),
        source=str(doc["source"]),
        notes=tuple(str(n) for n in doc["notes"]),
    )


def snapshot(terrain: Terrain) -> str:
    """Everything a terrain holds, in order, as text: equal texts, equal terrains.

    Node order, each node's adjacency order, attribute order and types (``repr`` tells
    ``1`` from ``1.0`` and a list from a tuple) all count.
    """
    g = terrain.graph
    return repr(
        (
            terrain.name,
            terrain.source,
            terrain.notes,
            sorted(terrain.landmark_flags),
            list(g.graph.items()),
            list(g.nodes(data=True)),
            [(u, list(g.adj[u].items())) for u in g],
        )
    )


def _read(path: Path, key: str) -> Terrain | None:
    try:
        with gzip.open(path, "rt", encoding="utf-8") as fh:
            terrain = _decode(json.load(fh), key)
        if terrain is None:
            return None
        check_terrain(terrain)
    except _DAMAGED:
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # least recently used goes first when the folder is pruned
    return terrain


def _write(terrain: Terrain, key: str, path: Path) -> None:
    """Write the entry if it decodes to ``terrain`` itself; a failure only skips caching."""
    from mavsim._atomic import atomic_path

    doc = _encode(terrain, key)
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
    back = _decode(json.loads(text), key)
    if back is None or snapshot(back) != snapshot(terrain):
        return  # something JSON cannot carry exactly: not cached, never a different terrain
    with contextlib.suppress(OSError):  # an unwritable folder: no caching
        with atomic_path(path) as tmp:
            tmp.write_bytes(gzip.compress(text.encode("utf-8"), compresslevel=6, mtime=0))
        _prune(path.parent, keep=path)


def _prune(folder: Path, keep: Path) -> None:
    """Remove the least recently used entries until the folder holds :data:`MAX_BYTES`."""
    entries: list[tuple[float, int, Path]] = []
    now = time.time()
    for p in folder.iterdir():
        try:
            st = p.stat()
        except OSError:
            continue
        if p.name.startswith(".") and now - st.st_mtime > STALE_TMP_S:
            p.unlink(missing_ok=True)  # left by a writer that was killed
        elif p.name.endswith(SUFFIX) and p != keep:
            entries.append((st.st_mtime, st.st_size, p))
    try:
        total = keep.stat().st_size + sum(size for _, size, _ in entries)
    except OSError:
        return
    for _, size, p in sorted(entries):
        if total <= MAX_BYTES:
            break
        try:
            p.unlink(missing_ok=True)
        except OSError:
            continue
        total -= size


def cached_terrain(spec: TerrainSpec, build: Callable[[], Terrain]) -> Terrain:
    """The terrain of ``spec`` from the cache, or ``build()`` (then cached).

    Parameters
    ----------
    spec : TerrainSpec
        An osm terrain with ``file`` set.
    build : callable
        Builds and checks the terrain; its errors propagate and nothing is cached.

    Raises
    ------
    InputError
        ``$MAVSIM_TERRAIN_CACHE`` is neither ``on`` nor ``off``.
    """
    if not cache_enabled():
        return build()
    key = cache_key(spec)
    if key is None:
        return build()  # the file cannot be read: the loader says why
    path = terrain_cache_dir() / f"{key}{SUFFIX}"
    terrain = _read(path, key)
    if terrain is not None:
        return terrain
    terrain = build()
    _write(terrain, key, path)
    return terrain
