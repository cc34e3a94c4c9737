"""Item S: what the opt-in ctypes seeding path buys over numpy's public state setter.

The fast engine seeds each replication's ``advice``, ``recognition`` and ``mission``
streams in bulk (:mod:`mavsim.sim.bulk`). By default the states reach the generator
through ``bit_generator.state = {...}``; ``MAVSIM_SEEDING=ctypes`` writes them in place
into numpy's PCG64 layout. Both give the same draws; this item times seeding and drawing
the three streams alone, and the fast engine on the paper validation configuration
(m = 11, p = q = 0.2, k = 10), under each path. The best of three runs is taken.
"""

from __future__ import annotations

import os

from bench_util import Ratio, Section, paper_scenario, timed


def run(quick: bool) -> list[Section]:
    from mavsim.sim import bulk, simulate
    from mavsim.sim.prepare import prepare

    sc = paper_scenario()
    pr = prepare(sc)
    n = 5_000 if quick else 40_000
    simulate(sc, range(10_000_000, 10_000_000 + n), engine="fast", prepared=pr)  # warm-up
    rows, seed_s, fast_s = [], {}, {}
    before = os.environ.get(bulk.SEEDING_ENV)
    try:
        for path in bulk.SEEDING_PATHS:

            def seed_and_draw(path: str = path) -> None:
                b = bulk._BulkStreams(sc.run.seed, range(n), seeding=path)
                assert b.path == path
                b.uniforms("advice", (10, 11))
                b.uniforms("recognition", (10, 11))
                b.uniforms("mission", (2,))

            seed_s[path] = min(timed(seed_and_draw)[1] for _ in range(3))
            os.environ[bulk.SEEDING_ENV] = path
            fast_s[path] = min(
                timed(lambda: simulate(sc, range(n), engine="fast", prepared=pr))[1]
                for _ in range(3)
            )
            rows.append(
                {
                    "seeding": path,
                    "replications": n,
                    "streams_us_per_rep": round(1e6 * seed_s[path] / n, 2),
                    "fast_us_per_rep": round(1e6 * fast_s[path] / n, 2),
                }
            )
    finally:
        if before is None:
            os.environ.pop(bulk.SEEDING_ENV, None)
        else:
            os.environ[bulk.SEEDING_ENV] = before
    sec = Section("S", "Bulk seeding: public state setter (default) against the ctypes path")
    sec.rows = rows
    ratio = {kind: t["public"] / t["ctypes"] for kind, t in (("seed", seed_s), ("fast", fast_s))}
    sec.ratios = [
        Ratio("S", "public / ctypes seeding time (3 streams)", ratio["seed"]),
        Ratio("S", "public / ctypes fast engine wall time", ratio["fast"]),
    ]
    sec.notes.append(
        "Command: `python benchmarks/run.py --only seeding` (or `--quick`). The default is "
        "the public path; `MAVSIM_SEEDING=ctypes` opts in to the in-place write, on numpy "
        "versions whose PCG64 layout it knows (mavsim.sim.bulk.CTYPES_NUMPY)."
    )
    return [sec]
