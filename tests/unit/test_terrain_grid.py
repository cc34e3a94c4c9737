"""Grid terrains, the Terrain type, load_terrain dispatch and terrain_hash."""

from __future__ import annotations

import math

import networkx as nx
import pytest

from mavsim.errors import InputError, TerrainError
from mavsim.scenario import TerrainSpec
from mavsim.terrain import Terrain, load_terrain, terrain_hash
from mavsim.terrain.grid import grid_node_id, grid_terrain


@pytest.mark.parametrize(("rows", "cols"), [(10, 10), (25, 25), (3, 7), (1, 5)])
def test_grid_counts_positions_and_lengths(rows: int, cols: int) -> None:
    t = load_terrain(TerrainSpec(kind="grid", rows=rows, cols=cols, spacing_m=100.0))
    g = t.graph
    assert g.number_of_nodes() == rows * cols
    assert g.number_of_edges() == rows * (cols - 1) + cols * (rows - 1)
    assert t.extent_m() == (100.0 * (cols - 1), 100.0 * (rows - 1))
    assert nx.is_connected(g)
    for u, v, d in g.edges(data=True):
        assert d["length_m"] == 100.0
        assert math.isclose(t.distance_m(u, v), 100.0)
    assert t.positions()[grid_node_id(rows - 1, cols - 1)] == (
        100.0 * (cols - 1),
        100.0 * (rows - 1),
    )
    assert all(isinstance(n, str) for n in g.nodes)
    assert t.landmark_flags == frozenset()


def test_grid_ids_and_neighbours() -> None:
    t = grid_terrain(3, 4, 50.0)
    assert grid_node_id(1, 2) == "r1c2"
    assert sorted(t.graph.adj["r1c2"]) == ["r0c2", "r1c1", "r1c3", "r2c2"]
    assert t.graph.degree("r0c0") == 2
    assert t.name == "grid3x4"


@pytest.mark.parametrize(("rows", "cols", "spacing"), [(1, 1, 100.0), (2, 2, 0.0), (2, 2, -5.0)])
def test_grid_rejects_degenerate_sizes(rows: int, cols: int, spacing: float) -> None:
    with pytest.raises(TerrainError):
        grid_terrain(rows, cols, spacing)


def test_terrain_error_is_input_error() -> None:
    assert issubclass(TerrainError, InputError)


def test_terrain_hash_is_stable_and_sensitive() -> None:
    a = grid_terrain(5, 5, 100.0)
    b = grid_terrain(5, 5, 100.0)
    assert terrain_hash(a) == terrain_hash(b)
    assert len(terrain_hash(a)) == 64
    assert terrain_hash(a) != terrain_hash(grid_terrain(5, 5, 101.0))
    assert terrain_hash(a) != terrain_hash(grid_terrain(5, 6, 100.0))
    g = a.graph.copy()
    g.nodes["r0c0"]["x"] = 0.5
    assert terrain_hash(a) != terrain_hash(Terrain("moved", g))
    flagged = Terrain("flags", a.graph, landmark_flags=frozenset({"r0c0"}))
    assert terrain_hash(a) != terrain_hash(flagged)


def test_extent_of_an_empty_terrain_is_zero() -> None:
    assert Terrain("empty", nx.Graph()).extent_m() == (0.0, 0.0)


@pytest.mark.parametrize("kind", ["graphml", "legacy"])
def test_file_kinds_without_a_file_are_terrain_errors(kind: str) -> None:
    with pytest.raises(TerrainError, match=r"terrain\.file"):
        load_terrain(TerrainSpec(kind=kind))


def test_osm_without_a_source_is_a_terrain_error() -> None:
    with pytest.raises(TerrainError, match="place"):
        load_terrain(TerrainSpec(kind="osm"))
