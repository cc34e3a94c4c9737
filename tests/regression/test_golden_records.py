"""Golden records: the same seeds give the same replication records, bit for bit.

Each case below is a small scenario run on one engine; its records (every column of
:class:`mavsim.records.ReplicationRecord`, floats at full precision) were written to
``golden/records.json`` (one row of values per replication, in the order of its
``columns``) by the code of the time and must never change by accident. They
guard refactors of the engines, the plan drawing and the random streams: a change that
alters a record fails here, naming the case, the replication and the column.

A deliberate change of records (a new stream, a fixed bug) regenerates the file with
``python tests/regression/test_golden_records.py`` and says why in its commit.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import astuple
from pathlib import Path
from typing import Any

import pytest

from mavsim.records import REPLICATION_FIELDS
from mavsim.scenario import Scenario, scenario_from_dict
from mavsim.sim import simulate

GOLDEN = Path(__file__).resolve().parent / "golden" / "records.json"

_GRID = {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0}
_PAPER: dict[str, Any] = {
    "model": "paper",
    "terrain": _GRID,
    "mission": {"kind": "path", "segments": 5},
    "swarm": {"size": 5, "speed_mps": 5.0},
    "errors": {"recognition": 0.2, "advice": 0.2},
    "run": {"seed": 20210714},
}
_JAVA: dict[str, Any] = {
    "model": "mavsim-java",
    "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
    "swarm": {"size": 5},
    "errors": {"recognition": 0.2, "advice": 0.2},
    "run": {"seed": 20210714},
}

#: case -> (base scenario, section overrides, engine, replications)
CASES: dict[str, tuple[dict[str, Any], dict[str, dict[str, Any]], str, int]] = {
    "paper-grid10-des": (_PAPER, {}, "des", 6),
    "paper-grid10-fast": (_PAPER, {}, "fast", 40),
    "paper-shared-mission-des": (_PAPER, {"mission": {"per_replication": False}}, "des", 4),
    "paper-shared-mission-fast": (_PAPER, {"mission": {"per_replication": False}}, "fast", 30),
    "paper-random-fixed-des": (
        _PAPER,
        {"landmarks": {"select": "random", "fraction": 0.6, "per_replication": False}},
        "des",
        4,
    ),
    "paper-random-fixed-fast": (
        _PAPER,
        {"landmarks": {"select": "random", "fraction": 0.6, "per_replication": False}},
        "fast",
        30,
    ),
    "paper-random-perrep-des": (
        _PAPER,
        {"landmarks": {"select": "random", "fraction": 0.6, "per_replication": True}},
        "des",
        4,
    ),
    "paper-random-perrep-fast": (
        _PAPER,
        {"landmarks": {"select": "random", "fraction": 0.6, "per_replication": True}},
        "fast",
        20,
    ),
    "paper-explicit-fast": (
        _PAPER,
        {
            "mission": {
                "kind": "explicit",
                "segments": None,
                "landmarks": ["r0c0", "r0c1", "r1c1", "r1c2"],
            }
        },
        "fast",
        20,
    ),
    "paper-disk-des": (
        _PAPER,
        {"radio": {"model": "disk", "range_m": 80.0, "loss": 0.3, "latency_s": 0.2}},
        "des",
        4,
    ),
    "paper-backtrack-des": (_PAPER, {"decision": {"on_error": "backtrack"}}, "des", 4),
    "paper-reroute-des": (
        _PAPER,
        {"decision": {"on_error": "reroute", "tie_break": "random"}},
        "des",
        4,
    ),
    "paper-tour-des": (
        _PAPER,
        {"mission": {"kind": "tour", "segments": 4}, "decision": {"on_error": "reroute"}},
        "des",
        3,
    ),
    "paper-random-planseed-des": (
        _PAPER,
        {
            "landmarks": {"select": "random", "fraction": 0.6, "per_replication": False},
            "run": {"seed": 20210714, "plan_seed": 99},
        },
        "des",
        4,
    ),
    "paper-random-planseed-fast": (
        _PAPER,
        {
            "landmarks": {"select": "random", "fraction": 0.6, "per_replication": False},
            "run": {"seed": 20210714, "plan_seed": 99},
        },
        "fast",
        20,
    ),
    # a landmark set per replication, each with its own tour (mission.per_replication
    # false cannot share one plan over different sets); written after Prepared.plan
    "java-perrep-marks-shared-mission-des": (
        _JAVA,
        {"mission": {"per_replication": False}},
        "des",
        3,
    ),
    "java-perrep-marks-shared-mission-fast": (
        _JAVA,
        {"mission": {"per_replication": False}},
        "fast",
        20,
    ),
    "java-grid-des": (_JAVA, {}, "des", 3),
    "java-grid-fast": (_JAVA, {}, "fast", 20),
    "java-fixed-des": (
        _JAVA,
        {"landmarks": {"per_replication": False}, "mission": {"per_replication": False}},
        "des",
        3,
    ),
    "java-fixed-fast": (
        _JAVA,
        {"landmarks": {"per_replication": False}, "mission": {"per_replication": False}},
        "fast",
        20,
    ),
    "java-fixed-marks-des": (
        _JAVA,
        {"landmarks": {"per_replication": False}, "mission": {"segments": 5}},
        "des",
        3,
    ),
    "java-fixed-marks-fast": (
        _JAVA,
        {"landmarks": {"per_replication": False}, "mission": {"segments": 5}},
        "fast",
        20,
    ),
}


def case_scenario(name: str) -> Scenario:
    """The scenario of case `name`: its base with the overrides merged per section."""
    base, changes, _, _ = CASES[name]
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for section, values in changes.items():
        data[section] = {**data.get(section, {}), **values}
    return scenario_from_dict(data, f"<golden {name}>")


def case_records(name: str) -> list[dict[str, Any]]:
    """The records of case `name` as plain dicts (column -> value), in replication order."""
    _, _, engine, n = CASES[name]
    result = simulate(case_scenario(name), range(n), engine=engine)
    assert result.engine == engine  # the case must really run on the engine it names
    return [dict(zip(REPLICATION_FIELDS, astuple(r), strict=True)) for r in result.records]


def _same(a: Any, b: Any) -> bool:
    """Exact equality, with NaN equal to NaN and an int equal to the same integral float."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def golden() -> dict[str, list[dict[str, Any]]]:
    """Case -> its golden records as dicts (column -> value)."""
    data = json.loads(GOLDEN.read_text(encoding="utf-8"))
    columns = data["columns"]
    assert columns == list(REPLICATION_FIELDS), "the record columns changed: regenerate"
    return {
        name: [dict(zip(columns, row, strict=True)) for row in rows]
        for name, rows in data["cases"].items()
    }


def test_golden_file_covers_every_case(golden: dict[str, list[dict[str, Any]]]) -> None:
    assert sorted(golden) == sorted(CASES)
    for name, rows in golden.items():
        assert [row["replication"] for row in rows] == list(range(CASES[name][3])), name


@pytest.mark.parametrize("name", sorted(CASES))
def test_records_equal_the_golden_ones(name: str, golden: dict[str, list[dict[str, Any]]]) -> None:
    expected = golden[name]
    got = case_records(name)
    assert len(got) == len(expected)
    diffs = [
        f"replication {row['replication']} {col}: golden {want!r}, now {row[col]!r}"
        for row, want_row in zip(got, expected, strict=True)
        for col, want in want_row.items()
        if not _same(row[col], want)
    ]
    assert not diffs, f"{name}: " + "; ".join(diffs[:10])


def _write_golden() -> None:
    """Regenerate ``golden/records.json`` from the current code (deliberate changes only)."""
    lines = [
        "{",
        f' "columns": {json.dumps(list(REPLICATION_FIELDS))},',
        ' "cases": {',
    ]
    names = sorted(CASES)
    for i, name in enumerate(names):
        rows = [json.dumps(list(r.values()), allow_nan=True) for r in case_records(name)]
        lines.append(f"  {json.dumps(name)}: [")
        lines.append(",\n".join(f"   {row}" for row in rows))
        lines.append("  ]" + ("," if i < len(names) - 1 else ""))
    lines += [" }", "}"]
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text("\n".join(lines) + "\n", encoding="utf-8")
    sys.stdout.write(f"wrote {GOLDEN} ({len(names)} cases)\n")


if __name__ == "__main__":
    _write_golden()
