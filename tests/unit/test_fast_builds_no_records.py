"""The fast engine's results travel as columns: no ReplicationRecord object is built.

Building one object per replication cost about a fifth of the fast engine's time, and every
consumer (tables, summaries, sweep shards, run folders) turned the objects back into
columns. The test counts the constructions of :class:`ReplicationRecord` along the whole
path: simulate, table, summary, ``mavsim.run`` and its run folder, ``mavsim run`` and a
small real sweep.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

from mavsim.records import ReplicationRecord

SCENARIO: dict[str, Any] = {  # the paper validation configuration, small
    "name": "no-record-objects",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0},
    "mission": {"kind": "path", "segments": 10},
    "swarm": {"size": 11, "speed_mps": 5.0},
    "errors": {"recognition": 0.2, "advice": 0.2},
    "run": {"seed": 20210714, "replications": 200},
}


class Constructions:
    """ReplicationRecord constructions counted under the stage that ran them."""

    def __init__(self) -> None:
        self.stage = "setup"
        self.counts: Counter[str] = Counter()

    def at(self, stage: str) -> None:
        self.stage = stage
        self.counts[stage] += 0  # every stage shows in the counts, built or not


@pytest.fixture
def built(monkeypatch: pytest.MonkeyPatch) -> Constructions:
    """Counts every ReplicationRecord built while the test runs."""
    seen = Constructions()
    init = ReplicationRecord.__init__

    def counting_init(self: ReplicationRecord, *args: Any, **kwargs: Any) -> None:
        seen.counts[seen.stage] += 1
        init(self, *args, **kwargs)

    monkeypatch.setattr(ReplicationRecord, "__init__", counting_init)
    return seen


def test_fast_path_builds_no_replication_record(built: Constructions, tmp_path: Path) -> None:
    import yaml

    import mavsim.api
    from mavsim.analysis import summarize
    from mavsim.cli import main
    from mavsim.records import records_table
    from mavsim.scenario import scenario_from_dict
    from mavsim.sim import simulate

    sc = scenario_from_dict(SCENARIO)
    built.at("control: des")  # the counter sees constructions: the DES builds one each
    simulate(sc, range(3), engine="des")
    assert built.counts.pop("control: des") == 3

    built.at("simulate")
    result = simulate(sc, engine="fast")
    assert len(result.records) == 200
    built.at("records_table")
    assert records_table(result.records).num_rows == 200
    built.at("summarize")
    assert summarize(result.records, sc)["replications"] == 200

    built.at("mavsim.run")
    out = mavsim.api.run(sc, engine="fast")
    built.at("RunOutput.records")
    assert len(out.records) == 200
    built.at("RunOutput.write")
    folder = out.write(tmp_path / "api-run")
    assert json.loads((folder / "manifest.json").read_text())["replications"] == 200

    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    built.at("mavsim run")
    code = main(["run", str(path), "--engine", "fast", "-q", "--out", str(tmp_path / "cli")])
    assert code == 0
    assert (tmp_path / "cli" / "replications.parquet").is_file()

    built.at("sweep")
    sweep = mavsim.api.sweep(
        sc,
        {"swarm.size": [5, 11]},
        out_dir=tmp_path / "sweep",
        replications=300,
        chunk_size=100,
        workers=1,
        engine="fast",
    )
    assert len(sweep.records) == 600

    assert dict(built.counts) == {  # every stage, none built
        "simulate": 0,
        "records_table": 0,
        "summarize": 0,
        "mavsim.run": 0,
        "RunOutput.records": 0,
        "RunOutput.write": 0,
        "mavsim run": 0,
        "sweep": 0,
    }
