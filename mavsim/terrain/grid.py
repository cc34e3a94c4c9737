"""Rectangular grid terrains (the original tool's 10x10 and 25x25 maps, 100 m apart).

Node ids are ``"r<row>c<col>"`` (e.g. ``"r0c0"``, ``"r9c9"``), 0-based; node ``r<i>c<j>``
sits at ``x = j * spacing_m``, ``y = i * spacing_m``. Neighbours along a row or a column are
joined by an edge of length ``spacing_m``.
"""

from __future__ import annotations

import networkx as nx

from mavsim.errors import TerrainError
from mavsim.terrain import Terrain

__all__ = ["grid_node_id", "grid_terrain"]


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
    g = nx.Graph()
    for i in range(rows):
        for j in range(cols):
            g.add_node(grid_node_id(i, j), x=j * float(spacing_m), y=i * float(spacing_m))
    for i in range(rows):
        for j in range(cols):
            if j + 1 < cols:
                g.add_edge(grid_node_id(i, j), grid_node_id(i, j + 1), length_m=float(spacing_m))
            if i + 1 < rows:
                g.add_edge(grid_node_id(i, j), grid_node_id(i + 1, j), length_m=float(spacing_m))
    return Terrain(
        name=f"grid{rows}x{cols}",
        graph=g,
        source="grid",
        notes=(f"grid {rows} x {cols}, {spacing_m:g} m spacing",),
    )
