"""Find a replication worth watching: the first, from a given index on, that shows a
failure, a split, a wrong swarm decision or a success (``mavsim replay --find``).

Mission success is the headline metric of ``mavsim run`` (:mod:`mavsim.analysis`,
``mission_success``: a majority of the MAVs reached the target correctly).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavsim.errors import InputError
from mavsim.models.registry import get_model

if TYPE_CHECKING:
    from mavsim.records import DecisionRecord, ReplicationRecord
    from mavsim.scenario import Scenario

__all__ = ["FIND_KINDS", "MAX_SEARCH", "find_replication", "shows"]

#: What ``--find`` looks for, and how the command says it.
FIND_KINDS: dict[str, str] = {
    "failure": "a failed mission",
    "split": "a split",
    "wrong": "a wrong swarm decision",
    "success": "a successful mission",
}

#: How many replications ``--find`` tries before it gives up.
MAX_SEARCH = 1000


def shows(what: str, record: ReplicationRecord, decisions: list[DecisionRecord]) -> bool:
    """Whether one replication shows `what` (a key of :data:`FIND_KINDS`)."""
    if what == "failure":
        return not record.success_majority
    if what == "success":
        return bool(record.success_majority)
    if what == "split":
        return record.splits > 0
    if what == "wrong":
        return any(not d.correct for d in decisions)
    raise InputError(f"find: unknown kind {what!r}; allowed: {', '.join(FIND_KINDS)}")


def find_replication(
    scenario: Scenario, what: str, start: int = 0, limit: int = MAX_SEARCH
) -> int:
    """The first replication from `start` on (at most `limit` tried) that shows `what`.

    Parameters
    ----------
    scenario : Scenario
        A ``paper`` or ``mavsim-java`` scenario (its ``run.seed`` fixes every draw).
    what : str
        ``failure``, ``split``, ``wrong`` or ``success``.
    start : int
        The first replication index tried.
    limit : int
        How many replications are tried at most.

    Returns
    -------
    int
        The replication index.

    Raises
    ------
    InputError
        Unknown `what`, a model that cannot be replayed, or no replication shows it.
    """
    from mavsim.sim.prepare import prepare

    if what not in FIND_KINDS:
        raise InputError(f"find: unknown kind {what!r}; allowed: {', '.join(FIND_KINDS)}")
    model = get_model(scenario.model)
    if model.replay is None:
        raise InputError(f"replay: model {scenario.model!r} is not supported")
    run_replication = model.des_runner()
    prepared = prepare(scenario)
    for r in range(start, start + limit):
        record, decisions = run_replication(prepared, scenario, r, trace=what == "wrong")
        if shows(what, record, decisions):
            return r
    raise InputError(
        f"find: {what}: none of replications {start}..{start + limit - 1} (seed "
        f"{scenario.run.seed}) shows {FIND_KINDS[what]}; change the error rates, the swarm "
        "or the seed"
    )
