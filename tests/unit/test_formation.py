"""Unit tests of mavsim.physics.formation: the line, grid and hex shapes of a group."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from mavsim.errors import InputError
from mavsim.physics.formation import (
    FORMATIONS,
    formation_offsets,
    formation_positions,
    hex_rings,
)

SIZES = (1, 2, 3, 5, 7, 8, 19, 20, 37, 100, 201)


@pytest.mark.parametrize("shape", FORMATIONS)
@pytest.mark.parametrize("n", SIZES)
def test_neighbours_are_one_spacing_apart_and_nobody_closer(shape: str, n: int) -> None:
    offsets = formation_offsets(shape, n, 2.0)
    assert offsets.shape == (n, 2)
    if n == 1:
        assert offsets.tolist() == [[0.0, 0.0]]
        return
    d = pdist(offsets)
    assert d.min() == pytest.approx(2.0)
    # every MAV has a neighbour at exactly one spacing: the shape is connected at 2 m
    full = np.linalg.norm(offsets[:, None, :] - offsets[None, :, :], axis=2)
    np.fill_diagonal(full, np.inf)
    assert np.allclose(full.min(axis=1), 2.0)


@pytest.mark.parametrize("shape", FORMATIONS)
@pytest.mark.parametrize("n", SIZES)
def test_centred_on_the_landmark(shape: str, n: int) -> None:
    """The centroid is within half a spacing of the landmark (exact for full shapes)."""
    centroid = formation_offsets(shape, n, 2.0).mean(axis=0)
    assert math.hypot(*centroid) <= 1.0


def test_line_is_the_historical_row() -> None:
    """Rank r at (r - (n-1)/2) spacing on the x axis, bit for bit."""
    n, s = 6, 2.5
    got = formation_positions("line", n, s, (10.0, -3.0))
    assert got == [(10.0 + (r - 0.5 * (n - 1)) * s, -3.0) for r in range(n)]


def test_two_hundred_and_one_at_two_metres_span_about_thirty_metres() -> None:
    """The issue's swarm: a line spans 400 m, a hex 32 m (8 rings), within a 100 m disk."""
    span = {s: float(pdist(formation_offsets(s, 201, 2.0)).max()) for s in FORMATIONS}
    assert span["line"] == pytest.approx(400.0)
    assert span["hex"] == pytest.approx(32.0)
    assert span["grid"] < 40.0
    assert hex_rings(201) == 8


@pytest.mark.parametrize("n", SIZES)
def test_hex_fills_rings_in_order(n: int) -> None:
    """Ring j holds 6 j points; the MAVs of rank < 1 + 3 j (j + 1) are within ring j."""
    radius = np.round(np.linalg.norm(formation_offsets("hex", n, 1.0), axis=1), 9)
    assert np.all(np.diff(radius) >= -1.0 + 1e-9)  # ring order: ring j is at distance <= j
    rings = hex_rings(n)
    assert radius.max() == pytest.approx(rings)
    assert 1 + 3 * rings * (rings + 1) >= n
    assert rings == 0 or 1 + 3 * (rings - 1) * rings < n


def test_grid_is_square_rows() -> None:
    offsets = formation_offsets("grid", 9, 1.0)
    assert sorted(map(tuple, offsets.tolist())) == sorted(
        (float(x), float(y)) for x in (-1, 0, 1) for y in (-1, 0, 1)
    )


def test_zero_spacing_stacks_everyone_on_the_landmark() -> None:
    assert not formation_offsets("hex", 7, 0.0).any()


@pytest.mark.parametrize(
    ("shape", "n", "spacing", "needle"),
    [
        ("ring", 3, 1.0, "swarm.formation"),
        ("hex", 0, 1.0, "at least 1 MAV"),
        ("hex", 3, -1.0, "swarm.formation_spacing_m"),
        ("grid", 3, math.nan, "swarm.formation_spacing_m"),
    ],
)
def test_bad_input_names_the_key(shape: str, n: int, spacing: float, needle: str) -> None:
    with pytest.raises(InputError, match=needle):
        formation_offsets(shape, n, spacing)
