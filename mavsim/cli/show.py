"""``mavsim show``: the terrain, landmarks and flight plan of a scenario, as text or a map."""

from __future__ import annotations

import argparse
import itertools
import math
import textwrap
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.cli._common import (
    IMAGE_FORMATS,
    HelpFormatter,
    add_format_argument,
    add_scenario_options,
    add_seed_argument,
    check_output_path,
    dumps_json,
    render_rows,
    seed_override,
)
from mavsim.errors import InputError
from mavsim.fmt import TEXT_WIDTH, format_number

if TYPE_CHECKING:
    from mavsim.mission import Mission
    from mavsim.terrain import Terrain
    from mavsim.terrain.landmarks import LandmarkGraph

EPILOG = """\
Builds the scenario's terrain, selects its landmarks, links them into the landmark graph
and draws the flight plan of replication 0 (the same seeds as 'mavsim run'), then prints:
nodes, edges, landmarks and landmark-graph edges, the extent in metres, the degree
histogram of the landmarks (in the landmark graph and in the street graph), the mission
(segments, length in metres) and what the loaders noted.

--format json (or --json) keys: nodes, edges, landmarks, landmark_edges, extent_m [width, height],
mission_segments, mission_length_m, mission_kind, mission_waypoints, landmark_degrees,
street_degrees, dropped_landmarks, terrain, terrain_hash, scenario, flight, notes;
--format csv prints them as key,value rows (lists and mappings as JSON). --seed N draws
the plan of replication 0 under that root seed.

examples:
  mavsim show scenarios/grid10.yaml
  mavsim show scenarios/grid10.yaml --set mission.segments=12 --plot plan.png
  mavsim show scenarios/grid10.yaml --seed 7 --format json
  mavsim show scenarios/java-grid10.yaml --json
"""


def register(subparsers: Any) -> None:
    """Add the ``show`` command."""
    parser = subparsers.add_parser(
        "show",
        help="summarise a scenario's terrain, landmarks and flight plan; draw them",
        description="Load a scenario's terrain, its landmarks and the flight plan of "
        "replication 0; print their sizes and draw them.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    add_scenario_options(parser)
    add_seed_argument(parser)
    add_format_argument(parser, json_alias=True, wide=False)
    parser.add_argument(
        "--plot", metavar="FILE.png", help="draw terrain, landmarks and plan (PNG, PDF, SVG)"
    )
    parser.set_defaults(func=run)


def _histogram(values: Any) -> dict[int, int]:
    return dict(sorted(Counter(int(v) for v in values).items()))


def describe(
    scenario: Any,
    terrain: Terrain,
    landmarks: tuple[str, ...],
    lgraph: LandmarkGraph,
    mission: Mission,
) -> dict[str, Any]:
    """The facts that ``mavsim show`` prints (the ``--json`` object)."""
    from mavsim.terrain import terrain_hash

    g = terrain.graph
    kept = lgraph.landmarks
    w_m, h_m = terrain.extent_m()
    return {
        "scenario": scenario.name,
        "terrain": terrain.name,
        "terrain_source": terrain.source,
        "terrain_hash": terrain_hash(terrain),
        "nodes": g.number_of_nodes(),
        "edges": g.number_of_edges(),
        "landmarks": len(kept),
        "landmarks_selected": len(landmarks),
        "landmark_select": scenario.landmarks.select,
        "landmark_edges": lgraph.graph.number_of_edges(),
        "dropped_landmarks": list(lgraph.dropped),
        "extent_m": [w_m, h_m],
        "landmark_degrees": _histogram(lgraph.graph.degree(n) for n in kept),
        "street_degrees": _histogram(g.degree(n) for n in kept),
        "flight": lgraph.flight,
        "mission_kind": mission.kind,
        "mission_segments": mission.segments,
        "mission_length_m": mission.length_m,
        "mission_waypoints": list(mission.waypoints),
        "notes": list(terrain.notes) + list(lgraph.notes),
    }


#: Width of the label column of the text output.
_LABEL = 26


def _text(facts: dict[str, Any]) -> str:
    def hist(h: dict[int, int]) -> str:
        return ", ".join(f"{k}: {v:,}" for k, v in h.items()) or "-"

    way = facts["mission_waypoints"]
    shown = " -> ".join(way) if len(way) <= 12 else " -> ".join([*way[:6], "...", *way[-3:]])
    w_m, h_m = facts["extent_m"]
    length = format_number(facts["mission_length_m"], "quantity")
    pairs = [
        ("scenario", facts["scenario"]),
        ("terrain", f"{facts['terrain']} ({facts['terrain_source']})"),
        ("nodes", f"{facts['nodes']:,}"),
        ("edges", f"{facts['edges']:,}"),
        ("extent", f"{format_number(w_m, 'quantity')} m x {format_number(h_m, 'quantity')} m"),
        ("landmarks", f"{facts['landmarks']:,} (select: {facts['landmark_select']})"),
        ("landmark edges", f"{facts['landmark_edges']:,}"),
        ("degrees (landmark graph)", hist(facts["landmark_degrees"])),
        ("degrees (street graph)", hist(facts["street_degrees"])),
        (
            "mission",
            f"{facts['mission_kind']}, {facts['mission_segments']} segments, {length} m, "
            f"flight {facts['flight']}",
        ),
        ("plan", shown),
    ]
    if facts["dropped_landmarks"]:
        pairs.append(("unreachable", f"{len(facts['dropped_landmarks'])} landmarks dropped"))
    pairs.append(("terrain hash", facts["terrain_hash"][:16]))
    pairs += [("note", n) for n in facts["notes"]]
    if facts.get("plot"):
        pairs.append(("plot", facts["plot"]))
    lines = []
    for label, value in pairs:
        lines += textwrap.wrap(
            str(value),
            TEXT_WIDTH,
            initial_indent=f"{label:<{_LABEL}}",
            subsequent_indent=" " * _LABEL,
            break_on_hyphens=False,
        ) or [label]
    return "\n".join(lines)


def _plan_polyline(terrain: Terrain, lgraph: LandmarkGraph, mission: Mission) -> list[str]:
    """Nodes of the flight plan as flown: landmarks, or street nodes when flying streets."""
    if lgraph.flight != "streets" and mission.kind != "tour":
        return list(mission.waypoints)
    import networkx as nx

    nodes = [mission.waypoints[0]]
    for a, b in itertools.pairwise(mission.waypoints):
        if mission.kind == "tour":  # tours follow street shortest paths (their length_m)
            leg = nx.shortest_path(terrain.graph, a, b, weight="length_m")
        else:
            leg = lgraph.path(a, b)
        nodes += leg[1:]
    return nodes


def plot_plan(
    path: str, scenario: Any, terrain: Terrain, lgraph: LandmarkGraph, mission: Mission
) -> None:
    """Draw the street graph (thin grey), landmarks (dots) and the plan (thick line)."""
    from matplotlib.collections import LineCollection

    from mavsim.plot import new_figure, plot_style, save_figure

    pos = terrain.positions()
    w_m, h_m = terrain.extent_m()
    aspect = h_m / w_m if w_m > 0 else 1.0
    with plot_style():
        width = 6.0
        fig = new_figure(width, min(max(width * aspect, 3.0), 9.0) + 0.5)
        ax = fig.add_subplot()
        segs = [(pos[u], pos[v]) for u, v in terrain.graph.edges]
        ax.add_collection(LineCollection(segs, colors="0.7", linewidths=0.6, zorder=1))
        xs = [pos[n][0] for n in lgraph.landmarks]
        ys = [pos[n][1] for n in lgraph.landmarks]
        size = max(4.0, min(20.0, 4000.0 / max(len(xs), 1)))
        ax.scatter(xs, ys, s=size, color="tab:blue", zorder=2, label=f"landmarks ({len(xs)})")
        plan = _plan_polyline(terrain, lgraph, mission)
        ax.plot(
            [pos[n][0] for n in plan],
            [pos[n][1] for n in plan],
            color="tab:orange",
            linewidth=2.5,
            zorder=3,
            label=f"plan: {mission.segments} segments, {mission.length_m:.0f} m",
        )
        (sx, sy), (tx, ty) = pos[mission.start], pos[mission.target]
        ax.scatter(
            [sx],
            [sy],
            marker="^",
            s=90,
            color="tab:green",
            zorder=4,
            label=f"start {mission.start}",
        )
        ax.scatter(
            [tx],
            [ty],
            marker="s",
            s=70,
            color="tab:red",
            zorder=4,
            label=f"target {mission.target}",
        )
        ax.set_aspect("equal", adjustable="box")
        ax.autoscale_view()
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{scenario.name}: {terrain.name}")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.0)
    try:
        save_figure(fig, path)
    except OSError as exc:
        raise InputError(f"--plot {path}: cannot write: {exc.strerror or exc}") from None


def run(args: argparse.Namespace) -> int:
    """Load, describe and optionally draw the scenario."""
    from mavsim.scenario import load_scenario
    from mavsim.sim.prepare import prepare

    if args.plot:
        if Path(args.plot).suffix.lower() not in IMAGE_FORMATS:
            raise InputError(
                f"--plot {args.plot}: cannot tell the image format from its extension; "
                f"use one of {', '.join(IMAGE_FORMATS)}"
            )
        check_output_path(args.plot, "--plot", folder=False)
    overrides = list(args.overrides) + seed_override(args.seed)
    scenario = load_scenario(args.scenario, overrides, args.terrain)
    prepared = prepare(scenario)
    terrain = prepared.terrain
    plan = prepared.plan(0)  # what replication 0 flies, as the run draws it
    landmarks, lgraph, mission = plan.landmarks, plan.lgraph, plan.mission
    if lgraph.graph.number_of_edges() == 0 and len(lgraph.landmarks) > 1:
        # a mavsim-java tour flies the streets and needs no landmark adjacency; show
        # still describes (and draws) the landmark graph over the same landmarks
        from mavsim.terrain.landmarks import build_landmark_graph

        lgraph = build_landmark_graph(terrain, landmarks, scenario.mission.flight)
    facts = describe(scenario, terrain, landmarks, lgraph, mission)
    if args.plot:
        plot_plan(args.plot, scenario, terrain, lgraph, mission)
        facts["plot"] = str(args.plot)
    if args.format == "json":
        print(dumps_json({k: _jsonable(v) for k, v in facts.items()}))
    elif args.format == "csv":
        rows = [
            {"key": k, "value": v if isinstance(v, (str, int, float)) else dumps_json(v, None)}
            for k, v in ((k, _jsonable(v)) for k, v in facts.items())
        ]
        print(render_rows(rows, ["key", "value"], "csv"))
    else:
        print(_text(facts))
    return 0


def _jsonable(value: Any) -> Any:
    # histogram keys become strings in JSON anyway; make that explicit and stable
    if isinstance(value, dict):
        return {str(k): v for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
