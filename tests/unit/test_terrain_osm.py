"""OSM terrains from local XML: the fixture's known structure, .bz2, errors, shared unicamp.

The fixture ``tests/fixtures/blocks.osm`` is a 4 x 4 street grid (~110 m blocks, node ids
``10ij`` for row i, column j) with: a crossing (2001) mid-block on row 1, traffic signals
on 1022, a turning circle (2002) at the end of a spur north of 1033, an untagged bend
(2003) on column 0, a node (2004) 3 m from 1003 on a short spur, a building (3001-3004,
not a highway) and a detached footway (4001-4003). What the pipeline must do with each is
derived in the test comments below.
"""

from __future__ import annotations

import bz2
import collections
import math
from pathlib import Path

import networkx as nx
import pytest
from conftest import REPO

from mavsim.errors import InputError, TerrainError
from mavsim.scenario import LandmarkSpec, TerrainSpec
from mavsim.terrain import load_terrain
from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"

# 16 intersections, minus the corners 1000 and 1030 (two neighbours each: osmnx's
# simplification folds them into the street), plus the tagged 2001 and 2002 (kept as
# nodes), while 2003 (untagged bend) is simplified away and 2004 is consolidated into 1003.
EXPECTED_NODES = {f"10{i}{j}" for i in range(4) for j in range(4)} - {"1000", "1030"} | {
    "2001",
    "2002",
}


@pytest.fixture(scope="module")
def blocks() -> object:
    return load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE)))


def test_fixture_nodes_and_edges(blocks: object) -> None:
    t = blocks
    assert set(t.graph.nodes) == EXPECTED_NODES
    # 24 block edges of the 4 x 4 grid, +1 (crossing splits a block), +1 (turning-circle
    # spur), -2 (each folded corner joins two edges into one); the 3 m spur becomes a
    # self-loop after consolidation and is dropped.
    assert t.graph.number_of_edges() == 24
    assert nx.is_connected(t.graph)
    assert all(d["length_m"] > 0 for _, _, d in t.graph.edges(data=True))


def test_fixture_is_metric(blocks: object) -> None:
    t = blocks
    w_m, h_m = t.extent_m()
    # 3 blocks of 0.0014 deg of longitude at 45 deg N (~110 m) plus the 3 m spur merged
    # in; 3.5 blocks of 0.001 deg of latitude (~111 m).
    lon_block_m = 0.0014 * math.pi / 180 * 6_371_000 * math.cos(math.radians(45.0))
    assert w_m == pytest.approx(3 * lon_block_m, rel=0.03)
    assert h_m == pytest.approx(3.5 * 111_195 * 0.001, rel=0.01)
    # block edges are about one block long, along the street
    assert t.graph.edges["1011", "1021"]["length_m"] == pytest.approx(111.1, rel=0.01)
    # the folded corner: 1001 -> (1000) -> 1010 is two blocks along the street
    d = t.graph.edges["1001", "1010"]["length_m"]
    assert d == pytest.approx(lon_block_m + 111.2, rel=0.02)
    assert d > t.distance_m("1001", "1010") * 1.3


def test_fixture_tags_and_notes(blocks: object) -> None:
    t = blocks
    tagged = {n: d["tags"]["highway"] for n, d in t.graph.nodes(data=True) if d["tags"]}
    assert tagged == {
        "2001": "crossing",
        "1022": "traffic_signals",
        "2002": "turning_circle",
    }
    notes = " | ".join(t.notes)
    assert "dropped 3 nodes outside the largest component" in notes  # the footway
    assert (
        "network type all only: dropped 8 edges of other ways and 4 nodes that lie on no "
        "kept way" in notes
    )
    assert "consolidated intersections within 10 m: 17 -> 16 nodes" in notes
    assert t.name == "blocks"


def test_tag_landmarks_on_the_fixture(blocks: object) -> None:
    marks = select_landmarks(blocks, LandmarkSpec(select="tags"), None)
    assert marks == ("1022", "2001", "2002")
    two = select_landmarks(
        blocks, LandmarkSpec(select="tags", tags=("traffic_signals", "turning_circle")), None
    )
    assert two == ("1022", "2002")
    with pytest.raises(InputError, match="1 landmark"):
        select_landmarks(blocks, LandmarkSpec(select="tags", tags=("traffic_signals",)), None)
    with pytest.raises(InputError, match="no node of terrain 'blocks' has a highway tag"):
        select_landmarks(blocks, LandmarkSpec(select="tags", tags=("stop",)), None)


def test_network_type_filters_local_files_like_downloads() -> None:
    # drive excludes highway=service: both spurs go, so 1003 and 1033 become corners
    # with two neighbours and are folded like 1000 and 1030; the turning circle goes too
    t = load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE), network_type="drive"))
    assert set(t.graph.nodes) == EXPECTED_NODES - {"1003", "1033", "2002"}
    # 24 block edges + 1 (crossing) - 4 (folded corners)
    assert t.graph.number_of_edges() == 21
    walk = load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE), network_type="walk"))
    assert set(walk.graph.nodes) == EXPECTED_NODES


def test_network_clauses_follow_overpass_semantics() -> None:
    from mavsim.terrain.osm import _passes, network_clauses

    drive = network_clauses("drive")
    assert ("highway", "", "") in drive
    assert _passes({"highway": "residential"}, drive)
    assert not _passes({"highway": "footway"}, drive)
    assert not _passes({"highway": "residential", "access": "private"}, drive)
    assert not _passes({"highway": "residential", "motor_vehicle": "no"}, drive)
    assert not _passes({"name": "no highway tag"}, drive)
    assert _passes({"highway": ["residential", "tertiary"]}, drive)


def test_consolidation_off_keeps_the_close_node() -> None:
    t = load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE), consolidate_m=0))
    assert set(t.graph.nodes) == EXPECTED_NODES | {"2004"}
    assert t.graph.edges["1003", "2004"]["length_m"] == pytest.approx(3.2, abs=0.6)


def test_bz2_file_reads_the_same(tmp_path: Path, blocks: object) -> None:
    packed = tmp_path / "blocks.osm.bz2"
    packed.write_bytes(bz2.compress(FIXTURE.read_bytes()))
    t = load_terrain(TerrainSpec(kind="osm", file=str(packed)))
    assert set(t.graph.nodes) == set(blocks.graph.nodes)
    assert t.graph.number_of_edges() == blocks.graph.number_of_edges()


def test_missing_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match="not found"):
        load_terrain(TerrainSpec(kind="osm", file=str(tmp_path / "nope.osm")))
    bad = tmp_path / "bad.osm"
    bad.write_text("<osm><node id='1' lat='1' lon='1'>")
    with pytest.raises(TerrainError, match="cannot read OSM XML"):
        load_terrain(TerrainSpec(kind="osm", file=str(bad)))
    nohighway = tmp_path / "houses.osm"
    nohighway.write_text(
        "<osm version='0.6'><node id='1' lat='45' lon='7'/><node id='2' lat='45.001' "
        "lon='7'/><way id='9'><nd ref='1'/><nd ref='2'/><tag k='building' v='yes'/></way>"
        "</osm>"
    )
    with pytest.raises(TerrainError, match="no highway"):
        load_terrain(TerrainSpec(kind="osm", file=str(nohighway)))


def test_shared_unicamp_osm(shared_data: Path) -> None:
    t = load_terrain(TerrainSpec(kind="osm", file=str(shared_data / "osm" / "unicamp.osm")))
    g = t.graph
    assert nx.is_connected(g)
    # a campus street network: about a thousand junctions after consolidation
    assert 600 < g.number_of_nodes() < 3000
    assert 1.2 < g.number_of_edges() / g.number_of_nodes() < 2.0
    w_m, h_m = t.extent_m()
    # the README's bounds are 4.4 x 3.2 km; complete ways reach somewhat beyond them
    assert 4000 < w_m < 8000
    assert 3000 < h_m < 6000
    notes = " | ".join(t.notes)
    assert "kept highway ways of network type all only" in notes
    assert "outside the largest component" in notes
    counts = collections.Counter(
        v for _, d in g.nodes(data=True) for v in [d["tags"].get("highway")] if v
    )
    assert counts["traffic_signals"] >= 1
    marks = select_landmarks(t, LandmarkSpec(select="tags"), None)
    lg = build_landmark_graph(t, marks)
    assert nx.is_connected(lg.graph)
    assert len(lg.landmarks) + len(lg.dropped) == len(marks)
