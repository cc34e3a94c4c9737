"""The overhead of the batch layer: a sweep of cheap replications against one process.

The same cells x replications run twice: as a plain loop in this process
(``prepare`` + ``simulate`` per cell, nothing written: the floor), and through
:func:`mavsim.batch.run_sweep` with 1 and 2 workers (pilot, chunking, process pool,
Parquet shards, manifest and summary). The throughput ratio is loop time / sweep time:
1.0 means the batch layer costs nothing; with 2 workers the ideal is 2.0 on 2 free cores.
``efficiency`` is that ratio per worker. Cheap replications are the worst case for the
overhead: the fast engine's (microseconds) and small des ones (milliseconds).

Run ``python benchmarks/bench_batch.py [--quick]`` for the table; the harness
(``benchmarks/run.py``) imports :func:`run`.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

SCENARIO: dict[str, Any] = {
    "name": "bench-batch",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
    "mission": {"kind": "path", "segments": 3},
    "swarm": {"size": 3},
    "errors": {"recognition": 0.2, "advice": 0.1},
    "run": {"seed": 1},
}
GRID = {"swarm.size": (1, 3, 5, 7)}


def _loop_s(cells: list[Any], reps: int, engine: str) -> float:
    """Wall time of the same replications in one process, nothing written."""
    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    t0 = time.perf_counter()
    for cell in cells:
        prepared = prepare(cell.scenario)
        simulate(cell.scenario, replications=range(reps), engine=engine, prepared=prepared)
    return time.perf_counter() - t0


def _case(engine: str, reps: int, workers_list: tuple[int, ...]) -> list[dict[str, Any]]:
    from mavsim import batch
    from mavsim.scenario import scenario_from_dict

    scn = scenario_from_dict(SCENARIO)
    cells = batch.expand(scn, GRID)
    # Warm imports and caches on both sides, so that only steady-state costs are compared.
    _loop_s(cells[:1], min(reps, 20), engine)
    with tempfile.TemporaryDirectory(prefix="mavsim-bench-batch-") as tmp:
        batch.run_sweep(
            scn,
            GRID,
            replications=2,
            out_dir=Path(tmp) / "w",
            workers=1,
            engine=engine,
            quiet=True,
        )
    loop_s = _loop_s(cells, reps, engine)
    rows = []
    for workers in workers_list:
        with tempfile.TemporaryDirectory(prefix="mavsim-bench-batch-") as tmp:
            t0 = time.perf_counter()
            result = batch.run_sweep(
                scn,
                GRID,
                replications=reps,
                out_dir=Path(tmp) / "s",
                workers=workers,
                engine=engine,
                quiet=True,
            )
            sweep_s = time.perf_counter() - t0
            if not result.ok:
                raise RuntimeError("; ".join(batch.iter_failures(result)))
        ratio = loop_s / sweep_s
        rows.append(
            {
                "engine": engine,
                "workers": workers,
                "replications": reps * len(cells),
                "chunk_size": result.manifest["chunk_size"],
                "chunks": result.chunks_run,
                "one_process_s": round(loop_s, 3),
                "sweep_s": round(sweep_s, 3),
                "throughput_ratio": round(ratio, 3),
                "efficiency": round(ratio / workers, 3),
                "overhead_s": round(sweep_s - loop_s / workers, 3),
            }
        )
    return rows


def run(quick: bool) -> list[dict[str, Any]]:
    """Measure the batch overhead; one dict (title, rows, notes) for the harness.

    Parameters
    ----------
    quick : bool
        Fewer replications (a few seconds in all).
    """
    des_reps, fast_reps = (100, 20_000) if quick else (600, 200_000)
    rows = _case("des", des_reps, (1, 2)) + _case("fast", fast_reps, (1, 2))
    return [
        {
            "title": "batch layer overhead: sweep throughput / one-process loop "
            f"({len(GRID['swarm.size'])} cells)",
            "rows": rows,
            "notes": [
                "throughput_ratio = one-process loop time / sweep time (1 and 2 workers); "
                "efficiency = ratio / workers; overhead_s = sweep time - loop time / "
                "workers. The sweep includes its pilot, process start-up, Parquet shards, "
                "manifest and summary; the loop writes nothing."
            ],
        }
    ]


def _print_table(rows: list[dict[str, Any]]) -> None:
    cols = list(rows[0])
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in cols]
    print("  ".join(c.rjust(w) for c, w in zip(cols, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).rjust(w) for c, w in zip(cols, widths, strict=True)))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer replications")
    args = parser.parse_args()
    for section in run(args.quick):
        print(section["title"])
        _print_table(section["rows"])
        for note in section["notes"]:
            print(note)
