"""OpenStreetMap street networks through osmnx 2.x.

Sources (``TerrainSpec``): ``place`` (a name for the Nominatim geocoder), ``bbox``
``(west, south, east, north)``, ``point`` ``(lat, lon)`` with ``dist_m``, or ``file``
(a local ``.osm`` / ``.osm.bz2`` XML extract, read with ``osmnx.graph_from_xml``).

Pipeline (the same for every source): keep the edges of ``highway`` ways only, take the
largest connected component, simplify (nodes with a ``highway`` tag, e.g. crossings and
traffic signals, are kept as nodes so that they can be landmarks), project to the local
UTM zone, consolidate intersections closer than ``consolidate_m`` (dead ends kept), and
convert to an undirected :class:`~mavsim.terrain.Terrain` with ``x``, ``y`` in metres from
the south-west corner of the network and ``length_m`` on the edges. Node ids are OSM node
ids (the smallest one for a consolidated cluster) as strings; node ``tags`` keep the
``highway``, ``junction``, ``railway`` and ``ref`` values (a list after a merge).

Downloads go through osmnx's cache in ``$MAVSIM_CACHE_DIR`` (default: the user cache
folder, ``~/.cache/mavsim/osmnx``), so a second run works offline. A whole download has a
deadline of ``$MAVSIM_OSM_TIMEOUT_S`` seconds (default 60), and each read a timeout of 6 s
(or the deadline, if shorter): a server that trickles one byte every few seconds is cut at
the deadline, and no network means a :class:`~mavsim.errors.TerrainError` within 10 s.
osmnx's rate-limit pause and its 55 s retries are disabled. On a terminal the wait is
shown. ``$MAVSIM_OVERPASS_URL`` and ``$MAVSIM_NOMINATIM_URL`` replace the endpoints.
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import re
import socket
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import urlsplit

from mavsim.errors import TerrainError
from mavsim.terrain import Terrain, regular_file
from mavsim.terrain.source import At, Sound, TerrainSource, keys_set

if TYPE_CHECKING:
    from mavsim.scenario import TerrainSpec

__all__ = ["SOURCE", "cache_dir", "graph_to_terrain", "osm_terrain"]

#: Node tags kept in ``Terrain`` node ``tags`` (osmnx's ``useful_tags_node``).
NODE_TAGS = ("highway", "junction", "railway", "ref")
#: Deadline of a whole download (s), unless $MAVSIM_OSM_TIMEOUT_S.
DEFAULT_TIMEOUT_S = 60.0
#: Timeout of one read (s): a silent server fails fast.
READ_TIMEOUT_S = 6.0


def cache_dir() -> Path:
    """The folder of osmnx's HTTP cache: ``$MAVSIM_CACHE_DIR`` or the user cache folder."""
    env = os.environ.get("MAVSIM_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "mavsim" / "osmnx"


def _timeout_s() -> float:
    text = os.environ.get("MAVSIM_OSM_TIMEOUT_S", "")
    try:
        value = float(text) if text else DEFAULT_TIMEOUT_S
    except ValueError:
        raise TerrainError(
            f"MAVSIM_OSM_TIMEOUT_S must be a number of seconds; got {text!r}"
        ) from None
    if not value > 0:
        raise TerrainError(f"MAVSIM_OSM_TIMEOUT_S must be positive; got {text!r}")
    return value


class _ServerBusyError(OSError):
    """Overpass or Nominatim answered 429/504 (osmnx would sleep 55 s and retry)."""


def _refuse_busy(response: Any, *args: Any, **kwargs: Any) -> None:
    if response.status_code in (429, 504):
        raise _ServerBusyError(f"{response.url} answered {response.status_code} {response.reason}")


@contextlib.contextmanager
def _osmnx_settings(way_tags: Sequence[str] = ()) -> Iterator[Any]:
    """osmnx configured to fail fast and cache in :func:`cache_dir`; restored afterwards.

    ``way_tags`` are added to osmnx's ``useful_tags_way`` so that edges carry them.
    """
    import osmnx as ox

    s = ox.settings
    timeout = min(_timeout_s(), READ_TIMEOUT_S)
    wanted: dict[str, Any] = {
        "useful_tags_way": list(dict.fromkeys([*s.useful_tags_way, *way_tags])),
        "cache_folder": str(cache_dir()),
        "use_cache": True,
        "requests_timeout": timeout,
        # the server-side query timeout stays generous; only the client waits briefly
        "overpass_settings": "[out:json][timeout:180]{maxsize}",
        "overpass_rate_limit": False,
        "doh_url_template": None,
        "requests_kwargs": {"hooks": {"response": [_refuse_busy]}},
        "log_console": False,
    }
    if os.environ.get("MAVSIM_OVERPASS_URL"):
        wanted["overpass_url"] = os.environ["MAVSIM_OVERPASS_URL"]
    if os.environ.get("MAVSIM_NOMINATIM_URL"):
        wanted["nominatim_url"] = os.environ["MAVSIM_NOMINATIM_URL"]
    saved = {k: getattr(s, k) for k in wanted}
    for k, v in wanted.items():
        setattr(s, k, v)
    try:
        yield ox
    finally:
        for k, v in saved.items():
            setattr(s, k, v)


def _resolve(url: str, deadline_s: float) -> None:
    """Resolve the URL's host within ``deadline_s`` (a dead resolver can block 20 s+)."""
    host = urlsplit(url).hostname or ""
    try:
        ipaddress.ip_address(host)
        return
    except ValueError:
        pass
    outcome: list[BaseException | None] = []

    def work() -> None:
        try:
            socket.getaddrinfo(host, None)
            outcome.append(None)
        except OSError as exc:
            outcome.append(exc)

    worker = threading.Thread(target=work, daemon=True)
    worker.start()
    worker.join(deadline_s)
    if not outcome:
        raise OSError(f"could not resolve {host!r} within {deadline_s:g} s")
    if outcome[0] is not None:
        raise OSError(f"could not resolve {host!r}: {outcome[0]}")


def _describe(spec: TerrainSpec) -> str:
    if spec.place:
        return f"place {spec.place!r}"
    if spec.bbox:
        return "bbox [{}, {}, {}, {}]".format(*spec.bbox)
    if spec.point:
        return f"point [{spec.point[0]}, {spec.point[1]}] within {spec.dist_m:g} m"
    return "nothing"


def _download(spec: TerrainSpec, way_tags: Sequence[str] = ()) -> tuple[Any, str]:
    """The raw (unsimplified, all components) MultiDiGraph for a place/bbox/point."""
    import requests
    from osmnx._errors import InsufficientResponseError

    if not (spec.place or spec.bbox or spec.point):
        raise TerrainError(
            "terrain.kind is osm but none of terrain.place, terrain.bbox, terrain.point or "
            "terrain.file is set"
        )
    if spec.bbox:
        west, south, east, north = (float(v) for v in spec.bbox)
        if not (west < east and -90 <= south < north <= 90):
            raise TerrainError(
                f"terrain.bbox {list(spec.bbox)} must be [west, south, east, north] in "
                "degrees with west < east and south < north"
            )
    what = _describe(spec)
    started = time.monotonic()
    with _osmnx_settings(way_tags) as ox:
        kw: dict[str, Any] = {
            "network_type": spec.network_type,
            "simplify": False,
            "retain_all": True,
        }
        deadline_s = _timeout_s()

        def fetch() -> Any:
            if spec.place:
                _resolve(ox.settings.nominatim_url, 3.0)
            _resolve(ox.settings.overpass_url, 3.0)
            if spec.place:
                return ox.graph_from_place(spec.place, **kw)
            if spec.bbox:
                return ox.graph_from_bbox(tuple(float(v) for v in spec.bbox), **kw)
            assert spec.point is not None  # checked above
            lat, lon = (float(v) for v in spec.point)
            return ox.graph_from_point((lat, lon), float(spec.dist_m), **kw)

        try:
            g = _within_deadline(fetch, deadline_s, f"downloading {what}")
        except (InsufficientResponseError, TypeError, KeyError) as exc:
            # the servers answered, but with no streets or no polygon for the place
            raise TerrainError(
                f"OpenStreetMap has no usable street network for {what}: "
                f"{type(exc).__name__}: {exc}. Check the place name or the area, or pass a "
                "local OSM XML file as terrain.file",
                hint_keys=("terrain.file",),
            ) from None
        except (OSError, requests.RequestException, ValueError) as exc:
            waited = time.monotonic() - started
            raise TerrainError(
                f"cannot download the OpenStreetMap network for {what} "
                f"({type(exc).__name__}: {exc}; after {waited:.1f} s). Without network, "
                "pass a local OSM XML file as terrain.file; "
                f"downloads are cached in {cache_dir()} (MAVSIM_CACHE_DIR), and "
                "MAVSIM_OSM_TIMEOUT_S sets how long to wait",
                hint_keys=("terrain.file",),
            ) from None
    check_lat_lon(g, what)
    return g, what


def _within_deadline(work: Callable[[], Any], deadline_s: float, label: str) -> Any:
    """Run ``work`` in a thread and wait at most ``deadline_s`` for it (progress on a tty).

    A per-read timeout does not bound a server that sends a byte every few seconds; the
    thread is a daemon, so a download cut at the deadline does not keep the process alive.

    Raises
    ------
    TimeoutError
        When the deadline passes (an ``OSError``: reported like a network failure).
    """
    from mavsim.progress import Progress

    outcome: list[tuple[bool, Any]] = []

    def run() -> None:
        try:
            outcome.append((True, work()))
        except BaseException as exc:  # handed to the caller's thread
            outcome.append((False, exc))

    worker = threading.Thread(target=run, daemon=True, name="mavsim-osm-download")
    started = time.monotonic()
    worker.start()
    bar = Progress(max(round(deadline_s), 1), "s", stream=None)
    bar.info = label
    try:
        while worker.is_alive():
            left = deadline_s - (time.monotonic() - started)
            if left <= 0:
                raise TimeoutError(f"no complete answer within the deadline of {deadline_s:g} s")
            worker.join(min(0.5, left))
            bar.update(round(time.monotonic() - started) - bar.done)
    finally:
        bar.close()
    ok, value = outcome[0]
    if not ok:
        raise value
    return value


def check_lat_lon(g: Any, source: str) -> None:
    """Refuse an unprojected graph with a node outside lat [-90, 90], lon [-180, 180].

    osmnx projects such a node to infinity (an extent of "inf m", NaN energies).
    """
    for n, d in g.nodes(data=True):
        lon, lat = d.get("x"), d.get("y")
        try:
            lon_f, lat_f = float(lon), float(lat)
        except (TypeError, ValueError):
            raise TerrainError(
                f"{source}: node {n} has lat={lat!r}, lon={lon!r}; not numbers"
            ) from None
        if not (-90.0 <= lat_f <= 90.0 and -180.0 <= lon_f <= 180.0):
            raise TerrainError(
                f"{source}: node {n} has lat={lat!r}, lon={lon!r}; allowed: lat in "
                "[-90, 90] and lon in [-180, 180] degrees"
            )


_CLAUSE = re.compile(r'\["([^"]+)"(?:(!?~)"([^"]*)")?\]')


def network_clauses(network_type: str) -> list[tuple[str, str, str]]:
    """osmnx's Overpass filter for ``network_type`` as ``(key, op, regex)`` clauses.

    ``op`` is ``""`` (the key must be present), ``"~"`` (its value matches) or ``"!~"``
    (it is absent or its value does not match), as in Overpass QL. Applying these to a
    local XML file keeps the same ways that a download of that network type would.
    """
    from osmnx import _overpass

    try:
        text = _overpass._get_network_filter(network_type)
    except (AttributeError, ValueError):  # another osmnx: keep every highway way
        return [("highway", "", "")]
    return [(k, op, rx) for k, op, rx in _CLAUSE.findall(text)]


def _tag_values(value: Any) -> tuple[str, ...]:
    """A way tag's values as the filter reads them (osmnx gives a list for merged ways)."""
    if isinstance(value, list):
        return tuple(str(v) for v in value)
    return () if value is None else (str(value),)


def _passes(data: dict[str, Any], clauses: Sequence[tuple[str, str, str]]) -> bool:
    return _values_pass(tuple(_tag_values(data.get(key)) for key, _, _ in clauses), clauses)


def _values_pass(
    tag_values: tuple[tuple[str, ...], ...], clauses: Sequence[tuple[str, str, str]]
) -> bool:
    for values, (_, op, rx) in zip(tag_values, clauses, strict=True):
        if op == "":
            if not values:
                return False
        elif op == "~":
            if not any(re.search(rx, v) for v in values):
                return False
        elif any(re.search(rx, v) for v in values):  # "!~"
            return False
    return True


def _read_xml(path: str, way_tags: Sequence[str] = ()) -> Any:
    from xml.etree.ElementTree import ParseError

    p = Path(path)
    regular_file(p, "OSM XML file")
    with _osmnx_settings(way_tags) as ox:
        try:
            g = ox.graph_from_xml(p, simplify=False, retain_all=True)
        except (ParseError, OSError, EOFError, ValueError, KeyError, TypeError) as exc:
            raise TerrainError(
                f"terrain.file: cannot read OSM XML {p}: {type(exc).__name__}: {exc}"
            ) from None
    check_lat_lon(g, f"terrain.file: {p}")
    return g


def _highway_only(g: Any, notes: list[str], network_type: str) -> Any:
    """Drop edges outside the network type's highways, nodes left alone, minor components."""
    clauses = network_clauses(network_type)
    # a city has a few hundred distinct tag combinations for ~10^5 edges: each is matched
    # against the regexes once
    verdicts: dict[tuple[tuple[str, ...], ...], bool] = {}
    drop = []
    for u, v, k, d in g.edges(keys=True, data=True):
        tag_values = tuple(_tag_values(d.get(key)) for key, _, _ in clauses)
        ok = verdicts.get(tag_values)
        if ok is None:
            ok = verdicts[tag_values] = _values_pass(tag_values, clauses)
        if not ok:
            drop.append((u, v, k))
    g.remove_edges_from(drop)
    lonely = [n for n in g.nodes if g.degree(n) == 0]
    g.remove_nodes_from(lonely)
    if drop or lonely:
        notes.append(
            f"kept highway ways of network type {network_type} only: dropped {len(drop)} "
            f"edges of other ways and {len(lonely)} nodes that lie on no kept way"
        )
    if g.number_of_nodes() == 0:
        raise TerrainError("no highway ways in the OpenStreetMap data")
    import networkx as nx

    comps = sorted(nx.weakly_connected_components(g), key=len, reverse=True)
    if len(comps) > 1:
        dropped = sum(len(c) for c in comps[1:])
        g.remove_nodes_from(n for c in comps[1:] for n in c)
        notes.append(
            f"dropped {dropped} nodes outside the largest component "
            f"({len(comps) - 1} smaller components)"
        )
    return g


def _node_id(attrs: dict[str, Any], fallback: Any) -> str:
    orig = attrs.get("osmid_original", attrs.get("osmid", fallback))
    if isinstance(orig, (list, tuple)):
        orig = min(orig)
    if isinstance(orig, str) and orig.startswith("["):  # a list read back from GraphML
        orig = min(int(v) for v in orig.strip("[]").split(",") if v.strip())
    return str(orig)


def _street_name(value: Any) -> str:
    """An OSM way's ``name`` as one string (osmnx gives a list for merged ways)."""
    if isinstance(value, str):
        return value.strip()
    if isinstance(value, list | tuple):
        return " / ".join(sorted({v.strip() for v in value if isinstance(v, str) and v.strip()}))
    return ""


def graph_to_terrain(g: Any, *, name: str, source: str, notes: list[str]) -> Terrain:
    """Convert a projected osmnx MultiDiGraph to an undirected :class:`Terrain`.

    Positions are shifted so that the network's south-west corner is at (0, 0); the
    graph attributes ``crs`` and ``origin_xy`` say where that is.
    """
    if g.number_of_nodes() == 0:
        raise TerrainError(f"{source}: the street network is empty")
    ids = {n: _node_id(d, n) for n, d in g.nodes(data=True)}
    if len(set(ids.values())) != len(ids):  # never expected; keep ids unique regardless
        ids = {n: str(n) for n in g.nodes}
    x0 = min(float(d["x"]) for _, d in g.nodes(data=True))
    y0 = min(float(d["y"]) for _, d in g.nodes(data=True))
    import networkx as nx

    t = nx.Graph(crs=str(g.graph.get("crs", "")), origin_xy=(x0, y0))
    for n, d in g.nodes(data=True):
        tags = {k: d[k] for k in NODE_TAGS if _present(d.get(k))}
        t.add_node(ids[n], x=float(d["x"]) - x0, y=float(d["y"]) - y0, tags=tags)
    loops = 0
    for u, v, d in g.edges(data=True):
        a, b = ids[u], ids[v]
        if a == b:
            loops += 1
            continue
        length = float(d.get("length", 0.0))
        if not length > 0:
            xa, ya, xb, yb = t.nodes[a]["x"], t.nodes[a]["y"], t.nodes[b]["x"], t.nodes[b]["y"]
            length = max(((xa - xb) ** 2 + (ya - yb) ** 2) ** 0.5, 1e-3)
        if not t.has_edge(a, b) or length < t.edges[a, b]["length_m"]:
            t.add_edge(a, b, length_m=length)
            street = _street_name(d.get("name"))
            if street:  # for readable landmark names in replays; not in the terrain hash
                t.edges[a, b]["name"] = street
    if loops:
        notes.append(f"dropped {loops} self-loop edges")
    notes.append(
        f"{t.number_of_nodes()} nodes and {t.number_of_edges()} undirected edges "
        f"in {t.graph['crs'] or 'a metric CRS'}"
    )
    return Terrain(name=name, graph=t, source=source, notes=tuple(notes))


def _present(value: Any) -> bool:
    if value is None:
        return False
    try:
        return not (isinstance(value, float) and value != value)  # NaN from pandas
    except TypeError:
        return True


def process_osm_graph(
    g: Any,
    *,
    consolidate_m: float,
    name: str,
    source: str,
    notes: list[str],
    network_type: str = "all",
) -> Terrain:
    """Highway filter, largest component, simplification, projection and consolidation."""
    import osmnx as ox

    from mavsim.progress import stage_progress

    # osmnx's stages report nothing while they work: the bar counts the stages done
    bar = stage_progress(
        5, "stages", f"{name}: highway filter", worth=g.number_of_nodes() > 50_000
    )
    try:
        g = _highway_only(g, notes, network_type)
        bar.update(info=f"{name}: simplifying")
        before = g.number_of_nodes()
        g = ox.simplify_graph(g, node_attrs_include=["highway"])
        if g.number_of_nodes() < before:
            notes.append(
                f"simplified: {before} -> {g.number_of_nodes()} nodes (tagged nodes kept)"
            )
        bar.update(info=f"{name}: projecting")
        g = ox.project_graph(g)
        bar.update(info=f"{name}: consolidating intersections")
        if consolidate_m > 0 and g.number_of_nodes() > 1:
            before = g.number_of_nodes()
            g = ox.consolidate_intersections(
                g,
                tolerance=float(consolidate_m),
                rebuild_graph=True,
                dead_ends=True,
                reconnect_edges=True,
            )
            notes.append(
                f"consolidated intersections within {consolidate_m:g} m: {before} -> "
                f"{g.number_of_nodes()} nodes"
            )
        bar.update(info=f"{name}: converting to a terrain")
        terrain = graph_to_terrain(g, name=name, source=source, notes=notes)
        bar.update()
    finally:
        bar.close()
    return terrain


def osm_terrain(spec: TerrainSpec) -> Terrain:
    """Load an OSM terrain from ``spec.file`` or download it (place, bbox or point).

    A file's terrain comes from :mod:`mavsim.terrain.cache` when it was built before.

    Raises
    ------
    TerrainError
        Missing or malformed file, no highway ways, download failure (within 10 s when
        there is no network; the message names the area and ``terrain.file``).
    InputError
        ``$MAVSIM_TERRAIN_CACHE`` is neither ``on`` nor ``off`` (for a file).
    """
    if spec.file:
        from mavsim.terrain import check_terrain
        from mavsim.terrain.cache import cached_terrain

        regular_file(spec.file, "OSM XML file")  # before hashing: a FIFO would block
        return cached_terrain(spec, lambda: check_terrain(_built(spec)))
    return _built(spec)


def _built(spec: TerrainSpec) -> Terrain:
    """The terrain of ``spec`` built by osmnx (the cache's miss)."""
    notes: list[str] = []
    way_tags = [key for key, _, _ in network_clauses(spec.network_type)]
    if spec.file:
        raw = _read_xml(spec.file, way_tags)
        name = Path(spec.file).name.split(".")[0]
        source = str(spec.file)
        notes.append(f"read OSM XML {Path(spec.file).name}")
    else:
        raw, what = _download(spec, way_tags)
        name = (spec.place or "osm").split(",")[0].strip() or "osm"
        source = what
        notes.append(f"downloaded {what} (network type {spec.network_type})")
    with _osmnx_settings():
        return process_osm_graph(
            raw,
            consolidate_m=spec.consolidate_m,
            name=name,
            source=source,
            notes=notes,
            network_type=spec.network_type,
        )


def _check_keys(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    sources = keys_set(values)
    if not sources:
        at(
            "terrain",
            "an osm terrain needs exactly one of place, bbox, point or file; none is set",
            "terrain.kind",
        )
    elif len(sources) > 1:
        at(
            f"terrain.{sources[1]}",
            f"an osm terrain needs exactly one of place, "
            f"bbox, point or file; got {', '.join(sources)}",
            "terrain.kind",
        )


#: ``terrain.kind: osm``: a local OSM XML file, or a download (place, bbox or point).
SOURCE = TerrainSource(
    name="osm",
    load=osm_terrain,
    is_local=lambda spec: spec.file is not None,
    check_keys=_check_keys,
    path_kind="file",
    suffixes=(".osm", ".osm.bz2", ".xml"),
    path_text="a .osm, .osm.bz2 or .xml file (OpenStreetMap XML)",
)
