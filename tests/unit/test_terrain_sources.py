"""Terrain sources, model presets and the grid syntax: registries of the scenario package.

The schema's ``terrain.kind`` names are the source registry's keys; each source is one
module that owns its loader, its checks, whether it is local and the paths it claims. A
model's changed defaults are a table entry, not a comparison of model names.
"""

from __future__ import annotations

import dataclasses
import importlib
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO

from mavsim import batch, names
from mavsim.errors import InputError, TerrainError
from mavsim.scenario import (
    PRESETS,
    TerrainSpec,
    infer_terrain_spec,
    is_local_terrain,
    scenario_from_dict,
    schema,
)
from mavsim.scenario import grid as grid_syntax
from mavsim.terrain import Terrain, load_terrain
from mavsim.terrain import sources as registry
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.sources import SOURCES, TERRAIN_KINDS, claim_path, get_source


# ------------------------------------------------------------------ terrain sources
def test_schema_allows_exactly_the_terrain_sources() -> None:
    assert schema()["terrain.kind"].meta["choices"] == TERRAIN_KINDS == tuple(SOURCES)
    assert TERRAIN_KINDS == ("grid", "osm", "graphml", "legacy")


@pytest.mark.parametrize("kind", TERRAIN_KINDS)
def test_each_source_is_one_module_of_the_terrain_package(kind: str) -> None:
    module = importlib.import_module(f"mavsim.terrain.{kind}")
    assert module.SOURCE is SOURCES[kind]
    assert SOURCES[kind].name == kind
    assert get_source(kind) is SOURCES[kind]


def test_an_unknown_kind_names_the_allowed_ones() -> None:
    with pytest.raises(InputError, match=r"terrain.kind: unknown kind 'mars'; allowed: grid, osm"):
        get_source("mars")
    with pytest.raises(TerrainError, match="unknown kind 'mars'"):
        load_terrain(dataclasses.replace(TerrainSpec(), kind="mars"))


def test_load_terrain_dispatches_through_the_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """A source's loader is what ``load_terrain`` runs: no chain of kinds beside it."""
    small = grid_terrain(1, 3, 7.0)
    calls: list[TerrainSpec] = []

    def load(spec: TerrainSpec) -> Terrain:
        calls.append(spec)
        return small

    replaced = dataclasses.replace(SOURCES["graphml"], load=load)
    monkeypatch.setitem(registry.SOURCES, "graphml", replaced)
    spec = TerrainSpec(kind="graphml", file="anything.graphml")
    assert load_terrain(spec) is small
    assert calls == [spec]


def test_locality_comes_from_the_source() -> None:
    assert is_local_terrain(TerrainSpec(kind="grid"))
    assert is_local_terrain(TerrainSpec(kind="graphml", file="x.graphml"))
    assert is_local_terrain(TerrainSpec(kind="osm", file="x.osm"))
    assert not is_local_terrain(TerrainSpec(kind="osm", place="Ottawa"))


def test_sources_claim_their_paths(tmp_path: Path) -> None:
    for name, kind in [("a.osm", "osm"), ("a.OSM.BZ2", "osm"), ("a.xml", "osm"),
                       ("a.graphml", "graphml")]:  # fmt: skip
        (tmp_path / name).touch()
        assert claim_path(tmp_path / name, "file").name == kind
        assert infer_terrain_spec(tmp_path / name) == {
            "kind": kind,
            "file": str((tmp_path / name).resolve()),
        }
    folder = tmp_path / "map"
    folder.mkdir()
    (folder / "vertices.txt").touch()
    with pytest.raises(InputError, match=r"legacy files vertices\.txt and edges\.txt; missing"):
        claim_path(folder, "dir")
    (folder / "edges.txt").touch()
    assert claim_path(folder, "dir").name == "legacy"
    (tmp_path / "a.csv").touch()
    with pytest.raises(InputError) as info:
        claim_path(tmp_path / "a.csv", "file")
    for source in SOURCES.values():
        if source.path_kind is not None:
            assert source.path_text in str(info.value)


def test_each_map_source_checks_its_own_keys() -> None:
    """Key checks come from the source modules (osm: one of four; files: terrain.file)."""
    from mavsim.errors import ScenarioError

    def messages(terrain: dict[str, object]) -> list[str]:
        with pytest.raises(ScenarioError) as info:
            scenario_from_dict({"terrain": terrain})
        return [f"{p.key}: {p.message}" for p in info.value.problems]

    assert messages({"kind": "osm"}) == [
        "terrain: an osm terrain needs exactly one of place, bbox, point or file; none is set"
    ]
    assert messages({"kind": "graphml"}) == [
        "terrain.file: a graphml terrain needs terrain.file (a .graphml file)"
    ]
    assert messages({"kind": "legacy", "place": "x"}) == [
        "terrain.file: a legacy terrain needs terrain.file (a folder with vertices.txt and "
        "edges.txt)",
        "terrain.place: not used by a legacy terrain; allowed: terrain.file",
    ]
    assert messages({"kind": "grid", "place": "x"}) == [
        "terrain.place: not used by a grid terrain (set terrain.kind to osm, graphml or "
        "legacy to load a map)"
    ]


# ------------------------------------------------------------------ model presets
def test_presets_are_keyed_by_registered_models() -> None:
    assert set(PRESETS) <= set(names.MODELS)
    java = scenario_from_dict({"model": "mavsim-java"})
    assert java.decision.rule == "plurality"
    assert java.landmarks.select == "random"  # a grid: the original drew 25% of the nodes


def test_a_model_preset_is_a_table_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Giving a model a preset changes its defaults; explicit keys still win."""
    from mavsim.scenario import presets

    monkeypatch.setitem(presets.PRESETS, "paper", lambda explicit, defaults: {"swarm.size": 9})
    assert scenario_from_dict({}).swarm.size == 9
    assert scenario_from_dict({"swarm": {"size": 4}}).swarm.size == 4


# ------------------------------------------------------------------ the grid syntax
def test_the_sweeps_read_the_scenario_grid_syntax() -> None:
    """One implementation: the sweep machinery imports the scenario package's."""
    assert batch.parse_grid_item is grid_syntax.parse_grid_item
    assert batch.tied_keys is grid_syntax.tied_keys


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("swarm.size", r"^'swarm.size': expected KEY=V1,V2"),
        ("swarm.size=,,", r"^swarm.size: empty list of values$"),
        ("swarm.size=5-1:0", r"^swarm.size: cannot read '5-1:0'"),
        ("swarm.size=1,3,1", r"^swarm.size: value 1 is listed twice"),
        ("swarm.size=1-100000", r"^swarm.size '1-100000' gives 100,000 values"),
    ],
)
def test_grid_item_messages_start_with_the_key(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        grid_syntax.parse_grid_item(text)


def test_the_sweep_option_adds_its_name(capsys: pytest.CaptureFixture[str]) -> None:
    from mavsim.cli import main

    assert main(["sweep", str(REPO / "scenarios" / "grid10.yaml"), "--grid", "swarm.size"]) == 2
    err = capsys.readouterr().err
    assert "error: --grid 'swarm.size': expected KEY=V1,V2" in err


# ------------------------------------------------------------------ the layer contracts
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")


@pytest.mark.skipif(
    not LINT_IMPORTS.exists(), reason="import-linter (the dev extra) not installed"
)
def test_the_import_contracts_hold() -> None:
    """``make lint`` runs the same: every contract of pyproject.toml is kept."""
    done = subprocess.run(
        [str(LINT_IMPORTS)], cwd=REPO, capture_output=True, text=True, check=False, timeout=120
    )
    assert done.returncode == 0, done.stdout[-3000:]
    assert "0 broken" in done.stdout


# ------------------------------------------------------------------ option hints
def test_a_remedy_key_is_named_by_its_option_and_survives_pickling() -> None:
    """A failed download names terrain.file; ``mavsim run`` adds ``--terrain`` to it."""
    import pickle

    from mavsim.cli._common import error_text

    exc = TerrainError(
        "cannot download the map; pass a file as terrain.file", hint_keys=("terrain.file",)
    )
    back = pickle.loads(pickle.dumps(exc))  # a sweep's worker sends its errors pickled
    assert back.hint_keys == ("terrain.file",)
    assert error_text(back, {"--terrain", "--set"}).endswith("; on the command line: --terrain")
    assert error_text(back, {"--set"}) == str(exc)  # a command without the option adds none
