"""Item 6: city-scale maps and big swarms (issue 18).

(a) the DES at m = 10, 1000 and 10,000 (paper, k = 10, p = q = 0.2, 10 x 10 grid): time
    per replication and per MAV decision (recognition and advice decisions), and the ratio
    of the cost per decision at m = 10,000 to that at m = 10;
(b) per-replication cost of both engines on a 150 x 150 grid against the 10 x 10 grid
    (paper, m = 11, k = 10; prepare excluded, each engine warmed up first);
(c) ``prepare`` (terrain build, landmark selection, landmark adjacency) of a 100,000-node
    street graph: a 316 x 316 grid (all landmarks) and the synthetic city of
    :mod:`city` (a perturbed street lattice with scattered ids, intersections as
    landmarks), each in a fresh interpreter;
(d) the offline city-sized OSM pipeline: the synthetic city written as an ``.osm`` file,
    read by the real loader (osmnx) into an empty terrain cache, read again (a hit),
    landmark selection and graph, a small sweep and a replay, each stage's wall time and
    the peak resident memory after it, in a child.

CPU time is reported beside wall time where the machine is shared: ratios in one run are
what counts.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench_util import Ratio, Section, maxrss_mb, paper_scenario, run_child

#: Street nodes of the synthetic city (about; intersections and intermediate way nodes).
CITY_NODES = 100_000


def _cpu_per_rep(sc: Any, pr: Any, engine: str, reps: int) -> tuple[float, Any]:
    from mavsim.sim import simulate

    simulate(sc, range(10**6, 10**6 + min(reps, 20)), engine=engine, prepared=pr)  # warm-up
    t0 = time.process_time()
    res = simulate(sc, range(reps), engine=engine, prepared=pr)
    return (time.process_time() - t0) / reps, res


def swarms(quick: bool) -> Section:
    """Item 6a: DES cost per MAV decision as the swarm grows."""
    from mavsim.sim.prepare import prepare

    sa = Section("6a", "DES with big swarms (paper, k=10, p=q=0.2, 10x10 grid)")
    per_decision: dict[int, float] = {}
    for m in (10, 1000) if quick else (10, 1000, 10_000):
        sc = paper_scenario(m=m)
        pr = prepare(sc)
        reps = max(2, min(400, int((40_000 if quick else 200_000) / m)))
        per_rep, res = _cpu_per_rep(sc, pr, "des", reps)
        decisions = sum(r.advice_decisions + r.recognition_decisions for r in res.records)
        per_decision[m] = per_rep * reps / decisions
        sa.rows.append(
            {
                "m": m,
                "replications": reps,
                "cpu_ms_per_rep": round(1e3 * per_rep, 3),
                "mav_decisions_per_rep": round(decisions / reps, 1),
                "cpu_us_per_mav_decision": round(1e6 * per_decision[m], 3),
                "events_per_rep": round(sum(r.events for r in res.records) / reps),
            }
        )
    top = max(per_decision)
    sa.ratios.append(
        Ratio(
            "6a",
            f"DES cost per MAV decision, m={top} / m=10",
            per_decision[top] / per_decision[10],
            3.0,
            False,
        )
    )
    sa.notes.append(
        "MAV decisions: recognition and advice decisions (one per deciding MAV per decision "
        "point). With the ideal radio a vote reads the group's counts, so the work per "
        "decision stays flat; at m=10 the per-replication setup (streams, plan, record) is "
        "spread over few decisions, hence its higher cost per decision. A lossy radio "
        "sends m(m-1) messages per decision point: its cost grows with the messages, which "
        "the records count."
    )
    return sa


def grids(quick: bool) -> Section:
    """Item 6b: per-replication cost at 150 x 150 against 10 x 10, both engines."""
    from mavsim.sim.prepare import prepare

    sb = Section("6b", "per-replication cost, 150x150 grid against 10x10 (paper, m=11, k=10)")
    cost: dict[tuple[int, str], float] = {}
    for n in (10, 150):
        sc = paper_scenario(rows=n)
        pr = prepare(sc)
        row: dict[str, Any] = {"grid": f"{n}x{n}"}
        for engine, reps in (("des", 100 if quick else 400), ("fast", 500 if quick else 4000)):
            cost[(n, engine)], _ = _cpu_per_rep(sc, pr, engine, reps)
            row[f"{engine}_cpu_ms_per_rep"] = round(1e3 * cost[(n, engine)], 4)
            row[f"{engine}_reps"] = reps
        sb.rows.append(row)
    for engine in ("des", "fast"):
        sb.ratios.append(
            Ratio(
                "6b",
                f"{engine} per-replication cost, 150x150 / 10x10",
                cost[(150, engine)] / cost[(10, engine)],
                5.0,
                False,
            )
        )
    sb.ratios.append(
        Ratio(
            "6b",
            "fast / des per replication, 150x150",
            cost[(150, "des")] / cost[(150, "fast")],
            10.0,
        )
    )
    sb.notes.append(
        "CPU time of the replications alone (prepare excluded, after a warm-up of other "
        "replications). On the 150x150 grid (22,500 landmarks) nearly every replication "
        "draws endpoints not met before; the fast engine builds the plans of all new "
        "endpoint pairs of a call together (bounded breadth-first layers and the layered "
        "least-length programme, vectorised across pairs), so a new plan costs a few "
        "microseconds rather than a Python search of its own."
    )
    return sb


def _child_prepare(kind: str, nodes: int) -> dict[str, Any]:
    """In a child: load (or build) and prepare a street graph of about `nodes` nodes."""
    from mavsim.scenario import scenario_from_dict
    from mavsim.sim.prepare import prepare

    t0 = time.perf_counter()
    c0 = time.process_time()
    if kind == "grid":
        side = round(nodes**0.5)
        sc = paper_scenario(rows=side, k=5)
        prepared = prepare(sc)
    else:
        from city import city_lattice, lattice_terrain

        terrain = lattice_terrain(city_lattice(nodes))
        t0, c0 = time.perf_counter(), time.process_time()  # the synthetic build is not timed
        data = {
            "name": "city",
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 2, "cols": 2, "spacing_m": 1.0},
            "landmarks": {"select": "intersections"},
            "mission": {"kind": "path", "segments": 5},
        }
        prepared = prepare(scenario_from_dict(data, source="<benchmark>"), terrain=terrain)
    lg = prepared.lgraph
    assert lg is not None
    return {
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,
        "nodes": prepared.terrain.graph.number_of_nodes(),
        "landmarks": len(lg.landmarks),
        "edges": lg.graph.number_of_edges(),
        "rss_mb": maxrss_mb(),
    }


def prepares(quick: bool) -> Section:
    """Item 6c: prepare of a 100,000-node street graph."""
    sc = Section("6c", "prepare of a 100,000-node street graph (terrain, landmarks, adjacency)")
    nodes = 20_000 if quick else CITY_NODES
    walls = []
    for kind, what in (("grid", "grid, all landmarks"), ("city", "synthetic city, intersections")):
        got = run_child("bench_city", "prepare", kind, str(nodes))
        walls.append(got["wall_s"])
        sc.rows.append(
            {
                "graph": what,
                "nodes": got["nodes"],
                "landmarks": got["landmarks"],
                "landmark_edges": got["edges"],
                "prepare_wall_s": round(got["wall_s"], 2),
                "prepare_cpu_s": round(got["cpu_s"], 2),
                "peak_rss_mb": round(got["rss_mb"]),
            }
        )
    if not quick:
        sc.ratios.append(Ratio("6c", "prepare, 100,000-node grid", walls[0], 10.0, False, "s"))
        sc.ratios.append(Ratio("6c", "prepare, 100,000-node city", walls[1], 10.0, False, "s"))
    sc.notes.append(
        "Each in a fresh interpreter. The grid's time includes building it (networkx); the "
        "city's excludes drawing the synthetic plan and includes the street arrays, the "
        "landmark graph and the street index. Peak RSS is the whole child's."
    )
    return sc


def _stage(stages: list[dict[str, Any]], name: str, t0: float, **extra: Any) -> float:
    now = time.perf_counter()
    rss = maxrss_mb()
    stages.append(
        {"stage": name, "wall_s": round(now - t0, 2), "peak_rss_mb": round(rss), **extra}
    )
    return now


def _child_osm(nodes: int) -> dict[str, Any]:
    """In a child: the OSM pipeline on a synthetic city of about `nodes` nodes."""
    from city import city_lattice, write_osm

    from mavsim.batch import run_sweep
    from mavsim.flight import reconstruct
    from mavsim.scenario import scenario_from_dict
    from mavsim.sim.prepare import prepare
    from mavsim.terrain import load_terrain, terrain_hash

    stages: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="mavsim-city-") as tmp:
        t = time.perf_counter()
        city = city_lattice(nodes)
        path = Path(tmp) / "city.osm"
        size = write_osm(city, path)
        t = _stage(stages, "write .osm", t, what=f"{city.nodes:,} nodes, {size / 1e6:.0f} MB")
        data = {
            "name": "city",
            "model": "paper",
            "terrain": {"kind": "osm", "file": str(path)},
            "landmarks": {"select": "intersections"},
            "mission": {"kind": "path", "segments": 5},
            "swarm": {"size": 5},
            "errors": {"recognition": 0.1, "advice": 0.1},
            "run": {"replications": 200, "seed": 18},
        }
        scenario = scenario_from_dict(data, source="<benchmark>")
        # an empty terrain cache of its own: the first load is cold, every later one a hit
        os.environ["MAVSIM_CACHE_DIR"] = str(Path(tmp) / "cache")
        os.environ["MAVSIM_TERRAIN_CACHE"] = "on"
        cold = load_terrain(scenario.terrain)
        entries = list((Path(tmp) / "cache" / "terrains").glob("*.json.gz"))
        t = _stage(
            stages,
            "cold load (osmnx, then cached)",
            t,
            what=f"{cold.graph.number_of_nodes():,} nodes; "
            f"entry {sum(e.stat().st_size for e in entries) / 1e6:.1f} MB",
        )
        terrain = load_terrain(scenario.terrain)
        assert terrain_hash(terrain) == terrain_hash(cold)
        t = _stage(stages, "warm load (a new load_terrain)", t, what="a cache hit")
        prepared = prepare(scenario, terrain=terrain)
        assert prepared.lgraph is not None
        t = _stage(
            stages,
            "landmarks and landmark graph",
            t,
            what=f"{len(prepared.lgraph.landmarks):,} landmarks",
        )
        result = run_sweep(
            scenario,
            {"swarm.size": [1, 5]},
            out_dir=Path(tmp) / "sweep",
            replications=200,
            workers=1,
        )
        done = int(result.summary["replications"].sum())
        t = _stage(stages, "sweep (swarm.size 1, 5; 1 worker)", t, what=f"{done} replications")
        flight = reconstruct(scenario, 0)
        from mavsim.viewer import write_html

        write_html(flight, Path(tmp) / "flight.html")
        _stage(stages, "replay (rebuild replication 0, HTML viewer)", t, what="")
    return {"stages": stages}


def osm_city(quick: bool) -> Section:
    """Item 6d: the offline city-sized OSM benchmark."""
    sd = Section("6d", "offline city-sized OSM pipeline (synthetic perturbed lattice)")
    nodes = 10_000 if quick else CITY_NODES
    try:
        got = run_child("bench_city", "osm", str(nodes), timeout_s=3600.0)
    except RuntimeError as exc:
        sd.skipped = f"the pipeline failed: {str(exc).splitlines()[-1][:200]}"
        return sd
    sd.rows = got["stages"]
    sd.notes.append(
        "One child process; peak_rss_mb is the child's peak resident memory after each "
        "stage (VmHWM, monotonic). The .osm file (ways with highway and name tags, "
        "one-ways, dead ends, traffic signals) is generated in a temporary folder and "
        "removed; the loader is mavsim's osm source (osmnx graph_from_xml, simplification, "
        "projection, consolidation at the default 10 m)."
    )
    sd.notes.append(
        "The child's terrain cache is an empty temporary folder. Cold load: hashing the "
        "file, osmnx's pipeline and writing the cache entry. Warm load: a new load_terrain "
        "of the same file in the same process (hashing it and reading the entry; osmnx is "
        "already imported here, while a new process would not import it at all). "
        "Landmarks: landmark selection and the landmark graph on the warm terrain. Sweep "
        "and replay each load the terrain again, from the cache: their times are the "
        "replications and the rebuild of replication 0 with its HTML page."
    )
    return sd


def run(quick: bool) -> list[Section]:
    return [swarms(quick), grids(quick), prepares(quick), osm_city(quick)]


def _child(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("prepare", "osm"))
    ap.add_argument("rest", nargs="+")
    args = ap.parse_args(argv)
    if args.what == "prepare":
        out = _child_prepare(args.rest[0], int(args.rest[1]))
    else:
        out = _child_osm(int(args.rest[0]))
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        raise SystemExit(_child(sys.argv[2:]))
    for section in run("--quick" in sys.argv):
        print(section)
