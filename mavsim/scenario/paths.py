"""Terrain paths: the kind of a terrain path, and ``terrain.file`` made absolute."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from mavsim.errors import InputError, Problem
from mavsim.scenario.schema import _show
from mavsim.scenario.spec import TerrainSpec
from mavsim.terrain.source import stat_kind as _stat_kind
from mavsim.terrain.sources import claim_path, get_source


def infer_terrain_spec(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The terrain section for a terrain path, inferring the kind from the path.

    Parameters
    ----------
    path : str or path-like
        A path that a source of :mod:`mavsim.terrain.sources` claims: ``.osm``,
        ``.osm.bz2`` or ``.xml``: an OSM XML file; ``.graphml``: a GraphML file; a
        folder with ``vertices.txt`` and ``edges.txt``: a legacy terrain.

    Returns
    -------
    dict
        ``{"kind": ..., "file": <absolute path>}``.

    Raises
    ------
    InputError
        If the path does not exist or its kind cannot be inferred.
    """
    try:
        p = Path(path).expanduser()
        what = _stat_kind(p)
        absolute = str(p.resolve()) if what in ("dir", "file") else ""
    except (OSError, ValueError, RuntimeError) as exc:
        what = str(exc)
    if what == "missing":
        raise InputError(f"{path}: no such file or folder")
    if what == "other":
        raise InputError(
            f"{path}: not a regular file (a device, FIFO or socket); give a terrain file or folder"
        )
    if what not in ("dir", "file"):
        raise InputError(f"{path}: cannot read it ({what})")
    try:
        source = claim_path(p, what)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    return {"kind": source.name, "file": absolute}


def _resolve_terrain_file(
    explicit: dict[str, Any],
    base_dir: Path,
    where: dict[str, tuple[str, int | None, int | None]],
    problems: list[Problem],
) -> None:
    """Make ``terrain.file`` absolute (relative to ``base_dir``), or report why not."""
    file = explicit.get("terrain.file")
    if not isinstance(file, str):
        return
    reason = None
    if not file.strip():
        reason = "an empty path"
    elif "\0" in file:
        reason = "a path with a NUL character"
    else:
        try:
            p = Path(file).expanduser()
            if not p.is_absolute():
                p = base_dir / p
            explicit["terrain.file"] = str(p.resolve())
        except (OSError, ValueError, RuntimeError) as exc:
            reason = f"a path that cannot be resolved ({exc})"
    if reason is not None:
        del explicit["terrain.file"]
        f, line, col = where.get("terrain.file", (str(base_dir), None, None))
        problems.append(
            Problem(
                f,
                line,
                col,
                "terrain.file",
                f"{_show(file)} is {reason}; allowed: the path of a terrain file or folder",
            )
        )


def is_local_terrain(spec: TerrainSpec) -> bool:
    """True if the terrain can be built without the network (grid or a local file)."""
    return get_source(spec.kind).is_local(spec)
