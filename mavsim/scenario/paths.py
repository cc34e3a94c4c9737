"""Terrain paths: the kind of a ``--terrain`` path, and ``terrain.file`` made absolute."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

from mavsim.errors import InputError, Problem
from mavsim.scenario.schema import _show


def _stat_kind(p: Path) -> str:
    """``"dir"``, ``"file"``, ``"other"``, ``"missing"`` or why the path cannot be read."""
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError) as exc:
        return getattr(exc, "strerror", None) or str(exc)
    if stat.S_ISDIR(mode):
        return "dir"
    return "file" if stat.S_ISREG(mode) else "other"


def infer_terrain_spec(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The terrain section for ``--terrain PATH``, inferring the kind from the path.

    Parameters
    ----------
    path : str or path-like
        ``.osm``, ``.osm.bz2`` or ``.xml``: an OSM XML file; ``.graphml``: a GraphML
        file; a folder with ``vertices.txt`` and ``edges.txt``: a legacy terrain.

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
        raise InputError(f"--terrain {path}: no such file or folder")
    if what == "other":
        raise InputError(
            f"--terrain {path}: not a regular file (a device, FIFO or socket); give a terrain "
            "file or folder"
        )
    if what not in ("dir", "file"):
        raise InputError(f"--terrain {path}: cannot read it ({what})")
    if what == "dir":
        odd = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) == "other"]
        if odd:
            raise InputError(
                f"--terrain {path}: {', '.join(odd)} is not a regular file (a device, FIFO "
                "or socket)"
            )
        missing = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) != "file"]
        if missing:
            raise InputError(
                f"--terrain {path}: a folder must hold the legacy files "
                f"vertices.txt and edges.txt; missing: {', '.join(missing)}"
            )
        return {"kind": "legacy", "file": absolute}
    name = p.name.lower()
    if name.endswith((".osm", ".osm.bz2", ".xml")):
        return {"kind": "osm", "file": absolute}
    if name.endswith(".graphml"):
        return {"kind": "graphml", "file": absolute}
    raise InputError(
        f"--terrain {path}: cannot tell the terrain kind from the name; "
        "allowed: a .osm, .osm.bz2 or .xml file (OpenStreetMap XML), a "
        ".graphml file, or a folder with vertices.txt and edges.txt"
    )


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
