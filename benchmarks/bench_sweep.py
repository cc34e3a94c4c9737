"""Item 4: the full paper sweep of the reproduction (issue 6) with ``--engine auto``.

5 maps (grid10, grid25, carleton, paris, unicamp) x p = q in {0.1, 0.2, 0.3} x m in
{1, 3, 5, 7, 10, 15, 20, 30} x 100 replications = 12,000 runs of the mavsim-java model, on
all cores, through :func:`mavsim.batch.run_sweep`, one sweep per map over the tied key
``errors.recognition+errors.advice`` (p = q) and ``swarm.size``: process pool, Parquet
shards, summaries, exactly what ``mavsim sweep`` does. ``--quick`` runs 10 replications per
cell. Without the shared legacy maps only the two grids run (noted).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from bench_util import Ratio, Section, have_legacy, java_scenario, legacy_terrain, timed

MAPS = ("grid10", "grid25", "carleton", "paris", "unicamp")
P_VALUES = (0.1, 0.2, 0.3)
M_VALUES = (1, 3, 5, 7, 10, 15, 20, 30)


def _map(name: str) -> tuple[dict, dict] | None:
    if have_legacy(name):
        terrain = legacy_terrain(name)
    elif name.startswith("grid"):
        n = int(name[4:])
        terrain = {"kind": "grid", "rows": n, "cols": n, "spacing_m": 100.0}
    else:
        return None
    if name.startswith("grid"):
        return terrain, {"select": "random", "fraction": 0.25, "per_replication": True}
    return terrain, {"select": "file"}


def _in_process(sc, reps: int) -> float:
    """Wall time of every cell of one map in this process (one prepare, one core)."""
    from mavsim.scenario import replace_dotted
    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    t0 = time.perf_counter()
    pr = prepare(sc)
    for p in P_VALUES:
        for m in M_VALUES:
            cell = replace_dotted(
                sc, {"swarm.size": m, "errors.recognition": p, "errors.advice": p}
            )
            simulate(cell, range(reps), engine="auto", prepared=pr)
    return time.perf_counter() - t0


def run(quick: bool) -> list[Section]:
    from mavsim import batch

    reps = 10 if quick else 100
    sec = Section("4", f"paper sweep, mavsim-java, engine auto, all cores ({reps} reps/cell)")
    total_runs = 0
    total_wall = 0.0
    total_loop = 0.0
    total_cells = 0.0
    engines: set[str] = set()
    missing = []
    with tempfile.TemporaryDirectory(prefix="mavsim-bench-sweep-") as tmp:
        for name in MAPS:
            spec = _map(name)
            if spec is None:
                missing.append(name)
                continue
            map_wall = 0.0
            # one sweep per map: p = q as one tied grid key, then m
            sc = java_scenario(spec[0], spec[1], m=1, p=P_VALUES[0])
            grid = {"errors.recognition+errors.advice": P_VALUES, "swarm.size": M_VALUES}
            out = Path(tmp) / name
            res, wall = timed(
                lambda sc=sc, out=out, grid=grid: batch.run_sweep(
                    sc, grid, replications=reps, out_dir=out, engine="auto", quiet=True
                )
            )
            if not res.ok:
                raise RuntimeError(f"sweep {name} failed: " + "; ".join(batch.iter_failures(res)))
            rows = batch.read_rows(out, columns=["cell", "replication", "engine"])
            engines.update(rows["engine"].unique().tolist())
            shards = len(list((out / "shards").glob("*.parquet")))
            map_wall += wall
            total_runs += len(rows)
            # the same sweep with whole cells as chunks (--chunk-size), a diagnostic only
            out_cell = Path(tmp) / f"{name}-cells"
            _, cell_wall = timed(
                lambda sc=sc, out=out_cell, grid=grid: batch.run_sweep(
                    sc,
                    grid,
                    replications=reps,
                    out_dir=out,
                    engine="auto",
                    quiet=True,
                    chunk_size=reps,
                )
            )
            total_cells += cell_wall
            loop_s = _in_process(sc, reps)
            total_loop += loop_s
            total_wall += map_wall
            sec.rows.append(
                {
                    "map": name,
                    "runs": reps * len(P_VALUES) * len(M_VALUES),
                    "sweep_wall_s": round(map_wall, 2),
                    "shards": shards,
                    "sweep_whole_cell_chunks_s": round(cell_wall, 2),
                    "one_process_loop_s": round(loop_s, 2),
                }
            )
    sec.rows.append(
        {
            "map": "all",
            "runs": total_runs,
            "sweep_wall_s": round(total_wall, 2),
            "sweep_whole_cell_chunks_s": round(total_cells, 2),
            "one_process_loop_s": round(total_loop, 2),
            "engines": ",".join(sorted(engines)),
        }
    )
    sec.notes.append(
        "one_process_loop_s: the same cells run by simulate() in this process, one core, one "
        "prepare per map and one call per cell (all its replications in one vectorised "
        "batch), writing nothing: the engine's own cost. The sweep cuts each cell into "
        "chunks (shards) sized by a pilot run; the fast engine's cost per replication falls "
        "steeply with the batch size (see item 5c and 3), so small chunks, a new prepare per "
        "cell in each worker, pool start-up and pilots make up the difference. "
        "sweep_whole_cell_chunks_s: the same sweep with chunk_size = replications per cell "
        "(`mavsim sweep --chunk-size`), a diagnostic; the headline is the default."
    )
    sec.ratios = [
        Ratio(
            "4",
            f"sweep wall time ({total_runs} runs)",
            total_wall,
            None if quick else 60.0,
            higher_is_better=False,
            unit="s",
        )
    ]
    sec.notes.append(
        f"mavsim.batch.run_sweep, workers = all {os.cpu_count()} cores; 5 sweeps (one per "
        "map, 24 cells each), each starting its own process pool and pilot run."
    )
    if quick:
        sec.notes.append(
            f"--quick: {reps} replications per cell ({total_runs} runs, "
            f"{total_wall:.1f} s); the 60 s target is for the full 12,000."
        )
    if missing:
        sec.notes.append("skipped (shared legacy maps absent): " + ", ".join(missing))
    return [sec]
