"""``mavsim plot``: figures of sweep results, of the theory and of a scenario's map."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from mavsim.cli._common import (
    HelpFormatter,
    Scope,
    add_output_file,
    add_scenario_options,
    add_seed_argument,
    check_output_path,
    check_scope,
    parse_number_list,
    seed_override,
)
from mavsim.errors import InputError

#: The kinds and metrics of :mod:`mavsim.plot`, repeated here so that building the parser
#: does not import matplotlib (a test keeps them equal).
KINDS = (
    "error-vs-m",
    "energy-vs-m",
    "success-vs-k",
    "gain",
    "map",
    "radio",
    "connectivity",
    "correlation",
)
METRICS = ("recognition", "advice", "segment", "success", "round-error", "round-accuracy")

#: Which kinds each kind-dependent option applies to; any other use is an error (exit 2).
SCOPES = (
    Scope("RESULTS", "results", tuple(k for k in KINDS if k != "gain")),
    Scope("--metric", "metric", ("error-vs-m", "radio")),
    Scope("--log", "log", ("error-vs-m",)),
    Scope("--x", "x_key", ("radio",)),
    Scope("--m", "m", ("gain", "correlation")),
    Scope("--p", "p", ("correlation",)),
    Scope("--tie", "tie", ("gain", "radio", "correlation")),
    Scope("--set", "overrides", ("map",)),
    Scope("--terrain", "terrain", ("map",)),
    Scope("--seed", "seed", ("map",)),
    Scope("--replication", "replication", ("map",)),
    Scope("--no-routes", "routes", ("map",), unset=True),
    Scope("--title", "title", tuple(k for k in KINDS if k != "gain")),
)

EPILOG = """\
kinds:
  error-vs-m    a decision error against swarm size (RESULTS: a sweep over swarm.size);
                --metric recognition|advice|segment|success|round-error|round-accuracy
  energy-vs-m   energy per MAV, for the swarm and per successful mission against m
  success-vs-k  mission success against plan length (a sweep over mission.segments)
  gain          fractional gain (1-p_m)/(1-p) against p, odd/even m (no RESULTS needed)
  map           RESULTS is a scenario: terrain, landmarks, plan, routes of one replication
  radio         a decision error against radio.range_m or radio.loss (--x to choose)
  connectivity  mission success per decision.quorum against radio.range_m and/or m
  correlation   fractional gain against the error correlation rho, one curve per m (--m)
                and panel per p (--p), each curve's largest useful rho stated; no
                RESULTS needed, a sweep over errors.correlation adds simulated points

An option that does not apply to the chosen --kind is an error (exit 2) naming the kinds
it applies to; each option's help starts with them.

examples:
  mavsim sweep scenarios/grid10.yaml --grid swarm.size=1,3,5,7 --out sweeps/m
  mavsim plot sweeps/m --kind error-vs-m --metric recognition -o error.png
  mavsim plot --kind gain --m 2-9 -o gain.pdf
  mavsim plot --kind correlation --m 3,5,7,11,51 --p 0.1,0.3 -o correlation.png
  mavsim plot scenarios/grid10.yaml --kind map --replication 3 --seed 7 -o map.png
"""


def register(subparsers: Any) -> None:
    """Add the ``plot`` command."""
    parser = subparsers.add_parser(
        "plot",
        help="draw a figure from sweep results, the theory or a scenario's map",
        description="Draw one figure (PNG, PDF or SVG, by the output's extension) from a "
        "sweep folder, from the closed-form theory, or from a scenario.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "results",
        nargs="?",
        metavar="RESULTS",
        help="sweep folder or summary file; a scenario YAML for --kind map",
    )
    parser.add_argument("--kind", required=True, choices=KINDS, help="what to draw")
    add_output_file(parser, "output image (.png, .pdf, .svg; default: KIND.png)")
    parser.add_argument(
        "--metric",
        choices=METRICS,
        help="error-vs-m, radio: the metric on the y axis (default: segment)",
    )
    parser.add_argument("--log", action="store_true", help="error-vs-m: logarithmic y axis")
    parser.add_argument(
        "--x",
        dest="x_key",
        metavar="KEY",
        help="radio: the swept key on the x axis (radio.range_m, radio.loss)",
    )
    parser.add_argument(
        "--m",
        metavar="LIST",
        help="gain, correlation: swarm sizes (default: 2-7; correlation 3,4,5,7,11,51)",
    )
    parser.add_argument(
        "--p",
        metavar="LIST",
        help="correlation: error probabilities of one MAV in (0, 1), a panel each "
        "(default: 0.1,0.3)",
    )
    parser.add_argument(
        "--tie",
        choices=("optimistic", "random", "pessimistic"),
        help="gain, radio, correlation: tie policy of the closed form",
    )
    add_scenario_options(parser, context="map: ")
    add_seed_argument(parser, "map: ")
    parser.add_argument(
        "--replication",
        type=int,
        default=None,
        metavar="I",
        help="map: the replication whose plan and routes to draw (default 0)",
    )
    parser.add_argument(
        "--no-routes",
        dest="routes",
        action="store_false",
        help="map: draw the plan only, do not simulate",
    )
    parser.add_argument("--title", help="all but gain: figure title")
    parser.set_defaults(func=run)


def _p_values(args: argparse.Namespace) -> list[float] | None:
    """The --p list of --kind correlation, checked (and refused beside RESULTS)."""
    if args.kind == "correlation" and args.results is not None and (args.m or args.p):
        flags = " and ".join(f for f, v in (("--m", args.m), ("--p", args.p)) if v)
        raise InputError(
            f"{flags}: with RESULTS the swarm sizes and p of --kind correlation are the "
            "sweep's (swarm.size, errors.recognition); give RESULTS or them"
        )
    if not args.p:
        return None
    values = [float(p) for p in parse_number_list(args.p, integer=False, what="--p")]
    bad = [p for p in values if not 0.0 < p < 1.0]
    if bad:
        raise InputError(f"--p: {bad[0]:g} is not in (0, 1); give error probabilities in (0, 1)")
    return values


def run(args: argparse.Namespace) -> int:
    """Draw the figure and print where it went."""
    check_scope(args, SCOPES, "--kind", args.kind)
    seed_override(args.seed)  # checks the seed's range
    m_values = (
        [int(m) for m in parse_number_list(args.m, integer=True, what="--m")] if args.m else None
    )
    p_values = _p_values(args)
    out = Path(args.output) if args.output else Path(f"{args.kind}.png")
    check_output_path(out, "-o/--output", folder=False)
    if args.results is not None and not Path(args.results).exists():
        # refused here as plot_results would, before pandas and matplotlib load
        if args.kind == "map":
            raise InputError(f"map: {args.results}: no such scenario file")
        raise InputError(f"{args.results}: no such results folder or file")
    from mavsim.plot import plot_results  # matplotlib: only once the options are known good

    written = plot_results(
        args.results,
        args.kind,
        out,
        metric=args.metric,
        log_y=args.log,
        m_values=m_values,
        p_values=p_values,
        tie=args.tie,
        x_key=args.x_key,
        overrides=args.overrides,
        terrain=args.terrain,
        replication=args.replication or 0,
        seed=args.seed,
        routes=args.routes,
        title=args.title,
    )
    print(written)
    return 0
