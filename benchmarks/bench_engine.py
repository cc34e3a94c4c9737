"""Items 1 and 2: DES overhead over raw SimPy, and fast against des on the paper setup.

1. SimPy's raw throughput is a bare ``yield env.timeout(1)`` loop; the DES's throughput is
   its simulated events (``RunResult.events``) per wall second on the paper validation
   configuration. Their ratio is the engine's overhead per event.
2. Replications per second of ``des`` and ``fast`` on the paper validation configuration
   (m = 11, p = q = 0.2, k = 10, 10 x 10 grid), with the prepared scenario shared, after
   one warm-up call of each engine (first-call costs are reported separately).
"""

from __future__ import annotations

from bench_util import Ratio, Section, paper_scenario, timed


def simpy_raw_events_per_s(n_events: int) -> float:
    """Events per second of a bare SimPy timeout loop (the best SimPy can do)."""
    import simpy

    env = simpy.Environment()

    def loop(env: simpy.Environment):
        timeout = env.timeout
        for _ in range(n_events):
            yield timeout(1)

    env.process(loop(env))
    _, wall = timed(env.run)
    return (n_events + 2) / wall  # the timeouts, the process start and its end


def run(quick: bool) -> list[Section]:
    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    sc = paper_scenario()
    pr = prepare(sc)
    n_des = 200 if quick else 600
    n_fast = 5_000 if quick else 40_000

    # item 1 ----------------------------------------------------------------------------
    raw = max(simpy_raw_events_per_s(200_000 if quick else 1_000_000) for _ in range(3))
    simulate(sc, range(5), engine="des", prepared=pr)  # warm-up (imports, caches)
    des, des_wall = timed(lambda: simulate(sc, range(n_des), engine="des", prepared=pr))
    des_eps = des.events / des_wall
    s1 = Section("1", "DES events/s against SimPy's raw throughput")
    s1.rows = [
        {"what": "SimPy bare timeout loop", "events_per_s": round(raw)},
        {
            "what": f"mavsim des, paper m=11 k=10, {n_des} reps",
            "events_per_s": round(des_eps),
            "events_per_rep": round(des.events / n_des, 1),
        },
    ]
    s1.ratios = [
        Ratio(
            "1",
            "SimPy raw / DES events per s (overhead)",
            raw / des_eps,
            None,
            higher_is_better=False,
        )
    ]
    s1.notes.append(
        "The DES shares one vote-window and one leg event per group, so a replication of "
        f"m=11, k=10 takes about {des.events / n_des:.0f} events: its events are heavier "
        "than a bare timeout, but there are few of them."
    )

    # item 2 ----------------------------------------------------------------------------
    cold, cold_wall = timed(
        lambda: simulate(sc, range(10_000_000, 10_000_000 + n_fast), engine="fast", prepared=pr)
    )
    # three runs of each engine, taken in turn so that other work on the machine weighs on
    # both alike; the best of each is compared (item 1 keeps the first DES run)
    des_walls, fast_walls = [des_wall], []
    for turn in range(3):
        if turn:
            des_walls.append(
                timed(lambda: simulate(sc, range(n_des), engine="des", prepared=pr))[1]
            )
        fast, wall = timed(lambda: simulate(sc, range(n_fast), engine="fast", prepared=pr))
        fast_walls.append(wall)
    des_wall, fast_wall = min(des_walls), min(fast_walls)
    assert fast.engine == "fast"
    assert cold.engine == "fast"
    des_rps = n_des / des_wall
    fast_rps = n_fast / fast_wall
    s2 = Section("2", "fast against des: paper validation configuration (m=11, p=q=0.2, k=10)")
    s2.rows = [
        {
            "engine": "des",
            "replications": n_des,
            "wall_s": round(des_wall, 3),
            "reps_per_s": round(des_rps, 1),
        },
        {
            "engine": "fast (first call, builds the plan sampler)",
            "replications": n_fast,
            "wall_s": round(cold_wall, 3),
            "reps_per_s": round(n_fast / cold_wall, 1),
        },
        {
            "engine": "fast",
            "replications": n_fast,
            "wall_s": round(fast_wall, 3),
            "reps_per_s": round(fast_rps, 1),
        },
    ]
    s2.ratios = [Ratio("2", "fast / des replications per s", fast_rps / des_rps, 100.0)]
    # where the fast engine's time goes: the per-replication named streams alone, drawn
    # as the engine draws them
    from mavsim.sim.bulk import _BulkStreams
    from mavsim.sim.streams import plan_seed_of

    def seed_and_draw() -> None:
        bulk = _BulkStreams(sc.run.seed, range(n_fast))
        bulk.uniforms("advice", (10, 11))
        bulk.uniforms("recognition", (10, 11))
        _BulkStreams(plan_seed_of(sc), range(n_fast)).uniforms("mission", (2,))

    # best of three as well: a part timed once could come out above the whole
    streams_s = min(timed(seed_and_draw)[1] for _ in range(3))
    objects_s = min(timed(lambda: list(fast.records))[1] for _ in range(3))
    per_rep_us = 1e6 * fast_wall / n_fast
    s2.notes.append(
        f"fast: {per_rep_us:.1f} us per replication, of which {1e6 * streams_s / n_fast:.1f} us "
        "seed and draw its three named streams (advice, recognition, mission; bulk seeding, "
        "bit-identical to Streams); the rest is the 20 vectorised decisions, the plan draw "
        "and the record columns. des: "
        f"{1e3 * des_wall / n_des:.2f} ms per replication ({des.events / n_des:.0f} events). "
        "Best of three runs each, taken in turn; all of them (s): des "
        f"{', '.join(f'{w:.3f}' for w in des_walls)}; fast "
        f"{', '.join(f'{w:.3f}' for w in fast_walls)}."
    )
    s2.notes.append(
        "The fast engine's records stay columns (mavsim.record_columns.RecordColumns): tables, "
        "summaries, sweep shards and run folders read the arrays. Building every "
        f"ReplicationRecord object afterwards (list(result.records)) costs "
        f"{1e6 * objects_s / n_fast:.1f} us per replication, paid only by code that reads "
        "the records one by one (before, every fast run paid it)."
    )
    s2.notes.append(
        "The DES is lean (groups share their SimPy events). The fast engine steps every "
        "replication's PCG64 streams at once in numpy (cache-sized row blocks, no "
        "allocation per step), keeps the MAVs' state with the replications fastest in "
        "memory (a sum over a group's MAVs adds contiguous rows) and carries each group's "
        "size from step to step: its floor is the 222 random doubles of a replication."
    )
    return [s1, s2]
