"""The vectorised ``fast`` engine's entry point (docs/model.md 3.3, 3.4, 6).

Many replications advance at once as numpy arrays, for the configurations that need no
geometry. :func:`fast_applicable` says which (the shared radio and rule conditions here,
the model's own through the registry, :mod:`mavsim.models.registry`) and why not;
:func:`run_fast` hands the replications to the model's vectorised runner
(:mod:`mavsim.models.paper.fast`, :mod:`mavsim.models.java.fast`), which uses the shared
vote kernels (:mod:`mavsim.sim.vector`), bulk seeding (:mod:`mavsim.sim.bulk`) and
records assembly (:mod:`mavsim.sim.context`).

Randomness
----------
Every draw of replication ``r`` comes from ``Streams(seed, r)``: ``advice`` and
``recognition`` for readings (``advice`` alone for the mavsim-java votes, each drawn
from its exact distribution with one uniform), ``ties`` for tie breaks, ``mission`` and
``landmarks`` for the plan. Each stream is drawn per replication, in blocks, so a record
never depends on which other replications share its batch;
:class:`~mavsim.sim.bulk._BulkStreams` seeds them in bulk, bit-identical to
:class:`~mavsim.sim.streams.Streams`. The engine reproduces the DES's distributions, not
its draw-by-draw numbers (tested statistically in tests/validation/test_validation_fast.py);
the mavsim-java tours and landmark sets are the DES's own.

The fast engine does not record per-decision traces; :func:`fast_applicable` says so
when ``trace`` is requested, so ``engine: auto`` then runs the DES.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from mavsim.errors import EngineError
from mavsim.models.registry import get_model
from mavsim.sim.context import _context
from mavsim.sim.rules import engine_problems, tie_policies_for

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["FAST_TIE_POLICIES", "fast_applicable", "run_fast"]


#: Tie policies of the paper model that the fast engine implements (the registry,
#: :mod:`mavsim.sim.rules`, is the one list; ``legacy_hash`` is the mavsim-java model's).
FAST_TIE_POLICIES: tuple[str, ...] = tie_policies_for("paper", vectorised=True)


# ------------------------------------------------------------------ applicability
def fast_applicable(scenario: Scenario, trace: bool = False) -> tuple[bool, str]:
    """Whether the fast engine can simulate `scenario`, and why not.

    Parameters
    ----------
    scenario : Scenario
    trace : bool
        Per-decision records asked for (``--trace``): the fast engine does not make them.

    Returns
    -------
    (bool, str)
        ``(True, "")`` when it applies, else ``(False, reason)`` with a reason that names
        the scenario keys at fault.
    """
    reasons: list[str] = []
    if trace:
        reasons.append("it does not record decisions (a trace)")
    radio, faults = scenario.radio, scenario.faults
    if radio.model != "ideal":
        reasons.append(f"radio.model is {radio.model!r} (fast needs 'ideal')")
    if radio.loss > 0:
        reasons.append(f"radio.loss is {radio.loss:g} (fast needs 0)")
    if faults.blackouts:
        reasons.append("faults.blackouts are scheduled (fast needs none)")
    if faults.failure_rate_per_s > 0:
        reasons.append(
            f"faults.failure_rate_per_s is {faults.failure_rate_per_s:g} (fast needs 0)"
        )
    dec = scenario.decision
    reasons.extend(engine_problems(dec.rule, dec.tie_break, vectorised=True))
    try:
        reasons.extend(get_model(scenario.model).fast_problems(scenario))
    except EngineError as exc:
        reasons.append(str(exc))
    if reasons:
        return False, "; ".join(reasons)
    return True, ""


# ------------------------------------------------------------------ the entry point
def run_fast(
    prepared: Any, scenario: Scenario, replications: Sequence[int], trace: bool = False
) -> Any:
    """Simulate `replications` of `scenario` with the vectorised engine.

    Parameters
    ----------
    prepared : Prepared or None
        From :func:`mavsim.sim.prepare.prepare`: the terrain, landmark graph and power
        model are taken from it (built here when it is None).
    scenario : Scenario
    replications : sequence of int
        Replication indices; record ``i`` depends only on ``(run.seed, i)``.
    trace : bool
        Must be False: the fast engine records no decisions.

    Returns
    -------
    RunResult
        ``engine == "fast"``; ``events`` is the number of vectorised steps; ``records``
        is a :class:`~mavsim.record_columns.RecordColumns`.

    Raises
    ------
    EngineError
        When :func:`fast_applicable` says the scenario needs the DES.
    """
    from mavsim.record_columns import RecordColumns
    from mavsim.sim import RunResult

    ok, why = fast_applicable(scenario, trace)
    if not ok:
        raise EngineError(f"the fast engine cannot simulate this scenario: {why}")
    t0 = time.perf_counter()
    reps = [int(r) for r in replications]
    ctx = _context(prepared, scenario)
    if not reps:
        records = RecordColumns.concat([])
    else:
        records = get_model(scenario.model).fast_runner()(ctx, scenario, reps)
    events = int(records.column("events").sum())
    return RunResult(
        records=records,
        decisions=[],
        engine="fast",
        events=events,
        wall_s=time.perf_counter() - t0,
    )
