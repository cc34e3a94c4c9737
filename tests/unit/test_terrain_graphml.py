"""GraphML terrains: mavsim round trips and graphs written by osmnx."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import pytest
from conftest import REPO

from mavsim.errors import TerrainError
from mavsim.scenario import TerrainSpec
from mavsim.terrain import Terrain, load_terrain, save_graphml, terrain_hash
from mavsim.terrain.grid import grid_terrain

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"


def roundtrip(t: Terrain, tmp_path: Path) -> Terrain:
    path = tmp_path / f"{t.name}.graphml"
    save_graphml(t, path)
    return load_terrain(TerrainSpec(kind="graphml", file=str(path)))


def assert_same(a: Terrain, b: Terrain) -> None:
    assert terrain_hash(a) == terrain_hash(b)
    assert a.name == b.name
    assert a.landmark_flags == b.landmark_flags
    assert list(a.graph.nodes) == list(b.graph.nodes)  # order kept
    for n, d in a.graph.nodes(data=True):
        e = b.graph.nodes[n]
        assert (e["x"], e["y"]) == (d["x"], d["y"])
        assert e.get("tags", {}) == d.get("tags", {})
        assert e.get("line") == d.get("line")
    assert b.notes[: len(a.notes)] == a.notes


def test_grid_roundtrip(tmp_path: Path) -> None:
    t = grid_terrain(4, 6, 75.0)
    back = roundtrip(t, tmp_path)
    assert_same(t, back)
    assert not list(tmp_path.glob("*.tmp"))


def test_osm_roundtrip_keeps_tags(tmp_path: Path) -> None:
    t = load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE)))
    back = roundtrip(t, tmp_path)
    assert_same(t, back)
    assert back.graph.nodes["1022"]["tags"] == {"highway": "traffic_signals"}
    assert back.graph.graph["crs"] == t.graph.graph["crs"]


def test_legacy_roundtrip_keeps_flags_and_lines(tmp_path: Path, shared_data: Path) -> None:
    t = load_terrain(TerrainSpec(kind="legacy", file=str(shared_data / "mavsim-java" / "paris")))
    back = roundtrip(t, tmp_path)
    assert_same(t, back)
    assert len(back.landmark_flags) == 97


def test_graph_written_by_osmnx(tmp_path: Path) -> None:
    import osmnx as ox

    g = ox.graph_from_xml(FIXTURE)  # lat/lon, simplified, largest component
    path = tmp_path / "ox.graphml"
    ox.save_graphml(g, path)
    t = load_terrain(TerrainSpec(kind="graphml", file=str(path)))
    assert any("projected to EPSG:326" in n for n in t.notes)
    # the same streets as the OSM loader without consolidation; osmnx's own
    # simplification (no tagged-node rule) folds the crossing 2001 away as well
    ref = load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE), consolidate_m=0))
    assert set(t.graph.nodes) == set(ref.graph.nodes) - {"2001"}
    assert nx.is_connected(t.graph)
    assert t.extent_m() == pytest.approx(ref.extent_m(), abs=1.0)
    total = sum(d for *_, d in t.graph.edges(data="length_m"))
    ref_total = sum(d for *_, d in ref.graph.edges(data="length_m"))
    assert total == pytest.approx(ref_total, rel=1e-6)


def test_graphml_errors(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match="not found"):
        load_terrain(TerrainSpec(kind="graphml", file=str(tmp_path / "none.graphml")))
    junk = tmp_path / "junk.graphml"
    junk.write_text("this is not xml")
    with pytest.raises(TerrainError, match="cannot read GraphML"):
        load_terrain(TerrainSpec(kind="graphml", file=str(junk)))
    other = tmp_path / "other.graphml"
    nx.write_graphml(nx.path_graph(3), other)
    with pytest.raises(TerrainError, match="not written by osmnx"):
        load_terrain(TerrainSpec(kind="graphml", file=str(other)))
