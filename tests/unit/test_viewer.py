"""The viewer's export and page (mavsim.viewer) and ``mavsim replay --find`` / ``.html``."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from conftest import REPO, SCENARIOS

from mavsim import replay
from mavsim.cli import main
from mavsim.scenario import load_scenario
from mavsim.sim import simulate
from mavsim.viewer import flight_data, page_html, write_html
from mavsim.viewer.export import landmark_names
from mavsim.viewer.find import find_replication

GRID10 = SCENARIOS / "grid10.yaml"
BLOCKS = REPO / "tests" / "fixtures" / "blocks.osm"
#: A 100 m disk radio with loss: votes do not all arrive, groups split and get lost.
SPLITTY = [
    "errors.recognition=0.3",
    "errors.advice=0.3",
    "errors.alternatives=neighbours",
    "radio.model=disk",
    "radio.range_m=100",
    "radio.loss=0.05",
    "radio.latency_s=0.01",
    "swarm.size=7",
]


def _embedded(text: str) -> dict:
    raw = text.split('<script id="flight-data" type="application/json">', 1)[1]
    return json.loads(raw.split("</script>", 1)[0])


def test_splits_are_the_records_even_when_latency_staggers_them() -> None:
    """The split counter equals the record's ``splits`` in every replication: the parts
    of one split appear at different instants when radio latency staggers the votes."""
    scn = load_scenario(GRID10, SPLITTY)
    seen_split = 0
    for rep in range(12):
        flight = replay.reconstruct(scn, rep)
        rec = flight.record
        assert rec is not None
        assert len(flight.split_times_s) == rec.splits
        counters = replay.frame_counters(flight, flight.duration_s)
        assert counters["splits"] == rec.splits
        assert counters["lost"] == rec.mavs_lost
        assert counters["decisions"] == rec.group_decisions
        assert counters["flying"] == 0
        seen_split += rec.splits > 0
        # per MAV energies add up to the record's swarm energy
        data = flight_data(flight)
        per_mav = [0.0] * rec.swarm_size
        for _, _, e, j in data["energy"]:
            per_mav[j] += e
        # (each piece is exported to the millijoule)
        half_mj = 0.0005 * len(data["energy"])
        assert sum(per_mav) == pytest.approx(rec.energy_j_swarm, abs=half_mj)
        assert sum(e["count"] for e in data["events"] if e["kind"] == "split") == rec.splits
    assert seen_split >= 2, "the scenario should split in several replications"


def test_export_matches_the_run(tmp_path: Path) -> None:
    scn = load_scenario(GRID10, SPLITTY)
    flight = replay.reconstruct(scn, find_replication(scn, "split"))
    rec = flight.record
    assert rec is not None
    run = simulate(scn, [flight.replication], engine="des", trace=True)
    data = _embedded(write_html(flight, tmp_path / "v.html").read_text(encoding="utf-8"))
    assert data["record"]["splits"] == run.records[0].splits == rec.splits
    assert data["record"]["mavs_lost"] == run.records[0].mavs_lost
    assert [d["t"] for d in data["decisions"]] == [round(d.time_s, 3) for d in run.decisions]
    assert data["record"]["wrong_decisions"] == sum(not d.correct for d in run.decisions)
    # every vote lists the values voted, the quorum and who went where afterwards
    for d, raw in zip(data["decisions"], run.decisions, strict=True):
        assert sum(n for _, n in d["votes"]) == raw.group_size
        assert d["quorum"]["need"] == math.ceil(d["quorum"]["of"] / 2)
        assert sorted(j for _, who in d["went"] for j in who) == d["members"]
        assert len(d["members"]) == raw.group_size
    # every MAV lost has a reason; lost + arrived + wrong landmark = m
    ends = [e for e in data["ends"] if e is not None]
    assert len(ends) == rec.swarm_size
    lost = [e for e in data["events"] if e["kind"] in ("lost", "failed")]
    assert sum(e["count"] for e in lost) == rec.mavs_lost
    assert all(e["reason"] for e in lost)


def test_page_is_self_contained(tmp_path: Path) -> None:
    flight = replay.reconstruct(load_scenario(GRID10, ["mission.segments=3"]), 0)
    text = page_html(flight)
    # nothing fetched: no external script, style sheet, image, font or frame
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)=", text)
    assert "http://" not in text
    assert "https://" not in text
    assert "@import" not in text
    assert "{{" not in text  # every placeholder filled
    assert text.count("<script") == 2  # the data and the viewer's own code


def test_landmark_names_from_streets_else_an_index() -> None:
    osm = replay.reconstruct(
        load_scenario(GRID10, ["mission.segments=3"], terrain=str(BLOCKS)), 0, simulate=False
    )
    names = landmark_names(osm)
    assert names["1011"] == "Column 1 & Row 1"  # the two streets that cross there
    assert len(set(names.values())) == len(names)
    grid = replay.reconstruct(load_scenario(GRID10), 0, simulate=False)
    gnames = landmark_names(grid)
    assert sorted(gnames.values()) == sorted(f"L{i}" for i in range(1, len(gnames) + 1))


def test_cli_find_and_html(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "flight.html"
    sets = [a for kv in SPLITTY for a in ("--set", kv)]
    assert main(["replay", str(GRID10), *sets, "--find", "split", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    found = int(re.search(r"--find split: replication (\d+) shows a split", said).group(1))
    scn = load_scenario(GRID10, SPLITTY)
    records = simulate(scn, list(range(found + 1)), engine="des").records
    assert [r.splits > 0 for r in records] == [False] * found + [True]
    assert _embedded(out.read_text(encoding="utf-8"))["meta"]["replication"] == found
    # success and failure: the headline metric of `mavsim run` (a majority arrived)
    for what, want in (("failure", False), ("success", True)):
        r = find_replication(scn, what)
        recs = simulate(scn, list(range(r + 1)), engine="des").records
        assert [x.success_majority for x in recs] == [not want] * r + [want]


def test_cli_find_nothing_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "none.html"
    argv = ["replay", str(GRID10), "--set", "errors.recognition=0", "--set", "errors.advice=0"]
    assert main([*argv, "--find", "wrong", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "find: wrong: none of replications" in err[0]
    assert err[0].endswith("(--find)")  # the command names its option
    assert "Traceback" not in err[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--find", "sometimes", "-o", str(out)])
    assert exc.value.code == 2
    assert "--find" in capsys.readouterr().err


def _sweep(tmp_path: Path) -> Path:
    folder = tmp_path / "sweep"
    argv = ["sweep", str(GRID10), "--grid", "swarm.size=3,5", "--replications", "3"]
    assert main([*argv, "--workers", "1", "--out", str(folder)]) == 0
    return folder


def test_view_a_sweep_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mavsim.batch import summarize_folder

    folder = _sweep(tmp_path)
    out = tmp_path / "view.html"
    assert main(["view", str(folder), "--replication", "0-1", "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    sweep = json.loads(text.split('id="sweep-data" type="application/json">', 1)[1].split("<")[0])
    assert sweep["picks"] == [{"cell": c, "replication": r} for c in (0, 1) for r in (0, 1)]
    table = summarize_folder(folder)
    assert [row["swarm_size"] for row in sweep["rows"]] == list(table["swarm_size"])
    # each embedded flight is the cell's scenario (its swarm size and seed)
    for i, pick in enumerate(sweep["picks"]):
        raw = text.split(f'id="flight-data-{i}" type="application/json">', 1)[1]
        data = json.loads(raw.split("</script>", 1)[0])
        assert data["meta"]["cell"] == pick["cell"]
        assert data["meta"]["replication"] == pick["replication"]
        row = sweep["rows"][pick["cell"]]
        assert data["meta"]["swarm_size"] == row["swarm_size"]
        assert data["meta"]["seed"] == row["seed"]
    capsys.readouterr()
    # bad input: one line, exit 2, nothing written
    bad = tmp_path / "bad.html"
    for argv in (
        ["view", str(folder), "--replication", "7", "-o", str(bad)],
        ["view", str(folder), "--replication", "a-b", "-o", str(bad)],
        ["view", str(folder), "--cell", "9", "-o", str(bad)],
        ["view", str(tmp_path / "nowhere"), "-o", str(bad)],
        ["view", str(folder), "-o", str(tmp_path / "v.gif")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1
        assert not bad.exists()


def test_heard_quorum_is_not_shown_as_one_number_for_the_group() -> None:
    # Under decision.quorum: heard each MAV takes the majority of the votes it received, so
    # the page must not claim "ceil(group/2) of group" (what it showed before).
    for how, expect_of in (("heard", None), ("alive", 5), ("planned", 5)):
        scn = load_scenario(
            GRID10, ["swarm.size=5", "mission.segments=2", f"decision.quorum={how}"]
        )
        data = flight_data(replay.reconstruct(scn, 0))
        quorums = [d["quorum"] for d in data["decisions"]]
        assert quorums, "the flight should decide at least once"
        assert all(q["how"] == how for q in quorums)
        if expect_of is None:
            assert all(q["of"] is None and q["need"] is None for q in quorums)
        else:
            assert all(q["of"] == expect_of and q["need"] == 3 for q in quorums)
