"""Item 5: the cost curve: time per replication as the swarm and the map grow.

(a) swarm size m from 1 to 1000, paper model (k = 10, p = q = 0.2, 10 x 10 grid);
(b) grid size n x n from 10 x 10 to 100 x 100, paper model (m = 11, k = 10);
(c) grid size for the mavsim-java model (tours of 20 landmarks, 25% random landmarks per
    replication, m = 10, p = q = 0.1), time per round.

Preparation (terrain, landmark graph) is excluded and reported apart; each engine gets a
warm-up call first. The DES runs as many replications as fit in about a second.
"""

from __future__ import annotations

from bench_util import Ratio, Section, java_scenario, paper_scenario, timed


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
        "fast draws k-hop plans from an all-pairs hop matrix up to 2,500 landmarks; the "
        "100x100 grid (10,000 landmarks) falls back to mavsim.mission.make_mission per "
        "replication, which then dominates its time."
    )
    out.append(sb)

    # (c) grid size, mavsim-java ----------------------------------------------------------
    sc_ = Section("5c", "scaling with grid size (mavsim-java, tours of 20 landmarks, m=10)")
    lm = {"select": "random", "fraction": 0.25, "per_replication": True}
    for n in sizes:
        terrain = {"kind": "grid", "rows": n, "cols": n, "spacing_m": 100.0}
        sc = java_scenario(terrain, lm, m=10, p=0.1, segments=20)
        pr = prepare(sc)
        n_des = _des_reps(sc, pr, budget)
        des_s, des_rounds = _per_rep(sc, pr, "des", n_des)
        n_fast = 200 if not quick else 60
        _per_rep(sc, pr, "fast", n_fast, offset=10**6)  # warm-up fills next-hop caches
        fast_s, fast_rounds = _per_rep(sc, pr, "fast", n_fast)
        sc_.rows.append(
            {
                "grid": f"{n}x{n}",
                "rounds_per_rep": round(fast_rounds / n_fast),
                "des_ms_per_round": f"{1e3 * des_s * n_des / des_rounds:.3g}",
                "fast_ms_per_round": f"{1e3 * fast_s * n_fast / fast_rounds:.3g}",
                "fast_reps": n_fast,
            }
        )
    sc_.notes.append(
        "The warm-up call of fast runs different replications (other tours), so part of "
        "the next-hop table of the timed run may still be computed in it."
    )
    out.append(sc_)
    return out
