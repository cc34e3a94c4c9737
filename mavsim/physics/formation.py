"""Where the MAVs of a group hover and fly around a landmark (docs/model.md 3.8).

A group of ``n`` MAVs keeps a fixed shape centred on the landmark it hovers at (or flies
to), ``spacing_m`` between neighbours; the radio (:mod:`mavsim.physics.radio`) sees these
positions. Three shapes, ``swarm.formation``:

``line``
    A row along x: offsets ``(r - (n - 1)/2) spacing`` for ranks ``r = 0 .. n-1``. Its
    span grows linearly, ``(n - 1) spacing`` (201 MAVs at 2 m: 400 m).
``grid``
    A square lattice of ``c = ceil(sqrt(n))`` columns filled row by row, centred on the
    landmark; a partial last row takes the middle columns. Span about
    ``sqrt(2 n) spacing``.
``hex`` (the default)
    The triangular (hexagonal) lattice filled ring by ring around the landmark: ring 0 is
    the landmark itself, ring ``j`` holds ``6 j`` points at lattice distance ``j``. The
    last, partial ring takes evenly spread points of the ring so the shape stays centred.
    Every MAV has its nearest neighbours at exactly ``spacing``; ``n`` MAVs fill
    ``J`` rings with ``1 + 3 J (J - 1) < n <= 1 + 3 J (J + 1)``, a span of about
    ``2 J spacing`` (201 MAVs at 2 m: 8 rings, 32 m).

The offsets depend only on the shape, ``n`` and the spacing, so they are computed once per
(shape, n, spacing) and cached. The MAV of rank ``r`` (ascending id within its group)
takes the ``r``-th offset: ring order for ``hex``, so the first MAVs sit in the middle.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import InputError
from mavsim.names import FORMATIONS

__all__ = ["FORMATIONS", "formation_offsets", "formation_positions", "hex_rings"]

#: The six unit steps of the triangular lattice, counter-clockwise from +x.
_HEX_DIRS = tuple((math.cos(math.pi * i / 3), math.sin(math.pi * i / 3)) for i in range(6))


def hex_rings(n: int) -> int:
    """Number of rings ``J`` of a hex formation of `n` MAVs (ring 0 alone: 0).

    The smallest ``J`` with ``1 + 3 J (J + 1) >= n``.

    Examples
    --------
    >>> [hex_rings(n) for n in (1, 2, 7, 8, 19, 201)]
    [0, 1, 1, 2, 2, 8]
    """
    if n < 1:
        raise InputError(f"a formation needs at least 1 MAV; got {n}")
    j = 0
    while 1 + 3 * j * (j + 1) < n:
        j += 1
    return j


def _hex_ring(j: int) -> list[tuple[float, float]]:
    """The ``6 j`` lattice points at lattice distance `j`, counter-clockwise (unit spacing)."""
    if j == 0:
        return [(0.0, 0.0)]
    points = []
    # start at corner 4 (j steps along direction 4) and walk the six sides
    x, y = j * _HEX_DIRS[4][0], j * _HEX_DIRS[4][1]
    for side in range(6):
        dx, dy = _HEX_DIRS[side]
        for _ in range(j):
            points.append((x, y))
            x, y = x + dx, y + dy
    return points


def _spread(count: int, out_of: int) -> list[int]:
    """`count` indices of ``range(out_of)`` spread evenly around a ring."""
    return [(i * out_of) // count for i in range(count)]


@functools.lru_cache(maxsize=512)
def _unit_offsets(shape: str, n: int) -> tuple[tuple[float, float], ...]:
    if shape == "line":
        return tuple((r - 0.5 * (n - 1), 0.0) for r in range(n))
    if shape == "grid":
        cols = math.ceil(math.sqrt(n))
        rows = math.ceil(n / cols)
        out = []
        for r in range(n):
            row, col = divmod(r, cols)
            in_row = min(cols, n - row * cols)
            # a partial last row stays on the lattice, shifted to its middle columns
            col += (cols - in_row) // 2
            out.append((col - 0.5 * (cols - 1), row - 0.5 * (rows - 1)))
        return tuple(out)
    if shape == "hex":
        out = []
        j = 0
        while len(out) < n:
            ring = _hex_ring(j)
            need = n - len(out)
            if need >= len(ring):
                out.extend(ring)
            else:
                out.extend(ring[i] for i in _spread(need, len(ring)))
            j += 1
        return tuple(out)
    raise InputError(f"swarm.formation: unknown value {shape!r}; allowed: {', '.join(FORMATIONS)}")


def formation_offsets(shape: str, n: int, spacing_m: float) -> NDArray[np.float64]:
    """Offsets (m) of the `n` MAVs of a group from the landmark they hover at.

    Parameters
    ----------
    shape : str
        ``"line"``, ``"grid"`` or ``"hex"`` (:data:`FORMATIONS`).
    n : int
        MAVs in the group, >= 1.
    spacing_m : float
        Distance between neighbours (m), >= 0.

    Returns
    -------
    ndarray of float, shape (n, 2)
        Row ``r`` is the ``(dx, dy)`` of the MAV of rank ``r``.

    Raises
    ------
    InputError
        An unknown shape, ``n < 1`` or a negative spacing.
    """
    if n < 1:
        raise InputError(f"a formation needs at least 1 MAV; got {n}")
    if not spacing_m >= 0:
        raise InputError(f"swarm.formation_spacing_m must be >= 0; got {spacing_m!r}")
    unit = np.asarray(_unit_offsets(shape, int(n)), dtype=np.float64)
    return unit * float(spacing_m)


def formation_positions(
    shape: str, n: int, spacing_m: float, centre: tuple[float, float]
) -> list[tuple[float, float]]:
    """Positions (m) of the `n` MAVs of a group around `centre`, rank by rank.

    Parameters
    ----------
    shape, n, spacing_m
        As in :func:`formation_offsets`.
    centre : (float, float)
        The landmark's position (m).

    Returns
    -------
    list of (float, float)
    """
    cx, cy = centre
    return [(cx + dx, cy + dy) for dx, dy in formation_offsets(shape, n, spacing_m).tolist()]
