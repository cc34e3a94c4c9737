"""The film's follow camera (issue 19): the view follows the swarm, eases, clips no MAV.

The frames are observed on the real pipeline: :func:`mavsim.replay.animate` renders a GIF
through ``replay._render_frames``, wrapped here so that after every ``update`` the map
axes' limits, the markers drawn for the flying MAVs and the overview's rectangle are
recorded. Nothing is replaced: the wrapped function draws and writes the film.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SCENARIOS
from PIL import Image

from mavsim import replay
from mavsim.cli import main
from mavsim.scenario import load_scenario

GRID10 = SCENARIOS / "grid10.yaml"
#: Wrong readings to a neighbour, rerouting: the swarm of 7 splits and goes on.
SPLITTY = [
    "errors.recognition=0.3",
    "errors.advice=0.3",
    "errors.alternatives=neighbours",
    "decision.on_error=reroute",
    "swarm.size=7",
]
N_FRAMES = 40


@pytest.fixture(scope="module")
def split_flight() -> replay.Flight:
    """The first replication of the splitting grid scenario that splits."""
    scn = load_scenario(GRID10, SPLITTY)
    for rep in range(10):
        flight = replay.reconstruct(scn, rep)
        assert flight.record is not None
        if flight.record.splits > 0:
            return flight
    raise AssertionError("no replication of 10 split at p = q = 0.3")


@dataclass
class Film:
    """What every frame of a rendered film showed (frame index -> value)."""

    path: Path
    fig: Any = None
    views: dict[int, tuple[float, float, float, float]] = field(default_factory=dict)
    dots: dict[int, np.ndarray] = field(default_factory=dict)
    boxes: dict[int, tuple[float, float, float, float]] = field(default_factory=dict)

    def view(self, i: int) -> np.ndarray:
        return np.array(self.views[i])


def _overview(fig: Any) -> Any:
    """The overview inset of the map axes, or None."""
    found = [a for a in fig.axes[0].child_axes if a.get_label() == "overview"]
    return found[0] if found else None


def _film(flight: replay.Flight, out: Path, n: int = N_FRAMES, **kw: Any) -> Film:
    """Render `flight` to `out` in `n` frames with `animate`, recording every frame."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        return _record(monkeypatch, flight, out, n, **kw)


def _record(
    monkeypatch: pytest.MonkeyPatch, flight: replay.Flight, out: Path, n: int, **kw: Any
) -> Film:
    from matplotlib.patches import Rectangle

    seen = Film(path=out)
    real = replay._render_frames

    def recording(fig: Any, update: Any, n: int, dpi: int, **opts: Any) -> Any:
        seen.fig = fig

        def recorded(i: int) -> Any:
            artists = update(i)
            ax = fig.axes[0]
            seen.views[i] = (*ax.get_xlim(), *ax.get_ylim())
            seen.dots[i] = np.array(artists[0].get_offsets(), dtype=float).reshape(-1, 2)
            ov = _overview(fig)
            if ov is not None:
                (rect,) = [p for p in ov.patches if isinstance(p, Rectangle)]
                seen.boxes[i] = (rect.get_x(), rect.get_y(), rect.get_width(), rect.get_height())
            return artists

        return real(fig, recorded, n, dpi, **opts)

    monkeypatch.setattr(replay, "_render_frames", recording)
    assert replay.animate(flight, out, max_frames=n, **kw) == out
    assert sorted(seen.views) == list(range(n))
    return seen


@pytest.fixture(scope="module")
def follow_film(split_flight: replay.Flight, tmp_path_factory: pytest.TempPathFactory) -> Film:
    """The default film (follow camera, default size) of the splitting flight."""
    return _film(split_flight, tmp_path_factory.mktemp("follow") / "f.gif")


def _flying(flight: replay.Flight, t: float) -> np.ndarray:
    """True positions of the MAVs flying at `t`."""
    xy = flight.positions(t)
    return xy[[flight.end_kind(j, t) == "active" for j in range(len(xy))]]


def _inside(xy: np.ndarray, view: np.ndarray) -> bool:
    x0, x1, y0, y1 = view
    return bool(((xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)).all())


def _holds(outer: Sequence[float], inner: Sequence[float]) -> bool:
    """Whether box `inner` lies in box `outer`, both ``(x0, x1, y0, y1)``."""
    return (
        outer[0] <= inner[0] <= inner[1] <= outer[1]
        and outer[2] <= inner[2] <= inner[3] <= outer[3]
    )


def test_the_view_follows_the_swarm(split_flight: replay.Flight, follow_film: Film) -> None:
    """By default the view's centre moves with the swarm's centroid over the film.

    Fails on the fixed view (the film before the camera): its centre never moves.
    """
    film = follow_film
    times = np.linspace(0.0, split_flight.duration_s, N_FRAMES)
    centres, centroids, heights = [], [], []
    for i, t in enumerate(times):
        xy = _flying(split_flight, float(t))
        if len(xy):
            x0, x1, y0, y1 = film.view(i)
            centres.append(((x0 + x1) / 2, (y0 + y1) / 2))
            centroids.append(xy.mean(axis=0))
            heights.append(y1 - y0)
    c, g = np.array(centres), np.array(centroids)
    travel_m = float(np.hypot(*(g[-1] - g[0])))
    assert travel_m > 200.0  # the swarm crosses the grid: a real test of following
    # the view travels with the swarm, start to end, and stays near it all along
    assert float(np.hypot(*(c[-1] - c[0]))) > 0.8 * travel_m
    assert (np.hypot(*(c - g).T) < 0.5 * np.array(heights)).all()
    # and it is closer than the fixed view of the whole plan while the swarm flies
    (fx0, fx1), _ = replay.flight_view_m(split_flight)
    widths = np.array([film.view(i)[1] - film.view(i)[0] for i in range(N_FRAMES)])
    assert np.median(widths) < 0.5 * (fx1 - fx0)


def test_no_flying_mav_is_clipped_or_hidden(
    split_flight: replay.Flight, follow_film: Film
) -> None:
    """Every flying MAV, where it is and where its marker is drawn, lies in the view,
    not under the overview; markers of a frame are a marker apart on screen."""
    film = follow_film
    fig = film.fig
    ax = fig.axes[0]
    box = ax.get_window_extent()
    ov = _overview(fig).get_window_extent()
    # the overview's corner of the map, as fractions of the axes
    ov_frac = ((ov.x0 - box.x0) / box.width, (ov.y0 - box.y0) / box.height)
    marker_px = math.sqrt(replay._DOT_PT2) * fig.dpi / 72.0
    times = np.linspace(0.0, split_flight.duration_s, N_FRAMES)
    n_groups = 0
    for i, t in enumerate(times):
        view = film.view(i)
        true_xy, drawn = _flying(split_flight, float(t)), film.dots[i]
        assert len(drawn) == len(true_xy)
        assert _inside(true_xy, view), f"frame {i}: a flying MAV out of view"
        assert _inside(drawn, view), f"frame {i}: a marker out of view"
        x0, x1, y0, y1 = view
        fx = (drawn[:, 0] - x0) / (x1 - x0)
        fy = (drawn[:, 1] - y0) / (y1 - y0)
        assert not ((fx >= ov_frac[0]) & (fy >= ov_frac[1])).any(), f"frame {i}: under inset"
        if len(drawn) > 1:
            px = np.column_stack([fx * box.width, fy * box.height])
            d = np.hypot(*(px[:, None, :] - px[None, :, :]).transpose(2, 0, 1))
            assert d[np.triu_indices(len(px), 1)].min() >= 0.99 * marker_px, f"frame {i}"
        n_groups = max(n_groups, len(set(split_flight.groups(float(t))[:].tolist())))
    assert n_groups > 1  # the film shows the split


def test_the_view_eases(follow_film: Film) -> None:
    """The view's size changes by a bounded ratio per frame, its centre by a fraction of
    its size; its aspect is the axes' (equal scales in x and y)."""
    from mavsim.camera import CameraSpec

    film = follow_film
    v = np.array([film.views[i] for i in range(N_FRAMES)])
    w, h = v[:, 1] - v[:, 0], v[:, 3] - v[:, 2]
    spec = CameraSpec()
    ratio = np.exp(np.abs(np.diff(np.log(h))))
    assert ratio.max() <= spec.max_zoom_ratio * (1 + 1e-9)
    assert ratio.max() > 1.0  # it does zoom (the split widens the swarm)
    step = np.hypot(np.diff((v[:, 0] + v[:, 1]) / 2), np.diff((v[:, 2] + v[:, 3]) / 2))
    assert (step <= 0.25 * h[1:]).all()
    box = film.fig.axes[0].get_window_extent()
    np.testing.assert_allclose(w / h, box.width / box.height, rtol=1e-9)


def test_overview_shows_the_view(split_flight: replay.Flight, follow_film: Film) -> None:
    """The overview shows the whole plan and, in every frame, the view as a rectangle."""
    from matplotlib.colors import to_rgb

    film = follow_film
    ov = _overview(film.fig)
    (ox0, ox1), (oy0, oy1) = ov.get_xlim(), ov.get_ylim()
    (px0, px1), (py0, py1) = replay.flight_view_m(split_flight)
    assert _holds((ox0, ox1, oy0, oy1), (px0, px1, py0, py1))  # the whole plan
    for i in range(N_FRAMES):
        x0, x1, y0, y1 = film.views[i]
        np.testing.assert_allclose(film.boxes[i], (x0, y0, x1 - x0, y1 - y0))
        assert _holds((ox0, ox1, oy0, oy1), (x0, x1, y0, y1))  # all of it shown
    # the rectangle is on the picture: the overview's pixels of the last frame hold its
    # colour, and the pixels move with the view between the first and the last frame
    e = ov.get_window_extent()
    height = film.fig.bbox.height
    rows = slice(int(height - e.y1) + 2, int(height - e.y0) - 2)
    cols = slice(int(e.x0) + 2, int(e.x1) - 2)
    bad = np.array(to_rgb(replay._BAD)) * 255
    crops = []
    with Image.open(film.path) as im:
        for k in (0, N_FRAMES - 1):
            im.seek(k)
            crop = np.asarray(im.convert("RGB"), dtype=float)[rows, cols]
            crops.append(crop)
            near = np.abs(crop - bad).max(axis=2) < 60  # antialiased edges blend a little
            assert near.sum() > 20, f"frame {k}: no view rectangle in the overview"
    assert (np.abs(crops[0] - crops[1]).max(axis=2) > 40).any()


def test_fixed_camera_keeps_one_view(split_flight: replay.Flight, tmp_path: Path) -> None:
    """``camera="fixed"``: the view of the plan and routes in every frame, no overview."""
    film = _film(split_flight, tmp_path / "x.gif", camera="fixed", dpi=50)
    (x0, x1), (y0, y1) = replay.flight_view_m(split_flight)
    for i in range(N_FRAMES):
        np.testing.assert_allclose(film.views[i], (x0, x1, y0, y1))
    assert _overview(film.fig) is None
    assert not film.boxes
    with Image.open(film.path) as im:
        assert im.n_frames == N_FRAMES


def test_legend_and_overview_fit_the_frame(follow_film: Film) -> None:
    """Nothing of the map's legend or overview leaves the map's column of the frame."""
    fig = follow_film.fig
    renderer = fig.canvas.get_renderer()
    (legend,) = fig.legends
    lb = legend.get_window_extent(renderer)
    panel_x0 = 0.65 * fig.bbox.width
    assert _holds((0.0, panel_x0, 0.0, fig.bbox.height), (lb.x0, lb.x1, lb.y0, lb.y1))
    assert lb.y1 <= fig.axes[0].get_window_extent().y0  # below the map, not on it
    ob = _overview(fig).get_window_extent()
    ab = fig.axes[0].get_window_extent()
    assert _holds((ab.x0, ab.x1 + 0.5, ab.y0, ab.y1 + 0.5), (ob.x0, ob.x1, ob.y0, ob.y1))


def test_camera_plan_holds_a_fast_split() -> None:
    """Two MAVs that fly apart fast: every frame holds both below the free band, the
    zoom ratio stays bounded, and the view zooms out before they need it."""
    from mavsim.camera import CameraSpec, camera_views

    n = 80
    t = np.arange(n, dtype=float)
    a = np.column_stack([40.0 * t, np.zeros(n)])
    b = a + np.column_stack([np.where(t > 40, 60.0 * (t - 40), 0.0), np.zeros(n)])
    points = [np.vstack([a[i], b[i]]) for i in range(n)]
    spec = CameraSpec(aspect=1.2, top_free_frac=0.3)
    v = camera_views(points, spec)
    for i, p in enumerate(points):
        x0, x1, y0, y1 = v[i]
        assert _inside(p, np.array([x0, x1, y0, y1 - spec.top_free_frac * (y1 - y0)]))
    h = v[:, 3] - v[:, 2]
    assert np.exp(np.abs(np.diff(np.log(h)))).max() <= spec.max_zoom_ratio * (1 + 1e-12)
    # before the split the view is already growing (planned ahead, not chased)
    assert h[40] > h[20]
    assert h.min() >= spec.min_height_m


@pytest.mark.parametrize(
    ("max_m", "bar_m"), [(42.0, 20.0), (100.0, 100.0), (99.0, 50.0), (0.7, 0.5)]
)
def test_scale_bar_lengths(max_m: float, bar_m: float) -> None:
    from mavsim.camera import nice_length_m

    assert nice_length_m(max_m) == bar_m


def test_cli_camera_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["replay", str(GRID10), "--set", "swarm.size=3", "--max-frames", "6", "--dpi", "40"]
    out = tmp_path / "x.gif"
    assert main([*args, "--camera", "fixed", "-o", str(out)]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 6
    capsys.readouterr()
    bad = tmp_path / "y.gif"
    with pytest.raises(SystemExit) as exc:
        main([*args, "--camera", "orbit", "-o", str(bad)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert all(word in err[0] for word in ("--camera", "follow", "fixed"))
    assert not bad.exists()


@pytest.mark.slow
def test_carleton_film_keeps_its_split_groups_in_view(shared_data: Path, tmp_path: Path) -> None:
    """Replication 1 on the original tool's carleton map (six splits, six MAVs lost), the
    full default film: every flying MAV in every frame's view, below the overview."""
    scn = load_scenario(
        SCENARIOS / "carleton.yaml", terrain=str(shared_data / "mavsim-java" / "carleton")
    )
    flight = replay.reconstruct(scn, 1)
    assert flight.record is not None
    assert flight.record.splits == 6
    film = _film(flight, tmp_path / "c.gif", 150)
    from mavsim.camera import CameraSpec

    band = 1 - (_overview(film.fig).get_position().y0 - film.fig.axes[0].get_position().y0) / (
        film.fig.axes[0].get_position().height
    )
    assert band < 0.4
    for i, t in enumerate(np.linspace(0.0, flight.duration_s, 150)):
        x0, x1, y0, y1 = film.view(i)
        free = np.array([x0, x1, y0, y1 - band * (y1 - y0)])
        assert _inside(_flying(flight, float(t)), free), f"frame {i}"
        assert _inside(film.dots[i], free), f"frame {i}"
    h = np.array([film.view(i)[3] - film.view(i)[2] for i in range(150)])
    assert np.exp(np.abs(np.diff(np.log(h)))).max() <= CameraSpec().max_zoom_ratio + 1e-9
