"""Profile of the DES: where its time goes (cProfile, own time per function).

Three workloads: the paper validation configuration (m = 11, k = 10), the mavsim-java
model on the 10 x 10 grid (m = 10) and on the legacy carleton map (m = 30, when the shared
data is present), all on prepared scenarios. The table lists the functions with the
largest own (``tottime``) share.
"""

from __future__ import annotations

import cProfile
import pstats

from bench_util import Section, have_legacy, java_scenario, legacy_terrain, paper_scenario


def _profile(label: str, sc, reps: int, top: int) -> list[dict]:
    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    pr = prepare(sc)
    simulate(sc, range(3), engine="des", prepared=pr)  # warm-up
    prof = cProfile.Profile()
    prof.enable()
    simulate(sc, range(reps), engine="des", prepared=pr)
    prof.disable()
    st = pstats.Stats(prof)
    total = st.total_tt  # type: ignore[attr-defined]
    rows = []
    entries = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)  # type: ignore[attr-defined]
    for (file, line, func), (_cc, ncalls, tottime, cumtime, _callers) in entries[:top]:
        short = file.split("site-packages/")[-1]
        if "mavsim/" in short:
            short = "mavsim/" + short.split("mavsim/", 1)[1]
        rows.append(
            {
                "workload": label,
                "function": f"{short}:{line}({func})",
                "calls": ncalls,
                "own_share": f"{100 * tottime / total:.1f}%",
                "cum_share": f"{100 * cumtime / total:.1f}%",
            }
        )
    return rows


def run(quick: bool) -> list[Section]:
    sec = Section("P", "DES profile (cProfile; own time share of the top functions)")
    top = 8
    sec.rows += _profile("paper m=11 k=10", paper_scenario(), 100 if quick else 300, top)
    grid = {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0}
    lm = {"select": "random", "fraction": 0.25, "per_replication": True}
    sec.rows += _profile(
        "java grid10 m=10", java_scenario(grid, lm, m=10, p=0.1), 20 if quick else 60, top
    )
    if have_legacy("carleton"):
        carleton = java_scenario(legacy_terrain("carleton"), {"select": "file"}, m=30, p=0.1)
        sec.rows += _profile("java carleton m=30", carleton, 1 if quick else 2, top)
    sec.notes.append(
        "Before/after: at commit b1bdefe0 the paper workload spent 21% of its time "
        "(cumulative) in mavsim/terrain/landmarks.py hop_distances, called by "
        "make_mission for every replication; commit 3edd349a (an all-pairs hop table kept "
        "by the landmark graph) removed it from the top (DES 1.4 -> 1.0 ms per replication "
        "on this workload). On grids the mavsim-java DES used to search the street "
        "distances among all of each replication's landmarks (a landmark x node table, "
        "about a quarter of its time, cumulative, on 'java grid10'); a tour now searches "
        "from its stops only, with the rows kept per terrain in a bounded cache "
        "(street_rows_m: 21% -> 2% of that workload, 3.1 -> 1.0 ms per replication). "
        "The rows above are this run's; the DES lives in mavsim/models/paper/des.py and "
        "mavsim/models/java/des.py."
    )
    sec.notes.append(
        "cProfile inflates the cost of small Python functions; read shares, not absolute times."
    )
    return [sec]
