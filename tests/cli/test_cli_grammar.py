"""One command-line grammar: the conventions every command's parser follows, options that
apply to some kinds only, the help's order and examples (README, "Commands")."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest

from mavsim.cli import COMMANDS, build_parser, main

#: The choices of --format everywhere.
FORMATS = ("text", "csv", "json")

#: Commands that simulate: each takes --seed N.
SIMULATING = ("run", "show", "sweep", "plot", "replay", "plan", "paper")
#: Commands that do not, and why (a new command must be put in one list or the other).
NOT_SIMULATING = {
    "validate": "plans replication 0 to check the mission, simulates nothing",
    "report": "reads a folder",
    "view": "re-simulates the flights of a folder with the folder's own seeds",
    "theory": "closed forms",
}
#: Commands that print a table: each takes --format text|csv|json.
TABLES = ("run", "show", "sweep", "report", "theory", "plan")
#: The order of `mavsim --help`: what a newcomer needs first.
NEWCOMER_ORDER = (
    "run",
    "validate",
    "show",
    "sweep",
    "report",
    "plot",
    "replay",
    "view",
    "theory",
    "plan",
    "paper",
)


def _parsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


PARSERS = _parsers()


def _option(parser: argparse.ArgumentParser, flag: str) -> argparse.Action | None:
    return next((a for a in parser._actions if flag in a.option_strings), None)


def test_every_command_is_classified() -> None:
    assert set(SIMULATING) | set(NOT_SIMULATING) == set(COMMANDS)
    assert not set(SIMULATING) & set(NOT_SIMULATING)


@pytest.mark.parametrize("name", SIMULATING)
def test_every_simulating_command_takes_seed(name: str) -> None:
    action = _option(PARSERS[name], "--seed")
    assert action is not None, f"mavsim {name} has no --seed"
    assert action.type is int
    assert action.metavar == "N"


@pytest.mark.parametrize("name", TABLES)
def test_every_table_command_takes_format(name: str) -> None:
    action = _option(PARSERS[name], "--format")
    assert action is not None, f"mavsim {name} has no --format"
    assert tuple(action.choices or ()) == FORMATS
    assert action.default == "text"
    alias = _option(PARSERS[name], "--json")
    if alias is not None:  # kept where it existed: the same as --format json
        assert alias.dest == "format"
        assert getattr(alias, "const", None) == "json"


@pytest.mark.parametrize("name", COMMANDS)
def test_out_is_a_folder_and_o_a_file(name: str) -> None:
    """--out DIR names a folder and -o FILE a file; the old spellings stay hidden aliases."""
    for action in PARSERS[name]._actions:
        hidden = action.help == argparse.SUPPRESS
        if "--out" in action.option_strings and not hidden:
            assert action.metavar == "DIR", f"{name} --out"
        if "-o" in action.option_strings and not hidden:
            assert action.metavar == "FILE", f"{name} -o"
        if hidden and {"-o", "--out"} & set(action.option_strings):
            # a deprecated alias: still works, says what replaces it
            assert type(action).__name__ == "DeprecatedAlias", name


def test_json_alias_is_format_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    grid10 = str(Path(__file__).parents[2] / "scenarios" / "grid10.yaml")
    assert main(["show", grid10, "--json"]) == 0
    via_alias = json.loads(capsys.readouterr().out)
    assert main(["show", grid10, "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out) == via_alias


def test_run_old_o_still_names_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid10 = str(Path(__file__).parents[2] / "scenarios" / "grid10.yaml")
    out = tmp_path / "r"
    assert main(["run", grid10, "-r", "5", "-o", str(out), "-q"]) == 0
    assert (out / "summary.json").is_file()
    assert "-o is deprecated here, use --out DIR" in capsys.readouterr().err


def test_plot_old_out_still_names_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.png"
    assert main(["plot", "--kind", "gain", "--m", "2-3", "--out", str(out)]) == 0
    assert out.is_file()
    assert "--out is deprecated here, use -o/--output FILE" in capsys.readouterr().err


def test_sweep_seed_is_run_seed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--seed N on sweep gives the rows of --set run.seed=N."""
    import pandas as pd

    grid10 = str(Path(__file__).parents[2] / "scenarios" / "grid10.yaml")
    base = ["sweep", grid10, "--grid", "swarm.size=1,3", "-r", "3", "-j", "1", "-q"]
    assert main([*base, "--seed", "11", "--out", str(tmp_path / "a")]) == 0
    assert main([*base, "--set", "run.seed=11", "--out", str(tmp_path / "b")]) == 0
    capsys.readouterr()
    a = pd.read_csv(tmp_path / "a" / "summary.csv")
    b = pd.read_csv(tmp_path / "b" / "summary.csv")
    pd.testing.assert_frame_equal(a, b)
    assert main([*base, "--out", str(tmp_path / "c")]) == 0
    assert not pd.read_csv(tmp_path / "c" / "summary.csv")["seed"].equals(a["seed"])


# ------------------------------------------------------------------ kind-dependent options
#: A value for each kind-dependent option (None: a flag).
_VALUES = {
    "--metric": "recognition",
    "--x": "radio.range_m",
    "--m": "2-5",
    "--tie": "random",
    "--set": "swarm.size=3",
    "--terrain": "x.osm",
    "--seed": "3",
    "--replication": "1",
    "--title": "T",
    "--p": "0.1",
    "--q": "0.1",
    "--k": "3",
    "--fps": "5",
    "--max-frames": "9",
    "--camera": "fixed",
    "--dpi": "50",
    "--engine": "des",
    "--target-metric": "mission_success",
    "--max-replications": "50",
    "--dask-workers": "2",
    "--target": "0.05",
    "--log": None,
    "--no-routes": None,
    "--all": None,
    "--wide": None,
}


def _give(scope: Any) -> list[str]:
    if scope.flag == "RESULTS":
        return ["somewhere"]
    value = _VALUES[scope.flag]
    return [scope.flag] if value is None else [scope.flag, value]


def _cases() -> list[tuple[str, Any, list[str], str]]:
    """(command, scope, argv that uses the option where it does not apply, mode shown),
    from each command's table of kind-dependent options."""
    from mavsim.cli import plan, plot, replay, report, sweep, theory

    if not hasattr(plot, "SCOPES"):  # a version without the tables: none to walk
        return []

    cases = []
    for scope in plot.SCOPES:
        kind = next(k for k in plot.KINDS if k not in scope.kinds)
        argv = ["plot", "--kind", kind, "-o", "x.png"]
        argv = [*argv[:1], *_give(scope), *argv[1:]] if scope.flag == "RESULTS" else argv
        if scope.flag != "RESULTS":
            argv += _give(scope)
        cases.append(("plot", scope, argv, kind))
    for scope in theory.SCOPES:
        table = next(t for t in theory.TABLES if t not in scope.kinds)
        cases.append(("theory", scope, ["theory", "--table", table, *_give(scope)], table))
    for scope in replay.SCOPES:
        argv = ["replay", "s.yaml", "-o", "x.html", *_give(scope)]
        cases.append(("replay", scope, argv, ".html"))
    for scope in plan.SCOPES:
        argv = ["plan", "--p", "0.1", "--q", "0.1", "--k", "3", "--target", "0.9", *_give(scope)]
        cases.append(("plan", scope, argv, "without --verify"))
    for scope in report.SCOPES:
        cases.append(("report", scope, ["report", "d", "--format", "csv", *_give(scope)], "csv"))
    for scope in (*sweep.TARGET_SCOPES, *sweep.DASK_SCOPES):
        cases.append(("sweep", scope, ["sweep", "s.yaml", *_give(scope)], "without"))
    return cases


CASES = _cases()


@pytest.mark.parametrize(
    ("command", "scope", "argv", "mode"), CASES, ids=[f"{c[0]}{c[1].flag}" for c in CASES]
)
def test_an_option_that_does_not_apply_is_exit_2_naming_the_kinds(
    command: str,
    scope: Any,
    argv: list[str],
    mode: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)  # nothing may be written: the check comes first
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert captured.out == ""
    assert len(err.splitlines()) == 1
    assert err.startswith(f"mavsim {command}: error: {scope.flag} applies only to ")
    assert all(kind in err for kind in scope.kinds)
    assert mode in err.split(", not to ")[1]
    assert list(tmp_path.iterdir()) == []


def test_plot_energy_vs_m_log_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's example: --log draws nothing on energy-vs-m; it exited 0."""
    code = main(["plot", "nowhere", "--kind", "energy-vs-m", "--log"])
    assert code == 2
    assert "--log applies only to --kind error-vs-m" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["theory", "--table", "optimum", "--k", "5"],
        ["theory", "--table", "optimum", "--p", "0.3"],
        ["theory", "--table", "clt", "--k", "5", "--q", "0.1"],
        ["plan", "--p", "0.1", "--q", "0.1", "--k", "3", "--target", "0.9", "--engine", "des"],
    ],
)
def test_silently_ignored_options_are_refused(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    assert "applies only to" in capsys.readouterr().err


def test_plot_option_helps_name_their_kinds() -> None:
    """Each kind-dependent option of plot says in its help which kinds it is for."""
    from mavsim.cli import plot

    parser = PARSERS["plot"]
    for scope in plot.SCOPES:
        if scope.flag == "RESULTS":
            continue
        action = _option(parser, scope.flag)
        assert action is not None
        head = (action.help or "").split(":")[0]
        if head.startswith("all but"):
            missing = set(plot.KINDS) - set(scope.kinds)
            assert all(k in head for k in missing), scope.flag
        else:
            assert {k.strip() for k in head.split(",")} == set(scope.kinds), scope.flag


# ----------------------------------------------------------------------------- the help
def test_help_lists_commands_in_newcomer_order_with_one_example_each(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert COMMANDS == NEWCOMER_ORDER
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("commands,"))
    listed = [line.split()[0] for line in lines[start + 1 :] if line.startswith("  ") and
              not line.startswith("   ")]  # fmt: skip
    assert listed == list(NEWCOMER_ORDER)
    for name in NEWCOMER_ORDER:
        i = next(j for j, line in enumerate(lines) if line.startswith(f"  {name} "))
        assert len(lines[i].split(None, 1)[1]) > 10  # its one line
        assert lines[i + 1].strip().startswith(f"mavsim {name} ")  # its one example
    assert all(len(line) <= 100 for line in lines)


@pytest.mark.parametrize("name", COMMANDS)
def test_every_help_has_examples_that_parse(name: str) -> None:
    """Each example line of each --help is a valid command line for the real parser."""
    import shlex

    from mavsim.cli import help_examples

    examples = help_examples(PARSERS[name].epilog or "")
    assert any(e.split()[1] == name for e in examples), f"mavsim {name} --help: no example"
    parser = build_parser()
    for line in examples:
        argv = shlex.split(line.split(">")[0])[1:]
        args = parser.parse_args(argv)  # an argparse error would exit 2
        assert args.command == argv[0]
