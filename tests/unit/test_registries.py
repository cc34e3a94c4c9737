"""The registries of decision rules, tie policies and radio propagation models.

The schema's allowed names are the registries' keys, every name has an implementation and
every implementation a name; an engine refuses a rule, a policy or a radio model that lacks
the implementation it needs instead of running another one in its place.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pytest

from mavsim import names
from mavsim.errors import EngineError
from mavsim.models import registry as models
from mavsim.physics import energy, radio
from mavsim.scenario import RadioSpec, Scenario, scenario_from_dict, schema
from mavsim.sim import rules, simulate, voting
from mavsim.sim.fast import fast_applicable
from mavsim.sim.vector import settle_groups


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


# --------------------------------------------------------------- one list of names
@pytest.mark.parametrize(
    ("key", "registered"),
    [
        ("model", names.MODELS),
        ("decision.rule", names.DECISION_RULES),
        ("decision.tie_break", names.TIE_POLICIES),
        ("radio.model", names.RADIO_MODELS),
        ("energy.model", names.POWER_MODELS),
    ],
)
def test_schema_allows_exactly_the_registry_keys(key: str, registered: tuple[str, ...]) -> None:
    assert schema()[key].meta["choices"] == registered


def implemented(base: type) -> set[str]:
    """Names of the package's subclasses of `base` (this file's test classes left out)."""
    return {c.name for c in base.__subclasses__() if c.__module__.startswith("mavsim.")}


def test_every_name_has_one_implementation_and_every_implementation_a_name() -> None:
    assert implemented(rules.DecisionRule) == set(names.DECISION_RULES)
    assert implemented(rules.TiePolicy) == set(names.TIE_POLICIES)
    assert implemented(radio.Propagation) == set(names.RADIO_MODELS)
    assert implemented(energy.PowerModel) == set(names.POWER_MODELS)
    assert [rules.get_rule(n).name for n in names.DECISION_RULES] == list(names.DECISION_RULES)
    assert [rules.get_tie_policy(n).name for n in names.TIE_POLICIES] == list(names.TIE_POLICIES)
    assert [radio.get_propagation(n).name for n in names.RADIO_MODELS] == list(names.RADIO_MODELS)
    assert energy.POWER_MODELS == names.POWER_MODELS
    assert [models.get_model(n).name for n in names.MODELS] == list(names.MODELS)


@pytest.mark.parametrize("name", names.MODELS)
def test_every_model_has_its_engines(name: str) -> None:
    """The model registry's references resolve (a typo would only show at run time)."""
    entry = models.get_model(name)
    assert callable(entry.des_runner())
    assert callable(entry.fast_runner())
    assert isinstance(entry.fast_problems(paper()), list)


def test_an_unknown_model_is_refused_by_both_engines() -> None:
    s = dataclasses.replace(paper(), model="swarm2030")
    ok, why = fast_applicable(s)
    assert not ok
    assert "model: unknown model 'swarm2030'" in why
    with pytest.raises(EngineError, match="unknown model 'swarm2030'"):
        simulate(s, engine="auto")


def test_policy_lists_derive_from_the_registry() -> None:
    """The per-model lists that modules used to spell out are the registry's."""
    from mavsim.models.java.checks import JAVA_TIE_BREAKS
    from mavsim.sim.fast import FAST_TIE_POLICIES

    assert voting.TIE_BREAKS == ("optimistic", "random", "lowest_id", "own")
    assert FAST_TIE_POLICIES == voting.TIE_BREAKS
    assert JAVA_TIE_BREAKS == ("optimistic", "random", "lowest_id", "legacy_hash")
    legacy = rules.get_tie_policy("legacy_hash")
    assert legacy.needs_legacy_terrain
    assert legacy.models == ("mavsim-java",)
    assert [n for n in names.TIE_POLICIES if rules.get_tie_policy(n).needs_legacy_terrain] == [
        "legacy_hash"
    ]


def test_scenario_module_stays_light() -> None:
    """The names the schema reads come from a leaf: no numpy, no engines."""
    import subprocess
    import sys

    code = (
        "import sys, mavsim.scenario; "
        "print(sorted(m for m in ('numpy', 'mavsim.sim.rules', 'mavsim.physics.radio') "
        "if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"


# ------------------------------------- implementations an engine needs (see also
# tests/regression/test_no_silent_fallback.py)
class Unanimity(rules.DecisionRule):
    """A test rule with a scalar implementation only: every vote the same."""

    name = "unanimity"

    def winners(self, counts: Mapping[Any, int], n: int) -> list[Any]:
        return [v for v, c in counts.items() if c == sum(counts.values())]


class FirstVoter(rules.TiePolicy):
    """A test tie policy with a scalar implementation only: the first tied value."""

    name = "first_voter"

    def settle(
        self,
        tied: Sequence[Any],
        *,
        own: Any,
        correct: Any,
        coin: Callable[[], float],
        rank: Callable[[Any], int] | None = None,
    ) -> Any:
        return tied[0]


def test_a_rule_without_vectorised_form_runs_on_the_des_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(rules._RULES, "unanimity", Unanimity())
    s = with_rule(paper(), "unanimity")
    ok, why = fast_applicable(s)
    assert not ok
    assert "decision.rule unanimity has no vectorised implementation" in why
    with pytest.raises(EngineError, match="unanimity has no vectorised"):
        simulate(s, engine="fast")
    res = simulate(s, engine="auto")
    assert res.engine == "des"
    # with a 40 % error rate on 4 MAVs, unanimity is rarer than plurality: the DES did
    # run the new rule (a plurality run of the same seeds makes other records)
    plural = simulate(with_rule(paper(), "plurality"), engine="des")
    assert res.records != plural.records


def test_a_policy_without_vectorised_form_is_refused_by_the_fast_engine(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(rules._TIES, "first_voter", FirstVoter())
    s = paper()
    s = dataclasses.replace(s, decision=dataclasses.replace(s.decision, tie_break="first_voter"))
    ok, why = fast_applicable(s)
    assert not ok
    assert "decision.tie_break first_voter has no vectorised implementation" in why
    counts = np.array([[2, 2, 0], [3, 1, 0]])
    qualify = rules.get_rule("plurality").qualify_many(counts, counts.sum(axis=1))
    with pytest.raises(EngineError, match="first_voter has no vectorised"):
        settle_groups(
            qualify, counts, FirstVoter(), lambda rows: np.zeros(rows.size), counts[:, 0]
        )
    assert simulate(s, engine="auto").engine == "des"


# ------------------------------------------------------------------------ radio
class Wall(radio.Propagation):
    """A test model: delivered within 50 m, whatever ``range_m`` says."""

    name = "wall50"

    def range_m(self, spec: RadioSpec) -> float:
        return 50.0

    def propagates(self, distance_m: float, spec: RadioSpec, u_shadow: float | None) -> bool:
        return distance_m <= 50.0

    def propagates_many(
        self, distance_m: np.ndarray, spec: RadioSpec, u_shadow: np.ndarray | None
    ) -> np.ndarray:
        return np.asarray(distance_m <= 50.0)


def test_a_registered_propagation_model_drives_both_delivery_paths(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(radio._MODELS, "wall50", Wall())
    spec = RadioSpec(model="wall50", range_m=1000.0)
    many = radio.make_radio(spec, None)
    one = radio.make_radio(spec, None)
    receivers = np.array([[10.0, 0.0], [49.0, 0.0], [51.0, 0.0], [300.0, 0.0]])
    got = many.deliver_many((0.0, 0.0), receivers, 0.0)
    assert got.tolist() == [True, True, False, False]
    assert [one.delivered((0.0, 0.0), r, 0.0) for r in receivers] == got.tolist()
    assert many.range_m == 50.0
