"""When the ``paper`` model's closed forms (:mod:`mavsim.theory`) hold for a scenario, and
the values of them that every replication's record carries, computed once per scenario."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["THEORY_TIES", "ScenarioTheory", "theory_conditions"]

#: Tie policies under which the closed forms hold (passed on to mavsim.theory).
THEORY_TIES: tuple[str, ...] = ("optimistic", "random")


def theory_conditions(scenario: Scenario) -> list[str]:
    """Why the closed forms of :mod:`mavsim.theory` do not apply (empty if they do).

    They hold with an ideal lossless radio without blackouts, no
    failures, no battery limit, binary alternatives, majority rule, ``abort`` on error
    and an ``optimistic`` or ``random`` tie policy. Advice errors must be per MAV for the
    advice vote's q_m; with ``advice_scope: shared`` the advice error stays q (see
    :func:`mavsim.analysis.theory_for`), which is not listed here. Correlated errors
    (``errors.correlation``) keep them: each decision's number of wrong MAVs is then
    beta-binomial and p_m, q_m are ``mavsim.theory.majority_error(..., rho=)``; so do
    ``swarm.byzantine`` liars (binary alternatives, either strategy), with the exact
    :func:`mavsim.theory_beyond.byzantine_majority_error`, but not both at once.
    Unequal MAVs given as a list keep them with the Poisson-binomial majority error or,
    under ``decision.rule: weighted``, the log-odds weighted vote's
    (:mod:`mavsim.theory_beyond`); a distribution has none (:func:`_unequal_conditions`).
    With equal error probabilities the weighted rule decides as the majority does.
    """
    s = scenario
    reasons = []
    if s.radio.model != "ideal":
        reasons.append(f"radio.model is {s.radio.model}, not ideal")
    if s.radio.loss > 0:
        reasons.append("radio.loss > 0")
    # a vote arriving exactly at the window's end counts (docs/model.md 3.7)
    if s.radio.latency_s > s.radio.vote_window_s:
        reasons.append("radio.latency_s > radio.vote_window_s: votes arrive too late")
    if any(b.end_s > b.start_s for b in s.faults.blackouts):
        reasons.append("radio blackouts")
    if s.faults.failure_rate_per_s > 0:
        reasons.append("faults.failure_rate_per_s > 0")
    if s.swarm.battery_j is not None:
        reasons.append("swarm.battery_j is set")
    if s.errors.alternatives != "binary":
        reasons.append(f"errors.alternatives is {s.errors.alternatives}, not binary")
    if s.decision.rule not in ("majority", "weighted"):
        reasons.append(f"decision.rule is {s.decision.rule}, not majority or weighted")
    reasons += _unequal_conditions(s)
    if s.decision.on_error != "abort":
        reasons.append(f"decision.on_error is {s.decision.on_error}, not abort")
    if s.errors.correlation > 0 and s.swarm.byzantine > 0:
        reasons.append("errors.correlation and swarm.byzantine together (no closed form)")
    if s.decision.tie_break not in THEORY_TIES:
        reasons.append(f"decision.tie_break is {s.decision.tie_break}")
    return reasons


def _unequal_conditions(s: Scenario) -> list[str]:
    """Why per-MAV error probabilities have no closed form here (empty if they have one).

    A distribution draws each MAV's ``p_i`` once per replication and keeps it for every
    decision, so a replication's decisions are not independent: the mission success is
    ``E[((1 - p_m(p))(1 - q_m(q)))^k]`` over the drawn vectors, and under ``abort`` the
    pooled decision rates weigh the replications by how long they last. Neither has a
    closed form (one decision alone under majority is ``Binomial(m, mean)``, docs/theory.md).
    The weighted rule gives a vote of ``p_i >= 1/2`` no weight, where the closed form
    would read it inverted: those have none either.
    """
    from mavsim.scenario.spec import ErrorDist, PerMavErrors

    reasons = []
    for key in ("recognition", "advice"):
        value = getattr(s.errors, key)
        if isinstance(value, ErrorDist):
            reasons.append(
                f"errors.{key} is a distribution (each MAV's probability holds for all the "
                "decisions of a replication, which are then not independent)"
            )
            continue
        probs = list(value) if isinstance(value, PerMavErrors) else [float(value)]
        if s.decision.rule == "weighted" and max(probs) >= 0.5:
            reasons.append(
                f"decision.rule weighted with errors.{key} >= 0.5 (such a vote weighs 0)"
            )
    return reasons


class ScenarioTheory:
    """The closed forms a record carries that depend on the scenario alone, computed once.

    Each replication's record carries its plan's energy closed form, built on the
    scenario's decision errors (p_m, q_m). Those cost far more than a replication under
    unequal MAVs (the weighted vote's and the Poisson binomial's tails), so the last
    scenario's are kept and reused by the replications that follow. A scenario is frozen
    but holds dicts (not hashable): it is matched by identity, and the memo holds it so
    that its id cannot be reused.
    """

    __slots__ = ("_radio_j", "decision_errors", "scenario")

    last: ClassVar[ScenarioTheory | None] = None

    def __init__(self, scenario: Scenario) -> None:
        from mavsim.analysis import decision_errors  # analysis loads the models

        self.scenario = scenario
        self.decision_errors = decision_errors(scenario)
        self._radio_j: dict[int, float] = {}

    @classmethod
    def of(cls, scenario: Scenario) -> ScenarioTheory:
        """The memo of `scenario` (made afresh when it is not the last one's)."""
        memo = cls.last
        if memo is None or memo.scenario is not scenario:
            memo = cls(scenario)
            cls.last = memo
        return memo

    def radio_j(self, segments: int) -> float:
        """:func:`mavsim.analysis.radio_energy_theory_j` of a plan of `segments`."""
        value = self._radio_j.get(segments)
        if value is None:
            from mavsim.analysis import radio_energy_theory_j

            value = radio_energy_theory_j(self.scenario, segments)
            self._radio_j[segments] = value
        return value
