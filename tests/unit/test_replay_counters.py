"""GIF and MP4 frames count from the records: the carleton case of issue 19.

Replication 1 of scenarios/carleton.yaml on the original tool's carleton map splits six
times (radio latency staggers the parts' votes) and loses six MAVs; its frames used to say
"splits: 0" to the end. The frame's side panel must fit the default frame (nothing clipped)
with fonts of at least 7.5 pt.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS
from PIL import Image

from mavsim import replay
from mavsim.scenario import load_scenario


@pytest.fixture(scope="module")
def carleton1(shared_data: Path) -> replay.Flight:
    scn = load_scenario(
        SCENARIOS / "carleton.yaml", terrain=str(shared_data / "mavsim-java" / "carleton")
    )
    return replay.reconstruct(scn, 1)


def test_carleton_counters_are_the_records(carleton1: replay.Flight) -> None:
    rec = carleton1.record
    assert rec is not None
    assert (rec.splits, rec.mavs_lost) == (6, 6)
    end = replay.frame_counters(carleton1, carleton1.duration_s)
    assert end["splits"] == rec.splits
    assert end["lost"] == rec.mavs_lost
    assert end["decisions"] == rec.group_decisions == len(carleton1.decisions)
    assert end["wrong"] == sum(not d.correct for d in carleton1.decisions)
    assert end["flying"] == 0
    assert end["arrived"] + end["lost"] + end["wrong_landmark"] == rec.swarm_size
    # the counters only grow, and each split is counted when it happens
    times = np.linspace(0.0, carleton1.duration_s, 60)
    splits = [replay.frame_counters(carleton1, t)["splits"] for t in times]
    assert splits == sorted(splits)
    assert splits[0] == 0
    first = float(carleton1.split_times_s[0])
    assert replay.frame_counters(carleton1, first)["splits"] >= 1
    assert replay.frame_counters(carleton1, first - 1e-3)["splits"] == 0
    # what the last frame's panel says
    text = replay._header_text(carleton1, carleton1.duration_s, rec.flight_time_s, ".1f", "x")
    assert "splits 6" in text
    assert "lost 6" in text


def test_panel_lines_fit_the_frame(carleton1: replay.Flight) -> None:
    """Every line of the side panel fits its column at the default size and font."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from mavsim.viewer.export import landmark_names

    names = landmark_names(carleton1)
    lines = replay._header_text(carleton1, 50.0, 104.0, ".2f", "96.78 kJ").splitlines()
    for d in carleton1.decisions:
        lines += replay._vote_text(d, ".2f", names).splitlines()
    fig = Figure(figsize=(7.2, 4.8), dpi=100)
    canvas = FigureCanvasAgg(fig)
    column_px = 0.34 * 7.2 * 100
    longest = max(lines, key=len)
    text = fig.text(0.65, 0.5, longest, fontsize=8.5, family="monospace")
    width = text.get_window_extent(renderer=canvas.get_renderer()).width
    assert len(longest) <= replay._PANEL_CHARS
    assert width <= column_px


def test_carleton_gif_frames(carleton1: replay.Flight, tmp_path: Path) -> None:
    out = replay.animate(carleton1, tmp_path / "c.gif", max_frames=6)
    with Image.open(out) as im:
        assert im.size == (720, 480)
        assert im.n_frames == 6
