"""The model seam: callers ask the model registry, never compare the scenario's ``model``.

A model registered under a new name with the engines of an existing one must behave as
that one everywhere (theory, planner, replay, summary, manifests, prepared landmark
graphs): a caller that still compares ``model == "paper"`` would treat it as a stranger.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
from dataclasses import asdict
from pathlib import Path

import pytest
from conftest import SCENARIOS

from mavsim import flight, names, plan, replay
from mavsim.analysis import energy_theory_conditions, summarize, theory_conditions
from mavsim.records import tie_break_origin
from mavsim.scenario import Scenario, load_scenario
from mavsim.sim import simulate
from mavsim.sim.prepare import prepare
from mavsim.viewer.find import find_replication

PACKAGE = Path(__file__).resolve().parents[2] / "mavsim"
#: The registry maps names to models; the scenario schema resolves a model's preset of
#: defaults from the raw keys, before any Scenario (and so any registry lookup) exists.
OWNERS = ("models/registry.py", "scenario.py", "scenario/")


def _is_model(node: ast.expr) -> bool:
    """``x.model`` or ``model`` (the radio's and energy's models are other registries')."""
    if isinstance(node, ast.Attribute) and node.attr == "model":
        owner = node.value
        return not (isinstance(owner, ast.Attribute) and owner.attr in ("radio", "energy"))
    return isinstance(node, ast.Name) and node.id == "model"


def _names_a_model(node: ast.expr) -> bool:
    if isinstance(node, ast.Constant):
        return node.value in names.MODELS
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return any(_names_a_model(e) for e in node.elts)
    return False


def model_comparisons(source: str) -> list[int]:
    """Lines of `source` that compare a ``model`` with a registered model's name."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(_is_model(s) for s in sides) and any(_names_a_model(s) for s in sides):
                lines.append(node.lineno)
    return lines


def test_the_scan_sees_a_comparison() -> None:
    assert model_comparisons('if scenario.model == "mavsim-java":\n    pass\n') == [1]
    assert model_comparisons('ok = s.model not in ("paper",)\n') == [1]
    assert model_comparisons('ok = s.radio.model != "paper"\n') == []
    assert model_comparisons('ok = root.name == "mavsim-java"\n') == []


def test_no_model_comparisons_outside_the_registry() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel.startswith(OWNERS):
            continue
        found += [f"mavsim/{rel}:{line}" for line in model_comparisons(path.read_text())]
    assert found == []


# ------------------------------------------------------------ a model under a new name
def _twin(monkeypatch: pytest.MonkeyPatch, of: str, name: str) -> None:
    registry = importlib.import_module("mavsim.models.registry")
    twin = dataclasses.replace(registry.get_model(of), name=name)
    monkeypatch.setitem(registry._MODELS, name, twin)


def _as(scenario: Scenario, model: str) -> Scenario:
    return dataclasses.replace(scenario, model=model)


@pytest.fixture
def paper_twin(monkeypatch: pytest.MonkeyPatch) -> tuple[Scenario, Scenario]:
    _twin(monkeypatch, "paper", "paper-twin")
    scn = load_scenario(SCENARIOS / "grid10.yaml", ["run.replications=6"])
    return scn, _as(scn, "paper-twin")


@pytest.fixture
def java_twin(monkeypatch: pytest.MonkeyPatch) -> tuple[Scenario, Scenario]:
    _twin(monkeypatch, "mavsim-java", "java-twin")
    scn = load_scenario(SCENARIOS / "java-grid10.yaml", ["run.replications=4"])
    return scn, _as(scn, "java-twin")


def test_a_paper_twin_has_the_paper_theory_and_planner(
    paper_twin: tuple[Scenario, Scenario],
) -> None:
    scn, twin = paper_twin
    assert theory_conditions(scn) == []
    assert theory_conditions(twin) == []
    assert energy_theory_conditions(twin) == energy_theory_conditions(scn)
    assert plan.inputs_from_scenario(twin, plans=2) == plan.inputs_from_scenario(scn, plans=2)


def test_a_paper_twin_replays_and_summarises_as_paper(
    paper_twin: tuple[Scenario, Scenario],
) -> None:
    scn, twin = paper_twin
    flown = replay.reconstruct(twin, 2)
    assert flown.record is not None
    assert asdict(flown.record) == asdict(replay.reconstruct(scn, 2).record)
    assert find_replication(twin, "success") == find_replication(scn, "success")
    ours = summarize(simulate(twin, engine="des").records, twin)
    theirs = summarize(simulate(scn, engine="des").records, scn)
    assert ours["rounds"] is None
    assert ours["mission_success"] == theirs["mission_success"]


def test_a_java_twin_counts_rounds_and_has_the_preset(
    java_twin: tuple[Scenario, Scenario],
) -> None:
    scn, twin = java_twin
    assert theory_conditions(twin) == ["model is java-twin, not paper"]
    assert tie_break_origin(scn) == "mavsim-java preset"
    assert tie_break_origin(twin) == "java-twin preset"
    summary = summarize(simulate(twin, engine="des").records, twin)
    assert summary["rounds"] == summarize(simulate(scn, engine="des").records, scn)["rounds"]
    assert summary["rounds"] > 0
    with pytest.raises(Exception, match="paper model"):
        plan.inputs_from_scenario(twin)


def test_a_java_twin_draws_bare_landmark_graphs(java_twin: tuple[Scenario, Scenario]) -> None:
    """Tours on the street graph need no landmark adjacency (the model's own setting)."""
    scn, twin = java_twin
    ours, theirs = prepare(twin).plan(0).lgraph, prepare(scn).plan(0).lgraph
    assert ours.landmarks == theirs.landmarks
    assert ours.graph.number_of_edges() == theirs.graph.number_of_edges() == 0
    paper = prepare(_as(scn, "paper")).plan(0).lgraph
    assert paper.graph.number_of_edges() > 0  # the adjacency the paper model's advice needs


@pytest.mark.parametrize("name", names.MODELS)
def test_every_model_answers_the_callers_questions(name: str) -> None:
    entry = importlib.import_module("mavsim.models.registry").get_model(name)
    assert entry.replay in flight._RECONSTRUCT
    assert entry.needs_adjacency("path")
    assert entry.closed_forms == (entry.theory is not None)
