"""Progress of the long stages (terrain build, landmark graph, next-hop tables): drawn on a
terminal, silent off one and under a command's ``--quiet``."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import pytest

from mavsim import progress
from mavsim.progress import set_stage_bars, stage_progress

REPO = Path(__file__).resolve().parents[2]


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def _stage_bars_back_on() -> object:
    yield
    set_stage_bars(True)


def test_stage_bar_draws_on_a_terminal_only_when_allowed_and_worth_it() -> None:
    tty = _Tty()
    bar = stage_progress(
        10, "landmarks", "building the landmark graph of g", stream=tty, min_interval_s=0.0
    )
    bar.update(4)
    bar.close()
    assert "4/10 landmarks" in tty.getvalue()
    assert "building the landmark graph of g" in tty.getvalue()
    for kwargs in ({"worth": False}, {}):
        if not kwargs:
            set_stage_bars(False)  # a command's --quiet
        silent = _Tty()
        bar = stage_progress(10, "x", "a stage", stream=silent, min_interval_s=0.0, **kwargs)
        bar.update(10)
        bar.close()
        assert silent.getvalue() == ""
        assert bar.done == 10
    set_stage_bars(True)
    piped = io.StringIO()
    bar = stage_progress(10, "x", "a stage", stream=piped, min_interval_s=0.0)
    bar.update(10)
    bar.close()
    assert piped.getvalue() == ""


def test_landmark_graph_shows_its_progress_and_quiet_silences_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from mavsim.terrain.grid import grid_terrain
    from mavsim.terrain.landmarks import build_landmark_graph

    monkeypatch.setattr(progress, "STAGE_MIN_INTERVAL_S", 0.0)
    t = grid_terrain(30, 30, 100.0)  # 900 landmarks: several batches of searches
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    build_landmark_graph(t, sorted(t.graph.nodes))
    assert "building the landmark graph of grid30x30" in tty.getvalue()
    set_stage_bars(False)
    quiet = _Tty()
    monkeypatch.setattr(sys, "stderr", quiet)
    build_landmark_graph(t, sorted(t.graph.nodes))
    assert quiet.getvalue() == ""


@pytest.mark.parametrize(("quiet", "allowed"), [(True, False), (False, True)])
def test_run_quiet_turns_the_stage_bars_off(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, quiet: bool, allowed: bool
) -> None:
    """The command runs with the bars ``not --quiet``, then puts the caller's back."""
    from mavsim.cli import main

    set_stage_bars(not allowed)
    seen: list[bool] = []

    def record(enabled: bool) -> bool:
        seen.append(bool(enabled))
        return set_stage_bars(enabled)

    monkeypatch.setattr(progress, "set_stage_bars", record)
    args = [
        "run",
        str(REPO / "scenarios" / "grid10.yaml"),
        "-r",
        "2",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main([*args, "--quiet"] if quiet else args) == 0
    assert seen == [allowed, not allowed]  # as --quiet asks for the command, then put back
    assert progress._STAGE_BARS[0] is (not allowed)


def test_next_hops_many_equals_next_hops() -> None:
    from mavsim.sim.prepare import StreetIndex
    from mavsim.terrain.grid import grid_terrain

    t = grid_terrain(6, 7, 50.0)
    many = StreetIndex.from_terrain(t).next_hops_many([3, 0, 3, 17])
    one = StreetIndex.from_terrain(t)
    for target, table in zip([3, 0, 3, 17], many, strict=True):
        assert np.array_equal(table, one.next_hops(target))


def test_a_quiet_command_run_in_process_leaves_the_bars_as_they_were(tmp_path: Path) -> None:
    """``main([..., "--quiet"])`` from a notebook or a test silences its own stages only.

    The setting used to stay off after the command returned, so every later stage in the
    same process (and an order-dependent test) drew nothing.
    """
    from mavsim.cli import main

    scenario = REPO / "scenarios" / "grid10.yaml"
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--replications", "2", "--quiet", "--out", str(out)]) == 0
    assert main(["run", str(tmp_path / "missing.yaml"), "--quiet"]) == 2  # an error path too
    tty = _Tty()
    bar = stage_progress(10, "landmarks", "after the command", stream=tty, min_interval_s=0.0)
    bar.update(4)
    bar.close()
    assert "4/10 landmarks" in tty.getvalue()
