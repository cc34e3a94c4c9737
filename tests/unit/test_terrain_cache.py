"""The cache of terrains built from OSM XML files (mavsim.terrain.cache, docs/model.md 3.1).

The fault: every ``load_terrain`` of a city's ``.osm`` file ran osmnx's parser and the whole
pipeline again (about 20 s for a 95,000-node city), in every command, sweep worker and
replay. A hit must be the very terrain a fresh load gives: same nodes in the same order,
same adjacency order, attributes, name, source, notes and terrain hash, so that runs are
the same cold and warm.

conftest turns the cache off for the rest of the suite; these tests turn it on with a
cache folder of their own. The regression tests of the fault itself (a second process, a
sweep's workers and a replay without osmnx) are in
tests/regression/test_terrain_cache_reuse.py.
"""

from __future__ import annotations

import gzip
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import networkx as nx
import pytest
from conftest import REPO, needs_shared

from mavsim.errors import InputError
from mavsim.scenario import TerrainSpec, scenario_from_dict
from mavsim.terrain import Terrain, load_terrain, terrain_hash
from mavsim.terrain import cache as tcache
from mavsim.terrain.cache import snapshot

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"


@pytest.fixture
def cache_on(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """The cache on, in a fresh folder; returns the folder of the entries."""
    monkeypatch.setenv("MAVSIM_TERRAIN_CACHE", "on")
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache" / "terrains"


def _count_calls(monkeypatch: pytest.MonkeyPatch, name: str) -> list[str]:
    """Each call of osmnx's function `name` (the real one runs), by file name."""
    import osmnx as ox

    calls: list[str] = []
    real = getattr(ox, name)

    def counted(path: Any, *args: Any, **kwargs: Any) -> Any:
        calls.append(Path(path).name)
        return real(path, *args, **kwargs)

    monkeypatch.setattr(ox, name, counted)
    return calls


@pytest.fixture
def parses(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Each call of osmnx's XML parser (the real one runs), by file name."""
    return _count_calls(monkeypatch, "graph_from_xml")


def _osm_copy(tmp_path: Path, name: str = "blocks.osm") -> Path:
    path = tmp_path / name
    path.write_bytes(FIXTURE.read_bytes())
    return path


def _fresh(spec: TerrainSpec, monkeypatch: pytest.MonkeyPatch) -> Terrain:
    with monkeypatch.context() as m:
        m.setenv("MAVSIM_TERRAIN_CACHE", "off")
        return load_terrain(spec)


def _entries(folder: Path) -> list[Path]:
    return sorted(folder.glob(f"*{tcache.SUFFIX}")) if folder.is_dir() else []


def test_a_hit_is_the_terrain_of_a_fresh_load(
    cache_on: Path, parses: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mavsim.sim.prepare import prepare

    spec = TerrainSpec(kind="osm", file=str(_osm_copy(tmp_path)))
    cold = load_terrain(spec)
    assert parses == ["blocks.osm"]
    assert len(_entries(cache_on)) == 1
    warm = load_terrain(spec)
    assert parses == ["blocks.osm"]  # the second load did not parse the file
    fresh = _fresh(spec, monkeypatch)
    assert len(parses) == 2
    # node order, adjacency order, every attribute with its type, name, source, notes
    assert snapshot(warm) == snapshot(cold) == snapshot(fresh)
    assert terrain_hash(warm) == terrain_hash(fresh)
    assert warm.graph.graph["origin_xy"] == fresh.graph.graph["origin_xy"]
    assert isinstance(warm.graph.graph["origin_xy"], tuple)
    named = [d["name"] for _, _, d in warm.graph.edges(data=True) if "name" in d]
    assert named, "the fixture's street names are kept on the edges"
    data = {
        "name": "blocks",
        "model": "paper",
        "terrain": {"kind": "osm", "file": spec.file},
        "landmarks": {"select": "intersections"},
        "mission": {"kind": "path", "segments": 3},
    }
    sc = scenario_from_dict(data)
    assert prepare(sc).terrain_hash == prepare(sc, terrain=fresh).terrain_hash
    assert len(parses) == 2


def _osm_scenario(name: str, path: Path, *, segments: int, seed: int) -> Any:
    """A paper scenario on the OSM file `path`, landmarks at its intersections."""
    data = {
        "name": name,
        "model": "paper",
        "terrain": {"kind": "osm", "file": str(path)},
        "landmarks": {"select": "intersections"},
        "mission": {"kind": "path", "segments": segments},
        "swarm": {"size": 5},
        "errors": {"recognition": 0.2, "advice": 0.2},
        "run": {"seed": seed},
    }
    return scenario_from_dict(data)


def _uncached_records(sc: Any, n: int, engine: str, monkeypatch: pytest.MonkeyPatch) -> Any:
    """The records of `n` replications with the terrain cache off (the loader itself)."""
    from mavsim.sim import simulate

    with monkeypatch.context() as m:
        m.setenv("MAVSIM_TERRAIN_CACHE", "off")
        return simulate(sc, range(n), engine=engine).records


def test_a_run_is_the_same_cold_and_warm(
    cache_on: Path, parses: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mavsim.sim import simulate

    sc = _osm_scenario("blocks", _osm_copy(tmp_path), segments=4, seed=7)
    uncached = _uncached_records(sc, 60, "des", monkeypatch)
    cold = simulate(sc, range(60), engine="des").records
    warm = simulate(sc, range(60), engine="des").records
    assert parses == ["blocks.osm", "blocks.osm"]  # uncached, cold; warm read the cache
    assert len(_entries(cache_on)) == 1
    assert warm == cold == uncached
    assert any(r.success_majority for r in warm)
    assert not all(r.success_majority for r in warm)


@pytest.mark.parametrize(
    "damage",
    ["garbage", "truncated", "empty", "foreign json", "another key", "bad values"],
)
def test_a_damaged_or_foreign_entry_is_rebuilt(
    cache_on: Path,
    parses: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    damage: str,
) -> None:
    spec = TerrainSpec(kind="osm", file=str(_osm_copy(tmp_path)))
    fresh = load_terrain(spec)
    (entry,) = _entries(cache_on)
    good = entry.read_bytes()
    doc = json.loads(gzip.decompress(good))
    if damage == "garbage":
        entry.write_bytes(b"\x00not a cache entry" * 50)
    elif damage == "truncated":
        entry.write_bytes(good[: len(good) // 2])
    elif damage == "empty":
        entry.write_bytes(b"")
    elif damage == "foreign json":
        entry.write_bytes(gzip.compress(json.dumps({"nodes": [], "edges": []}).encode()))
    elif damage == "another key":  # an entry copied under another name
        doc["key"] = "0" * 64
        entry.write_bytes(gzip.compress(json.dumps(doc).encode()))
    else:  # readable, but a position no loader would give
        doc["nodes"][0][1]["x"] = 1e300
        entry.write_bytes(gzip.compress(json.dumps(doc).encode()))
    again = load_terrain(spec)
    assert parses == ["blocks.osm", "blocks.osm"]  # ignored, and built again
    assert snapshot(again) == snapshot(fresh)
    assert entry.read_bytes() == good  # and written again
    assert snapshot(load_terrain(spec)) == snapshot(fresh)
    assert len(parses) == 2


def test_an_unwritable_cache_folder_means_no_caching(
    monkeypatch: pytest.MonkeyPatch, parses: list[str], tmp_path: Path
) -> None:
    # a regular file where the folder should be: nothing can be created below it (this
    # holds for root too, unlike permissions)
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("x")
    monkeypatch.setenv("MAVSIM_TERRAIN_CACHE", "on")
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(blocker))
    spec = TerrainSpec(kind="osm", file=str(_osm_copy(tmp_path)))
    first = load_terrain(spec)
    second = load_terrain(spec)
    assert parses == ["blocks.osm", "blocks.osm"]
    assert snapshot(first) == snapshot(second) == snapshot(_fresh(spec, monkeypatch))


def test_off_turns_it_off_and_a_bad_value_is_refused(
    monkeypatch: pytest.MonkeyPatch, parses: list[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    spec = TerrainSpec(kind="osm", file=str(_osm_copy(tmp_path)))
    monkeypatch.setenv("MAVSIM_TERRAIN_CACHE", "off")
    load_terrain(spec)
    load_terrain(spec)
    assert parses == ["blocks.osm", "blocks.osm"]
    assert not (tmp_path / "cache").exists()
    monkeypatch.setenv("MAVSIM_TERRAIN_CACHE", "yes")
    with pytest.raises(InputError) as err:
        load_terrain(spec)
    assert str(err.value) == "MAVSIM_TERRAIN_CACHE: unknown value 'yes'; allowed: on, off"


def test_a_bad_value_on_the_command_line_is_one_line_and_writes_nothing(
    tmp_path: Path,
) -> None:
    scenario = tmp_path / "blocks.yaml"
    scenario.write_text(
        f"terrain: {{kind: osm, file: {_osm_copy(tmp_path)}}}\n"
        "landmarks: {select: intersections}\nmission: {segments: 3}\n"
    )
    env = {
        **os.environ,
        "PYTHONPATH": str(REPO),
        "MAVSIM_TERRAIN_CACHE": "1",
        "MAVSIM_CACHE_DIR": str(tmp_path / "cache"),
    }
    out = tmp_path / "run"
    for argv in (["validate", str(scenario)], ["run", str(scenario), "--out", str(out)]):
        done = subprocess.run(
            [sys.executable, "-m", "mavsim", *argv],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 2, (argv, done.stderr)
        assert done.stderr.strip().splitlines() == [
            f"mavsim {argv[0]}: error: MAVSIM_TERRAIN_CACHE: unknown value '1'; allowed: on, off"
        ], argv
    assert not out.exists()
    assert not (tmp_path / "cache").exists()


def test_the_key_is_the_content_and_the_spec(
    cache_on: Path, parses: list[str], tmp_path: Path
) -> None:
    path = _osm_copy(tmp_path)
    spec = TerrainSpec(kind="osm", file=str(path))
    before = load_terrain(spec)
    key = tcache.cache_key(spec)
    # a new time stamp is not a new file
    os.utime(path, (1_000_000_000, 1_000_000_000))
    assert tcache.cache_key(spec) == key
    load_terrain(spec)
    assert parses == ["blocks.osm"]
    # one byte changed: node 1011's latitude 45.0010000 -> 45.0011000 (one digit)
    text = path.read_bytes()
    at = text.index(b'id="1011"')
    lat = text.index(b'lat="45.0010000"', at) + len(b'lat="45.001')
    edited = text[:lat] + b"1" + text[lat + 1 :]
    assert len(edited) == len(text)
    assert sum(a != b for a, b in zip(text, edited, strict=False)) == 1
    path.write_bytes(edited)
    assert tcache.cache_key(spec) != key
    after = load_terrain(spec)
    assert parses == ["blocks.osm", "blocks.osm"]
    assert terrain_hash(after) != terrain_hash(before)
    assert len(_entries(cache_on)) == 2
    # another osmnx (or networkx, ...) or an edited loader is another key
    key = tcache.cache_key(spec)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(tcache, "_version", lambda package: f"{package} 99.0")
        assert tcache.cache_key(spec) != key
    with pytest.MonkeyPatch.context() as m:
        m.setattr(tcache, "_code_hash", lambda: "an edited loader")
        assert tcache.cache_key(spec) != key
    assert tcache.cache_key(spec) == key
    # another setting of the spec is another entry
    other = TerrainSpec(kind="osm", file=str(path), consolidate_m=0.0)
    assert tcache.cache_key(other) != tcache.cache_key(spec)
    load_terrain(other)
    assert len(parses) == 3
    assert len(_entries(cache_on)) == 3


def test_the_folder_is_bounded_least_recently_used_first(
    cache_on: Path, parses: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _osm_copy(tmp_path)
    specs = [TerrainSpec(kind="osm", file=str(path), consolidate_m=c) for c in (0.0, 5.0, 10.0)]
    load_terrain(specs[0])
    (first,) = _entries(cache_on)
    size = first.stat().st_size
    monkeypatch.setattr(tcache, "MAX_BYTES", int(2.5 * size))  # room for two entries
    load_terrain(specs[1])
    assert len(_entries(cache_on)) == 2
    old = time.time() - 100
    os.utime(first, (old, old))
    second = cache_on / f"{tcache.cache_key(specs[1])}{tcache.SUFFIX}"
    os.utime(second, (old - 50, old - 50))
    load_terrain(specs[0])  # a hit refreshes the entry: now the second is the oldest
    assert len(parses) == 2
    stale = cache_on / ".left-by-a-killed-writer.tmp"
    stale.write_bytes(b"x")
    os.utime(stale, (old - 1e4, old - 1e4))
    load_terrain(specs[2])
    names = {p.name for p in _entries(cache_on)}
    assert names == {first.name, f"{tcache.cache_key(specs[2])}{tcache.SUFFIX}"}
    assert not stale.exists()


def test_adjacency_order_survives_the_entry(cache_on: Path, tmp_path: Path) -> None:
    # nodes a, b, c; edges added (b, c), (a, b), (a, c): b's neighbours are c, a. Rebuilt
    # from g.edges() order, (a, b), (a, c), (b, c), b's would be a, c.
    g = nx.Graph(crs="EPSG:32618", origin_xy=(1.5, 2.5))
    for i, n in enumerate("abc"):
        g.add_node(n, x=float(i), y=0.5 * i, tags={"highway": ["crossing", "stop"]} if i else {})
    g.add_edge("b", "c", length_m=1.0, name="Main")
    g.add_edge("a", "b", length_m=2.0)
    g.add_edge("a", "c", length_m=3.0)
    terrain = Terrain(name="abc", graph=g, source="abc.osm", notes=("built by hand",))
    naive = nx.Graph()
    naive.add_nodes_from(g.nodes(data=True))
    naive.add_edges_from(g.edges(data=True))
    assert list(naive.adj["b"]) != list(g.adj["b"])  # the trap is real
    path = cache_on / f"{'1' * 64}{tcache.SUFFIX}"
    tcache._write(terrain, "1" * 64, path)
    back = tcache._read(path, "1" * 64)
    assert back is not None
    assert snapshot(back) == snapshot(terrain)
    assert list(back.graph.adj["b"]) == ["c", "a"]


@needs_shared
def test_unicamp_cold_and_warm(
    cache_on: Path, parses: list[str], shared_data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a real extract: consolidation, merged tags and street names, thousands of nodes
    from mavsim.sim import simulate

    sc = _osm_scenario("unicamp", shared_data / "osm" / "unicamp.osm", segments=5, seed=11)
    fresh = _fresh(sc.terrain, monkeypatch)
    cold = load_terrain(sc.terrain)
    warm = load_terrain(sc.terrain)
    assert parses == ["unicamp.osm", "unicamp.osm"]
    assert snapshot(warm) == snapshot(cold) == snapshot(fresh)
    assert warm.graph.number_of_nodes() > 1000
    uncached = _uncached_records(sc, 20, "fast", monkeypatch)
    assert simulate(sc, range(20), engine="fast").records == uncached
    assert len(parses) == 3


def test_osmnx_graphml_is_cached_and_mavsim_graphml_is_not(
    cache_on: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import osmnx as ox

    from mavsim.terrain import save_graphml

    written = tmp_path / "blocks-osmnx.graphml"
    ox.save_graphml(ox.graph_from_xml(FIXTURE), written)
    calls = _count_calls(monkeypatch, "load_graphml")
    spec = TerrainSpec(kind="graphml", file=str(written))
    cold = load_terrain(spec)
    warm = load_terrain(spec)
    assert calls == ["blocks-osmnx.graphml"]
    assert snapshot(warm) == snapshot(cold) == snapshot(_fresh(spec, monkeypatch))
    assert len(_entries(cache_on)) == 1
    # mavsim's own GraphML is the terrain itself: read directly, nothing cached
    own = tmp_path / "blocks-mavsim.graphml"
    save_graphml(cold, own)
    again = load_terrain(TerrainSpec(kind="graphml", file=str(own)))
    assert terrain_hash(again) == terrain_hash(cold)
    assert len(_entries(cache_on)) == 1
