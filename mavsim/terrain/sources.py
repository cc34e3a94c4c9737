"""The registry of terrain sources: the values of ``terrain.kind``.

Each source is one module of this package defining a :class:`~mavsim.terrain.source.
TerrainSource` named ``SOURCE`` (its loader, its scenario checks, whether it is local and
how it claims a ``--terrain`` path). The scenario schema allows exactly the keys of
:data:`SOURCES`, and :func:`mavsim.terrain.load_terrain` dispatches through it. Importing
this module loads no graph library: a source imports networkx, numpy or osmnx inside its
loader. Adding a source is one new module and one line here.
"""

from __future__ import annotations

from pathlib import Path

from mavsim.errors import InputError
from mavsim.terrain import graphml, grid, legacy, osm
from mavsim.terrain.source import TerrainSource, stat_kind

__all__ = ["SOURCES", "TERRAIN_KINDS", "claim_path", "get_source"]

#: ``terrain.kind`` -> its source, in documentation order.
SOURCES: dict[str, TerrainSource] = {
    s.name: s for s in (grid.SOURCE, osm.SOURCE, graphml.SOURCE, legacy.SOURCE)
}

#: The allowed values of ``terrain.kind``.
TERRAIN_KINDS: tuple[str, ...] = tuple(SOURCES)


def get_source(kind: str) -> TerrainSource:
    """The source of ``terrain.kind`` ``kind``.

    Raises
    ------
    InputError
        For a kind without a source, naming the allowed ones.
    """
    try:
        return SOURCES[kind]
    except (KeyError, TypeError):
        raise InputError(
            f"terrain.kind: unknown kind {kind!r}; allowed: {', '.join(TERRAIN_KINDS)}"
        ) from None


def _paths_text() -> str:
    texts = [s.path_text for s in SOURCES.values() if s.path_kind is not None]
    return ", ".join(texts[:-1]) + ", or " + texts[-1] if len(texts) > 1 else "".join(texts)


def claim_path(path: Path, what: str) -> TerrainSource:
    """The source that claims an existing ``--terrain`` path.

    Parameters
    ----------
    path : Path
        The path, as given.
    what : str
        Its :func:`~mavsim.terrain.source.stat_kind`: ``"dir"`` or ``"file"``.

    Raises
    ------
    InputError
        Why no source claims it (without the path: the caller names it).
    """
    for source in SOURCES.values():
        if source.claims(path, what):
            return source
    if what == "dir":
        folders = [s for s in SOURCES.values() if s.path_kind == "folder"]
        for source in folders[:1]:
            odd = [n for n in source.folder_files if stat_kind(path / n) == "other"]
            if odd:
                raise InputError(
                    f"{', '.join(odd)} is not a regular file (a device, FIFO or socket)"
                )
            missing = [n for n in source.folder_files if stat_kind(path / n) != "file"]
            raise InputError(
                f"a folder must hold the {source.name} files "
                f"{' and '.join(source.folder_files)}; missing: {', '.join(missing)}"
            )
    raise InputError(f"cannot tell the terrain kind from the name; allowed: {_paths_text()}")
