"""The flight viewer in a real headless Chromium (Debian's package), network disabled.

The page is driven over the DevTools protocol (tests/browser/cdp.py): real mouse clicks and
key presses, the counters read from the page and compared with the replication's records.
Skips with the reason where no Chromium is installed (``make install-browser``).
"""

from __future__ import annotations

import io
import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cdp import Page, find_chromium
from conftest import SCENARIOS
from PIL import Image

from mavsim import replay
from mavsim.scenario import load_scenario
from mavsim.sim import simulate
from mavsim.viewer import write_html

pytest.importorskip("websocket", reason="websocket-client is not installed (pip: .[dev])")
CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium on this machine: `make install-browser` installs Debian's chromium",
)

#: A 100 m disk radio with loss and neighbour alternatives: groups split and get lost.
SPLITTY = [
    "errors.recognition=0.3",
    "errors.advice=0.3",
    "errors.alternatives=neighbours",
    "radio.model=disk",
    "radio.range_m=100",
    "radio.loss=0.05",
    "radio.latency_s=0.01",
    "swarm.size=7",
]
COUNTERS = (
    "clock",
    "n-flying",
    "n-arrived",
    "n-lost",
    "n-wrong-landmark",
    "n-decisions",
    "n-wrong",
    "n-splits",
)


@pytest.fixture(scope="module")
def browser() -> Iterator[Page]:
    """One Chromium for the module (each start costs about a second), offline."""
    assert CHROMIUM is not None
    p = Page(CHROMIUM)
    try:
        p.send("Page.enable")
        p.send("Runtime.enable")
        p.send("Log.enable")
        p.send("Network.enable")
        # no network at all: a page that needed a CDN would fail to load it
        p.send(
            "Network.emulateNetworkConditions",
            offline=True,
            latency=0,
            downloadThroughput=-1,
            uploadThroughput=-1,
        )
        yield p
    finally:
        p.close()


@pytest.fixture
def page(browser: Page) -> Page:
    """The browser's page, emptied: on about:blank, the events of earlier tests dropped
    (so that a test sees only its own errors and load events)."""
    browser.send("Page.navigate", url="about:blank")
    browser.wait_event("Page.loadEventFired")
    browser.events.clear()
    return browser


def _splitting_flight() -> replay.Flight:
    scn = load_scenario(SCENARIOS / "grid10.yaml", SPLITTY)
    for rep in range(20):
        flight = replay.reconstruct(scn, rep)
        assert flight.record is not None
        if flight.record.splits > 0 and flight.record.mavs_lost > 0:
            return flight
    raise AssertionError("no replication of 20 split and lost MAVs at p = q = 0.3")


def _open(page: Page, html: Path) -> float:
    t0 = time.perf_counter()
    page.send("Page.navigate", url=html.resolve().as_uri())
    page.wait_event("Page.loadEventFired")
    return time.perf_counter() - t0


def _counters(page: Page) -> dict[str, str]:
    return page.js(
        "Object.fromEntries(" + json.dumps(COUNTERS) + ".map(i => "
        "[i, document.getElementById(i).textContent]))"
    )


def _seek(page: Page, time_s: float) -> None:
    # a slider moved by the user fires "input" with its new value
    page.js(
        f"(() => {{ const s = document.getElementById('time'); s.value = '{time_s}';"
        " s.dispatchEvent(new Event('input')); })()"
    )


def _problems(page: Page) -> list[Any]:
    """Console errors, uncaught exceptions, failed or non-local requests."""
    bad = []
    for ev in page.events:
        method, params = ev["method"], ev.get("params", {})
        failed = method in ("Runtime.exceptionThrown", "Network.loadingFailed")
        console = method == "Runtime.consoleAPICalled" and params.get("type") == "error"
        logged = method == "Log.entryAdded" and params["entry"]["level"] == "error"
        remote = method == "Network.requestWillBeSent" and not params["request"]["url"].startswith(
            ("file:", "data:", "about:")
        )
        if failed or console or logged or remote:
            bad.append(ev)
    return bad


def _not_blank(png: bytes) -> np.ndarray:
    with Image.open(io.BytesIO(png)) as im:
        rgb = np.asarray(im.convert("RGB"))
    assert rgb.shape[0] > 300
    assert rgb.shape[1] > 600
    colours = np.unique(rgb.reshape(-1, 3), axis=0)
    assert len(colours) > 50, "the screenshot has almost no colours"
    assert float(rgb.std()) > 10.0, "the screenshot is nearly uniform"
    return rgb


def _street_pixels(rgb: np.ndarray) -> int:
    # streets are drawn light blue-grey (#c3cfdf) and so are their anti-aliased edges
    # toward white; text and landmarks are neutral grey, trails are saturated
    r, b = rgb[..., 0].astype(int), rgb[..., 2].astype(int)
    return int(((r >= 190) & (b - r >= 6) & (b - r <= 30)).sum())


def test_viewer_in_chromium(page: Page, tmp_path: Path) -> None:
    flight = _splitting_flight()
    rec = flight.record
    assert rec is not None
    trace = simulate(flight.scenario, [flight.replication], engine="des", trace=True).decisions
    html = write_html(flight, tmp_path / "flight.html")
    _open(page, html)
    _not_blank(page.screenshot(tmp_path / "start.png"))
    start = _counters(page)
    assert start["clock"] == "0.0"
    assert start["n-flying"] == str(rec.swarm_size)

    # play advances the clock (a real click on the button)
    page.click("#play")
    time.sleep(0.8)
    page.click("#play")  # pause
    played = float(page.js("document.getElementById('map').dataset.time"))
    assert played > 0.0
    assert float(_counters(page)["clock"]) == pytest.approx(played, abs=0.051)

    # the slider seeks: the counters at that time are the records' up to then
    split_s = float(flight.split_times_s[0])
    _seek(page, split_s + 0.5)
    at = _counters(page)
    assert float(at["clock"]) == pytest.approx(split_s + 0.5, abs=0.051)
    t = split_s + 0.5
    assert int(at["n-decisions"]) == sum(d.time_s <= t for d in trace)
    assert int(at["n-splits"]) == int((flight.split_times_s <= t).sum()) >= 1
    # the follow camera keeps every flying MAV in view
    flying = int(at["n-flying"])
    assert flying >= 1
    assert page.js("document.getElementById('map').dataset.mavsInView") == str(flying)
    _not_blank(page.screenshot(tmp_path / "split.png"))

    # the End key: the counters equal the replication's record
    page.key("End", "End", 35)
    end = _counters(page)
    assert float(end["clock"]) == pytest.approx(rec.flight_time_s, abs=0.051)
    assert int(end["n-flying"]) == 0
    assert int(end["n-decisions"]) == rec.group_decisions == len(trace)
    assert int(end["n-wrong"]) == sum(not d.correct for d in trace)
    assert int(end["n-splits"]) == rec.splits
    assert int(end["n-lost"]) == rec.mavs_lost
    arrived = int(end["n-arrived"])
    assert arrived + int(end["n-lost"]) + int(end["n-wrong-landmark"]) == rec.swarm_size
    assert (arrived == rec.swarm_size) == rec.success_all
    assert (arrived >= math.ceil(rec.swarm_size / 2)) == rec.success_majority
    joules = float(page.js("document.getElementById('energy-swarm').dataset.joules"))
    # the page adds pieces exported to the millijoule
    half_mj = 0.0005 * len(flight.energy_pieces)
    assert joules == pytest.approx(rec.energy_j_swarm, abs=half_mj + 1e-3)
    end_png = _not_blank(page.screenshot(tmp_path / "end.png"))

    # a toggled layer disappears: no street drawn, no street pixel left
    assert _street_pixels(end_png) > 300
    page.click("#layer-streets")
    assert page.js("document.getElementById('map').dataset.streets") == "0"
    no_streets = _not_blank(page.screenshot(tmp_path / "no-streets.png"))
    assert _street_pixels(no_streets) < _street_pixels(end_png) / 20

    assert _problems(page) == []
    for name in ("start.png", "split.png", "end.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_keys_step_through_decisions(page: Page, tmp_path: Path) -> None:
    flight = _splitting_flight()
    html = write_html(flight, tmp_path / "flight.html")
    _open(page, html)
    times = sorted({round(d.time_s, 3) for d in flight.decisions})
    page.key("ArrowRight", "ArrowRight", 39)
    assert float(page.js("document.getElementById('map').dataset.time")) == pytest.approx(
        times[0], abs=1e-3
    )
    page.key("ArrowRight", "ArrowRight", 39)
    assert float(page.js("document.getElementById('map').dataset.time")) == pytest.approx(
        times[1], abs=1e-3
    )
    page.key("ArrowLeft", "ArrowLeft", 37)
    assert float(page.js("document.getElementById('map').dataset.time")) == pytest.approx(
        times[0], abs=1e-3
    )
    # the vote panel shows that decision: its votes, quorum and outcome
    vote = page.js("document.getElementById('vote').textContent")
    assert "quorum: 4 of 7" in vote
    assert "outcome:" in vote
    # speed: + twice from the default, then - once
    before = page.js("document.getElementById('speed').value")
    page.key("+", "Equal", 187)
    page.key("+", "Equal", 187)
    page.key("-", "Minus", 189)
    after = page.js("document.getElementById('speed').value")
    speeds = [0.25, 0.5, 1, 2, 4, 8, 16, 32, 64]
    assert speeds.index(float(after)) == speeds.index(float(before)) + 1
    assert _problems(page) == []


@pytest.mark.slow
def test_carleton_viewer_is_small_and_quick(page: Page, shared_data: Path, tmp_path: Path) -> None:
    """The carleton map (3511 nodes) and a 10-segment mission: under 2 MB, open in 2 s."""
    scn = load_scenario(
        SCENARIOS / "carleton.yaml", terrain=str(shared_data / "mavsim-java" / "carleton")
    )
    flight = replay.reconstruct(scn, 1)
    rec = flight.record
    assert rec is not None
    html = write_html(flight, tmp_path / "carleton.html")
    assert html.stat().st_size < 2_000_000
    wall = _open(page, html)
    page.click("#play")
    time.sleep(0.5)
    assert float(page.js("document.getElementById('map').dataset.time")) > 0
    assert wall < 2.0, f"the page took {wall:.2f} s to load"
    page.key("End", "End", 35)
    end = _counters(page)
    assert int(end["n-splits"]) == rec.splits == 6
    assert int(end["n-lost"]) == rec.mavs_lost == 6
    _not_blank(page.screenshot(tmp_path / "carleton-end.png"))
    assert _problems(page) == []


def test_sweep_page_picks_a_cell_and_a_replication(page: Page, tmp_path: Path) -> None:
    from mavsim.cli import main

    folder = tmp_path / "sweep"
    argv = ["sweep", str(SCENARIOS / "grid10.yaml"), "--grid", "swarm.size=3,5"]
    assert main([*argv, "--replications", "2", "--workers", "1", "--out", str(folder)]) == 0
    out = tmp_path / "view.html"
    assert main(["view", str(folder), "--replication", "0-1", "-o", str(out)]) == 0
    _open(page, out)
    assert page.js("document.getElementById('sweep').hidden") is False
    assert "replication 0" in page.js("document.getElementById('title').textContent")
    # pick cell 1 (5 MAVs), replication 1: the page reloads on that flight
    page.js(
        "(() => { const p = document.getElementById('pick'); p.value = '3';"
        " p.dispatchEvent(new Event('change')); })()"
    )
    page.wait_event("Page.loadEventFired")
    time.sleep(0.2)
    assert "replication 1" in page.js("document.getElementById('title').textContent")
    assert page.js("document.getElementById('n-flying').textContent") == "5"
    row = page.js("document.getElementById('sweep-row').textContent")
    assert "swarm_size5" in row
    _not_blank(page.screenshot(tmp_path / "sweep.png"))
    assert _problems(page) == []
