"""The fault of the terrain cache's absence: a city's OSM file parsed again by every process.

Before the cache, each ``load_terrain`` of a ``.osm`` file (every ``mavsim run``, sweep
worker, ``show`` and ``replay``) imported osmnx and ran its parser and the whole pipeline
again: about 20 s for a 95,000-node city. Here a second process, a sweep's worker
processes and the rebuild of a replication must get the terrain without osmnx. These
tests import nothing of the cache module, so they run unchanged against older code.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from conftest import REPO

from mavsim.scenario import TerrainSpec
from mavsim.terrain import load_terrain

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"


def _osm_copy(tmp_path: Path) -> Path:
    path = tmp_path / "blocks.osm"
    path.write_bytes(FIXTURE.read_bytes())
    return path


def _env(tmp_path: Path) -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": str(REPO),
        "MAVSIM_TERRAIN_CACHE": "on",
        "MAVSIM_CACHE_DIR": str(tmp_path / "cache"),
    }


_PROBE = """
import json, sys, time
from mavsim.scenario import TerrainSpec
from mavsim.terrain import load_terrain, terrain_hash
t0 = time.perf_counter()
t = load_terrain(TerrainSpec(kind="osm", file=sys.argv[1]))
print(json.dumps({"s": time.perf_counter() - t0, "osmnx": "osmnx" in sys.modules,
                  "hash": terrain_hash(t)}))
"""


def _probe(path: Path, env: dict[str, str]) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, str(path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    out: dict[str, Any] = json.loads(done.stdout)
    return out


def test_a_second_process_does_not_parse_the_file_again(tmp_path: Path) -> None:
    # the regression test of the fault: on the old code the second process imports osmnx
    # and runs the whole pipeline again, as slowly as the first
    env = _env(tmp_path)
    path = _osm_copy(tmp_path)
    first = _probe(path, env)
    second = _probe(path, env)
    assert first["osmnx"]
    assert not second["osmnx"]
    assert second["hash"] == first["hash"]
    # the first includes importing osmnx and its pipeline (about 2 s here); the second
    # hashes 5 kB and reads a 1 kB entry
    assert second["s"] < 0.25 * first["s"], (first["s"], second["s"])


_NO_OSMNX = "raise ImportError('osmnx must not be imported: the terrain is in the cache')\n"

_SWEEP = """
import json, sys
from pathlib import Path
from mavsim.batch import run_sweep
from mavsim.flight import reconstruct
from mavsim.scenario import scenario_from_dict
data = {"name": "blocks", "model": "paper", "terrain": {"kind": "osm", "file": sys.argv[1]},
        "landmarks": {"select": "intersections"}, "mission": {"kind": "path", "segments": 3},
        "run": {"seed": 3}}
sc = scenario_from_dict(data)
res = run_sweep(sc, {"swarm.size": [1, 3]}, out_dir=Path(sys.argv[2]), replications=8,
                workers=2, quiet=True)
flight = reconstruct(sc, 0)
print(json.dumps({"reps": int(res.summary["replications"].sum()),
                  "nodes": flight.terrain.graph.number_of_nodes()}))
"""


def test_sweep_workers_and_replays_read_the_cache(tmp_path: Path) -> None:
    # osmnx made unimportable in every process: after one load has filled the cache, a
    # sweep's two worker processes and the rebuild of a replication need no osmnx at all
    env = _env(tmp_path)
    path = _osm_copy(tmp_path)
    nodes = _probe(path, env)
    assert nodes["osmnx"]
    poison = tmp_path / "poison" / "osmnx"
    poison.mkdir(parents=True)
    (poison / "__init__.py").write_text(_NO_OSMNX)
    env["PYTHONPATH"] = os.pathsep.join([str(poison.parent), str(REPO)])
    done = subprocess.run(
        [sys.executable, "-c", _SWEEP, str(path), str(tmp_path / "sweep")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    got = json.loads(done.stdout.splitlines()[-1])
    assert got["reps"] == 16
    assert got["nodes"] == load_terrain(TerrainSpec(kind="osm", file=str(path))).graph.order()


def test_two_processes_filling_one_key_at_once(tmp_path: Path) -> None:
    # two workers of a sweep start on a cold cache: both write the same key, atomically
    env = _env(tmp_path)
    path = _osm_copy(tmp_path)
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _PROBE, str(path)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err for _, err in outs]
    hashes = {json.loads(out)["hash"] for out, _ in outs}
    folder = tmp_path / "cache" / "terrains"
    assert len(hashes) == 1
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []
    third = _probe(path, env)
    assert not third["osmnx"]
    assert {third["hash"]} == hashes
