"""No silent fallback: a rule or radio model an engine cannot run is refused, not replaced.

Before the registries (:mod:`mavsim.sim.rules`, :mod:`mavsim.physics.radio`), the fast
engine ran any decision rule other than ``majority`` as plurality, the paper model's DES
met ``legacy_hash`` only at its first tie (a bare ValueError), and a radio model name past
the name check fell through to log-distance. These tests use only interfaces that existed
before, so they fail on that code.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from mavsim.errors import EngineError
from mavsim.physics import radio
from mavsim.scenario import RadioSpec, Scenario, scenario_from_dict
from mavsim.sim import simulate
from mavsim.sim.fast import fast_applicable


def paper(**decision: Any) -> Scenario:
    """A small paper-model scenario that the fast engine accepts, with many ties (m = 4)."""
    return scenario_from_dict(
        {
            "model": "paper",
            "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
            "mission": {"kind": "path", "segments": 3},
            "swarm": {"size": 4},
            "errors": {"recognition": 0.4, "advice": 0.4},
            "decision": decision,
            "run": {"seed": 3, "replications": 8},
        }
    )


def with_rule(s: Scenario, rule: str) -> Scenario:
    """`s` with ``decision.rule`` set past the schema (as a newly added name would be)."""
    return dataclasses.replace(s, decision=dataclasses.replace(s.decision, rule=rule))


def test_fast_engine_refuses_an_unknown_rule_instead_of_running_plurality() -> None:
    """Old fast.py: ``if dec.rule == "majority" ... else: thr = None`` ran it as plurality."""
    s = with_rule(paper(), "supermajority")
    ok, why = fast_applicable(s)
    assert not ok
    assert "decision.rule" in why
    assert "supermajority" in why
    with pytest.raises(EngineError, match=r"decision\.rule"):
        simulate(s, engine="fast")
    with pytest.raises(EngineError, match=r"decision\.rule"):  # the DES refuses it too
        simulate(s, engine="auto")


def test_des_refuses_a_policy_of_another_model_before_flying() -> None:
    """Old engine: ``legacy_hash`` in the paper model raised ValueError at the first tie."""
    s = paper(tie_break="legacy_hash")
    with pytest.raises(EngineError, match=r"decision\.tie_break is legacy_hash; the paper"):
        simulate(s, engine="des")


def test_a_listed_radio_name_without_a_model_raises_instead_of_log_distance(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Old radio.py: a name past the check fell through ``else:`` to log-distance."""
    monkeypatch.setattr(radio, "RADIO_MODELS", (*radio.RADIO_MODELS, "two_ray"))
    with pytest.raises(ValueError, match=r"radio\.model: unknown model 'two_ray'"):
        radio.make_radio(RadioSpec(model="two_ray"), np.random.default_rng(0))
