"""Item 3: the mavsim-java carleton tour against the original Java MAVSIM.

All 335 landmarks of the shared legacy carleton map in seeded random order, m = 30,
p = q = 0.1. Each engine runs in its own interpreter (``--child``) so that its peak
resident memory (``VmHWM``) is its own: terrain loading and preparation included,
which is what a user of ``mavsim run`` pays. Time per round is the wall time of the
simulation (preparation excluded, reported apart) over all rounds of all replications:
for ``fast`` a run of >= 400 replications at once, as issue 7 asks.
"""

from __future__ import annotations

import argparse
import json

from bench_util import (
    ORIGINAL_MS_PER_ROUND,
    ORIGINAL_RSS_MB,
    Ratio,
    Section,
    have_legacy,
    java_scenario,
    legacy_terrain,
    maxrss_mb,
    run_child,
    timed,
)


def child(engine: str, reps: int) -> dict[str, float]:
    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    sc = java_scenario(legacy_terrain("carleton"), {"select": "file"}, m=30, p=0.1)
    pr, prep_s = timed(lambda: prepare(sc))
    res, wall = timed(lambda: simulate(sc, range(reps), engine=engine, prepared=pr))
    rounds = sum(r.rounds for r in res.records)
    return {
        "engine": res.engine,
        "reps": reps,
        "prepare_s": prep_s,
        "wall_s": wall,
        "rounds": rounds,
        "rounds_per_rep": rounds / reps,
        "ms_per_round": 1e3 * wall / rounds,
        "round_accuracy": sum(r.round_accuracy for r in res.records) / reps,
        "landmarks": len(pr.landmarks or ()),
        "maxrss_mb": maxrss_mb(),
    }


def run(quick: bool) -> list[Section]:
    sec = Section("3", "mavsim-java carleton tour (335 landmarks, m=30, p=q=0.1) vs the original")
    if not have_legacy("carleton"):
        sec.skipped = "the shared legacy map ../shared/data/mavsim-java/carleton is absent"
        return [sec]
    des = run_child("bench_carleton", "des", "2" if quick else "5")
    fast = run_child("bench_carleton", "fast", "400")
    for r in (des, fast):
        sec.rows.append(
            {
                "engine": r["engine"],
                "replications": r["reps"],
                "rounds_per_rep": round(r["rounds_per_rep"]),
                "wall_s": round(r["wall_s"], 2),
                "ms_per_round": f"{r['ms_per_round']:.3g}",
                "x_original": round(ORIGINAL_MS_PER_ROUND / r["ms_per_round"]),
                "prepare_s": round(r["prepare_s"], 2),
                "peak_rss_mb": round(r["maxrss_mb"]),
                "round_accuracy": round(r["round_accuracy"], 4),
            }
        )
    sec.rows.append(
        {
            "engine": "original Java MAVSIM",
            "replications": 1,
            "ms_per_round": ORIGINAL_MS_PER_ROUND,
            "x_original": 1,
            "peak_rss_mb": ORIGINAL_RSS_MB,
        }
    )
    sec.ratios = [
        Ratio(
            "3",
            "des speed-up per round over the original",
            ORIGINAL_MS_PER_ROUND / des["ms_per_round"],
            50.0,
        ),
        Ratio(
            "3",
            "fast speed-up per round over the original (400 reps)",
            ORIGINAL_MS_PER_ROUND / fast["ms_per_round"],
            5000.0,
        ),
        Ratio(
            "3",
            "des peak resident memory",
            des["maxrss_mb"],
            300.0,
            higher_is_better=False,
            unit="MB",
        ),
        Ratio(
            "3",
            "fast peak resident memory (400 reps)",
            fast["maxrss_mb"],
            300.0,
            higher_is_better=False,
            unit="MB",
        ),
    ]
    sec.notes.append(
        "Peak memory is the whole child process: Python, numpy/scipy/networkx/simpy "
        "imports, the 3511-node terrain, its landmark graph and the next-hop tables "
        "(335 targets x 3511 nodes). The fast engine's per-replication draw buffers grow "
        "with replications x m."
    )
    return [sec]


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--child", nargs=2, metavar=("ENGINE", "REPS"), required=True)
    a = ap.parse_args()
    print(json.dumps(child(a.child[0], int(a.child[1]))))
