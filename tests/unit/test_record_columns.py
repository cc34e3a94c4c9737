"""RecordColumns: the fast engine's records as columns, a sequence of ReplicationRecord.

The reference throughout is the object path the engine took before: one
:class:`ReplicationRecord` per row, built from the runner's columns by :func:`_object_records`
(the former ``mavsim.sim.context._records``) and placed by replication index.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa
import pytest

import mavsim.models.java.fast as java_fast
import mavsim.models.paper.fast as paper_fast
import mavsim.record_columns as columns_mod
from mavsim.analysis import _columns
from mavsim.errors import EngineError
from mavsim.models.paper.plans import _make_plan
from mavsim.record_columns import RecordColumns, sorted_by_replication
from mavsim.records import (
    REPLICATION_FIELDS,
    REPLICATION_SCHEMA,
    ReplicationRecord,
    records_table,
)
from mavsim.scenario import scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.context import _records

N = 6
GRID = {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0}
PAPER: dict[str, Any] = {
    "model": "paper",
    "terrain": GRID,
    "mission": {"kind": "path", "segments": 5},
    "swarm": {"size": 5, "speed_mps": 5.0},
    "errors": {"recognition": 0.2, "advice": 0.2},
    "run": {"seed": 20210714},
}


def _object_records(columns: dict[str, Any], n: int) -> list[ReplicationRecord]:
    """The records the engine built before it kept columns (the old ``_records``)."""
    cols = []
    for name in REPLICATION_FIELDS:
        v = columns[name]
        if isinstance(v, np.ndarray):
            cols.append(v.tolist())
        elif isinstance(v, list):
            cols.append(v)
        else:
            cols.append([v] * n)
    assert all(len(c) == n for c in cols)
    return list(map(ReplicationRecord, *cols))


def _plain_type(v: Any) -> type:
    """The Python type a value stands for (a numpy scalar as its ``item()``)."""
    return type(v.item()) if isinstance(v, np.generic) else type(v)


def _assert_same_records(got: Sequence[Any], want: Sequence[ReplicationRecord]) -> None:
    """Field by field: equal values (NaN equal to NaN) and the same plain Python types."""
    assert len(got) == len(want)
    for i, (a, b) in enumerate(zip(got, want, strict=True)):
        assert type(a) is ReplicationRecord, i
        for name in REPLICATION_FIELDS:
            x, y = getattr(a, name), getattr(b, name)
            assert type(x) is _plain_type(y), (i, name, type(x), type(y))
            assert x == y or (math.isnan(x) and math.isnan(y)), (i, name, x, y)


def _columns_fixture(n: int = N) -> dict[str, Any]:
    """Columns as a runner hands them over: arrays, a list, scalars, NaNs."""
    zero = {"int64": 0, "double": 0.0, "bool": False, "string": ""}
    cols: dict[str, Any] = {f.name: zero[str(f.type)] for f in REPLICATION_SCHEMA}
    rng = np.random.default_rng(3)
    cols.update(
        replication=list(range(10, 10 + n)),
        seed=42,
        swarm_size=5,
        segments=np.arange(n) % 3 + 1,
        segments_correct=rng.integers(0, 3, n),
        success_all=rng.random(n) < 0.5,
        success_any=True,
        success_majority=np.array([True, False] * (n // 2)),
        round_accuracy=math.nan,
        energy_j_per_mav=rng.random(n) * 100.0,
        energy_j_per_mav_theory=np.where(np.arange(n) % 2 == 0, 50.0, math.nan),
        energy_wm_per_mav=math.nan,
        distance_m=rng.random(n),
        events=np.arange(n, dtype=np.int32) * 7,  # a narrower dtype than the field's
        engine="fast",
    )
    return cols


@pytest.fixture
def pair() -> tuple[RecordColumns, list[ReplicationRecord]]:
    cols = _columns_fixture()
    return _records(cols, N), _object_records(cols, N)


# -- container semantics ----------------------------------------------------------------


def test_indexing_gives_the_records_of_the_object_path(pair: Any) -> None:
    rc, objs = pair
    assert isinstance(rc, RecordColumns)
    assert isinstance(rc, Sequence)
    assert len(rc) == N
    _assert_same_records([rc[i] for i in range(N)], objs)
    _assert_same_records([rc[i] for i in range(-N, 0)], objs)
    assert rc[np.int64(2)] == objs[2]
    for bad in (N, -N - 1):
        with pytest.raises(IndexError):
            rc[bad]


def test_iteration_and_list_equal_the_object_path(pair: Any, monkeypatch: Any) -> None:
    rc, objs = pair
    _assert_same_records(list(rc), objs)
    monkeypatch.setattr(columns_mod, "_ITER_BLOCK", 4)  # rows cross a block boundary
    _assert_same_records(list(rc), objs)
    _assert_same_records(list(reversed(rc)), objs[::-1])
    # rows 0, 2, 4 have no NaN built per row (dataclass == treats NaN as unequal to itself
    # unless it is the same object, as the shared constant NaNs are)
    assert rc.index(objs[2]) == 2
    assert objs[4] in rc


@pytest.mark.parametrize(
    "sl", [slice(1, 4), slice(None, None, -2), slice(-2, None), slice(10, None), slice(0, 0)]
)
def test_slices_are_record_columns(pair: Any, sl: slice) -> None:
    rc, objs = pair
    part = rc[sl]
    assert isinstance(part, RecordColumns)
    assert len(part) == len(objs[sl])
    _assert_same_records(list(part), objs[sl])


def test_equality_has_the_meaning_of_comparing_the_record_lists(pair: Any) -> None:
    rc, objs = pair
    assert rc == objs
    assert objs == rc  # the list's own == defers to the container
    assert rc == tuple(objs)
    assert rc == _records(_columns_fixture(), N)  # NaN columns compare equal
    assert rc != objs[:-1]
    assert rc != [*objs[:-1], objs[0]]
    changed = _columns_fixture()
    changed["distance_m"] = changed["distance_m"].copy()
    changed["distance_m"][2] += 1.0
    assert rc != _records(changed, N)
    assert rc != _object_records(changed, N)
    assert rc != list(range(N))
    assert (rc == "abcdef") is False
    with pytest.raises(TypeError):
        hash(rc)


def test_take_concat_and_sorting(pair: Any) -> None:
    rc, objs = pair
    order = [4, 0, 5, 5]
    _assert_same_records(list(rc.take(order)), [objs[i] for i in order])
    _assert_same_records(list(rc.take(np.array([], dtype=int))), [])
    joined = RecordColumns.concat([rc[3:], rc[:3]])
    _assert_same_records(list(joined), objs[3:] + objs[:3])
    assert RecordColumns.concat([rc]) is rc  # one part: no copy
    assert len(RecordColumns.concat([])) == 0
    assert joined.sorted_by_replication() == objs
    assert rc.sorted_by_replication() is rc  # already in order: no copy
    assert sorted_by_replication(list(reversed(objs))) == objs
    # parts whose constant differs become one array column
    other = _columns_fixture()
    other["seed"] = 7
    mixed = RecordColumns.concat([rc, _records(other, N)])
    assert mixed.column("seed").tolist() == [42] * N + [7] * N


def test_columns_are_read_only_arrays_of_the_field_types(pair: Any) -> None:
    rc, objs = pair
    kinds = {"int64": "i", "double": "f", "bool": "b", "string": "O"}
    for name, field in zip(REPLICATION_FIELDS, REPLICATION_SCHEMA, strict=True):
        col = rc.column(name)
        assert col.dtype.kind == kinds[str(field.type)], name
        assert col.shape == (N,)
        assert not col.flags.writeable
        assert col.tolist() == [getattr(r, name) for r in objs] or name.startswith(
            ("round_accuracy", "energy_wm", "energy_j_per_mav_theory")
        )
    with pytest.raises(ValueError, match="read-only"):
        rc.column("events")[0] = 1
    with pytest.raises(KeyError):
        rc.column("no_such_field")


def test_records_table_from_columns_equals_the_object_table(pair: Any) -> None:
    rc, objs = pair
    got, want = records_table(rc), records_table(objs)
    assert got.schema == want.schema == REPLICATION_SCHEMA
    assert got.num_rows == want.num_rows == N
    for name in REPLICATION_FIELDS:
        a, b = got.column(name).to_pylist(), want.column(name).to_pylist()
        assert [x if x == x else "nan" for x in a] == [x if x == x else "nan" for x in b], name
    assert records_table(rc[:0]).schema == REPLICATION_SCHEMA


def test_summary_columns_from_the_container_equal_those_of_the_objects(pair: Any) -> None:
    rc, objs = pair
    got, want = _columns(rc), _columns(objs)
    assert got.keys() == want.keys()
    for name in REPLICATION_FIELDS:
        assert got[name].dtype == want[name].dtype, name
        np.testing.assert_array_equal(got[name], want[name])


def test_pickle_round_trip(pair: Any) -> None:
    rc, objs = pair
    back = pickle.loads(pickle.dumps(rc))
    assert isinstance(back, RecordColumns)
    _assert_same_records(list(back), objs)


def test_pickle_of_a_fast_run_is_compact() -> None:
    """40,000 rows pickle as arrays, several times smaller than the record objects."""
    sc = scenario_from_dict(  # the paper's validation configuration
        {**PAPER, "mission": {"kind": "path", "segments": 10}, "swarm": {"size": 11}}
    )
    result = simulate(sc, range(40_000), engine="fast")
    data = pickle.dumps(result.records)
    assert b"ReplicationRecord" not in data  # arrays and values, no record objects
    as_objects = pickle.dumps(list(result.records))
    assert len(data) < len(as_objects) / 3
    assert pickle.loads(data) == result.records


def test_bad_columns_raise_engine_errors() -> None:
    cols = _columns_fixture()
    cols["distance_m"] = cols["distance_m"][:-1]
    with pytest.raises(EngineError, match="unequal lengths: distance_m"):
        _records(cols, N)
    cols = _columns_fixture()
    cols["replication"] = [*cols["replication"], 99]
    with pytest.raises(EngineError, match="unequal lengths: replication"):
        RecordColumns(cols, N)
    cols = _columns_fixture()
    del cols["events"]
    with pytest.raises(EngineError, match="missing: events"):
        _records(cols, N)
    cols = _columns_fixture()
    cols["segments"] = np.full(N, 1.5)
    with pytest.raises(EngineError, match="segments: values are not int"):
        _records(cols, N)
    cols = _columns_fixture()
    cols["engine"] = 3
    with pytest.raises(EngineError, match="engine: expected a string"):
        _records(cols, N)


def test_repr_names_the_rows(pair: Any) -> None:
    rc, _ = pair
    assert repr(rc) == "RecordColumns(6 records, replications 10..15, engine fast)"
    assert repr(rc[:0]) == "RecordColumns(0 records)"


# -- the engines' records equal the object path --------------------------------------------


def _spy_object_path(monkeypatch: Any, module: Any) -> dict[int, ReplicationRecord]:
    """Record, by replication, what the old object path built from each runner's columns."""
    built: dict[int, ReplicationRecord] = {}

    def spy(columns: dict[str, Any], n: int) -> RecordColumns:
        for rec in _object_records(columns, n):
            assert rec.replication not in built
            built[rec.replication] = rec
        return _records(columns, n)

    monkeypatch.setattr(module, "_records", spy)
    return built


PAPER_CASES: dict[str, dict[str, Any]] = {
    "sampled-khop": {},
    "shared-mission": {"mission": {"kind": "path", "segments": 5, "per_replication": False}},
    "random-fixed": {"landmarks": {"select": "random", "fraction": 0.6}},
    "random-per-replication": {
        "landmarks": {"select": "random", "fraction": 0.6, "per_replication": True}
    },
    "explicit": {
        "mission": {"kind": "explicit", "segments": None, "landmarks": ["r0c0", "r0c1", "r1c1"]}
    },
    "radio-energy-m9": {
        "swarm": {"size": 9, "speed_mps": 5.0},
        "energy": {"radio": {"preset": "cc2420"}},
    },
}


@pytest.mark.parametrize("case", sorted(PAPER_CASES))
def test_paper_fast_records_equal_the_object_path(case: str, monkeypatch: Any) -> None:
    sc = scenario_from_dict({**PAPER, **PAPER_CASES[case]})
    built = _spy_object_path(monkeypatch, paper_fast)
    reps = [17, 3, 0, 250, 4, 5, 99, 1, 2, 60]  # not sorted: records keep this order
    result = simulate(sc, reps, engine="fast")
    assert isinstance(result.records, RecordColumns)
    _assert_same_records(result.records, [built[r] for r in reps])
    assert result.events == sum(r.events for r in built.values())


def test_paper_plans_of_several_lengths_keep_the_replication_order(monkeypatch: Any) -> None:
    """Plans of different lengths run as groups; the records come back in the order asked."""
    sc = scenario_from_dict(PAPER)
    from mavsim.sim.prepare import prepare

    prepared = prepare(sc)
    routes = [("r0c0", "r0c1", "r0c2"), ("r0c0", "r0c1", "r0c2", "r0c3", "r1c3"), ("r5c5", "r5c6")]

    def plans(ctx: Any, scenario: Any, reps: list[int], bulk: Any) -> tuple[list[Any], None]:
        # lengths by replication index, so any subset in any order gets the same plans
        return [_make_plan(prepared.lgraph, routes[r % 3]) for r in reps], None

    monkeypatch.setattr(paper_fast, "_paper_plans", plans)
    built = _spy_object_path(monkeypatch, paper_fast)
    reps = [8, 0, 4, 1, 5, 2, 3, 7, 6, 30]
    result = simulate(sc, reps, engine="fast", prepared=prepared)
    assert isinstance(result.records, RecordColumns)
    assert sorted({r.segments for r in built.values()}) == [1, 2, 4]  # three groups
    _assert_same_records(result.records, [built[r] for r in reps])
    assert [r.segments for r in result.records] == [[2, 4, 1][r % 3] for r in reps]


@pytest.mark.parametrize("batch_bytes", [None, 1])
def test_java_fast_records_equal_the_object_path(
    batch_bytes: int | None, monkeypatch: Any
) -> None:
    """A carleton-like grid scenario (random landmarks, tours); with 1 byte per walk batch
    every replication is a batch of its own and the batches are concatenated."""
    from mavsim.api import load_scenario, scenario_path

    sc = load_scenario(scenario_path("java-grid10"))
    if batch_bytes is not None:
        monkeypatch.setattr(java_fast, "WALK_TABLE_BYTES", batch_bytes)
    built = _spy_object_path(monkeypatch, java_fast)
    reps = [5, 0, 12, 3, 7, 1]
    result = simulate(sc, reps, engine="fast")
    assert isinstance(result.records, RecordColumns)
    _assert_same_records(result.records, [built[r] for r in reps])
    assert any(math.isnan(r.energy_j_per_mav) for r in result.records)


def test_empty_fast_run_is_an_empty_container() -> None:
    result = simulate(scenario_from_dict(PAPER), [], engine="fast")
    assert isinstance(result.records, RecordColumns)
    assert len(result.records) == 0
    assert result.events == 0
    assert records_table(result.records).num_rows == 0
    assert isinstance(records_table(result.records), pa.Table)


def _varied_columns(n: int) -> dict[str, Any]:
    """Every column an array (strings too), floats with -0.0, NaN and infinities."""
    floats = np.array([0.0, -0.0, math.nan, math.inf, 1.5, -0.0, 2.0, 0.0][:n])
    by_type = {
        "int64": np.arange(n, dtype=np.int64) - 2,
        "double": floats,
        "bool": np.arange(n) % 2 == 0,
        "string": [f"s{i}" for i in range(n)],
    }
    return {f.name: by_type[str(f.type)] for f in REPLICATION_SCHEMA}


def test_string_columns_held_as_arrays_index_and_iterate() -> None:
    cols = _varied_columns(8)
    rc = RecordColumns(cols, 8)
    assert rc[3].engine == "s3"
    assert rc[-1].engine == "s7"
    assert [r.engine for r in rc] == [f"s{i}" for i in range(8)]
    assert type(rc[2].replication) is int


def test_pickle_keeps_every_bit_of_the_floats() -> None:
    # 0.0 == -0.0: a column of both must not be packed as one constant
    for n in (8, 2):  # 2: a column of [0.0, -0.0] only
        rc = RecordColumns(_varied_columns(n), n)
        back = pickle.loads(pickle.dumps(rc))
        for name in REPLICATION_FIELDS:
            a, b = rc.column(name), back.column(name)
            if a.dtype == np.float64:
                assert a.view(np.uint64).tolist() == b.view(np.uint64).tolist(), name
            else:
                assert a.tolist() == b.tolist(), name
