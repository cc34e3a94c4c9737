"""The simulation models and what each can do: one registry, no ``model ==`` chains.

Each entry names, as ``"module:function"`` references loaded on first use (the engines
import numpy and SimPy, and the fast engine imports the mavsim-java DES for its theory),

- the DES runner: ``run_replication(prepared, scenario, replication, *, trace)``;
- the fast runner (or None): ``runner(context, scenario, replications) -> records``;
- the fast engine's model checks (or None): ``checks(scenario) -> list of reasons``, what
  the vectorised code of this model does not cover;
- the conditions of the majority closed forms of :mod:`mavsim.theory` (or None: the
  model has none): ``conditions(scenario) -> list of reasons`` they do not hold;

and, as plain values, the capabilities that callers ask about instead of comparing the
model's name: whether it counts synchronous rounds, has a preset of defaults, needs the
landmark adjacency for tours, and how a replay rebuilds its flight.

Adding a model is one entry here plus its name in :data:`mavsim.names.MODELS`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mavsim.errors import EngineError
from mavsim.names import MODELS

__all__ = ["SimModel", "get_model"]


def _load(ref: str) -> Callable[..., Any]:
    module, _, attr = ref.partition(":")
    fn: Callable[..., Any] = getattr(importlib.import_module(module), attr)
    return fn


@dataclass(frozen=True)
class SimModel:
    """One simulation model (``model`` in a scenario) and its engines.

    Attributes
    ----------
    name : str
        The scenario's ``model``.
    des : str
        ``"module:function"`` of the DES runner of one replication.
    fast : str or None
        ``"module:function"`` of the vectorised runner; None if the model has none.
    fast_checks : str or None
        ``"module:function"`` listing what the vectorised runner does not cover.
    street_tables : bool
        The vectorised runner walks the street graph's tables (cached by terrain hash).
    theory : str or None
        ``"module:function"`` listing why the majority closed forms of
        :mod:`mavsim.theory` do not hold for a scenario; None if the model has none (the
        planner and the summary's theory columns then do not apply).
    rounds : bool
        The model moves in synchronous rounds (records ``rounds``, summary ``rounds``).
    preset : bool
        The scenario schema applies this model's preset of defaults (docs/compat.md).
    tour_adjacency : bool
        Tours need the landmark graph's adjacency (advice follows it); False when the
        model's tours walk the street graph and need landmarks and distances only.
    replay : str or None
        How :mod:`mavsim.flight` rebuilds a flight: ``"groups"`` (per-MAV tracks from the
        DES's observer events) or ``"rounds"`` (the swarm's walk from the trace); None:
        not replayable.
    """

    name: str
    des: str
    fast: str | None = None
    fast_checks: str | None = None
    street_tables: bool = False
    theory: str | None = None
    rounds: bool = False
    preset: bool = False
    tour_adjacency: bool = True
    replay: str | None = None

    def des_runner(self) -> Callable[..., Any]:
        """The DES runner of one replication."""
        return _load(self.des)

    def fast_runner(self) -> Callable[..., Any]:
        """The vectorised runner.

        Raises
        ------
        EngineError
            If the model has no vectorised code.
        """
        if self.fast is None:
            raise EngineError(f"model {self.name} has no fast engine (run.engine: des)")
        return _load(self.fast)

    def fast_problems(self, scenario: Any) -> list[str]:
        """Why the vectorised runner cannot simulate `scenario` (empty: it can)."""
        if self.fast is None or self.fast_checks is None:
            return [f"model {self.name} has no fast engine"]
        problems: list[str] = _load(self.fast_checks)(scenario)
        return problems

    @property
    def closed_forms(self) -> bool:
        """Whether the model has the majority closed forms of :mod:`mavsim.theory`."""
        return self.theory is not None

    def theory_problems(self, scenario: Any) -> list[str]:
        """Why the majority closed forms do not hold for `scenario` (empty: they do)."""
        if self.theory is None:
            return [f"model is {self.name}, not paper"]
        problems: list[str] = _load(self.theory)(scenario)
        return problems

    def needs_adjacency(self, mission_kind: str) -> bool:
        """Whether missions of `mission_kind` need the landmark graph's adjacency."""
        return self.tour_adjacency or mission_kind != "tour"


_MODELS: dict[str, SimModel] = {
    m.name: m
    for m in (
        SimModel(
            "paper",
            des="mavsim.models.paper.des:run_replication",
            fast="mavsim.models.paper.fast:_run_paper",
            fast_checks="mavsim.models.paper.fast:paper_fast_problems",
            theory="mavsim.models.paper.theory:theory_conditions",
            replay="groups",
        ),
        SimModel(
            "mavsim-java",
            des="mavsim.models.java.des:run_replication",
            fast="mavsim.models.java.fast:_run_java",
            fast_checks="mavsim.models.java.fast:java_fast_problems",
            street_tables=True,
            rounds=True,
            preset=True,
            tour_adjacency=False,
            replay="rounds",
        ),
    )
}
if tuple(_MODELS) != MODELS:  # the schema allows exactly the registered models
    raise RuntimeError(f"model registry {tuple(_MODELS)} differs from mavsim.names {MODELS}")


def get_model(name: str) -> SimModel:
    """The model called `name`.

    Raises
    ------
    EngineError
        For a name that is not registered, listing the registered ones.
    """
    try:
        return _MODELS[name]
    except KeyError:
        allowed = ", ".join(_MODELS)
        raise EngineError(f"model: unknown model {name!r}; allowed: {allowed}") from None
