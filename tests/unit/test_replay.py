"""Replays: the observed replication is the model's replication; GIFs have their frames."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS
from PIL import Image

from mavsim import replay
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.fmt import format_metric
from mavsim.scenario import load_scenario
from mavsim.sim import simulate

GRID10 = SCENARIOS / "grid10.yaml"
#: Neighbour alternatives and rerouting: wrong decisions split the swarm and go on.
SPLITTY = [
    "errors.recognition=0.3",
    "errors.advice=0.3",
    "errors.alternatives=neighbours",
    "decision.on_error=reroute",
    "swarm.size=7",
]


def _splitting_flight() -> replay.Flight:
    scn = load_scenario(GRID10, SPLITTY)
    for rep in range(10):
        flight = replay.reconstruct(scn, rep)
        assert flight.record is not None
        if flight.record.splits > 0:
            return flight
    raise AssertionError("no replication of 10 split at p = q = 0.3")


@pytest.mark.parametrize("overrides", [[], SPLITTY])
def test_observed_replication_is_the_model(overrides: list[str]) -> None:
    scn = load_scenario(GRID10, overrides)
    plain = simulate(scn, [3], engine="des", trace=True)
    flight = replay.reconstruct(scn, 3)
    assert asdict(flight.record) == asdict(plain.records[0])
    assert [asdict(d) for d in flight.decisions] == [asdict(d) for d in plain.decisions]


def test_positions_energy_and_ends() -> None:
    flight = _splitting_flight()
    rec = flight.record
    assert rec is not None
    pos = flight.terrain.positions()
    start = np.array(pos[flight.mission.waypoints[0]])
    # everyone starts in formation at s, a few metres apart
    p0 = flight.positions(0.0)
    assert np.abs(p0 - start).max() <= flight.scenario.swarm.formation_spacing_m * 7
    # the energy counter ends at the record's swarm energy and never decreases
    t = np.linspace(0, flight.duration_s, 50)
    e = np.asarray(flight.energy_j(t))
    assert math.isclose(e[-1], rec.energy_j_swarm, rel_tol=1e-9)
    assert np.all(np.diff(e) >= -1e-9)
    # every MAV has an end, and the ends agree with the record
    assert len(flight.ends) == rec.swarm_size
    kinds = [k for _, k, _, _ in flight.ends.values()]
    assert kinds.count("lost") + kinds.count("failed") == rec.mavs_lost
    assert (kinds.count("success") == rec.swarm_size) == rec.success_all
    for mav, (t_end, kind, x, y) in flight.ends.items():
        if kind == "success":
            target = np.array(pos[flight.mission.waypoints[-1]])
            assert np.hypot(*(np.array([x, y]) - target)) < 50
        np.testing.assert_allclose(flight.positions(t_end + 1.0)[mav], (x, y))
    # a split shows up as more than one group at some time
    ngroups = max(len(set(flight.groups(ti).tolist())) for ti in t)
    assert ngroups > 1
    assert len(flight.route_segments()) > 1


def test_gif_has_the_frames(tmp_path: Path) -> None:
    flight = _splitting_flight()
    out = replay.animate(flight, tmp_path / "r.gif", max_frames=24, fps=8, dpi=60)
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 24
        assert im.size == (432, 288)  # 7.2 x 4.8 in at 60 dpi
        im.seek(23)
        last = np.asarray(im.convert("RGB"))
    assert out.stat().st_size < 3_000_000
    # the frames differ: MAVs move and the clock runs
    with Image.open(out) as im:
        first = np.asarray(im.convert("RGB"))
    assert (first != last).any()


def test_html_and_bad_formats(tmp_path: Path) -> None:
    scn = load_scenario(GRID10, ["mission.segments=2"])
    flight = replay.reconstruct(scn, 0)
    html = replay.animate(flight, tmp_path / "r.html", max_frames=4, dpi=40)
    text = html.read_text()
    # the interactive viewer (tests/unit/test_viewer.py), not a film of frames
    assert "<img" not in text
    data = json.loads(text.split('type="application/json">', 1)[1].split("</script>", 1)[0])
    assert data["record"]["flight_time_s"] == flight.record.flight_time_s
    with pytest.raises(InputError, match="format"):
        replay.animate(flight, tmp_path / "r.avi")
    with pytest.raises(InputError, match="max_frames"):
        replay.animate(flight, tmp_path / "r.gif", max_frames=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]  # no temporary left


def test_java_tour_is_rebuilt_from_its_trace(tmp_path: Path) -> None:
    scn = load_scenario(SCENARIOS / "java-grid10.yaml", ["errors.recognition=0.3"])
    flight = replay.reconstruct(scn, 1)
    rec = flight.record
    assert rec is not None
    assert rec == simulate(scn, [1], engine="des").records[0]
    # the rebuilt walk has the record's rounds, length, duration and energy
    walk = flight.keys[0]
    assert len(walk) == rec.rounds + 1
    steps = np.hypot(np.diff(walk[:, 1]), np.diff(walk[:, 2]))
    assert math.isclose(steps.sum(), rec.distance_m, rel_tol=1e-9)
    assert math.isclose(walk[-1, 0], rec.flight_time_s, rel_tol=1e-9)
    # the mavsim-java energy is the original's W·m (energy_wm_per_mav), per MAV
    swarm_wm = rec.energy_wm_per_mav * rec.swarm_size
    assert math.isclose(flight.energy_j(rec.flight_time_s), swarm_wm, rel_tol=1e-9)
    # it ends on the tour's last landmark, and the swarm never splits
    end = flight.terrain.positions()[flight.mission.waypoints[-1]]
    assert np.allclose(flight.positions(rec.flight_time_s).mean(axis=0), end)
    assert {int(g) for g in walk[:, 3]} == {0}
    out = replay.animate(flight, tmp_path / "j.gif", max_frames=12, dpi=50)
    with Image.open(out) as im:
        assert im.n_frames == 12


def test_mp4_needs_ffmpeg(tmp_path: Path) -> None:
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        pytest.skip(reason="ffmpeg is installed: the MP4 path is exercised elsewhere")
    flight = replay.reconstruct(load_scenario(GRID10, ["mission.segments=2"]), 0)
    with pytest.raises(InputError, match="ffmpeg"):
        replay.animate(flight, tmp_path / "r.mp4")


def test_cli_replay(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "flight.gif"
    code = main(
        [
            "replay",
            str(GRID10),
            "--seed",
            "7",
            "--set",
            "swarm.size=3",
            "--max-frames",
            "10",
            "--dpi",
            "50",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "replication 0, seed 7" in printed
    # the simulated time in the one formatter's digits ("110 s", not a format of its own)
    flight = replay.reconstruct(load_scenario(GRID10, ["swarm.size=3", "run.seed=7"]), 0)
    assert flight.record is not None
    simulated = format_metric("flight_time_s", flight.record.flight_time_s)
    assert f", {simulated} s simulated, " in printed
    with Image.open(out) as im:
        assert im.n_frames == 10
    assert main(["replay", str(tmp_path / "none.yaml"), "-o", str(out)]) == 2


@pytest.mark.slow
def test_carleton_sized_replay(shared_data: Path, tmp_path: Path) -> None:
    """A 3511-node street map: a full-length GIF of a few MB (its time is a benchmark)."""
    scn = load_scenario(
        SCENARIOS / "carleton.yaml",
        ["errors.recognition=0.25"],
        terrain=str(shared_data / "mavsim-java" / "carleton"),
    )
    out, flight = replay.replay(scn, tmp_path / "c.gif", max_frames=150)
    assert flight.terrain.graph.number_of_nodes() == 3511
    with Image.open(out) as im:
        assert im.n_frames == 150
    assert out.stat().st_size < 5_000_000
