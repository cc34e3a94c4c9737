"""The scenario specification: typed, documented, validated configuration.

A scenario file is YAML whose sections mirror the dataclasses of :mod:`.spec`
(docs/model.md 3, 7). The package is a leaf: it imports only :mod:`mavsim.errors`,
:mod:`mavsim.names`, :mod:`mavsim._yaml`, :mod:`mavsim.limits`, the terrain-source
registry :mod:`mavsim.terrain.sources` (which loads no graph library) and itself; what
needs a built terrain is :mod:`mavsim.feasibility`, above the engines.

- :mod:`.spec`: the dataclasses, one field per key, with docs and constraints.
- :mod:`.schema`: the dotted keys read from them, and how allowed values are described.
- :mod:`.presets`: the defaults a ``model`` changes.
- :mod:`.validate`: the key-by-key check of a document; :mod:`.overrides`: ``KEY=VALUE``.
- :mod:`.paths`: terrain paths; :mod:`.checks`: checks across keys.
- :mod:`.load`: file or mapping -> :class:`Scenario`, and back.
- :mod:`.grid`: the list-and-range syntax of a ``sweep:`` entry (and of a grid item).
- :mod:`.sweep`: a sweep's grid checked against the scenario, value by value.
- :mod:`.docs`: the ``docs/scenarios.md`` reference (``python -m mavsim.scenario``).
"""

from __future__ import annotations

from mavsim.scenario.docs import main, schema_markdown
from mavsim.scenario.load import (
    MAX_FILE_BYTES,
    load_scenario,
    replace_dotted,
    scenario_from_dict,
    scenario_hash,
    scenario_to_dict,
)
from mavsim.scenario.paths import infer_terrain_spec, is_local_terrain
from mavsim.scenario.presets import JAVA_PRESET, JAVA_PRESET_BY_TERRAIN, PRESETS
from mavsim.scenario.schema import SECTIONS, KeyInfo, schema
from mavsim.scenario.spec import (
    BlackoutSpec,
    ByzantineSpec,
    DecisionSpec,
    EnergySpec,
    ErrorsSpec,
    FaultsSpec,
    LandmarkSpec,
    MissionSpec,
    RadioSpec,
    RunSpec,
    Scenario,
    SwarmSpec,
    TerrainSpec,
)

__all__ = [
    "JAVA_PRESET",
    "JAVA_PRESET_BY_TERRAIN",
    "MAX_FILE_BYTES",
    "PRESETS",
    "SECTIONS",
    "BlackoutSpec",
    "ByzantineSpec",
    "DecisionSpec",
    "EnergySpec",
    "ErrorsSpec",
    "FaultsSpec",
    "KeyInfo",
    "LandmarkSpec",
    "MissionSpec",
    "RadioSpec",
    "RunSpec",
    "Scenario",
    "SwarmSpec",
    "TerrainSpec",
    "infer_terrain_spec",
    "is_local_terrain",
    "load_scenario",
    "main",
    "replace_dotted",
    "scenario_from_dict",
    "scenario_hash",
    "scenario_to_dict",
    "schema",
    "schema_markdown",
]
