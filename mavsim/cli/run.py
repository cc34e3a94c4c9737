"""``mavsim run``: simulate one scenario, print its summary, write its run folder."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from mavsim.cli._common import (
    HelpFormatter,
    add_format_argument,
    add_out_dir,
    add_scenario_options,
    add_seed_argument,
    check_replications,
    dumps_json,
    render_rows,
    seed_override,
)
from mavsim.fmt import format_interval, format_metric, format_number

EPILOG = """\
output folder (--out, default runs/<scenario>-<UTC time>/):
  replications.parquet  one row per replication (mission success, decisions, energy, ...)
  decisions.parquet     one row per swarm decision (with --trace)
  manifest.json         resolved scenario, its hash, terrain hash, seed, versions
  summary.json          the summary printed (the --format json object)

--format csv prints one row per metric: metric, value (a rate or a mean), lo, hi (its 95%
interval) and theory. -o DIR still works for --out DIR but is deprecated (-o names a file).

examples:
  mavsim run scenarios/grid10.yaml
  mavsim run scenarios/grid10.yaml --set swarm.size=7 --set errors.recognition=0.2
  mavsim run scenarios/grid10.yaml --replications 2000 --seed 7 --format json
  mavsim run scenarios/java-grid10.yaml --engine des --trace --out runs/java
"""


def register(subparsers: Any) -> None:
    """Add the ``run`` command."""
    parser = subparsers.add_parser(
        "run",
        help="simulate a scenario: mission success, decision errors, energy, with theory",
        description="Simulate the replications of one scenario and print mission success, "
        "the recognition and advice decision error rates with 95% intervals beside "
        "their closed-form values, energy, distance, flight time, messages and speed. "
        "Writes the records, manifest and summary to a run folder.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    add_seed_argument(parser)
    parser.add_argument(
        "--replications",
        "-r",
        type=int,
        default=None,
        metavar="R",
        help="number of replications (default: run.replications)",
    )
    add_scenario_options(parser, dest="set")
    parser.add_argument(
        "--engine",
        choices=("auto", "des", "fast"),
        default=None,
        help="des: the SimPy model; fast: the vectorised engine; auto: fast "
        "where it applies (default: run.engine of the scenario)",
    )
    add_out_dir(parser, "run folder (default: runs/<scenario>-<UTC time>/)", old_o=True)
    add_format_argument(parser, json_alias=True, wide=False)
    parser.add_argument(
        "--trace",
        action="store_true",
        help="also record every swarm decision (decisions.parquet); runs des",
    )
    parser.add_argument(
        "--quiet", "-q", action="store_true", help="no progress bar and no notes on stderr"
    )
    parser.set_defaults(func=run)


def _make_progress(total: int, enabled: bool) -> tuple[Callable[[int, int], None], Any]:
    """A progress callback that draws only once the run has taken more than a moment."""
    try:
        from mavsim.progress import Progress
    except ImportError:  # pragma: no cover - the progress module ships with mavsim
        return (lambda done, total: None), None
    bar = Progress(total, "replications", enabled=None if enabled else False)
    start = time.monotonic()

    def update(done: int, total: int) -> None:
        if time.monotonic() - start >= 0.5 or done >= total:
            bar.update(done - bar.done)

    return update, bar


def _default_out(name: str) -> Path:
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "run"
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    out = Path("runs") / f"{safe}-{stamp}"
    n = 1
    while out.exists():  # two runs within a second
        n += 1
        out = Path("runs") / f"{safe}-{stamp}-{n}"
    return out


#: The rates and means of the summary, in the order printed: (label, key).
RATES = (
    ("mission success", "mission_success"),
    ("recognition decision error", "recognition_decision_error"),
    ("advice decision error", "advice_decision_error"),
    ("segment error", "segment_error"),
)
MEANS = (
    ("energy per MAV (J)", "energy_j_per_mav"),
    ("energy swarm (J)", "energy_j_swarm"),
    ("distance per MAV (m)", "distance_m"),
    ("flight time (s)", "flight_time_s"),
)


def _metrics(s: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """(label, key, field) of every line of the summary's two tables, for this model."""
    rates = list(RATES)
    means = list(MEANS)
    if s["model"] == "mavsim-java":
        rates = [("landmark move error", "advice_decision_error"), rates[0]][::-1]
        # the original's d (0.95 s^2 - 20.4 s + 130) is not joules (docs/metrics.md)
        means[:2] = [
            ("round accuracy", "round_accuracy"),
            ("d·P(s) per MAV (W·m, not J)", "energy_wm_per_mav"),
        ]
    elif (s.get("energy_radio_j_per_mav") or {}).get("mean"):  # energy.radio is on
        means.insert(2, ("radio energy per MAV (J)", "energy_radio_j_per_mav"))
    return [(label, key, "rate") for label, key in rates] + [
        (label, key, "mean") for label, key in means
    ]


def summary_rows(s: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per metric (metric, value, lo, hi, theory): ``--format csv``."""
    rows = []
    for _label, key, field in _metrics(s):
        r = s.get(key) or {}
        lo, hi = (r.get("ci95") or [None, None])[:2]
        rows.append(
            {"metric": key, "value": r.get(field), "lo": lo, "hi": hi, "theory": r.get("theory")}
        )
    return rows


def render_text(summary: Mapping[str, Any], out: Path | None) -> str:
    """The readable summary of a run (what ``mavsim run`` prints by default)."""
    from mavsim.analysis import theory_outside

    s = summary
    p = format_number(s["recognition_error"], "param")
    q = format_number(s["advice_error"], "param")
    lines = [
        f"mavsim run: {s['scenario']} ({s['model']} model), {s['replications']:,} "
        f"replications, m = {s['swarm_size']}, p = {p}, q = {q}",
        f"  engine {s['engine']}, seed {s['seed']}",
    ]
    if s.get("tie_break"):
        lines.append(f"  ties: {s['tie_break']} ({s.get('tie_break_origin', 'scenario')})")
    header = None
    for label, key, field in _metrics(s):
        if field != header:
            lines += ["", f"  {'':28}{field:>10}  {'95% CI':<24}{'theory':>10}"]
            header = field
        r = s.get(key) or {}
        lo, hi = (r.get("ci95") or [None, None])[:2]
        lines.append(
            f"  {label:<28}{format_metric(key, r.get(field)):>10}  "
            f"{format_interval(key, lo, hi):<24}{format_metric(key, r.get('theory')):>10}"
        )
    msg = s.get("messages") or {}
    lost_by = s.get("mavs_lost_by") or {}
    lines += [
        "",
        f"  messages: {msg.get('sent', 0):,} sent, {msg.get('delivered', 0):,} delivered, "
        f"{msg.get('lost', 0):,} lost",
        f"  decisions: {s.get('decisions') or 0:,}"
        + (f", rounds: {s['rounds']:,}" if s.get("rounds") is not None else "")
        + f", splits: {s.get('splits') or 0:,}, MAVs lost: {s.get('mavs_lost') or 0:,}"
        + _lost_by(lost_by),
        f"  wall time {format_metric('wall_s', s['wall_s'])} s, "
        f"{format_number(s['events'], 'count')} events "
        f"({format_metric('events_per_s', s['events_per_s'])} events/s)",
    ]
    outside = theory_outside(s)
    if outside:
        lines.append(f"  theory outside its 95% interval: {', '.join(outside)} (docs/metrics.md)")
    if out is not None:
        lines.append(f"  written to {out}")
    return "\n".join(lines)


def _lost_by(lost_by: Mapping[str, int]) -> str:
    parts = [f"{n:,} {reason}" for reason, n in lost_by.items() if n]
    return f" ({', '.join(parts)})" if parts else ""


def run(args: argparse.Namespace) -> int:
    """Run the scenario; print the summary; write the run folder."""
    from mavsim._atomic import check_writable
    from mavsim.scenario import load_scenario

    overrides = list(args.set) + seed_override(args.seed)
    check_replications(args.replications)
    if args.replications is not None:
        overrides.append(f"run.replications={args.replications}")
    scenario = load_scenario(args.scenario, overrides, terrain=args.terrain)
    engine = args.engine  # auto falls back to des for --trace (fast keeps no decisions)
    out = Path(args.out) if args.out else _default_out(scenario.name)
    check_writable(out, "--out")  # before simulating: a long run must not die on its write

    # the terrain, landmarks and plan are checked (prepared) before the simulator and the
    # run folder's writers (pandas, pyarrow, simpy) load: a bad terrain file exits at once
    from mavsim.sim.prepare import prepare

    prepared = prepare(scenario)
    from mavsim.api import simulate_scenario

    if not args.quiet:
        for note in prepared.terrain.notes[1:]:
            print(f"mavsim run: note: {note}", file=sys.stderr)
    total = scenario.run.replications
    progress, bar = _make_progress(total, enabled=not args.quiet)
    try:
        # the function behind mavsim.run: the same records and summary as from Python
        output = simulate_scenario(
            scenario, engine=engine, trace=args.trace, prepared=prepared, progress=progress
        )
    finally:
        if bar is not None:
            bar.close()

    summary = output.summary
    output.write(out)
    if args.format == "json":
        print(dumps_json(summary))
    elif args.format == "csv":
        print(render_rows(summary_rows(summary), ["metric", "value", "lo", "hi", "theory"], "csv"))
    if args.format != "text":
        if not args.quiet:
            print(f"mavsim run: written to {out}", file=sys.stderr)
    else:
        print(render_text(summary, out))
    return 0
