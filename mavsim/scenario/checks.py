"""Checks across keys: terrain sources, landmark and mission modes, grid memory, model keys."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mavsim.errors import Problem
from mavsim.scenario.schema import _show
from mavsim.scenario.spec import ErrorDist, PerMavErrors
from mavsim.terrain.source import At, Sound, TerrainSource, stat_kind
from mavsim.terrain.sources import SOURCES


def _cross_checks(
    values: dict[str, Any],
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
    default_file: str,
    bad_keys: frozenset[str] = frozenset(),
) -> list[Problem]:
    """Checks that involve more than one key.

    A check is skipped when one of its keys already has a problem (``bad_keys``): its
    value fell back to the default, which would give misleading follow-up problems.
    """
    problems: list[Problem] = []

    def sound(*keys: str) -> bool:
        return not any(
            b == k or k.startswith(b + ".") or b.startswith((k + "[", k + "."))
            for b in bad_keys
            for k in keys
        )

    def at(key: str, message: str, *fallbacks: str) -> None:
        for k in (key, *fallbacks):
            if k in where:
                f, line, col = where[k]
                problems.append(Problem(f, line, col, key, message))
                return
        problems.append(Problem(default_file, None, None, key, message))

    source = SOURCES.get(values["terrain.kind"], SOURCES["grid"])  # bad kinds fell back
    _terrain_checks(values, source, at, sound)
    _landmark_checks(values, source, at, sound)
    _mission_checks(values, at, sound)
    _model_checks(values, at, sound)
    _radio_energy_checks(values, at, sound)
    for key in ("errors.recognition", "errors.advice"):
        _unequal_checks(values, key, at, sound)
    return problems


def _terrain_checks(
    values: Mapping[str, Any], source: TerrainSource, at: At, sound: Sound
) -> None:
    """The terrain source's own checks, then the coordinates and the file."""
    if sound("terrain.kind", "terrain.place", "terrain.bbox", "terrain.point"):
        source.check_keys(values, at, sound)
    bbox = values["terrain.bbox"]
    if bbox is not None:
        west, south, east, north = bbox
        bad = []
        if not (-180 <= west <= 180 and -180 <= east <= 180):
            bad.append("longitudes must be in [-180, 180]")
        if not (-90 <= south <= 90 and -90 <= north <= 90):
            bad.append("latitudes must be in [-90, 90]")
        if not west < east:
            bad.append("west must be less than east")
        if not south < north:
            bad.append("south must be less than north")
        if bad:
            at(
                "terrain.bbox",
                f"bad bounding box [{west:g}, {south:g}, {east:g}, "
                f"{north:g}]: {'; '.join(bad)}; allowed: [west, south, east, north] in "
                "degrees",
            )
    point = values["terrain.point"]
    if point is not None:
        lat, lon = point
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            at(
                "terrain.point",
                f"bad point [{lat:g}, {lon:g}]; allowed: [lat, lon] with "
                "lat in [-90, 90] and lon in [-180, 180]",
            )
    if values["terrain.file"] is not None and source.path_kind and sound("terrain.kind"):
        _check_file(values["terrain.file"], source, at)
    source.check_data(values, at, sound)


def _landmark_checks(
    values: Mapping[str, Any], source: TerrainSource, at: At, sound: Sound
) -> None:
    """Landmark modes that need something of the terrain or of other keys."""
    kind = source.name
    select = values["landmarks.select"]
    if select == "ids" and not values["landmarks.ids"] and sound("landmarks.ids"):
        at(
            "landmarks.ids",
            "landmarks.select is ids but no ids are listed; allowed: a non-empty list of node ids",
            "landmarks.select",
            "landmarks",
        )
    if select == "file" and not source.marks_landmarks and sound("terrain.kind"):
        marking = [s.name for s in SOURCES.values() if s.marks_landmarks]
        at(
            "landmarks.select",
            f"select: file needs a terrain whose file marks landmarks "
            f"({' or '.join(marking)}), not {kind}; allowed here: all, intersections, "
            "random, ids, tags",
            "landmarks",
        )
    if select == "tags" and not source.has_tags and sound("terrain.kind"):
        at(
            "landmarks.select",
            f"a {kind} terrain has no OSM tags; allowed here: all, intersections, random, ids",
            "landmarks",
        )


def _mission_checks(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    """Mission kinds that need other mission keys."""
    mkind = values["mission.kind"]
    if mkind == "explicit" and len(values["mission.landmarks"]) < 2 and sound("mission.landmarks"):
        at(
            "mission.landmarks",
            f"an explicit mission needs at least 2 landmarks, got "
            f"{len(values['mission.landmarks'])}",
            "mission.kind",
            "mission",
        )
    if mkind == "path" and values["mission.segments"] is None and sound("mission.kind"):
        at(
            "mission.segments",
            "a path mission needs a number of segments; allowed: an integer >= 1",
            "mission.kind",
            "mission",
        )


def _check_file(file: str, source: TerrainSource, at: At) -> None:
    """``terrain.file`` is what ``source`` reads: a readable file, or a folder of files."""
    kind = source.name
    p = Path(file)
    what = stat_kind(p)
    if what not in ("dir", "file", "missing", "other"):
        at("terrain.file", f"cannot read {_show(file)}: {what}")
    elif source.path_kind == "folder":
        if what != "dir":
            at(
                "terrain.file",
                f"no such folder: {file}; a {kind} terrain is a folder "
                f"with {' and '.join(source.folder_files)}",
            )
        else:
            missing = [n for n in source.folder_files if stat_kind(p / n) != "file"]
            if missing:
                at("terrain.file", f"the folder {file} has no {', '.join(missing)}")
    elif what == "dir":
        at("terrain.file", f"{file} is a folder; a {kind} terrain needs a file")
    elif what == "other":
        at(
            "terrain.file",
            f"{file} is not a regular file (a device, FIFO or socket); give a {kind} file",
        )
    elif what != "file":
        at("terrain.file", f"no such file: {file}")
    elif not os.access(p, os.R_OK):
        at("terrain.file", f"cannot read {file} (permission denied)")


def _model_checks(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    """Keys that only the ``paper`` model simulates."""
    rho = values["errors.correlation"]
    if values["model"] != "paper" and rho > 0 and sound("model", "errors.correlation"):
        at(
            "errors.correlation",
            f"correlated errors are simulated by model paper only, got {rho:g} with model "
            f"{values['model']}; allowed: 0",
            "model",
        )
    f = values["swarm.byzantine"]
    if values["model"] != "paper" and f > 0 and sound("model", "swarm.byzantine"):
        at(
            "swarm.byzantine",
            f"Byzantine MAVs are simulated by model paper only, got {f} with model "
            f"{values['model']}; allowed: 0",
            "model",
        )
    m = values["swarm.size"]
    if f > m and sound("swarm.byzantine", "swarm.size"):
        at(
            "swarm.byzantine",
            f"{f} Byzantine MAVs in a swarm of {m}; allowed: an integer in [0, swarm.size]",
            "swarm.size",
            "swarm",
        )


def _radio_energy_checks(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    """``energy.radio``: a preset or explicit costs, not both; the model that counts them."""
    preset = values["energy.radio.preset"]
    for key in ("energy.radio.send_j", "energy.radio.receive_j"):
        if preset is not None and values[key] != 0 and sound(key, "energy.radio.preset"):
            at(
                key,
                f"{values[key]:g} J with energy.radio.preset {preset}, which sets it; allowed: "
                "0 with a preset, or energy.radio.preset null",
                "energy.radio.preset",
            )
    size = values["energy.radio.message_bytes"]
    if preset == "cc2420" and size > 127 and sound("energy.radio.message_bytes"):
        at(
            "energy.radio.message_bytes",
            f"{size} bytes with energy.radio.preset cc2420; allowed: at most 127 (the "
            "802.15.4 frame)",
            "energy.radio.preset",
        )
    set_keys = [
        k
        for k in ("energy.radio.preset", "energy.radio.send_j", "energy.radio.receive_j")
        if values[k] not in (None, 0)
    ]
    if set_keys and values["model"] != "paper" and sound("model", *set_keys):
        at(
            set_keys[0],
            f"radio energy is counted by model paper only (model {values['model']} has no "
            "per-MAV messages and counts energy in W·m); allowed: energy.radio.preset null, "
            "energy.radio.send_j and energy.radio.receive_j 0",
            "model",
        )


def _unequal_checks(values: Mapping[str, Any], key: str, at: At, sound: Sound) -> None:
    """A per-MAV list or a distribution at `key`: the settings it is defined with.

    A list is one value per MAV, so it needs a fixed ``swarm.size`` of its length; a
    distribution serves any size. Either is simulated by the ``paper`` model only, and not
    together with ``errors.correlation`` (which draws one common error probability per
    decision around the mean), ``swarm.byzantine`` or, for advice, a shared sign.
    """
    value = values[key]
    if not isinstance(value, PerMavErrors | ErrorDist) or not sound(key):
        return
    what = "a per-MAV list" if isinstance(value, PerMavErrors) else "a distribution"
    if values["model"] != "paper" and sound("model"):
        at(
            key,
            f"{what} of error probabilities is simulated by model paper only, not "
            f"{values['model']}; allowed here: a number in [0, 1]",
            "model",
        )
        return
    m = values["swarm.size"]
    if isinstance(value, PerMavErrors):
        if "swarm.size" in values["sweep"]:
            at(
                key,
                f"a list of {len(value)} per-MAV values needs a fixed swarm.size, but "
                "sweep.swarm.size sweeps it; allowed: a number or a distribution "
                "({dist: beta, mean: M, sd: S}), which serve any swarm.size",
                "sweep",
            )
        elif len(value) != m and sound("swarm.size"):
            at(
                key,
                f"a list of {len(value)} values for a swarm of {m} MAVs (swarm.size); "
                "allowed: exactly swarm.size values, one per MAV",
                "swarm.size",
            )
    others = (
        ("errors.correlation", values["errors.correlation"] > 0, "correlated errors"),
        ("swarm.byzantine", values["swarm.byzantine"] > 0, "Byzantine MAVs"),
        (
            "errors.advice_scope",
            key == "errors.advice" and values["errors.advice_scope"] == "shared",
            "a shared sign, which every MAV reads alike",
        ),
    )
    for other, clash, name in others:
        if clash and sound(other):
            at(
                key,
                f"{what} of error probabilities with {name} ({other}) has no defined "
                f"semantics or closed form; allowed: a number in [0, 1] with {other} set, "
                f"or {other} left at its default",
                other,
            )
