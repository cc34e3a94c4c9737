"""When the ``paper`` model's closed forms (:mod:`mavsim.theory`) hold for a scenario."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["THEORY_TIES", "theory_conditions"]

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
