"""The public Python API (mavsim.run, mavsim.sweep, ...) gives what the command line gives."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from functools import partial
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import REPO, SCENARIOS

import mavsim
from mavsim.records import REPLICATION_SCHEMA

API_DOC = REPO / "docs" / "api.md"

#: Summary keys that time the run: they differ between two runs of the same seed.
TIMING = ("wall_s", "events_per_s")

PUBLIC = {
    "__version__",
    "load_scenario",
    "run",
    "sweep",
    "report",
    "theory",
    "plot",
    "scenario_path",
    "bundled_scenarios",
    "power_model",
    "RunOutput",
    "SweepOutput",
    "InputError",
    "MavsimError",
}


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run the real ``mavsim`` command line in a fresh interpreter."""
    return subprocess.run(
        [sys.executable, "-m", "mavsim", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
    )


def _cli_here(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, *args: str, cwd: Path
) -> subprocess.CompletedProcess[str]:
    """The same command line in this process (:func:`mavsim.cli.main`, what ``python -m
    mavsim`` calls), run from `cwd`: no second interpreter to start and import."""
    from mavsim.cli import main

    monkeypatch.chdir(cwd)
    capsys.readouterr()
    code = main(list(args))
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["mavsim", *args], code, out, err)


def _untimed(summary: dict[str, Any]) -> dict[str, Any]:
    # through JSON, as the CLI prints it, so both sides have the same plain types
    plain = json.loads(json.dumps(summary, allow_nan=True, default=str))
    return {k: v for k, v in plain.items() if k not in TIMING}


# ------------------------------------------------------------------ the package facade


def test_all_lists_the_public_names() -> None:
    assert set(mavsim.__all__) == PUBLIC
    for name in mavsim.__all__:
        assert getattr(mavsim, name) is not None, name


def test_theory_and_plot_are_the_modules() -> None:
    import mavsim.plot as plot_module
    import mavsim.theory as theory_module

    assert mavsim.theory is theory_module
    assert mavsim.plot is plot_module


def test_unknown_attribute_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'simulate_everything'"):
        _ = mavsim.simulate_everything  # type: ignore[attr-defined]


def test_importing_mavsim_loads_no_heavy_module() -> None:
    """``import mavsim`` and ``mavsim.__all__`` stay cheap: the names load on first use."""
    code = (
        "import sys, mavsim; mavsim.__all__; "
        "print(sorted(m for m in ('numpy', 'scipy', 'osmnx', 'matplotlib', 'simpy', "
        "'pandas', 'mavsim.api') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"


# ------------------------------------------------------------------ bundled scenarios


def test_bundled_scenarios_are_the_repository_scenarios() -> None:
    found = mavsim.bundled_scenarios()
    assert sorted(found) == sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
    for name, path in found.items():
        assert path.read_bytes() == (SCENARIOS / f"{name}.yaml").read_bytes()
    assert mavsim.scenario_path("grid10.yaml") == mavsim.scenario_path("grid10")


def test_unknown_bundled_scenario_names_those_that_exist() -> None:
    with pytest.raises(mavsim.InputError, match=r"'grid11' is not bundled.*grid10"):
        mavsim.scenario_path("grid11")


def test_scenarios_resolve_from_the_package_data_of_an_installed_copy(tmp_path: Path) -> None:
    """The layout of a wheel: mavsim/ with its scenarios as files, no repository beside it."""
    site = tmp_path / "site"
    shutil.copytree(
        REPO / "mavsim",
        site / "mavsim",
        symlinks=False,  # what a wheel holds: the files, not the link
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    assert not (site / "mavsim" / "scenarios").is_symlink()
    code = (
        "import mavsim; p = mavsim.scenario_path('grid10'); "
        "print(mavsim.__file__); print(p); print(mavsim.load_scenario(p).name)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
    )
    package_file, path, name = proc.stdout.split()
    assert Path(package_file).parent == site / "mavsim"
    assert Path(path) == site / "mavsim" / "scenarios" / "grid10.yaml"
    assert name == "grid10"


def test_the_wheel_ships_the_scenarios() -> None:
    """pyproject's package data names the scenario files beside the viewer's."""
    import tomllib

    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["mavsim"]
    assert "scenarios/*.yaml" in patterns
    assert (REPO / "mavsim" / "scenarios").resolve() == SCENARIOS.resolve()


# ------------------------------------------------------------------ load_scenario


def test_overrides_as_mapping_or_strings_agree() -> None:
    grid10 = mavsim.scenario_path("grid10")
    a = mavsim.load_scenario(grid10, {"swarm.size": 7, "radio.model": "disk"})
    b = mavsim.load_scenario(grid10, ["swarm.size=7", "radio.model=disk"])
    assert a == b
    assert a.swarm.size == 7


def test_bad_override_names_the_dotted_key() -> None:
    with pytest.raises(mavsim.InputError, match=r"swarm\.size"):
        mavsim.load_scenario(mavsim.scenario_path("grid10"), {"swarm.size": 0})


def test_overrides_must_not_be_one_string() -> None:
    with pytest.raises(mavsim.InputError, match="overrides: expected a list"):
        mavsim.load_scenario(mavsim.scenario_path("grid10"), "swarm.size=3")  # type: ignore[arg-type]


def test_run_rejects_bad_replications_by_key() -> None:
    with pytest.raises(mavsim.InputError, match=r"run\.replications"):
        mavsim.run(mavsim.scenario_path("grid10"), replications=0)


def test_run_rejects_something_that_is_not_a_scenario() -> None:
    with pytest.raises(mavsim.InputError, match="scenario: expected a Scenario or the path"):
        mavsim.run(42)  # type: ignore[arg-type]


def test_terrain_applies_to_a_file_only() -> None:
    scenario = mavsim.load_scenario(mavsim.scenario_path("grid10"))
    with pytest.raises(mavsim.InputError, match="terrain: applies to a scenario file"):
        mavsim.run(scenario, terrain="map.osm")


# ------------------------------------------------------------------ run == mavsim run


@pytest.mark.parametrize(
    ("scenario", "engine", "replications", "where"),
    [
        ("grid10", "fast", 60, "in-process"),
        ("grid10", "des", 12, "subprocess"),  # the real command once
        ("java-grid10", "des", 4, "in-process"),
    ],
)
def test_run_gives_the_records_and_summary_of_the_cli(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    scenario: str,
    engine: str,
    replications: int,
    where: str,
) -> None:
    path = mavsim.scenario_path(scenario)
    cli = _cli if where == "subprocess" else partial(_cli_here, capsys, monkeypatch)
    proc = cli(
        "run",
        str(path),
        "--seed",
        "11",
        "--replications",
        str(replications),
        "--engine",
        engine,
        "--set",
        "swarm.size=5",
        "--json",
        "--quiet",
        "--out",
        "cli",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    out = mavsim.run(
        path, replications=replications, seed=11, engine=engine, overrides={"swarm.size": 5}
    )
    assert out.engine == engine
    assert len(out.records) == replications
    cli_records = pd.read_parquet(tmp_path / "cli" / "replications.parquet")
    pd.testing.assert_frame_equal(out.records, cli_records)
    assert _untimed(out.summary) == _untimed(json.loads(proc.stdout))
    # and the folder written from Python holds the same records
    folder = out.write(tmp_path / "api")
    pd.testing.assert_frame_equal(pd.read_parquet(folder / "replications.parquet"), cli_records)


def test_records_columns_are_the_parquet_schema(tmp_path: Path) -> None:
    out = mavsim.run(mavsim.scenario_path("grid10"), replications=5, seed=3)
    assert list(out.records.columns) == REPLICATION_SCHEMA.names
    folder = out.write(tmp_path / "run")
    assert pq.read_schema(folder / "replications.parquet").names == REPLICATION_SCHEMA.names
    expected = REPLICATION_SCHEMA.empty_table().to_pandas().dtypes
    pd.testing.assert_series_equal(out.records.dtypes, expected)
    assert out.records["replication"].tolist() == list(range(5))


def test_run_of_a_loaded_scenario_with_seed_equals_run_of_the_file() -> None:
    path = mavsim.scenario_path("grid10")
    scenario = mavsim.load_scenario(path)
    a = mavsim.run(scenario, replications=20, seed=5)
    b = mavsim.run(path, replications=20, seed=5)
    assert a.scenario == b.scenario
    assert a.scenario.run.seed == 5
    pd.testing.assert_frame_equal(a.records, b.records)


def test_trace_records_every_decision() -> None:
    out = mavsim.run(mavsim.scenario_path("grid10"), replications=3, seed=2, trace=True)
    assert out.engine == "des"
    assert len(out.decisions) == int(out.records["group_decisions"].sum()) > 0


# ------------------------------------------------------------------ sweep == mavsim sweep


def test_sweep_gives_the_summary_of_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """In process: the real ``mavsim sweep`` runs as a subprocess in test_sweep_resume.py
    and test_sweep_cluster.py."""
    path = mavsim.scenario_path("grid10")
    proc = _cli_here(
        capsys,
        monkeypatch,
        "sweep",
        str(path),
        "--grid",
        "swarm.size=1,3",
        "--grid",
        "errors.recognition=0.1,0.3",
        "--replications",
        "30",
        "--set",
        "run.seed=4",
        "--workers",
        "1",
        "--format",
        "json",
        "--quiet",
        "--out",
        "cli",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    result = mavsim.sweep(
        path,
        {"swarm.size": [1, 3], "errors.recognition": [0.1, 0.3]},
        replications=30,
        seed=4,
        workers=1,
        out_dir=tmp_path / "api",
    )
    assert result.folder == tmp_path / "api"
    assert len(result.summary) == 4
    cli_summary = pd.read_parquet(tmp_path / "cli" / "summary.parquet")
    pd.testing.assert_frame_equal(result.summary, cli_summary)
    # the printed table is the same rows
    from mavsim.cli.report import render_summary

    printed = render_summary(result.summary, ["swarm.size", "errors.recognition"], "json")
    assert json.loads(printed) == json.loads(proc.stdout)
    pd.testing.assert_frame_equal(mavsim.report(tmp_path / "cli"), cli_summary)
    assert len(result.records) == 4 * 30
    assert result.records.groupby("cell").size().tolist() == [30] * 4


def test_sweep_takes_grid_strings_and_the_scenario_section(tmp_path: Path) -> None:
    path = mavsim.scenario_path("grid10")
    a = mavsim.sweep(
        path, ["swarm.size=1-5:2"], replications=10, workers=1, out_dir=tmp_path / "a"
    )
    assert a.summary["swarm_size"].tolist() == [1, 3, 5]
    scenario = mavsim.load_scenario(path, ["sweep.swarm.size=[1,3,5]"])
    b = mavsim.sweep(scenario, replications=10, workers=1, out_dir=tmp_path / "b")
    pd.testing.assert_frame_equal(a.summary, b.summary)


def test_sweep_into_a_folder_holding_a_sweep_is_refused(tmp_path: Path) -> None:
    path = mavsim.scenario_path("grid10")
    mavsim.sweep(path, {"swarm.size": [1]}, replications=5, workers=1, out_dir=tmp_path / "s")
    with pytest.raises(mavsim.InputError):
        mavsim.sweep(path, {"swarm.size": [3]}, replications=5, workers=1, out_dir=tmp_path / "s")


def test_report_of_a_run_folder_is_its_one_row(tmp_path: Path) -> None:
    out = mavsim.run(mavsim.scenario_path("grid10"), replications=40, seed=9)
    table = mavsim.report(out.write(tmp_path / "run"))
    assert len(table) == 1
    assert table["replications"].iloc[0] == 40
    assert table["mission_success"].iloc[0] == pytest.approx(
        out.summary["mission_success"]["rate"]
    )


# ------------------------------------------------------------------ docs/api.md


def _doc_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", API_DOC.read_text(), flags=re.DOTALL)


def test_api_doc_names_every_public_name() -> None:
    text = API_DOC.read_text()
    for name in mavsim.__all__:
        if name != "__version__":
            assert f"mavsim.{name}" in text, name


def test_api_doc_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every ```python block of docs/api.md, in order, in one namespace, in a temp folder."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    blocks = _doc_blocks()
    assert len(blocks) >= 8
    namespace: dict[str, Any] = {}
    for i, block in enumerate(blocks):
        try:
            exec(compile(block, f"docs/api.md block {i + 1}", "exec"), namespace)
        except Exception as exc:  # pragma: no cover - the message says which block
            pytest.fail(f"docs/api.md block {i + 1} raised {exc!r}:\n{block}")
    assert (tmp_path / "error-vs-m.png").stat().st_size > 0
    assert (tmp_path / "runs" / "grid10-m5" / "replications.parquet").is_file()
