"""``mavsim validate`` accepts exactly the scenarios whose replication 0 can be flown.

Both ask the one owner of a replication's plan (:meth:`mavsim.sim.prepare.Prepared.plan`):
on a tiny grid with few landmarks and a long mission, some seeds draw a plan and some do
not, and validation must say so for the same seeds as the run, for every landmark and
mission mode and both models.
"""

from __future__ import annotations

import itertools
from typing import Any

import pytest

from mavsim.errors import MavsimError
from mavsim.feasibility import check_mission_feasible
from mavsim.scenario import Scenario, scenario_from_dict
from mavsim.sim import simulate

SEEDS = range(300)
#: The default tier's seeds. The fault this guards (validate drawing its landmarks and plan
#: from other streams than the run) made 37 of 300 seeds disagree: 100 seeds miss a fault
#: that common with probability (263/300)^100 < 1e-5. The slow tier checks all 300.
FEW_SEEDS = range(100)

#: landmark modes: (select, per_replication)
LANDMARK_MODES = [("all", False), ("random", False), ("random", True)]
#: mission modes: (kind, per_replication)
MISSION_MODES = [
    ("path", True),
    ("path", False),
    ("tour", True),
    ("tour", False),
    ("explicit", True),
]


def _scenario(model: str, marks: tuple[str, bool], plan: tuple[str, bool], seed: int) -> Scenario:
    select, marks_per_rep = marks
    kind, plan_per_rep = plan
    mission: dict[str, Any] = {"kind": kind, "per_replication": plan_per_rep}
    if kind in ("path", "tour"):
        mission["segments"] = 3
    else:
        mission["landmarks"] = ["r0c0", "r0c1", "r1c1"]
    data: dict[str, Any] = {
        "model": model,
        "terrain": {"kind": "grid", "rows": 5, "cols": 5, "spacing_m": 100.0},
        "landmarks": {"select": select, "fraction": 0.3, "per_replication": marks_per_rep},
        "mission": mission,
        "swarm": {"size": 1},
        "errors": {"recognition": 0.0, "advice": 0.0},
        "run": {"seed": seed, "replications": 1},
    }
    return scenario_from_dict(data, "<agreement>")


def _runs(scenario: Scenario) -> bool:
    """Whether replication 0 of `scenario` runs on the DES (False: it cannot be planned)."""
    try:
        simulate(scenario, [0], engine="des")
    except MavsimError:
        return False
    return True


#: (model, landmark mode, mission mode); the mavsim-java model flies tours only
_MODES = [("paper", a, p) for a, p in itertools.product(LANDMARK_MODES, MISSION_MODES)] + [
    ("mavsim-java", a, ("tour", per)) for a in LANDMARK_MODES for per in (True, False)
]


def _param(model: str, marks: tuple[str, bool], plan: tuple[str, bool]) -> Any:
    name = f"{model}-{marks[0]}{'-per' if marks[1] else ''}-{plan[0]}{'-per' if plan[1] else ''}"
    # a fixed, complete landmark set draws nothing that validate could draw differently:
    # those modes run with the slow tests, the random ones (where it went wrong) always
    marks_ = [pytest.mark.slow] if marks[0] == "all" else []
    return pytest.param(model, marks, plan, id=name, marks=marks_)


def _check_agreement(
    model: str, marks: tuple[str, bool], plan: tuple[str, bool], seeds: range
) -> None:
    """validate accepts exactly the seeds of `seeds` whose replication 0 runs."""
    disagree = []
    accepted = 0
    for seed in seeds:
        scenario = _scenario(model, marks, plan, seed)
        valid = not check_mission_feasible(scenario)
        runs = _runs(scenario)
        accepted += runs
        if valid != runs:
            disagree.append((seed, "validate" if valid else "run"))
    assert not disagree, (
        f"{len(disagree)} of {len(seeds)} seeds disagree (seed, accepted by): "
        + str(disagree[:10])
    )
    # where the draw decides it, some seeds must plan and some must not
    if marks[0] == "random" and plan[0] == "path":
        assert 0 < accepted < len(seeds)


@pytest.mark.parametrize(("model", "marks", "plan"), [_param(*m) for m in _MODES])
def test_validate_and_run_agree_for_100_seeds(
    model: str, marks: tuple[str, bool], plan: tuple[str, bool]
) -> None:
    _check_agreement(model, marks, plan, FEW_SEEDS)


@pytest.mark.parametrize(("model", "marks", "plan"), [_param(*m) for m in _MODES])
def test_validate_and_run_agree_for_300_seeds(
    model: str, marks: tuple[str, bool], plan: tuple[str, bool]
) -> None:
    _check_agreement(model, marks, plan, SEEDS)
