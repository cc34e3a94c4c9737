"""Item 4: the full paper sweep of the reproduction (issue 6) with ``--engine auto``.

5 maps (grid10, grid25, carleton, paris, unicamp) x p = q in {0.1, 0.2, 0.3} x m in
{1, 3, 5, 7, 10, 15, 20, 30} x 100 replications = 12,000 runs of the mavsim-java model, on
all cores, through :func:`mavsim.batch.run_sweep` (one sweep over m per map and p, since
a sweep grid is a product and p = q is not): process pool, Parquet shards, summaries,
exactly what ``mavsim sweep`` / ``mavsim paper`` do. ``--quick`` runs 10 replications per
cell. Without the shared legacy maps only the two grids run (noted).
"""

from __future__ import annotations

import os
import tempfile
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


def run(quick: bool) -> list[Section]:
    from mavsim import batch

    reps = 10 if quick else 100
    sec = Section("4", f"paper sweep, mavsim-java, engine auto, all cores ({reps} reps/cell)")
    total_runs = 0
    total_wall = 0.0
    engines: set[str] = set()
    missing = []
    with tempfile.TemporaryDirectory(prefix="mavsim-bench-sweep-") as tmp:
        for name in MAPS:
            spec = _map(name)
            if spec is None:
                missing.append(name)
                continue
            map_wall = 0.0
            for p in P_VALUES:
                sc = java_scenario(spec[0], spec[1], m=1, p=p)
                out = Path(tmp) / f"{name}-p{p:g}"
                res, wall = timed(
                    lambda sc=sc, out=out: batch.run_sweep(
                        sc,
                        {"swarm.size": M_VALUES},
                        replications=reps,
                        out_dir=out,
                        engine="auto",
                        quiet=True,
                    )
                )
                if not res.ok:
                    raise RuntimeError(
                        f"sweep {name} p={p} failed: " + "; ".join(batch.iter_failures(res))
                    )
                rows = batch.read_rows(out, columns=["cell", "replication", "engine"])
                engines.update(rows["engine"].unique().tolist())
                map_wall += wall
                total_runs += len(rows)
            total_wall += map_wall
            sec.rows.append(
                {
                    "map": name,
                    "runs": reps * len(P_VALUES) * len(M_VALUES),
                    "wall_s": round(map_wall, 2),
                }
            )
    sec.rows.append(
        {
            "map": "all",
            "runs": total_runs,
            "wall_s": round(total_wall, 2),
            "engines": ",".join(sorted(engines)),
        }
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
        f"mavsim.batch.run_sweep, workers = all {os.cpu_count()} cores; 15 sweeps (one per "
        "map and p), each starting its own process pool and pilot run."
    )
    if quick:
        sec.notes.append(
            f"--quick: {reps} replications per cell ({total_runs} runs, "
            f"{total_wall:.1f} s); the 60 s target is for the full 12,000."
        )
    if missing:
        sec.notes.append("skipped (shared legacy maps absent): " + ", ".join(missing))
    return [sec]
