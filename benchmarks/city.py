"""A synthetic city for the city-scale benchmarks: a perturbed street lattice.

:func:`city_lattice` draws the street plan (seeded): a lattice of blocks whose
intersections are jittered, each street split by intermediate way nodes (as OpenStreetMap
draws a curved street), some street segments removed (dead ends and irregular blocks),
some streets one-way, highway classes by street (primary every eighth, then secondary,
residential), and a few traffic signals. Node ids are scattered 10-digit numbers, as OSM
ids are (their sorted order says nothing about where a node is).

:func:`write_osm` writes it as an OSM XML file (nodes with lat/lon, ways with ``highway``,
``name`` and ``oneway`` tags) that the real loader reads; :func:`lattice_terrain` gives the
same plan as a :class:`~mavsim.terrain.Terrain` directly (metres), for timing ``prepare``
without the loader. Nothing generated is kept in the repository.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Metres per degree of latitude (a local flat-earth placement of the lattice).
_M_PER_DEG = 111_320.0


@dataclass
class City:
    """A street plan: node ids, positions (m), ways (node lists and tags)."""

    ids: list[int]
    x_m: np.ndarray
    y_m: np.ndarray
    ways: list[tuple[list[int], dict[str, str]]]
    signals: set[int]

    @property
    def nodes(self) -> int:
        """Number of nodes on some way."""
        return len({n for way, _ in self.ways for n in way})


def city_lattice(target_nodes: int = 100_000, seed: int = 18, block_m: float = 120.0) -> City:
    """A perturbed street lattice of about `target_nodes` way nodes.

    Parameters
    ----------
    target_nodes : int
        Wanted number of nodes (intersections and intermediate way nodes).
    seed : int
        Seed of every random choice.
    block_m : float
        Side of a block (m).

    Returns
    -------
    City
    """
    rng = np.random.default_rng(seed)
    mid = 2  # intermediate nodes per street segment
    # a side of s intersections has about s * s * (1 + 2 * mid) nodes
    side = max(3, round(math.sqrt(target_nodes / (1 + 2 * mid))))
    count = side * side
    # each intersection, and each street's intermediate nodes (two streets per intersection)
    ids = 10**9 + rng.choice(9 * 10**9, size=count * (1 + 2 * mid), replace=False)
    ids_list = [int(i) for i in ids]
    jitter = 0.18 * block_m
    gx = np.tile(np.arange(side), side) * block_m + rng.uniform(-jitter, jitter, count)
    gy = np.repeat(np.arange(side), side) * block_m + rng.uniform(-jitter, jitter, count)
    xs, ys = list(gx), list(gy)
    ways: list[tuple[list[int], dict[str, str]]] = []
    next_id = count

    def segment(a: int, b: int) -> list[int]:
        nonlocal next_id
        out = [a]
        for k in range(1, mid + 1):
            f = k / (mid + 1)
            bend = rng.normal(0.0, 0.04 * block_m, 2)  # a street is not a ruler line
            xs.append(xs[a] + f * (xs[b] - xs[a]) + bend[0])
            ys.append(ys[a] + f * (ys[b] - ys[a]) + bend[1])
            out.append(next_id)
            next_id += 1
        out.append(b)
        return out

    for horizontal in (True, False):
        for line in range(side):
            kind = "primary" if line % 8 == 0 else "secondary" if line % 4 == 0 else "residential"
            name = f"{'Street' if horizontal else 'Avenue'} {line}"
            oneway = kind == "residential" and rng.random() < 0.3
            run: list[int] = []
            for step in range(side - 1):
                a = line * side + step if horizontal else step * side + line
                b = a + 1 if horizontal else a + side
                if kind == "residential" and rng.random() < 0.06:  # a gap: dead ends
                    if len(run) > 1:
                        ways.append((run, _tags(kind, name, oneway)))
                    run = []
                    continue
                seg = segment(a, b)
                run = run + seg[1:] if run else seg
            if len(run) > 1:
                ways.append((run, _tags(kind, name, oneway)))
    signals = {int(i) for i in rng.choice(count, size=count // 40, replace=False)}
    return City(ids_list, np.asarray(xs), np.asarray(ys), ways, signals)


def _tags(kind: str, name: str, oneway: bool) -> dict[str, str]:
    tags = {"highway": kind, "name": name}
    if oneway:
        tags["oneway"] = "yes"
    return tags


def write_osm(city: City, path: Path, lat0: float = 45.42, lon0: float = -75.70) -> int:
    """Write `city` as an OSM XML file around ``(lat0, lon0)``; returns the bytes written."""
    used = sorted({n for way, _ in city.ways for n in way})
    m_per_lon = _M_PER_DEG * math.cos(math.radians(lat0))
    with path.open("w", encoding="utf-8") as fh:
        fh.write(
            '<?xml version="1.0" encoding="UTF-8"?>\n<osm version="0.6" generator="mavsim">\n'
        )
        for n in used:
            lat = lat0 + city.y_m[n] / _M_PER_DEG
            lon = lon0 + city.x_m[n] / m_per_lon
            osm_id = city.ids[n]
            if n in city.signals:
                fh.write(
                    f'<node id="{osm_id}" version="1" lat="{lat:.7f}" lon="{lon:.7f}">'
                    '<tag k="highway" v="traffic_signals"/></node>\n'
                )
            else:
                fh.write(f'<node id="{osm_id}" version="1" lat="{lat:.7f}" lon="{lon:.7f}"/>\n')
        for k, (way, tags) in enumerate(city.ways):
            fh.write(f'<way id="{k + 1}" version="1">')
            fh.write("".join(f'<nd ref="{city.ids[n]}"/>' for n in way))
            fh.write("".join(f'<tag k="{key}" v="{value}"/>' for key, value in tags.items()))
            fh.write("</way>\n")
        fh.write("</osm>\n")
    return path.stat().st_size


def lattice_terrain(city: City) -> Any:
    """The street plan of `city` as an undirected :class:`~mavsim.terrain.Terrain` (metres,
    one-ways as two-way streets, as the OSM loader makes them)."""
    import networkx as nx

    from mavsim.terrain import Terrain

    g = nx.Graph()
    for way, tags in city.ways:
        for a, b in itertools.pairwise(way):
            for n in (a, b):
                if str(city.ids[n]) not in g:
                    node_tags = {"highway": "traffic_signals"} if n in city.signals else {}
                    g.add_node(
                        str(city.ids[n]),
                        x=float(city.x_m[n]),
                        y=float(city.y_m[n]),
                        tags=node_tags,
                    )
            length = math.hypot(city.x_m[b] - city.x_m[a], city.y_m[b] - city.y_m[a])
            g.add_edge(
                str(city.ids[a]), str(city.ids[b]), length_m=max(length, 0.01), name=tags["name"]
            )
    return Terrain(name="lattice", graph=g, source="synthetic lattice")
