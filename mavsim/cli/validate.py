"""``mavsim validate``: check scenario files and report every problem at once."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from mavsim.cli._common import HelpFormatter, add_scenario_options, problem_line
from mavsim.errors import InputError, Problem, ScenarioError

EPILOG = """\
Each file gets one line "FILE: OK", or one line per problem:
  FILE:LINE:COL: KEY: what is wrong; allowed: what is accepted
The exit code is 0 if every file is valid, 2 otherwise.

For grids and local terrain files the terrain is built and the mission of replication 0
is planned, so that a mission asking for more segments than the landmark graph allows is
caught; terrains that would be downloaded are not fetched.

examples:
  mavsim validate scenarios/*.yaml
  mavsim validate scenarios/grid10.yaml --set swarm.size=7 --set mission.segments=12
  mavsim validate scenarios/carleton.yaml --terrain ../shared/data/mavsim-java/carleton
"""


def register(subparsers: Any) -> None:
    """Add the ``validate`` command."""
    parser = subparsers.add_parser(
        "validate",
        help="check scenario files: types, ranges, unknown keys, terrain and mission",
        description="Check scenario files and report every problem with its file, line, "
        "column and dotted key, without running anything.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help="scenario YAML files")
    add_scenario_options(parser)
    parser.add_argument(
        "--no-mission-check",
        dest="mission_check",
        action="store_false",
        help="do not build local terrains to check that the mission can be planned",
    )
    parser.set_defaults(func=run)


def validate_file(
    path: str, overrides: list[str], terrain: str | None, mission_check: bool = True
) -> list[Problem]:
    """All problems of one scenario file (empty if it is valid)."""
    from mavsim.feasibility import check_mission_feasible
    from mavsim.scenario import load_scenario

    try:
        scenario = load_scenario(path, overrides, terrain)
    except ScenarioError as exc:
        return exc.problems
    except InputError as exc:
        return [Problem(path, None, None, "", str(exc))]
    if not mission_check:
        return []
    return check_mission_feasible(scenario)


def run(args: argparse.Namespace) -> int:
    """Validate every file; print one line per file or per problem."""
    bad = 0
    for path in args.files:
        problems = validate_file(path, args.overrides, args.terrain, args.mission_check)
        if problems:
            bad += 1
            for problem in problems:
                print(problem_line(problem))
        else:
            print(f"{path}: OK")
    sys.stdout.flush()
    if bad:
        total = len(args.files)
        print(
            f"mavsim validate: {bad} of {total} file{'s' if total != 1 else ''} "
            f"{'has' if bad == 1 else 'have'} problems",
            file=sys.stderr,
        )
        return 2
    return 0
