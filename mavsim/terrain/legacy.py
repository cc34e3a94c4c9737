"""The Java MAVSIM map files: a folder with ``vertices.txt`` and ``edges.txt``.

``vertices.txt`` holds ``name x y`` per line; a leading ``l`` on the name (``ln1249n``)
marks a landmark and is not part of the name (``n1249n``) that ``edges.txt`` uses. ``x y``
are display coordinates normalised to [0, 2.5] per axis, not metres. ``edges.txt`` holds
``from to weight``, undirected, ``weight`` the straight-line distance in metres; grid files
list each edge in both directions (kept once here).

Positions are rescaled to metres with one scale per axis, fitted by least squares to the
edge weights: ``weight^2 = (sx dx)^2 + (sy dy)^2`` is linear in ``sx^2`` and ``sy^2``. On the
grid files the fit is exact. Each node keeps its 0-based line index in ``vertices.txt`` as
the ``line`` attribute, since the original tool's tie order depends on it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.errors import TerrainError
from mavsim.terrain import Terrain, regular_file
from mavsim.terrain.source import TerrainSource, check_file_keys

if TYPE_CHECKING:
    import numpy as np

    from mavsim.scenario import TerrainSpec

__all__ = ["SOURCE", "fit_axis_scales", "load_legacy"]


def _read_lines(path: Path) -> list[tuple[int, list[str]]]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise TerrainError(f"cannot read {path}: {exc.strerror or exc}") from None
    return [(i + 1, line.split()) for i, line in enumerate(text.splitlines()) if line.strip()]


def fit_axis_scales(dx: np.ndarray, dy: np.ndarray, weight_m: np.ndarray) -> tuple[float, float]:
    """Per-axis scales ``(sx, sy)`` with ``weight^2 ~ (sx dx)^2 + (sy dy)^2`` (least squares).

    Parameters
    ----------
    dx, dy : numpy.ndarray
        Coordinate differences of the edges' endpoints (display units).
    weight_m : numpy.ndarray
        The edges' lengths (m).

    Returns
    -------
    tuple of float
        Metres per display unit along x and y.
    """
    import numpy as np

    a = np.column_stack([np.square(dx), np.square(dy)])
    b = np.square(weight_m)
    (cx, cy), *_ = np.linalg.lstsq(a, b, rcond=None)
    if not (cx > 0 and cy > 0):
        raise TerrainError(
            "legacy terrain: cannot fit positive axis scales to the edge "
            f"weights (got sx^2={cx:.4g}, sy^2={cy:.4g})"
        )
    return math.sqrt(cx), math.sqrt(cy)


def _read_vertices(vpath: Path, g: Any) -> tuple[set[str], dict[str, tuple[float, float]]]:
    """Add ``vertices.txt``'s nodes to `g`; the marked landmarks and the raw positions."""
    flags: set[str] = set()
    raw: dict[str, tuple[float, float]] = {}
    for line_no, parts in _read_lines(vpath):
        if len(parts) != 3:
            raise TerrainError(f"{vpath}:{line_no}: expected 'name x y', got {' '.join(parts)!r}")
        name = parts[0]
        if name.startswith("l"):
            name = name[1:]
            flags.add(name)
        try:
            raw[name] = (float(parts[1]), float(parts[2]))
        except ValueError:
            raise TerrainError(
                f"{vpath}:{line_no}: coordinates are not numbers: {' '.join(parts[1:])!r}"
            ) from None
        if not all(math.isfinite(c) for c in raw[name]):
            raise TerrainError(
                f"{vpath}:{line_no}: coordinates must be finite numbers, got "
                f"{' '.join(parts[1:])!r}"
            )
        if name in g:
            raise TerrainError(f"{vpath}:{line_no}: vertex {name!r} listed twice")
        g.add_node(name, line=len(g))
    return flags, raw


def _read_edges(epath: Path, g: Any) -> int:
    """Add ``edges.txt``'s edges to `g`; how many were listed twice."""
    duplicates = 0
    for line_no, parts in _read_lines(epath):
        if len(parts) != 3:
            raise TerrainError(
                f"{epath}:{line_no}: expected 'from to weight', got {' '.join(parts)!r}"
            )
        u, v = parts[0].removeprefix("l"), parts[1].removeprefix("l")
        for n in (u, v):
            if n not in g:
                raise TerrainError(f"{epath}:{line_no}: vertex {n!r} is not in vertices.txt")
        try:
            w = float(parts[2])
        except ValueError:
            raise TerrainError(
                f"{epath}:{line_no}: weight is not a number: {parts[2]!r}"
            ) from None
        if not (w > 0 and math.isfinite(w)):
            raise TerrainError(
                f"{epath}:{line_no}: weight must be a positive length in metres, got {parts[2]!r}"
            )
        if u == v:
            raise TerrainError(f"{epath}:{line_no}: self-loop at {u!r}")
        if g.has_edge(u, v):
            duplicates += 1
            continue
        g.add_edge(u, v, length_m=w)
    return duplicates


def load_legacy(folder: str | Path) -> Terrain:
    """Read a Java MAVSIM map folder.

    Parameters
    ----------
    folder : str or Path
        A folder with ``vertices.txt`` and ``edges.txt``.

    Returns
    -------
    Terrain
        Node ids without the ``l`` prefix; landmarks in ``landmark_flags``; ``x``, ``y``
        in metres; ``length_m`` the file's weights; node attribute ``line``.

    Raises
    ------
    TerrainError
        Missing files, unreadable lines, edges naming unknown vertices.
    """
    import networkx as nx
    import numpy as np

    root = Path(folder)
    vpath, epath = root / "vertices.txt", root / "edges.txt"
    for p in (vpath, epath):
        if not p.exists():
            raise TerrainError(
                f"legacy terrain: {p} not found (a legacy terrain is a folder "
                "with vertices.txt and edges.txt)"
            )
        regular_file(p, "legacy text file")
    g = nx.Graph()
    flags, raw = _read_vertices(vpath, g)
    duplicates = _read_edges(epath, g)
    if g.number_of_edges() == 0:
        raise TerrainError(f"legacy terrain {root}: edges.txt has no edges")
    edges = list(g.edges(data="length_m"))
    dx = np.array([raw[u][0] - raw[v][0] for u, v, _ in edges])
    dy = np.array([raw[u][1] - raw[v][1] for u, v, _ in edges])
    weight = np.array([w for _, _, w in edges], dtype=float)
    sx, sy = fit_axis_scales(dx, dy, weight)
    for n, (x, y) in raw.items():
        g.nodes[n]["x"] = x * sx
        g.nodes[n]["y"] = y * sy
    fitted = np.hypot(dx * sx, dy * sy)
    rel = float(np.sqrt(np.mean(np.square(fitted - weight))) / np.mean(weight))
    notes = [
        f"legacy map {root.name}: {g.number_of_nodes()} vertices, "
        f"{g.number_of_edges()} edges, {len(flags)} marked landmarks",
        f"positions rescaled to metres: {sx:.1f} m per unit along x, {sy:.1f} along y "
        f"(rms misfit {rel:.1%} of the mean edge)",
    ]
    if duplicates:
        notes.append(f"{duplicates} edges listed twice (both directions) kept once")
    comps = nx.number_connected_components(g)
    if comps > 1:
        notes.append(f"the map has {comps} connected components")
    return Terrain(
        name=root.resolve().name,
        graph=g,
        landmark_flags=frozenset(flags),
        source=str(root),
        notes=tuple(notes),
    )


def _load(spec: TerrainSpec) -> Terrain:
    if not spec.file:
        raise TerrainError(
            "terrain.kind is legacy but terrain.file (a folder with "
            "vertices.txt and edges.txt) is not set"
        )
    return load_legacy(spec.file)


#: ``terrain.kind: legacy``: the original tool's ``vertices.txt`` and ``edges.txt``.
SOURCE = TerrainSource(
    name="legacy",
    load=_load,
    is_local=lambda spec: True,
    check_keys=check_file_keys("legacy", "a folder with vertices.txt and edges.txt"),
    path_kind="folder",
    folder_files=("vertices.txt", "edges.txt"),
    path_text="a folder with vertices.txt and edges.txt",
    marks_landmarks=True,
)
