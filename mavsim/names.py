"""The names of the pluggable components: the keys of their registries.

A leaf module (no imports) so that the scenario schema can list the allowed values of
``model``, ``decision.rule``, ``decision.tie_break``, ``radio.model`` and ``energy.model``
without loading numpy or the engines. The registries of :mod:`mavsim.models.registry`,
:mod:`mavsim.sim.rules` and :mod:`mavsim.physics.radio` check at import time that their
keys are exactly these names, in this order, so a name can be listed here only together
with its implementation; the test suite checks the same of :mod:`mavsim.physics.energy`
and of the schema.
"""

from __future__ import annotations

__all__ = [
    "DECISION_RULES",
    "FORMATIONS",
    "MODELS",
    "POWER_MODELS",
    "QUORUM_RULES",
    "RADIO_ENERGY_PRESETS",
    "RADIO_MODELS",
    "TIE_POLICIES",
]

#: ``model``: :class:`mavsim.models.registry.SimModel` entries.
MODELS: tuple[str, ...] = ("paper", "mavsim-java")

#: ``decision.rule``: :class:`mavsim.sim.rules.DecisionRule` subclasses.
DECISION_RULES: tuple[str, ...] = ("majority", "plurality", "weighted")

#: ``decision.tie_break``: :class:`mavsim.sim.rules.TiePolicy` subclasses
#: (``legacy_hash`` belongs to the ``mavsim-java`` model and needs a legacy terrain).
TIE_POLICIES: tuple[str, ...] = ("optimistic", "random", "lowest_id", "own", "legacy_hash")

#: ``radio.model``: :class:`mavsim.physics.radio.Propagation` subclasses.
RADIO_MODELS: tuple[str, ...] = ("ideal", "disk", "log_distance")

#: ``energy.model``: :class:`mavsim.physics.energy.PowerModel` subclasses.
POWER_MODELS: tuple[str, ...] = ("difranco2016", "zeng2019", "legacy_quadratic")

#: ``energy.radio.preset``: the measured radio costs of :mod:`mavsim.physics.radio_energy`.
RADIO_ENERGY_PRESETS: tuple[str, ...] = ("feeney2001", "cc2420")

#: ``swarm.formation``: the shapes of :mod:`mavsim.physics.formation`.
FORMATIONS: tuple[str, ...] = ("line", "grid", "hex")

#: ``decision.quorum``: the quorum bases of the majority rule (docs/model.md 3.3).
QUORUM_RULES: tuple[str, ...] = ("planned", "alive", "heard")
