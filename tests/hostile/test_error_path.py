"""The one error path of the entry point, --debug / MAVSIM_DEBUG, and terminal progress."""

from __future__ import annotations

import errno
import os
import pty
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from mavsim.cli import describe_error
from mavsim.errors import InputError, ScenarioError


@pytest.mark.parametrize(
    ("exc", "code", "words"),
    [
        (OSError(errno.ENOSPC, "No space left on device", "/data/x"), 1, "/data/x: No space"),
        (OSError(errno.EDQUOT, "Disk quota exceeded", "q"), 1, "q: Disk quota"),
        (OSError(errno.EIO, "Input/output error"), 1, "Input/output error"),
        (OSError(errno.EACCES, "Permission denied", "/etc/x"), 2, "/etc/x: Permission denied"),
        (FileNotFoundError(errno.ENOENT, "No such file or directory", "a.yaml"), 2, "a.yaml"),
        (MemoryError(), 2, "out of memory"),
        (ValueError("could not convert string to float: 'abc'"), 2, "ValueError: could not"),
        (OverflowError("int too large"), 2, "OverflowError: int too large"),
        (InputError("--seed 1: bad"), 2, "--seed 1: bad"),
        (RuntimeError("boom"), 1, "internal error (RuntimeError: boom)"),
    ],
)
def test_describe_error(exc: BaseException, code: int, words: str) -> None:
    message, got = describe_error(exc)
    assert got == code
    assert words in message
    assert "\n" not in message


def test_scenario_errors_keep_their_lines() -> None:
    from mavsim.errors import Problem

    exc = ScenarioError(
        [Problem("a.yaml", 1, 2, "swarm.size", "bad"), Problem("a.yaml", 3, 4, "k", "x")]
    )
    message, code = describe_error(exc)
    assert code == 2
    assert message.splitlines() == ["a.yaml:1:2: swarm.size: bad", "a.yaml:3:4: k: x"]


def _graphml_with_negative_length(tmp_path: Path) -> Path:
    import networkx as nx

    g = nx.Graph(mavsim_terrain=1, notes="[]", landmark_flags="[]")
    g.add_node("a", x=0.0, y=0.0)
    g.add_node("b", x=1.0, y=0.0)
    g.add_edge("a", "b", length_m=-5.0)
    path = tmp_path / "bad.graphml"
    nx.write_graphml(g, path)
    return path


def _mavsim(args: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    full = {k: v for k, v in os.environ.items() if not k.startswith("MAVSIM_")}
    full.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "mavsim", *args],
        capture_output=True,
        text=True,
        env=full,
        timeout=120,
        check=False,
    )


@pytest.fixture(scope="module")
def refused_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[list[str], subprocess.CompletedProcess]:
    """A ``mavsim run`` refused for a bad terrain, without --debug: its arguments and
    outcome (read by both cases below)."""
    tmp_path = tmp_path_factory.mktemp("refused")
    scenario = tmp_path / "s.yaml"
    scenario.write_text("swarm: {size: 3}\nmission: {segments: 1}\n")
    terrain = _graphml_with_negative_length(tmp_path)
    args = ["run", str(scenario), "--terrain", str(terrain), "--out", str(tmp_path / "o")]
    return args, _mavsim(args)


@pytest.mark.parametrize("how", ["--debug", "MAVSIM_DEBUG=1"])
def test_traceback_only_when_asked(
    refused_run: tuple[list[str], subprocess.CompletedProcess], how: str
) -> None:
    args, quiet = refused_run
    assert quiet.returncode == 2
    assert "Traceback" not in quiet.stderr
    assert quiet.stderr.count("\n") == 1
    if how == "--debug":
        loud = _mavsim(["--debug", *args])
    else:
        loud = _mavsim(args, {"MAVSIM_DEBUG": "1"})
    assert loud.returncode == 2
    assert "Traceback (most recent call last)" in loud.stderr
    # the one line still ends the output
    assert loud.stderr.strip().splitlines()[-1] == quiet.stderr.strip()
    assert "length_m -5" in quiet.stderr


def _stderr_on_a_terminal(
    args: list[str], env: dict[str, str], timeout_s: float
) -> tuple[int, str]:
    """Run mavsim with stderr on a pseudo-terminal; return the exit code and what it drew."""
    leader, follower = pty.openpty()
    full = {k: v for k, v in os.environ.items() if not k.startswith("MAVSIM_")}
    full.update(env, COLUMNS="200")
    proc = subprocess.Popen(
        [sys.executable, "-m", "mavsim", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=follower,
        env=full,
    )
    os.close(follower)
    chunks: list[bytes] = []

    def read() -> None:
        while True:
            try:
                data = os.read(leader, 4096)
            except OSError:
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        code = proc.wait(timeout=timeout_s)
    finally:
        proc.kill()
    reader.join(2)
    os.close(leader)
    return code, b"".join(chunks).decode(errors="replace")


def test_a_large_landmark_graph_shows_progress(tmp_path: Path) -> None:
    scenario = tmp_path / "s.yaml"
    # 200 x 200 = 40,000 landmarks: the compiled searches take about a second, longer
    # than the bar's first redraw (a 40 x 40 grid now builds before any bar is drawn)
    scenario.write_text(
        "terrain: {rows: 200, cols: 200}\nswarm: {size: 3}\nmission: {segments: 2}\n"
    )
    code, drawn = _stderr_on_a_terminal(
        ["show", str(scenario)], {"MAVSIM_CACHE_DIR": str(tmp_path / "c")}, 120
    )
    assert code == 0, drawn
    assert "building the landmark graph of grid200x200" in drawn
    assert "/40000 landmarks" in drawn


def test_a_download_shows_progress_and_stops_at_the_deadline(tmp_path: Path) -> None:
    from hostile.test_hostile_corpus import _Trickle

    server = _Trickle()
    scenario = tmp_path / "s.yaml"
    scenario.write_text("terrain: {kind: osm, bbox: [7, 45, 7.01, 45.01]}\n")
    started = time.monotonic()
    try:
        code, drawn = _stderr_on_a_terminal(
            ["show", str(scenario)],
            {
                "MAVSIM_OSM_TIMEOUT_S": "1",
                "MAVSIM_OVERPASS_URL": f"{server.url}/api",
                "MAVSIM_CACHE_DIR": str(tmp_path / "c"),
                "NO_PROXY": "127.0.0.1,localhost",
            },
            60,
        )
    finally:
        server.close()
    assert code == 2, drawn
    assert time.monotonic() - started < 20
    assert "downloading bbox [7.0, 45.0, 7.01, 45.01]" in drawn
    assert "deadline of 1 s" in drawn
