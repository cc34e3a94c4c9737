"""The original's HashMap tie order: the preset's default, the fast engine, the summaries.

A small legacy folder is written per test (a 4 x 4 street grid in the original's file
format, every node with three or four neighbours marked a landmark), so these run on a
fresh clone; docs/compat.md explains why the preset uses ``legacy_hash`` there.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from mavsim import records
from mavsim.cli import main
from mavsim.models.java.des import JavaReplication
from mavsim.scenario import load_scenario, scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.fast import fast_applicable
from mavsim.sim.prepare import prepare
from mavsim.sim.vector import choose_values, vote_counts

#: 8 columns: a node's neighbours above and below are 16 lines apart, in one HashMap bucket.
SIDE = 8
SPACING_M = 100.0


def write_legacy(folder: Path, *, marks: bool = True) -> Path:
    """A SIDE x SIDE grid as ``vertices.txt``/``edges.txt``; inner and edge nodes marked."""
    folder.mkdir(parents=True, exist_ok=True)
    lines, edges = [], []
    for r, c in itertools.product(range(SIDE), repeat=2):
        i = r * SIDE + c
        degree = 4 - (r in (0, SIDE - 1)) - (c in (0, SIDE - 1))
        flag = "l" if marks and degree >= 3 else ""
        lines.append(f"{flag}n{i}n {c * 2.5 / (SIDE - 1):.4f} {r * 2.5 / (SIDE - 1):.4f}")
        if c + 1 < SIDE:
            edges.append(f"n{i}n n{i + 1}n {SPACING_M}")
        if r + 1 < SIDE:
            edges.append(f"n{i}n n{i + SIDE}n {SPACING_M}")
    (folder / "vertices.txt").write_text("\n".join(lines) + "\n")
    (folder / "edges.txt").write_text("\n".join(edges) + "\n")
    return folder


def java_on(folder: Path, **extra: object) -> object:
    data: dict[str, object] = {
        "model": "mavsim-java",
        "terrain": {"kind": "legacy", "file": str(folder)},
        "swarm": {"size": 3},
        "errors": {"recognition": 0.3, "advice": 0.3},
        "run": {"replications": 20, "seed": 20210714},
    }
    data.update(extra)
    return scenario_from_dict(data)


# ----------------------------------------------------------------- the preset's default
def test_preset_uses_the_hash_order_on_legacy_folders(tmp_path: Path) -> None:
    marked = java_on(write_legacy(tmp_path / "marked"))
    assert marked.decision.tie_break == "legacy_hash"
    # a folder that marks no landmark (like the original's grids) still has vertex lines
    bare = java_on(write_legacy(tmp_path / "bare", marks=False))
    assert bare.landmarks.select == "random"
    assert bare.decision.tie_break == "legacy_hash"
    assert records.tie_break_origin(marked) == "mavsim-java preset, legacy map"


def test_preset_keeps_fair_ties_elsewhere_and_explicit_keys_win(tmp_path: Path) -> None:
    grid = scenario_from_dict({"model": "mavsim-java", "terrain": {"kind": "grid"}})
    assert grid.decision.tie_break == "random"
    assert records.tie_break_origin(grid) == "mavsim-java preset"
    folder = write_legacy(tmp_path / "m")
    paper = scenario_from_dict({"terrain": {"kind": "legacy", "file": str(folder)}})
    assert paper.decision.tie_break == "optimistic"  # the preset is the java model's only
    mine = java_on(folder, decision={"tie_break": "random"})
    assert mine.decision.tie_break == "random"
    assert records.tie_break_origin(mine) == "scenario"


def test_terrain_option_onto_a_legacy_folder_switches_the_ties(tmp_path: Path) -> None:
    # as in `mavsim sweep scenarios/java-grid10.yaml --terrain <legacy folder>`
    repo = Path(__file__).resolve().parents[2]
    folder = write_legacy(tmp_path / "map")
    s = load_scenario(repo / "scenarios" / "java-grid10.yaml", terrain=folder)
    assert s.terrain.kind == "legacy"
    assert s.decision.tie_break == "legacy_hash"
    assert load_scenario(repo / "scenarios" / "java-grid10.yaml").decision.tie_break == "random"


# ------------------------------------------------------------------- the fast engine
def test_fast_engine_runs_legacy_hash(tmp_path: Path) -> None:
    s = java_on(write_legacy(tmp_path / "map"), decision={"tie_break": "legacy_hash"})
    ok, why = fast_applicable(s)
    assert ok, why
    res = simulate(s, engine="auto")
    assert res.engine == "fast"
    acc = np.array([r.round_accuracy for r in res.records])
    assert len(acc) == 20
    assert np.all((acc > 0) & (acc <= 1))


def test_fast_legacy_hash_needs_vertex_lines() -> None:
    s = scenario_from_dict(
        {
            "model": "mavsim-java",
            "terrain": {"kind": "grid"},
            "decision": {"tie_break": "legacy_hash"},
        }
    )
    from mavsim.errors import EngineError

    with pytest.raises(EngineError, match="legacy map"):
        simulate(s, engine="fast")


@pytest.mark.parametrize("m", [2, 3, 4])
def test_fast_hash_order_decides_every_vote_as_the_des(tmp_path: Path, m: int) -> None:
    """Every combination of m votes at a degree-4 landmark: the same move in both engines.

    n9n's neighbours n1n and n17n share bucket 1 (lines 1 and 17), so both keys of the
    order (bucket, then first voter) are exercised.
    """
    from mavsim.models.java.fast import _legacy_hash_order, _street_tables

    s = java_on(write_legacy(tmp_path / "map"), swarm={"size": m})
    prepared = prepare(s)
    des = JavaReplication(prepared, s, 0)
    st = _street_tables(prepared.terrain)
    graph = prepared.terrain.graph
    hash_rank = np.array([int(graph.nodes[n]["line"]) % 16 for n in st.nodes])
    node = st.index["n9n"]  # an inner node: four neighbours
    assert st.degree[node] == 4
    nbrs = st.indices[st.indptr[node] : st.indptr[node + 1]]
    des_index = {n: i for i, n in enumerate(des.ids)}
    ties = first_voter_ties = 0
    buckets = hash_rank[nbrs]
    for combo in itertools.product(range(4), repeat=m):
        counts: dict[int, int] = {}
        for local in combo:  # dict order is first-voter order, as in the DES round
            v = des_index[st.nodes[nbrs[local]]]
            counts[v] = counts.get(v, 0) + 1
        want = des._plurality(counts, hop=-1)
        vote = np.array([combo], dtype=np.int64)
        order = _legacy_hash_order(st, np.array([node]), vote, hash_rank, 4)
        chosen, _ = choose_values(
            vote_counts(vote, 4),
            None,
            "lowest_id",
            lambda r: np.zeros(len(r)),
            np.zeros(1, int),
            order,
        )
        assert des.ids[want] == st.nodes[nbrs[chosen[0]]], combo
        tied = [
            local for local in set(combo) if combo.count(local) == max(map(combo.count, combo))
        ]
        ties += len(tied) > 1
        first_voter_ties += len(tied) > 1 and len({buckets[t] for t in tied}) < len(tied)
    assert ties > 0
    assert first_voter_ties > 0


# ------------------------------------------------------------- summary and manifest
def test_run_says_which_tie_break_it_used(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = write_legacy(tmp_path / "map")
    scn = tmp_path / "java.yaml"
    scn.write_text(f"model: mavsim-java\nterrain: {{kind: legacy, file: {folder}}}\n")
    out = tmp_path / "run"
    args = ["run", str(scn), "--replications", "4", "--out", str(out), "--quiet"]
    assert main([*args, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tie_break"] == "legacy_hash"
    assert summary["tie_break_origin"] == "mavsim-java preset, legacy map"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["tie_break"] == {
        "value": "legacy_hash",
        "origin": "mavsim-java preset, legacy map",
    }
    assert main([*args, "--set", "decision.tie_break=random"]) == 0
    text = capsys.readouterr().out
    assert "ties: random (scenario)" in text
