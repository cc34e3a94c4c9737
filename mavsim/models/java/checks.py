"""What the ``mavsim-java`` model simulates: the scenario settings both its engines accept."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavsim.errors import EngineError
from mavsim.sim.rules import model_problems, tie_policies_for

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["JAVA_TIE_BREAKS", "check_java_scenario"]

#: Tie policies of the ``mavsim-java`` model (from the registry, :mod:`mavsim.sim.rules`).
JAVA_TIE_BREAKS: tuple[str, ...] = tie_policies_for("mavsim-java")


def check_java_scenario(scenario: Scenario) -> None:
    """Raise :class:`EngineError` for settings the ``mavsim-java`` model does not have."""
    s = scenario
    problems = []
    if s.decision.rule != "plurality":
        # the one rule this model's process code implements
        problems.append(
            f"decision.rule is {s.decision.rule}; the swarm never splits, so it moves by "
            "plurality (allowed: plurality)"
        )
    problems.extend(model_problems("mavsim-java", "plurality", s.decision.tie_break))
    r = s.radio
    if r.model != "ideal" or r.loss > 0 or r.latency_s > 0 or s.faults.blackouts:
        problems.append(
            "the original's radio is perfect: radio.model must be ideal with loss 0, "
            "latency_s 0 and no faults.blackouts (use model: paper for radio studies)"
        )
    if s.mission.kind == "path":
        problems.append("mission.kind path is not a tour; allowed: tour, explicit")
    if problems:
        raise EngineError("mavsim-java model: " + "; ".join(problems))
