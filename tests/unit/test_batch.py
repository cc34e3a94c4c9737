"""The batch layer: grid parsing and expansion, seeds, chunks, executors, resume, summary.

Every sweep here runs the real engines (des for rows and identity, fast where many
replications are needed) on a small grid terrain, in-process or on a real process pool.
"""

from __future__ import annotations

import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import REPO, effective_counts

from mavsim import batch, theory
from mavsim.analysis import RateSums, summarize, summary_row
from mavsim.errors import InputError
from mavsim.progress import Progress
from mavsim.records import REPLICATION_FIELDS, records_table
from mavsim.scenario import scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.streams import cell_seed

BASE = {
    "name": "batch-test",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
    "landmarks": {"select": "all"},
    "mission": {"kind": "path", "segments": 3},
    "swarm": {"size": 3},
    "errors": {"recognition": 0.2, "advice": 0.1},
    "run": {"replications": 12, "seed": 7},
}


def make_scenario(**sections: dict) -> object:
    data = json.loads(json.dumps(BASE))
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return scenario_from_dict(data)


@pytest.fixture(scope="module")
def scenario():
    return make_scenario()


GRID = {"swarm.size": (1, 3), "errors.recognition": (0.1, 0.3)}


# -- grid parsing ------------------------------------------------------------------------


def test_parse_grid_item_reads_lists_ranges_and_scalars():
    assert batch.parse_grid_item("swarm.size=1-9:2") == ("swarm.size", (1, 3, 5, 7, 9))
    assert batch.parse_grid_item("swarm.size=1,2,4-5") == ("swarm.size", (1, 2, 4, 5))
    key, values = batch.parse_grid_item("errors.recognition=0.1-0.3:0.1")
    assert key == "errors.recognition"
    assert values == pytest.approx((0.1, 0.2, 0.3), abs=1e-12)
    assert all(isinstance(v, float) for v in values)
    assert batch.parse_grid_item("decision.tie_break=random, own") == (
        "decision.tie_break",
        ("random", "own"),
    )
    assert batch.parse_grid_item("swarm.battery_j=null,5e4") == (
        "swarm.battery_j",
        (None, 50000.0),
    )
    assert batch.parse_grid_item("errors.advice=-0.0,0.5") == ("errors.advice", (-0.0, 0.5))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("swarm.size", "expected KEY=V1,V2"),
        ("=1,2", "expected KEY=V1,V2"),
        ("swarm.size=", "expected KEY=V1,V2"),
        ("swarm.size=,,", "empty list"),
        ("swarm.size=5-1:0", "cannot read"),
        ("swarm.size=1,3,1", "listed twice"),
    ],
)
def test_parse_grid_item_rejects_bad_input(text, message):
    with pytest.raises(InputError, match=message):
        batch.parse_grid_item(text)


def test_parse_grid_refuses_a_repeated_key():
    with pytest.raises(InputError, match="given twice"):
        batch.parse_grid(["swarm.size=1", "swarm.size=3"])


def test_merge_grid_command_line_wins_per_key_and_keeps_order():
    yaml_grid = {"swarm.size": [1, 3], "errors.recognition": [0.1]}
    cli = {"errors.recognition": (0.2, 0.3), "errors.advice": (0.0,)}
    merged = batch.merge_grid(yaml_grid, cli)
    assert list(merged) == ["swarm.size", "errors.recognition", "errors.advice"]
    assert merged["errors.recognition"] == (0.2, 0.3)
    assert merged["swarm.size"] == (1, 3)


def test_tied_keys_share_one_list_of_values(scenario):
    key, values = batch.parse_grid_item("errors.recognition + errors.advice=0.1-0.3:0.1")
    assert key == "errors.recognition+errors.advice"
    assert batch.tied_keys(key) == ("errors.recognition", "errors.advice")
    grid = {key: values, "swarm.size": (1, 3)}
    assert batch.grid_columns(grid) == ["errors.recognition", "errors.advice", "swarm.size"]
    cells = batch.expand(scenario, grid)
    assert len(cells) == 6
    for c in cells:
        assert c.scenario.errors.recognition == c.scenario.errors.advice
        assert c.values["errors.recognition"] == c.values["errors.advice"]
        assert c.seed == cell_seed(7, c.values)
    with pytest.raises(InputError, match=r"errors\.advice set by two grid entries"):
        batch.expand(scenario, {key: values, "errors.advice": (0.1,)})
    with pytest.raises(InputError, match="given twice"):
        batch.parse_grid(["errors.recognition+errors.advice=0.1", "errors.advice=0.2"])
    with pytest.raises(InputError, match="expected KEY=V1,V2"):
        batch.parse_grid_item("errors.recognition+=0.1")


def test_a_tied_command_line_entry_replaces_the_yaml_entries_it_overlaps():
    yaml_grid = {"swarm.size": [1, 3], "errors.recognition": [0.1], "errors.advice": [0.2]}
    merged = batch.merge_grid(yaml_grid, {"errors.recognition+errors.advice": (0.3, 0.4)})
    assert merged == {"swarm.size": (1, 3), "errors.recognition+errors.advice": (0.3, 0.4)}


# -- expansion ---------------------------------------------------------------------------


def test_expand_is_a_fixed_cartesian_product_with_seeds_from_the_values(scenario):
    cells = batch.expand(scenario, GRID)
    assert [c.values for c in cells] == [
        {"swarm.size": 1, "errors.recognition": 0.1},
        {"swarm.size": 1, "errors.recognition": 0.3},
        {"swarm.size": 3, "errors.recognition": 0.1},
        {"swarm.size": 3, "errors.recognition": 0.3},
    ]
    assert [c.index for c in cells] == [0, 1, 2, 3]
    for c in cells:
        assert c.seed == cell_seed(7, c.values)
        assert c.scenario.run.seed == c.seed
        assert c.scenario.swarm.size == c.values["swarm.size"]
        assert c.scenario.errors.recognition == c.values["errors.recognition"]
    assert len({c.seed for c in cells}) == 4
    # The seed depends on the values, not on the order of the keys.
    flipped = batch.expand(scenario, {k: GRID[k] for k in reversed(GRID)})
    by_values = {c.key: c.seed for c in cells}
    assert {c.key: c.seed for c in flipped} == by_values
    # ... and not on the other cells of the grid.
    alone = batch.expand(scenario, {"swarm.size": (3,), "errors.recognition": (0.3,)})
    assert alone[0].seed == cells[3].seed


def test_each_cell_scenario_is_the_validated_one(scenario):
    """Expansion sets the cell's seeds without validating the scenario a second time; the
    result must equal the validated copy, hash included, with and without a plan seed."""
    from mavsim.scenario import replace_dotted, scenario_hash

    for base in (scenario, replace_dotted(scenario, {"run.plan_seed": -1})):
        for c in batch.expand(base, GRID):
            fixed = {"run.seed": c.seed}
            if base.run.plan_seed is None:
                fixed["run.plan_seed"] = base.run.seed
            want = replace_dotted(replace_dotted(base, c.values), fixed)
            assert c.scenario == want
            assert c.scenario_hash == scenario_hash(want)
            assert c.scenario.run.plan_seed == (7 if base.run.plan_seed is None else -1)
    assert scenario.run.seed == 7


def test_expand_resolves_values_so_equal_numbers_give_one_seed(scenario):
    as_int = batch.expand(scenario, {"errors.advice": (0,)})[0]
    as_float = batch.expand(scenario, {"errors.advice": (0.0,)})[0]
    assert as_int.seed == as_float.seed
    with pytest.raises(InputError, match="same values"):
        batch.expand(scenario, {"errors.advice": (0, 0.0)})


def test_expand_without_grid_is_one_cell_with_the_root_seed(scenario):
    (cell,) = batch.expand(scenario, {})
    assert cell.seed == 7
    assert cell.values == {}
    assert cell.describe() == "(no grid)"


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"swarm.sise": (1, 3)}, r"swarm\.sise.*unknown key.*swarm\.size"),
        ({"swarm.size": (3, 0)}, r"swarm\.size=0.*out of range"),
        ({"errors.recognition": ("high",)}, r"errors\.recognition='high'"),
        ({"run.replications": (5,)}, "cannot be swept"),
        ({"swarm.size": ()}, "empty list"),
    ],
)
def test_expand_rejects_bad_keys_and_values(scenario, grid, message):
    with pytest.raises(InputError, match=message):
        batch.expand(scenario, grid)


def test_cells_share_a_prepared_terrain_unless_the_seed_draws_it(scenario):
    by_size = batch.expand(scenario, {"swarm.size": (1, 3), "errors.advice": (0.1, 0.2)})
    assert len({batch.worker._prepare_key(c.scenario) for c in by_size}) == 1
    # A landmark set drawn once from the root seed is the same in every cell (common
    # random plans: the plan streams' seed is the sweep's root seed) ...
    drawn = make_scenario(landmarks={"select": "random", "fraction": 0.5})
    cells = batch.expand(drawn, {"swarm.size": (1, 3)})
    assert len({batch.worker._prepare_key(c.scenario) for c in cells}) == 1
    # ... unless run.plan_seed: -1 turns common random plans off (the cells' seeds)
    own = make_scenario(
        landmarks={"select": "random", "fraction": 0.5}, run={"seed": 7, "plan_seed": -1}
    )
    cells = batch.expand(own, {"swarm.size": (1, 3)})
    assert len({batch.worker._prepare_key(c.scenario) for c in cells}) == 2
    by_terrain = batch.expand(scenario, {"terrain.rows": (5, 6)})
    assert len({batch.worker._prepare_key(c.scenario) for c in by_terrain}) == 2


# -- chunks ------------------------------------------------------------------------------


@pytest.mark.parametrize("size", [1, 3, 7, 10, 11])
def test_chunk_grid_covers_each_replication_once(size):
    chunks = batch.plan_chunks(2, 0, 10, size, 10)
    reps = [r for c in chunks for r in range(c.first, c.last + 1)]
    assert reps == list(range(10))
    assert all(c.cell == 2 and 1 <= c.size <= size for c in chunks)


def test_chunk_grid_rounds_up_to_whole_chunks_and_continues_to_the_cap():
    first = batch.plan_chunks(0, 0, 10, 3, 23)
    assert [(c.first, c.last) for c in first] == [(0, 2), (3, 5), (6, 8), (9, 11)]
    more = batch.plan_chunks(0, 12, 40, 3, 23)
    assert [(c.first, c.last) for c in more] == [(12, 14), (15, 17), (18, 20), (21, 22)]
    assert batch.plan_chunks(0, 24, 40, 3, 23) == []
    assert batch.Chunk(3, 10, 19).shard_name == "chunk-3-10-19.parquet"


def test_plan_chunks_refuses_a_start_off_the_grid():
    with pytest.raises(ValueError, match="multiple"):
        batch.plan_chunks(0, 5, 20, 10, 20)
    with pytest.raises(ValueError, match="multiple"):  # at once, not when first iterated
        batch.iter_chunks(0, 5, 20, 10, 20)


def test_iter_chunks_walks_the_grid_without_listing_it():
    # A trillion chunks: only a lazy walk can hand out the first ones.
    chunks = batch.iter_chunks(4, 0, 10**12, 1, 10**12)
    assert [next(chunks), next(chunks)] == [batch.Chunk(4, 0, 0), batch.Chunk(4, 1, 1)]
    assert list(batch.iter_chunks(0, 6, 40, 3, 10)) == batch.plan_chunks(0, 6, 40, 3, 10)


def test_choose_chunk_size_targets_seconds_and_balances_workers():
    # 10 ms per replication: 2 s is 200 replications, capped by the cell.
    assert batch.choose_chunk_size(0.01, 10_000, 4, 2) == 200
    assert batch.choose_chunk_size(0.01, 40, 1, 1) == 40
    # A short sweep is cut finer for 4 chunks per worker, but not below 0.5 s of work.
    assert batch.choose_chunk_size(0.01, 400, 1, 2) == 50
    assert batch.choose_chunk_size(0.01, 100, 1, 8) == 50
    # Slow replications: at least one per chunk.
    assert batch.choose_chunk_size(30.0, 10, 2, 2) == 1


def test_the_cost_model_is_deterministic_and_grows_with_the_work(scenario):
    est = batch.estimate_seconds_per_replication
    small = make_scenario(swarm={"size": 1}, mission={"segments": 2})
    big = make_scenario(swarm={"size": 15}, mission={"segments": 5})
    assert est(scenario, "des") == est(scenario, "des")  # no measurement involved
    assert est(small, "des") < est(scenario, "des") < est(big, "des")
    assert est(scenario, "fast") < est(scenario, "des")
    cells = batch.expand(scenario, GRID)
    sizes = {batch.default_chunk_size(cells, "des", 10_000, 2) for _ in range(3)}
    assert len(sizes) == 1
    size = sizes.pop()
    # about DEFAULT_CHUNK_S of modelled work per chunk (the cost is the mean of 2 cells)
    per_rep = (est(cells[0].scenario, "des") + est(cells[-1].scenario, "des")) / 2
    assert size == batch.choose_chunk_size(per_rep, 10_000, len(cells), 2)
    assert abs(size * per_rep - batch.DEFAULT_CHUNK_S) <= per_rep


def test_grid_order_does_not_make_another_sweep():
    a = batch.grid._normal_grid({"swarm.size": (1, 3), "errors.recognition": (0.1, 0.3)})
    b = batch.grid._normal_grid({"errors.recognition": (0.3, 0.1), "swarm.size": (3, 1)})
    assert a == b
    assert a != batch.grid._normal_grid({"swarm.size": (1, 5), "errors.recognition": (0.1, 0.3)})


def test_shards_describe_their_cell(scenario, tmp_path):
    result = batch.run_sweep(scenario, GRID, replications=4, out_dir=tmp_path, workers=1)
    manifest = result.manifest
    assert manifest["format"] == batch.SWEEP_FORMAT
    for entry in manifest["cells"]:
        (path,) = (tmp_path / "shards").glob(f"chunk-{entry['cell']}-*.parquet")
        ident = json.loads(pq.read_schema(path).metadata[batch.SHARD_META_KEY])
        assert ident["cell_key"] == entry["key"]
        assert ident["seed"] == entry["seed"]
        assert ident["scenario_hash"] == entry["scenario_hash"]
        assert ident["terrain_hash"] == entry["terrain_hash"] == manifest["terrain_hash"]
        assert (ident["first"], ident["last"]) == (0, 3)


def test_a_shard_with_another_seed_is_refused(scenario, tmp_path):
    batch.run_sweep(scenario, GRID, replications=4, out_dir=tmp_path, workers=1)
    (path,) = (tmp_path / "shards").glob("chunk-1-*.parquet")
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    ident = json.loads(meta[batch.SHARD_META_KEY])
    ident["seed"] += 1
    meta[batch.SHARD_META_KEY] = json.dumps(ident).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)
    with pytest.raises(InputError, match=rf"{path.name}: a shard of another sweep \(seed"):
        batch.summarize_folder(tmp_path)
    with pytest.raises(InputError, match=path.name):
        batch.run_sweep(scenario, GRID, replications=4, out_dir=tmp_path, workers=1, resume=True)


def test_the_folder_lock_is_exclusive_and_released(tmp_path):
    from mavsim._atomic import lock_folder

    held = rf"locked by another mavsim process \(pid {os.getpid()}\)"
    with lock_folder(tmp_path / "out"):
        assert (tmp_path / "out" / ".lock").read_text().strip() == str(os.getpid())
        # a second open file description: flock refuses it even in this process
        with pytest.raises(InputError, match=held), lock_folder(tmp_path / "out"):
            pass
    with lock_folder(tmp_path / "out"):  # released on exit
        pass


def test_replace_folder_keeps_the_old_folder_when_filling_fails(tmp_path):
    from mavsim._atomic import replace_folder

    out = tmp_path / "run"
    replace_folder(out, lambda d: (d / "a.txt").write_text("old"))

    def half_then_fail(d: Path) -> None:
        (d / "a.txt").write_text("new")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        replace_folder(out, half_then_fail)
    assert [p.name for p in out.iterdir()] == ["a.txt"]
    assert (out / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left
    replace_folder(out, lambda d: (d / "b.txt").write_text("new"))
    assert [p.name for p in out.iterdir()] == ["b.txt"]


# -- sweeps: rows, identity, resume --------------------------------------------------------


def test_rows_equal_simulate_and_do_not_depend_on_chunks_or_workers(scenario, tmp_path):
    grid = {"swarm.size": (1, 3)}
    a = batch.run_sweep(
        scenario,
        grid,
        replications=10,
        out_dir=tmp_path / "a",
        workers=1,
        chunk_size=3,
        engine="des",
    )
    b = batch.run_sweep(
        scenario,
        grid,
        replications=10,
        out_dir=tmp_path / "b",
        workers=2,
        chunk_size=4,
        engine="des",
    )
    assert a.ok
    assert b.ok
    assert a.chunks_run == 2 * 4
    assert b.chunks_run == 2 * 3
    rows_a, rows_b = batch.read_rows(a.out_dir), batch.read_rows(b.out_dir)
    assert len(rows_a) == 20
    pd.testing.assert_frame_equal(rows_a, rows_b)
    # Each cell's rows are exactly what simulate gives for that cell's scenario.
    for cell in batch.expand(scenario, grid):
        direct = records_table(
            simulate(cell.scenario, replications=range(10), engine="des").records
        ).to_pandas()
        mine = rows_a[rows_a["cell"] == cell.index][list(REPLICATION_FIELDS)]
        pd.testing.assert_frame_equal(mine.reset_index(drop=True), direct)
        assert (
            rows_a.loc[rows_a["cell"] == cell.index, "swarm.size"] == cell.values["swarm.size"]
        ).all()


def test_a_sweep_without_grid_reproduces_mavsim_run(scenario, tmp_path):
    result = batch.run_sweep(scenario, {}, replications=6, out_dir=tmp_path, workers=1)
    rows = batch.read_rows(tmp_path)[list(REPLICATION_FIELDS)]
    direct = records_table(simulate(scenario, replications=range(6)).records).to_pandas()
    pd.testing.assert_frame_equal(rows, direct)
    assert result.summary["seed"].tolist() == [7]


def test_folder_layout_manifest_and_shard_columns(scenario, tmp_path):
    result = batch.run_sweep(
        scenario, GRID, replications=5, out_dir=tmp_path, workers=1, chunk_size=2
    )
    names = sorted(p.name for p in (tmp_path / "shards").iterdir())
    expected = sorted(
        f"chunk-{c}-{f}-{min(f + 1, 4)}.parquet" for c in range(4) for f in (0, 2, 4)
    )
    assert names == expected
    table = pq.read_table(tmp_path / "shards" / "chunk-3-2-3.parquet")
    assert table.column_names == [*REPLICATION_FIELDS, "swarm.size", "errors.recognition", "cell"]
    assert table.column("cell").to_pylist() == [3, 3]
    assert table.column("replication").to_pylist() == [2, 3]
    assert table.column("errors.recognition").to_pylist() == [0.3, 0.3]
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["kind"] == "mavsim-sweep"
    assert manifest["chunk_size"] == 2
    assert manifest["root_seed"] == 7
    assert manifest["grid"] == {"swarm.size": [1, 3], "errors.recognition": [0.1, 0.3]}
    assert [c["seed"] for c in manifest["cells"]] == [
        cell_seed(7, c["values"]) for c in manifest["cells"]
    ]
    assert manifest["versions"]["pyarrow"]
    assert len(manifest["terrain_hash"]) == 64
    assert manifest["scenario"]["run"]["seed"] == 7
    # summary.parquet and summary.csv hold the same table as summarize_folder.
    summary = pd.read_parquet(tmp_path / "summary.parquet")
    pd.testing.assert_frame_equal(summary, result.summary)
    csv = pd.read_csv(tmp_path / "summary.csv")
    assert list(csv.columns) == list(summary.columns)
    assert (summary["stopped"] == "fixed").all()
    assert summary["replications"].tolist() == [5, 5, 5, 5]


def test_resume_skips_finished_chunks_and_refuses_another_sweep(scenario, tmp_path):
    kw = {"replications": 6, "out_dir": tmp_path, "workers": 1, "chunk_size": 2}
    first = batch.run_sweep(scenario, GRID, **kw)
    before = batch.read_rows(tmp_path)
    (tmp_path / "shards" / "chunk-2-2-3.parquet").unlink()
    stray = tmp_path / "shards" / ".chunk-2-2-3.parquet.abc123.tmp"
    stray.write_bytes(b"half a file")
    again = batch.run_sweep(scenario, GRID, resume=True, **kw)
    assert (again.chunks_run, again.chunks_skipped) == (1, first.chunks_run - 1)
    assert not stray.exists()
    pd.testing.assert_frame_equal(batch.read_rows(tmp_path), before)
    done = batch.run_sweep(scenario, GRID, resume=True, **kw)
    assert done.chunks_run == 0
    pd.testing.assert_frame_equal(done.summary, first.summary)
    with pytest.raises(InputError, match="already holds a sweep"):
        batch.run_sweep(scenario, GRID, **kw)
    with pytest.raises(InputError, match=r"different sweep.*replications"):
        batch.run_sweep(scenario, GRID, resume=True, **{**kw, "replications": 8})
    with pytest.raises(InputError, match=r"different sweep.*grid"):
        batch.run_sweep(scenario, {"swarm.size": (1, 3)}, resume=True, **kw)
    with pytest.raises(InputError, match="uses 2"):
        batch.run_sweep(scenario, GRID, resume=True, **{**kw, "chunk_size": 3})
    with pytest.raises(InputError, match="not a sweep folder"):
        batch.run_sweep(scenario, GRID, resume=True, **{**kw, "out_dir": tmp_path / "x"})


def test_summarize_folder_reads_a_folder_still_being_written(scenario, tmp_path):
    batch.run_sweep(scenario, GRID, replications=4, out_dir=tmp_path, workers=1, chunk_size=2)
    shards = tmp_path / "shards"
    (shards / "chunk-1-2-3.parquet").unlink()
    (shards / "chunk-3-0-1.parquet").unlink()
    (shards / "chunk-3-2-3.parquet").unlink()
    (shards / ".chunk-3-0-1.parquet.x1y2.tmp").write_bytes(b"PAR1 partial")
    summary = batch.summarize_folder(tmp_path)
    assert summary["replications"].tolist() == [4, 2, 4, 0]
    assert summary["stopped"].tolist() == ["fixed", "incomplete", "fixed", "incomplete"]
    assert math.isnan(summary.loc[3, "mission_success"])
    assert summary.loc[3, "swarm_size"] == 3
    with pytest.raises(InputError, match="not a sweep folder"):
        batch.summarize_folder(shards)


def test_summary_is_analysis_summarize_of_each_cell(scenario, tmp_path):
    result = batch.run_sweep(scenario, GRID, replications=8, out_dir=tmp_path, workers=1)
    rows = batch.read_rows(tmp_path)
    for cell in batch.expand(scenario, GRID):
        expected = summary_row(summarize(rows[rows["cell"] == cell.index], cell.scenario))
        got = result.summary.iloc[cell.index]
        for col, value in expected.items():
            if math.isnan(value):
                assert math.isnan(got[col]), col
            else:
                assert got[col] == pytest.approx(value, rel=1e-12), col
        assert got["swarm.size"] == cell.values["swarm.size"]
        assert got["recognition_error"] == cell.values["errors.recognition"]


# -- failures ------------------------------------------------------------------------------


def fail_in_cell_one(task: batch.ChunkTask) -> batch.ChunkOutcome:
    """A chunk function that raises for cell 1 (runs in a worker process)."""
    if task.chunk.cell == 1:
        raise ValueError("boom in the model")
    return batch.run_chunk(task)


def die_once(task: batch.ChunkTask) -> batch.ChunkOutcome:
    """Kill the worker process the first time each chunk runs."""
    assert task.shard_path is not None
    marker = Path(task.shard_path).with_suffix(".died")
    if not marker.exists():
        marker.write_text("x")
        os._exit(13)
    return batch.run_chunk(task)


def always_kill_first_chunk(task: batch.ChunkTask) -> batch.ChunkOutcome:
    """Kill the worker every time chunk (0, 0..) runs."""
    if task.chunk.cell == 0 and task.chunk.first == 0:
        os._exit(13)
    return batch.run_chunk(task)


def test_a_chunk_that_raises_is_reported_and_the_rest_go_on(scenario, tmp_path):
    result = batch.run_sweep(
        scenario,
        GRID,
        replications=4,
        out_dir=tmp_path,
        workers=2,
        chunk_size=2,
        _chunk_fn=fail_in_cell_one,
    )
    assert not result.ok
    assert len(result.failures) == 2
    seed = batch.expand(scenario, GRID)[1].seed
    for f in result.failures:
        text = str(f)
        assert "cell 1 (swarm.size=1, errors.recognition=0.3)" in text
        assert f"seed {seed}" in text
        assert "ValueError: boom in the model" in text
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert summary["replications"].tolist() == [4, 0, 4, 4]
    assert summary["stopped"].tolist() == ["fixed", "incomplete", "fixed", "fixed"]


def test_a_chunk_whose_worker_dies_is_retried(scenario, tmp_path):
    grid = {"swarm.size": (1, 3)}
    clean = batch.run_sweep(
        scenario, grid, replications=4, out_dir=tmp_path / "clean", workers=1, chunk_size=2
    )
    result = batch.run_sweep(
        scenario,
        grid,
        replications=4,
        out_dir=tmp_path / "dies",
        workers=2,
        chunk_size=2,
        _chunk_fn=die_once,
    )
    assert result.ok, result.failures
    assert len(list((tmp_path / "dies" / "shards").glob("*.died"))) == clean.chunks_run
    pd.testing.assert_frame_equal(batch.read_rows(result.out_dir), batch.read_rows(clean.out_dir))


def test_a_chunk_that_always_kills_its_worker_fails_alone(scenario, tmp_path):
    result = batch.run_sweep(
        scenario,
        {"swarm.size": (1, 3)},
        replications=4,
        out_dir=tmp_path,
        workers=2,
        chunk_size=2,
        _chunk_fn=always_kill_first_chunk,
    )
    assert [(f.chunk.cell, f.chunk.first) for f in result.failures] == [(0, 0)]
    assert f"died {batch.MAX_ATTEMPTS} times" in str(result.failures[0])
    assert result.summary["replications"].tolist() == [2, 4]


_IMPORTS_SCRIPT = """
import json, sys
from mavsim import batch
from mavsim.batch.executors import _PRELOAD
from mavsim.scenario import scenario_from_dict

for name in _PRELOAD:  # what a pool worker, forked from the fork server, starts with
    __import__(name)
imported = set()

def chunk(task):
    before = set(sys.modules)
    outcome = batch.run_chunk(task)
    imported.update(set(sys.modules) - before)
    return outcome

paper = json.loads(sys.argv[1])
java = {k: paper[k] for k in ("name", "terrain", "swarm", "errors", "run")}
for data in (paper, {**java, "model": "mavsim-java"}):  # java: its default tour
    for engine in ("des", "fast"):
        data["run"]["engine"] = engine
        out = f"{sys.argv[2]}/{data['model']}-{engine}"
        batch.run_sweep(scenario_from_dict(data), {}, replications=2, out_dir=out,
                        workers=1, _chunk_fn=chunk)
print(json.dumps(sorted(imported)))
"""


def test_pool_workers_start_with_everything_a_chunk_imports(tmp_path):
    """The fork server preloads what a chunk imports, so each new worker (and each one
    that replaces a worker that died) starts in milliseconds, not after importing
    scipy.stats, pandas and networkx again (about 1.5 s each).

    The chunks run in a fresh interpreter that has imported only ``_PRELOAD``, as a
    worker forked from the server has; anything a chunk of either model or engine
    imports beyond that is listed.
    """
    proc = subprocess.run(
        [sys.executable, "-c", _IMPORTS_SCRIPT, json.dumps(BASE), str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = json.loads(proc.stdout.strip().splitlines()[-1])
    heavy = ("mavsim", "scipy", "pandas", "networkx", "numpy", "pyarrow")
    assert [m for m in imported if m.split(".")[0] in heavy] == []


def test_the_no_workers_grace_is_the_documented_10_s(monkeypatch):
    from mavsim.batch.executors import NO_WORKERS_ENV, no_workers_grace_s

    monkeypatch.delenv(NO_WORKERS_ENV, raising=False)
    assert no_workers_grace_s() == batch.executors.NO_WORKERS_GRACE_S == 10.0
    model = (REPO / "docs" / "model.md").read_text(encoding="utf-8")
    assert f"no worker for `{NO_WORKERS_ENV}` seconds, 10 s\nby default" in model
    monkeypatch.setenv(NO_WORKERS_ENV, "0.5")
    assert no_workers_grace_s() == 0.5


@pytest.mark.parametrize("text", ["soon", "0", "-1", "nan", "inf"])
def test_a_bad_no_workers_grace_is_refused(monkeypatch, text):
    from mavsim.batch.executors import NO_WORKERS_ENV, no_workers_grace_s

    monkeypatch.setenv(NO_WORKERS_ENV, text)
    with pytest.raises(InputError) as err:
        no_workers_grace_s()
    assert str(err.value) == (
        f"{NO_WORKERS_ENV} must be a positive number of seconds; got {text!r}"
    )


# -- target-ci -----------------------------------------------------------------------------


def _half_width(summary_row_: pd.Series) -> float:
    m = batch.TARGET_METRIC
    return (summary_row_[f"{m}_hi"] - summary_row_[f"{m}_lo"]) / 2


def test_target_ci_adds_chunks_until_the_half_width_is_reached(tmp_path):
    scn = make_scenario()
    grid = {"swarm.size": (1, 3)}
    # a half-width of 0.03 takes about 1,000 replications a cell: many batches of 40
    kw = {
        "replications": 40,
        "target_ci": 0.03,
        "max_replications": 4000,
        "chunk_size": 40,
        "engine": "fast",
    }
    one = batch.run_sweep(scn, grid, out_dir=tmp_path / "w1", workers=1, **kw)
    assert one.summary["stopped"].tolist() == ["target", "target"]
    for _, row in one.summary.iterrows():
        assert _half_width(row) < 0.03
        assert 40 < row["replications"] < 4000
        assert row["replications"] % 40 == 0
    # The stop is decided on whole batches, so it does not depend on the executor.
    two = batch.run_sweep(scn, grid, out_dir=tmp_path / "w2", workers=2, **kw)
    pd.testing.assert_frame_equal(one.summary, two.summary)
    # Without the last batch the cell had not reached the target.
    rows = batch.read_rows(tmp_path / "w1")
    for cell, n in enumerate(one.summary["replications"]):
        sub = rows[(rows["cell"] == cell) & (rows["replication"] < 40)]
        lo, hi = RateSums.of(sub["recognition_wrong"], sub["recognition_decisions"]).interval()
        assert (hi - lo) / 2 >= 0.03
        assert len(rows[rows["cell"] == cell]) == n


def test_target_ci_resumes_to_the_same_stop(tmp_path):
    kw = {
        "replications": 40,
        "target_ci": 0.035,
        "max_replications": 4000,
        "chunk_size": 40,
        "engine": "fast",
        "workers": 1,
        "out_dir": tmp_path,
    }
    grid = {"swarm.size": (1, 3)}
    full = batch.run_sweep(make_scenario(), grid, **kw)
    shards = sorted(
        (tmp_path / "shards").glob("chunk-0-*.parquet"), key=lambda p: int(p.name.split("-")[2])
    )
    assert len(shards) > 2
    for p in shards[-2:]:
        p.unlink()
    again = batch.run_sweep(make_scenario(), grid, resume=True, **kw)
    assert again.chunks_run == 2
    pd.testing.assert_frame_equal(again.summary, full.summary)


def test_read_rows_with_columns(scenario, tmp_path):
    batch.run_sweep(scenario, GRID, replications=3, out_dir=tmp_path, workers=1)
    rows = batch.read_rows(tmp_path, columns=["engine", "success_all"])
    assert list(rows.columns) == ["engine", "success_all"]
    assert len(rows) == 12
    full = batch.read_rows(tmp_path)
    assert rows["success_all"].tolist() == full["success_all"].tolist()


def test_target_ci_stops_at_the_cap(tmp_path):
    result = batch.run_sweep(
        make_scenario(),
        {"swarm.size": (1,)},
        replications=30,
        target_ci=0.001,
        max_replications=100,
        chunk_size=30,
        out_dir=tmp_path,
        workers=1,
        engine="fast",
    )
    assert result.summary["stopped"].tolist() == ["cap"]
    assert result.summary["replications"].tolist() == [100]
    assert _half_width(result.summary.iloc[0]) >= 0.001


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"target_ci": 0.0}, "half-width"),
        ({"target_ci": 0.01, "max_replications": 3}, "at least the replications"),
        ({"max_replications": 50}, "only with a target_ci"),
        ({"replications": 0}, "at least 1"),
        ({"chunk_size": 0}, "at least 1"),
        ({"workers": 0}, "at least 1"),
    ],
)
def test_bad_options_raise_input_error_before_writing(scenario, tmp_path, kw, message):
    args = {"replications": 4, **kw}
    with pytest.raises(InputError, match=message):
        batch.run_sweep(scenario, GRID, out_dir=tmp_path / "out", **args)
    assert not (tmp_path / "out" / "manifest.json").exists()


_PEAK_SCRIPT = """
import json, sys, tracemalloc
from pathlib import Path
from mavsim import batch
from mavsim.scenario import scenario_from_dict

scn = scenario_from_dict(json.loads(sys.argv[1]))
out = Path(sys.argv[2])
# one chunk per cell: the parent's per-chunk bookkeeping is test_batch_memory.py's
kw = {"replications": 300, "chunk_size": 300, "workers": 2, "engine": "fast"}
# Both grids have more cells than the worker's cache of prepared terrains holds.
few = {"errors.advice": (0.1, 0.2, 0.3), "swarm.size": (1, 3)}
many = {"errors.advice": (0.1, 0.2, 0.3, 0.4, 0.5, 0.6), "swarm.size": (1, 3, 5, 7)}
# warm imports and the fork server (the same code paths, on fewer replications)
batch.run_sweep(scn, few, out_dir=out / "warm", **{**kw, "replications": 20, "chunk_size": 10})
peaks = []
for name, grid in (("a", few), ("b", many)):
    tracemalloc.start()
    batch.run_sweep(scn, grid, out_dir=out / name, **kw)
    peaks.append(tracemalloc.get_traced_memory()[1])
    tracemalloc.stop()
print(json.dumps(peaks))
"""


def test_parent_memory_does_not_grow_with_the_number_of_cells(tmp_path):
    """Workers write the rows; the parent keeps counters and reads one cell at a time.

    The parent's Python allocations (tracemalloc; the workers are other processes) are
    measured for a sweep of 6 cells and one of 24 cells of 300 rows each, in a fresh
    interpreter: tracemalloc traces every thread, and threads left by other tests in the
    same process (a Dask client, say) would be counted too.
    """
    proc = subprocess.run(
        [sys.executable, "-c", _PEAK_SCRIPT, json.dumps(BASE), str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    peak_few, peak_many = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(batch.read_rows(tmp_path / "b", columns=["cell"])) == 24 * 300
    # 4 times the cells and rows; the peak may grow by the per-cell bookkeeping only.
    assert peak_many < 1.5 * peak_few, (peak_few, peak_many)


# -- agreement with theory -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("engine", "reps"),
    [("fast", 4000), pytest.param("des", 3000, marks=pytest.mark.slow)],
)
def test_paper_sweep_summary_agrees_with_theory(tmp_path, engine, reps):
    """p_m, q_m and ((1-p_m)(1-q_m))^k within 4 standard errors, m in {1, 3, 5}.

    Binary alternatives, per-MAV advice, ideal radio, optimistic ties and abort: the
    conditions under which the closed forms are exact (docs/model.md 3.3). Fixed seeds; four
    standard errors of the exact value make a false alarm a 6e-5 event per check.
    """
    p, q, k = 0.25, 0.15, 4
    scn = make_scenario(
        errors={"recognition": p, "advice": q}, mission={"kind": "path", "segments": k}
    )
    result = batch.run_sweep(
        scn,
        {"swarm.size": (1, 3, 5)},
        replications=reps,
        out_dir=tmp_path,
        workers=2 if engine == "des" else 1,
        engine=engine,
    )
    rows = batch.read_rows(tmp_path)
    for _, row in result.summary.iterrows():
        m = int(row["swarm.size"])
        p_m, q_m = theory.majority_error(m, p), theory.majority_error(m, q)
        success = ((1 - p_m) * (1 - q_m)) ** k
        cell_rows = rows[rows["cell"] == row["cell"]]
        checks = [
            (
                "recognition_decision_error",
                p_m,
                effective_counts(cell_rows, "recognition_wrong", "recognition_decisions")[1],
            ),
            (
                "advice_decision_error",
                q_m,
                effective_counts(cell_rows, "advice_wrong", "advice_decisions")[1],
            ),
            ("mission_success", success, len(cell_rows)),
        ]
        for metric, exact, n in checks:
            assert row[f"{metric}_theory"] == pytest.approx(exact, rel=1e-12)
            se = math.sqrt(exact * (1 - exact) / n)
            assert abs(row[metric] - exact) <= 4 * se, (m, metric, row[metric], exact)
            assert row[f"{metric}_lo"] <= row[metric] <= row[f"{metric}_hi"]
        assert row["replications"] == reps
        assert set(cell_rows["engine"]) == {engine}


# -- progress ------------------------------------------------------------------------------


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_silent_off_a_terminal_and_draws_on_one():
    quiet = io.StringIO()
    bar = Progress(10, "replications", stream=quiet)
    bar.update(5)
    bar.close()
    assert quiet.getvalue() == ""
    assert bar.done == 5
    tty = _Tty()
    bar = Progress(10, "replications", stream=tty, min_interval_s=0.0)
    bar.update(4, info="1/3 cells")
    text = tty.getvalue()
    assert "4/10 replications" in text
    assert "1/3 cells" in text
    assert "replications/s" in text
    assert "ETA" in text
    assert "40.0%" in text
    bar.total += 10  # a sweep plans more chunks as it goes
    bar.update(1)
    assert "5/20 replications" in tty.getvalue()
    bar.close()
    # erased: the last thing drawn is a blank line, ended by a carriage return
    *_, last, end = tty.getvalue().split("\r")
    assert end == ""
    assert last.strip() == ""
    assert not bar.enabled
    forced_off = Progress(10, "x", enabled=False, stream=_Tty())
    forced_off.update(10)
    assert forced_off.stream.getvalue() == ""
    assert forced_off.done == 10
    forced_on = Progress(10, "x", enabled=True, stream=io.StringIO(), min_interval_s=0.0)
    forced_on.update(3)
    assert "3/10 x" in forced_on.stream.getvalue()


def test_progress_waits_for_its_first_interval():
    # A run that finishes within the first interval leaves nothing on the terminal.
    tty = _Tty()
    with Progress(10, "replications", stream=tty, min_interval_s=60.0) as bar:
        bar.update(10)
    assert tty.getvalue() == ""


# -- common random plans -------------------------------------------------------------------


def _plans(cell_scenario: object, reps: range) -> list[tuple[str, ...]]:
    from mavsim.sim.prepare import prepare
    from mavsim.sim.streams import streams_for

    prepared = prepare(cell_scenario)
    out = []
    for i in reps:
        streams = streams_for(cell_scenario, i)
        lgraph = prepared.landmark_graph(streams)
        out.append(tuple(prepared.mission_for(streams, lgraph, cell_scenario).waypoints))
    return out


def test_cells_that_differ_only_in_m_fly_identical_plans(tmp_path):
    """Replication i of every cell flies the same plan and landmark draw (docs/metrics.md).

    Without errors every MAV flies the whole plan, so energy and distance per MAV are
    the plan's alone: equal across m, replication by replication.
    """
    scn = make_scenario(
        errors={"recognition": 0.0, "advice": 0.0},
        landmarks={"select": "random", "fraction": 0.5, "per_replication": True},
    )
    grid = {"swarm.size": (1, 3, 5)}
    cells = batch.expand(scn, grid)
    assert len({c.seed for c in cells}) == 3  # the other streams still differ per cell
    plans = [_plans(c.scenario, range(8)) for c in cells]
    assert plans[0] == plans[1] == plans[2]
    assert len(set(plans[0])) > 1  # and differ between replications
    result = batch.run_sweep(scn, grid, replications=8, out_dir=tmp_path / "s", workers=1)
    rows = batch.read_rows(tmp_path / "s").sort_values(["cell", "replication"])
    per_cell = [rows[rows["cell"] == c]["distance_m"].to_numpy() for c in range(3)]
    assert result.ok
    # (to rounding: the per-MAV mean is a sum over m MAVs divided by m)
    np.testing.assert_allclose(per_cell[1], per_cell[0], rtol=1e-12)
    np.testing.assert_allclose(per_cell[2], per_cell[0], rtol=1e-12)
    # run.plan_seed: -1 turns it off: each cell draws its own plans
    own = batch.expand(make_scenario(run={"seed": 7, "plan_seed": -1}), grid)
    assert _plans(own[0].scenario, range(8)) != _plans(own[1].scenario, range(8))


def test_target_metric_drives_the_stop(tmp_path):
    scn = make_scenario()
    kw = {"replications": 40, "target_ci": 0.03, "max_replications": 4000, "chunk_size": 40}
    res = batch.run_sweep(
        scn,
        {"swarm.size": (3,)},
        out_dir=tmp_path / "t",
        workers=1,
        engine="fast",
        target_metric="advice_decision_error",
        **kw,
    )
    row = res.summary.iloc[0]
    assert row["stopped"] == "target"
    assert (row["advice_decision_error_hi"] - row["advice_decision_error_lo"]) / 2 < 0.03
    assert res.manifest["target_metric"] == "advice_decision_error"
    with pytest.raises(InputError, match="target_metric: energy_j_per_mav; allowed"):
        batch.run_sweep(scn, {}, out_dir=tmp_path / "x", target_metric="energy_j_per_mav", **kw)
    with pytest.raises(InputError, match="only with a target_ci"):
        batch.run_sweep(scn, {}, out_dir=tmp_path / "y", target_metric="mission_success")
