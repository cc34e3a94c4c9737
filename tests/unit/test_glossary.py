"""docs/metrics.md documents every column of the records and summaries, and nothing else."""

from __future__ import annotations

import re

import pytest

from mavsim.analysis import LOSS_COLUMNS, METRICS, SUMMARY_COLUMNS, summarize
from mavsim.cli.run import render_text
from mavsim.records import DECISION_FIELDS, REPLICATION_FIELDS
from mavsim.scenario import load_scenario
from mavsim.sim import simulate
from tests.conftest import REPO, SCENARIOS

GLOSSARY = REPO / "docs" / "metrics.md"
RUN_EXTRAS = ("engine", "events", "events_per_s", "wall_s", "seed")


def _sections() -> dict[str, str]:
    text = GLOSSARY.read_text(encoding="utf-8")
    parts = re.split(r"^## ", text, flags=re.M)
    return {p.splitlines()[0].strip(): p for p in parts[1:]}


def _names(section: str) -> list[str]:
    """The names of a section's table rows (the backticked words of the first cell)."""
    names = []
    for line in section.splitlines():
        if line.startswith("| `"):
            names += re.findall(r"`([^`]+)`", line.split("|")[1])
    return names


def _section(title_start: str) -> str:
    (body,) = [v for k, v in _sections().items() if k.startswith(title_start)]
    return body


def test_every_record_column_is_defined_once_and_nothing_else() -> None:
    names = _names(_section("Record columns"))
    assert sorted(names) == sorted(REPLICATION_FIELDS)
    assert len(names) == len(set(names))


def test_every_decision_column_is_defined() -> None:
    assert sorted(_names(_section("Decision columns"))) == sorted(DECISION_FIELDS)


@pytest.mark.parametrize("scenario", ["grid10.yaml", "java-grid10.yaml"])
def test_every_summary_key_is_defined(scenario: str) -> None:
    sc = load_scenario(SCENARIOS / scenario, ["swarm.size=3"])
    summary = summarize(simulate(sc, range(3), engine="des").records, sc)
    names = _names(_section("Run summary"))
    assert sorted(names) == sorted([*summary, *RUN_EXTRAS])
    assert set(summary["mavs_lost_by"]) == set(LOSS_COLUMNS)
    row = _section("Run summary")
    for key in LOSS_COLUMNS:
        assert f'"{key}"' in row
    # the text summary of `mavsim run` prints the same summary
    text = render_text({**summary, "engine": "des", "events": 1, "events_per_s": 1.0,
                        "wall_s": 1.0, "seed": 1}, None)  # fmt: skip
    assert "mission success" in text


def test_every_sweep_summary_column_is_covered() -> None:
    names = set(_names(_section("Sweep summary")))
    documented_metrics = set(_names(_section("Run summary")))
    for column in SUMMARY_COLUMNS:
        if column in names:
            continue
        metric = re.sub(r"_(lo|hi|theory)$", "", column)
        assert metric in METRICS, column
        assert metric in documented_metrics, column
    assert {"M", "M_lo", "M_hi", "M_theory", "theory_in_ci"} <= names


def test_metric_units_in_names_match_the_glossary() -> None:
    """``_j`` columns are joules, ``_wm`` W·m, ``_m`` metres, ``_s`` seconds."""
    units = {"_j": "J", "_wm": "W·m", "_m": "m", "_s": "s"}
    for line in _section("Record columns").splitlines():
        if not line.startswith("| `"):
            continue
        cells = [c.strip() for c in line.split("|")[1:-1]]
        name = cells[0].strip("`")
        for tag, unit in units.items():
            if re.search(rf"{tag}(_|$)", name) and name != "segments":
                assert cells[2] == unit, name
