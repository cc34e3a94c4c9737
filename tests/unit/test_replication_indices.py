"""Which replication indices ``simulate`` takes, whatever container they come in."""

from __future__ import annotations

import pytest

from mavsim.errors import InputError
from mavsim.scenario import scenario_from_dict
from mavsim.sim import simulate

SCENARIO = {
    "name": "indices",
    "model": "paper",
    "terrain": {"kind": "grid", "rows": 4, "cols": 4, "spacing_m": 100.0},
    "landmarks": {"select": "all"},
    "mission": {"kind": "path", "segments": 3},
    "swarm": {"size": 3},
    "errors": {"recognition": 0.2, "advice": 0.2},
    "run": {"seed": 5},
}


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize("reps", [range(-2, 3), range(2, -2, -1), [0, -1], [1.5], [True]])
def test_negative_fractional_and_boolean_indices_are_refused(engine: str, reps: object) -> None:
    sc = scenario_from_dict(SCENARIO, source="<test>")
    with pytest.raises(InputError, match="replication indices must be integers >= 0"):
        simulate(sc, reps, engine=engine)  # type: ignore[arg-type]


@pytest.mark.parametrize("engine", ["des", "fast"])
def test_a_range_gives_the_records_of_its_indices_in_order(engine: str) -> None:
    sc = scenario_from_dict(SCENARIO, source="<test>")
    for reps in (range(3, 9, 2), range(4, 0, -1), range(0)):
        got = simulate(sc, reps, engine=engine).records
        assert [r.replication for r in got] == list(reps)
        assert got == simulate(sc, list(reps), engine=engine).records
