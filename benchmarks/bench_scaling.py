"""Item 5: the cost curve: time per replication as the swarm and the map grow.

(a) swarm size m from 1 to 1000, paper model (k = 10, p = q = 0.2, 10 x 10 grid);
(b) grid size n x n from 10 x 10 to 100 x 100, paper model (m = 11, k = 10);
(c) grid size for the mavsim-java model (tours of 20 landmarks, 25% random landmarks per
    replication, m = 10, p = q = 0.1), time per round and peak RSS, each engine in a fresh
    interpreter; on the largest grid the fast engine also with 4 times the
    replications, whose peak RSS should be the same (the caches are bounded);
(d) issue 18's command, ``mavsim run scenarios/grid10.yaml --set terrain.rows=N --set
    terrain.cols=N --replications 200 --engine des`` (all landmarks, 5 segments), each in
    a fresh interpreter: wall and peak RSS, for this tree and, in the same run, for the
    commit before the compiled graph searches (:data:`BASE_COMMIT`, from ``git archive``).

Preparation (terrain, landmark graph) is excluded and reported apart; each engine gets a
warm-up call first. The DES runs as many replications as fit in about a second.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_util import (
    REPO,
    Ratio,
    Section,
    java_scenario,
    maxrss_mb,
    paper_scenario,
    run_child,
    timed,
)

#: The commit before landmark adjacency and next hops moved to scipy.sparse.csgraph
#: (issue 18): the "before" column of item 5d.
BASE_COMMIT = "731ad6a"

#: Runs the command line in a child and prints its peak RSS as the last line.
_CHILD = (
    "import json, sys\n"
    "from mavsim.cli import main\n"
    "rc = main(sys.argv[1:])\n"
    "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM:')]\n"
    "rss = int(hwm[0].split()[1]) / 1024  # this process's own peak (see maxrss_mb)\n"
    "print(json.dumps({'rc': rc, 'rss_mb': rss}))\n"
)


def _cli_run(tree: Path, n: int, engine: str, reps: int) -> tuple[float, float]:
    """Wall (s, interpreter start included) and peak RSS (MB) of the issue's command."""
    args = [
        "run",
        str(REPO / "scenarios" / "grid10.yaml"),
        "--set",
        f"terrain.rows={n}",
        "--set",
        f"terrain.cols={n}",
        "--replications",
        str(reps),
        "--engine",
        engine,
        "--quiet",
    ]
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=str(tree),
        timeout=1800,
        check=False,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"mavsim {' '.join(args)} failed:\n{proc.stderr[-2000:]}")
    return wall, float(json.loads(proc.stdout.strip().splitlines()[-1])["rss_mb"])


def _base_tree(into: Path) -> Path | None:
    """An export of :data:`BASE_COMMIT` under `into`, or None when git cannot give it."""
    try:
        data = subprocess.run(
            ["git", "-C", str(REPO), "archive", BASE_COMMIT],
            capture_output=True,
            check=True,
            timeout=120,
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(into)], input=data, check=True, timeout=120)
    except (OSError, subprocess.SubprocessError):
        return None
    return into


def city_grids(quick: bool) -> Section:
    """Item 5d: the issue's command at growing grid sizes, before and after."""
    sd = Section("5d", "issue 18's command: grid N x N, all landmarks, 200 DES replications")
    sizes = (50, 100) if quick else (50, 100, 150, 300)
    before_sizes = (50,) if quick else (50, 100)  # 150 x 150 took about 3 minutes before
    with tempfile.TemporaryDirectory(prefix="mavsim-base-") as tmp:
        base = _base_tree(Path(tmp))
        for n in sizes:
            row: dict[str, object] = {"grid": f"{n}x{n}", "nodes": n * n}
            wall, rss = _cli_run(REPO, n, "des", 200)
            row.update(wall_s=round(wall, 1), rss_mb=round(rss))
            fast_wall, fast_rss = _cli_run(REPO, n, "fast", 200)
            row.update(fast_wall_s=round(fast_wall, 1), fast_rss_mb=round(fast_rss))
            if base is not None and n in before_sizes:
                b_wall, b_rss = _cli_run(base, n, "des", 200)
                row.update(before_wall_s=round(b_wall, 1), before_rss_mb=round(b_rss))
                sd.ratios.append(Ratio("5d", f"before / after wall, {n}x{n} des", b_wall / wall))
            sd.rows.append(row)
            if n == 150:
                sd.ratios.append(Ratio("5d", "150x150 des wall", wall, 10.0, False, "s"))
                sd.ratios.append(Ratio("5d", "150x150 des peak RSS", rss, 600.0, False, "MB"))
            if n == 300:
                sd.ratios.append(Ratio("5d", "300x300 des wall", wall, 60.0, False, "s"))
                sd.ratios.append(Ratio("5d", "300x300 des peak RSS", rss, 2048.0, False, "MB"))
    sd.notes.append(
        "Wall includes interpreter start, terrain and landmark-graph build (prepare) and "
        "writing nothing (--quiet). 'before' runs the export of commit "
        f"{BASE_COMMIT} (networkx next-hop trees, dense per-landmark adjacency rows, the "
        "fast engine's per-replication make_mission above 2,500 landmarks) in the same run"
        + ("" if base is not None else "; skipped here: git could not export it")
        + "."
    )
    return sd


def _java_grid_scenario(n: int):
    """Item 5c's scenario on the n x n grid."""
    terrain = {"kind": "grid", "rows": n, "cols": n, "spacing_m": 100.0}
    lm = {"select": "random", "fraction": 0.25, "per_replication": True}
    return java_scenario(terrain, lm, m=10, p=0.1, segments=20)


def _java_child(engine: str, n: int, reps: int, budget_s: float) -> dict[str, float]:
    """One engine on item 5c's n x n grid, in this (fresh) interpreter.

    `reps` replications (the DES: as many as fit in `budget_s`, when `reps` is 0) after a
    10-replication warm-up (first-call imports and set-up; other replications, so the
    timed run searches its own tours' next-hop tables, as any landmark set drawn per
    replication makes it do). Returns ms per round and per replication, rounds per
    replication and the process's peak RSS (MB).
    """
    from mavsim.sim.prepare import prepare

    sc = _java_grid_scenario(n)
    pr = prepare(sc)
    _per_rep(sc, pr, engine, 10, offset=10**6)
    if reps == 0:
        reps = _des_reps(sc, pr, budget_s)
    per_rep_s, rounds = _per_rep(sc, pr, engine, reps)
    return {
        "reps": reps,
        "rounds_per_rep": rounds / reps,
        "ms_per_round": 1e3 * per_rep_s * reps / rounds,
        "ms_per_rep": 1e3 * per_rep_s,
        "rss_mb": maxrss_mb(),
    }


def java_grids(sizes: tuple[int, ...], budget_s: float, n_fast: int) -> Section:
    """Item 5c: the mavsim-java model as the grid grows, each engine in its own child."""
    sec = Section("5c", "scaling with grid size (mavsim-java, tours of 20 landmarks, m=10)")
    for n in sizes:
        des = run_child("bench_scaling", "java", "des", str(n), "0", str(budget_s))
        fast = run_child("bench_scaling", "java", "fast", str(n), str(n_fast), "0")
        sec.rows.append(
            {
                "grid": f"{n}x{n}",
                "rounds_per_rep": round(fast["rounds_per_rep"]),
                "des_ms_per_round": f"{des['ms_per_round']:.3g}",
                "des_reps": int(des["reps"]),
                "des_rss_mb": round(des["rss_mb"]),
                "fast_ms_per_round": f"{fast['ms_per_round']:.3g}",
                "fast_reps": n_fast,
                "fast_rss_mb": round(fast["rss_mb"]),
                "fast_over_des": round(des["ms_per_round"] / fast["ms_per_round"], 1),
            }
        )
    n = sizes[-1]
    many = run_child("bench_scaling", "java", "fast", str(n), str(4 * n_fast), "0")
    sec.ratios.append(
        Ratio(
            "5c",
            f"{n}x{n} fast peak RSS, {4 * n_fast} / {n_fast} replications",
            many["rss_mb"] / fast["rss_mb"],
            1.25,
            False,
        )
    )
    sec.notes.append(
        "Each engine runs in a fresh interpreter (peak RSS is that process's: imports, "
        "terrain, caches and the run) after a 10-replication warm-up on other "
        "replications. A landmark set drawn per replication makes every tour search its "
        "own stops (one scipy Dijkstra search of the streets per leg for the tour's "
        "street distances and one per target for its next-hop table), about as much "
        "work for either engine, so the fast engine gains less here than on fixed "
        "landmark sets. The tables are kept in caches bounded by bytes and the fast "
        "engine walks the replications in batches of bounded tables, so its peak RSS "
        f"stops growing once the caches are full (the ratio: {n}x{n} fast with "
        f"{4 * n_fast} and with {n_fast} replications, "
        f"{round(many['rss_mb'])} and {round(fast['rss_mb'])} MB)."
    )
    return sec


def _per_rep(sc, pr, engine: str, reps: int, offset: int = 0) -> tuple[float, int]:
    from mavsim.sim import simulate

    res, wall = timed(
        lambda: simulate(sc, range(offset, offset + reps), engine=engine, prepared=pr)
    )
    return wall / reps, sum(r.rounds for r in res.records)


def _des_reps(sc, pr, budget_s: float) -> int:
    one, _ = _per_rep(sc, pr, "des", 1, offset=10**6)
    return max(2, min(200, int(budget_s / max(one, 1e-6))))


def run(quick: bool) -> list[Section]:
    from mavsim.sim.prepare import prepare

    budget = 0.5 if quick else 1.5
    out = []

    # (a) swarm size ------------------------------------------------------------------
    sa = Section("5a", "scaling with swarm size m (paper, k=10, 10x10 grid)")
    m_values = (1, 3, 10, 30, 100, 300, 1000)
    ratios = []
    for m in m_values:
        sc = paper_scenario(m=m)
        pr = prepare(sc)
        n_des = _des_reps(sc, pr, budget)
        des_s, _ = _per_rep(sc, pr, "des", n_des)
        n_fast = int(min(4000 if not quick else 1000, 2e6 / (m * 10)))
        _per_rep(sc, pr, "fast", 10, offset=10**6)
        fast_s, _ = _per_rep(sc, pr, "fast", n_fast)
        ratios.append(des_s / fast_s)
        sa.rows.append(
            {
                "m": m,
                "des_ms_per_rep": round(1e3 * des_s, 3),
                "des_reps": n_des,
                "fast_ms_per_rep": round(1e3 * fast_s, 4),
                "fast_reps": n_fast,
                "fast_over_des": round(des_s / fast_s, 1),
            }
        )
    sa.ratios.append(Ratio("5a", "fast / des at m=1000", ratios[-1]))
    out.append(sa)

    # (b) grid size, paper model ----------------------------------------------------------
    sb = Section("5b", "scaling with grid size (paper, m=11, k=10)")
    sizes = (10, 25, 50) if quick else (10, 25, 50, 100)
    for n in sizes:
        sc = paper_scenario(rows=n)
        pr, prep_s = timed(lambda sc=sc: prepare(sc))
        n_des = _des_reps(sc, pr, budget)
        des_s, _ = _per_rep(sc, pr, "des", n_des)
        _per_rep(sc, pr, "fast", 10, offset=10**6)
        fast_s, _ = _per_rep(sc, pr, "fast", 1000 if not quick else 300)
        sb.rows.append(
            {
                "grid": f"{n}x{n}",
                "prepare_s": round(prep_s, 2),
                "des_ms_per_rep": round(1e3 * des_s, 3),
                "fast_ms_per_rep": round(1e3 * fast_s, 4),
                "fast_over_des": round(des_s / fast_s, 1),
            }
        )
    sb.notes.append(
        "fast draws k-hop plans from the plan sampler on every size (local k-hop searches, "
        "no all-pairs hop matrix, no per-replication make_mission)."
    )
    out.append(sb)

    # (c) grid size, mavsim-java ----------------------------------------------------------
    out.append(java_grids(sizes, budget, 200 if not quick else 60))
    out.append(city_grids(quick))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--child", nargs=5, metavar=("java", "ENGINE", "N", "REPS", "BUDGET_S"), required=True
    )
    a = ap.parse_args()
    _, engine, n, reps, budget = a.child
    print(json.dumps(_java_child(engine, int(n), int(reps), float(budget))))
