"""Model presets: the defaults a ``model`` changes, applied before the explicit keys."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from mavsim.scenario.schema import schema

#: Defaults that the ``mavsim-java`` preset changes (dotted key -> value). Keys the file
#: sets explicitly win over these.
JAVA_PRESET: dict[str, Any] = {
    "mission.kind": "tour",
    "mission.segments": None,
    "mission.flight": "streets",
    "swarm.speed_mps": 5.0,
    "errors.alternatives": "neighbours",
    "errors.advice_scope": "per_mav",
    "decision.rule": "plurality",
    "decision.tie_break": "random",
    "decision.on_error": "reroute",
    "radio.model": "ideal",
    "energy.model": "legacy_quadratic",
}

#: Defaults that the ``mavsim-java`` preset changes on some terrain kinds only: the
#: original drew 25% of grid nodes as landmarks per run and used the flags of its files.
JAVA_PRESET_BY_TERRAIN: dict[str, dict[str, Any]] = {
    "grid": {
        "landmarks.select": "random",
        "landmarks.fraction": 0.25,
        "landmarks.per_replication": True,
    },
    "legacy": {"landmarks.select": "file"},
}


def _legacy_marks_landmarks(folder: Any) -> bool:
    """Whether a legacy ``vertices.txt`` flags any landmark (a name with the ``l`` prefix).

    Unknown when the file cannot be read: then True, and the file checks say why.
    """
    if not isinstance(folder, str):
        return True
    try:
        with open(Path(folder) / "vertices.txt", "rb") as fh:
            return any(line.lstrip().startswith(b"l") for line in fh)
    except (OSError, ValueError):
        return True


def java_preset(explicit: Mapping[str, Any], defaults: Mapping[str, Any]) -> dict[str, Any]:
    """The defaults of the ``mavsim-java`` model, which depend on the terrain kind.

    Parameters
    ----------
    explicit : mapping
        The dotted keys the file and the overrides set.
    defaults : mapping
        The schema's defaults.

    Returns
    -------
    dict
        Dotted key -> the preset's default.
    """
    kind = explicit.get("terrain.kind", defaults["terrain.kind"])
    # the original's HashMap tie order needs its vertex lines, which every legacy
    # folder carries (its grids included): docs/compat.md
    legacy_ties = {"decision.tie_break": "legacy_hash"} if kind == "legacy" else {}
    if kind == "legacy" and not _legacy_marks_landmarks(explicit.get("terrain.file")):
        kind = "grid"  # the original's grid files mark none: it drew them like grids
    return {**JAVA_PRESET, **JAVA_PRESET_BY_TERRAIN.get(kind, {}), **legacy_ties}


#: A preset: (the explicit keys, the schema's defaults) -> the defaults it changes.
Preset = Callable[[Mapping[str, Any], Mapping[str, Any]], dict[str, Any]]

#: The presets of the models that change defaults, keyed by ``model`` (a model without
#: an entry keeps the schema's defaults). Every key is one of :data:`mavsim.names.MODELS`.
PRESETS: dict[str, Preset] = {"mavsim-java": java_preset}


def _resolve(explicit: dict[str, Any]) -> dict[str, Any]:
    """Defaults, then the model's preset, then the explicit values."""
    values = {k: info.default for k, info in schema().items()}
    preset = PRESETS.get(explicit.get("model", values["model"]))
    if preset is not None:
        values.update(preset(explicit, values))
    values.update({k: v for k, v in explicit.items() if k != "sweep"})
    values["sweep"] = dict(explicit.get("sweep", {}))
    return values
