"""The mavsim-java model's memory does not grow with the number of replications.

With a landmark set drawn per replication every replication brings new targets, and the
per-target tables (the Prepared's next-hop tables and their ``array('i')`` copies, the
fast engine's local next-hop rows) used to be kept in plain dictionaries, and every
replication's landmark graph kept a landmarks x landmarks street-distance table: on a
100 x 100 grid, 20 replications took 1.2 GB. Each cache is now an LRU bounded by bytes;
the bounds are shrunk here so that a small grid exceeds them within a few replications.
The street-distance rows of the tours' stops, searched per stop now, are kept per terrain
in a bounded cache too.
"""

from __future__ import annotations

import dataclasses
import json
import tracemalloc
from typing import Any

import numpy as np
import pytest

from mavsim.models.java import fast as java_fast
from mavsim.scenario import Scenario, scenario_from_dict
from mavsim.sim import prepare as prepare_mod
from mavsim.sim import simulate
from mavsim.sim.context import _context
from mavsim.sim.prepare import Prepared, prepare
from mavsim.terrain import landmarks as landmarks_mod

try:
    from mavsim.models.java import streets as java_streets
except ImportError:  # the old layout, kept so that these tests run (and fail) on it
    java_streets = java_fast

#: The shrunk bound of every cache (bytes): 18 int32 tables of the 30 x 30 grid.
BOUND = 64 * 1024

#: Street nodes of the grid and legs of each tour.
NODES, LEGS = 900, 10


def _scenario(seed: int = 5) -> Scenario:
    return scenario_from_dict(
        {
            "name": "java-memory",
            "model": "mavsim-java",
            "terrain": {"kind": "grid", "rows": 30, "cols": 30, "spacing_m": 100.0},
            "landmarks": {"select": "random", "fraction": 0.25, "per_replication": True},
            "mission": {"kind": "tour", "segments": LEGS},
            "swarm": {"size": 3},
            "errors": {"recognition": 0.1, "advice": 0.1},
            "run": {"seed": seed},
        }
    )


@pytest.fixture
def small_bounds(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every cache bound (and the fast engine's batch of walks) shrunk to `BOUND`."""
    for module, name in [
        (prepare_mod, "NEXT_HOPS_CACHE_BYTES"),
        (prepare_mod, "HOP_ARRAYS_CACHE_BYTES"),
        (java_streets, "LOCAL_HOPS_CACHE_BYTES"),
        (java_streets, "JUMPS_CACHE_BYTES"),
        (java_fast, "WALK_TABLE_BYTES"),
        (landmarks_mod, "STREET_ROWS_CACHE_BYTES"),
    ]:
        monkeypatch.setattr(module, name, BOUND, raising=False)


def _nbytes(value: Any) -> int:
    """Bytes of one cached table (an array, an ``array('i')`` or a holder of them)."""
    if isinstance(value, dict):
        return sum(_nbytes(v) for v in value.values())
    if isinstance(value, tuple):
        return sum(_nbytes(v) for v in value)
    if hasattr(value, "nbytes"):
        return int(value.nbytes)
    return int(value.itemsize * len(value))  # array('i')


def _cache_bytes(cache: Any) -> int:
    """Bytes held by a cache, whether a bounded cache or a plain dictionary."""
    if isinstance(cache, dict):
        return _nbytes(cache)
    return int(cache.bytes)


def _entries(cache: Any) -> list[Any]:
    """The tables a cache holds (a bounded cache's or a dictionary's values)."""
    return list(cache.values() if isinstance(cache, dict) else cache._items.values())


def _owns_its_data(value: Any) -> bool:
    """Whether no numpy array of a cached table is a view of a larger one."""
    arrays = [getattr(value, f) for f in ("node", "hops", "length_m") if hasattr(value, f)]
    if isinstance(value, np.ndarray):
        arrays = [value]
    return all(a.base is None for a in arrays)


def _caches(prepared: Prepared) -> dict[str, Any]:
    st = java_fast._street_tables(prepared.terrain)
    return {
        "StreetIndex._next": prepared.streets._next,
        "Prepared._hop_arrays": prepared._hop_arrays,
        "_StreetTables._nhl": st._nhl,
        "_StreetTables._jumps": st._jumps,
        # absent before the rows were kept per terrain (each landmark graph had a table)
        "street rows": getattr(landmarks_mod, "street_rows_cache", lambda t: {})(prepared.terrain),
    }


def _run(engine: str, replications: int) -> tuple[Prepared, int]:
    """A fresh prepare (its own terrain and caches), `replications` run under
    tracemalloc; the prepared scenario and the peak of traced bytes during the run."""
    scenario = _scenario()
    prepared = prepare(scenario)
    tracemalloc.start()
    try:
        result = simulate(scenario, range(replications), engine=engine, prepared=prepared)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(result.records) == replications
    assert all(r.engine == engine for r in result.records)
    return prepared, peak


@pytest.mark.usefixtures("small_bounds")
@pytest.mark.parametrize("engine", ["des", "fast"])
def test_java_caches_stay_under_their_bounds(engine: str) -> None:
    table = 8 * NODES  # the largest entry: a float64 row of every node
    for reps in (8, 32):
        prepared, _ = _run(engine, reps)
        used = {name: _cache_bytes(c) for name, c in _caches(prepared).items()}
        # a bounded cache may exceed its bound by its newest entry only
        assert all(b <= BOUND + table for b in used.values()), (reps, used)
        # and counts what it holds: no entry is a view keeping a larger block alive
        for name, cache in _caches(prepared).items():
            assert all(_owns_its_data(v) for v in _entries(cache)), name
    # the caches were used (32 tours of 10 legs ask for about 300 targets, 1 MB of tables)
    # (each engine keeps its own copy of the next hops, not the Prepared's int32 tables:
    # the DES its array('i') rows, the fast engine its int16 rows)
    if engine == "des":
        filled = ["Prepared._hop_arrays", "street rows"]
    else:
        filled = ["_StreetTables._nhl", "street rows"]
    for key in filled:
        assert used[key] > BOUND // 2, (key, used)


@pytest.mark.usefixtures("small_bounds")
@pytest.mark.parametrize("engine", ["des", "fast"])
def test_java_peak_memory_is_flat_in_replications(engine: str) -> None:
    _run(engine, 2)  # first-call imports and module-level tables
    _, small = _run(engine, 8)
    _, large = _run(engine, 32)
    # 24 more replications bring about 24 x 10 new targets, whose tables (4 + 4 + 2
    # bytes per node) kept whole would add 24 x 10 x 900 x 10 = 2.2 MB, and the old
    # per-replication street table 24 x 225 x 225 x 8 = 9.7 MB more while a batch of
    # plans lives; 24 more records take a few kB each.
    grown = large - small
    assert grown < 400_000, (small, large)


def test_batches_of_walks_give_the_records_of_one_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    """The fast engine walks the replications in batches; a batch of one replication
    gives the records of one batch of all (each replication draws from its own streams)."""
    scenario = _scenario(seed=11)
    prepared = prepare(scenario)
    whole = _records(simulate(scenario, range(12), engine="fast", prepared=prepared))
    monkeypatch.setattr(java_fast, "WALK_TABLE_BYTES", 1)
    assert java_fast._walk_batch(_context(prepared, scenario), scenario) == 1
    one_by_one = _records(simulate(scenario, range(12), engine="fast", prepared=prepared))
    assert one_by_one == whole
    assert len(set(whole)) == 12  # different tours, not one record repeated


def _records(result: Any) -> list[str]:
    """The records as JSON (NaN fields compare equal)."""
    return [json.dumps(dataclasses.asdict(r), sort_keys=True) for r in result.records]
