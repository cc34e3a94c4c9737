"""Recovery (reroute, backtrack), formation, quorum and merge in the paper model's engines.

Regression tests of issue 14 (each fails on the code before it) and the agreement of the
engines with the closed forms of :mod:`mavsim.theory_recovery`. Statistical checks use
fixed seeds and a tolerance of four standard errors of the estimate.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import networkx as nx
import pytest
from conftest import REPO, SHARED_DATA

from mavsim import theory
from mavsim.errors import EngineError
from mavsim.records import DecisionRecord, ReplicationRecord
from mavsim.scenario import Scenario, load_scenario, replace_dotted, scenario_from_dict
from mavsim.sim import simulate
from mavsim.terrain import Terrain, save_graphml
from mavsim.theory_recovery import backtrack_success, heard_vote_success, quorum_vote_success

GRID10 = REPO / "scenarios" / "grid10.yaml"
Z = 4.0  # standard errors of tolerance


def _by_rep(decisions: list[DecisionRecord]) -> dict[int, list[DecisionRecord]]:
    out: dict[int, list[DecisionRecord]] = defaultdict(list)
    for d in decisions:
        out[d.replication].append(d)
    return out


# ------------------------------------------------------------------------ reroute
_TOUR = [
    "swarm.size=1",
    "mission.kind=tour",
    "mission.segments=10",
    "mission.per_replication=false",
    "decision.on_error=reroute",
]


def test_reroute_tour_never_skips_a_stop() -> None:
    """Issue 14's command: with errors the tour is never shorter than without them.

    Before: the first replan headed for the last stop, so the mean distance was 1547 m
    against 6000 m error-free and every run was shorter. Common random plans: the same
    tour in every replication (``per_replication: false``).
    """
    free = load_scenario(GRID10, [*_TOUR, "errors.recognition=0", "errors.advice=0"])
    noisy = load_scenario(GRID10, [*_TOUR, "errors.recognition=0.2", "errors.advice=0.2"])
    n = 400
    base = simulate(free, range(n), engine="des").records
    length = base[0].distance_m
    assert {r.distance_m for r in base} == {length}
    assert all(r.success_all for r in base)
    res = simulate(noisy, range(n), engine="des", trace=True)
    recs = res.records
    # a completed tour flew to every stop in order, so by the triangle inequality it is
    # at least the error-free tour (shortest legs); with these seeds no run, completed
    # or not, is shorter
    assert all(r.distance_m >= length for r in recs)
    assert sum(r.distance_m for r in recs) / n > length
    assert 0.5 < sum(r.success_all for r in recs) / n < 1.0
    # a completed tour recognised every stop correctly, in order
    stops = _tour_stops(noisy)[1:]
    by = _by_rep(res.decisions)
    for r in recs:
        if r.success_all:
            seen = iter(d.landmark for d in by[r.replication] if d.correct)
            assert all(any(x == stop for x in seen) for stop in stops), r.replication


def _tour_stops(s: Scenario) -> tuple[str, ...]:
    from mavsim.sim.prepare import prepare

    return prepare(s).plan(0).mission.waypoints


def test_fast_refuses_reroute_and_tours_naming_the_keys() -> None:
    s = load_scenario(GRID10, [*_TOUR, "errors.recognition=0.2"])
    with pytest.raises(EngineError) as info:
        simulate(s, range(2), engine="fast")
    msg = str(info.value)
    assert "decision.on_error is 'reroute'" in msg
    assert "mission.kind is 'tour'" in msg


# ----------------------------------------------------------------------- backtrack
def _triangle(tmp_path: Path) -> Path:
    """The trap: triangle v-w-e, the plan v -> e -> t, t beyond e.

    At v the only wrong advice toward e is w; w's confusable landmarks are v and e, so a
    misrecognised w can pass for e; from w the way on to t leads through e.
    """
    g = nx.Graph()
    for name, (x, y) in {"v": (0, 0), "w": (50, 80), "e": (100, 0), "t": (200, 0)}.items():
        g.add_node(name, x=float(x), y=float(y))
    for a, b in (("v", "w"), ("v", "e"), ("w", "e"), ("e", "t")):
        (xa, ya), (xb, yb) = (g.nodes[a]["x"], g.nodes[a]["y"]), (g.nodes[b]["x"], g.nodes[b]["y"])
        g.add_edge(a, b, length_m=math.hypot(xb - xa, yb - ya))
    path = tmp_path / "triangle.graphml"
    save_graphml(Terrain(name="triangle", graph=g, source="test"), path)
    return path


def _backtrack(terrain: dict[str, Any], mission: dict[str, Any], **over: Any) -> Scenario:
    base = scenario_from_dict(
        {
            "model": "paper",
            "terrain": terrain,
            "mission": mission,
            "swarm": {"size": 1},
            "errors": {"recognition": 0.2, "advice": 0.2},
            "decision": {"on_error": "backtrack", "max_retries": 3},
            "run": {"seed": 14},
        }
    )
    return replace_dotted(base, over) if over else base


def _false_confirmations(decisions: list[DecisionRecord]) -> list[int]:
    """Indices of the wrong recognitions the MAV carried on from (m = 1).

    A wrong recognition taken for the expected landmark is followed by an advice decision
    at the same landmark; a detected one sends the MAV elsewhere (or ends the run).
    """
    out = []
    for i, (d, nxt) in enumerate(itertools.pairwise(decisions)):
        carried_on = nxt.kind == "advice" and nxt.landmark == d.landmark
        if d.kind == "recognition" and not d.correct and carried_on:
            out.append(i)
    return out


def _trapped(records: list[ReplicationRecord], decisions: list[DecisionRecord]) -> list[int]:
    """Runs with a false confirmation, every later decision correct, and failed."""
    by = _by_rep(decisions)
    out = []
    for r in records:
        ds = by[r.replication]
        clean_after = [i for i in _false_confirmations(ds) if all(d.correct for d in ds[i + 1 :])]
        if clean_after and not r.success_all:
            out.append(r.replication)
    return out


def test_backtrack_escapes_the_triangle_trap(tmp_path: Path) -> None:
    """Every run whose decisions after a false confirmation are all correct arrives.

    Before: the MAV retried from w (believing it was at e) with every decision correct
    until its retries ran out: with these seeds all 78 runs that carried on from a false
    confirmation failed, 14 of them with every later decision correct. Now 25 runs have
    no error after their false confirmation, and all of them arrive.
    """
    s = _backtrack(
        {"kind": "graphml", "file": str(_triangle(tmp_path))},
        {"kind": "explicit", "landmarks": ["v", "e", "t"]},
    )
    res = simulate(s, range(3000), engine="des", trace=True)
    by = _by_rep(res.decisions)
    hit = [
        r
        for r in res.records
        if any(
            all(d.correct for d in by[r.replication][i + 1 :])
            for i in _false_confirmations(by[r.replication])
        )
    ]
    assert _trapped(res.records, res.decisions) == []
    assert len(hit) >= 20  # the trap is reached often enough to test its way out


def test_backtrack_never_worse_than_abort_on_the_same_numbers(tmp_path: Path) -> None:
    """m = 1, common random numbers: every run abort completes, backtrack completes too.

    Until its first wrong decision backtrack draws exactly what abort draws; abort
    succeeds only without one. Neighbour alternatives: no closed form applies.
    """
    cases = [
        (
            {"kind": "graphml", "file": str(_triangle(tmp_path))},
            {"kind": "explicit", "landmarks": ["v", "e", "t"]},
        ),
        (
            {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100},
            {"kind": "path", "segments": 5},
        ),
    ]
    for terrain, mission in cases:
        s = _backtrack(terrain, mission, **{"errors.alternatives": "neighbours"})
        a = simulate(replace_dotted(s, {"decision.on_error": "abort"}), range(400), engine="des")
        b = simulate(s, range(400), engine="des")
        pairs = list(zip(a.records, b.records, strict=True))
        assert all(rb.success_all for ra, rb in pairs if ra.success_all)
        assert sum(rb.success_all for _, rb in pairs) > sum(ra.success_all for ra, _ in pairs)


@pytest.mark.parametrize(("m", "retries", "n"), [(1, 2, 3000), (3, 1, 1000)])
def test_backtrack_matches_its_closed_form(m: int, retries: int, n: int) -> None:
    """A 6 x 6 grid (no triangle), binary alternatives: P = backtrack_success(k, p_m, q_m, R).

    Odd m under the ideal radio never splits, so the group errs with p_m and q_m.
    """
    k, p, q = 4, 0.2, 0.2
    s = _backtrack(
        {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100},
        {"kind": "path", "segments": k},
        **{"swarm.size": m, "decision.max_retries": retries},
    )
    recs = simulate(s, range(n), engine="des").records
    assert sum(r.splits for r in recs) == 0
    pm = float(theory.majority_error(m, p))
    qm = float(theory.majority_error(m, q))
    want = backtrack_success(k, pm, qm, retries)
    got = sum(r.success_all for r in recs) / n
    assert abs(got - want) <= Z * math.sqrt(want * (1 - want) / n), (got, want)
    # and it beats abort's ((1 - p_m)(1 - q_m))^k by far more than the tolerance
    assert want - ((1 - pm) * (1 - qm)) ** k > 0.2


PARIS = SHARED_DATA / "mavsim-java" / "paris"


@pytest.mark.skipif(not PARIS.is_dir(), reason=f"shared reference data not found at {PARIS}")
def test_backtrack_no_trap_on_the_paris_legacy_map() -> None:
    """m = 1, p = q = 0.2, k = 5 on the original's paris map: no run is trapped.

    Before (3000 replications, seed 20210714): 23 runs carried on from a false
    confirmation and 20 of them failed, 2 with every later decision correct (the issue
    counted 28 trapped runs and 26 failures with its own run). Now 27 carry on from one
    and 3 fail, each after a later wrong decision; 267 failures in all against 272.
    """
    s = _backtrack(
        {"kind": "legacy", "file": str(PARIS)},
        {"kind": "path", "segments": 5},
        **{"landmarks.select": "file", "run.seed": 20210714},
    )
    res = simulate(s, range(3000), engine="des", trace=True)
    assert _trapped(res.records, res.decisions) == []
    by = _by_rep(res.decisions)
    assert sum(1 for r in res.records if _false_confirmations(by[r.replication])) >= 20


# ----------------------------------------------------------------------- formation
def _swarm201(**over: Any) -> Scenario:
    s = load_scenario(
        GRID10,
        ["swarm.size=201", "errors.recognition=0.45", "errors.advice=0.45", "mission.segments=3"],
    )
    return replace_dotted(s, over)


def test_hex_formation_keeps_a_big_swarm_within_its_radio() -> None:
    """201 MAVs at 2 m under the default 100 m disk: the vote is not split.

    Before: a 400 m line split every vote (success 0.000, where the ideal radio gives
    about 0.6). Hex spans 32 m: everyone hears everyone, the same decisions as the ideal
    radio, replication by replication, and the success of the closed form.
    """
    n = 40
    disk = simulate(_swarm201(**{"radio.model": "disk"}), range(n), engine="des").records
    ideal = simulate(_swarm201(), range(n), engine="des").records
    assert [r.success_majority for r in disk] == [r.success_majority for r in ideal]
    assert sum(r.splits for r in disk) == sum(r.splits for r in ideal)
    assert all(r.messages_delivered == r.messages_sent for r in disk)
    want = float(theory.plan_success(3, 201, 0.45, 0.45))
    got = sum(r.success_majority for r in disk) / n
    assert abs(got - want) <= Z * math.sqrt(want * (1 - want) / n)
    line = _swarm201(**{"radio.model": "disk", "swarm.formation": "line"})
    assert not any(r.success_majority for r in simulate(line, range(5), engine="des").records)


# -------------------------------------------------------------------------- quorum
def _five(range_m: float, quorum: str, **over: Any) -> Scenario:
    s = load_scenario(
        GRID10,
        [
            "errors.recognition=0.2",
            "errors.advice=0.2",
            "radio.model=disk",
            f"radio.range_m={range_m}",
            "swarm.formation=line",
            f"decision.quorum={quorum}",
        ],
    )
    return replace_dotted(s, over) if over else s


def test_planned_quorum_cannot_tell_neighbours_from_nobody() -> None:
    """m = 5 in a line, p = q = 0.2: at 2.01 m neighbours hear each other, at 1.99 m nobody.

    The paper's rule needs ceil(5/2) = 3 votes, which no MAV holds in either case: the
    outputs are identical but for the messages (the issue's numbers: success 0.0100 over
    2000 replications, 55,268 messages delivered).
    """
    n = 2000
    near = simulate(_five(2.01, "planned"), range(n), engine="des").records
    far = simulate(_five(1.99, "planned"), range(n), engine="des").records
    assert [r.success_majority for r in near] == [r.success_majority for r in far]
    assert sum(r.success_majority for r in near) / n == pytest.approx(0.01)
    assert sum(r.messages_delivered for r in near) == 55268
    assert sum(r.messages_delivered for r in far) == 0


def test_planned_quorum_decides_alone_with_or_without_neighbours() -> None:
    """The same line at 400 replications, against theory rather than the issue's numbers.

    A MAV holds at most 3 votes (its own and its two neighbours'); a value with 3 is its
    own, so every MAV follows its own readings whether it hears its neighbours or nobody.
    Each then flies the k = 5 segments right with s = ((1 - p)(1 - q))^k on its own, and
    a majority of the 5 succeeds with P(Binomial(5, s) >= 3).
    """
    n, m, p, q, k = 400, 5, 0.2, 0.2, 5
    near = simulate(_five(2.01, "planned"), range(n), engine="des").records
    far = simulate(_five(1.99, "planned"), range(n), engine="des").records
    assert [r.success_majority for r in near] == [r.success_majority for r in far]
    assert [r.mavs_lost for r in near] == [r.mavs_lost for r in far]
    assert sum(r.messages_delivered for r in near) > 0
    assert sum(r.messages_delivered for r in far) == 0
    s = ((1 - p) * (1 - q)) ** k
    want = sum(math.comb(m, j) * s**j * (1 - s) ** (m - j) for j in range(3, m + 1))
    got = sum(r.success_majority for r in near) / n
    assert abs(got - want) <= Z * math.sqrt(want * (1 - want) / n), (got, want)
    # far above what the 5 MAVs would reach by voting together
    assert float(theory.plan_success(k, m, p, q)) > want + 0.5


def test_heard_quorum_uses_the_neighbours() -> None:
    """Under ``heard`` the 2.01 m line decides with its neighbours and does better."""
    n = 300
    near = simulate(_five(2.01, "heard"), range(n), engine="des").records
    far = simulate(_five(1.99, "heard"), range(n), engine="des").records
    ok_near = sum(r.success_majority for r in near) / n
    ok_far = sum(r.success_majority for r in far) / n
    se = math.sqrt((ok_near * (1 - ok_near) + ok_far * (1 - ok_far)) / n)
    assert ok_near - ok_far > Z * se


def _accuracy_under_loss(
    m: int, p: float, loss: float, quorum: str, n: int, seed: int
) -> tuple[float, float]:
    """Mean and standard error of the per-replication accuracy of one lossy recognition.

    A one-segment plan with q = 0: the recognition is the only decision with errors and
    every MAV takes it. A replication's MAVs are one cluster, so the standard error is
    that of the per-replication means.
    """
    s = scenario_from_dict(
        {
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 4, "cols": 4, "spacing_m": 100},
            "mission": {"kind": "path", "segments": 1},
            "swarm": {"size": m},
            "errors": {"recognition": p, "advice": 0.0},
            "decision": {"quorum": quorum},
            "radio": {"model": "ideal", "loss": loss},
            "run": {"seed": seed},
        }
    )
    recs = simulate(s, range(n), engine="des").records
    acc = [1 - r.recognition_wrong / r.recognition_decisions for r in recs]
    mean = sum(acc) / n
    sd = math.sqrt(sum((a - mean) ** 2 for a in acc) / (n - 1))
    return mean, sd / math.sqrt(n)


@pytest.mark.parametrize("quorum", ["planned", "heard"])
def test_quorum_matches_the_binomial_mixture_under_loss(quorum: str) -> None:
    """One recognition, independent loss 0.5: each MAV's accuracy is the mixture."""
    m, p, loss = 5, 0.3, 0.5
    mean, se = _accuracy_under_loss(m, p, loss, quorum, n=1500, seed=5)
    want = quorum_vote_success(m, p, loss, quorum)
    assert abs(mean - want) <= Z * se, (mean, want)


def test_planned_quorum_detects_a_loss_rate_applied_short() -> None:
    """The planned quorum at m = 15 is sensitive enough to tell loss 0.5 from 0.35.

    The m = 5 mixture test above cannot: a radio that dropped 30 % fewer messages than asked
    moves its mean by 0.027, inside its 4 standard errors. At m = 15, p = 0.2 the planned
    quorum's accuracy moves by 0.061 between loss 0.5 and 0.35, and 600 replications make
    that about 12 standard errors; the test checks that margin before the simulated mean.
    """
    m, p, loss = 15, 0.2, 0.5
    mean, se = _accuracy_under_loss(m, p, loss, "planned", n=600, seed=15)
    want = quorum_vote_success(m, p, loss, "planned")
    short = quorum_vote_success(m, p, 0.7 * loss, "planned")
    assert abs(short - want) > (2 * Z) * se  # the test has the power it claims
    assert abs(mean - want) <= Z * se, (mean, want, short)


def test_heard_quorum_in_a_line_matches_the_per_mav_form() -> None:
    """Disk 2.01 m, line of 5: the ends hear 1, the others 2; the mean of the five forms."""
    m, p, n = 5, 0.3, 1500
    s = scenario_from_dict(
        {
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 4, "cols": 4, "spacing_m": 100},
            "mission": {"kind": "path", "segments": 1},
            "swarm": {"size": m, "formation": "line"},
            "errors": {"recognition": p, "advice": 0.0},
            "decision": {"quorum": "heard"},
            "radio": {"model": "disk", "range_m": 2.01},
            "run": {"seed": 6},
        }
    )
    recs = simulate(s, range(n), engine="des").records
    acc = [1 - r.recognition_wrong / r.recognition_decisions for r in recs]
    mean = sum(acc) / n
    sd = math.sqrt(sum((a - mean) ** 2 for a in acc) / (n - 1))
    heard = [1, 2, 2, 2, 1]
    want = sum(heard_vote_success(h, m, p, "heard") for h in heard) / m
    assert abs(mean - want) <= Z * sd / math.sqrt(n), (mean, want)


# --------------------------------------------------------------------------- merge
def test_merge_is_off_by_default_and_changes_nothing_under_abort() -> None:
    """Under abort only one group is ever left: merge: true gives the same records."""
    s = load_scenario(GRID10, ["errors.recognition=0.3", "errors.advice=0.3"])
    assert s.decision.merge is False
    a = simulate(s, range(30), engine="des").records
    b = simulate(replace_dotted(s, {"decision.merge": True}), range(30), engine="des").records
    assert a == b


def test_groups_that_meet_merge_and_vote_together() -> None:
    """Reroute with neighbour alternatives splits groups; merging reunites them.

    The same seeds with merge off and on (6 MAVs, p = q = 0.3, own ties): with merge the
    groups that meet at a landmark decide together again, and more replications bring
    every MAV to the target (0.712 -> 0.768 over 600; the paired difference is 3.5
    standard errors; asserted at 3, one-sided).
    """
    from mavsim.models.paper.des import Replication
    from mavsim.sim.prepare import prepare

    s = load_scenario(
        GRID10,
        [
            "errors.recognition=0.3",
            "errors.advice=0.3",
            "errors.alternatives=neighbours",
            "decision.on_error=reroute",
            "decision.tie_break=own",
            "swarm.size=6",
        ],
    )
    on = replace_dotted(s, {"decision.merge": True})
    prepared = prepare(s)
    merges = 0
    for r in range(20):
        rep = Replication(prepared, on, r)
        rep.run()
        merges += rep.merges
    assert merges > 0
    n = 600
    off_recs = simulate(s, range(n), engine="des", prepared=prepared).records
    on_recs = simulate(on, range(n), engine="des", prepared=prepared).records
    diff = [
        int(b.success_all) - int(a.success_all) for a, b in zip(off_recs, on_recs, strict=True)
    ]
    mean = sum(diff) / n
    se = math.sqrt(sum((d - mean) ** 2 for d in diff) / (n - 1) / n)
    assert mean > 3.0 * se, (mean, se)


# ----------------------------------------------------------------- des and fast
def test_des_and_fast_agree_on_the_new_options() -> None:
    """Formation, every quorum and merge: fast runs them and matches the DES."""
    for over in (
        {"swarm.formation": "line"},
        {"decision.quorum": "heard"},
        {"decision.quorum": "alive", "decision.merge": True},
    ):
        s = replace_dotted(
            load_scenario(GRID10, ["errors.recognition=0.2", "errors.advice=0.2"]), over
        )
        n = 1500
        d = sum(r.success_majority for r in simulate(s, range(400), engine="des").records) / 400
        f = sum(r.success_majority for r in simulate(s, range(n), engine="fast").records) / n
        want = float(theory.plan_success(5, 5, 0.2, 0.2))
        assert abs(f - want) <= Z * math.sqrt(want * (1 - want) / n), (over, f, want)
        assert abs(d - want) <= Z * math.sqrt(want * (1 - want) / 400), (over, d, want)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "swarm.formation=ring",
            "swarm.formation: 'ring' is not a valid choice; allowed: line, grid, hex",
        ),
        (
            "decision.quorum=some",
            "decision.quorum: 'some' is not a valid choice; allowed: planned, alive, heard",
        ),
        (
            "decision.merge=maybe",
            "decision.merge: wrong type: got 'maybe'; allowed: true or false",
        ),
    ],
)
def test_bad_new_keys_are_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], setting: str, message: str
) -> None:
    from mavsim.cli import main

    out = tmp_path / "x"
    code = main(["run", str(GRID10), "--quiet", "--out", str(out), "--set", setting])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err
    assert not out.exists()
