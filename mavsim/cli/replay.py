"""``mavsim replay``: an animation of one replication on the map (mavsim.replay)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from mavsim.cli._common import (
    HelpFormatter,
    Scope,
    add_output_file,
    add_scenario_options,
    add_seed_argument,
    check_int_option,
    check_output_path,
    check_scope,
    seed_override,
)
from mavsim.fmt import format_metric
from mavsim.limits import MAX_DPI, MAX_FRAMES, MAX_REPLICATIONS, check_memory

#: Options of the films (.gif, .mp4); the .html viewer has its own clock and camera.
FILMS = (".gif", ".mp4")
SCOPES = (
    Scope("--fps", "fps", FILMS),
    Scope("--max-frames", "max_frames", FILMS),
    Scope("--camera", "camera", FILMS),
    Scope("--dpi", "dpi", FILMS),
)
#: Their defaults (None in the parser, so that giving one with .html is caught).
DEFAULT_FPS, DEFAULT_MAX_FRAMES, DEFAULT_CAMERA, DEFAULT_DPI = 10.0, 150, "follow", 100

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
  mavsim replay scenarios/grid10.yaml --seed 1 --set errors.recognition=0.3 -o r.mp4
  mavsim replay scenarios/java-grid10.yaml --camera fixed --fps 5 -o tour.gif
  mavsim replay scenarios/grid10.yaml --find failure -o flight.html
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
        formatter_class=HelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    add_seed_argument(parser)
    parser.add_argument(
        "--replication", type=int, default=0, help="replication index (default: 0)"
    )
    add_output_file(parser, "output .gif, .html or .mp4 (default: <scenario name>.gif)")
    parser.add_argument(
        "--find",
        choices=("failure", "split", "wrong", "success"),
        help="replay the first replication from --replication on that shows this",
    )
    add_scenario_options(parser)
    parser.add_argument(
        "--fps", type=float, default=None, help=".gif, .mp4: frames per second (default: 10)"
    )
    parser.add_argument(
        "--max-frames",
        type=int,
        default=None,
        metavar="N",
        help=".gif, .mp4: number of frames of the time-lapse (default: 150)",
    )
    parser.add_argument(
        "--camera",
        choices=("follow", "fixed"),
        default=None,
        help=".gif, .mp4: follow the swarm, or one fixed view of the plan (default: follow)",
    )
    parser.add_argument(
        "--dpi",
        type=int,
        default=None,
        help=".gif, .mp4: resolution; the frame is 7.2 x 4.8 inches (default: 100)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the animation and print a one-line summary."""
    from mavsim.errors import InputError
    from mavsim.scenario import load_scenario

    overrides = list(args.overrides) + seed_override(args.seed)
    out_given = Path(args.output) if args.output else None
    suffix = out_given.suffix.lower() if out_given is not None else ".gif"
    check_scope(args, SCOPES, "output", suffix if suffix in (*FILMS, ".html") else ".gif")
    if args.fps is None:
        args.fps = DEFAULT_FPS
    if args.max_frames is None:
        args.max_frames = DEFAULT_MAX_FRAMES
    if args.camera is None:
        args.camera = DEFAULT_CAMERA
    if args.dpi is None:
        args.dpi = DEFAULT_DPI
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
    scenario = load_scenario(args.scenario, overrides, terrain=args.terrain)
    out = out_given if out_given is not None else Path(f"{scenario.name}.gif")
    check_output_path(out, "-o/--output", folder=False)
    if args.find:
        from mavsim.viewer.find import FIND_KINDS, find_replication

        args.replication = find_replication(scenario, args.find, args.replication)
        print(f"--find {args.find}: replication {args.replication} shows {FIND_KINDS[args.find]}")
    from mavsim.replay import replay  # matplotlib: only once the input is known good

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
    from mavsim.records import HEADLINE_SUCCESS

    rec = flight.record
    assert rec is not None
    print(
        f"{path}: replication {args.replication}, seed {scenario.run.seed}, "
        f"{format_metric('flight_time_s', rec.flight_time_s)} s simulated, "
        f"{len(flight.decisions)} decisions, "
        f"{rec.splits} splits, success {'yes' if getattr(rec, HEADLINE_SUCCESS) else 'no'}"
    )
    return 0
