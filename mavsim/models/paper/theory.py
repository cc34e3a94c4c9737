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
    if s.decision.rule != "majority":
        reasons.append(f"decision.rule is {s.decision.rule}, not majority")
    if s.decision.on_error != "abort":
        reasons.append(f"decision.on_error is {s.decision.on_error}, not abort")
    if s.errors.correlation > 0 and s.swarm.byzantine > 0:
        reasons.append("errors.correlation and swarm.byzantine together (no closed form)")
    if s.decision.tie_break not in THEORY_TIES:
        reasons.append(f"decision.tie_break is {s.decision.tie_break}")
    return reasons
