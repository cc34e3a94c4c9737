"""The OSM download path, for real, against a local server that answers like Overpass.

A ThreadingHTTPServer on 127.0.0.1 serves the fixture's data as Overpass JSON at
``/api/interpreter`` and a Nominatim search result (a polygon around the fixture) at
``/nominatim/search``; ``MAVSIM_OVERPASS_URL`` / ``MAVSIM_NOMINATIM_URL`` point osmnx at
it. Checked: the graph equals the one from the XML file, a second load is served from
osmnx's cache in ``MAVSIM_CACHE_DIR`` (the server's hit count stays put, also with the
server shut down), and failures are fast: a closed port, and a server that accepts
connections but never answers (TerrainError in under 10 s with osmnx's default timeout
replaced, the message naming the place and ``terrain.file``; in the default tier with the
deadline lowered to 1 s, and the default timeouts checked as values).
"""

from __future__ import annotations

import json
import socket
import threading
import time
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from conftest import REPO

from mavsim.errors import TerrainError
from mavsim.scenario import TerrainSpec
from mavsim.terrain import load_terrain, terrain_hash

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"
WEST, SOUTH, EAST, NORTH = 6.999, 44.999, 7.006, 45.007  # around every fixture node
PLACE = "Blocksville, Testland"


def overpass_json(path: Path) -> dict:
    """The OSM XML file as the Overpass API's JSON (``[out:json]``) would return it."""
    root = ET.parse(path).getroot()
    elements: list[dict] = []
    for el in root:
        tags = {t.get("k"): t.get("v") for t in el.findall("tag")}
        if el.tag == "node":
            item = {
                "type": "node",
                "id": int(el.get("id")),
                "lat": float(el.get("lat")),
                "lon": float(el.get("lon")),
            }
        elif el.tag == "way":
            item = {
                "type": "way",
                "id": int(el.get("id")),
                "nodes": [int(nd.get("ref")) for nd in el.findall("nd")],
            }
        else:
            continue
        if tags:
            item["tags"] = tags
        elements.append(item)
    return {"version": 0.6, "generator": "Overpass API (mavsim test)", "elements": elements}


def nominatim_json() -> list[dict]:
    ring = [[WEST, SOUTH], [EAST, SOUTH], [EAST, NORTH], [WEST, NORTH], [WEST, SOUTH]]
    return [
        {
            "place_id": 1,
            "licence": "test",
            "osm_type": "relation",
            "osm_id": 1,
            "lat": str((SOUTH + NORTH) / 2),
            "lon": str((WEST + EAST) / 2),
            "class": "boundary",
            "type": "administrative",
            "place_rank": 16,
            "importance": 0.5,
            "addresstype": "city",
            "name": "Blocksville",
            "display_name": PLACE,
            "boundingbox": [str(SOUTH), str(NORTH), str(WEST), str(EAST)],
            "geojson": {"type": "Polygon", "coordinates": [ring]},
        }
    ]


class FakeOSM:
    """A loopback server that answers like Overpass and Nominatim, counting requests."""

    def __init__(self, overpass: dict | None = None, nominatim: list | None = None) -> None:
        self.hits: Counter[str] = Counter()
        body_overpass = json.dumps(overpass_json(FIXTURE) if overpass is None else overpass)
        body_nominatim = json.dumps(nominatim_json() if nominatim is None else nominatim)
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def _send(self, body: bytes, kind: str = "application/json") -> None:
                self.send_response(200)
                self.send_header("Content-Type", kind)
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def do_GET(self) -> None:
                if self.path.startswith("/nominatim/search"):
                    outer.hits["nominatim"] += 1
                    self._send(body_nominatim.encode())
                else:
                    outer.hits["other"] += 1
                    self.send_error(404)

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length", 0))
                self.rfile.read(length)
                if self.path == "/api/interpreter":
                    outer.hits["overpass"] += 1
                    self._send(body_overpass.encode())
                else:
                    outer.hits["other"] += 1
                    self.send_error(404)

            def log_message(self, *args: object) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.server.server_address[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


def _point_at(srv: FakeOSM, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("MAVSIM_OVERPASS_URL", f"http://127.0.0.1:{srv.port}/api")
    monkeypatch.setenv("MAVSIM_NOMINATIM_URL", f"http://127.0.0.1:{srv.port}/nominatim/")
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    monkeypatch.delenv("MAVSIM_OSM_TIMEOUT_S", raising=False)


@pytest.fixture
def fake_osm(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[FakeOSM]:
    srv = FakeOSM()
    _point_at(srv, monkeypatch, tmp_path)
    try:
        yield srv
    finally:
        srv.close()


@pytest.fixture(scope="module")
def from_file() -> object:
    return load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE)))


def test_bbox_download_then_cache(fake_osm: FakeOSM, tmp_path: Path, from_file: object) -> None:
    spec = TerrainSpec(kind="osm", bbox=(WEST, SOUTH, EAST, NORTH))
    t = load_terrain(spec)
    assert fake_osm.hits["overpass"] == 1
    assert set(t.graph.nodes) == set(from_file.graph.nodes)
    assert terrain_hash(t) == terrain_hash(from_file)
    assert "downloaded bbox" in t.notes[0]
    assert any((tmp_path / "cache").iterdir())
    again = load_terrain(spec)
    assert fake_osm.hits["overpass"] == 1  # served from the cache
    assert terrain_hash(again) == terrain_hash(t)
    fake_osm.close()  # and it keeps working with the server gone
    assert terrain_hash(load_terrain(spec)) == terrain_hash(t)


def test_place_download_geocodes_then_caches(fake_osm: FakeOSM, from_file: object) -> None:
    spec = TerrainSpec(kind="osm", place=PLACE)
    t = load_terrain(spec)
    assert fake_osm.hits["nominatim"] == 1
    assert fake_osm.hits["overpass"] == 1
    assert set(t.graph.nodes) == set(from_file.graph.nodes)
    assert t.name == "Blocksville"
    load_terrain(spec)
    assert fake_osm.hits == Counter({"nominatim": 1, "overpass": 1})


def test_point_download(fake_osm: FakeOSM, from_file: object) -> None:
    t = load_terrain(TerrainSpec(kind="osm", point=(45.0025, 7.0025), dist_m=900.0))
    assert fake_osm.hits["overpass"] == 1
    assert set(t.graph.nodes) == set(from_file.graph.nodes)


def test_empty_answers_are_clear(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    srv = FakeOSM(overpass={"version": 0.6, "elements": []}, nominatim=[])
    _point_at(srv, monkeypatch, tmp_path)
    try:
        with pytest.raises(TerrainError, match="no usable street network for bbox"):
            load_terrain(TerrainSpec(kind="osm", bbox=(WEST, SOUTH, EAST, NORTH)))
        with pytest.raises(TerrainError) as err:
            load_terrain(TerrainSpec(kind="osm", place=PLACE))
        assert f"no usable street network for place {PLACE!r}" in str(err.value)
        assert "local OSM XML file as terrain.file" in str(err.value)
    finally:
        srv.close()


@pytest.mark.parametrize("bbox", [(7.0, 45.0, 6.9, 45.1), (7.0, 45.1, 7.1, 45.0), (0, 89, 1, 91)])
def test_bad_bbox_is_refused_before_any_request(bbox: tuple) -> None:
    with pytest.raises(TerrainError, match=r"west < east and south < north"):
        load_terrain(TerrainSpec(kind="osm", bbox=bbox))


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_closed_port_fails_fast_and_says_what_to_do(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    port = _closed_port()
    monkeypatch.setenv("MAVSIM_OVERPASS_URL", f"http://127.0.0.1:{port}/api")
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    started = time.monotonic()
    with pytest.raises(TerrainError) as err:
        load_terrain(TerrainSpec(kind="osm", bbox=(WEST, SOUTH, EAST, NORTH)))
    assert time.monotonic() - started < 10
    message = str(err.value)
    assert f"bbox [{WEST}, {SOUTH}, {EAST}, {NORTH}]" in message
    assert "local OSM XML file as terrain.file" in message
    assert "terrain.file" in message


def _silent_server_fails(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, timeout_s: str | None
) -> tuple[TerrainError, float]:
    """Download a place from a server that accepts TCP connections (kernel backlog) but
    never reads or answers; the error and the seconds it took."""
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(16)
    port = silent.getsockname()[1]
    monkeypatch.setenv("MAVSIM_OVERPASS_URL", f"http://127.0.0.1:{port}/api")
    monkeypatch.setenv("MAVSIM_NOMINATIM_URL", f"http://127.0.0.1:{port}/nominatim/")
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    if timeout_s is None:
        monkeypatch.delenv("MAVSIM_OSM_TIMEOUT_S", raising=False)
    else:
        monkeypatch.setenv("MAVSIM_OSM_TIMEOUT_S", timeout_s)
    started = time.monotonic()
    try:
        with pytest.raises(TerrainError) as err:
            load_terrain(TerrainSpec(kind="osm", place=PLACE))
    finally:
        silent.close()
    return err.value, time.monotonic() - started


def test_silent_server_times_out_within_10_s(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """With the default timeouts (6 s per read): the slow tier's end-to-end check."""
    error, took_s = _silent_server_fails(monkeypatch, tmp_path, None)
    assert took_s < 10
    assert repr(PLACE) in str(error)
    assert "terrain.file" in str(error)


def test_silent_server_times_out_at_a_lowered_deadline(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """The same silent server with MAVSIM_OSM_TIMEOUT_S=1: the download ends at the lowered
    deadline (the reads get 1 s too; their default of 6 s is checked as a value below)."""
    error, took_s = _silent_server_fails(monkeypatch, tmp_path, "1")
    assert 1 <= took_s < 5
    assert repr(PLACE) in str(error)
    assert "terrain.file" in str(error)


def test_the_default_timeouts_are_the_documented_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without MAVSIM_OSM_TIMEOUT_S, osmnx's reads wait 6 s (not its own 180 s) and a
    whole download 60 s, as the module and docs/model.md say."""
    from mavsim.terrain import osm

    monkeypatch.delenv("MAVSIM_OSM_TIMEOUT_S", raising=False)
    assert osm.READ_TIMEOUT_S == 6.0
    assert osm.DEFAULT_TIMEOUT_S == 60.0
    assert osm._timeout_s() == 60.0
    with osm._osmnx_settings() as ox:
        assert ox.settings.requests_timeout == 6.0
    assert osm.__doc__ is not None
    doc = " ".join(osm.__doc__.split())
    assert "(default 60), and each read a timeout of 6 s" in doc
    assert "no network means a :class:`~mavsim.errors.TerrainError` within 10 s" in doc
    model = " ".join((REPO / "docs" / "model.md").read_text(encoding="utf-8").split())
    assert "(`MAVSIM_OSM_TIMEOUT_S`, 60 s by default)" in model


def test_osmnx_settings_are_restored(fake_osm: FakeOSM) -> None:
    import osmnx as ox

    before = (ox.settings.requests_timeout, ox.settings.overpass_url, ox.settings.cache_folder)
    load_terrain(TerrainSpec(kind="osm", bbox=(WEST, SOUTH, EAST, NORTH)))
    after = (ox.settings.requests_timeout, ox.settings.overpass_url, ox.settings.cache_folder)
    assert after == before


def test_bad_timeout_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAVSIM_OSM_TIMEOUT_S", "soon")
    with pytest.raises(TerrainError, match="MAVSIM_OSM_TIMEOUT_S"):
        load_terrain(TerrainSpec(kind="osm", bbox=(WEST, SOUTH, EAST, NORTH)))


def test_cache_dir_from_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from mavsim.terrain.osm import cache_dir

    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "c"))
    assert cache_dir() == tmp_path / "c"
    monkeypatch.delenv("MAVSIM_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "mavsim" / "osmnx"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_dir() == Path.home() / ".cache" / "mavsim" / "osmnx"
