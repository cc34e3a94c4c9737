"""The DES's work per decision point grows with m, not m^2, under the ideal radio.

Counted, not timed: every visit of a group's member list (iteration or membership test)
is counted while the same replications fly with m and 4m MAVs. A reading that scanned the
members once (``mav in members``, or listing the others) made the work per decision point
quadratic: 10 s a replication at m = 10,000 where 1.2 s is the linear cost.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from mavsim.models.paper import des
from mavsim.scenario import scenario_from_dict
from mavsim.sim import simulate


class _CountingMembers(list[Any]):
    visits = 0

    def __iter__(self) -> Iterator[Any]:
        for item in super().__iter__():
            _CountingMembers.visits += 1
            yield item

    def __contains__(self, item: object) -> bool:
        _CountingMembers.visits += len(self)  # a scan, as list.__contains__ makes
        return super().__contains__(item)


def _visits(m: int, monkeypatch: pytest.MonkeyPatch, radio: dict[str, Any]) -> float:
    init = des.Group.__init__

    def counting_init(self: Any, rep: Any, group_id: int, members: Any, x: str) -> None:
        init(self, rep, group_id, _CountingMembers(members), x)

    monkeypatch.setattr(des.Group, "__init__", counting_init)
    sc = scenario_from_dict(
        {
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
            "mission": {"kind": "path", "segments": 4},
            "swarm": {"size": m},
            "errors": {"recognition": 0.2, "advice": 0.2},
            "radio": radio,
            "run": {"seed": 3},
        }
    )
    _CountingMembers.visits = 0
    recs = simulate(sc, range(4), engine="des").records
    points = sum(r.advice_decisions + r.recognition_decisions for r in recs) / m
    monkeypatch.setattr(des.Group, "__init__", init)
    return _CountingMembers.visits / points  # member visits per decision point


def test_member_visits_per_decision_point_are_linear_in_m(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    small = _visits(50, monkeypatch, {"model": "ideal"})
    big = _visits(200, monkeypatch, {"model": "ideal"})
    assert small > 0
    # linear: 4x the MAVs, about 4x the visits; a scan per reading gives about 16x
    assert big / small < 6.0, (small, big)
