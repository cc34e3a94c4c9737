"""``mavsim view``: the browser viewer for a run or sweep folder (mavsim.viewer.sweep)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from mavsim.cli._common import HelpFormatter, add_output_file

EPILOG = """\
The page holds, for every cell of the folder, the flights of the chosen replications,
each rebuilt from the folder's manifest (the scenario, the cell's values and its seed),
and the folder's summary row of each cell; pick a cell and a replication in its panel.

examples:
  mavsim run scenarios/grid10.yaml --out runs/grid10
  mavsim view runs/grid10 -o view.html
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5,7 --out sweeps/m
  mavsim view sweeps/m --replication 0,1 -o sweep.html
  mavsim view sweeps/m --cell 3 --replication 0-4 -o cell3.html
"""


def _replications(text: str) -> list[int]:
    from mavsim.errors import InputError

    out: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.partition("-")
            a, b = int(lo), int(hi or lo)
            if a < 0 or b < a:
                raise ValueError
            out.extend(range(a, b + 1))
    except ValueError:
        raise InputError(
            f"--replication: {text!r} is not a list of indices >= 0 (e.g. 0,1 or 0-4)"
        ) from None
    return sorted(set(out))


def register(subparsers: Any) -> None:
    """Add the ``view`` command."""
    parser = subparsers.add_parser(
        "view",
        help="the browser viewer for a run or sweep folder (one HTML file)",
        description="Write one self-contained HTML page to watch the replications of a "
        "run or sweep folder, cell by cell, beside the folder's summary rows.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("folder", metavar="RUN_OR_SWEEP_DIR", help="a mavsim run or sweep folder")
    add_output_file(parser, "output .html (default: view.html)", default="view.html")
    parser.add_argument(
        "--replication",
        default="0",
        metavar="LIST",
        help="replications to include per cell, e.g. 0,1 or 0-4 (default: 0)",
    )
    parser.add_argument("--cell", type=int, help="only this cell (default: every cell)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the page and print a one-line summary."""
    from mavsim.cli._common import check_output_path
    from mavsim.errors import InputError
    from mavsim.viewer.sweep import write_sweep_html

    if Path(args.output).suffix.lower() != ".html":
        raise InputError(f"-o/--output {args.output}: mavsim view writes .html")
    if not Path(args.folder).is_dir():
        raise InputError(f"{args.folder}: no such folder")
    check_output_path(args.output, "-o/--output", folder=False)
    reps = _replications(args.replication)
    path = write_sweep_html(args.folder, args.output, replications=reps, cell=args.cell)
    print(f"{path}: {args.folder}, replications {args.replication} per cell")
    return 0
