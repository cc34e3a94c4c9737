"""``mavsim theory``: tables of the closed forms (mavsim.theory)."""

from __future__ import annotations

import argparse
import itertools
import math
from typing import Any

from mavsim.cli._common import (
    HelpFormatter,
    Scope,
    add_format_argument,
    check_scope,
    parse_number_list,
    render_rows,
)
from mavsim.errors import InputError
from mavsim.limits import MAX_GRID_CELLS, check_count

#: Largest swarm size of a closed form: they sum over m + 1 binomial terms.
MAX_THEORY_M = 1_000_000

TABLES = ("errors", "optimum", "clt", "byzantine", "correlation", "unequal")

#: Default --p list (the errors and clt tables).
DEFAULT_P = "0.1,0.2,0.3"

#: Options that apply to some tables only (the optimum table is over m alone).
SCOPES = (
    Scope("--m", "m", ("errors", "optimum", "clt", "byzantine", "correlation"), unset="1-7"),
    Scope("--p", "p", ("errors", "clt", "byzantine", "correlation", "unequal")),
    Scope("--q", "q", ("errors",)),
    Scope("--k", "k", ("errors",)),
    Scope("--target", "target", ("byzantine",)),
)

#: The largest acceptable majority error of ``--table byzantine`` when --target is not given.
DEFAULT_TARGET = 0.01

EPILOG = """\
tables:
  errors   one row per (m, p): majority_error p_m, fractional_gain (1-p_m)/(1-p), and
           plan_success ((1-p_m)(1-q_m))^k when --k is given (q = p unless --q is given;
           with --q the rows are m x p x q and a q column is added)
  optimum  one row per m: the p in (0, 1/2] maximising the gain (root finding), the gain
           there and p_m there (empty where the gain is constant: m = 1, m = 2 random)
  clt      one row per (m, p): exact p_m beside its normal approximation (continuity
           corrected) and their absolute and relative errors
  byzantine  one row per (m, p): the largest number of colluding Byzantine MAVs whose
           majority error stays within --target, the error there and with one more
  correlation  one row per (m, p): the range of the error correlation rho where m MAVs
           still beat one (status always|below|between|never, rho_min, rho_max), the gain
           at rho = 0 and rho_half_gain, the rho where half of that gain is gone
  unequal  one swarm whose MAV i errs with the i-th --p value: the plain majority's error
           (Poisson-binomial), the log-odds weighted vote's, and the majority error of
           as many MAVs erring with the mean

examples:
  mavsim theory --m 1-7 --p 0.1,0.2,0.3
  mavsim theory --table optimum --m 2-11 --format csv
  mavsim theory --m 1-21:2 --p 0.2 --k 10 --q 0.1 --tie random --format json
  mavsim theory --table byzantine --m 3-15:2 --p 0.05,0.1 --target 0.01
  mavsim theory --table correlation --m 3-8 --p 0.1,0.3 --tie pessimistic
  mavsim theory --table unequal --p 0.05,0.1,0.2,0.3,0.4 --tie random
"""


#: theory.TIE_POLICIES, spelt out so that building the parser does not import scipy (a
#: test keeps the two equal).
TIE_POLICIES = ("optimistic", "random", "pessimistic")


def register(subparsers: Any) -> None:
    """Add the ``theory`` command."""
    parser = subparsers.add_parser(
        "theory",
        help="closed-form theory of majority voting: p_m, gain, optimum, plan success",
        description="Print the closed forms of Barbeau et al. (2021): the majority error "
        "p_m of a swarm of m MAVs whose members err with probability p, the fractional "
        "gain, the error probability where voting gains most, the normal approximation, "
        "and the success of a k-segment flight plan.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--table", choices=TABLES, default="errors", help="which table (default: errors)"
    )
    parser.add_argument(
        "--m",
        default="1-7",
        metavar="LIST",
        help="swarm sizes: a list or ranges, e.g. 1,3,5 or 2-21 or 1-21:2 (default: 1-7)",
    )
    parser.add_argument(
        "--p",
        default=None,
        metavar="LIST",
        help="errors, clt, byzantine, correlation: per-MAV error probabilities in [0, 1] "
        f"(default: {DEFAULT_P}); unequal: the error probability of each MAV, one per MAV",
    )
    parser.add_argument(
        "--q",
        default=None,
        metavar="LIST",
        help="errors: advice error probabilities for plan_success (default: q = p)",
    )
    parser.add_argument(
        "--k",
        type=int,
        default=None,
        metavar="K",
        help="errors: segments of the flight plan; adds the plan_success column",
    )
    parser.add_argument(
        "--tie",
        choices=TIE_POLICIES,
        default="optimistic",
        help="exact ties for even m: optimistic (the paper: a tie counts "
        "as correct), random (fair coin), pessimistic (default: optimistic)",
    )
    parser.add_argument(
        "--target",
        type=float,
        default=None,
        help="--table byzantine: the largest acceptable majority error (default: 0.01)",
    )
    add_format_argument(parser)
    parser.set_defaults(func=run)


def _probabilities(text: str, what: str) -> list[float]:
    values = [float(v) for v in parse_number_list(text, integer=False, what=what)]
    bad = [v for v in values if not 0.0 <= v <= 1.0]
    if bad:
        raise InputError(f"{what}: {bad[0]:g} is not a probability; give values in [0, 1]")
    return values


def _sizes(text: str) -> list[int]:
    values = [int(v) for v in parse_number_list(text, integer=True, what="--m")]
    bad = [v for v in values if not 1 <= v <= MAX_THEORY_M]
    if bad:
        raise InputError(
            f"--m: {bad[0]} is not a swarm size here; give whole numbers from 1 to "
            f"{MAX_THEORY_M:,}"
        )
    return values


def _check_rows(*counts: int) -> None:
    """Refuse a table of more than :data:`MAX_GRID_CELLS` rows before computing any."""
    rows = math.prod(counts)
    check_count(rows, MAX_GRID_CELLS, "the table (--m x --p x --q)", "give shorter lists", "rows")


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _tolerance_rows(
    args: argparse.Namespace, ms: list[int], ps: list[float]
) -> tuple[list[dict[str, Any]], list[str]]:
    """The rows of ``--table byzantine`` and ``--table correlation`` (mavsim.tolerance)."""
    if args.table == "byzantine":
        from mavsim.tolerance import BYZANTINE_COLUMNS, byzantine_table

        target = DEFAULT_TARGET if args.target is None else args.target
        if not (math.isfinite(target) and 0.0 <= target <= 1.0):
            raise InputError(f"--target: {target:g} is not a probability; give [0, 1]")
        return byzantine_table(ms, ps, target, args.tie), list(BYZANTINE_COLUMNS)
    from mavsim.tolerance import CORRELATION_COLUMNS, MAX_CORRELATION_M, correlation_table

    if max(ms) > MAX_CORRELATION_M:
        raise InputError(
            f"--m: {max(ms)} is too large for --table correlation; give sizes up to "
            f"{MAX_CORRELATION_M:,}"
        )
    return correlation_table(ms, ps, args.tie), list(CORRELATION_COLUMNS)


def _optimum_rows(ms: list[int], tie: str) -> tuple[list[dict[str, Any]], list[str]]:
    """``--table optimum``: per m, the p where voting gains most."""
    from mavsim import theory  # imports scipy: only once the input is known good

    rows = []
    for m in ms:
        r = theory.optimal_error(m, tie)
        rows.append(
            {
                "m": m,
                "p_opt": _finite(r.p_opt),
                "gain_opt": _finite(r.gain_opt),
                "majority_error_at_opt": _finite(r.majority_error_at_opt),
            }
        )
    return rows, ["m", "p_opt", "gain_opt", "majority_error_at_opt"]


def _unequal_rows(args: argparse.Namespace) -> tuple[list[dict[str, Any]], list[str]]:
    """``--table unequal``: the majority and the weighted vote of MAVs with their own p_i."""
    from mavsim.tolerance import UNEQUAL_COLUMNS, unequal_table

    if args.p is None:
        raise InputError("--table unequal needs --p: the error probability of each MAV")
    per_mav = _probabilities(args.p, "--p")
    _sizes(str(len(per_mav)))  # as many MAVs as a closed form takes
    return unequal_table(per_mav, args.tie), list(UNEQUAL_COLUMNS)


def build_rows(args: argparse.Namespace) -> tuple[list[dict[str, Any]], list[str]]:
    """The rows and columns of the requested table (no printing)."""
    check_scope(args, SCOPES, "--table", args.table)
    ms = _sizes(args.m)
    if args.table == "optimum":
        return _optimum_rows(ms, args.tie)
    if args.table == "unequal":
        return _unequal_rows(args)
    ps = _probabilities(DEFAULT_P if args.p is None else args.p, "--p")
    _check_rows(len(ms), len(ps))
    if args.table in ("byzantine", "correlation"):
        return _tolerance_rows(args, ms, ps)
    if args.table == "clt":
        if args.tie != "optimistic":
            raise InputError(
                "--table clt approximates the paper's formula: use --tie optimistic (the default)"
            )
        from mavsim import theory

        rows = []
        for m, p in itertools.product(ms, ps):
            exact = float(theory.majority_error(m, p))
            approx = float(theory.clt_majority_error(m, p))
            err = abs(approx - exact)
            rows.append(
                {
                    "m": m,
                    "p": p,
                    "majority_error": exact,
                    "clt_majority_error": approx,
                    "abs_error": err,
                    "rel_error": err / exact if exact > 0 else None,
                }
            )
        return rows, ["m", "p", "majority_error", "clt_majority_error", "abs_error", "rel_error"]

    if args.k is not None and args.k < 1:
        raise InputError(f"--k: {args.k} segments; give a whole number >= 1")
    if args.q is not None and args.k is None:
        raise InputError("--q is used for plan_success only: give --k as well")
    qs: list[float | None] = [None]
    if args.q is not None:
        qs = list(_probabilities(args.q, "--q"))
        _check_rows(len(ms), len(ps), len(qs))
    from mavsim import theory

    columns = ["m", "p"] + (["q"] if args.q is not None else [])
    columns += ["majority_error", "fractional_gain"]
    if args.k is not None:
        columns.append("plan_success")
    rows = []
    for m, p, q in itertools.product(ms, ps, qs):
        row: dict[str, Any] = {"m": m, "p": p}
        if q is not None:
            row["q"] = q
        row["majority_error"] = float(theory.majority_error(m, p, args.tie))
        row["fractional_gain"] = float(theory.fractional_gain(m, p, args.tie))
        if args.k is not None:
            row["plan_success"] = float(
                theory.plan_success(args.k, m, p, p if q is None else q, args.tie)
            )
        rows.append(row)
    return rows, columns


def run(args: argparse.Namespace) -> int:
    """Print the table."""
    rows, columns = build_rows(args)
    keys = columns.index("majority_error") if "majority_error" in columns else 1
    print(render_rows(rows, columns, args.format, wide=args.wide, keys=keys))
    return 0
