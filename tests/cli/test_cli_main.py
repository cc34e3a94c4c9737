"""The top-level command line: help, version, exit codes for bad arguments."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

from mavsim import __version__
from mavsim.cli import COMMANDS, main


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"mavsim {__version__}"


def test_help_lists_every_registered_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


@pytest.mark.parametrize("name", COMMANDS)
def test_each_command_has_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    assert f"mavsim {name}" in capsys.readouterr().out


def test_no_command_is_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().err


def test_unknown_command_one_line_exit_2() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mavsim", "fly-to-the-moon"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("mavsim: error:")
    assert "invalid choice" in last


def test_theory_cli_tie_policies_are_the_theory_modules() -> None:
    from mavsim import theory
    from mavsim.cli import theory as theory_cli

    assert theory_cli.TIE_POLICIES == theory.TIE_POLICIES


def test_building_the_parser_imports_no_heavy_module() -> None:
    """`mavsim --help` stays fast: scipy, osmnx and matplotlib load only when needed."""
    code = (
        "import sys; from mavsim.cli import build_parser; build_parser(); "
        "print(sorted(m for m in ('scipy', 'osmnx', 'matplotlib', 'simpy') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"


def test_plan_cli_objectives_are_the_planners() -> None:
    from mavsim import plan
    from mavsim.cli import plan as plan_cli

    assert plan_cli.OBJECTIVES == plan.OBJECTIVES


def test_no_help_text_shows_a_doubled_percent(capsys: pytest.CaptureFixture[str]) -> None:
    """``%%`` is argparse's escape in ``help=``; in a ``description`` it would print as is."""
    from mavsim.cli import COMMANDS, main

    for name in COMMANDS:
        with pytest.raises(SystemExit):
            main([name, "--help"])
        assert "%%" not in capsys.readouterr().out, name


def test_missing_inputs_are_refused_before_the_heavy_libraries_load(
    tmp_path: pathlib.Path,
) -> None:
    """A missing results folder or scenario, or plan without --p, is one line and exit 2
    before pandas, matplotlib or scipy load (each took about 0.8 s to refuse)."""
    from conftest import refusals_loading

    refusals = [
        (["plot", "--kind", "error-vs-m", "MISSING"], "MISSING: no such results folder or file"),
        (["plot", "--kind", "map", "MISSING.yaml"], "map: MISSING.yaml: no such scenario file"),
        (["plan", "--target", "0.9"], "without a scenario give --p, --q, --k"),
        (
            ["plan", "--target", "0.9", "--p", "0.1", "--q", "0.1", "--k", "3", "--terrain", "x"],
            "--terrain needs a SCENARIO.yaml",
        ),
    ]
    got = refusals_loading([a for a, _ in refusals], ("pandas", "matplotlib", "scipy"), tmp_path)
    for (argv, message), (code, err, loaded) in zip(refusals, got, strict=True):
        assert code == 2, (argv, err)
        assert message in err, (argv, err)
        assert err.count("\n") == 1, (argv, err)
        assert loaded == [], f"{' '.join(argv)} loaded {loaded} before refusing: {err}"
    assert list(tmp_path.iterdir()) == []
