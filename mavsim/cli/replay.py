"""``mavsim replay``: an animation of one replication on the map (mavsim.replay)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from mavsim.cli._common import (
    add_scenario_options,
    check_int_option,
    check_output_path,
    check_seed,
)
from mavsim.limits import MAX_DPI, MAX_FRAMES, MAX_REPLICATIONS, check_memory
from mavsim.records import HEADLINE_SUCCESS

EPILOG = """\
The replication is simulated on the discrete-event engine and drawn as a time-lapse:
MAVs coloured by group (a split starts new colours, with the group sizes beside them),
every swarm decision ringed where it is taken (green correct, orange wrong; wrong ones
stay marked with a cross), a clock, the swarm's energy so far and the latest votes.

--camera follow (default) moves the view with the swarm: the MAVs flying (and those just
lost) stay in view, apart from each other, the view easing from frame to frame and
zooming out ahead of a split; an overview in the corner shows the whole plan with the
current view as a rectangle, and a scale bar gives the distances. --camera fixed keeps
one view of the plan and the routes for the whole film, with axes in metres. The camera
applies to .gif and .mp4 (the .html viewer has its own, with pan and zoom).

formats (by extension): .gif (Pillow, default), .mp4 (needs ffmpeg on the PATH),
.html (an interactive viewer in one self-contained file: pan and zoom, play at 0.25x to
64x, step decision by decision, the votes, splits and losses with their reasons)

--find failure|split|wrong|success picks the first replication, from --replication on,
that shows it (mission success as in `mavsim run`) and says which.

examples:
  mavsim replay scenarios/grid10.yaml --seed 7 -o flight.gif
  mavsim replay scenarios/carleton.yaml --seed 1 --set errors.recognition=0.3 -o c.gif
  mavsim replay scenarios/carleton.yaml --terrain ../shared/data/mavsim-java/carleton
  mavsim replay scenarios/carleton.yaml --find split -o flight.html
"""


def register(subparsers: Any) -> None:
    """Add the ``replay`` command."""
    parser = subparsers.add_parser(
        "replay",
        help="animate one replication on the map (GIF, HTML or MP4)",
        description="Simulate one replication (paper or mavsim-java model) and write an "
        "animation of it: MAVs moving along their legs, votes as they happen, splits, "
        "errors, a clock and an energy counter.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    parser.add_argument("--seed", type=int, help="root seed (default: the scenario's run.seed)")
    parser.add_argument(
        "--replication", type=int, default=0, help="replication index (default: 0)"
    )
    parser.add_argument(
        "-o",
        "--out",
        metavar="FILE",
        help="output .gif, .html or .mp4 (default: <scenario name>.gif)",
    )
    parser.add_argument(
        "--find",
        choices=("failure", "split", "wrong", "success"),
        help="replay the first replication from --replication on that shows this",
    )
    add_scenario_options(parser)
    parser.add_argument("--fps", type=float, default=10.0, help="frames per second (default: 10)")
    parser.add_argument(
        "--max-frames",
        type=int,
        default=150,
        help="number of frames of the time-lapse (default: 150)",
    )
    parser.add_argument(
        "--camera",
        choices=("follow", "fixed"),
        default="follow",
        help="follow the swarm, or one fixed view of the plan (default: follow)",
    )
    parser.add_argument(
        "--dpi",
        type=int,
        default=100,
        help="resolution; the frame is 7.2 x 4.8 inches (default: 100)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the animation and print a one-line summary."""
    from mavsim.errors import InputError
    from mavsim.replay import replay
    from mavsim.scenario import load_scenario

    check_seed(args.seed)
    check_int_option(args.replication, "--replication", 0, MAX_REPLICATIONS - 1)
    check_int_option(args.max_frames, "--max-frames", 2, MAX_FRAMES)
    check_int_option(args.dpi, "--dpi", 10, MAX_DPI)
    # GIF and HTML frames are kept as RGBA images of 7.2 x 4.8 inches until written
    frame_bytes = 4 * (7.2 * args.dpi) * (4.8 * args.dpi)
    check_memory(
        args.max_frames * frame_bytes,
        f"{args.max_frames} frames at {args.dpi} dpi",
        "lower --max-frames or --dpi",
    )
    if not (math.isfinite(args.fps) and 0 < args.fps <= 1000):
        raise InputError(f"--fps {args.fps:g}: give frames per second in (0, 1000]")
    overrides = list(args.overrides) + ([f"run.seed={args.seed}"] if args.seed is not None else [])
    scenario = load_scenario(args.scenario, overrides, terrain=args.terrain)
    out = Path(args.out) if args.out else Path(f"{scenario.name}.gif")
    check_output_path(out, "--out", folder=False)
    if args.find:
        from mavsim.viewer.find import FIND_KINDS, find_replication

        args.replication = find_replication(scenario, args.find, args.replication)
        print(f"--find {args.find}: replication {args.replication} shows {FIND_KINDS[args.find]}")
    if out.suffix.lower() == ".html":
        from mavsim.replay import reconstruct
        from mavsim.viewer import write_html

        flight = reconstruct(scenario, args.replication)
        path = write_html(flight, out)
    else:
        path, flight = replay(
            scenario,
            out,
            replication=args.replication,
            fps=args.fps,
            max_frames=args.max_frames,
            dpi=args.dpi,
            camera=args.camera,
        )
    rec = flight.record
    assert rec is not None
    print(
        f"{path}: replication {args.replication}, seed {scenario.run.seed}, "
        f"{rec.flight_time_s:.1f} s simulated, {len(flight.decisions)} decisions, "
        f"{rec.splits} splits, success {'yes' if getattr(rec, HEADLINE_SUCCESS) else 'no'}"
    )
    return 0
