"""The simulation engines: named random streams, the SimPy engine and the vectorised engine.

:func:`simulate` runs the replications of a scenario on an engine and returns a
:class:`RunResult`:

``des``
    the discrete-event model on SimPy (:mod:`mavsim.models.paper.des` for the ``paper``
    model, :mod:`mavsim.models.java.des` for ``mavsim-java``), one process per MAV;
``fast``
    the vectorised engine (:mod:`mavsim.sim.fast`) for the configurations that need no
    geometry;
``auto``
    ``fast`` where it applies, else ``des``.

Replication ``i`` depends only on ``(run.seed, i)`` through :class:`~mavsim.sim.streams.Streams`,
so any subset of replications, in any order and on any number of workers, gives the same
records.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from mavsim.errors import EngineError, InputError

if TYPE_CHECKING:
    from mavsim.records import DecisionRecord, ReplicationRecord
    from mavsim.scenario import Scenario
    from mavsim.sim.prepare import Prepared

__all__ = ["ENGINES", "RunResult", "fast_available", "simulate"]

#: Engine names accepted by :func:`simulate` (``run.engine``, ``--engine``).
ENGINES: tuple[str, ...] = ("auto", "des", "fast")


@dataclass
class RunResult:
    """The outcome of :func:`simulate`.

    Attributes
    ----------
    records : sequence of ReplicationRecord
        One per replication, in the order of the replication indices asked for: a list
        from the DES, a :class:`~mavsim.record_columns.RecordColumns` from the fast engine (its
        columns, each record built when it is read).
    decisions : list of DecisionRecord
        Every swarm decision (only with ``trace=True``; else empty).
    engine : str
        The engine that ran: ``"des"`` or ``"fast"``.
    events : int
        SimPy events processed (the fast engine: its vectorised steps), all replications.
    wall_s : float
        Wall-clock time of the run (s).
    """

    records: Sequence[ReplicationRecord] = field(default_factory=list)
    decisions: list[DecisionRecord] = field(default_factory=list)
    engine: str = "des"
    events: int = 0
    wall_s: float = 0.0

    @property
    def events_per_s(self) -> float:
        """Simulated events per wall-clock second (0 when nothing was timed)."""
        return self.events / self.wall_s if self.wall_s > 0 else 0.0


def fast_available() -> bool:
    """Whether the vectorised engine :mod:`mavsim.sim.fast` is installed."""
    return importlib.util.find_spec("mavsim.sim.fast") is not None


def _replications(scenario: Scenario, replications: Iterable[int] | None) -> list[int]:
    if replications is None:
        return list(range(scenario.run.replications))
    if isinstance(replications, range) and (not replications or min(replications) >= 0):
        return list(replications)  # integers already: skip the per-element checks
    reps = []
    for r in replications:
        if isinstance(r, bool) or int(r) != r or r < 0:
            raise InputError(f"replication indices must be integers >= 0, got {r!r}")
        reps.append(int(r))
    return reps


def simulate(
    scenario: Scenario,
    replications: Iterable[int] | None = None,
    *,
    engine: str | None = None,
    trace: bool = False,
    prepared: Prepared | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run replications of `scenario`.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    replications : iterable of int, optional
        Replication indices; default ``range(scenario.run.replications)``.
    engine : {"auto", "des", "fast"}, optional
        Default ``scenario.run.engine``. ``fast`` raises :class:`EngineError` when the
        vectorised engine does not apply (the message says why); ``auto`` then runs
        ``des``.
    trace : bool
        Also return one :class:`DecisionRecord` per swarm decision.
    prepared : Prepared, optional
        The output of :func:`mavsim.sim.prepare.prepare`, to reuse across scenarios that
        share terrain, landmarks and plan (sweeps over swarm size or error rates); built
        here when omitted or when :meth:`Prepared.compatible` says it does not fit.
    progress : callable, optional
        Called as ``progress(done, total)`` after each replication (des) or once at the
        end (fast).

    Returns
    -------
    RunResult

    Raises
    ------
    EngineError
        ``engine="fast"`` for a scenario the fast engine cannot simulate, or an unknown
        engine name.
    """
    name = scenario.run.engine if engine is None else engine
    if name not in ENGINES:
        raise EngineError(f"unknown engine {name!r}; allowed: {', '.join(ENGINES)}")
    reps = _replications(scenario, replications)
    t0 = time.perf_counter()
    if prepared is None or not prepared.compatible(scenario):
        # a Prepared made for another terrain, landmark set or plan would be silently wrong
        from mavsim.sim.prepare import prepare

        prepared = prepare(scenario)

    if name in ("fast", "auto"):
        if not fast_available():
            if name == "fast":
                raise EngineError("the fast engine (mavsim.sim.fast) is not available")
        else:
            fast = importlib.import_module("mavsim.sim.fast")
            ok, reason = fast.fast_applicable(scenario, trace=trace)
            if ok:
                result: RunResult = fast.run_fast(prepared, scenario, reps, trace)
                if not result.wall_s:
                    result.wall_s = time.perf_counter() - t0
                if progress is not None:
                    progress(len(reps), len(reps))
                return result
            if name == "fast":
                raise EngineError(f"run.engine: fast cannot simulate this scenario: {reason}")

    from mavsim.models.registry import get_model

    run_replication = get_model(scenario.model).des_runner()

    records: list[ReplicationRecord] = []
    result = RunResult(records=records, engine="des")
    total = len(reps)
    for done, rep in enumerate(reps, start=1):
        record, decisions = run_replication(prepared, scenario, rep, trace=trace)
        records.append(record)
        result.decisions.extend(decisions)
        result.events += record.events
        if progress is not None:
            progress(done, total)
    result.wall_s = time.perf_counter() - t0
    return result
