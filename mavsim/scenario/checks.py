"""Checks across keys: terrain sources, landmark and mission modes, grid memory."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mavsim.errors import InputError, Problem
from mavsim.limits import check_memory
from mavsim.scenario.paths import _stat_kind
from mavsim.scenario.schema import _show

#: Bytes per grid node of the street graph itself (networkx dicts, positions, edges).
_NODE_BYTES = 1500


def check_grid_memory(values: Mapping[str, Any]) -> None:
    """Refuse a grid terrain whose landmark tables would not fit in memory.

    The landmark graph and the street distances between landmarks take one row of
    8-byte distances per landmark over every street node (docs/model.md 3.1): about
    ``8 L N`` bytes for ``L`` landmarks on ``N`` nodes, plus the graph itself.

    Parameters
    ----------
    values : mapping
        Resolved dotted keys (``terrain.rows``, ``terrain.cols``, ``landmarks.*``).

    Raises
    ------
    InputError
        With the estimate, the limit and what to lower.
    """
    rows, cols = int(values["terrain.rows"]), int(values["terrain.cols"])
    nodes = rows * cols
    select = values["landmarks.select"]
    if select == "random":
        marks = math.ceil(float(values["landmarks.fraction"]) * nodes)
        which = f"{float(values['landmarks.fraction']):.0%} of the nodes as landmarks"
    elif select == "ids":
        marks = min(len(values["landmarks.ids"]), nodes)
        which = f"{marks} landmarks"
    else:
        marks = nodes
        which = f"{select} landmarks" if select != "all" else "all nodes as landmarks"
    needed = 8.0 * marks * nodes + _NODE_BYTES * nodes
    check_memory(
        needed,
        f"a {rows} x {cols} grid with {which}",
        "lower terrain.rows or terrain.cols, or select fewer landmarks "
        "(landmarks.select: random with a small landmarks.fraction)",
    )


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

    kind = values["terrain.kind"]
    sources = [k for k in ("place", "bbox", "point", "file") if values[f"terrain.{k}"] is not None]
    if not sound("terrain.kind", "terrain.place", "terrain.bbox", "terrain.point"):
        pass
    elif kind == "osm":
        if not sources:
            at(
                "terrain",
                "an osm terrain needs exactly one of place, bbox, point or file; none is set",
                "terrain.kind",
            )
        elif len(sources) > 1:
            at(
                f"terrain.{sources[1]}",
                f"an osm terrain needs exactly one of place, "
                f"bbox, point or file; got {', '.join(sources)}",
                "terrain.kind",
            )
    elif kind in ("graphml", "legacy"):
        if values["terrain.file"] is None and sound("terrain.file"):
            what = (
                "a .graphml file"
                if kind == "graphml"
                else ("a folder with vertices.txt and edges.txt")
            )
            at(
                "terrain.file",
                f"a {kind} terrain needs terrain.file ({what})",
                "terrain.kind",
                "terrain",
            )
        for k in ("place", "bbox", "point"):
            if values[f"terrain.{k}"] is not None:
                at(f"terrain.{k}", f"not used by a {kind} terrain; allowed: terrain.file")
    else:  # grid
        for k in sources:
            at(
                f"terrain.{k}",
                "not used by a grid terrain (set terrain.kind to osm, "
                "graphml or legacy to load a map)",
            )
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
    file = values["terrain.file"]
    if file is not None and kind != "grid" and sound("terrain.kind"):
        p = Path(file)
        what = _stat_kind(p)
        if what not in ("dir", "file", "missing", "other"):
            at("terrain.file", f"cannot read {_show(file)}: {what}")
        elif kind == "legacy":
            if what != "dir":
                at(
                    "terrain.file",
                    f"no such folder: {file}; a legacy terrain is a folder "
                    "with vertices.txt and edges.txt",
                )
            else:
                missing = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) != "file"]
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

    if kind == "grid" and sound("terrain.rows", "terrain.cols", "landmarks"):
        try:
            check_grid_memory(values)
        except InputError as exc:
            at("terrain.rows", str(exc), "terrain.cols", "terrain")

    select = values["landmarks.select"]
    if select == "ids" and not values["landmarks.ids"] and sound("landmarks.ids"):
        at(
            "landmarks.ids",
            "landmarks.select is ids but no ids are listed; allowed: a non-empty list of node ids",
            "landmarks.select",
            "landmarks",
        )
    if select == "file" and kind in ("grid", "osm") and sound("terrain.kind"):
        at(
            "landmarks.select",
            f"select: file needs a terrain whose file marks landmarks "
            f"(legacy or graphml), not {kind}; allowed here: all, intersections, random, "
            "ids, tags",
            "landmarks",
        )
    if select == "tags" and kind == "grid" and sound("terrain.kind"):
        at(
            "landmarks.select",
            "a grid terrain has no OSM tags; allowed here: all, intersections, random, ids",
            "landmarks",
        )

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
    return problems
