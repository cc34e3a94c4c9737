"""``mavsim sweep``: a scenario over a grid of keys x replications, in parallel."""

from __future__ import annotations

import argparse
import shlex
import sys
from typing import TYPE_CHECKING, Any

from mavsim.cli._common import (
    HelpFormatter,
    Scope,
    add_format_argument,
    add_out_dir,
    add_scenario_options,
    add_seed_argument,
    check_output_path,
    check_scope,
    check_sweep_options,
    seed_override,
)
from mavsim.cli.report import SCOPES as TEXT_SCOPES
from mavsim.cli.report import render_summary, theory_outside_count
from mavsim.fmt import format_metric

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

#: Options that shape --target-ci, and the option of a local Dask cluster.
TARGET_SCOPES = (
    Scope("--target-metric", "target_metric", ("with --target-ci W",)),
    Scope("--max-replications", "max_replications", ("with --target-ci W",)),
)
DASK_SCOPES = (Scope("--dask-workers", "dask_workers", ("with --dask local",)),)
#: The rates --target-ci can drive: ``mavsim.analysis.RATE_METRICS``, spelt out so that
#: checking the options imports no numpy (tests/cli/test_cli_sweep.py checks they agree).
TARGET_METRICS = (
    "mission_success",
    "recognition_decision_error",
    "advice_decision_error",
    "segment_error",
)

EPILOG = """\
grid:
  --grid KEY=V1,V2,...  one per swept key (dotted YAML keys, as for --set); numeric
                        ranges are inclusive, a-b or a-b:step (swarm.size=1-21:2,
                        errors.recognition=0.1-0.3:0.1); other values are YAML scalars.
                        A 'sweep:' section of the scenario does the same; the command
                        line wins per key. Cells are the cartesian product (last key
                        varies fastest).
  --grid K1+K2=V1,...   tied keys: every value goes to both keys, one grid dimension
                        (errors.recognition+errors.advice=0.1,0.2,0.3 sweeps p = q).

reproducibility:
  Each cell's seed comes from (run.seed, the cell's values); replication i of a cell
  from (cell seed, i). Results do not depend on --workers, --dask or --chunk-size.
  --seed N is --set run.seed=N. -o DIR still works for --out DIR but is deprecated.

output folder (--out):
  manifest.json     scenario, grid, cells with their seeds, chunking, versions
  shards/           one Parquet file per chunk: chunk-<cell>-<first>-<last>.parquet
  summary.parquet   one row per cell: rates, 95% intervals, theory (also summary.csv)
  Killed (Ctrl-C or SIGKILL)? Repeat the command with --resume: finished chunks are kept.
  Each shard names its cell's values and the scenario and terrain hashes: --resume
  matches shards by value (the --grid options may come in any order) and refuses a
  changed terrain. The folder is locked while a sweep writes it.

--target-ci W:
  adds chunks to a cell until the 95% half-width of its recognition decision error
  rate (every MAV's decision, pooled over replications) is below W, or --max-replications is
  reached; the summary column 'stopped' says which (target | cap).

examples:
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5,7 --out sweeps/m
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1-9:2 --grid errors.recognition=0.1,0.2
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5 --workers 2 --out sweeps/m135
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3 -r 50 --seed 7 --format csv --out s7
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5 --dask local --out sweeps/dask
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1-7 --target-ci 0.005 --out sweeps/ci
  mavsim sweep scenarios/grid10.yaml --grid errors.recognition+errors.advice=0.1-0.3:0.1 --out pq
"""


def register(subparsers: Any) -> None:
    """Add the ``sweep`` command."""
    parser = subparsers.add_parser(
        "sweep",
        help="sweep a scenario over a grid of keys x replications, on all cores or Dask",
        description="Run a scenario for every combination of the grid values, many\n"
        "replications each, on a local process pool or a Dask cluster. Writes one Parquet\n"
        "shard per chunk and a summary with 95% intervals and the theory per cell, and\n"
        "prints the summary. Resumable.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a swept key and its values (repeatable)",
    )
    parser.add_argument(
        "--replications",
        "-r",
        type=int,
        default=None,
        metavar="R",
        help="replications per cell (default: run.replications of the scenario)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        "-j",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: all cores; 1 runs in this process)",
    )
    where.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster: tcp://host:port of its scheduler, or 'local' for a "
        "LocalCluster on this machine (needs: pip install 'mavsim[dask]')",
    )
    parser.add_argument(
        "--dask-workers",
        type=int,
        default=None,
        metavar="N",
        help="with --dask local: number of worker processes (default: all cores)",
    )
    add_out_dir(parser, "output folder (default: <scenario name>-sweep)", old_o=True)
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep in --out: skip chunks already written",
    )
    parser.add_argument(
        "--target-ci",
        type=float,
        default=None,
        metavar="W",
        help="add replications per cell until the 95%% half-width of --target-metric is below W",
    )
    parser.add_argument(
        "--target-metric",
        default=None,
        choices=TARGET_METRICS,
        metavar="NAME",
        help="--target-ci: the rate whose interval is driven: mission_success "
        "(default), recognition_decision_error, advice_decision_error or segment_error",
    )
    parser.add_argument(
        "--max-replications",
        type=int,
        default=None,
        metavar="CAP",
        help="--target-ci: at most this many replications per cell (default: 10 x --replications)",
    )
    parser.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        metavar="N",
        help="replications per chunk (default: from a cost model of the scenario, about "
        "2 s per chunk; the same command always gives the same chunks)",
    )
    add_scenario_options(parser, dest="set")
    add_seed_argument(parser)
    parser.add_argument(
        "--engine",
        choices=("auto", "des", "fast"),
        default=None,
        help="simulation engine (default: run.engine of the scenario)",
    )
    parser.add_argument(
        "--quiet", "-q", action="store_true", help="no progress bar, only the summary"
    )
    add_format_argument(parser)
    parser.set_defaults(func=run)


def _default_out(name: str) -> str:
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "sweep"
    return f"{safe}-sweep"


def _resume_command() -> str:
    """The command line of this sweep with ``--resume`` (for a hint after a failure)."""
    argv = [a for a in sys.argv[1:] if a != "--resume"]
    return shlex.join(["mavsim", *argv, "--resume"])


def _checked_input(args: argparse.Namespace) -> tuple[Scenario, dict[str, tuple[Any, ...]], str]:
    """The options, the scenario, the grid and the output folder, checked before the sweep
    machinery is imported (numpy, pyarrow, the engines): bad input exits at once.

    Returns
    -------
    (Scenario, dict, str)
        The scenario, its grid (``sweep:`` merged with ``--grid``, every value checked on
        its own) and the output folder.
    """
    from mavsim.errors import InputError
    from mavsim.scenario import load_scenario
    from mavsim.scenario.grid import merge_grid, parse_grid
    from mavsim.scenario.sweep import check_grid

    target = "with --target-ci W" if args.target_ci is not None else "without --target-ci"
    check_scope(args, TARGET_SCOPES, "sweep", target)
    dask = "with --dask local" if args.dask == "local" else "without --dask local"
    check_scope(args, DASK_SCOPES, "sweep", dask)
    check_sweep_options(args)
    check_scope(args, TEXT_SCOPES, "--format", args.format)
    overrides = list(args.set) + seed_override(args.seed)
    try:
        cli_grid = parse_grid(args.grid)
    except InputError as exc:
        raise InputError(f"--grid {exc}") from None  # the library names the key only
    scenario = load_scenario(args.scenario, overrides=overrides, terrain=args.terrain)
    grid = merge_grid(scenario.sweep, cli_grid)
    check_grid(scenario, grid)
    out = args.out or _default_out(scenario.name)
    check_output_path(out, "--out", folder=True)
    return scenario, grid, out


def run(args: argparse.Namespace) -> int:
    """Run the sweep; print the summary on stdout. Exit 1 if any chunk failed."""
    from mavsim.errors import OutputError

    scenario, grid, out = _checked_input(args)
    from mavsim.batch import ClusterLostError, grid_columns, run_sweep

    interactive = not args.quiet and sys.stderr.isatty()
    try:
        result = run_sweep(
            scenario,
            grid,
            replications=args.replications,
            out_dir=out,
            workers=args.dask_workers if args.dask else args.workers,
            dask=args.dask,
            resume=args.resume,
            target_ci=args.target_ci,
            target_metric=args.target_metric,
            max_replications=args.max_replications,
            chunk_size=args.chunk_size,
            quiet=not interactive,
            engine=args.engine,
        )
    except KeyboardInterrupt:
        print(
            f"mavsim sweep: interrupted; finished chunks are kept in {out}: repeat the "
            "command with --resume to continue",
            file=sys.stderr,
        )
        raise
    except ClusterLostError as exc:
        raise OutputError(
            f"{exc.what}; {exc.kept} finished chunks are kept in {exc.folder}; to finish, "
            f"repeat: {_resume_command()} (with --workers N instead of --dask to finish "
            "here)"
        ) from None
    for note in result.notes:
        print(f"mavsim sweep: {note}", file=sys.stderr)
    # Every failure is listed before anything else can go wrong.
    for failure in result.failures:
        print(f"mavsim sweep: {failure}", file=sys.stderr)
    if result.write_error is not None:
        if isinstance(result.write_error, OutputError):  # the disk filled: say how to finish
            raise OutputError(f"{result.write_error}: {_resume_command()}") from None
        raise result.write_error
    print(render_summary(result.summary, grid_columns(grid), args.format, wide=args.wide))
    outside = theory_outside_count(result.summary)
    if outside and args.format == "text":
        print(outside)
    if interactive:
        print(
            f"mavsim sweep: {len(result.summary)} cells, {result.replications_run} "
            f"replications run in {result.chunks_run} chunks ({result.chunks_skipped} "
            f"already done), {format_metric('wall_s', result.wall_s)} s; results in {out}",
            file=sys.stderr,
        )
    if result.failures:
        print(
            f"mavsim sweep: {len(result.failures)} chunks failed; their cells are "
            "incomplete (fix the cause, then repeat with --resume)",
            file=sys.stderr,
        )
        return 1
    return 0
