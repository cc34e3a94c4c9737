"""The Java MAVSIM map loader: the five shared folders and synthetic folders."""

from __future__ import annotations

import collections
import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mavsim.errors import TerrainError
from mavsim.scenario import TerrainSpec
from mavsim.terrain import load_terrain
from mavsim.terrain.landmarks import build_landmark_graph
from mavsim.terrain.legacy import fit_axis_scales, load_legacy

# ../shared/data/README.md: vertices, undirected edges, landmarks, landmark degree
# histogram (in the street graph), approximate fitted extent (m).
README = {
    "grid10": (100, 180, 0, {}, (900, 900)),
    "grid25": (625, 1200, 0, {}, (2400, 2400)),
    "carleton": (3511, 5036, 335, {1: 16, 2: 13, 3: 30, 4: 271, 5: 4, 6: 1}, (3677, 5960)),
    "paris": (1413, 1827, 97, {1: 11, 2: 15, 3: 40, 4: 28, 5: 3}, (4192, 2374)),
    "unicamp": (1559, 2228, 29, {1: 13, 2: 5, 3: 8, 4: 3}, (6772, 5128)),
}


@pytest.mark.parametrize("name", sorted(README))
def test_shared_folders_match_the_readme(shared_data: Path, name: str) -> None:
    nodes, edges, marks, hist, (w_ref, h_ref) = README[name]
    t = load_terrain(TerrainSpec(kind="legacy", file=str(shared_data / "mavsim-java" / name)))
    g = t.graph
    assert g.number_of_nodes() == nodes
    assert g.number_of_edges() == edges
    assert len(t.landmark_flags) == marks
    assert dict(collections.Counter(g.degree(n) for n in t.landmark_flags)) == hist
    assert nx.is_connected(g)
    assert nx.number_of_selfloops(g) == 0
    w_m, h_m = t.extent_m()
    assert w_m == pytest.approx(w_ref, rel=0.01)
    assert h_m == pytest.approx(h_ref, rel=0.01)
    assert all(not n.startswith("l") for n in g.nodes)
    # the file's line order is kept (the original's tie order depends on it)
    lines = sorted(g.nodes, key=lambda n: g.nodes[n]["line"])
    assert [g.nodes[n]["line"] for n in lines] == list(range(nodes))


def test_carleton_first_lines_and_weights(shared_data: Path) -> None:
    t = load_legacy(shared_data / "mavsim-java" / "carleton")
    g = t.graph
    assert g.nodes["n1249n"]["line"] == 0  # "ln1249n 0.443 1.289": a landmark
    assert "n1249n" in t.landmark_flags
    assert g.nodes["n3619n"]["line"] == 1
    assert g.edges["n3469n", "n3106n"]["length_m"] == pytest.approx(101.028647917)


@pytest.mark.parametrize(("name", "size"), [("grid10", 10), ("grid25", 25)])
def test_shared_grids_are_exact(shared_data: Path, name: str, size: int) -> None:
    t = load_legacy(shared_data / "mavsim-java" / name)
    notes = " ".join(t.notes)
    assert "listed twice (both directions) kept once" in notes
    for _, d in t.graph.nodes(data=True):
        # display coordinates carry 3 decimals: positions are within 0.5 mm/unit * scale
        assert d["x"] / 100 == pytest.approx(round(d["x"] / 100), abs=0.01)
        assert d["y"] / 100 == pytest.approx(round(d["y"] / 100), abs=0.01)
    assert all(d["length_m"] == 100.0 for *_, d in t.graph.edges(data=True))
    degrees = collections.Counter(dict(t.graph.degree).values())
    assert degrees == {2: 4, 3: 4 * (size - 2), 4: (size - 2) ** 2}


def test_fitted_positions_reproduce_the_weights(shared_data: Path) -> None:
    t = load_legacy(shared_data / "mavsim-java" / "carleton")
    ratios = np.array(
        [t.distance_m(u, v) / d for u, v, d in t.graph.edges(data="length_m") if d > 50]
    )
    # display coordinates are rounded to 1/1000 of 2.5 units (a few metres): long edges
    # must match their weights closely
    assert np.median(np.abs(ratios - 1)) < 0.02


def test_carleton_landmark_graph_is_quick(shared_data: Path) -> None:
    import time

    t = load_legacy(shared_data / "mavsim-java" / "carleton")
    started = time.perf_counter()
    lg = build_landmark_graph(t, t.landmark_flags, "streets")
    assert time.perf_counter() - started < 5.0
    assert len(lg.landmarks) == 335
    assert lg.dropped == ()
    assert nx.is_connected(lg.graph)


def _write(folder: Path, vertices: str, edges: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "vertices.txt").write_text(vertices)
    (folder / "edges.txt").write_text(edges)
    return folder


def test_synthetic_fit_is_exact(tmp_path: Path) -> None:
    # a 3 x 2 rectangle of 300 m x 80 m drawn in [0, 2.5] display units per axis
    sx, sy = 300 / 2.5, 80 / 2.5
    pts = {"n1n": (0, 0), "n2n": (1.25, 0), "n3n": (2.5, 0), "n4n": (0, 2.5), "n5n": (2.5, 2.5)}
    vertices = "\n".join(
        f"{'l' if n in ('n1n', 'n5n') else ''}{n} {x} {y}" for n, (x, y) in pts.items()
    )
    pairs = [("n1n", "n2n"), ("n2n", "n3n"), ("n1n", "n4n"), ("n3n", "n5n"), ("n4n", "n2n")]

    def dist(a: str, b: str) -> float:
        (xa, ya), (xb, yb) = pts[a], pts[b]
        return math.hypot(sx * (xa - xb), sy * (ya - yb))

    edges = "\n".join(f"{a} {b} {dist(a, b)!r}" for a, b in pairs)
    t = load_legacy(_write(tmp_path / "rect", vertices + "\n", edges + "\n"))
    assert t.landmark_flags == {"n1n", "n5n"}
    assert t.extent_m() == pytest.approx((300.0, 80.0))
    assert t.positions()["n2n"] == pytest.approx((150.0, 0.0))
    assert t.name == "rect"


def test_fit_axis_scales_least_squares() -> None:
    rng = np.random.default_rng(7)
    dx, dy = rng.uniform(-1, 1, 200), rng.uniform(-1, 1, 200)
    w = np.hypot(3.0 * dx, 5.0 * dy)
    assert fit_axis_scales(dx, dy, w) == pytest.approx((3.0, 5.0))


@pytest.mark.parametrize(
    ("vertices", "edges", "message"),
    [
        ("n1n 0 0\nn2n 1 1\n", "n1n n9n 5\n", "n9n"),
        ("n1n 0 0\nn2n 1 1\n", "n1n n2n five\n", "not a number"),
        ("n1n 0 0\nn2n 1 1\n", "n1n n2n -3\n", "positive"),
        ("n1n 0 0\nn2n 1 1\n", "n1n n1n 3\n", "self-loop"),
        ("n1n 0 0\nn2n 1\n", "n1n n2n 3\n", "expected 'name x y'"),
        ("n1n 0 0\nn1n 1 1\n", "n1n n2n 3\n", "listed twice"),
        ("n1n 0 0\nn2n 1 1\n", "", "no edges"),
    ],
)
def test_bad_files(tmp_path: Path, vertices: str, edges: str, message: str) -> None:
    folder = _write(tmp_path / "bad", vertices, edges)
    with pytest.raises(TerrainError, match=message):
        load_legacy(folder)


def test_missing_folder_names_the_files(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match=r"vertices\.txt and edges\.txt"):
        load_legacy(tmp_path / "absent")
