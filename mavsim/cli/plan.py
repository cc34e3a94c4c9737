"""``mavsim plan``: the smallest swarm that meets a success target, and its energy."""

from __future__ import annotations

import argparse
import math
import textwrap
from typing import TYPE_CHECKING, Any

from mavsim.cli._common import (
    IMAGE_FORMATS,
    HelpFormatter,
    Scope,
    add_format_argument,
    add_scenario_options,
    add_seed_argument,
    check_int_option,
    check_output_path,
    check_replications,
    check_scope,
    check_seed,
    dumps_json,
    render_rows,
)
from mavsim.cli.theory import TIE_POLICIES
from mavsim.errors import InputError
from mavsim.fmt import TEXT_WIDTH, format_number

if TYPE_CHECKING:
    from mavsim import plan as planner

#: mavsim.plan.OBJECTIVES, spelt out so that building the parser imports no scipy.
OBJECTIVES = ("min-m", "min-energy")
#: Largest --max-m: the planner evaluates every swarm size up to it.
MAX_PLAN_M = 10_000

#: Options of the simulator, which runs only with --verify.
SCOPES = (
    Scope("--seed", "seed", ("with --verify R",)),
    Scope("--engine", "engine", ("with --verify R",)),
)

EPILOG = """\
For every m = 1..--max-m the theory gives the mission success ((1-p_m)(1-q_m))^k, the
energy of one MAV for the whole mission (flight P(s) d/s over the mission length, plus
hover power during the 2k vote windows, plus with energy.radio 2k (send_j + (m-1)
receive_j) of vote messages), the swarm's energy (m times that) and the energy
per successful mission (swarm energy / success). The answer is the smallest m that reaches
the target (min-m) or, among those, the one with the least energy per successful mission
(min-energy). A size whose per-MAV energy exceeds swarm.battery_j is infeasible.

From a scenario: p, q, ties, the error correlation (errors.correlation: beta-binomial
votes), the mission (its k and length, averaged over the plans of the first
replications), speed, energy model, vote window and battery. --p/--q/--k/--tie
and --set override them. Without a scenario, the defaults are used and --p, --q and --k
are required; the mission length is then k x 100 m (the default grid spacing) unless
--length-m is given.

--verify R simulates R replications at the answer and at the next smaller size (m - 2
with random ties, else m - 1) and prints the simulated success with its 95% interval
beside the theory. With the ideal radio and the paper model they agree; otherwise the
gap is what the theory does not see.

Exit codes: 0 for any answer (also "infeasible"), 2 for bad input.

examples:
  mavsim plan --p 0.1 --q 0.1 --k 10 --target 0.95
  mavsim plan scenarios/grid10.yaml --target 0.99 --tie random --objective min-energy
  mavsim plan scenarios/grid10.yaml --target 0.9 --verify 400 --seed 7 --format json
"""


def register(subparsers: Any) -> None:
    """Add the ``plan`` command."""
    parser = subparsers.add_parser(
        "plan",
        help="how many MAVs? the smallest swarm that meets a success target, and its energy",
        description="Find the smallest swarm (or the most energy-frugal one) whose mission "
        "success reaches a target, from the closed forms and the energy models; optionally "
        "confirm it with the simulator.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "scenario", nargs="?", metavar="SCENARIO.yaml", help="scenario file (optional)"
    )
    parser.add_argument(
        "--target",
        type=float,
        required=True,
        metavar="S",
        help="mission success target, in (0, 1)",
    )
    parser.add_argument("--p", type=float, default=None, help="recognition error of one MAV")
    parser.add_argument("--q", type=float, default=None, help="advice error of one MAV")
    parser.add_argument("--k", type=int, default=None, help="segments of the flight plan")
    parser.add_argument(
        "--length-m",
        type=float,
        default=None,
        metavar="D",
        help="mission length in metres (default: from the scenario's plans)",
    )
    parser.add_argument(
        "--max-m",
        type=int,
        default=101,
        metavar="M",
        help="largest swarm size considered (default: 101)",
    )
    parser.add_argument(
        "--tie",
        choices=TIE_POLICIES,
        default=None,
        help="tie policy of the votes (default: the scenario's, else optimistic)",
    )
    parser.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="min-m",
        help="min-m: fewest MAVs; min-energy: least energy per successful "
        "mission (default: min-m)",
    )
    parser.add_argument(
        "--verify",
        type=int,
        default=None,
        metavar="R",
        help="simulate R replications at the answer and the next smaller size",
    )
    parser.add_argument(
        "--engine",
        choices=("auto", "des", "fast"),
        default=None,
        help="simulator engine for --verify (default: the scenario's run.engine)",
    )
    add_seed_argument(parser, "--verify: ")
    parser.add_argument(
        "--byzantine",
        type=int,
        default=None,
        metavar="F",
        help="F of the MAVs vote wrong at every decision (default: the scenario's "
        "swarm.byzantine, else 0)",
    )
    add_scenario_options(parser)
    parser.add_argument(
        "--plot",
        metavar="FILE",
        default=None,
        help="write success and energy per success against m (PNG/PDF/SVG)",
    )
    add_format_argument(parser)
    parser.set_defaults(func=run)


def _check_probability(value: float | None, flag: str) -> None:
    if value is not None and not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise InputError(f"{flag}: {value:g} is not a probability; give a value in [0, 1]")


def _check_without_scenario(args: argparse.Namespace) -> None:
    """Without a SCENARIO.yaml, --p, --q and --k are needed and --terrain is not allowed."""
    if args.scenario is not None:
        return
    missing = [f for f, v in (("--p", args.p), ("--q", args.q), ("--k", args.k)) if v is None]
    if missing:
        raise InputError("without a scenario give " + ", ".join(missing) + " (or a SCENARIO.yaml)")
    if args.terrain is not None:
        raise InputError("--terrain needs a SCENARIO.yaml")


def _scenario(args: argparse.Namespace) -> Any:
    """The scenario with the command-line overrides applied (validated)."""
    from mavsim.scenario import load_scenario, replace_dotted, scenario_from_dict

    _check_without_scenario(args)
    if args.scenario is not None:
        scenario = load_scenario(args.scenario, args.overrides, args.terrain)
    else:
        scenario = scenario_from_dict({}, "<defaults>")
        if args.overrides:
            import yaml

            mapping = {}
            for text in args.overrides:
                key, sep, raw = text.partition("=")
                if not sep or not key.strip():
                    raise InputError(f"--set: expected KEY=VALUE, got {text!r}")
                try:
                    mapping[key.strip()] = yaml.safe_load(raw)
                except yaml.YAMLError:
                    raise InputError(f"--set {key.strip()}: cannot read {raw!r}") from None
            scenario = replace_dotted(scenario, mapping)
    changes: dict[str, Any] = {}
    if args.p is not None:
        changes["errors.recognition"] = args.p
    if args.q is not None:
        changes["errors.advice"] = args.q
    if args.k is not None:
        if scenario.mission.kind == "explicit":
            raise InputError(
                "--k: the scenario's mission is an explicit list of landmarks; its k is fixed"
            )
        changes["mission.segments"] = args.k + 1 if scenario.mission.kind == "tour" else args.k
    if args.tie in ("optimistic", "random"):
        changes["decision.tie_break"] = args.tie
    return replace_dotted(scenario, changes) if changes else scenario


def _inputs(args: argparse.Namespace, scenario: Any) -> planner.PlanInputs:
    from mavsim import plan as planner

    if args.scenario is None and args.length_m is None:
        from mavsim.scenario import TerrainSpec

        spacing = TerrainSpec().spacing_m
        inputs = planner.inputs_from_scenario(scenario, length_m=args.k * spacing, tie=args.tie)
        note = (
            f"mission length {args.k} x {spacing:g} m (the default grid spacing); "
            "set --length-m for your mission"
        )
        from dataclasses import replace

        inputs = replace(inputs, notes=(*inputs.notes, note))
    else:
        inputs = planner.inputs_from_scenario(scenario, length_m=args.length_m, tie=args.tie)
    return planner.capture_warnings(inputs)


def _j(x: float | None) -> str:
    """An energy in joules, as every text output prints one."""
    return format_number(x, "quantity")


#: Columns of the planner's table (text and csv) and of the --verify table.
PLAN_COLUMNS = (
    "m",
    "success",
    "energy_j_per_mav",
    "energy_j_swarm",
    "energy_j_per_success",
    "feasible",
)
VERIFY_COLUMNS = ("m", "simulated", "ci95_lo", "ci95_hi", "theory", "gap", "within_ci")


def _header(result: planner.PlanResult) -> list[str]:
    inp = result.inputs
    battery = "unlimited" if inp.battery_j is None else f"{_j(inp.battery_j)} J"
    return [
        f"mission: k = {inp.k} segments, {format_number(inp.length_m, 'quantity')} m at "
        f"{format_number(inp.speed_mps, 'param')} m/s ({inp.energy_model}), vote window "
        f"{format_number(inp.vote_window_s, 'param')} s, battery {battery}",
        f"errors: p = {inp.p:g}, q = {inp.q:g} (advice {inp.advice_scope}), ties {inp.tie}"
        + (f", correlation rho = {inp.correlation:g}" if inp.correlation else "")
        + (f", Byzantine MAVs f = {inp.byzantine}" if inp.byzantine else ""),
        f"target: mission success >= {result.target:g}, objective {result.objective}, "
        f"m = 1..{result.max_m}",
        "",
    ]


def _answer(result: planner.PlanResult) -> list[str]:
    if not (result.feasible and result.m is not None):
        return textwrap.wrap(
            f"answer: infeasible: {result.reason}", TEXT_WIDTH, subsequent_indent=" " * 8
        )
    row = result.row(result.m)
    lines = [
        f"answer: m = {result.m}  (success {format_number(row.success)}, "
        f"{_j(row.energy_j_per_mav)} J per MAV, {_j(row.energy_j_swarm)} J for the swarm,",
        f"        {_j(row.energy_j_per_success)} J per successful mission)",
    ]
    if result.min_m != result.min_energy_m:
        lines.append(
            f"        fewest MAVs: m = {result.min_m}; least energy per success: "
            f"m = {result.min_energy_m}"
        )
    return lines


def _table(result: planner.PlanResult, wide: bool) -> str:
    """The sizes around the answer(s), marked."""
    focus = [m for m in (result.min_m, result.min_energy_m) if m is not None]
    if not focus:
        focus = [max(result.table, key=lambda r: (r.success, -r.m)).m]
    show = sorted({m for f in focus for m in range(f - 3, f + 4) if 1 <= m <= result.max_m})
    rows = []
    for m in show:
        r = result.row(m)
        marks = (("min-m", result.min_m), ("min-energy", result.min_energy_m))
        rows.append(
            {
                "m": m,
                "success": r.success,
                "energy_j_per_mav": r.energy_j_per_mav,
                "energy_j_swarm": r.energy_j_swarm,
                "energy_j_per_success": r.energy_j_per_success,
                "feasible": r.feasible,
                "answer": " ".join(name for name, best in marks if best == m),
            }
        )
    return render_rows(rows, [*PLAN_COLUMNS, "answer"], "text", wide=wide, left=("answer",))


def _verify(result: planner.PlanResult, wide: bool) -> list[str]:
    v = result.verify
    if v is None:
        return []
    lines = [
        "",
        f"verify: {v['replications']} replications per size, engine "
        f"{v['engine']}, seed {v['seed']}",
    ]
    vrows = [
        {
            "m": r["m"],
            "simulated": r["success"],
            "ci95_lo": r["ci95"][0],
            "ci95_hi": r["ci95"][1],
            "theory": r["theory"],
            "gap": r["gap"],
            "within_ci": r["within_ci"],
            "energy_j_per_mav_sim": r["energy_j_per_mav"],
        }
        for r in v["rows"]
    ]
    lines.append(render_rows(vrows, [*VERIFY_COLUMNS, "energy_j_per_mav_sim"], "text", wide=wide))
    if v["conditions"]:
        lines += textwrap.wrap(
            "the theory does not model: " + "; ".join(v["conditions"]), TEXT_WIDTH
        )
    return lines


def _text(result: planner.PlanResult, wide: bool = False) -> str:
    lines = _header(result) + _answer(result)
    for note in result.notes:
        lines += textwrap.wrap(f"note: {note}", TEXT_WIDTH, subsequent_indent="      ")
    lines += ["", _table(result, wide), *_verify(result, wide)]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Plan, optionally verify and plot, and print."""
    _check_probability(args.p, "--p")
    _check_probability(args.q, "--q")
    if args.k is not None and args.k < 1:
        raise InputError(f"--k: {args.k} segments; give a whole number >= 1")
    # the same cap as run.replications, named as the option (not as the scenario file)
    check_replications(args.verify, "--verify")
    check_seed(args.seed)
    check_scope(
        args, SCOPES, "plan", "with --verify R" if args.verify is not None else "without --verify"
    )
    check_int_option(args.max_m, "--max-m", 1, MAX_PLAN_M)
    if not (math.isfinite(args.target) and 0.0 < args.target < 1.0):
        raise InputError(
            f"--target: {args.target:g}; give a success probability strictly "
            "between 0 and 1 (no finite swarm is certain to succeed unless "
            "p = q = 0)"
        )
    if args.length_m is not None and not (math.isfinite(args.length_m) and args.length_m >= 0):
        raise InputError(f"--length-m: {args.length_m:g}; give a length >= 0 m")
    if args.plot is not None:
        if not args.plot.lower().endswith(IMAGE_FORMATS):
            raise InputError(f"--plot {args.plot}: use one of {', '.join(IMAGE_FORMATS)}")
        check_output_path(args.plot, "--plot", folder=False)  # before --verify simulates
    check_int_option(args.byzantine, "--byzantine", 0, MAX_PLAN_M)
    _check_without_scenario(args)
    from mavsim import plan as planner  # scipy: only once the options are known good

    scenario = _scenario(args)
    inputs = _inputs(args, scenario)
    if args.byzantine is not None:
        from dataclasses import replace

        inputs = replace(inputs, byzantine=args.byzantine)
    result = planner.plan(inputs, args.target, args.max_m, args.objective)
    if args.verify is not None:
        if args.seed is not None:
            from mavsim.scenario import replace_dotted

            scenario = replace_dotted(scenario, {"run.seed": args.seed})
        planner.verify(result, scenario, args.verify, engine=args.engine)
    if args.plot is not None:
        from mavsim.plot import save_figure

        save_figure(planner.plan_figure(result), args.plot)
    radio = _radio_crossover(planner, inputs, scenario)
    if args.format == "json":
        print(dumps_json({**result.to_json(), **({"radio_crossover": radio} if radio else {})}))
    elif args.format == "csv":
        table = result.to_json()["table"]
        print(render_rows(table, list(PLAN_COLUMNS), "csv"))
    else:
        text = _text(result, wide=args.wide)
        print(text + ("\n\n" + _radio_line(radio) if radio else ""))
    return 0


def _radio_crossover(planner: Any, inputs: Any, scenario: Any) -> dict[str, Any] | None:
    """The radio crossover of the scenario's ``energy.radio`` (None when it is off)."""
    from mavsim.physics.radio_energy import radio_costs_j

    send_j, receive_j = radio_costs_j(scenario.energy.radio)
    if send_j == 0 and receive_j == 0:
        return None
    out: dict[str, Any] = {"send_j": send_j, "receive_j": receive_j}
    try:
        c = planner.radio_crossover_for(inputs, send_j, receive_j)
    except InputError as exc:
        return {**out, "m": None, "reason": str(exc)}
    return {
        **out,
        "m": c.m,
        "energy_j_per_success": c.energy_j_per_success,
        "m_without_radio": c.m_without_radio,
        "energy_j_per_success_without_radio": c.energy_j_per_success_without_radio,
    }


def _radio_line(radio: dict[str, Any]) -> str:
    """``radio crossover: m = 17 ...``: beyond it the energy per success only rises."""
    head = f"radio ({_j(radio['send_j'])} J per send, {_j(radio['receive_j'])} J per receipt): "
    if radio["m"] is None:
        text = head + f"no crossover: {radio['reason']}"
    else:
        text = (
            head + f"crossover m = {radio['m']}: the energy per successful mission, flight "
            f"and radio ({_j(radio['energy_j_per_success'])} J), is least there and no larger "
            f"swarm is cheaper; with the radio free m = {radio['m_without_radio']} "
            f"({_j(radio['energy_j_per_success_without_radio'])} J). The table above counts "
            "flight, hover and radio."
        )
    return "\n".join(textwrap.wrap(text, TEXT_WIDTH, subsequent_indent="      "))
