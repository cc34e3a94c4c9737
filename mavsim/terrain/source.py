"""What a terrain source is: :class:`TerrainSource`, and helpers its checks share.

A source module (``grid``, ``osm``, ``graphml``, ``legacy``) defines one ``SOURCE`` and
imports nothing heavy at import time (networkx, numpy and osmnx load inside its loader),
so the scenario schema can take the allowed kinds and the per-source checks from
:mod:`mavsim.terrain.sources` without building anything.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mavsim.scenario import TerrainSpec
    from mavsim.terrain import Terrain

__all__ = [
    "WHERE_KEYS",
    "At",
    "Sound",
    "TerrainSource",
    "check_file_keys",
    "keys_set",
    "no_check",
    "stat_kind",
]

#: ``at(key, message, *fallback_keys)``: report a problem at the first key that has a
#: position in the file.
At = Callable[..., None]

#: ``sound(*keys)``: none of these keys already has a problem (a bad value fell back to
#: its default, and a check on it would mislead).
Sound = Callable[..., bool]

#: A source check: (resolved dotted keys, at, sound) -> None; it reports through ``at``.
Check = Callable[[Mapping[str, Any], At, Sound], None]

#: The ``terrain.*`` keys that say where a map comes from.
WHERE_KEYS: tuple[str, ...] = ("place", "bbox", "point", "file")


def no_check(values: Mapping[str, Any], at: At, sound: Sound) -> None:
    """A source without checks of its own."""


@dataclass(frozen=True)
class TerrainSource:
    """One value of ``terrain.kind``: how to load it, check it and recognise its paths.

    Attributes
    ----------
    name : str
        The ``terrain.kind`` value.
    load : callable
        ``TerrainSpec -> Terrain``; imports its heavy libraries itself.
    is_local : callable
        ``TerrainSpec -> bool``: whether it builds without the network (``mavsim
        validate`` builds only local terrains).
    check_keys : callable
        Which ``terrain.*`` keys the source needs or refuses (:data:`Check`).
    check_data : callable
        Checks of what the keys describe beyond the file itself, e.g. a grid's memory.
    path_kind : str or None
        ``"file"`` or ``"folder"``: what ``terrain.file`` (and a ``--terrain`` path) is;
        None if the source reads no file.
    suffixes : tuple of str
        Lower-case name endings by which a file path is claimed.
    folder_files : tuple of str
        The files a folder must hold to be claimed.
    path_text : str
        What its path is, for messages: ``"a .graphml file"``.
    marks_landmarks : bool
        Its files can mark landmarks (``landmarks.select: file``).
    has_tags : bool
        Its nodes may carry OSM tags (``landmarks.select: tags``).
    """

    name: str
    load: Callable[[TerrainSpec], Terrain]
    is_local: Callable[[TerrainSpec], bool]
    check_keys: Check = no_check
    check_data: Check = no_check
    path_kind: str | None = None
    suffixes: tuple[str, ...] = ()
    folder_files: tuple[str, ...] = ()
    path_text: str = ""
    marks_landmarks: bool = False
    has_tags: bool = True

    def claims(self, path: Path, what: str) -> bool:
        """Whether a ``--terrain`` path of this :func:`stat_kind` is of this source."""
        if self.path_kind == "file" and what == "file":
            return path.name.lower().endswith(self.suffixes)
        if self.path_kind == "folder" and what == "dir":
            return all(stat_kind(path / n) == "file" for n in self.folder_files)
        return False


def stat_kind(p: Path) -> str:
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


def keys_set(values: Mapping[str, Any]) -> list[str]:
    """The :data:`WHERE_KEYS` that are set, in order."""
    return [k for k in WHERE_KEYS if values[f"terrain.{k}"] is not None]


def check_file_keys(kind: str, what: str) -> Check:
    """The key check of a source read from ``terrain.file`` alone (``what`` it is)."""

    def check(values: Mapping[str, Any], at: At, sound: Sound) -> None:
        if values["terrain.file"] is None and sound("terrain.file"):
            at(
                "terrain.file",
                f"a {kind} terrain needs terrain.file ({what})",
                "terrain.kind",
                "terrain",
            )
        for k in WHERE_KEYS[:-1]:
            if values[f"terrain.{k}"] is not None:
                at(f"terrain.{k}", f"not used by a {kind} terrain; allowed: terrain.file")

    return check
