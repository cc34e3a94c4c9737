"""Records: the field contract, fixed schemas, atomic and byte-identical writers, run folders."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mavsim.errors import InputError
from mavsim.records import (
    DECISION_SCHEMA,
    REPLICATION_SCHEMA,
    DecisionRecord,
    ReplicationRecord,
    decisions_table,
    encode_votes,
    read_records,
    records_from_table,
    records_table,
    write_json_atomic,
    write_parquet_atomic,
    write_run,
)
from mavsim.scenario import scenario_from_dict, scenario_hash, scenario_to_dict
from mavsim.sim import RunResult

# docs/architecture.md "Record fields", verbatim.
REPLICATION_CONTRACT = [
    "replication",
    "seed",
    "swarm_size",
    "segments",
    "segments_correct",
    "success_all",
    "success_any",
    "success_majority",
    "recognition_decisions",
    "recognition_wrong",
    "advice_decisions",
    "advice_wrong",
    "group_decisions",
    "advice_group_decisions",
    "recognition_group_decisions",
    "segment_pairs",
    "segment_pairs_wrong",
    "segment_groups",
    "recognition_readings",
    "recognition_readings_wrong",
    "advice_readings",
    "advice_readings_wrong",
    "rounds",
    "rounds_correct",
    "round_accuracy",
    "round_accuracy_theory",
    "energy_j_per_mav",
    "energy_j_per_mav_theory",
    "energy_j_swarm",
    "energy_wm_per_mav",
    "distance_m",
    "flight_time_s",
    "messages_sent",
    "messages_delivered",
    "messages_lost",
    "splits",
    "mavs_lost",
    "mavs_failed",
    "mavs_battery_out",
    "mavs_lost_wrong",
    "mavs_lost_retries",
    "mavs_lost_legs",
    "mavs_lost_separated",
    "events",
    "engine",
    "energy_radio_j_per_mav",
    "energy_radio_j_per_mav_theory",
]
DECISION_CONTRACT = [
    "replication",
    "time_s",
    "group",
    "landmark",
    "kind",
    "segment",
    "votes",
    "chosen",
    "correct_value",
    "correct",
    "group_size",
]


def rec(i: int, **over: object) -> ReplicationRecord:
    base = ReplicationRecord(
        replication=i, seed=12345, swarm_size=5, segments=5, segments_correct=5 - i % 3,
        success_all=i % 3 == 0, success_any=True, success_majority=i % 3 == 0,
        recognition_decisions=5, recognition_wrong=i % 2, advice_decisions=5, advice_wrong=0,
        group_decisions=10, advice_group_decisions=5, recognition_group_decisions=5,
        segment_pairs=25, segment_pairs_wrong=0, segment_groups=5,
        recognition_readings=25, recognition_readings_wrong=3, advice_readings=25,
        advice_readings_wrong=2, rounds=0, rounds_correct=0, round_accuracy=0.5 + i / 100,
        round_accuracy_theory=0.5, energy_j_per_mav=1234.5 + i, energy_j_per_mav_theory=1200.0,
        energy_j_swarm=6172.5 + 5 * i,
        energy_wm_per_mav=float(i), distance_m=500.0,
        flight_time_s=100.0 + i, messages_sent=100, messages_delivered=98, messages_lost=2,
        splits=0, mavs_lost=0, mavs_failed=0, mavs_battery_out=0, mavs_lost_wrong=0,
        mavs_lost_retries=0, mavs_lost_legs=0, mavs_lost_separated=0, events=321 + i,
        engine="des",
    )  # fmt: skip
    return dataclasses.replace(base, **over)  # type: ignore[arg-type]


def dec(i: int) -> DecisionRecord:
    return DecisionRecord(
        replication=i // 4, time_s=float(i), group=0, landmark=f"n{i}", kind="advice",
        segment=i % 4, votes=json.dumps({"n1": 4, "n2": 1}), chosen="n1",
        correct_value="n1", correct=True, group_size=5,
    )  # fmt: skip


def scenario():
    return scenario_from_dict({"name": "unit", "run": {"replications": 3, "seed": 12345}})


def test_fields_are_the_contract():
    assert [f.name for f in dataclasses.fields(ReplicationRecord)] == REPLICATION_CONTRACT
    assert [f.name for f in dataclasses.fields(DecisionRecord)] == DECISION_CONTRACT
    assert REPLICATION_SCHEMA.names == REPLICATION_CONTRACT
    assert DECISION_SCHEMA.names == DECISION_CONTRACT


def test_records_use_slots():
    r = rec(0)
    assert not hasattr(r, "__dict__")
    with pytest.raises(AttributeError):
        r.colour = "red"  # type: ignore[attr-defined]


def test_schema_types():
    s = REPLICATION_SCHEMA
    assert s.field("replication").type == pa.int64()
    assert s.field("success_majority").type == pa.bool_()
    assert s.field("energy_j_per_mav").type == pa.float64()
    assert s.field("engine").type == pa.string()
    assert DECISION_SCHEMA.field("time_s").type == pa.float64()
    assert DECISION_SCHEMA.field("correct").type == pa.bool_()
    assert not any(f.nullable for f in s)


def test_empty_and_full_tables_have_identical_schemas():
    empty = records_table([])
    full = records_table([rec(i) for i in range(3)])
    assert empty.num_rows == 0
    assert full.num_rows == 3
    assert empty.schema.equals(full.schema, check_metadata=True)
    assert empty.schema.equals(REPLICATION_SCHEMA, check_metadata=True)
    assert decisions_table([]).schema.equals(decisions_table([dec(1)]).schema)
    # Engines may hand in numpy scalars; the schema stays the same.
    t = records_table([rec(0, replication=np.int64(0), energy_j_swarm=np.float64(1.0))])
    assert t.schema.equals(REPLICATION_SCHEMA)


def test_wrong_row_type_rejected():
    with pytest.raises(TypeError, match="expected ReplicationRecord"):
        records_table([dec(0)])  # type: ignore[list-item]


def test_round_trip(tmp_path):
    records = [rec(i) for i in range(4)] + [rec(4, round_accuracy=math.nan)]
    path = write_parquet_atomic(records_table(records), tmp_path / "r.parquet")
    back = records_from_table(read_records(path))
    assert back[:4] == records[:4]
    assert math.isnan(back[4].round_accuracy)
    assert dataclasses.replace(back[4], round_accuracy=0.0) == dataclasses.replace(
        records[4], round_accuracy=0.0
    )
    assert pq.read_table(path).schema.equals(REPLICATION_SCHEMA)


def test_same_records_give_byte_identical_files(tmp_path):
    records = [rec(i) for i in range(50)]
    a = write_parquet_atomic(records_table(records), tmp_path / "a.parquet")
    b = write_parquet_atomic(records_table(list(records)), tmp_path / "sub" / "b.parquet")
    assert a.read_bytes() == b.read_bytes()
    c = write_parquet_atomic(records_table([rec(0, seed=1), *records[1:]]), tmp_path / "c.parquet")
    assert c.read_bytes() != a.read_bytes()


def test_failed_write_leaves_old_file_and_no_temp(tmp_path):
    target = tmp_path / "r.parquet"
    write_parquet_atomic(records_table([rec(0)]), target)
    before = target.read_bytes()
    with pytest.raises((TypeError, AttributeError, pa.ArrowException)):
        write_parquet_atomic("not a table", target)  # type: ignore[arg-type]
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.parquet"]


def test_json_atomic(tmp_path):
    obj = {"b": 1, "a": [math.nan, math.inf, np.float64(2.5), np.int32(3)], "c": np.arange(2)}
    path = write_json_atomic(obj, tmp_path / "x" / "o.json")
    text = path.read_text()
    assert json.loads(text) == {"b": 1, "a": [None, None, 2.5, 3], "c": [0, 1]}
    assert text.index('"b"') < text.index('"a"')  # key order kept
    assert text.endswith("\n")
    with pytest.raises(TypeError):
        write_json_atomic({"x": object()}, path)
    assert json.loads(path.read_text())["b"] == 1
    assert [p.name for p in path.parent.iterdir()] == ["o.json"]


def test_read_records_errors(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_records(tmp_path / "missing.parquet")
    bad = tmp_path / "bad.parquet"
    bad.write_text("hello")
    with pytest.raises(InputError, match="not a readable Parquet"):
        read_records(bad)
    partial = tmp_path / "partial.parquet"
    pq.write_table(pa.table({"replication": [0]}), partial)
    with pytest.raises(InputError, match="missing columns seed"):
        read_records(partial)


def run_result(trace: bool) -> RunResult:
    return RunResult(
        records=[rec(2), rec(0), rec(1)],
        decisions=[dec(i) for i in range(6)] if trace else [],
        engine="des",
        events=1000,
        wall_s=0.5,
    )


def test_write_run_new_folder(tmp_path):
    sc = scenario()
    out = tmp_path / "runs" / "unit-1"
    summary = {"mission_success": {"rate": 0.5, "ci95": [0.1, math.nan], "theory": None}}
    got = write_run(out, run_result(True), sc, summary, trace=True, terrain_hash="abc")
    assert got == out
    assert sorted(p.name for p in out.iterdir()) == [
        "decisions.parquet",
        "manifest.json",
        "replications.parquet",
        "summary.json",
    ]
    # No temporary sibling remains.
    assert [p.name for p in out.parent.iterdir()] == ["unit-1"]
    table = read_records(out)
    assert table.column("replication").to_pylist() == [0, 1, 2]  # sorted
    assert pq.read_table(out / "decisions.parquet").num_rows == 6
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["scenario_hash"] == scenario_hash(sc)
    assert manifest["scenario"] == json.loads(json.dumps(scenario_to_dict(sc)))
    assert manifest["terrain_hash"] == "abc"
    assert manifest["seed"] == 12345
    assert manifest["replications"] == 3
    assert manifest["engine"] == "des"
    assert manifest["created_utc"].endswith("Z")
    for pkg in ("mavsim", "python", "numpy", "simpy", "networkx", "osmnx", "pyarrow"):
        assert manifest["versions"][pkg], pkg
    assert json.loads((out / "summary.json").read_text()) == {
        "mission_success": {"rate": 0.5, "ci95": [0.1, None], "theory": None}
    }


def test_write_run_is_deterministic(tmp_path):
    sc = scenario()
    a = write_run(tmp_path / "a", run_result(False), sc, {}, trace=False)
    b = write_run(tmp_path / "b", run_result(False), sc, {}, trace=False)
    assert (a / "replications.parquet").read_bytes() == (b / "replications.parquet").read_bytes()
    assert not (a / "decisions.parquet").exists()


def test_write_run_into_existing_folder_replaces_stale_trace(tmp_path):
    sc = scenario()
    out = tmp_path / "run"
    write_run(out, run_result(True), sc, {}, trace=True)
    (out / "notes.txt").write_text("mine")
    write_run(out, run_result(False), sc, {"x": 1}, trace=False)
    assert sorted(p.name for p in out.iterdir()) == [
        "manifest.json",
        "notes.txt",
        "replications.parquet",
        "summary.json",
    ]
    assert json.loads((out / "summary.json").read_text()) == {"x": 1}
    assert json.loads((out / "manifest.json").read_text())["trace"] is False


def test_write_run_failure_leaves_nothing(tmp_path):
    with pytest.raises(TypeError):
        write_run(tmp_path / "run", run_result(True), scenario(), {"bad": object()}, trace=True)
    assert list(tmp_path.iterdir()) == []


def test_write_run_refuses_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        write_run(target, run_result(False), scenario(), {}, trace=False)


def test_parquet_is_readable_by_pandas(tmp_path):
    path = write_parquet_atomic(records_table([rec(i) for i in range(3)]), tmp_path / "r.parquet")
    df = pq.read_table(path).to_pandas()
    assert list(df.columns) == REPLICATION_CONTRACT
    assert df["energy_j_per_mav"].tolist() == [1234.5, 1235.5, 1236.5]


def test_path_objects_and_strings(tmp_path: Path):
    p = write_parquet_atomic(records_table([]), str(tmp_path / "e.parquet"))
    assert read_records(str(p)).num_rows == 0


def test_encode_votes_is_canonical():
    a = encode_votes({"n7": 3, "n2": np.int64(2)})
    assert a == '{"n2":2,"n7":3}'
    assert encode_votes({"n2": 2, "n7": 3}) == a
    assert json.loads(encode_votes({5: 1})) == {"5": 1}
