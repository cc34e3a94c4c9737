"""Rectangular grid terrains (the original tool's 10x10 and 25x25 maps, 100 m apart).

Node ids are ``"r<row>c<col>"`` (e.g. ``"r0c0"``, ``"r9c9"``), 0-based; node ``r<i>c<j>``
sits at ``x = j * spacing_m``, ``y = i * spacing_m``. Neighbours along a row or a column are
joined by an edge of length ``spacing_m``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from mavsim.errors import InputError, TerrainError
from mavsim.limits import check_memory
from mavsim.terrain.source import At, Sound, TerrainSource, keys_set

if TYPE_CHECKING:
    from mavsim.scenario import TerrainSpec
    from mavsim.terrain import Terrain

__all__ = ["SOURCE", "check_grid_memory", "grid_node_id", "grid_terrain"]


def grid_node_id(row: int, col: int) -> str:
    """The id of the grid node at ``(row, col)``."""
    return f"r{row}c{col}"


def grid_terrain(rows: int, cols: int, spacing_m: float) -> Terrain:
    """A ``rows x cols`` grid with ``spacing_m`` metres between neighbours.

    Parameters
    ----------
    rows, cols : int
        Number of node rows and columns (at least 1 each, 2 nodes in total).
    spacing_m : float
        Edge length (m), positive.

    Returns
    -------
    Terrain
    """
    if rows < 1 or cols < 1 or rows * cols < 2:
        raise TerrainError(f"grid terrain needs at least 2 nodes; got {rows} x {cols}")
    if not spacing_m > 0:
        raise TerrainError(f"grid terrain: spacing_m must be positive; got {spacing_m}")
    import networkx as nx

    from mavsim.progress import stage_progress
    from mavsim.terrain import Terrain

    g = nx.Graph()
    step = float(spacing_m)
    ids = [[grid_node_id(i, j) for j in range(cols)] for i in range(rows)]
    # nodes, then edges, in the order one add per node and edge gave (the neighbour order)
    bar = stage_progress(
        2 * rows, "rows", f"building the grid {rows} x {cols}", worth=rows * cols > 100_000
    )
    try:
        for i, row in enumerate(ids):
            g.add_nodes_from((n, {"x": j * step, "y": i * step}) for j, n in enumerate(row))
            bar.update()
        for i, row in enumerate(ids):
            below = ids[i + 1] if i + 1 < rows else None
            edges: list[tuple[str, str, dict[str, float]]] = []
            for j, n in enumerate(row):
                if j + 1 < cols:
                    edges.append((n, row[j + 1], {"length_m": step}))
                if below is not None:
                    edges.append((n, below[j], {"length_m": step}))
            g.add_edges_from(edges)
            bar.update()
    finally:
        bar.close()
    return Terrain(
        name=f"grid{rows}x{cols}",
        graph=g,
        source="grid",
        notes=(f"grid {rows} x {cols}, {spacing_m:g} m spacing",),
    )


#: Bytes per grid node of the street graph itself (networkx dicts, positions, edges) and
#: of its integer index (the prepared replications' street tables).
_NODE_BYTES = 2000

#: Bytes per landmark of the landmark graph (a networkx graph like the street graph, its
#: CSR copies and rank tables); measured about 3 KB per node for both graphs on a
#: 300 x 300 grid with all landmarks.
_LANDMARK_BYTES = 2500

#: Bounded working memory of the landmark searches: two batches of dense distances
#: (:data:`mavsim.terrain.csgraph._DENSE_MAX` entries each), the next-hop cache and the
#: all-pairs hop table kept up to 3,000 landmarks.
_SEARCH_BYTES = 2 * 64 * 2**20 + 32 * 2**20 + 8 * 3000**2


def check_grid_memory(values: Mapping[str, Any]) -> None:
    """Refuse a grid terrain whose landmark tables would not fit in memory.

    The landmark graph is built by local searches in bounded batches (docs/model.md
    3.1): the street graph, the landmark graph and a fixed working set. Tours
    (``mission.kind: tour``, the ``mavsim-java`` model) also keep the street distances
    between landmarks, one row of 8-byte distances per landmark over every street node:
    about ``8 L N`` bytes for ``L`` landmarks on ``N`` nodes.

    Parameters
    ----------
    values : mapping
        Resolved dotted keys (``terrain.rows``, ``terrain.cols``, ``landmarks.*``).

    Raises
    ------
    InputError
        With the estimate, the limit and what to lower.
    """
    rows, cols = int(values["terrain.rows"]), int(values["terrain.cols"])
    nodes = rows * cols
    select = values["landmarks.select"]
    if select == "random":
        marks = math.ceil(float(values["landmarks.fraction"]) * nodes)
        which = f"{float(values['landmarks.fraction']):.0%} of the nodes as landmarks"
    elif select == "ids":
        marks = min(len(values["landmarks.ids"]), nodes)
        which = f"{marks} landmarks"
    else:
        marks = nodes
        which = f"{select} landmarks" if select != "all" else "all nodes as landmarks"
    needed = float(_NODE_BYTES * nodes + _LANDMARK_BYTES * marks + _SEARCH_BYTES)
    if values.get("mission.kind") not in ("path", "explicit"):  # a tour, or not yet known
        needed += 8.0 * marks * nodes
    check_memory(
        needed,
        f"a {rows} x {cols} grid with {which}",
        "lower terrain.rows or terrain.cols, or select fewer landmarks "
        "(landmarks.select: random with a small landmarks.fraction)",
    )


def _load(spec: TerrainSpec) -> Terrain:
    return grid_terrain(spec.rows, spec.cols, spec.spacing_m)


def _check_keys(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    from mavsim.terrain.sources import SOURCES

    maps = [s.name for s in SOURCES.values() if s.path_kind is not None]
    for k in keys_set(values):
        at(
            f"terrain.{k}",
            f"not used by a grid terrain (set terrain.kind to {', '.join(maps[:-1])} "
            f"or {maps[-1]} to load a map)",
        )


def _check_data(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    if sound("terrain.rows", "terrain.cols", "landmarks"):
        try:
            check_grid_memory(values)
        except InputError as exc:
            at("terrain.rows", str(exc), "terrain.cols", "terrain")


#: ``terrain.kind: grid``: built from ``rows``, ``cols`` and ``spacing_m``, always local.
SOURCE = TerrainSource(
    name="grid",
    load=_load,
    is_local=lambda spec: True,
    check_keys=_check_keys,
    check_data=_check_data,
    has_tags=False,
)
