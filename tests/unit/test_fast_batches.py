"""The paper fast engine runs its kernel in batches: scratch memory does not grow with a run.

A run keeps its records (about 0.4 kB a replication as columns); the kernel's arrays (the
uniforms of every decision of every MAV, the masks) are about 2 kB a replication at
m = 11, k = 10 and are needed only for the batch being simulated.
"""

from __future__ import annotations

import tracemalloc
from typing import Any

import pytest

import mavsim.models.paper.fast as paper_fast
from mavsim.scenario import scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare

SCENARIO: dict[str, Any] = {
    "name": "batches",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0},
    "landmarks": {"select": "all"},
    "mission": {"kind": "path", "segments": 10},
    "swarm": {"size": 11},
    "errors": {"recognition": 0.2, "advice": 0.2, "alternatives": "binary"},
    "run": {"seed": 3},
}


def _peak_bytes(sc: Any, pr: Any, n: int) -> int:
    tracemalloc.start()
    try:
        result = simulate(sc, range(n), engine="fast", prepared=pr)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(result.records) == n
    return peak


def test_kernel_memory_is_flat_in_replications(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(paper_fast, "BATCH_REPLICATIONS", 1024, raising=False)
    sc = scenario_from_dict(SCENARIO, source="<test>")
    pr = prepare(sc)
    simulate(sc, range(50_000, 52_000), engine="fast", prepared=pr)  # plans and caches
    small, big = _peak_bytes(sc, pr, 2048), _peak_bytes(sc, pr, 8192)
    per_rep = (big - small) / (8192 - 2048)
    # the records' columns alone grow with the run; one kernel call for all would add ~2 kB
    assert per_rep < 1000, f"{per_rep:.0f} bytes more per replication"


def test_batches_give_the_records_of_one_call(monkeypatch: pytest.MonkeyPatch) -> None:
    sc = scenario_from_dict(SCENARIO, source="<test>")
    whole = simulate(sc, range(300, 1300), engine="fast").records
    monkeypatch.setattr(paper_fast, "BATCH_REPLICATIONS", 137)  # a ragged last batch
    assert simulate(sc, range(300, 1300), engine="fast").records == whole
