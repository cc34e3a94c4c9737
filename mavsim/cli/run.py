"""``mavsim run``: simulate one scenario, print its summary, write its run folder."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from mavsim.cli._common import (
    add_scenario_options,
    check_replications,
    check_seed,
    dumps_json,
)

EPILOG = """\
output folder (--out, default runs/<scenario>-<UTC time>/):
  replications.parquet  one row per replication (mission success, decisions, energy, ...)
  decisions.parquet     one row per swarm decision (with --trace)
  manifest.json         resolved scenario, its hash, terrain hash, seed, versions
  summary.json          the summary printed (the --json object)

examples:
  mavsim run scenarios/grid10.yaml
  mavsim run scenarios/grid10.yaml --set swarm.size=7 --set errors.recognition=0.2
  mavsim run scenarios/grid10.yaml --replications 2000 --seed 7 --json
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
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        metavar="N",
        help="root seed (default: run.seed of the scenario)",
    )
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
    parser.add_argument(
        "--out",
        "-o",
        default=None,
        metavar="DIR",
        help="run folder (default: runs/<scenario>-<UTC time>/)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object on stdout instead of the text summary",
    )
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


def _num(x: Any, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    x = float(x)
    if x != 0 and abs(x) < 1e-3:
        return f"{x:.3e}"
    if abs(x) >= 1e4:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}" if abs(x) < 1 else f"{x:,.{digits}g}"


def _ci(ci: Any) -> str:
    if not ci or ci[0] is None:
        return ""
    return f"[{_num(ci[0])}, {_num(ci[1])}]"


def render_text(summary: Mapping[str, Any], out: Path | None) -> str:
    """The readable summary of a run (what ``mavsim run`` prints without --json)."""
    from mavsim.analysis import theory_outside

    s = summary
    lines = [
        f"mavsim run: {s['scenario']} ({s['model']} model), {s['replications']} replications, "
        f"m = {s['swarm_size']}, p = {_num(s['recognition_error'])}, "
        f"q = {_num(s['advice_error'])}, engine {s['engine']}, seed {s['seed']}",
    ]
    if s.get("tie_break"):
        lines.append(f"  ties: {s['tie_break']} ({s.get('tie_break_origin', 'scenario')})")
    lines += [
        "",
        f"  {'':28}{'rate':>10}  {'95% CI':<22}{'theory':>10}",
    ]
    rates = [
        ("mission success", "mission_success"),
        ("recognition decision error", "recognition_decision_error"),
        ("advice decision error", "advice_decision_error"),
        ("segment error", "segment_error"),
    ]
    for label, key in rates:
        r = s.get(key) or {}
        if s["model"] == "mavsim-java" and key in ("recognition_decision_error", "segment_error"):
            continue
        if s["model"] == "mavsim-java" and key == "advice_decision_error":
            label = "landmark move error"
        lines.append(
            f"  {label:<28}{_num(r.get('rate')):>10}  {_ci(r.get('ci95')):<22}"
            f"{_num(r.get('theory')):>10}"
        )
    lines.append("")
    means = [
        ("energy per MAV (J)", "energy_j_per_mav"),
        ("energy swarm (J)", "energy_j_swarm"),
        ("distance per MAV (m)", "distance_m"),
        ("flight time (s)", "flight_time_s"),
    ]
    if s["model"] == "mavsim-java":
        # the original's d (0.95 s^2 - 20.4 s + 130) is not joules (docs/metrics.md)
        means[:2] = [
            ("round accuracy", "round_accuracy"),
            ("d·P(s) per MAV (W·m, not J)", "energy_wm_per_mav"),
        ]
    lines.append(f"  {'':28}{'mean':>10}  {'95% CI':<22}{'theory':>10}")
    for label, key in means:
        r = s.get(key) or {}
        lines.append(
            f"  {label:<28}{_num(r.get('mean'), 6):>10}  {_ci(r.get('ci95')):<22}"
            f"{_num(r.get('theory'), 6):>10}"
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
        f"  wall time {s['wall_s']:.2f} s, {s['events']:,} events "
        f"({s['events_per_s']:,.0f} events/s)",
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
    from mavsim.api import simulate_scenario
    from mavsim.scenario import load_scenario
    from mavsim.sim.prepare import prepare

    overrides = list(args.set)
    check_seed(args.seed)
    check_replications(args.replications)
    if args.seed is not None:
        overrides.append(f"run.seed={args.seed}")
    if args.replications is not None:
        overrides.append(f"run.replications={args.replications}")
    scenario = load_scenario(args.scenario, overrides, terrain=args.terrain)
    engine = args.engine  # auto falls back to des for --trace (fast keeps no decisions)
    out = Path(args.out) if args.out else _default_out(scenario.name)
    check_writable(out, "--out")  # before simulating: a long run must not die on its write

    prepared = prepare(scenario)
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
    if args.json:
        print(dumps_json(summary))
        if not args.quiet:
            print(f"mavsim run: written to {out}", file=sys.stderr)
    else:
        print(render_text(summary, out))
    return 0
