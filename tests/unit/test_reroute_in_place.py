"""Reroute at an error rate of 1 ends: a round that recognises in place counts as a leg.

With p = q = 1 a single MAV under ``decision.on_error: reroute`` can believe itself one
landmark back, replan through the landmark it is truly at, recognise there (no flight)
and be wrong again, for ever: the legs bound never grew, so the run never returned.
The replication runs in a child process with a deadline, so the old fault fails the
test instead of hanging the suite.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import grid_paper_scenario

from mavsim.scenario import replace_dotted
from mavsim.sim import simulate

TESTS = Path(__file__).resolve().parents[1]

CHILD = """
import json, sys
sys.path.insert(0, {tests!r})
from conftest import grid_paper_scenario
from mavsim.scenario import replace_dotted
from mavsim.sim import simulate
sc = replace_dotted(
    grid_paper_scenario(1, 1.0, 1.0, 3, seed=3, tie="own"), {{"decision.on_error": "reroute"}}
)
r = simulate(sc, range(1), engine="des").records[0]
print(json.dumps({{"lost_legs": r.mavs_lost_legs, "success": bool(r.success_majority)}}))
"""


def test_reroute_at_error_rate_one_ends_lost_to_the_legs_bound() -> None:
    child = subprocess.run(
        [sys.executable, "-c", CHILD.format(tests=str(TESTS))],
        capture_output=True,
        text=True,
        timeout=120,  # the fixed code takes well under a second; the old one never ended
        check=True,
    )
    got = json.loads(child.stdout)
    assert got == {"lost_legs": 1, "success": False}


def test_in_place_rounds_leave_ordinary_error_rates_alone() -> None:
    """At p = q = 0.3 the bound (20 (k + L) legs) is far away: some runs succeed."""
    sc = replace_dotted(
        grid_paper_scenario(3, 0.3, 0.3, 3, seed=5, tie="own"), {"decision.on_error": "reroute"}
    )
    records = simulate(sc, range(200), engine="des").records
    assert sum(r.mavs_lost_legs for r in records) == 0
    assert 0 < sum(r.success_majority for r in records) < 200
