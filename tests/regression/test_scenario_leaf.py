"""The scenario spec depends on no engine and no command line; library messages name keys.

Two faults of the old tree (issue 17): validating a ``sweep:`` range went through
``mavsim.batch.parse_grid_item``, which imported ``mavsim.cli._common`` (the configuration
depended on the command line, and validating a file loaded numpy and the sweep machinery);
and library errors spoke of command-line options (``--set``, ``--terrain``, ``--grid``,
``--engine``...) that a Python caller never typed. The command line now adds its option
names itself. These tests use only names that exist before and after the change.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO

from mavsim import batch
from mavsim.cli import main
from mavsim.errors import InputError, ScenarioError
from mavsim.scenario import infer_terrain_spec, load_scenario

#: Modules a scenario check must not load: engines, sweeps, the command line, graph code.
HEAVY = (
    "mavsim.batch",
    "mavsim.cli",
    "mavsim.cli._common",
    "mavsim.sim",
    "mavsim.terrain.landmarks",
    "networkx",
    "numpy",
    "osmnx",
)


def loaded_after(code: str) -> list[str]:
    """The :data:`HEAVY` modules present after running ``code`` in a fresh interpreter."""
    probe = f"import sys\n{code}\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=REPO
    )
    return ast.literal_eval(done.stdout.strip().splitlines()[-1])


def test_a_sweep_range_is_validated_without_the_sweeps_or_the_command_line() -> None:
    code = (
        "from mavsim.scenario import scenario_from_dict\n"
        "s = scenario_from_dict({'sweep': {'swarm.size': '1-5:2'}})\n"
        "assert s.sweep == {'swarm.size': (1, 3, 5)}, s.sweep"
    )
    assert loaded_after(code) == []


def test_terrain_checks_load_no_graph_library() -> None:
    """Every terrain source's key and file checks run from the light registry."""
    code = (
        "from mavsim.errors import ScenarioError\n"
        "from mavsim.scenario import scenario_from_dict\n"
        "for t in ({'kind': 'osm', 'place': 'x'}, {'kind': 'graphml'}, {'kind': 'legacy'},\n"
        "          {'kind': 'grid', 'rows': 3, 'cols': 3}, {'kind': 'osm'}):\n"
        "    try:\n"
        "        scenario_from_dict({'terrain': t})\n"
        "    except ScenarioError:\n"
        "        pass"
    )
    assert loaded_after(code) == []


def test_override_problems_do_not_name_the_set_option(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("swarm: {size: 3}\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["swarm.size=0"])
    (problem,) = info.value.problems
    assert problem.key == "swarm.size"
    assert "--" not in str(problem)


def test_terrain_path_errors_do_not_name_the_terrain_option(tmp_path: Path) -> None:
    (tmp_path / "map.csv").touch()
    with pytest.raises(InputError) as info:
        infer_terrain_spec(tmp_path / "map.csv")
    assert "cannot tell the terrain kind" in str(info.value)
    assert "--terrain" not in str(info.value)


def test_grid_item_errors_name_the_key() -> None:
    with pytest.raises(InputError) as info:
        batch.parse_grid_item("swarm.size=5-1:0")
    assert str(info.value).startswith("swarm.size: cannot read '5-1:0'")


#: A command-line option in a message: ``--name`` not inside a word or backticks.
FLAG = re.compile(r"(?<![\w`-])--[a-z]")


def raised_strings(path: Path) -> list[tuple[int, str]]:
    """The string constants inside every ``raise`` statement of a module, with lines."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Raise) and node.exc is not None:
            for sub in ast.walk(node.exc):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                    found.append((sub.lineno, sub.value))
    return found


def test_no_library_error_names_a_command_line_option() -> None:
    package = REPO / "mavsim"
    offenders = [
        f"{path.relative_to(REPO)}:{line}: {text!r}"
        for path in sorted(package.rglob("*.py"))
        if package / "cli" not in path.parents
        for line, text in raised_strings(path)
        if FLAG.search(text)
    ]
    assert offenders == []


def test_the_command_line_names_the_option_of_a_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A problem at run.replications printed by ``mavsim run`` names ``--replications``;
    ``mavsim validate``, which has no such option, does not."""
    path = tmp_path / "s.yaml"
    path.write_text("run: {replications: 0}\n", encoding="utf-8")
    assert main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "run.replications: 0 is out of range" in err[0]
    assert err[0].endswith("(--replications)")
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert "run.replications: 0 is out of range" in out
    assert "(--replications)" not in out


def test_the_command_line_still_shows_its_own_options_as_sources(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("swarm: {size: 3}\n", encoding="utf-8")
    missing = tmp_path / "none.osm"
    assert main(["validate", str(path), "--set", "swarm.size=0", "--terrain", str(missing)]) == 2
    lines = capsys.readouterr().out.strip().splitlines()
    assert "--set: swarm.size: 0 is out of range; allowed: an integer in [1, 100000]" in lines
    assert f"--terrain {missing}: no such file or folder" in lines
