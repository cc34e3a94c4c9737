"""``mavsim paper``: regenerate the paper's tables and figures and a report (mavsim.paper)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from mavsim.cli._common import HelpFormatter

EPILOG = """\
writes into --out:
  REPORT.md         every table beside the paper's printed values, every published cell of
                    the original (mavsim/data/published_v2.json) beside mavsim's with its
                    z score, differences explained
  tables/*.csv      fractional gain (m = 2..7), optimum (m = 2..21), the sweep summaries
  figures/*.png     Figure 3 (gain, m = 2..21), Figures 5 and 6 (error, energy against m)
                    per map, the published means as points
  sweeps*/          the sweep folders (a second run resumes them)

The original maps come from $MAVSIM_SHARED_DATA/mavsim-java, else ../shared/data next to
the repository; on them the mavsim-java model breaks ties in the original's HashMap order
(docs/compat.md). Without them the sweeps run on regenerated grids with fair ties and the
report says which maps were skipped. Fewer than 50 replications per cell (--quick) make a
smoke run: the report then claims no agreement.

examples:
  mavsim paper --out paper --quick      # about half a minute
  mavsim paper --out paper              # 200 replications per cell on every map
  mavsim paper --out paper-s7 --quick --seed 7
  make paper QUICK=1
"""


def register(subparsers: Any) -> None:
    """Add the ``paper`` command."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the paper's tables and figures and write REPORT.md",
        description="Regenerate the fractional-gain and optimum tables, Figure 3, and "
        "Figures 5 and 6 from sweeps of the mavsim-java and paper models on the original "
        "maps, and write a report comparing them with the paper.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--out", default="paper", metavar="DIR", help="output folder (default: paper)"
    )
    parser.add_argument(
        "--quick", action="store_true", help="10 replications per cell on grid10 and unicamp only"
    )
    parser.add_argument(
        "--replications",
        type=int,
        metavar="R",
        help="replications per cell (default: 200, or 10 with --quick)",
    )
    parser.add_argument(
        "--maps", metavar="LIST", help="comma-separated maps: grid10,grid25,carleton,paris,unicamp"
    )
    parser.add_argument(
        "--workers", type=int, metavar="N", help="worker processes per sweep (default: all cores)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        metavar="N",
        help="root seed of every sweep (default: 20210714, the bundled scenarios'); "
        "another seed sweeps into folders of its own",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Reproduce the paper and print the report's path."""
    from mavsim.cli._common import check_output_path, check_seed
    from mavsim.paper import SEED, reproduce

    check_seed(args.seed)
    check_output_path(args.out, "--out", folder=True)  # before minutes of sweeps
    maps = [m.strip() for m in args.maps.split(",") if m.strip()] if args.maps else None
    result = reproduce(
        args.out,
        quick=args.quick,
        replications=args.replications,
        maps=maps,
        workers=args.workers,
        seed=SEED if args.seed is None else args.seed,
        log=lambda line: print(f"mavsim paper: {line}", file=sys.stderr, flush=True),
    )
    print(result.report)
    return 0
