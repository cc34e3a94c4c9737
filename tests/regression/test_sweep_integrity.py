"""Sweeps that cannot lie: resume by value, terrain identity, the folder lock, damage.

Every test runs the command (:func:`mavsim.cli.main`, in process: the same one line and
exit code as ``python -m mavsim``, without a second interpreter importing the stack), or
:func:`mavsim.batch.run_sweep` where the point is the folder's content, and checks the
outcome a researcher would see: the exit code, one line on stderr, the summary and the
rows. The real command runs in a subprocess where processes are the point (the lock, a
download in the parent, a refusal before any worker starts) and for one refused resume.
One finished sweep folder is built per module and copied by the tests that damage it.
The Dask tests live in ``test_sweep_cluster.py``.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from conftest import REPO

from mavsim import batch
from mavsim.cli import main
from mavsim.errors import MavsimError
from mavsim.scenario import load_scenario

FIXTURE_OSM = REPO / "tests" / "fixtures" / "blocks.osm"

SCENARIO = """\
name: integrity
model: paper
terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}
mission: {kind: path, segments: 3}
swarm: {size: 3}
errors: {recognition: 0.2, advice: 0.1}
run: {replications: 12, seed: 4731, engine: des}
"""
GRID = ["swarm.size=1,3", "errors.recognition=0.1,0.3"]
REPS = 12
CHUNK = 4


def mavsim(*args: str | Path, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``python -m mavsim ARGS`` in a subprocess (the installed command's code)."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "mavsim", *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def cli(capsys: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, str, str]:
    """Run ``mavsim ARGS`` in this process; return the exit code, stdout and stderr."""
    capsys.readouterr()  # start from empty streams
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def grid_args(grid: list[str]) -> list[str]:
    return [a for item in grid for a in ("--grid", item)]


def one_line(stderr: str) -> str:
    """The stderr of a refused command: exactly one line, no traceback."""
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, stderr
    return lines[0]


def shard_files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "shards").glob("chunk-*.parquet"))}


def drop_some_shards(out: Path) -> int:
    """Leave the folder as a sweep killed mid-run would: some shards, no summary."""
    shards = sorted((out / "shards").glob("chunk-*.parquet"))
    for p in shards[1::2]:
        p.unlink()
    for name in ("summary.parquet", "summary.csv"):
        (out / name).unlink(missing_ok=True)
    return len(shards[::2])


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The scenario, read only by every test (one path: a folder built from it resumes)."""
    path = tmp_path_factory.mktemp("scn") / "integrity.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def reference(scenario_file, tmp_path_factory) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Summary and rows of the sweep, uninterrupted, in-process, with other chunks."""
    out = tmp_path_factory.mktemp("reference") / "sweep"
    result = batch.run_sweep(
        load_scenario(scenario_file),
        batch.parse_grid(GRID),
        replications=REPS,
        out_dir=out,
        workers=1,
        chunk_size=REPS,
    )
    assert result.ok
    return result.summary, batch.read_rows(out)


@pytest.fixture(scope="module")
def finished(scenario_file, tmp_path_factory) -> Path:
    """The folder of ``mavsim sweep`` (:func:`_sweep`'s command), finished: never changed,
    copied by :func:`finished_copy` for a test to damage."""
    out = tmp_path_factory.mktemp("finished") / "sweep"
    assert main([str(a) for a in _sweep(scenario_file, out)]) == 0
    return out


@pytest.fixture
def finished_copy(finished: Path, tmp_path: Path) -> Path:
    """A copy of the finished sweep folder, this test's own."""
    out = tmp_path / "sweep"
    shutil.copytree(finished, out)
    return out


# -- fault 1: resume with the grid in another order ---------------------------------------


def test_resume_with_the_grid_options_swapped_matches_shards_by_value(
    scenario_file, reference, finished_copy, capsys
):
    """Cells follow the --grid order; a resume in the other order must not mix cells."""
    ref_summary, ref_rows = reference
    out = finished_copy
    kept = drop_some_shards(out)

    swapped = grid_args(GRID[::-1])
    code, _, err = cli(
        capsys, "sweep", scenario_file, *swapped, "-r", REPS, "--chunk-size", CHUNK,
        "--workers", "1", "--out", out, "--quiet", "--resume", "--format", "csv",
    )  # fmt: skip
    assert code == 0, err
    assert len(shard_files(out)) == 4 * REPS // CHUNK > kept
    pd.testing.assert_frame_equal(pd.read_parquet(out / "summary.parquet"), ref_summary)
    pd.testing.assert_frame_equal(batch.read_rows(out), ref_rows)
    # every shard's rows are those of the cell whose values its metadata names
    manifest = json.loads((out / "manifest.json").read_text())
    for p in (out / "shards").glob("chunk-*.parquet"):
        ident = json.loads(pq.read_schema(p).metadata[batch.SHARD_META_KEY])
        entry = manifest["cells"][ident["cell"]]
        assert ident["cell_key"] == entry["key"]
        rows = pq.read_table(p).to_pandas()
        for key, value in entry["values"].items():
            assert (rows[key] == value).all(), (p.name, key)


def test_the_same_sweep_in_either_grid_order_gives_the_same_summary(scenario_file, tmp_path):
    scn = load_scenario(scenario_file)
    kw = {"replications": REPS, "workers": 1, "chunk_size": CHUNK}
    a = batch.run_sweep(scn, batch.parse_grid(GRID), out_dir=tmp_path / "a", **kw)
    b = batch.run_sweep(scn, batch.parse_grid(GRID[::-1]), out_dir=tmp_path / "b", **kw)
    keys = ["swarm.size", "errors.recognition"]
    metrics = [c for c in a.summary.columns if c not in ("cell", *keys)]

    def by_value(df: pd.DataFrame) -> pd.DataFrame:
        return df.sort_values(keys).reset_index(drop=True)[keys + metrics]

    pd.testing.assert_frame_equal(by_value(a.summary), by_value(b.summary))


def test_a_shard_of_another_cell_is_refused_naming_the_file(
    scenario_file, finished_copy, tmp_path
):
    """The real command (a subprocess): the refusal's exit code and its one line."""
    out = finished_copy
    shards = out / "shards"
    # a shard renamed to another cell's name (what a position-keyed writer produced)
    (shards / "chunk-1-0-3.parquet").unlink()
    shutil.copy(shards / "chunk-2-0-3.parquet", shards / "chunk-1-0-3.parquet")
    refused = mavsim("report", out, cwd=tmp_path)
    assert refused.returncode == 2
    line = one_line(refused.stderr)
    assert "chunk-1-0-3.parquet" in line
    assert "cell 2, not 1" in line
    resumed = mavsim(
        "sweep", scenario_file, *grid_args(GRID), "-r", REPS, "--chunk-size", CHUNK,
        "--workers", "1", "--out", out, "--quiet", "--resume", cwd=tmp_path,
    )  # fmt: skip
    assert resumed.returncode == 2
    assert "chunk-1-0-3.parquet" in one_line(resumed.stderr)


# -- fault 2: resume after the terrain changed ----------------------------------------------


def _move_a_node(osm: Path) -> None:
    """Edit the map: move node 1011 by about 50 m (its streets get other lengths)."""
    text = osm.read_text(encoding="utf-8")
    edited = re.sub(
        r'(<node id="1011"[^>]*lat=")45\.0010000(")', r"\g<1>45.0014500\g<2>", text, count=1
    )
    assert edited != text
    osm.write_text(edited, encoding="utf-8")


def test_resume_refuses_an_edited_terrain_file(scenario_file, tmp_path, capsys):
    osm = tmp_path / "map.osm"
    shutil.copy(FIXTURE_OSM, osm)
    out = tmp_path / "sweep"
    args = [
        "sweep", scenario_file, "--terrain", osm, "--grid", "swarm.size=1,3", "-r", "8",
        "--chunk-size", "2", "--workers", "1", "--out", out, "--quiet",
    ]  # fmt: skip
    code, _, err = cli(capsys, *args)
    assert code == 0, err
    drop_some_shards(out)
    before = shard_files(out)
    _move_a_node(osm)

    code, _, err = cli(capsys, *args, "--resume")
    assert code == 2, err
    line = one_line(err)
    assert "changed terrain" in line
    assert "terrain hash" in line
    assert shard_files(out) == before  # nothing written, nothing removed
    assert not (out / "summary.parquet").exists()
    # the original map resumes
    shutil.copy(FIXTURE_OSM, osm)
    code, _, err = cli(capsys, *args, "--resume")
    assert code == 0, err


def test_a_worker_that_sees_another_terrain_fails_its_chunk(scenario_file, tmp_path):
    """The terrain edited while the sweep runs: chunks of the new map are refused."""
    osm = tmp_path / "map.osm"
    shutil.copy(FIXTURE_OSM, osm)
    scn = load_scenario(scenario_file, terrain=str(osm))
    cells = batch.driver._prepare_cells(batch.expand(scn, {"swarm.size": (1,)}))
    _move_a_node(osm)
    batch.worker._PREPARED.clear()  # a fresh worker loads the edited file
    task = batch.ChunkTask(
        chunk=batch.Chunk(0, 0, 1),
        seed=cells[0].seed,
        values=tuple(cells[0].values.items()),
        grid_types=(("swarm.size", "int64"),),
        scenario=cells[0].scenario,
        engine="des",
        shard_path=str(tmp_path / "shards" / "chunk-0-0-1.parquet"),
        cell_key=cells[0].key,
        scenario_hash=cells[0].scenario_hash,
        terrain_hash=cells[0].terrain_hash,
    )
    with pytest.raises(MavsimError, match="terrain changed during the sweep"):
        batch.run_chunk(task)
    assert not (tmp_path / "shards" / "chunk-0-0-1.parquet").exists()
    batch.worker._PREPARED.clear()


# -- the lock -------------------------------------------------------------------------------


def _start(args: list, cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [sys.executable, "-m", "mavsim", *map(str, args)],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_shard(proc: subprocess.Popen, out: Path, timeout_s: float = 60) -> None:
    deadline = time.monotonic() + timeout_s
    while not any((out / "shards").glob("chunk-*.parquet")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no shard written in time"
        time.sleep(0.02)


def test_a_second_sweep_on_a_locked_folder_exits_2_naming_the_pid(scenario_file, tmp_path):
    out = tmp_path / "sweep"
    args = [
        "sweep", scenario_file, *grid_args(GRID), "-r", "1000", "--chunk-size", "5",
        "--workers", "1", "--out", out, "--quiet",
    ]  # fmt: skip
    first = _start(args, tmp_path)
    try:
        _wait_for_shard(first, out)
        t0 = time.monotonic()
        second = mavsim(*args, "--resume", cwd=tmp_path)
        assert time.monotonic() - t0 < 20
        assert first.poll() is None, "the first sweep ended before the second was refused"
        assert second.returncode == 2, second.stderr
        line = one_line(second.stderr)
        assert f"pid {first.pid}" in line
        assert str(out) in line
        # kill -9 leaves no stale lock: the kernel drops it with the process
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=30)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    resumed = mavsim(*args, "--resume", cwd=tmp_path, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    rows = batch.read_rows(out, columns=["cell", "replication"])
    assert len(rows) == 4 * 1000
    assert not rows.duplicated().any()


# -- damaged shards and manifests -------------------------------------------------------


def _sweep(scenario_file: Path, out: Path, *extra: str) -> list:
    return [
        "sweep", scenario_file, *grid_args(GRID), "-r", REPS, "--chunk-size", CHUNK,
        "--workers", "1", "--out", out, "--quiet", "--format", "csv", *extra,
    ]  # fmt: skip


@pytest.mark.parametrize("damage", ["truncated", "wrong schema", "garbage"])
def test_a_damaged_shard_is_named_by_report_and_run_again_by_resume(
    damage, scenario_file, reference, finished_copy, capsys
):
    _, ref_rows = reference
    out = finished_copy
    victim = out / "shards" / "chunk-2-4-7.parquet"
    if damage == "truncated":
        data = victim.read_bytes()
        victim.write_bytes(data[: len(data) // 2])
    elif damage == "wrong schema":
        pq.write_table(pa.table({"x": [1, 2, 3, 4]}), victim)
    else:
        victim.write_bytes(b"not a parquet file at all")

    code, out_text, err = cli(capsys, "report", out, "--format", "csv")
    assert code == 0, err
    assert "Traceback" not in err
    named = [ln for ln in err.splitlines() if "damaged shard" in ln]
    assert len(named) == 1
    assert str(victim) in named[0]
    assert "1 of 4 cells incomplete" in err
    summary = pd.read_csv(io.StringIO(out_text))
    assert summary["replications"].tolist() == [REPS, REPS, REPS - CHUNK, REPS]

    code, _, err = cli(capsys, *_sweep(scenario_file, out, "--resume"))
    assert code == 0, err
    assert "chunk-2-4-7.parquet" in err  # said that it was set aside
    assert "Traceback" not in err
    pd.testing.assert_frame_equal(batch.read_rows(out), ref_rows)
    code, _, err = cli(capsys, "report", out)
    assert code == 0
    assert err == ""


@pytest.mark.parametrize(
    ("damage", "what"),
    [
        ("{not json", "not readable JSON"),
        ("drop scenario", "field 'scenario' is missing"),
        ("drop cells", "field 'cells' is missing"),
        ("bad cell", "cells[1].seed is missing"),
    ],
)
def test_a_damaged_manifest_is_one_clear_line(damage, what, scenario_file, finished_copy, capsys):
    out = finished_copy
    manifest = out / "manifest.json"
    if damage.startswith("{"):
        manifest.write_text(damage)
    else:
        data = json.loads(manifest.read_text())
        if damage == "drop scenario":
            del data["scenario"]
        elif damage == "drop cells":
            del data["cells"]
        else:
            del data["cells"][1]["seed"]
        manifest.write_text(json.dumps(data))
    before = shard_files(out)
    for args in (("report", out), _sweep(scenario_file, out, "--resume")):
        code, _, err = cli(capsys, *args)
        assert code == 2, err
        line = one_line(err)
        assert str(manifest) in line
        assert what in line
    assert shard_files(out) == before


# -- fail once, before any worker starts -------------------------------------------------------


def test_an_offline_osm_sweep_fails_once_and_writes_nothing(tmp_path):
    scn = tmp_path / "offline.yaml"
    scn.write_text(
        SCENARIO.replace(
            "terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}",
            "terrain: {kind: osm, bbox: [6.999, 44.999, 7.006, 45.007]}",
        )
    )
    with socket.socket() as s:  # a port nobody listens on: the network is "down"
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {
        "MAVSIM_OVERPASS_URL": f"http://127.0.0.1:{port}/api",
        "MAVSIM_NOMINATIM_URL": f"http://127.0.0.1:{port}/nominatim/",
        "MAVSIM_CACHE_DIR": str(tmp_path / "cache"),
        "NO_PROXY": "127.0.0.1,localhost",
    }
    out = tmp_path / "sweep"
    done = mavsim_env(
        env, "sweep", scn, *grid_args(GRID), "-r", 8, "--chunk-size", 1, "--workers", 2,
        "--out", out, "--quiet", cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    line = one_line(done.stderr)
    assert "cannot download the OpenStreetMap network" in line
    assert "--terrain" in line
    assert not out.exists()


def test_legacy_hash_on_a_generated_grid_fails_once_before_the_sweep(tmp_path, capsys):
    out = tmp_path / "sweep"
    code, _, err = cli(
        capsys, "sweep", REPO / "scenarios" / "java-grid10.yaml",
        "--set", "decision.tie_break=legacy_hash", "--grid", "swarm.size=1,3,5", "-r", 4,
        "--chunk-size", 1, "--workers", 2, "--out", out, "--quiet",
    )  # fmt: skip
    assert code == 2, err
    assert "legacy_hash needs a legacy map" in one_line(err)
    assert not out.exists()


#: Variables of this environment that the download tests do not pass on.
_NOT_INHERITED = ("HTTP_PROXY", "HTTPS_PROXY", "http_proxy", "https_proxy", "MAVSIM_OSM_TIMEOUT_S")


def mavsim_env(env: dict[str, str], *args, cwd: Path) -> subprocess.CompletedProcess:
    full = {**os.environ, **env, "PYTHONPATH": str(REPO)}
    for k in _NOT_INHERITED:
        full.pop(k, None)
    return subprocess.run(
        [sys.executable, "-m", "mavsim", *map(str, args)],
        cwd=cwd,
        env=full,
        capture_output=True,
        text=True,
        timeout=120,
    )


# -- deterministic chunking -----------------------------------------------------------------


def test_the_same_command_gives_the_same_shard_files(scenario_file, tmp_path, capsys):
    """Default chunking comes from a cost model, not from the pilot's timing."""
    files = []
    for name in ("a", "b"):
        out = tmp_path / name
        code, _, err = cli(
            capsys, "sweep", scenario_file, *grid_args(GRID), "-r", 40, "--workers", 2,
            "--out", out, "--quiet",
        )  # fmt: skip
        assert code == 0, err
        files.append(shard_files(out))
    assert files[0] == files[1]  # names and bytes
    manifest = json.loads((tmp_path / "a" / "manifest.json").read_text())
    scn = load_scenario(scenario_file)
    cells = batch.expand(scn, batch.parse_grid(GRID))
    assert manifest["chunk_size"] == batch.default_chunk_size(cells, "des", 40, 2)


# -- a cached download that changed -----------------------------------------------------------


def _fake_osm_module():
    """The loopback Overpass server of the download tests (tests/unit)."""
    import importlib.util

    path = REPO / "tests" / "unit" / "test_terrain_download.py"
    spec = importlib.util.spec_from_file_location("_download_fixtures", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_resume_refuses_a_changed_cached_download(tmp_path, monkeypatch, capsys):
    """The sweep is the real command (a fresh interpreter, whose pool workers see its
    environment); the refused resume, which stops before any worker starts, runs in
    process."""
    fake = _fake_osm_module()
    srv = fake.FakeOSM()
    cache = tmp_path / "cache"
    env = {
        "MAVSIM_OVERPASS_URL": f"http://127.0.0.1:{srv.port}/api",
        "MAVSIM_NOMINATIM_URL": f"http://127.0.0.1:{srv.port}/nominatim/",
        "MAVSIM_CACHE_DIR": str(cache),
        "NO_PROXY": "127.0.0.1,localhost",
    }
    bbox = f"[{fake.WEST}, {fake.SOUTH}, {fake.EAST}, {fake.NORTH}]"
    scn = tmp_path / "download.yaml"
    scn.write_text(
        SCENARIO.replace(
            "terrain: {kind: grid, rows: 6, cols: 6, spacing_m: 100}",
            f"terrain: {{kind: osm, bbox: {bbox}}}",
        )
    )
    out = tmp_path / "sweep"
    args = [
        "sweep", scn, "--grid", "swarm.size=1,3", "-r", 8, "--chunk-size", 2,
        "--workers", 2, "--out", out, "--quiet",
    ]  # fmt: skip
    try:
        first = mavsim_env(env, *args, cwd=tmp_path)
        assert first.returncode == 0, first.stderr
        assert srv.hits["overpass"] == 1  # downloaded once, in the parent
    finally:
        srv.close()  # offline from now on: only the cache answers
    drop_some_shards(out)
    before = shard_files(out)
    # The cached answer changes (a re-download of an edited map, or a damaged cache).
    edited = 0
    for path in cache.rglob("*.json"):
        data = json.loads(path.read_text())
        for el in data.get("elements", []) if isinstance(data, dict) else []:
            if el.get("type") == "node" and el.get("id") == 1011:
                el["lat"] += 0.00045
                edited += 1
        path.write_text(json.dumps(data))
    assert edited == 1, "the cached Overpass answer was not found"

    for key, value in env.items():
        monkeypatch.setenv(key, value)
    for key in _NOT_INHERITED:
        monkeypatch.delenv(key, raising=False)
    code, _, err = cli(capsys, *args, "--resume")
    assert code == 2, err
    line = one_line(err)
    assert "changed terrain" in line
    assert shard_files(out) == before
