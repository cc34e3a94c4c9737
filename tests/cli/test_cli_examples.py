"""Every example of every ``--help`` runs: in a scratch folder with the bundled scenarios,
in the order the help gives them (a sweep before the report of its folder), with few
replications. Those that take long (Dask, the paper) are in the slow tier."""

from __future__ import annotations

import argparse
import glob
import os
import shlex
import shutil
from pathlib import Path

import pytest
from conftest import HAVE_SHARED, SCENARIOS, SHARED_DATA

from mavsim.cli import COMMANDS, build_parser, main

#: Examples that take minutes, start a cluster or read the big reference maps: the slow
#: tier runs them.
SLOW = ("--dask", "mavsim paper", "../shared/data")


def _epilog(name: str) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name].epilog or ""


def cheap(argv: list[str]) -> list[str]:
    """The example with few replications, small frames: the same options, less work."""
    command = argv[0]
    if command in ("run", "sweep"):
        argv = [*argv, "--replications", "6"]
        if command == "sweep" and "--workers" not in argv and "--dask" not in argv:
            argv += ["--workers", "1"]
    if command == "plan" and "--verify" in argv:
        argv[argv.index("--verify") + 1] = "20"
    if command == "replay" and not argv[argv.index("-o") + 1].endswith(".html"):
        argv += ["--max-frames", "3", "--dpi", "20"]
    if command == "view":
        argv = [a if a != "0-4" else "0-1" for a in argv]
    if command == "paper":
        argv += ["--replications", "2", "--maps", "grid10"]
    return argv


def _argv(line: str) -> list[str] | None:
    """The argv of an example line (None when its data are absent on this machine)."""
    line = line.split(">")[0]  # a shell redirect of the output
    if "../shared/data" in line:
        if not HAVE_SHARED:
            return None
        line = line.replace("../shared/data", str(SHARED_DATA))
    argv = []
    for word in shlex.split(line)[1:]:
        matches = sorted(glob.glob(word)) if "*" in word else [word]
        argv += matches
    return argv


def _run_examples(name: str, slow: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> int:
    (tmp_path / "scenarios").symlink_to(SCENARIOS)
    monkeypatch.chdir(tmp_path)
    from mavsim.cli import help_examples

    ran = 0
    for line in help_examples(_epilog(name)):
        if any(mark in line for mark in SLOW) != slow:
            continue
        argv = _argv(line)
        if argv is None:
            continue
        if ".mp4" in line and shutil.which("ffmpeg") is None:
            continue
        code = main(cheap(argv))
        assert code == 0, f"{line!r} exited {code}"
        ran += 1
    return ran


@pytest.mark.parametrize("name", COMMANDS)
def test_every_help_example_runs(
    name: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("MPLBACKEND", "Agg")
    ran = _run_examples(name, False, tmp_path, monkeypatch)
    capsys.readouterr()
    if name != "paper":
        assert ran >= 1, f"mavsim {name} --help: no example ran"


@pytest.mark.slow
@pytest.mark.parametrize("name", COMMANDS)
def test_every_slow_help_example_runs(
    name: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("MAVSIM_SHARED_DATA", os.fspath(tmp_path / "no-shared-data"))
    _run_examples(name, True, tmp_path, monkeypatch)
    capsys.readouterr()
